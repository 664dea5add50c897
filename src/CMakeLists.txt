find_package(CLI11 REQUIRED)

add_executable(heli-replay heli_replay.cpp)
target_link_libraries(heli-replay PRIVATE helicontrol::helicontrol helicontrol_warnings CLI11::CLI11)
install(TARGETS heli-replay)
