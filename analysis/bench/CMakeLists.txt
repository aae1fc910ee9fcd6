# Micro-benchmarks and timing programs: separate programs, not part of the
# default build (EXCLUDE_FROM_ALL, so ./test.sh and CI never compile them).
# The side-by-side bench of every builder (and Embree) is the verb
# `hiersah bench` (cli/cmd_bench.c); these time one phase each. Build them
# all with
#   cmake --build build --target bench
# or one by name (e.g. --target kd_sort_bench). Times come from the lean module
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
hs_bench(kd_sort_bench kd_sort_bench.c lean)
hs_bench(kd_sort_bench_counted kd_sort_bench.c counted)
hs_bench(kd_trace_bench kd_trace_bench.c lean)
hs_bench(bench_kd_hier bench_kd_hier.c lean)
hs_bench(bench_kd_hier_counters bench_kd_hier.c counted)

# bench.courtyard and bench.conference run the verb at 10^6 triangles (with
# the Embree rows when Embree is compiled in) as ctests with the label
# `bench`, which ./test.sh excludes (-LE bench). `ctest -L bench` first
# builds the bench target (bench.build, a fixture).
add_test(NAME bench.build COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target bench)
set_tests_properties(bench.build PROPERTIES LABELS bench FIXTURES_SETUP hs_bench_built TIMEOUT 3600)
if(HS_HAVE_EMBREE)
  set(HS_BENCH_PEER --peer embree)
endif()
foreach(fam courtyard conference)
  add_test(NAME bench.${fam} COMMAND hiersah bench ${fam} --n 1000000 ${HS_BENCH_PEER})
  set_tests_properties(bench.${fam} PROPERTIES LABELS bench TIMEOUT 3600
                       FIXTURES_REQUIRED hs_bench_built)
endforeach()
# Per-pixel comparison with Embree 3 robust (docs/formats.md "Per-pixel hits").
if(HS_HAVE_EMBREE)
  hs_bench(embree_hits embree_hits.c counted)
  target_link_libraries(embree_hits PRIVATE hs_dep_embree)
endif()
