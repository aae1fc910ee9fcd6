/* builders/kd_hier.h: the audit of the from-hierarchy k-d methods (`hier`,
 * `hier-scan`, builders/kd_hier.c), a test and measurement option of the
 * build (hs_kd_opts.audit, kd_build.h). Private to builders/ and tests;
 * nothing else needs it.
 *
 * The audit proves the method's locality claim (it never reads a node or a
 * primitive below its current cut): every hierarchy node record and every
 * triangle record the method reads goes through one accessor that marks it
 * here, and every node it replaces by its children is marked refined. A
 * test then checks that each read node is the root or a child of a refined
 * node, and that each read triangle is a direct primitive of a refined node.
 *
 * It also holds two switches used to measure and verify the sorted-order
 * lever (the cut's sorted events are kept from parent to child and only the
 * refined-in elements are sorted and merged):
 *  resort  1: drop the inherited order and sort the whole cut at every node
 *          (the "before" of that lever; the trees are identical)
 *  verify  1: at every node, compare the inherited events with a fresh sort
 *          of the cut's boxes and count differences in event_mismatch.
 *
 * Ownership: the caller owns the struct and its arrays (node_* sized
 * h->nnodes, prim_read sized h->ntris, zeroed); a build given it in its
 * options writes through it until the tree is freed.
 * Thread-safety: one audit per build. */
#ifndef HS_KD_HIER_H
#define HS_KD_HIER_H

#include <stdint.h>

typedef struct hs_kd_hier_audit {
    uint8_t *node_read;              /* may be NULL: hierarchy node records read */
    uint8_t *node_refined;           /* may be NULL: nodes replaced by their children */
    uint8_t *prim_read;              /* may be NULL: triangle records read */
    uint64_t nodes_read, prims_read; /* reads made (repeats included) */
    uint64_t event_mismatch;         /* verify: nodes whose events differed */
    uint64_t events_verified;        /* verify: nodes checked */
    int resort;
    int verify;
} hs_kd_hier_audit;

#endif
