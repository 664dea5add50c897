# Each example is one small program writing a CSV log; scripts/plot_flight.sh draws it.
foreach(example open_loop_trim position_hold paper_circle time_scales fly_all_controllers)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE helicontrol::helicontrol helicontrol_warnings)
endforeach()
