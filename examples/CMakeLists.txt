# examples/ -- small programs on the public API (include/sidetrack.h).
#
# Built inside the main build (option SIDETRACK_EXAMPLES, default ON), or on
# their own against an installed sidetrack:
#
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build build-examples && ctest --test-dir build-examples
#
# Each program is a CTest test labelled `example` whose output is checked
# (ctest -L example).
cmake_minimum_required(VERSION 3.18)
if(NOT TARGET sidetrack::sidetrack)
  project(sidetrack_examples LANGUAGES C)
  set(CMAKE_C_STANDARD 11)
  set(CMAKE_C_STANDARD_REQUIRED ON)
  find_package(sidetrack 0.1 REQUIRED CONFIG)
  find_package(NLopt 2.7 REQUIRED CONFIG)
  find_package(Threads REQUIRED)
  enable_testing()
endif()

# The problem files of the source tree (examples/ sits beside problems/).
set(SIDETRACK_EXAMPLE_PROBLEMS "${CMAKE_CURRENT_SOURCE_DIR}/../problems" CACHE PATH
  "Directory of the problem files the example tests read")
set(P ${SIDETRACK_EXAMPLE_PROBLEMS})

foreach(ex evaluate_design parameter_sweep nlopt_loop journal_best threads sweep_map uq_design calibrate_tool)
  add_executable(example_${ex} ${ex}.c)
  target_link_libraries(example_${ex} PRIVATE sidetrack::sidetrack)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(example_${ex} PRIVATE -Wall -Wextra)
  endif()
endforeach()
target_link_libraries(example_nlopt_loop PRIVATE NLopt::nlopt m)
target_link_libraries(example_threads PRIVATE Threads::Threads)

add_test(NAME example_evaluate_design COMMAND example_evaluate_design ${P}/paper.ini)
set_tests_properties(example_evaluate_design PROPERTIES
  PASS_REGULAR_EXPRESSION "overcut_mm +1\\.2636[0-9]+\n.*overcut 1\\.2636 mm = w1 \\+ w2 \\+ w3")

add_test(NAME example_parameter_sweep COMMAND example_parameter_sweep ${P}/paper.ini tool.L2 0.25 0.45 3)
set_tests_properties(example_parameter_sweep PROPERTIES
  PASS_REGULAR_EXPRESSION
  "^tool\\.L2,overcut_mm,clearance_mm,milling_time_h,peak_bit_torque_Nm\n0\\.25,[0-9.]+,[0-9.]+,[0-9.]+,[0-9.]+\n0\\.35,[^\n]+\n0\\.45,[0-9.]+,[^\n]+\n$")

add_test(NAME example_nlopt_loop COMMAND example_nlopt_loop ${P}/paper.ini 12)
set_tests_properties(example_nlopt_loop PROPERTIES
  PASS_REGULAR_EXPRESSION "overcut_mm [0-9.]+, clearance_mm [0-9.]+ \\(>= 10: yes\\)\nnlopt result [1-5] after")

# journal_best makes its journal first (a fresh one each run), then reads it
add_test(NAME example_journal_clean COMMAND ${CMAKE_COMMAND} -E rm -f
  ${CMAKE_CURRENT_BINARY_DIR}/example.journal.sqlite ${CMAKE_CURRENT_BINARY_DIR}/example.journal.sqlite-wal
  ${CMAKE_CURRENT_BINARY_DIR}/example.journal.sqlite-shm)
set_tests_properties(example_journal_clean PROPERTIES FIXTURES_SETUP example_journal LABELS example)
add_test(NAME example_journal_best COMMAND example_journal_best ${P}/min-overcut.ini
  ${CMAKE_CURRENT_BINARY_DIR}/example.journal.sqlite)
set_tests_properties(example_journal_best PROPERTIES FIXTURES_REQUIRED example_journal
  PASS_REGULAR_EXPRESSION "made [^\n]+: 4 evaluations\n[^\n]+: 4 evaluations, [1-4] feasible\nbest feasible: evaluation [1-4], overcut_mm = [0-9.]+\n  tool\\.L2 +0\\.[0-9]+\n")

add_test(NAME example_threads COMMAND example_threads ${P}/paper.ini 4 2)
set_tests_properties(example_threads PROPERTIES
  PASS_REGULAR_EXPRESSION "4 designs on 2 threads: identical to the serial run")

# a 3 x 3 map of map-spacing.ini (its 12 x 12 made coarser through the API)
add_test(NAME example_sweep_map COMMAND example_sweep_map ${P}/map-spacing.ini 3
  ${CMAKE_CURRENT_BINARY_DIR}/example_map.csv)
set_tests_properties(example_sweep_map PROPERTIES
  PASS_REGULAR_EXPRESSION "^9 points over tool\\.L2 tool\\.L3, 9 ok\noperating window: [0-9] of 9 points feasible\n  tool\\.L2 = 0\\.[0-9]+: [0-3]/3 feasible[^\n]*\n  tool\\.L2 = 0\\.[0-9]+: [0-3]/3 feasible[^\n]*\n  tool\\.L2 = 0\\.[0-9]+: [0-3]/3 feasible[^\n]*\n$")

add_test(NAME example_uq_design COMMAND example_uq_design ${P}/robust-min-overcut.ini 6)
set_tests_properties(example_uq_design PROPERTIES
  PASS_REGULAR_EXPRESSION "^6 samples of damping\\.torsional damping\\.lateral, 0 failed\novercut_mm: nominal [0-9.]+, mean [0-9.]+, p10 [0-9.]+, p90 [0-9.]+\n  overcut_mm\\.p90 +[0-9.]+\n")

# a one-parameter, one-job calibration beside this file (seconds)
add_test(NAME example_calibrate_tool COMMAND example_calibrate_tool
  ${CMAKE_CURRENT_SOURCE_DIR}/calibrate-torsional.ini)
set_tests_properties(example_calibrate_tool PROPERTIES
  PASS_REGULAR_EXPRESSION "^converged after [0-9]+ iterations, [0-9]+ simulations\n  damping\\.torsional +1[0-9][0-9]\\.?[0-9]* \\+- ")

set_tests_properties(example_evaluate_design example_parameter_sweep example_nlopt_loop example_journal_best
  example_threads example_sweep_map example_uq_design example_calibrate_tool PROPERTIES LABELS example)
