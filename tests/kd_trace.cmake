# Traversal, watertight triangle test, camera rays, view tracing (builders/kd_trace.h).
hs_test(kd_trace ${CMAKE_CURRENT_LIST_DIR}/test_kd_trace.c
  CASES tri_basic tri_degenerate tri_exact_edges tie_across_nodes random_vs_brute box_watertight axis_parallel
        negative_zero split_planes flat_scene segments_and_misses hard_geometry plane_ties camera
        view_repeatable lazy_equals_eager empty_scene)
# Timing program (not a test): see the comment at the top of
# kd_trace_bench.c. Links the lean module set (counters compiled out).
add_executable(kd_trace_bench ${CMAKE_CURRENT_LIST_DIR}/kd_trace_bench.c)
target_link_libraries(kd_trace_bench PRIVATE ${HS_TOP_LIB_lean})
set_target_properties(kd_trace_bench PROPERTIES LINKER_LANGUAGE CXX)
