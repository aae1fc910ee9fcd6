/* builders/sah_sort.c: the SAH engine's scratch, the one event sort and
 * merge (sah_eval.h).
 *
 * Workload: the whole scene's events once per axis at the root of a sort
 * build (10^6+), then many small batches (a cut's refined-in elements,
 * sort-clip's straddlers: a few to a few thousand). Insertion sort below
 * 64, then (unless stability is asked for) quicksort up to 1024, where the
 * radix sort's histograms cost more than the sort, and the radix sort
 * above. */
#include "sah_impl.h"

#include <stdlib.h>

hs_sah_scratch *hs_sah_scratch_new(void) { return hs_trycalloc(1, sizeof(hs_sah_scratch)); }

void hs_sah_scratch_free(hs_sah_scratch *s) {
    if (!s) return;
    for (int k = 0; k < 3; k++) hs_free(s->ev[k]);
    hs_free(s->tmp);
    hs_free(s->rev);
    hs_free(s->w);
    hs_free(s->samp);
    hs_free(s->bins);
    hs_free(s);
}

void hs_sah_scratch_trim(hs_sah_scratch *s) {
    hs_free(s->tmp);
    s->tmp = NULL;
    s->tmpcap = 0;
}

int hs__sah_grow(hs_sah_event **buf, size_t *cap, size_t n) {
    if (n <= *cap) return 1;
    size_t nc = *cap ? *cap : 256;
    while (nc < n) nc *= 2;
    hs_sah_event *p = hs_tryrealloc(*buf, nc * sizeof(hs_sah_event));
    if (!p) return 0;
    *buf = p;
    *cap = nc;
    return 1;
}

void hs_split_none(hs_split *s) {
    /* Field by field: a memset or a compound literal is a string store
     * (rep stos), a loop run once a node. */
    s->found = 0;
    s->axis = 0;
    s->pos = 0;
    s->planar_below = 1;
    s->cost = INFINITY;
    s->nl = s->nr = 0;
    s->candidates = 0;
    s->rank = INFINITY;
    s->hl_ = s->hr_ = s->area_ = 0;
    s->sah_ = NULL;
    s->flat_ = s->dirty_ = 0;
}

void hs_sah_rules_default(hs_sah_rules *r, const hs_sah *sah) {
    memset(r, 0, sizeof *r);
    r->sah = sah;
    r->thin = 1;
    r->faces = 1;
    r->flat = 2;
    r->part = HS_SAH_PART_VOXEL;
}

/* Stable sorts: insertion sort below this many events, else the radix sort. */
#define STABLE_SMALL 64

static void insertion_sort(hs_sah_event *a, size_t n) {
    for (size_t i = 1; i < n; i++) {
        hs_sah_event v = a[i];
        uint64_t k = hs_sah_event_order(v);
        size_t j = i;
        while (j > 0 && hs_sah_event_order(a[j - 1]) > k) {
            a[j] = a[j - 1];
            j--;
        }
        a[j] = v;
    }
}

/* Quicksort (median of three, smaller side first, insertion sort below 24)
 * for the mid sizes where the radix sort's histograms cost more than the
 * sort. Not stable; the sweep does not care. */
static void quick_sort(hs_sah_event *a, size_t n) {
    while (n > 24) {
        size_t m = n / 2;
        uint64_t x = hs_sah_event_order(a[0]), y = hs_sah_event_order(a[m]),
                 z = hs_sah_event_order(a[n - 1]);
        uint64_t piv = x < y ? (y < z ? y : (x < z ? z : x)) : (x < z ? x : (y < z ? z : y));
        size_t i = 0, j = n - 1;
        for (;;) {
            while (hs_sah_event_order(a[i]) < piv) i++;
            while (hs_sah_event_order(a[j]) > piv) j--;
            if (i >= j) break;
            hs_sah_event t = a[i];
            a[i] = a[j];
            a[j] = t;
            i++;
            j--;
        }
        /* [0, j] <= piv <= [j + 1, n) */
        size_t nl = j + 1, nr = n - nl;
        if (nl < nr) {
            quick_sort(a, nl);
            a += nl;
            n = nr;
        } else {
            quick_sort(a + nl, nr);
            n = nl;
        }
    }
    insertion_sort(a, n);
}

/* Stable LSD radix sort on bits 30..63 (position and type) in passes of 12,
 * 11 and 11 bits; a pass whose digit all keys share is skipped. */
static void radix_sort(hs_sah_event *a, size_t n, hs_sah_event *tmp) {
    static const int shift[3] = {30, 42, 53};
    static const uint32_t size[3] = {4096, 2048, 2048};
    uint32_t hist[4096 + 2048 + 2048];
    uint32_t *h[3] = {hist, hist + 4096, hist + 6144};
    memset(hist, 0, sizeof hist);
    for (size_t i = 0; i < n; i++) {
        hs_sah_event e = a[i];
        h[0][(e >> 30) & 0xfff]++;
        h[1][(e >> 42) & 0x7ff]++;
        h[2][(e >> 53) & 0x7ff]++;
    }
    hs_sah_event *src = a, *dst = tmp;
    for (int p = 0; p < 3; p++) {
        uint32_t mask = size[p] - 1;
        if (h[p][(src[0] >> shift[p]) & mask] == n) continue;
        uint32_t sum = 0;
        for (uint32_t d = 0; d < size[p]; d++) {
            uint32_t c = h[p][d];
            h[p][d] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) {
            hs_sah_event e = src[i];
            dst[h[p][(e >> shift[p]) & mask]++] = e;
        }
        hs_sah_event *t = src;
        src = dst;
        dst = t;
    }
    if (src != a) memcpy(a, src, n * sizeof *a);
}

hs_status hs_sah_sort(hs_sah_event *ev, size_t n, int stable, hs_sah_scratch *s, hs_counters *c,
                      hs_err *err) {
    HS_COUNT(c, sorted, n);
    HS_COUNT(c, sort_work, hs_sort_cost(n));
    if (n < (stable ? STABLE_SMALL : 1024)) {
        if (stable)
            insertion_sort(ev, n);
        else
            quick_sort(ev, n);
        return HS_OK;
    }
    if (n > UINT32_MAX) return hs_fail(err, HS_ERR_LIMIT, "event sort of %zu events", n);
    if (!hs__sah_grow(&s->tmp, &s->tmpcap, n))
        return hs_fail(err, HS_ERR_NOMEM, "out of memory (sort of %zu events)", n);
    radix_sort(ev, n, s->tmp);
    return HS_OK;
}

/* The a's at and after i that come before an event of order ob (order
 * <= ob): returns the first index past them (a galloping search: steps
 * doubling from i, then halving; O(log d) for d of them). */
static size_t gallop(const hs_sah_event *a, size_t na, size_t i, uint64_t ob) {
    size_t lo = i, hi = i, step = 1;
    while (hi < na && hs_sah_event_order(a[hi]) <= ob) { /* a[lo - 1] <= ob */
        lo = hi + 1;
        hi += step;
        step *= 2;
    }
    if (hi > na) hi = na;
    /* a[hi] > ob or hi == na: the first a > ob is in [lo, hi]; halved
     * without a branch on the data (a select), as the steps are random. */
    const hs_sah_event *p = a + lo;
    size_t len = hi - lo;
    while (len > 1) {
        size_t half = len / 2;
        p = hs_sah_event_order(p[half]) <= ob ? p + half : p;
        len -= half;
    }
    return (size_t)(p - a) + (len == 1 && hs_sah_event_order(*p) <= ob);
}

/* b much shorter than a (sort-clip's straddlers' new events into a child's
 * kept ones, a cut's few refined-in elements): per b event, the a's before
 * it are found by galloping and copied as a block; the output is the same
 * as the branch-free merge's. Below that ratio the branch-free merge costs
 * less. */
#define MERGE_GALLOP_RATIO 16

void hs_sah_merge(const hs_sah_event *a, size_t na, const hs_sah_event *b, size_t nb,
                  hs_sah_event *out) {
    if (nb * MERGE_GALLOP_RATIO < na) {
        size_t i = 0;
        for (size_t j = 0; j < nb; j++) {
            size_t r = gallop(a, na, i, hs_sah_event_order(b[j]));
            memcpy(out, a + i, (r - i) * sizeof *out);
            out += r - i;
            i = r;
            *out++ = b[j];
        }
        if (i < na) memcpy(out, a + i, (na - i) * sizeof *out);
        return;
    }
    /* Branch-free: which list the next event comes from is data dependent
     * (sort-clip merges its straddlers' events into every axis). */
    size_t i = 0, j = 0, k = 0;
    while (i < na && j < nb) {
        hs_sah_event x = a[i], y = b[j];
        size_t tb = hs_sah_event_order(y) < hs_sah_event_order(x);
        out[k++] = tb ? y : x;
        j += tb;
        i += tb ^ 1;
    }
    if (i < na) memcpy(out + k, a + i, (na - i) * sizeof *out);
    if (j < nb) memcpy(out + k, b + j, (nb - j) * sizeof *out);
}
