hs_test(test_cli ${CMAKE_CURRENT_LIST_DIR}/test_cli.c
  CASES help_and_version usage_errors gen_info_roundtrip bad_corpus no_partial_output
        build_validate_all trace_render lazy_expand_all table1_small sweep_small)
add_dependencies(test_cli hiersah hiersah-lean)
