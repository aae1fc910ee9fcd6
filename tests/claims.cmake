# Complexity-claim checks: check linear (Observation 2) and check lazy
# (Observation 3), proofs_check/claim_linear.h, claim_lazy.h. Label
# `claims`: the rules on synthetic series, measured positive and negative
# controls on small courtyard scenes, and the command end to end.
hs_test(claims ${CMAKE_CURRENT_LIST_DIR}/test_claims.c
  CASES linear_rules linear_undecided lazy_rules from_hierarchy linear_hier_scan_holds
        linear_sort_fails linear_occluded_holds lazy_hier_scan_holds lazy_sort_fails
        lazy_scan_fails cli_claims
  LABELS claims)
add_dependencies(claims hiersah)
# Observation 1 and its assumptions (check assumptions, check quality,
# check all): proofs_check/claim_assumptions.h, claim_quality.h.
hs_test(claims2 ${CMAKE_CURRENT_LIST_DIR}/test_claims2.c
  CASES quality_rules courtyard_holds random_fails cli_obs1
  LABELS claims)
add_dependencies(claims2 hiersah)
# The cut of the from-hierarchy build (check cut): proofs_check/claim_cut.h
# replaying the build record of builders/build_record.h.
hs_test(claim_cut ${CMAKE_CURRENT_LIST_DIR}/test_claim_cut.c
  CASES replay_rules record_complete holds_families overshoot_fails cli_cut
  LABELS claims)
add_dependencies(claim_cut hiersah)
