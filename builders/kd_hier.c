/* builders/kd_hier.c: SCAFFOLD, replaced by the real method (not landed like this). */
#include "kd_build.h"
static hs_status init(hs_kd_tree *t, hs_counters *c, void **ctx, void **root, hs_err *err) { (void)t; (void)c; *ctx = NULL; *root = NULL; return hs_fail(err, HS_ERR_INTERNAL, "method not implemented yet"); }
static hs_status decide(void *ctx, void *st, hs_aabb vox, unsigned depth, hs_counters *c, hs_kd_decision *out, hs_err *err) { (void)ctx; (void)st; (void)vox; (void)depth; (void)c; (void)out; return hs_fail(err, HS_ERR_INTERNAL, "no"); }
static void free_state(void *ctx, void *st) { (void)ctx; (void)st; }
static void fini(void *ctx) { (void)ctx; }
const hs_kd_ops hs__kd_hier_ops = {init, decide, free_state, fini};
const hs_kd_ops hs__kd_hier_scan_ops = {init, decide, free_state, fini};
