hs_test(test_outfile ${CMAKE_CURRENT_LIST_DIR}/test_outfile.c
  CASES regular_replaced abort_removes_temp readonly_refused devnull_written_through
        devfull_reports_error fifo_written_through dash_is_stdout symlink_followed
        directory_refused sigterm_removes_temp sigint_removes_temp ignored_signal_kept
        registry_limits cli_devnull cli_sigterm cli_fifo cli_stdout cli_directory)
add_dependencies(test_outfile hiersah)
set_tests_properties(test_outfile.readonly_refused test_outfile.devfull_reports_error
  test_outfile.cli_sigterm
  PROPERTIES SKIP_RETURN_CODE 77)
