/* builders/kd_accel.h: k-d trees as hs_accel (builders/accel.h). Private to
 * builders/: a k-d builder's registry entry points its impl at an
 * hs__kd_accel_impl and its defaults and build at the functions below, so
 * that a new split method (builders/kd_build.h) becomes a registered
 * builder with one entry (docs/builders.md).
 * Ownership, thread-safety: those of kdtree.h; the hs_accel owns the tree. */
#ifndef HS_KD_ACCEL_H
#define HS_KD_ACCEL_H

#include "accel.h"
#include "kd_build.h"

typedef struct hs__kd_accel_impl {
    hs_kd_method method;  /* params.method of the tree (for its ops when ops is NULL) */
    const hs_kd_ops *ops; /* NULL: the method's own; else built by hs__kd_build_ops */
} hs__kd_accel_impl;

/* hs_accel_builder.defaults and .build of every k-d builder. */
void hs__kd_accel_defaults(const hs_accel_builder *b, hs_accel_params *p);
hs_status hs__kd_accel_build(const hs_accel_builder *b, const hs_hier *h, const hs_accel_params *p,
                             hs_counters *c, hs_accel **out, hs_err *err);

/* The options every k-d builder reads. */
#define HS__KD_OPTS_COMMON (HS_AOPT_SAH | HS_AOPT_MAX_DEPTH | HS_AOPT_LAZY)

#endif
