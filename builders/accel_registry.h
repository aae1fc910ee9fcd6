/* builders/accel_registry.h: the builder registry's list, one line per
 * builder in the order listings show them, and the declarations of its
 * entries. accel.c makes the registry from it; each entry is defined in
 * the builder's own file, which includes this header so that its
 * definition has a previous declaration. */
#ifndef HS_ACCEL_REGISTRY_H
#define HS_ACCEL_REGISTRY_H

#include "accel.h"

#define HS_ACCEL_BUILDERS(X)                                   \
    X(hs__kd_sort_builder)       /* builders/kd_accel.c */     \
    X(hs__kd_sort_clip_builder)  /* builders/kd_accel.c */     \
    X(hs__kd_scan_builder)       /* builders/kd_accel.c */     \
    X(hs__kd_hier_builder)       /* builders/kd_accel.c */     \
    X(hs__kd_hier_scan_builder)  /* builders/kd_accel.c */     \
    X(hs__kd_median_builder)     /* builders/kd_median.c */    \
    X(hs__bvh_sweep_builder)     /* builders/bvh_sweep.c */    \
    X(hs__bvh_binned_builder)    /* builders/bvh_cut.c */      \
    X(hs__bvh_hier_builder)      /* builders/bvh_cut.c */      \
    X(hs__bvh_instanced_builder) /* builders/bvh_inst.c */     \
    X(hs__bvh4_binned_builder)   /* builders/bvh4.c */         \
    X(hs__bvh_refit_builder)     /* builders/bvh_temporal.c */ \
    X(hs__bvh_temporal_builder)  /* builders/bvh_temporal.c */

#define HS__ACCEL_DECLARE(b) extern const hs_accel_builder b;
HS_ACCEL_BUILDERS(HS__ACCEL_DECLARE)
#undef HS__ACCEL_DECLARE

#endif
