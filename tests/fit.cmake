hs_test(test_fit ${CMAKE_CURRENT_LIST_DIR}/test_fit.c CASES linear_exact power_slope degenerate plot_png)
set_tests_properties(test_fit.plot_png PROPERTIES SKIP_RETURN_CODE 77)
