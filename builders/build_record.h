/* builders/build_record.h: a record of what a from-hierarchy build reads
 * and refines, output node by output node, so that a checker outside the
 * builder (proofs_check/claim_cut.h, `hiersah check cut`) can verify the
 * cut bound x < a + F_I and that nothing below the cut is read from the
 * record, not from the builder's own guard.
 *
 * A builder given a record (hs_accel_params.record) calls it, for every
 * output node it decides (eagerly, or lazily when traversal expands it):
 *   begin(key, nodes, nnode, x)  the node starts from its inherited cut: x
 *                                elements, of which the nnode hierarchy
 *                                nodes listed (ids into h->nodes); the
 *                                root starts from the cut {root}
 *   read_node(i)                 a hierarchy node record is read
 *   read_prim(p)                 a primitive record (bounds, vertices) is
 *                                read
 *   refine(i)                    cut node i is replaced by its children
 *   cut(kind, x, nodes, nnode)   the cut a split is chosen from (kind
 *                                below); several per node are fine
 *   child(key)                   a child of this node is made, with this
 *                                key; its begin comes later (at once when
 *                                eager, at expansion when lazy)
 *   end(leaf)                    the node is decided (leaf 1: it became a
 *                                leaf; 0: an inner node with children)
 * Keys are the builder's numbers for output nodes, unique per build; the
 * root's is 0. Between begin and end every read and refinement belongs to
 * that node. Kinds of cut:
 *   HS_REC_CUT_PLAIN      refined until x >= a or nothing is left to
 *                         refine (section 5: then x < a + F_I)
 *   HS_REC_CUT_ALLOWANCE  the section-9 allowance: refined further, up to
 *                         dig * (a + F_I) elements, because no plane beat
 *                         the leaf cost on the plain cut
 *   HS_REC_CUT_NET        the safety net: the cut refined down to its
 *                         primitives (assumption 2 failed at this node)
 *   HS_REC_CUT_STRADDLE   (BVH, bvh-hier) the plain cut after hierarchy
 *                         nodes that straddle the chosen plane were
 *                         refined (at most two rounds; builders/bvh_cut.c):
 *                         no bound is claimed for it, only locality
 * A structure that builds from soup records nothing.
 *
 * overshoot is a test-only switch that makes the builder refine its plain
 * cut to a + F_I + overshoot elements, past the bound, so that the suite
 * can show the checker failing (a negative control); 0 in every real
 * build.
 * Ownership: the caller owns the record and ctx; the builder borrows them
 * for the build and, lazily, for the structure's life. Thread-safety: the
 * callbacks are called from one thread at a time (decisions never
 * overlap), but, lazily, from whichever thread expands the node. */
#ifndef HS_BUILD_RECORD_H
#define HS_BUILD_RECORD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum {
    HS_REC_CUT_PLAIN = 0,
    HS_REC_CUT_ALLOWANCE = 1,
    HS_REC_CUT_NET = 2,
    HS_REC_CUT_STRADDLE = 3,
    HS_REC_CUT_KINDS = 4
};

typedef struct hs_build_record {
    void *ctx;
    void (*begin)(void *ctx, uint32_t key, const uint32_t *nodes, uint32_t nnode, uint32_t x);
    void (*read_node)(void *ctx, uint32_t node);
    void (*read_prim)(void *ctx, uint32_t prim);
    void (*refine)(void *ctx, uint32_t node);
    void (*cut)(void *ctx, int kind, uint32_t x, const uint32_t *nodes, uint32_t nnode);
    void (*child)(void *ctx, uint32_t key);
    void (*end)(void *ctx, int leaf);
    uint32_t overshoot; /* test only: refine plain cuts past a + F_I by this */
} hs_build_record;

#ifdef __cplusplus
}
#endif
#endif
