/* tests/kd_sort_lean.c: a second copy of the sort / sort-clip split methods
 * and of the SAH engine they use, compiled with the work counters compiled
 * out (HS_ENABLE_COUNTERS = 0, as in a lean timing build), under other
 * names, so that test_kd_sort can check in one program that counting does
 * not change the tree. */
#undef HS_ENABLE_COUNTERS
#define HS_ENABLE_COUNTERS 0
#define hs__kd_sort_ops hs_test_lean_sort_ops
#define hs__kd_sort_clip_ops hs_test_lean_sort_clip_ops
#define hs__kd_refs hs_test_lean_refs
#define hs__kd_opts hs_test_lean_opts
#define hs_sah_scratch_new hs_test_lean_scratch_new
#define hs_sah_scratch_free hs_test_lean_scratch_free
#define hs_sah_scratch_trim hs_test_lean_scratch_trim
#define hs__sah_grow hs_test_lean_grow
#define hs_split_none hs_test_lean_split_none
#define hs_sah_rules_default hs_test_lean_rules_default
#define hs_sah_sort hs_test_lean_sort
#define hs_sah_merge hs_test_lean_merge
#define hs__sah_sweep_axis hs_test_lean_sweep_axis
#define hs_sah_sweep3 hs_test_lean_sweep3
#define hs__sah_box_events hs_test_lean_box_events
#define hs_sah_sweep hs_test_lean_sweep
#include "builders/kd_sort.c"
#include "builders/sah_sort.c"
#include "builders/sah_sweep.c"
