# Benchmarks: separate programs linked against the lean module set (counters
# compiled out). Each is also a ctest with the label `bench`, which
# ./test.sh excludes (-LE bench); run them with `ctest -L bench` or directly.
add_executable(bench_kd bench_kd.c)
target_link_libraries(bench_kd PRIVATE ${HS_TOP_LIB_lean})
set_target_properties(bench_kd PROPERTIES LINKER_LANGUAGE CXX)
add_test(NAME bench.kd COMMAND bench_kd)
set_tests_properties(bench.kd PROPERTIES LABELS bench TIMEOUT 3600)
