# Per-pixel hit files (analysis/hits.h) and `check hits`, judged against the
# exact oracle (proofs_check/claim_hits.h).
hs_test(test_hits ${CMAKE_CURRENT_LIST_DIR}/test_hits.c
  CASES round_trip malformed verdicts command)
