set(HS_KD_HIER_CASES valid_fifo valid_area valid_scan_fifo valid_scan_area
    valid_conference valid_grouped valid_hard random_hierarchy allowance
    lazy_equals_eager locality sorted_order quality generated unbounded_cut_is_sort empty_scene
    tiny_and_duplicates bad_params net_random_family net_spanning
    net_lazy_equals_eager net_unused_on_good_scenes expand_failure)
hs_test(test_kd_hier ${CMAKE_CURRENT_LIST_DIR}/test_kd_hier.c CASES ${HS_KD_HIER_CASES})
