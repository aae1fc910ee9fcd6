hs_test(test_fit ${CMAKE_CURRENT_LIST_DIR}/test_fit.c CASES linear_exact power_slope degenerate
  classes_exact classes_noisy nlogn_one_decade intercept_29n const_noise5 n_vs_nlogn_two_decades
  few_points bad_input exponent_bootstrap doubling per_n lazy_two_variables determinism_json
  real_sweeps t_quantiles plot_png)
set_tests_properties(test_fit.plot_png PROPERTIES SKIP_RETURN_CODE 77)
