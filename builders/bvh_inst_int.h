/* builders/bvh_inst_int.h: the storage of `bvh-instanced` shared by its
 * build (bvh_inst.c) and its traversal and walk (bvh_inst_walk.c); private
 * to those two files. See bvh_inst.h. */
#ifndef HS_BVH_INST_INT_H
#define HS_BVH_INST_INT_H

#include <math.h>
#include <pthread.h>

#include "accel.h"
#include "bvh.h"

/* A flattened BVH node: children of an inner node are the pair
 * [first, first + 1]; a leaf's references are refs[first .. first + count). */
typedef struct inode {
    hs_aabb box;
    uint32_t kind; /* 0..2 inner (split axis), HS_BVH_LEAF */
    uint32_t count;
    uint32_t first;
    uint32_t pad;
} inode;

typedef struct itree {
    inode *n;
    uint32_t nn, nrefs, leaves, depth; /* depth: deepest node, root 0 */
    uint32_t *refs;
} itree;

typedef struct iinst {
    hs_aabb wbox;         /* world box (its MESH node's) */
    double A[9], inv[9];  /* local -> world linear part and its inverse, row-major */
    double tr[3];         /* translation */
    double dgeom;         /* inflation for the world triangles' rounding */
    double kap2, korg;    /* ray rounding: kappa^2 2^-44, kappa 2^-44 ||A^-1|| */
    double mag_l, mag_tr; /* largest |local coordinate|, |translation| */
    double ewalk;         /* walk: absolute rounding of transformed boxes */
    uint32_t prim_first, ntris, tree;
    int inl; /* inlined: tree over world triangles, no transform */
} iinst;

typedef struct ibvh {
    const hs_hier *h;
    itree top; /* leaves list instance ids */
    itree *trees;
    uint32_t ntrees;
    iinst *inst;
    uint32_t ninst, inlined;
    hs_accel_stats st; /* of the walked tree */
    uint64_t stored_nodes, stored_refs;
    pthread_mutex_t lock;
    uint32_t *wid; /* world ids in leaf order (made by the first walk) */
} ibvh;

/* The largest |v[k]|. */
static inline double hs__vmax3(const double *v) {
    double m = fabs(v[0]);
    if (fabs(v[1]) > m) m = fabs(v[1]);
    if (fabs(v[2]) > m) m = fabs(v[2]);
    return m;
}

/* Frees x and everything it owns (NULL is fine). */
void hs__bvh_inst_free(ibvh *x);

/* The structure's operations (bvh_inst_walk.c). */
extern const hs_accel_ops hs__bvh_inst_ops;

static inline ibvh *hs__bvh_inst_impl(const hs_accel *a) { return (ibvh *)a->impl; }

#endif
