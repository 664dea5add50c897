add_test(NAME package.consumer_builds_against_installed_package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(package.consumer_builds_against_installed_package PROPERTIES LABELS "unit;package" TIMEOUT 300)

# A user's own controller (examples/custom_controller, docs/extending.md) built against the
# installed package and flown through table1. Needs the tools (helicontrol::sim) in the build.
if(TARGET helicontrol_sim)
  add_test(NAME package.custom_controller_flies_table1
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/custom-controller-work
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_custom_controller.cmake)
  set_tests_properties(package.custom_controller_flies_table1 PROPERTIES LABELS "unit;package" TIMEOUT 600)
endif()
