# Performance instruments (issue 6, docs/performance.md):
#  - step_driver: steps one controller N times (scripts/callgrind.sh counts its instructions);
#  - trig_accuracy: the full accuracy measurement of core/trig.hpp (scripts/trig_accuracy.sh);
#  - helicontrol_bench: the Google Benchmark timings (Debian libbenchmark-dev), skipped with a
#    message when the library is missing (scripts/bench.sh installs it).
# All three are registered in ctest with the label "bench" only: the default test command
# (ctest -L "unit|benchmark") never runs them. Run them with ctest -L '^bench$'.
add_executable(step_driver step_driver.cpp)
target_link_libraries(step_driver PRIVATE helicontrol::helicontrol helicontrol_warnings)
add_test(NAME bench.step_driver COMMAND step_driver di-enmpc float 2048)
set_tests_properties(bench.step_driver PROPERTIES LABELS bench)

# The full accuracy measurement of core/trig.hpp (scripts/trig_accuracy.sh): a whole run, about two
# minutes; it fails if a mirror check fails.
add_executable(trig_accuracy trig_accuracy.cpp)
target_link_libraries(trig_accuracy PRIVATE helicontrol::helicontrol helicontrol_warnings)
target_include_directories(trig_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_test(NAME bench.trig_accuracy COMMAND trig_accuracy)
set_tests_properties(bench.trig_accuracy PROPERTIES LABELS bench)

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "helicontrol: Google Benchmark (Debian libbenchmark-dev) not found; "
                 "tests/bench/helicontrol_bench is skipped (scripts/bench.sh installs it)")
  return()
endif()

add_executable(helicontrol_bench helicontrol_bench.cpp sim_bench.cpp)
target_link_libraries(helicontrol_bench PRIVATE helicontrol::helicontrol helicontrol_warnings benchmark::benchmark)
# A quick pass over every benchmark (about a second of timing), to keep the binary working.
add_test(NAME bench.helicontrol_bench COMMAND helicontrol_bench --benchmark_min_time=0.01)
set_tests_properties(bench.helicontrol_bench PROPERTIES LABELS bench)
