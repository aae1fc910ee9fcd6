# The experiment modules (analysis/table1.h, sweep.h) and the
# lean-child timing protocol (analysis/leanrun.h); lean_child runs the real
# hiersah-lean.
hs_test(test_experiment ${CMAKE_CURRENT_LIST_DIR}/test_experiment.c
  CASES table1_cells table1_ratios table1_json sweep_n sweep_n_lazy sweep_v sweep_bad
        lean_parse lean_malformed lean_child)
target_compile_definitions(test_experiment PRIVATE HS_HIERSAH_LEAN_EXE="$<TARGET_FILE:hiersah-lean>")
add_dependencies(test_experiment hiersah-lean)
