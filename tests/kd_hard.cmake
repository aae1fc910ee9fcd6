# The k-d builders on the hard build cases of issue 11 (tests/test_kd_hard.c).
hs_test(test_kd_hard ${CMAKE_CURRENT_LIST_DIR}/test_kd_hard.c CASES
    coplanar_flat coplanar_thick coplanar_default_cap coplanar_rule_off coplanar_clip_work coplanar_median chain_1k
    chain_20k)
