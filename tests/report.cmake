# `hiersah report DIR`: a self-contained page with the expected tables and
# plots; bad input (tests/test_report.c).
hs_test(test_report ${CMAKE_CURRENT_LIST_DIR}/test_report.c CASES page bad_input)
add_dependencies(test_report hiersah hiersah-lean)
