# Check result records, the human summary, JSON and JUnit XML
# (proofs_check/verdict.h).
hs_test(verdict ${CMAKE_CURRENT_LIST_DIR}/test_verdict.c
  CASES exit_codes record_rules json_object junit_xml junit_file human_summary)
