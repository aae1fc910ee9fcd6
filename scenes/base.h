/* scenes/base.h: status codes, errors, small geometry types, allocation.
 *
 * Everything in hiersah includes this. It holds no state.
 * Ownership: hs_err is caller-owned; hs_alloc/hs_realloc abort on OOM only
 * through hs_xalloc (programs), the library functions use hs_try* and return
 * HS_ERR_NOMEM. Thread-safety: all functions are reentrant. */
#ifndef HS_BASE_H
#define HS_BASE_H

/* The trees, hashes and exact checks rely on IEEE semantics (NaN tests,
 * signed zeros, no reassociation): -ffast-math would change them silently.
 * Tests: base.fast_math_rejected_c / _cxx (tests/base.cmake). */
#ifdef __FAST_MATH__
#error "hiersah must not be compiled with -ffast-math (it needs IEEE float semantics)"
#endif

#include <stddef.h>
#include <stdint.h>
#include <float.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum hs_status {
    HS_OK = 0,
    HS_ERR_INPUT = 1,   /* malformed input: file, scene, hierarchy, option */
    HS_ERR_IO = 2,      /* could not open, read or write a file */
    HS_ERR_NOMEM = 3,   /* allocation failed */
    HS_ERR_LIMIT = 4,   /* a documented size limit was exceeded */
    HS_ERR_INTERNAL = 5 /* a bug: an invariant did not hold */
} hs_status;

/* Human-readable message of the last failure. 'msg' always NUL-terminated. */
typedef struct hs_err {
    char msg[512];
} hs_err;

/* Formats into err (if non-NULL) and returns st. */
hs_status hs_fail(hs_err *err, hs_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prepends "prefix: " to err->msg (used to add a file name). */
void hs_err_prefix(hs_err *err, const char *prefix);

const char *hs_status_str(hs_status st);

/* Always-on check for impossible states: prints file:line and aborts. */
#define HS_CHECK(cond)                                            \
    do {                                                          \
        if (!(cond)) hs__check_failed(#cond, __FILE__, __LINE__); \
    } while (0)
#ifdef NDEBUG
#define HS_ASSERT(cond) ((void)0)
#else
#define HS_ASSERT(cond) HS_CHECK(cond)
#endif
void hs__check_failed(const char *expr, const char *file, int line);

/* Allocation. hs_try* return NULL on failure (size 0 returns a valid
 * pointer). hs_x* abort with a message: only for programs and tests. */
void *hs_trymalloc(size_t n);
void *hs_trycalloc(size_t count, size_t size);
void *hs_tryrealloc(void *p, size_t n);
void *hs_xmalloc(size_t n);
void *hs_xcalloc(size_t count, size_t size);
void *hs_xrealloc(void *p, size_t n);
char *hs_strdup(const char *s); /* NULL on OOM or s == NULL */
void hs_free(void *p);

/* ==== geometry ======================================================== */

typedef struct hs_vec3 {
    float x, y, z;
} hs_vec3;

typedef struct hs_aabb {
    hs_vec3 lo, hi; /* empty box: lo = +FLT_MAX, hi = -FLT_MAX */
} hs_aabb;

/* A world-space triangle. */
typedef struct hs_tri {
    hs_vec3 v[3];
} hs_tri;

static inline float hs_vget(hs_vec3 v, int axis) {
    return axis == 0 ? v.x : (axis == 1 ? v.y : v.z);
}
static inline float hs_minf(float a, float b) { return a < b ? a : b; }
static inline float hs_maxf(float a, float b) { return a > b ? a : b; }
static inline hs_vec3 hs_vmin(hs_vec3 a, hs_vec3 b) {
    hs_vec3 r = {hs_minf(a.x, b.x), hs_minf(a.y, b.y), hs_minf(a.z, b.z)};
    return r;
}
static inline hs_vec3 hs_vmax(hs_vec3 a, hs_vec3 b) {
    hs_vec3 r = {hs_maxf(a.x, b.x), hs_maxf(a.y, b.y), hs_maxf(a.z, b.z)};
    return r;
}
static inline hs_aabb hs_aabb_empty(void) {
    hs_aabb b = {{FLT_MAX, FLT_MAX, FLT_MAX}, {-FLT_MAX, -FLT_MAX, -FLT_MAX}};
    return b;
}
static inline int hs_aabb_is_empty(hs_aabb b) {
    return b.lo.x > b.hi.x || b.lo.y > b.hi.y || b.lo.z > b.hi.z;
}
/* The two halves of b cut at pos across axis (0 x, 1 y, 2 z): *lo below,
 * *hi above (a k-d node's child voxels). */
static inline void hs_aabb_split(hs_aabb b, int axis, float pos, hs_aabb *lo, hs_aabb *hi) {
    *lo = b;
    *hi = b;
    if (axis == 0) {
        lo->hi.x = pos;
        hi->lo.x = pos;
    } else if (axis == 1) {
        lo->hi.y = pos;
        hi->lo.y = pos;
    } else {
        lo->hi.z = pos;
        hi->lo.z = pos;
    }
}
static inline hs_aabb hs_aabb_union(hs_aabb a, hs_aabb b) {
    hs_aabb r = {hs_vmin(a.lo, b.lo), hs_vmax(a.hi, b.hi)};
    return r;
}
static inline hs_aabb hs_aabb_add(hs_aabb a, hs_vec3 p) {
    hs_aabb r = {hs_vmin(a.lo, p), hs_vmax(a.hi, p)};
    return r;
}
static inline hs_aabb hs_aabb_intersect(hs_aabb a, hs_aabb b) {
    hs_aabb r = {hs_vmax(a.lo, b.lo), hs_vmin(a.hi, b.hi)};
    return r;
}
/* Closed-box overlap: touching boxes overlap. */
static inline int hs_aabb_overlaps(hs_aabb a, hs_aabb b) {
    return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
           a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}
/* Surface area in double (float loses the small children of huge boxes).
 * 0 for an empty box; a flat box has the area of its two faces. */
static inline double hs_aabb_area(hs_aabb b) {
    if (hs_aabb_is_empty(b)) return 0.0;
    double dx = (double)b.hi.x - b.lo.x, dy = (double)b.hi.y - b.lo.y, dz = (double)b.hi.z - b.lo.z;
    return 2.0 * (dx * dy + dy * dz + dz * dx);
}
static inline hs_aabb hs_tri_bounds(const hs_tri *t) {
    hs_aabb b = {hs_vmin(hs_vmin(t->v[0], t->v[1]), t->v[2]),
                 hs_vmax(hs_vmax(t->v[0], t->v[1]), t->v[2])};
    return b;
}
/* 1 if the triangle has zero area in float (collinear or coincident). */
int hs_tri_degenerate(const hs_tri *t);

/* Monotonic wall clock in seconds. */
double hs_now(void);

/* Deterministic 64-bit PRNG (splitmix64 seeding xoshiro256**). */
typedef struct hs_rng {
    uint64_t s[4];
} hs_rng;
void hs_rng_seed(hs_rng *r, uint64_t seed);
uint64_t hs_rng_next(hs_rng *r);
double hs_rng_unit(hs_rng *r);                        /* [0,1) */
double hs_rng_range(hs_rng *r, double lo, double hi); /* [lo,hi) */
uint32_t hs_rng_below(hs_rng *r, uint32_t n);         /* [0,n) */

#ifdef __cplusplus
}
#endif
#endif
