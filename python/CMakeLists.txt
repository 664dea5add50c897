# The Python package `helicontrol` (docs/python.md): the compiled core `_core` (module.cpp binds
# the tool layer, flights.cpp flies; both link the helicontrol_sim library, no tool source is
# compiled twice) and the pure-Python package around it. The build tree's python/ folder is a
# package folder (PYTHONPATH=<build>/python); `cmake --install` puts the package where Debian's
# interpreter looks (HELICONTROL_PYTHON_INSTALL_DIR under the prefix).
set(HELICONTROL_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for (Debian's)")
set(Python3_EXECUTABLE ${HELICONTROL_PYTHON})
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 REQUIRED CONFIG)

# Controllers of your own (docs/python.md): C++ sources that register entries with
# HELICONTROL_PYTHON_CONTROLLER (src/registration.hpp), compiled into the module.
set(HELICONTROL_PYTHON_CONTROLLERS "" CACHE STRING "C++ sources of controllers of your own for the Python module")
pybind11_add_module(helicontrol_python MODULE NO_EXTRAS src/module.cpp src/flights.cpp ${HELICONTROL_PYTHON_CONTROLLERS})
target_include_directories(helicontrol_python PRIVATE src)
set_target_properties(helicontrol_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/helicontrol)
target_link_libraries(helicontrol_python PRIVATE helicontrol_sim helicontrol_warnings)
# The bindings fly nothing (flights.cpp and the library do): -O1 halves their compile time, which
# the README's test command pays (docs/performance/python_build_times.txt).
set_source_files_properties(src/module.cpp PROPERTIES COMPILE_OPTIONS -O1)

set(helicontrol_python_files __init__.py cluster.py)
foreach(f ${helicontrol_python_files})
  configure_file(helicontrol/${f} ${CMAKE_CURRENT_BINARY_DIR}/helicontrol/${f} COPYONLY)
endforeach()

# Debian's interpreter reads <prefix>/lib/python3.X/dist-packages for the prefix /usr/local.
set(HELICONTROL_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the package, relative to the prefix")
install(TARGETS helicontrol_python LIBRARY DESTINATION ${HELICONTROL_PYTHON_INSTALL_DIR}/helicontrol)
list(TRANSFORM helicontrol_python_files PREPEND helicontrol/)
install(FILES ${helicontrol_python_files} DESTINATION ${HELICONTROL_PYTHON_INSTALL_DIR}/helicontrol)

# The package's tests (tests/python, pytest through ctest, label unit), in a few ctest entries so
# that ctest -j runs them side by side. They compare with heli-sim built from the same tree.
if(HELICONTROL_BUILD_TESTS AND HELICONTROL_BUILD_TOOLS)
  set(helicontrol_pytest_env
      "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}" "HELI_SIM=$<TARGET_FILE:heli-sim>"
      "HELICONTROL_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1" "MPLBACKEND=Agg")
  foreach(t api bit_identity refusals properties distributed examples search_record)
    add_test(NAME python.${t}
             COMMAND ${HELICONTROL_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python/test_${t}.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${t} PROPERTIES LABELS unit ENVIRONMENT "${helicontrol_pytest_env}" TIMEOUT 300)
  endforeach()
  # Opt-in (ctest -L search; needs python3-cmaes): protocol v3's search record replayed, its
  # first generations and known presets flown again and matched bit for bit (docs/protocol.md).
  add_test(NAME protocol_v3.replay
           COMMAND ${HELICONTROL_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/protocol_v3.py verify --generations 2
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(protocol_v3.replay PROPERTIES LABELS search ENVIRONMENT "${helicontrol_pytest_env}" TIMEOUT 600)
endif()
