/* tests/kd_sort_lean.c: a second copy of the sort / sort-clip split methods
 * compiled with the work counters compiled out (HS_ENABLE_COUNTERS = 0, as
 * in a lean timing build), under other names, so that test_kd_sort can
 * check in one program that counting does not change the tree. */
#undef HS_ENABLE_COUNTERS
#define HS_ENABLE_COUNTERS 0
#define hs__kd_sort_ops hs_test_lean_sort_ops
#define hs__kd_sort_clip_ops hs_test_lean_sort_clip_ops
#define hs__kd_refs hs_test_lean_refs
#include "builders/kd_sort.c"
