# BVHs made from the previous frame's (builders/bvh_temporal.c: bvh-refit,
# bvh-temporal) and the animation driver (analysis/anim.h, hiersah anim).
hs_test(anim ${CMAKE_CURRENT_LIST_DIR}/test_anim.c
  CASES refit_keeps_topology temporal_chain prev_refused driver cli_anim)
add_dependencies(anim hiersah)
