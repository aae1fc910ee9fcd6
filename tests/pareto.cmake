# Speed against error: the front rule, the configurations, a small run
# checked against its own records (tests/test_pareto.c).
hs_test(test_pareto ${CMAKE_CURRENT_LIST_DIR}/test_pareto.c
  CASES front_rule configs small_run bad_input)
add_dependencies(test_pareto hiersah hiersah-lean)
target_link_libraries(test_pareto PRIVATE hs_dep_jansson)
