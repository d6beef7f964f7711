pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)

# One cmocka executable per concern; unit tests may include src/internal
# headers to reach model pieces that are not API.
function(sidetrack_test name)
  add_executable(${name} ${name}.c)
  target_compile_options(${name} PRIVATE ${SIDETRACK_WARNINGS})
  target_include_directories(${name} PRIVATE ${SIDETRACK_PRIVATE_INCLUDES})
  target_link_libraries(${name} PRIVATE libsidetrack PkgConfig::CMOCKA m)
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "CMOCKA_MESSAGE_OUTPUT=stdout")
endfunction()

sidetrack_test(test_stiffness)
sidetrack_test(test_beam)
sidetrack_test(test_window)
sidetrack_test(test_energy)
sidetrack_test(test_convergence)
sidetrack_test(test_problem)
sidetrack_test(test_output)
sidetrack_test(test_journal)
target_link_libraries(test_journal PRIVATE PkgConfig::SQLITE3)
sidetrack_test(test_optimise)
sidetrack_test(test_pareto)
sidetrack_test(test_verify)
sidetrack_test(test_batch)
sidetrack_test(test_physics)
sidetrack_test(test_baseline)
sidetrack_test(test_sensitivity)
sidetrack_test(test_uq)
sidetrack_test(test_calibrate)
sidetrack_test(test_opt_ranks)
sidetrack_test(test_milling)
target_link_libraries(test_calibrate PRIVATE PkgConfig::GSL)

# Command-line behaviour: exit statuses, messages, no partial output.
add_test(NAME cli_errors
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_simulate
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_simulate.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_optimise COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_optimise.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME bad_inputs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME crash_safety COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/crash_safety.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME reproducibility COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reproducibility.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME step_budget COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/step_budget.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_robust_mpi
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_robust_mpi.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_pareto
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_pareto.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME memory_flat
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/memory_flat.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME shipped_results
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/shipped_results.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_conventions
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_conventions.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_documented
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_documented.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_hostile
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_hostile.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_sweep
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_sweep.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
add_test(NAME cli_uq
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_uq.sh $<TARGET_FILE:sidetrack> ${PROJECT_SOURCE_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
