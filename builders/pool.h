/* builders/pool.h: the block pool of the split methods' per-node build
 * states. Private to builders/.
 *
 * A build makes two states and frees one per node, most of them small, and
 * the large ones near the root would be fresh memory every time (page
 * faults cost more than filling them). Freed blocks are kept in size
 * classes (4 per power of two, <= 25% slack: 64, 80, 96, 112, 128, 160, ...
 * bytes) and reused; blocks of 4 MiB or more ask for transparent huge pages
 * where the kernel offers them. The pool is emptied whenever no block is
 * alive (end of an eager build, a lazy tree fully expanded) and by
 * hs_pool_fini.
 * Test limit: budget > 0 makes every request after the first `budget`
 * fail (NULL), as out of memory would (the lazy driver's failure paths are
 * tested with it).
 * Ownership: the pool owns the free blocks; a block handed out belongs to
 * the caller until hs_pool_put. Thread-safety: none (the k-d driver
 * serialises decisions). O(1) per call, plus O(size) for a fresh block. */
#ifndef HS_POOL_H
#define HS_POOL_H

#include <stddef.h>
#include <stdint.h>

#define HS_POOL_NCLASS 160

typedef struct hs_pool {
    void *head[HS_POOL_NCLASS];
    uint64_t live;   /* blocks handed out and not yet put back */
    uint64_t budget; /* test: requests allowed (0: no limit) */
    uint64_t made;   /* requests served */
} hs_pool;

/* A block of at least `bytes` (16-byte aligned); *cls receives its class,
 * to be passed back to hs_pool_put. NULL on OOM or when the budget is
 * spent. */
void *hs_pool_get(hs_pool *p, size_t bytes, uint32_t *cls);
void hs_pool_put(hs_pool *p, void *b, uint32_t cls);
/* Frees every free block (the pool stays usable). */
void hs_pool_fini(hs_pool *p);

#endif
