# Installs helicontrol (with its tools) from the build tree into a scratch prefix, then builds
# examples/custom_controller against the installed package only, as a user's project, and flies
# its controller (lqr-hover) through `table1` on the Table I flight with two of its seeds: the
# command must succeed and the table must hold a row of the new controller next to the built-in
# ones. Arguments: -DBUILD_DIR= -DSOURCE_DIR= -DWORK_DIR=
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
include(${CMAKE_CURRENT_LIST_DIR}/run_helpers.cmake)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/custom_controller -B ${WORK_DIR}/build
    -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
set(sim ${WORK_DIR}/build/heli-sim-lqr)
# The Table I flight with seeds 1 and 2 only (a test, not the record).
execute_process(COMMAND ${sim} scenario --name paper-benchmark OUTPUT_VARIABLE scenario RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "heli-sim-lqr scenario failed (${rc})")
endif()
string(JSON scenario SET "${scenario}" seeds "[1, 2]")
file(WRITE ${WORK_DIR}/table1_two_seeds.json "${scenario}")
run(${sim} controllers)
run(${sim} table1 --scenario ${WORK_DIR}/table1_two_seeds.json --out ${WORK_DIR}/table1 --no-plots --threads 1)
file(READ ${WORK_DIR}/table1/table1.md table)
foreach(row "| lqr-hover | nominal |" "| di-enmpc | tuned |" "| enmpc | paper |" "| dob-csmc | paper |")
  string(FIND "${table}" "${row}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "table1.md has no row \"${row}\":\n${table}")
  endif()
endforeach()
