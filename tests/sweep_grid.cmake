# The generic sweep, its jobs (GNU parallel, Slurm), merge, the progress
# meter (tests/test_sweep_grid.c). sweep_grid.parallel_jobs is skipped
# (77) without GNU parallel (Debian package parallel).
hs_test(test_sweep_grid ${CMAKE_CURRENT_LIST_DIR}/test_sweep_grid.c
  CASES legacy_json cells_keys progress_format resume parallel_jobs slurm_script merge_errors bad_options)
add_dependencies(test_sweep_grid hiersah hiersah-lean)
target_link_libraries(test_sweep_grid PRIVATE hs_dep_jansson)
set_tests_properties(test_sweep_grid.parallel_jobs PROPERTIES SKIP_RETURN_CODE 77)
