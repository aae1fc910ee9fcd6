# Benchmarks and timing programs: separate programs, not part of the default
# build (EXCLUDE_FROM_ALL, so ./test.sh and CI never compile them). Build
# them all with
#   cmake --build build --target bench
# or one by name (e.g. --target bench_kd). Times come from the lean module
# set (counters compiled out); a *_counted / *_counters twin links the
# counting set for work figures (same trees: compare the hashes).
#
# hs_bench(<exe> <source> <lean|counted>)
function(hs_bench exe src set)
  add_executable(${exe} EXCLUDE_FROM_ALL ${src})
  if(set STREQUAL "lean")
    target_link_libraries(${exe} PRIVATE ${HS_TOP_LIB_lean})
  else()
    target_link_libraries(${exe} PRIVATE ${HS_TOP_LIB})
  endif()
  # kd_trace_bench and bench_kd_hier use the tests' helper headers
  # (tests/refbuild.h, tests/kd_testlib.h).
  target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  set_target_properties(${exe} PROPERTIES LINKER_LANGUAGE CXX LABELS bench)
  add_dependencies(bench ${exe})
endfunction()

add_custom_target(bench)
hs_bench(bench_kd bench_kd.c lean)
hs_bench(kd_sort_bench kd_sort_bench.c lean)
hs_bench(kd_sort_bench_counted kd_sort_bench.c counted)
hs_bench(kd_trace_bench kd_trace_bench.c lean)
hs_bench(bench_kd_hier bench_kd_hier.c lean)
hs_bench(bench_kd_hier_counters bench_kd_hier.c counted)

# bench.kd is also a ctest with the label `bench`, which ./test.sh excludes
# (-LE bench). `ctest -L bench` first builds the bench target (bench.build,
# a fixture) and then runs it.
add_test(NAME bench.build COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target bench)
set_tests_properties(bench.build PROPERTIES LABELS bench FIXTURES_SETUP hs_bench_built TIMEOUT 3600)
add_test(NAME bench.kd COMMAND bench_kd)
set_tests_properties(bench.kd PROPERTIES LABELS bench TIMEOUT 3600 FIXTURES_REQUIRED hs_bench_built)
# Per-pixel comparison with Embree 3 robust (docs/formats.md "Per-pixel hits").
if(HS_HAVE_EMBREE)
  hs_bench(embree_hits embree_hits.c counted)
  target_link_libraries(embree_hits PRIVATE ${EMBREE_LIB})
endif()
