# `hiersah bench` (cli/cmd_bench.c, analysis/bench_run.h): rows, JSON lines,
# bad options, and the optional Embree peer (its rows when HS_HAVE_EMBREE,
# else the install hint). No timing is asserted.
hs_test(test_bench ${CMAKE_CURRENT_LIST_DIR}/test_bench.c
  CASES bench_run_rows json_rows builders_option table bad_options peer_embree)
add_dependencies(test_bench hiersah hiersah-lean)
