hs_test(test_kd_sort ${CMAKE_CURRENT_LIST_DIR}/test_kd_sort.c
  CASES random_small random_large grid flat_planes duplicates slivers one_triangle
        empty huge_offset depth_cap sah_exact sah_exact_faces ground_cut clip_better lean_identical bad_input
        first_hit first_hit_planes city_walls clip_walls exact_signs thin_wall city_bounded)
# A copy of the split methods compiled with counters off (lean_identical).
target_sources(test_kd_sort PRIVATE ${CMAKE_CURRENT_LIST_DIR}/kd_sort_lean.c)
