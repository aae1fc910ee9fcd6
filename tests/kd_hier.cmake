set(HS_KD_HIER_CASES valid_fifo valid_area valid_scan_fifo valid_scan_area
    valid_conference valid_grouped valid_hard random_hierarchy allowance
    lazy_equals_eager locality sorted_order quality generated unbounded_cut_is_sort empty_scene
    tiny_and_duplicates bad_params net_random_family net_spanning
    net_lazy_equals_eager net_unused_on_good_scenes expand_failure)
hs_test(test_kd_hier ${CMAKE_CURRENT_LIST_DIR}/test_kd_hier.c CASES ${HS_KD_HIER_CASES})

# Timing program (not a test; see its header): bench_kd_hier links the lean
# libraries (counters compiled out) for times, bench_kd_hier_counters the
# counting ones for work figures. Built on demand: make bench_kd_hier.
foreach(v "" "_counters")
  add_executable(bench_kd_hier${v} EXCLUDE_FROM_ALL ${CMAKE_CURRENT_LIST_DIR}/bench_kd_hier.c)
  if(v STREQUAL "")
    target_link_libraries(bench_kd_hier${v} PRIVATE ${HS_TOP_LIB_lean})
  else()
    target_link_libraries(bench_kd_hier${v} PRIVATE ${HS_TOP_LIB})
  endif()
  set_target_properties(bench_kd_hier${v} PROPERTIES LINKER_LANGUAGE CXX)
endforeach()
