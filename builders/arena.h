/* builders/arena.h: bump allocator for tree nodes and leaf references.
 *
 * Memory comes in chunks that never move, so pointers into an arena stay
 * valid until hs_arena_free (lazy builds rely on that while traversal reads
 * the tree). Ownership: the arena owns every block it hands out; free them
 * all at once. Thread-safety: none; lazy expansion serialises on the tree's
 * lock. Allocation is O(1) amortised. */
#ifndef HS_ARENA_H
#define HS_ARENA_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_arena hs_arena;

/* chunk: bytes per chunk (0 = 1 MiB). NULL on OOM. */
hs_arena *hs_arena_new(size_t chunk);
/* 16-byte aligned; NULL on OOM. A request larger than the chunk size gets a
 * chunk of its own. */
void *hs_arena_alloc(hs_arena *a, size_t n);
/* Makes sure that the next hs_arena_alloc of at most n bytes (n no larger
 * than the chunk size) succeeds without asking malloc: 1, or 0 on OOM.
 * (A caller that must not fail half-way reserves first.) */
int hs_arena_reserve(hs_arena *a, size_t n);
size_t hs_arena_bytes(const hs_arena *a); /* bytes reserved from malloc */
void hs_arena_free(hs_arena *a);

#ifdef __cplusplus
}
#endif
#endif
