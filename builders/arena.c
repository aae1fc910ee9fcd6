/* builders/arena.c: chunked bump allocator. */
#include "arena.h"

#include <stdint.h>
#include <stdlib.h>

typedef struct chunk {
    struct chunk *next;
    size_t size, used;
    _Alignas(16) unsigned char data[];
} chunk;

struct hs_arena {
    chunk *head;
    size_t chunk_size, reserved;
};

hs_arena *hs_arena_new(size_t csize) {
    hs_arena *a = calloc(1, sizeof *a);
    if (a) a->chunk_size = csize ? csize : (1u << 20);
    return a;
}

void *hs_arena_alloc(hs_arena *a, size_t n) {
    n = (n + 15) & ~(size_t)15;
    if (!n) n = 16;
    chunk *c = a->head;
    if (!c || c->size - c->used < n) {
        size_t sz = n > a->chunk_size ? n : a->chunk_size;
        chunk *nc = malloc(sizeof(chunk) + sz);
        if (!nc) return NULL;
        nc->size = sz;
        nc->used = 0;
        a->reserved += sz;
        if (c && n > a->chunk_size) {
            /* A big block: keep the current chunk at the head for small ones. */
            nc->next = c->next;
            c->next = nc;
            nc->used = n;
            return nc->data;
        }
        nc->next = c;
        a->head = c = nc;
    }
    void *p = c->data + c->used;
    c->used += n;
    return p;
}

int hs_arena_reserve(hs_arena *a, size_t n) {
    n = (n + 15) & ~(size_t)15;
    if (!n) n = 16;
    chunk *c = a->head;
    if (c && c->size - c->used >= n) return 1;
    if (n > a->chunk_size) return 0;
    chunk *nc = malloc(sizeof(chunk) + a->chunk_size);
    if (!nc) return 0;
    nc->size = a->chunk_size;
    nc->used = 0;
    a->reserved += nc->size;
    nc->next = c;
    a->head = nc;
    return 1;
}

size_t hs_arena_bytes(const hs_arena *a) { return a->reserved; }

void hs_arena_free(hs_arena *a) {
    if (!a) return;
    for (chunk *c = a->head; c;) {
        chunk *n = c->next;
        free(c);
        c = n;
    }
    free(a);
}
