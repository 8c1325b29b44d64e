# Tests of the firmware binaries themselves (tandem-sim; tandem in case `production`): arguments,
# exit codes, messages, summary JSON, signals.
# One ctest per case so a failure names what broke.
set(_cases help no_args missing_config bad_duration bad_mode bad_seed unknown_option bad_task
    check_ok check_bad production run_summary leader_trial leader_trial_bad sigint sigterm realtime
    ctl sd_notify watchdog_device)
foreach(_c ${_cases})
  add_test(NAME cli_${_c}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:tandem-sim> ${_c}
                   $<TARGET_FILE:tandem>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${_c} PROPERTIES LABELS "cli" TIMEOUT 120)
endforeach()

# tools/sweep.sh and `tandem-lab aggregate` on hand-made eval outputs: exact mean and sd,
# resuming an interrupted sweep, the errors, the tables put into a document
# (tests/cli/sweep_test.sh).
if(TARGET tandem-lab)
  foreach(_c aggregate_exact resume errors results_tables)
    add_test(NAME sweep_${_c}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.sh $<TARGET_FILE:tandem-lab> ${_c}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(sweep_${_c} PROPERTIES LABELS "cli" TIMEOUT 180)
  endforeach()
endif()

# The report scripts behind docs/results.md's spreads (tools/*_spread.sh) and the tables of
# tools/compare_modes.sh on hand-made inputs with exactly known mean and sd, and their errors
# (tests/cli/spread_test.sh).
foreach(_c eval_spread loro_spread stats_spread compare_spread compare_modes_table
           compare_predictors_table)
  add_test(NAME spread_${_c}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/spread_test.sh ${_c}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(spread_${_c} PROPERTIES LABELS "cli" TIMEOUT 60)
endforeach()
