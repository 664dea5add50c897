find_package(CLI11 REQUIRED)

add_executable(heli-replay heli_replay.cpp)
target_link_libraries(heli-replay PRIVATE helicontrol::helicontrol helicontrol_warnings CLI11::CLI11)
install(TARGETS heli-replay)

find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
add_executable(heli-sim heli_sim.cpp)
target_include_directories(heli-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(heli-sim PRIVATE helicontrol::helicontrol helicontrol_warnings CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads)
install(TARGETS heli-sim)
