# Traversal, watertight triangle test, camera rays, view tracing (builders/kd_trace.h).
hs_test(kd_trace ${CMAKE_CURRENT_LIST_DIR}/test_kd_trace.c
  CASES tri_basic tri_degenerate tri_exact_edges tie_across_nodes random_vs_brute box_watertight axis_parallel
        negative_zero split_planes flat_scene segments_and_misses hard_geometry plane_ties camera
        view_repeatable lazy_equals_eager empty_scene)
