hs_test(test_cli ${CMAKE_CURRENT_LIST_DIR}/test_cli.c
  CASES help_and_version usage_errors gen_info_roundtrip bad_corpus no_partial_output
        build_validate_all trace_render lazy_expand_all table1_small sweep_small families_validate
        dump_triangles_needs_dump number_forms gen_extensions)
add_dependencies(test_cli hiersah hiersah-lean)
target_compile_definitions(test_cli PRIVATE HS_REPO_ROOT="${CMAKE_SOURCE_DIR}")
set_tests_properties(test_cli.families_validate PROPERTIES SKIP_RETURN_CODE 77)
