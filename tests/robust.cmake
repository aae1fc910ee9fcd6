# The hard-case suite and the exact triangle test (proofs_check/robust.h,
# builders/ray.h, builders/ray_exact.h).
hs_test(test_robust ${CMAKE_CURRENT_LIST_DIR}/test_robust.c
  CASES degenerate_never_hit slivers_exact far_coordinates oracle_small_dir expansion_signs
        hard_family_excused suite_small cli_robust cli_camera_hits)
