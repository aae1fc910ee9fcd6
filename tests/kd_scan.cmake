hs_test(test_kd_scan ${CMAKE_CURRENT_LIST_DIR}/test_kd_scan.c
  CASES sweep_bruteforce order_independent scan_vs_sweep scan_linear scan_finds_flat_sheet face_candidates thin_bruteforce thin_slab face_nesting
        scan_small_is_sweep event_keys event_merge valid_soup valid_courtyard valid_hard
        lazy_equals_eager empty_scene quality_vs_exact)
