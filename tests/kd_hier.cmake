set(HS_KD_HIER_CASES valid_fifo valid_area valid_scan_fifo valid_scan_area
    valid_conference valid_grouped valid_hard random_hierarchy allowance
    lazy_equals_eager locality sorted_order quality empty_scene
    tiny_and_duplicates bad_params)
hs_test(test_kd_hier ${CMAKE_CURRENT_LIST_DIR}/test_kd_hier.c CASES ${HS_KD_HIER_CASES})

# Timing program (not a test): make bench_kd_hier; see its header.
add_executable(bench_kd_hier EXCLUDE_FROM_ALL ${CMAKE_CURRENT_LIST_DIR}/bench_kd_hier.c)
target_link_libraries(bench_kd_hier PRIVATE ${HS_TOP_LIB})
set_target_properties(bench_kd_hier PROPERTIES LINKER_LANGUAGE CXX)
