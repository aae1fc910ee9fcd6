# The hs_accel interface and the builder registry (builders/accel.h): every
# registered builder through hs_accel alone, a non-k-d structure, views
# from bounds (scenes/views.h).
hs_test(test_accel ${CMAKE_CURRENT_LIST_DIR}/test_accel.c
  CASES registry courtyard conference hard random_family median_example
        neutral_structure views_from_bounds)
