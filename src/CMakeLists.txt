find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# heli-sim as a library (docs/extending.md): the command line (tool/heli_sim_main.cpp) and the
# built-in controllers' registrations (tool/builtin_controllers.cpp), so that a project of its own
# can register more controllers and build a heli-sim with them. The tool's headers are its
# interface (include "tool/controller_registry.hpp" to register).
add_library(helicontrol_sim STATIC tool/builtin_controllers.cpp tool/heli_sim_main.cpp)
add_library(helicontrol::sim ALIAS helicontrol_sim)
set_target_properties(helicontrol_sim PROPERTIES EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON)
target_include_directories(helicontrol_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/helicontrol-sim>)
target_link_libraries(helicontrol_sim PUBLIC helicontrol::helicontrol nlohmann_json::nlohmann_json Threads::Threads
                      PRIVATE $<BUILD_INTERFACE:helicontrol_warnings> $<BUILD_INTERFACE:CLI11::CLI11>)

if(NOT HELICONTROL_BUILD_TOOLS)
  return()  # the library only, for the tools' tests
endif()

add_executable(heli-replay heli_replay.cpp)
target_link_libraries(heli-replay PRIVATE helicontrol::helicontrol helicontrol_warnings CLI11::CLI11)
install(TARGETS heli-replay)

add_executable(heli-sim heli_sim.cpp)
target_link_libraries(heli-sim PRIVATE helicontrol_sim helicontrol_warnings)
install(TARGETS heli-sim)

install(TARGETS helicontrol_sim EXPORT helicontrolSimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY tool DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/helicontrol-sim FILES_MATCHING PATTERN "*.hpp")
install(EXPORT helicontrolSimTargets NAMESPACE helicontrol:: DESTINATION ${HELICONTROL_CMAKE_DIR})
