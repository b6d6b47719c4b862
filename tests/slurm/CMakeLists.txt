# The SLURM engine on a real one-host cluster (tools/slurm-local.sh): root
# and Debian's slurmctld, slurmd, munge; skipped (77) without them.
add_test(NAME slurm.EndToEndOnAOneHostCluster
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_e2e.sh $<TARGET_FILE:ibrflow> ${IBRFLOW_TEST_PLUGIN_DIR}
    ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm.EndToEndOnAOneHostCluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)

# tools/makespan.sh (the 10/100-host estimate) on a schedule worked out by hand.
add_test(NAME slurm.MakespanOfAHandWorkedSchedule
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/makespan_test.sh ${PROJECT_SOURCE_DIR})
