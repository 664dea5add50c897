# Firmware readiness (issue 6, docs/performance.md): the float controllers' translation unit
# compiled in the normal build with the flags of an autopilot build. A warning in a header under
# these flags fails the build on purpose. scripts/firmware_check.sh cross-compiles the same file
# for a Cortex-M7 and inspects the object.
set(HELICONTROL_FIRMWARE_FLAGS -Wdouble-promotion -Wconversion -Werror -fno-exceptions -fno-rtti)

add_library(helicontrol_firmware_float STATIC float_controllers.cpp)
target_link_libraries(helicontrol_firmware_float PUBLIC helicontrol::helicontrol PRIVATE helicontrol_warnings)
target_compile_options(helicontrol_firmware_float PRIVATE ${HELICONTROL_FIRMWARE_FLAGS})

# The same entry points flown from a host main (also built with the firmware flags): every step
# of a short hover is accepted and finite.
add_executable(test_firmware_float firmware_smoke.cpp)
target_link_libraries(test_firmware_float PRIVATE helicontrol_firmware_float helicontrol_warnings)
target_compile_options(test_firmware_float PRIVATE ${HELICONTROL_FIRMWARE_FLAGS})
add_test(NAME firmware.float_controllers COMMAND test_firmware_float)
set_tests_properties(firmware.float_controllers PROPERTIES LABELS unit)
