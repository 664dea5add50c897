# A project of its own that adds a controller to heli-sim (docs/extending.md): it builds against
# the installed helicontrol package only, as a user's project would.
#   cmake -S examples/custom_controller -B build-lqr -DCMAKE_PREFIX_PATH=<helicontrol's prefix>
#   cmake --build build-lqr && build-lqr/heli-sim-lqr table1 --out out/lqr
cmake_minimum_required(VERSION 3.16)
project(helicontrol_custom_controller LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(helicontrol 0.1 REQUIRED CONFIG)
if(NOT TARGET helicontrol::sim)
  message(FATAL_ERROR "this helicontrol was installed without its tools (HELICONTROL_BUILD_TOOLS=OFF): no helicontrol::sim")
endif()

add_executable(heli-sim-lqr main.cpp)
target_link_libraries(heli-sim-lqr PRIVATE helicontrol::sim)
target_compile_options(heli-sim-lqr PRIVATE -Wall -Wextra -Wpedantic)
