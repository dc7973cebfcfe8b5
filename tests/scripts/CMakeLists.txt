# The measurement scripts of scripts/ run on the optimized throwbench (label "heavy", so the optimized half of
# scripts/test.sh runs them): solve_ratio_test.sh, scripts/solve_ratio.sh at two goals with one binary as both builds.
if(THROWBENCH_HEAVY_TESTS)
  add_test(NAME scripts.solve_ratio_goals
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/solve_ratio_test.sh $<TARGET_FILE:throwbench>
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scripts.solve_ratio_goals PROPERTIES LABELS "scripts;heavy" TIMEOUT 300)
endif()
