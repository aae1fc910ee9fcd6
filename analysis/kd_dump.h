/* analysis/kd_dump.h: writes a k-d tree as JSON so that anyone can verify it
 * independently of hiersah (format in docs/formats.md, "k-d tree dump").
 *
 * Nodes are numbered in depth-first order, below child first; node 0 is the
 * root. Floats are printed with 9 significant digits, which round-trips
 * float32 exactly. With triangles = 1 the world-space triangles are included
 * (primitive i is triangles[i]), so the dump alone suffices to re-check
 * soundness, completeness and C_SAM.
 * The tree is read through hs_accel's walk; a structure that is not a k-d
 * tree is refused (HS_ERR_INPUT) before any file is made.
 * Ownership: borrows the tree for the call. Output opened with
 * scenes/outfile.h (a regular file through a temporary file and rename, no
 * partial file on error; devices, FIFOs and "-" written through).
 * Complexity: O(nodes + refs (+ n)). */
#ifndef HS_KD_DUMP_H
#define HS_KD_DUMP_H

#include "builders/accel.h"

#ifdef __cplusplus
extern "C" {
#endif

hs_status hs_kd_dump_json(const hs_accel *t, int triangles, const char *path, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
