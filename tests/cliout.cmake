# What every verb prints and where: the progress meter under a
# pseudo-terminal (forkpty), --quiet, redirected stderr; --json on every
# verb parsed with jansson; --help lists --json and --quiet
# (tests/test_cliout.c).
hs_test(test_cliout ${CMAKE_CURRENT_LIST_DIR}/test_cliout.c
  CASES progress_pty quiet_and_redirected json_every_verb help_lists_options step_format
        ticker_redraws)
add_dependencies(test_cliout hiersah hiersah-lean)
target_link_libraries(test_cliout PRIVATE hs_dep_jansson util)
