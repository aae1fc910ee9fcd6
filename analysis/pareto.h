/* analysis/pareto.h: speed against error over builder configurations on
 * one scene (issue 13 item 2): for each configuration (a registered
 * builder, any structure, with a cut size a and scan samples where it
 * reads them) the build time (lean program, or this build's), the counted
 * work, C_SAM and the measured ray cost (nodes + triangles per primary ray
 * on one view), the errors of the last two relative to the reference tree
 * of the same structure on the same scene, and the Pareto fronts.
 *
 * Reference tree: sort-clip for k-d trees (exact SAH with perfect splits:
 * the best tree the project builds), bvh-sweep for BVHs, when registered;
 * else the configuration of that structure with the lowest C_SAM (the
 * result says which). Errors are signed: (C_SAM - C_SAM_ref) / C_SAM_ref
 * and (cost - cost_ref) / cost_ref; negative means better than the
 * reference (from-hierarchy trees often are, on ray cost).
 * Fronts: a configuration is on the time front when no other has build
 * time <= and C_SAM error <= with one of them strictly smaller; the work
 * front likewise with counted work. Fronts are taken over all
 * configurations of all structures (the errors are relative, so they
 * compare).
 * Ownership: hs_pareto owns its configuration array (hs_pareto_free);
 * builders are registry entries (static); strings are borrowed for the
 * life of the result. Thread-safety: reentrant. Complexity: one build and
 * one trace per configuration; fronts O(m^2) (m is at most a few hundred). */
#ifndef HS_PARETO_H
#define HS_PARETO_H

#include <stdio.h>

#include "builders/accel.h"
#include "builders/view_trace.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HS_PARETO_SCHEMA "hiersah-pareto/1"

typedef struct hs_pareto_cfg {
    const hs_accel_builder *b;
    hs_accel_params p;
    unsigned a, samples; /* the values used; 0 when the builder does not read it */
    int is_default;      /* the configuration `hiersah build` uses without options */
    int is_reference;    /* the reference of its structure */
    /* measured */
    double work;          /* hs_counters_work of the counting build */
    double count_build_s; /* this program's build time */
    double build_s;       /* the time used: lean (fastest of the repeats) or count_build_s */
    double c_sam;         /* own SAH set */
    double cost_per_ray;  /* nodes + triangles per primary ray on the view */
    uint64_t nodes, leaves, refs;
    /* derived (hs_pareto_finish) */
    double csam_err, ray_err; /* relative to the reference, signed */
    int front_time, front_work;
} hs_pareto_cfg;

typedef struct hs_pareto {
    const char *scene; /* family name or file */
    uint32_t n;        /* primitives */
    const char *view;
    uint32_t w, h;
    int lean; /* 1: build_s from hiersah-lean */
    hs_pareto_cfg *c;
    size_t m;
    const hs_pareto_cfg *ref[2]; /* k-d, BVH reference (NULL: none) */
    int ref_fallback[2];         /* 1: lowest C_SAM, the named reference is not registered */
} hs_pareto;

/* The configurations: every builder of builders[0..nb) crossed with
 * a[0..na) when it reads a and samples[0..ns) when it reads samples (its
 * default when the list is empty); then the reference builder of every
 * structure present (if registered and not listed) and the default
 * configuration (def with params defp) if not already there. Fills p->c,
 * p->m (p's other fields are left to the caller). HS_ERR_INPUT for no
 * builder. */
hs_status hs_pareto_configs(hs_pareto *p, const hs_accel_builder *const *builders, size_t nb,
                            const unsigned *a, size_t na, const unsigned *samples, size_t ns,
                            const hs_accel_builder *def, const hs_accel_params *defp, hs_err *err);

/* Counting build of configuration c over h, its C_SAM and its ray cost on
 * view v at w x hh (threads tracing threads). */
hs_status hs_pareto_measure(hs_pareto_cfg *c, const hs_hier *h, const hs_view *v, uint32_t w,
                            uint32_t hh, unsigned threads, hs_err *err);
/* Fastest of `repeats` builds of c (no counters, no trace): seconds. */
hs_status hs_pareto_time(const hs_pareto_cfg *c, const hs_hier *h, unsigned repeats, double *secs,
                         hs_err *err);

/* References, errors and fronts from the measured configurations. */
void hs_pareto_finish(hs_pareto *p);

/* Marks on[i] = 1 for the points of (x[i], y[i]) that no other point
 * dominates (both <=, one <); both coordinates are minimised. Non-finite
 * points are never on the front. O(m^2). */
void hs_pareto_front(const double *x, const double *y, size_t m, int *on);

/* A short label: "hier-scan a=50 s=32". */
void hs_pareto_label(const hs_pareto_cfg *c, char *buf, size_t cap);
/* Its key (sweep-style; merge joins pareto records by it). */
void hs_pareto_key(const hs_pareto *p, const hs_pareto_cfg *c, char *buf, size_t cap);

/* One JSON object per configuration and line (schema hiersah-pareto/1). */
void hs_pareto_jsonl(const hs_pareto *p, FILE *f);
/* The table for people, then the fronts and the default configuration's
 * place (on the front, or which configuration dominates it). */
void hs_pareto_print(const hs_pareto *p, FILE *f);
/* Two plots (time and work against C_SAM error) as SVG, fronts joined. */
void hs_pareto_svg(const hs_pareto *p, int which /* 0 time, 1 work */, int standalone, FILE *f);

/* The y range of a front plot of the errors y[0..m) (percent): when some
 * exceed 50%, [min, max of those that do not], so that a far-off
 * baseline (median: +345%) does not flatten the front; else lo = hi = 0
 * (automatic). */
void hs_pareto_plot_range(const double *y, size_t m, double *lo, double *hi);

void hs_pareto_free(hs_pareto *p);

#ifdef __cplusplus
}
#endif
#endif
