# The suite on a real single-node Slurm (slurm_cluster_test.sh: munged, slurmctld and slurmd of Debian's
# slurm-wlm and munge under a temporary folder, cluster.toml (the quick matrix's kinds of run at a quarter
# of its CPU time) as a 3-task job array and its dependent merge, checked against a single-machine run). Label "cluster", and "heavy" so that the optimized half of
# scripts/test.sh runs it with the optimized throwbench (`ctest --test-dir build/release -L cluster` alone).
# Needs root; it fails, never skips, where the daemons cannot start.
if(THROWBENCH_HEAVY_TESTS)
  add_test(NAME cluster.slurm_array_and_merge
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster_test.sh $<TARGET_FILE:throwbench> ${CMAKE_CURRENT_SOURCE_DIR}/cluster.toml
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # COST: started first among the heavy tests, as the longest of them.
  set_tests_properties(cluster.slurm_array_and_merge PROPERTIES LABELS "cluster;heavy" TIMEOUT 900 COST 10000)
endif()
