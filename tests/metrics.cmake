# Tree metrics (C_SAM, q, shape, ray cost), JSON, PNG render and heatmap
# (analysis/metrics.h, analysis/image.h).
hs_test(metrics ${CMAKE_CURRENT_LIST_DIR}/test_metrics.c
  CASES csam_one_split q_leaf_only csam_recursive q_order_families hier_q_balanced_random lazy_partial ray_metrics
        json_output png_images colormap heatmap_constant)
