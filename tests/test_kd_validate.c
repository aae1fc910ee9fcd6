/* tests/test_kd_validate.c: the k-d validator on small hand-built trees,
 * correct ones and ones made wrong on purpose (each must be detected). */
#include <math.h>

#include "builders/kd_validate.h"
#include "check.h"

/* ==== hand-built fixtures ============================================= */

static hs_tri tri3(float ax, float ay, float az, float bx, float by, float bz, float cx, float cy,
                   float cz) {
    hs_tri t = {{{ax, ay, az}, {bx, by, bz}, {cx, cy, cz}}};
    return t;
}

typedef struct fixture {
    hs_hier h;
    hs_tri tris[8];
    hs_kd_tree t;
    hs_kd_node nodes[16];
    uint32_t refs[8][8]; /* storage per leaf */
    int nnodes, nleafs;
} fixture;

static void fx_init(fixture *f, const hs_tri *tris, uint32_t n) {
    memset(f, 0, sizeof *f);
    if (n) memcpy(f->tris, tris, n * sizeof *tris);
    f->h.tris = f->tris;
    f->h.ntris = n;
    f->h.bounds = hs_aabb_empty();
    for (uint32_t i = 0; i < n; i++)
        f->h.bounds = hs_aabb_union(f->h.bounds, hs_tri_bounds(&tris[i]));
    f->t.hier = &f->h;
    f->t.bounds = f->h.bounds;
    f->t.params.max_depth = 8;
    f->t.root = &f->nodes[0];
    f->nnodes = 1;
}

/* Turns node n into an inner node and returns its two children. */
static hs_kd_node *fx_split(fixture *f, hs_kd_node *n, int axis, float pos) {
    n->kind = (uint32_t)axis;
    n->u.split = pos;
    n->p.child = &f->nodes[f->nnodes];
    f->nnodes += 2;
    return n->p.child;
}

static void fx_leaf(fixture *f, hs_kd_node *n, uint32_t cnt, const uint32_t *r) {
    n->kind = HS_KD_LEAF;
    n->u.count = cnt;
    if (cnt) memcpy(f->refs[f->nleafs], r, cnt * sizeof *r);
    n->p.refs = cnt ? f->refs[f->nleafs] : NULL;
    f->nleafs++;
}

/* Independent count of the tree's figures (what the driver would set). */
static void count(hs_kd_tree *t, const hs_kd_node *n, unsigned depth) {
    if (n->kind == HS_KD_UNBUILT) {
        t->unbuilt++;
        return;
    }
    t->nodes++;
    if (depth > t->depth_max) t->depth_max = depth;
    if (n->kind == HS_KD_LEAF) {
        t->leaves++;
        t->refs += n->u.count;
        return;
    }
    count(t, &n->p.child[0], depth + 1);
    count(t, &n->p.child[1], depth + 1);
}

static void fx_count(fixture *f) {
    f->t.nodes = f->t.leaves = f->t.refs = f->t.unbuilt = f->t.depth_max = 0;
    count(&f->t, f->t.root, 0);
}

/* Four triangles in the unit cube: 0 left of x = 0.5, 1 right of it,
 * 2 straddling it, 3 lying in the plane x = 0.5. */
static void four(fixture *f) {
    hs_tri tr[4] = {
        tri3(0.0f, 0.0f, 0.0f, 0.3f, 0.2f, 0.1f, 0.1f, 0.4f, 0.2f),
        tri3(0.6f, 0.5f, 0.5f, 1.0f, 1.0f, 1.0f, 0.9f, 0.6f, 0.7f),
        tri3(0.4f, 0.3f, 0.3f, 0.7f, 0.4f, 0.3f, 0.5f, 0.6f, 0.4f),
        tri3(0.5f, 0.1f, 0.1f, 0.5f, 0.8f, 0.2f, 0.5f, 0.3f, 0.9f),
    };
    fx_init(f, tr, 4);
}

/* root: x = 0.5; below {0, 2, 3}, above {1, 2}. */
static void four_tree(fixture *f, const uint32_t *lo, uint32_t nlo, const uint32_t *hi,
                      uint32_t nhi) {
    four(f);
    hs_kd_node *c = fx_split(f, f->t.root, 0, 0.5f);
    fx_leaf(f, &c[0], nlo, lo);
    fx_leaf(f, &c[1], nhi, hi);
    fx_count(f);
}

static const uint32_t LO[3] = {0, 2, 3}, HI[2] = {1, 2};

/* Expects failure with a message containing both needles. */
#define EXPECT_FAIL(t, clipped, needle1, needle2)                                  \
    do {                                                                           \
        hs_err e_;                                                                 \
        e_.msg[0] = 0;                                                             \
        hs_status s_ = hs_kd_validate((t), (clipped), &e_);                        \
        CHECK_MSG(s_ == HS_ERR_INTERNAL, "status %d, msg '%s'", (int)s_, e_.msg);  \
        CHECK_MSG(strstr(e_.msg, (needle1)) && strstr(e_.msg, (needle2)),          \
                  "message '%s' lacks '%s' / '%s'", e_.msg, (needle1), (needle2)); \
        printf("  detected: %s\n", e_.msg);                                        \
    } while (0)

/* ==== cases ============================================================ */

static void valid_small(void) {
    fixture f;
    hs_err err;
    four_tree(&f, LO, 3, HI, 2);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* The planar triangle may live on either side of its plane. */
    static const uint32_t lo2[2] = {0, 2}, hi2[3] = {1, 2, 3};
    four_tree(&f, lo2, 2, hi2, 3);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* ... or on both. */
    static const uint32_t hi3[3] = {1, 2, 3};
    four_tree(&f, LO, 3, hi3, 3);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    /* A single leaf holding everything is a valid (bad) tree. */
    static const uint32_t all[4] = {0, 1, 2, 3};
    four(&f);
    fx_leaf(&f, f.t.root, 4, all);
    fx_count(&f);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
}

static void empty_tree(void) {
    fixture f;
    hs_err err;
    fx_init(&f, NULL, 0);
    fx_leaf(&f, f.t.root, 0, NULL);
    fx_count(&f);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* No plane fits inside an empty voxel. */
    fx_init(&f, NULL, 0);
    hs_kd_node *c = fx_split(&f, f.t.root, 2, 0.0f);
    fx_leaf(&f, &c[0], 0, NULL);
    fx_leaf(&f, &c[1], 0, NULL);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 0, "root", "not strictly inside");
}

static void missing_ref(void) {
    fixture f;
    /* The straddler left out above. */
    static const uint32_t hi[1] = {1};
    four_tree(&f, LO, 3, hi, 1);
    EXPECT_FAIL(&f.t, 0, "primitive 2 ", "leaf root.1 ");
    EXPECT_FAIL(&f.t, 1, "primitive 2 ", "does not reference");
    /* The planar one on neither side. */
    static const uint32_t lo[2] = {0, 2};
    four_tree(&f, lo, 2, HI, 2);
    EXPECT_FAIL(&f.t, 0, "primitive 3 ", "does not reference");
    /* One entirely below, put above instead: missing below (and extra). */
    static const uint32_t lo3[2] = {2, 3}, hi3[3] = {0, 1, 2};
    four_tree(&f, lo3, 2, hi3, 3);
    EXPECT_FAIL(&f.t, 0, "primitive 0", "bounds miss");
}

static void extra_ref(void) {
    fixture f;
    static const uint32_t hi[3] = {1, 2, 0};
    four_tree(&f, LO, 3, hi, 3);
    EXPECT_FAIL(&f.t, 0, "leaf root.1 ", "bounds miss");
    static const uint32_t dup[3] = {1, 2, 1};
    four_tree(&f, LO, 3, dup, 3);
    EXPECT_FAIL(&f.t, 0, "leaf root.1 ", "twice");
    static const uint32_t bad[3] = {1, 2, 9};
    four_tree(&f, LO, 3, bad, 3);
    EXPECT_FAIL(&f.t, 0, "primitive 9", "there are 4");
    /* Null reference array with a non-zero count. */
    four_tree(&f, LO, 3, HI, 2);
    f.nodes[2].p.refs = NULL;
    EXPECT_FAIL(&f.t, 0, "leaf root.1 ", "no array");
}

static void plane_outside(void) {
    fixture f;
    four_tree(&f, LO, 3, HI, 2);
    f.nodes[0].u.split = 1.0f; /* on the voxel boundary */
    fx_count(&f);
    EXPECT_FAIL(&f.t, 0, "node root", "not strictly inside");
    f.nodes[0].u.split = 1.5f;
    EXPECT_FAIL(&f.t, 0, "node root", "not strictly inside");
    f.nodes[0].u.split = NAN;
    EXPECT_FAIL(&f.t, 0, "node root", "not strictly inside");
    /* A deeper plane inside the root voxel but outside its own voxel. */
    four(&f);
    hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.5f);
    hs_kd_node *d = fx_split(&f, &c[0], 0, 0.7f);
    static const uint32_t a[3] = {0, 2, 3};
    fx_leaf(&f, &d[0], 3, a);
    fx_leaf(&f, &d[1], 0, NULL);
    fx_leaf(&f, &c[1], 2, HI);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 0, "node root.0 ", "x = 0.699");
}

static void bad_counters(void) {
    fixture f;
    four_tree(&f, LO, 3, HI, 2);
    f.t.nodes++;
    EXPECT_FAIL(&f.t, 0, "counters", "nodes 4");
    fx_count(&f);
    f.t.refs = 4;
    EXPECT_FAIL(&f.t, 0, "counters", "refs 4 (5)");
    fx_count(&f);
    f.t.leaves = 1;
    EXPECT_FAIL(&f.t, 0, "counters", "leaves 1 (2)");
    fx_count(&f);
    f.t.depth_max = 3;
    EXPECT_FAIL(&f.t, 0, "counters", "depth_max 3 (1)");
    fx_count(&f);
    f.t.unbuilt = 1;
    EXPECT_FAIL(&f.t, 0, "counters", "unbuilt 1 (0)");
}

static void bad_kind(void) {
    fixture f;
    four_tree(&f, LO, 3, HI, 2);
    f.nodes[1].kind = 7;
    EXPECT_FAIL(&f.t, 0, "node root.0 ", "kind 7");
    /* Inner node where the depth cap forces a leaf. */
    four_tree(&f, LO, 3, HI, 2);
    f.t.params.max_depth = 1;
    hs_kd_node *c = fx_split(&f, &f.nodes[2], 1, 0.7f);
    static const uint32_t a[2] = {1, 2}, b[1] = {1};
    fx_leaf(&f, &c[0], 2, a);
    fx_leaf(&f, &c[1], 1, b);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 0, "node root.1 ", "depth cap 1");
    /* Inner node without children. */
    four_tree(&f, LO, 3, HI, 2);
    f.nodes[0].p.child = NULL;
    EXPECT_FAIL(&f.t, 0, "root", "without children");
}

static void outside_root(void) {
    fixture f;
    four_tree(&f, LO, 3, HI, 2);
    f.t.bounds.hi.x = 0.95f;
    EXPECT_FAIL(&f.t, 0, "primitive 1", "root voxel");
}

/* Clipped mode: a triangle whose bounds meet a voxel that the triangle
 * itself misses. T0 = (0,0,0) (1,0,0) (0,1,0) has x + y <= 1, so it misses
 * the corner voxel x >= 0.6, y >= 0.6. */
static void clipped_mode(void) {
    fixture f;
    hs_err err;
    hs_tri tr[2] = {tri3(0, 0, 0, 1, 0, 0, 0, 1, 0), tri3(0.9f, 0.9f, 0, 1, 1, 0, 0.95f, 1, 0.5f)};
    static const uint32_t both[2] = {0, 1}, zero[1] = {0}, one[1] = {1};
    for (int variant = 0; variant < 2; variant++) {
        fx_init(&f, tr, 2);
        hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.6f);
        fx_leaf(&f, &c[0], 1, zero);
        hs_kd_node *d = fx_split(&f, &c[1], 1, 0.6f);
        fx_leaf(&f, &d[0], 1, zero);
        if (variant == 0)
            fx_leaf(&f, &d[1], 2, both); /* bounds-valid, triangle-extra */
        else
            fx_leaf(&f, &d[1], 1, one); /* triangle-valid, bounds-missing */
        fx_count(&f);
        if (variant == 0) {
            CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
            EXPECT_FAIL(&f.t, 1, "leaf root.11 ", "primitive 0 (bounds");
        } else {
            CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
            EXPECT_FAIL(&f.t, 0, "primitive 0", "leaf root.11 ");
        }
    }
    /* Triangle-valid tree missing a triangle in a voxel it does enter. */
    fx_init(&f, tr, 2);
    hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.6f);
    fx_leaf(&f, &c[0], 1, zero);
    hs_kd_node *d = fx_split(&f, &c[1], 1, 0.3f);
    fx_leaf(&f, &d[0], 0, NULL); /* x >= 0.6, y <= 0.3: T0 enters it */
    fx_leaf(&f, &d[1], 2, both);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 1, "primitive 0", "leaf root.10 ");
}

/* Clipped mode decides soundness exactly: T0 (x + y <= 1, z = 0) misses
 * the corner voxel x >= 1/2, y >= 1/2 + 2^-21 by 2^-21 / sqrt 2, less than
 * the separating-axis tolerance (2^-21 of the scale) that once accepted
 * it; touching that corner (y >= 1/2) is fine. */
static void clipped_exact(void) {
    fixture f;
    hs_err err;
    hs_tri tr[1] = {tri3(0, 0, 0, 1, 0, 0, 0, 1, 0)};
    static const uint32_t zero[1] = {0};
    for (int miss = 0; miss < 2; miss++) {
        fx_init(&f, tr, 1);
        hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.5f);
        fx_leaf(&f, &c[0], 1, zero);
        hs_kd_node *d = fx_split(&f, &c[1], 1, miss ? 0.5f + 0x1p-21f : 0.5f);
        fx_leaf(&f, &d[0], 1, zero);
        fx_leaf(&f, &d[1], 1, zero);
        fx_count(&f);
        if (miss)
            EXPECT_FAIL(&f.t, 1, "leaf root.11 ", "triangle misses");
        else
            CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
        CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err); /* its bounds meet it */
    }
}

/* Touching counts as meeting (closed voxels); in-plane flat geometry. */
static void touching(void) {
    fixture f;
    hs_err err;
    /* T0 ends exactly at x = 0.5 from below, T1 starts there. */
    hs_tri tr[2] = {tri3(0, 0, 0, 0.5f, 0, 0, 0.5f, 1, 1), tri3(0.5f, 0, 0, 1, 1, 1, 0.5f, 1, 0)};
    static const uint32_t a[1] = {0}, b[1] = {1}, ab[2] = {0, 1};
    fx_init(&f, tr, 2);
    hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.5f);
    fx_leaf(&f, &c[0], 1, a);
    fx_leaf(&f, &c[1], 1, b);
    fx_count(&f);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* Referencing the toucher on the other side too is sound. */
    fx_init(&f, tr, 2);
    c = fx_split(&f, f.t.root, 0, 0.5f);
    fx_leaf(&f, &c[0], 2, ab);
    fx_leaf(&f, &c[1], 2, ab);
    fx_count(&f);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
}

static void unbuilt_skipped(void) {
    fixture f;
    hs_err err;
    four(&f);
    hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.5f);
    fx_leaf(&f, &c[0], 3, LO);
    c[1].kind = HS_KD_UNBUILT; /* nothing below it is checked */
    fx_count(&f);
    CHECK_EQ_U(f.t.unbuilt, 1);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* But the built part still is. */
    static const uint32_t lo[2] = {0, 3};
    fx_leaf(&f, &c[0], 2, lo);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 0, "primitive 2", "leaf root.0 ");
}

/* Degenerate triangles (a point, a segment) and a flat root voxel. */
static void degenerate(void) {
    fixture f;
    hs_err err;
    hs_tri tr[3] = {tri3(0.25f, 0.5f, 0, 0.25f, 0.5f, 0, 0.25f, 0.5f, 0),
                    tri3(0, 0, 0, 1, 1, 0, 0.5f, 0.5f, 0), tri3(0.7f, 0, 0, 1, 0, 0, 1, 0.2f, 0)};
    static const uint32_t a[2] = {0, 1}, b[2] = {1, 2};
    fx_init(&f, tr, 3); /* flat in z */
    hs_kd_node *c = fx_split(&f, f.t.root, 0, 0.5f);
    fx_leaf(&f, &c[0], 2, a);
    fx_leaf(&f, &c[1], 2, b);
    fx_count(&f);
    CHECK_OK(hs_kd_validate(&f.t, 0, &err), &err);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    static const uint32_t b2[1] = {1};
    fx_leaf(&f, &c[1], 1, b2);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 1, "primitive 2", "leaf root.1 ");
    /* A triangle referenced where it does not go. */
    static const uint32_t a3[3] = {0, 1, 2};
    fx_leaf(&f, &c[0], 3, a3);
    fx_leaf(&f, &c[1], 2, b);
    fx_count(&f);
    EXPECT_FAIL(&f.t, 1, "leaf root.0 ", "triangle misses");
}

/* A wall nearly parallel to the clip planes: primitive 4225 of the city
 * family (n 15000, seed 2, sort-clip), whose normal is about 1e4 times
 * longer in x than in y and z, alone in the tree of its path there: 24
 * splits down to a leaf of ~1e-6 that the exact triangle misses (CGAL),
 * each sibling a leaf referencing the triangle iff the exact triangle
 * meets it (meets[]; open: it meets the sibling's interior). 24 nested
 * clips in double drifted past a fixed tolerance of 2^-40 of the scale and
 * "reached" the last leaf: a false failure. The error radii do not, and
 * the validator still finds a reference dropped where the triangle
 * enters a sibling's interior (any of the deep ones, ~1e-6 wide). */
typedef struct pstep {
    int axis;
    float pos;
    int side;        /* which child the path takes */
    int meets, open; /* exact: the triangle meets the sibling (closed, open) */
} pstep;

static const pstep WALL_PATH[24] = {
    {0, -0x1.acdf78p+2f, 1, 0, 0}, {2, 0x1.6f2cccp+3f, 0, 0, 0},  {0, 0x1.44b05ap+5f, 0, 0, 0},
    {1, -0x1.20b0eep+5f, 1, 0, 0}, {1, 0x0p+0f, 0, 0, 0},         {0, 0x1.2e0062p+4f, 1, 0, 0},
    {1, -0x1.2e001ep+4f, 1, 0, 0}, {1, -0x1.1012f8p+2f, 1, 0, 0}, {0, 0x1.e1fd2ep+4f, 1, 0, 0},
    {1, -0x1.f4f144p+1f, 0, 0, 0}, {0, 0x1.26fd86p+5f, 1, 1, 0},  {2, 0x1.599204p+2f, 0, 0, 0},
    {0, 0x1.38fd36p+5f, 0, 0, 0},  {2, 0x1.aff5e2p+1f, 0, 1, 0},  {2, 0x1.598e6cp+0f, 1, 0, 0},
    {1, -0x1.101204p+2f, 1, 0, 0}, {0, 0x1.26fd8ap+5f, 0, 1, 0},  {2, 0x1.598f68p+0f, 0, 1, 1},
    {1, -0x1.1011e2p+2f, 0, 1, 1}, {1, -0x1.1011eap+2f, 1, 0, 0}, {2, 0x1.598eep+0f, 1, 0, 0},
    {0, 0x1.26fd88p+5f, 1, 1, 1},  {2, 0x1.598ee4p+0f, 0, 1, 1},  {1, -0x1.1011e6p+2f, 1, 1, 1},
};

typedef struct pathfx {
    hs_hier h;
    hs_tri tri;
    hs_kd_tree t;
    hs_kd_node nodes[49];
    uint32_t zero;
} pathfx;

/* drop: the level whose sibling loses its reference (-1: none). */
static void wall_tree(pathfx *f, int drop) {
    memset(f, 0, sizeof *f);
    f->tri = tri3(0x1.26fd88p+5f, -0x1.1011e8p+2f, 0x1.598ee2p+0f, 0x1.26fd8ap+5f, -0x1.f4f19cp+1f,
                  0x1.aff5e2p+1f, 0x1.26fd86p+5f, -0x1.f4f166p+1f, 0x1.598ef4p+0f);
    hs_aabb root = {{-0x1.2c003cp+7f, -0x1.2cp+7f, -0x1.9cb588p-10f},
                    {0x1.2c003cp+7f, 0x1.9001ep+5f, 0x1.e61a58p+6f}};
    f->h.tris = &f->tri;
    f->h.ntris = 1;
    f->h.bounds = root;
    f->t.hier = &f->h;
    f->t.bounds = root;
    f->t.params.max_depth = 26;
    f->t.root = &f->nodes[0];
    f->zero = 0;
    hs_kd_node *n = f->t.root;
    int used = 1;
    for (int d = 0; d < 24; d++) {
        const pstep *st = &WALL_PATH[d];
        n->kind = (uint32_t)st->axis;
        n->u.split = st->pos;
        n->p.child = &f->nodes[used];
        used += 2;
        hs_kd_node *sib = &n->p.child[!st->side];
        sib->kind = HS_KD_LEAF;
        sib->u.count = st->meets && d != drop ? 1 : 0;
        sib->p.refs = sib->u.count ? &f->zero : NULL;
        n = &n->p.child[st->side];
    }
    n->kind = HS_KD_LEAF; /* the exact triangle misses this one */
    n->u.count = 0;
    n->p.refs = NULL;
    f->t.nodes = 49;
    f->t.leaves = 25;
    f->t.depth_max = 24;
    for (int d = 0; d < 24; d++) f->t.refs += WALL_PATH[d].meets && d != drop;
}

static void near_parallel(void) {
    static pathfx f;
    hs_err err;
    wall_tree(&f, -1);
    CHECK_OK(hs_kd_validate(&f.t, 1, &err), &err);
    /* (Bounds mode rightly fails here: the triangle's bounds reach the
     * last leaf.) */
    CHECK(hs_kd_validate(&f.t, 0, &err) == HS_ERR_INTERNAL);
    /* Every sibling the exact triangle enters is required. */
    int required = 0;
    for (int d = 0; d < 24; d++) {
        if (!WALL_PATH[d].open) continue;
        wall_tree(&f, d);
        char path[40] = "root.";
        for (int i = 0; i < d; i++) path[5 + i] = (char)('0' + WALL_PATH[i].side);
        path[5 + d] = (char)('0' + !WALL_PATH[d].side);
        path[6 + d] = ' ';
        path[7 + d] = 0;
        EXPECT_FAIL(&f.t, 1, "primitive 0", path);
        required++;
    }
    CHECK_EQ_U(required, 5);
}

HS_TEST_MAIN(HS_CASE(valid_small), HS_CASE(empty_tree), HS_CASE(missing_ref), HS_CASE(extra_ref),
             HS_CASE(plane_outside), HS_CASE(bad_counters), HS_CASE(bad_kind),
             HS_CASE(outside_root), HS_CASE(clipped_mode), HS_CASE(touching),
             HS_CASE(unbuilt_skipped), HS_CASE(degenerate), HS_CASE(near_parallel),
             HS_CASE(clipped_exact))
