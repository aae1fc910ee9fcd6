/* builders/kd_median.c: `median`, the example builder of docs/builders.md.
 * A k-d tree split at the median triangle centroid on the voxel's longest
 * axis (no SAH), leaves of at most 4 references; primitives are referenced
 * by bounds (builders/kdtree.h node convention). A split method of
 * builders/kd_build.h, so eager, lazy and expand-all come from the k-d
 * driver, and hs_accel from kd_accel.h. O(n log n) (a linear selection per
 * node).
 *
 * With no cost model, one bound on duplication: a split where more than
 * half of the primitives straddle the plane multiplies the references by
 * (below + above) / n, and the product of those factors along a path may
 * not pass MAX_DUP (a leaf instead). Without it a layer of overlapping
 * coplanar triangles (every point under ~8% of them) grows the tree
 * complete to the depth cap: 5,000 of them 1e-3 thick, 3.1 G references;
 * with it 39 per triangle, while C_SAM moves -0.6%..+0.6% on the eleven
 * generated families at 50k (README "Hard build cases"). */
#include <stddef.h>
#include <stdlib.h>

#include "accel_registry.h"
#include "kd_accel.h"

#define MAX_DUP 64.0

typedef struct mstate {
    double dup; /* product of the straddling splits' (below + above) / n above */
    uint32_t n, id[];
} mstate; /* one node's primitives */

static mstate *mnew(uint32_t n) {
    mstate *s = malloc(sizeof *s + (size_t)n * sizeof(uint32_t));
    if (s) s->n = 0, s->dup = 1;
    return s;
}
static int cmpf(const void *a, const void *b) {
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}
/* The k-th smallest of v[0..n) (v reordered): Hoare partitions about the
 * middle element, the rest sorted after 64 of them (an adversarial order);
 * *reads += the elements each pass reads. */
static float kth(float *v, uint32_t n, uint32_t k, uint64_t *reads) {
    ptrdiff_t lo = 0, hi = (ptrdiff_t)n - 1;
    for (int pass = 0; lo < hi; pass++) {
        *reads += (uint64_t)(hi - lo + 1);
        if (pass == 64) {
            qsort(v + lo, (size_t)(hi - lo + 1), sizeof *v, cmpf);
            break;
        }
        float p = v[lo + (hi - lo) / 2], x;
        ptrdiff_t i = lo - 1, j = hi + 1;
        for (;;) {
            while (v[++i] < p) {
            }
            while (v[--j] > p) {
            }
            if (i >= j) break;
            x = v[i], v[i] = v[j], v[j] = x;
        }
        if ((ptrdiff_t)k <= j)
            hi = j;
        else
            lo = j + 1;
    }
    return v[k];
}

static hs_status m_init(hs_kd_tree *t, hs_counters *c, void **ctx, void **root, hs_err *err) {
    mstate *s = mnew(t->hier->ntris);
    if (!s) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    for (uint32_t i = 0; i < t->hier->ntris; i++) s->id[s->n++] = i;
    HS_COUNT(c, prims_touched, s->n);
    *ctx = t;
    *root = s;
    return HS_OK;
}

static hs_status m_decide(void *ctx, void *st, hs_aabb vox, unsigned depth, hs_counters *c,
                          hs_kd_decision *out, hs_err *err) {
    hs_kd_tree *t = ctx;
    mstate *s = st, *b = NULL, *a = NULL;
    hs_vec3 d = {vox.hi.x - vox.lo.x, vox.hi.y - vox.lo.y, vox.hi.z - vox.lo.z};
    int k = d.x >= d.y ? (d.x >= d.z ? 0 : 2) : (d.y >= d.z ? 1 : 2);
    float lo = hs_vget(vox.lo, k), hi = hs_vget(vox.hi, k), pos = lo;
    if (s->n > 4 && depth < t->params.max_depth) {
        float *cen = malloc(s->n * sizeof *cen);
        b = mnew(s->n), a = mnew(s->n);
        if (!cen || !b || !a) {
            free(cen), free(b), free(a);
            return hs_fail(err, HS_ERR_NOMEM, "out of memory");
        }
        for (uint32_t i = 0; i < s->n; i++) {
            const hs_tri *tr = &t->hier->tris[s->id[i]];
            cen[i] = (hs_vget(tr->v[0], k) + hs_vget(tr->v[1], k) + hs_vget(tr->v[2], k)) / 3;
        }
        uint64_t reads = 0;
        pos = kth(cen, s->n, s->n / 2, &reads);
        free(cen);
        if (!(pos > lo && pos < hi)) pos = 0.5f * (lo + hi); /* strictly inside */
        for (uint32_t i = 0; pos > lo && pos < hi && i < s->n; i++) {
            hs_aabb bb = hs_tri_bounds(&t->hier->tris[s->id[i]]);
            float l = hs_vget(bb.lo, k), h = hs_vget(bb.hi, k);
            if (l < pos || h == pos) b->id[b->n++] = s->id[i]; /* in-plane: below */
            if (h > pos) a->id[a->n++] = s->id[i];
        }
        HS_COUNT(c, candidates, 1);
        HS_COUNT(c, events, reads);
        HS_COUNT(c, sift, s->n);
    }
    if (b) { /* a straddling split spends from the path's budget */
        double f = ((double)b->n + a->n) / s->n;
        b->dup = a->dup = 2 * ((size_t)b->n + a->n - s->n) > s->n ? s->dup * f : s->dup;
    }
    if (b && b->dup <= MAX_DUP && pos > lo && pos < hi &&
        (b->n < s->n || a->n < s->n)) { /* splits */
        *out = (hs_kd_decision){0, NULL, 0, k, pos, b, a};
        free(s);
        return HS_OK;
    }
    free(b), free(a);
    uint32_t *refs = s->n ? hs__kd_refs(t, s->n) : NULL;
    if (s->n && !refs) return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    for (uint32_t i = 0; i < s->n; i++) refs[i] = s->id[i];
    *out = (hs_kd_decision){1, refs, s->n, 0, 0.0f, NULL, NULL};
    free(s);
    return HS_OK;
}

static void m_free_state(void *ctx, void *st) { (void)ctx, free(st); }
static void m_fini(void *ctx) { (void)ctx; }

static const hs_kd_ops median_ops = {m_init, m_decide, m_free_state, m_fini};
static const hs__kd_accel_impl median_impl = {HS_KD_SORT, &median_ops};

const hs_accel_builder hs__kd_median_builder = {"median",
                                                "kd",
                                                "example (docs/builders.md): median split, no SAH",
                                                HS_AOPT_MAX_DEPTH | HS_AOPT_LAZY,
                                                0,
                                                hs__kd_accel_defaults,
                                                hs__kd_accel_build,
                                                &median_impl};
