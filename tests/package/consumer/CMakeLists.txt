# A project outside the helicontrol tree that uses the installed package.
cmake_minimum_required(VERSION 3.16)
project(helicontrol_consumer LANGUAGES CXX)
find_package(helicontrol 0.1 REQUIRED CONFIG)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE helicontrol::helicontrol)
