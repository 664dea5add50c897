# The libFuzzer harness of docs/safety.md. Built only with -DHELICONTROL_FUZZ=ON and clang
# (scripts/fuzz.sh); never part of the default build.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HELICONTROL_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
add_executable(fuzz_controllers fuzz_controllers.cpp)
target_link_libraries(fuzz_controllers PRIVATE helicontrol::helicontrol helicontrol_warnings)
target_compile_options(fuzz_controllers PRIVATE -g -O1 -fno-omit-frame-pointer
                       -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_link_options(fuzz_controllers PRIVATE -fsanitize=fuzzer,address,undefined)
# At the top of the build directory: <build>/fuzz_controllers (scripts/fuzz.sh, docs/safety.md).
set_target_properties(fuzz_controllers PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
