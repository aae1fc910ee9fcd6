/* builders/pool.c: size-class block pool (pool.h). */
#define _DEFAULT_SOURCE /* madvise */
#include "pool.h"

#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "scenes/base.h"

/* Class of a block of `bytes`: class 4e + (s - 4) holds s * 2^e 16-byte
 * units, s in 4..7; HS_POOL_NCLASS and above are allocated directly. */
static unsigned pool_class(size_t bytes) {
    size_t u = (bytes + 15) / 16; /* 16-byte units */
    if (u <= 4) return 0;
    unsigned lg = 0;
    while (((size_t)1 << (lg + 1)) <= u) lg++;
    unsigned e = lg - 2;
    size_t s = (u + ((size_t)1 << e) - 1) >> e; /* ceil(u / 2^e), in 4..8 */
    if (s >= 8) {
        e++;
        s = 4;
    }
    return 4 * e + (unsigned)(s - 4);
}

static size_t pool_size(unsigned c) { return ((size_t)(4 + (c & 3)) << (c >> 2)) * 16; }

/* Large blocks ask for transparent huge pages where the kernel offers them
 * on request: a fresh 4 KiB page costs a fault (several microseconds on
 * virtual machines), and these blocks are written once each. */
#define HUGE_MIN ((size_t)4 << 20)
#define HUGE_ALIGN ((size_t)2 << 20)

static void *big_alloc(size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= HUGE_MIN) {
        size_t sz = (bytes + HUGE_ALIGN - 1) & ~(HUGE_ALIGN - 1);
        void *p = NULL;
        if (posix_memalign(&p, HUGE_ALIGN, sz) != 0) return NULL;
        (void)madvise(p, sz, MADV_HUGEPAGE); /* a hint: failure is harmless */
        return p;
    }
#endif
    return hs_trymalloc(bytes);
}

void *hs_pool_get(hs_pool *p, size_t bytes, uint32_t *cls) {
    if (p->budget && p->made >= p->budget) return NULL;
    unsigned c = pool_class(bytes);
    void *b;
    if (c < HS_POOL_NCLASS && p->head[c]) {
        b = p->head[c];
        memcpy(&p->head[c], b, sizeof(void *));
    } else {
        if (c >= HS_POOL_NCLASS) c = HS_POOL_NCLASS;
        b = big_alloc(c < HS_POOL_NCLASS ? pool_size(c) : bytes);
        if (!b) return NULL;
    }
    *cls = c;
    p->live++;
    p->made++;
    return b;
}

void hs_pool_fini(hs_pool *p) {
    for (unsigned c = 0; c < HS_POOL_NCLASS; c++)
        while (p->head[c]) {
            void *b = p->head[c];
            memcpy(&p->head[c], b, sizeof(void *));
            hs_free(b);
        }
}

void hs_pool_put(hs_pool *p, void *b, uint32_t cls) {
    if (!b) return;
    if (cls < HS_POOL_NCLASS) {
        memcpy(b, &p->head[cls], sizeof(void *));
        p->head[cls] = b;
    } else {
        hs_free(b);
    }
    if (--p->live == 0) hs_pool_fini(p);
}
