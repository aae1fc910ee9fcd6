/* tests/fuzz/fuzz_kd.c: libFuzzer harness for the path from a small scene
 * to a built, validated and traced acceleration structure, for every
 * builder of the hs_accel registry (builders/accel.h: today the k-d
 * builders sort, sort-clip, scan, hier, hier-scan and the median example),
 * eager and, where the builder reads HS_AOPT_LAZY, lazy.
 *
 * The input bytes are decoded into an hs_scene (decode_scene below: up to 3
 * meshes of up to 48 triangles, up to 12 nodes with identity, translation,
 * scale or full affine transforms, a DAG of instances, coordinates drawn
 * mostly from a coarse grid so that coincident, coplanar, axis-aligned and
 * degenerate triangles are common, plus raw floats and extreme values),
 * build parameters (a, scan samples, dig, refinement order, depth cap, mesh
 * grouping), the builder (bits 3-7 of the first byte modulo the number of
 * registered builders, so every builder is fuzzed; each input builds one
 * eagerly and lazily; with HS_FUZZ_ALL_BUILDERS set, as the replay test
 * does, every builder) and rays. Per builder and mode the oracles are the
 * documented claims of builders/accel.h (and, for k-d trees, kdtree.h,
 * kd_validate.h and kd_trace.h):
 *  - hs_accel_build returns HS_OK (or HS_ERR_NOMEM/HS_ERR_LIMIT), never
 *    HS_ERR_INTERNAL, and hs_accel_validate passes;
 *  - every ray's closest hit through the tree equals the brute force over
 *    all triangles (same primitive, same t, bit for bit; ties go to the
 *    lower index);
 *  - a lazy structure traced and then expanded fully validates and equals
 *    the eager one of the same builder node for node (kinds, regions, k-d
 *    planes, leaf ids), walked through hs_accel.
 * A broken oracle calls abort(), which libFuzzer reports as a crash.
 * Bounds: at most 1024 world-space triangles (instances expanded) and 40
 * rays per input, so one input takes milliseconds. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"
#include "builders/accel.h"
#include "builders/kd_trace.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#define MAX_TRIS 1024u

typedef struct rd {
    const uint8_t *p;
    size_t n, i;
} rd;

static uint8_t u8(rd *r) { return r->i < r->n ? r->p[r->i++] : 0; }

static float coord(rd *r) {
    uint8_t b = u8(r);
    if (b < 0xF0) return ((int)b - 120) * 0.25f;
    if (b < 0xF8) {
        uint32_t u = 0;
        for (int k = 0; k < 4; k++) u = u << 8 | u8(r);
        float f;
        memcpy(&f, &u, 4);
        return isfinite(f) ? f : 3.0e38f;
    }
    static const float special[8] = {1e-30f,      -1e-30f,     1e30f,           -1e30f,
                                     16777216.0f, 16777218.0f, 1.17549435e-38f, 0.1f};
    return special[b - 0xF8];
}

static void fail(const char *what, const char *method, int lazy, const char *msg) {
    fprintf(stderr, "fuzz_kd: %s (%s%s): %s\n", what, method, lazy ? ", lazy" : "", msg ? msg : "");
    abort();
}

/* Builds the scene; NULL when the bytes describe nothing usable. */
static hs_scene *decode_scene(rd *r) {
    hs_scene *s = hs_scene_new();
    if (!s) return NULL;
    unsigned nmeshes = 1 + u8(r) % 3;
    for (unsigned m = 0; m < nmeshes; m++) {
        uint32_t nv = 1 + u8(r) % 48, nt = u8(r) % 49;
        float *pos = malloc(sizeof(float) * 3 * nv);
        uint32_t *idx = malloc(sizeof(uint32_t) * 3 * (nt ? nt : 1));
        if (!pos || !idx) {
            free(pos);
            free(idx);
            hs_scene_free(s);
            return NULL;
        }
        for (uint32_t k = 0; k < 3 * nv; k++) pos[k] = coord(r);
        for (uint32_t k = 0; k < 3 * nt; k++) idx[k] = u8(r) % nv;
        if (hs_scene_add_mesh(s, NULL, nv, pos, nt, idx) == HS_NONE) {
            hs_scene_free(s);
            return NULL;
        }
    }
    unsigned nnodes = 1 + u8(r) % 12;
    for (unsigned i = 0; i < nnodes; i++) {
        uint8_t mb = u8(r);
        uint32_t mesh = mb % (nmeshes + 1);
        double m[16];
        hs_mat_identity(m);
        switch (u8(r) % 4) {
        case 1: /* translation */ m[12] = coord(r), m[13] = coord(r), m[14] = coord(r); break;
        case 2: /* scale, possibly zero or negative */
            m[0] = coord(r), m[5] = coord(r), m[10] = coord(r);
            break;
        case 3: /* affine: the 3x4 upper part */
            for (int c = 0; c < 4; c++)
                for (int k = 0; k < 3; k++) m[4 * c + k] = coord(r);
            break;
        default: break;
        }
        if (hs_scene_add_node(s, NULL, m, mesh == nmeshes ? HS_NONE : mesh) == HS_NONE) {
            hs_scene_free(s);
            return NULL;
        }
    }
    /* Edges only to later nodes: a DAG (instancing), never a cycle. */
    for (unsigned i = 0; i + 1 < nnodes; i++) {
        unsigned nch = u8(r) % 4;
        for (unsigned k = 0; k < nch; k++) {
            uint32_t c = i + 1 + u8(r) % (nnodes - i - 1);
            if (hs_scene_add_child(s, i, c) != HS_OK) {
                hs_scene_free(s);
                return NULL;
            }
        }
    }
    if (hs_scene_add_root(s, 0) != HS_OK) {
        hs_scene_free(s);
        return NULL;
    }
    if (nnodes > 1 && (u8(r) & 1) && hs_scene_add_root(s, nnodes - 1) != HS_OK) {
        hs_scene_free(s);
        return NULL;
    }
    return s;
}

/* splitmix64, for rays derived from the input. */
static uint64_t mix(uint64_t *x) {
    uint64_t z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static float unit(uint64_t *x) { return (float)((mix(x) >> 40) * (1.0 / 16777216.0)); }

static hs_ray make_ray(rd *r, const hs_hier *h, uint64_t *seed) {
    hs_ray ray;
    memset(&ray, 0, sizeof ray);
    ray.tmin = 0.0f;
    ray.tmax = INFINITY;
    uint8_t mode = u8(r) % 5;
    hs_aabb b = h->bounds;
    const hs_tri *t = &h->tris[mix(seed) % h->ntris];
    hs_vec3 c = {(t->v[0].x + t->v[1].x + t->v[2].x) / 3, (t->v[0].y + t->v[1].y + t->v[2].y) / 3,
                 (t->v[0].z + t->v[1].z + t->v[2].z) / 3};
    switch (mode) {
    case 0: /* from the bytes */
        ray.org = (hs_vec3){coord(r), coord(r), coord(r)};
        ray.dir = (hs_vec3){coord(r), coord(r), coord(r)};
        break;
    case 1: { /* from outside the bounds towards a triangle's centroid */
        hs_vec3 o = {b.lo.x + (b.hi.x - b.lo.x) * (2 * unit(seed) - 0.5f),
                     b.lo.y + (b.hi.y - b.lo.y) * (2 * unit(seed) - 0.5f),
                     b.hi.z + (b.hi.z - b.lo.z) + 1.0f};
        ray.org = o;
        ray.dir = (hs_vec3){c.x - o.x, c.y - o.y, c.z - o.z};
        break;
    }
    case 2: /* axis-parallel through a vertex (lies in split planes) */
        ray.org = t->v[mix(seed) % 3];
        {
            int ax = (int)(mix(seed) % 3);
            float sgn = (mix(seed) & 1) ? 1.0f : -1.0f;
            if (ax == 0) ray.org.x = sgn > 0 ? b.lo.x - 1 : b.hi.x + 1, ray.dir.x = sgn;
            if (ax == 1) ray.org.y = sgn > 0 ? b.lo.y - 1 : b.hi.y + 1, ray.dir.y = sgn;
            if (ax == 2) ray.org.z = sgn > 0 ? b.lo.z - 1 : b.hi.z + 1, ray.dir.z = sgn;
        }
        break;
    case 3: /* from a vertex along an edge */
        ray.org = t->v[0];
        ray.dir = (hs_vec3){t->v[1].x - t->v[0].x, t->v[1].y - t->v[0].y, t->v[1].z - t->v[0].z};
        ray.tmax = (u8(r) & 1) ? 1.0f : INFINITY;
        break;
    default: /* from inside, random direction */
        ray.org = c;
        ray.dir = (hs_vec3){2 * unit(seed) - 1, 2 * unit(seed) - 1, 2 * unit(seed) - 1};
        ray.tmin = (u8(r) & 1) ? 1e-3f : 0.0f;
        break;
    }
    return ray;
}

/* 1 if the two (fully built) structures are the same node for node,
 * walked through hs_accel. */
static int same_accel(const hs_accel *x, const hs_accel *y) {
    enum { CAP = 4096 };
    static hs_accel_node sx[CAP], sy[CAP];
    int sp = 0;
    sx[sp] = hs_accel_root(x), sy[sp] = hs_accel_root(y), sp++;
    hs_err err;
    while (sp) {
        sp--;
        hs_accel_node a = sx[sp], b = sy[sp];
        hs_accel_node_info ia, ib;
        if (hs_accel_node_get(x, &a, &ia, &err) != HS_OK ||
            hs_accel_node_get(y, &b, &ib, &err) != HS_OK)
            return 0;
        if (ia.kind != ib.kind || memcmp(&a.bounds, &b.bounds, sizeof a.bounds) != 0 ||
            a.depth != b.depth)
            return 0;
        if (ia.kind == HS_ACCEL_INNER) {
            int ka, kb;
            float pa = 0, pb = 0;
            int sa = hs_accel_kd_split(x, &a, &ka, &pa), sb = hs_accel_kd_split(y, &b, &kb, &pb);
            if (sa != sb || (sa && (ka != kb || memcmp(&pa, &pb, sizeof pa) != 0))) return 0;
            if (ia.nchildren != ib.nchildren || sp + (int)ia.nchildren > CAP) return 0;
            for (uint32_t c = 0; c < ia.nchildren; c++)
                sx[sp] = ia.child[c], sy[sp] = ib.child[c], sp++;
        } else if (ia.kind == HS_ACCEL_LEAF) {
            if (ia.nprims != ib.nprims) return 0;
            if (ia.nprims && memcmp(ia.prims, ib.prims, sizeof(uint32_t) * ia.nprims) != 0)
                return 0;
        } else {
            return 0; /* unbuilt after expand_all */
        }
    }
    return 1;
}

/* The input's options byte by byte (set only where the builder reads
 * them, its registry entry's options). */
typedef struct fopts {
    uint8_t f0, fa, fs, fd, fm;
} fopts;

/* Builds h with builder b eagerly and, where it reads HS_AOPT_LAZY, lazily,
 * and checks every oracle; returns the builds made. */
static int run_builder(const hs_accel_builder *b, const hs_hier *h, const fopts *o,
                       const hs_ray *rays, const hs_hit *ref, unsigned nrays) {
    uint8_t f0 = o->f0, fa = o->fa, fs = o->fs, fd = o->fd, fm = o->fm;
    hs_err err;
    hs_status st;
    int builds = 0;
    const char *name = b->name;
    hs_accel *eager = NULL;
    for (int lazy = 0; lazy < 2; lazy++) {
        if (lazy && !(b->options & HS_AOPT_LAZY)) break;
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        /* Only the options the builder reads (its registry entry): the
         * others keep its defaults, which it accepts. */
        if (b->options & HS_AOPT_A) p.a = 2 + fa % 40;
        if (b->options & HS_AOPT_SAMPLES) p.samples = 2 + fs % 63;
        if (b->options & HS_AOPT_DIG) p.dig = fd % 6;
        if (b->options & HS_AOPT_ORDER)
            p.order = (f0 & 1) ? HS_ACCEL_ORDER_AREA : HS_ACCEL_ORDER_FIFO;
        if (b->options & HS_AOPT_MAX_DEPTH) p.max_depth = (f0 & 4) ? 1 + fm % 30 : 0;
        p.lazy = lazy;
        hs_counters c;
        memset(&c, 0, sizeof c);
        hs_accel *t = NULL;
        st = hs_accel_build(b, h, &p, &c, &t, &err);
        if (st == HS_ERR_NOMEM || st == HS_ERR_LIMIT) continue;
        if (st != HS_OK) fail("hs_accel_build", name, lazy, err.msg);
        builds++;
        if (getenv("HS_FUZZ_VERBOSE")) {
            hs_accel_stats as;
            hs_accel_stats_get(t, &as);
            fprintf(stderr, "fuzz_kd: %s%s: %llu nodes, %llu refs, %.3f s\n", name,
                    lazy ? " (lazy)" : "", (unsigned long long)as.nodes,
                    (unsigned long long)as.refs, as.build_seconds);
        }
        double tv = hs_now();
        if (hs_accel_validate(t, &err) != HS_OK)
            fail("hs_accel_validate after build", name, lazy, err.msg);
        if (getenv("HS_FUZZ_VERBOSE")) fprintf(stderr, "  validated in %.3f s\n", hs_now() - tv);
        for (unsigned k = 0; k < nrays; k++) {
            hs_hit hit;
            int got = hs_accel_intersect(t, &rays[k], &hit, &c);
            int want = ref[k].prim != HS_NONE;
            if (hit.flags & HS_HIT_FALLBACK) continue; /* OOM during expansion */
            if (got != want || hit.prim != ref[k].prim ||
                (want && memcmp(&hit.t, &ref[k].t, sizeof(float)) != 0)) {
                char msg[300];
                snprintf(msg, sizeof msg,
                         "ray %u org (%a %a %a) dir (%a %a %a): tree prim %u t %a, brute prim "
                         "%u t %a",
                         k, rays[k].org.x, rays[k].org.y, rays[k].org.z, rays[k].dir.x,
                         rays[k].dir.y, rays[k].dir.z, hit.prim, hit.t, ref[k].prim, ref[k].t);
                if (getenv("HS_FUZZ_VERBOSE")) {
                    uint32_t q = want ? ref[k].prim : (hit.prim < h->ntris ? hit.prim : 0);
                    const hs_tri *tr = &h->tris[q];
                    fprintf(stderr,
                            "scene bounds (%a %a %a)..(%a %a %a); triangle %u:", h->bounds.lo.x,
                            h->bounds.lo.y, h->bounds.lo.z, h->bounds.hi.x, h->bounds.hi.y,
                            h->bounds.hi.z, q);
                    for (int v = 0; v < 3; v++)
                        fprintf(stderr, " (%a %a %a)", tr->v[v].x, tr->v[v].y, tr->v[v].z);
                    fprintf(stderr, "\n");
                }
                fail("closest hit differs from brute force", name, lazy, msg);
            }
        }
        if (lazy) {
            st = hs_accel_expand_all(t, &c, &err);
            if (st == HS_ERR_NOMEM) {
                hs_accel_free(t);
                continue;
            }
            if (st != HS_OK) fail("hs_accel_expand_all", name, lazy, err.msg);
            if (hs_accel_validate(t, &err) != HS_OK)
                fail("hs_accel_validate after expand_all", name, lazy, err.msg);
            if (eager && !same_accel(eager, t))
                fail("expanded lazy structure differs from the eager one", name, lazy, NULL);
            hs_accel_free(t);
        } else {
            eager = t;
        }
    }
    hs_accel_free(eager);
    return builds;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size > 8192) return 0;
    rd r = {data, size, 0};
    uint8_t f0 = u8(&r), fa = u8(&r), fs = u8(&r), fd = u8(&r), fg = u8(&r), fm = u8(&r);
    hs_scene *s = decode_scene(&r);
    if (!s) return 0;
    hs_err err;
    if (hs_scene_validate(s, &err) != HS_OK) fail("generated scene invalid", "-", 0, err.msg);
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    if (ss.triangles == 0 || ss.triangles > MAX_TRIS) {
        hs_scene_free(s);
        return 0;
    }
    hs_hier_opts ho = {(f0 & 2) ? 2u + fg % 8 : 0u};
    hs_hier *h = NULL;
    hs_status st = hs_hier_from_scene(s, &ho, &h, &err);
    if (st != HS_OK) {
        /* Coordinates that overflow float after transforming are bad input. */
        if (st != HS_ERR_INPUT) fail("hs_hier_from_scene", "-", 0, err.msg);
        hs_scene_free(s);
        return 0;
    }
    if (hs_hier_validate(h, &err) != HS_OK) fail("hs_hier_validate", "-", 0, err.msg);
    if (h->ntris == 0) {
        hs_hier_free(h);
        hs_scene_free(s);
        return 0;
    }
    /* Rays, the same for every builder. */
    uint64_t seed = 0x1234;
    for (size_t k = 0; k < size; k++) seed = seed * 131 + data[k];
    unsigned nrays = 8 + u8(&r) % 33;
    hs_ray rays[40];
    hs_hit ref[40];
    unsigned hits = 0;
    for (unsigned k = 0; k < nrays; k++) {
        rays[k] = make_ray(&r, h, &seed);
        hits += (unsigned)hs_brute_intersect(h, &rays[k], &ref[k]);
    }
    /* One builder per input (bits 3.. of the first byte), eager then lazy:
     * every builder is reached, and an input costs two builds. With
     * HS_FUZZ_ALL_BUILDERS set (the fuzz.replay_kd test) every input runs
     * through every registered builder, so that a regression input keeps
     * testing the builder it was found on when builders are added (which
     * moves the modulo). */
    fopts fo = {f0, fa, fs, fd, fm};
    int builds = 0;
    if (getenv("HS_FUZZ_ALL_BUILDERS")) {
        for (size_t i = 0; i < hs_accel_builder_count(); i++)
            builds += run_builder(hs_accel_builder_at(i), h, &fo, rays, ref, nrays);
    } else {
        builds = run_builder(hs_accel_builder_at((size_t)(f0 >> 3) % hs_accel_builder_count()), h,
                             &fo, rays, ref, nrays);
    }
    if (getenv("HS_FUZZ_VERBOSE"))
        fprintf(stderr, "fuzz_kd: %u triangles, %u hierarchy nodes, %u rays (%u hit), %d builds\n",
                h->ntris, h->nnodes, nrays, hits, builds);
    hs_hier_free(h);
    hs_scene_free(s);
    return 0;
}
