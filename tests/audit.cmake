# The scene-graph audit (analysis/audit.h, `hiersah audit`, docs/audit.md).
hs_test(audit ${CMAKE_CURRENT_LIST_DIR}/test_audit.c
  CASES good_families random_fails flattened_measured flattened_fails flatten_modes wide_spatial_passes
        bad_node_named verdict_agrees_families
        duplicates_exact mesh_group_fix sample_valid command)
