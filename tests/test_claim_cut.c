/* tests/test_claim_cut.c: `check cut` (proofs_check/claim_cut.h) and the
 * build record it replays (builders/build_record.h): the replay's rules on
 * records written by hand, one per violation; the measured controls (hier
 * and hier-scan, eager and lazy, on good and bad families, hold; the
 * record does not change the tree; the test-only overshoot fails; a soup
 * builder is bad input); the command end to end. */
#define _POSIX_C_SOURCE 200809L
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "jsonv.h"
#include "proofs_check/claim_cut.h"
#include "proofs_check/claim_fit.h"

/* CHECK for helpers that return a value: counts the failure, goes on. */
#define CHECK_V(cond)                                                                \
    do {                                                                             \
        if (!(cond)) {                                                               \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            hs_test_failures++;                                                      \
        }                                                                            \
    } while (0)

static hs_scene *g_scene;
static hs_hier *g_hier;

static int load(const char *family, uint64_t n) {
    hs_err err = {{0}};
    hs_hier_free(g_hier);
    hs_scene_free(g_scene);
    g_hier = NULL;
    g_scene = NULL;
    return hs_claim_scene(family, n, 1, 0, &g_scene, &g_hier, &err) == HS_OK;
}

static void unload(void) {
    hs_hier_free(g_hier);
    hs_scene_free(g_scene);
    g_hier = NULL;
    g_scene = NULL;
}

/* ==== the replay on records written by hand ============================ */

/* A child node of the root with at least one child of its own and one
 * direct primitive somewhere below: the courtyard hierarchy has both. */
static uint32_t inner_child(const hs_hier *h) {
    const hs_hnode *r = &h->nodes[0];
    for (uint32_t k = 0; k < r->nchildren; k++)
        if (h->nodes[r->child_first + k].nchildren) return r->child_first + k;
    return UINT32_MAX;
}

typedef struct replay {
    hs_build_record rec;
    hs_cut_replay *rp;
} replay;

static void start(replay *r) {
    r->rp = hs_claim_cut_recorder(g_hier, 50, 4, &r->rec);
    CHECK(r->rp != NULL);
}

static hs_claim_cut finish(replay *r) {
    hs_claim_cut x;
    CHECK_V(hs_claim_cut_finish(r->rp, &x));
    return x;
}

/* The root refines itself and splits its children between keys 1 and 2. */
static void root_split(replay *r) {
    const hs_hier *h = g_hier;
    const hs_build_record *b = &r->rec;
    uint32_t root = 0;
    b->read_node(b->ctx, 0); /* set-up */
    b->begin(b->ctx, 0, &root, 1, 1);
    b->read_node(b->ctx, 0);
    b->refine(b->ctx, 0);
    const hs_hnode *n = &h->nodes[0];
    for (uint32_t k = 0; k < n->ndirect; k++) b->read_prim(b->ctx, n->prim_first + k);
    uint32_t kids[64], nk = 0;
    for (uint32_t k = 0; k < n->nchildren && nk < 64; k++) {
        b->read_node(b->ctx, n->child_first + k);
        kids[nk++] = n->child_first + k;
    }
    b->cut(b->ctx, HS_REC_CUT_PLAIN, nk + n->ndirect, kids, nk);
    b->child(b->ctx, 1);
    b->child(b->ctx, 2);
    b->end(b->ctx, 0);
}

static void replay_rules(void) {
    CHECK(load("courtyard", 5000));
    const hs_hier *h = g_hier;
    uint32_t c = inner_child(h);
    CHECK(c != UINT32_MAX);
    uint32_t gc = h->nodes[c].child_first;
    const hs_build_record *b;
    replay r;

    /* A clean record: the root, then child 1 refines c. */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &c, 1, 1);
    b->read_node(b->ctx, c);
    b->refine(b->ctx, c);
    b->read_node(b->ctx, gc);
    b->cut(b->ctx, HS_REC_CUT_PLAIN, 2, &gc, 1);
    b->end(b->ctx, 1);
    hs_claim_cut x = finish(&r);
    CHECK_EQ_U(x.violations, 0);
    CHECK_EQ_U(x.nodes, 2);
    CHECK_EQ_U(x.leaves, 1);
    CHECK_EQ_U(x.refinements, 2);

    /* Reading a grandchild without refining its parent: below the cut. */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &c, 1, 1);
    b->read_node(b->ctx, gc);
    b->end(b->ctx, 1);
    x = finish(&r);
    CHECK_EQ_U(x.reads_below, 1);
    CHECK(x.violations == 1 && x.nexamples == 1 && strstr(x.example[0], "below"));

    /* Reading a primitive of an unrefined node. */
    uint32_t owner = UINT32_MAX;
    for (uint32_t i = 1; i < h->nnodes && owner == UINT32_MAX; i++)
        if (h->nodes[i].ndirect) owner = i;
    CHECK(owner != UINT32_MAX);
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &c, 1, 1);
    b->read_prim(b->ctx, h->nodes[owner].prim_first);
    b->end(b->ctx, 1);
    x = finish(&r);
    CHECK_EQ_U(x.prims_below, 1);

    /* Refining a node that is not in the cut; a child that starts from a
     * node its parent's cut does not hold. */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &gc, 1, 1);
    b->refine(b->ctx, c);
    b->end(b->ctx, 1);
    x = finish(&r);
    CHECK_EQ_U(x.bad_inherit, 1);
    CHECK_EQ_U(x.bad_refines, 1);

    /* A plain cut at the bound, an allowance cut past its bound, a net cut
     * that lists a node. */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &c, 1, 1);
    b->cut(b->ctx, HS_REC_CUT_PLAIN, 50 + h->fanout_max, &c, 1);
    b->cut(b->ctx, HS_REC_CUT_ALLOWANCE, 4 * (50 + h->fanout_max) + h->fanout_max, &c, 1);
    b->cut(b->ctx, HS_REC_CUT_NET, 10, &c, 1);
    b->end(b->ctx, 1);
    x = finish(&r);
    CHECK_EQ_U(x.over_plain, 1);
    CHECK_EQ_U(x.over_allowance, 1);
    CHECK_EQ_U(x.net_with_nodes, 1);
    CHECK_EQ_U(x.violations, 3);
    /* ... one below the bound is fine */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->begin(b->ctx, 1, &c, 1, 1);
    b->cut(b->ctx, HS_REC_CUT_PLAIN, 50 + h->fanout_max - 1, &c, 1);
    b->end(b->ctx, 1);
    x = finish(&r);
    CHECK_EQ_U(x.violations, 0);

    /* Out of order: a begin nobody announced, a read outside a node, a
     * node that never ends. */
    start(&r);
    b = &r.rec;
    root_split(&r);
    b->read_node(b->ctx, c);
    b->begin(b->ctx, 7, &c, 1, 1);
    x = finish(&r);
    CHECK(x.bad_sequence >= 3);
    unload();
}

/* ==== measured controls ================================================ */

static hs_claim_cut measure(const char *builder, int lazy, uint32_t overshoot, hs_check_result *r) {
    hs_claim_cut_opts o;
    hs_claim_cut_opts_default(&o);
    o.builder = hs_accel_builder_find(NULL, builder);
    CHECK_V(o.builder != NULL);
    hs_accel_params_default(o.builder, &o.accel);
    o.accel.lazy = lazy;
    o.overshoot = overshoot;
    hs_claim_cut x;
    memset(&x, 0, sizeof x);
    hs_err err = {{0}};
    hs_status st = hs_claim_cut_run(&o, g_hier, "test", &x, r, &err);
    if (st != HS_OK) fprintf(stderr, "%s: %s\n", builder, err.msg);
    CHECK_V(st == HS_OK);
    return x;
}

/* The record sees every node the tree has; it does not change the tree. */
static void record_complete(void) {
    CHECK(load("courtyard", 20000));
    const char *names[3] = {"hier", "hier-scan", "bvh-hier"};
    for (int i = 0; i < 3; i++) {
        const hs_accel_builder *b = hs_accel_builder_find(NULL, names[i]);
        hs_accel_params p;
        hs_accel_params_default(b, &p);
        hs_counters c0, c1;
        memset(&c0, 0, sizeof c0);
        memset(&c1, 0, sizeof c1);
        hs_accel *a0 = NULL, *a1 = NULL;
        hs_err err = {{0}};
        CHECK_OK(hs_accel_build(b, g_hier, &p, &c0, &a0, &err), &err);
        hs_build_record rec;
        hs_cut_replay *rp = hs_claim_cut_recorder(g_hier, p.a, p.dig, &rec);
        CHECK(rp != NULL);
        p.record = &rec;
        CHECK_OK(hs_accel_build(b, g_hier, &p, &c1, &a1, &err), &err);
        hs_claim_cut x;
        CHECK(hs_claim_cut_finish(rp, &x));
        hs_accel_stats s0, s1;
        hs_accel_stats_get(a0, &s0);
        hs_accel_stats_get(a1, &s1);
        CHECK_EQ_U(s0.nodes, s1.nodes);
        CHECK_EQ_U(s0.refs, s1.refs);
        CHECK_EQ_U(hs_counters_work(&c0), hs_counters_work(&c1));
        /* every output node is decided once and recorded once */
        CHECK_EQ_U(x.nodes, s1.nodes);
        CHECK_EQ_U(x.leaves, s1.leaves);
        CHECK_EQ_U(x.refinements, c1.refinements);
        CHECK_EQ_U(x.prim_reads, c1.prims_touched);
        CHECK_EQ_U(x.cuts[HS_REC_CUT_ALLOWANCE], c1.allowance);
        CHECK_EQ_U(x.violations, 0);
        hs_accel_free(a0);
        hs_accel_free(a1);
    }
    unload();
}

static void holds_families(void) {
    const char *fam[] = {"courtyard", "conference", "forest", "random", "overlap", "chain"};
    for (size_t f = 0; f < sizeof fam / sizeof fam[0]; f++) {
        CHECK(load(fam[f], 12000));
        for (int lazy = 0; lazy < 2; lazy++) {
            const char *names[3] = {"hier", "hier-scan", "bvh-hier"};
            for (int i = 0; i < 3; i++) {
                hs_check_result r;
                hs_claim_cut x = measure(names[i], lazy, 0, &r);
                printf("%s %s%s: %s (%s)\n", fam[f], names[i], lazy ? " lazy" : "",
                       hs_verdict_key(r.verdict), r.reason);
                CHECK(r.verdict == HS_VERDICT_HOLDS);
                CHECK(x.nodes > 1 && x.node_reads > 0 && x.prim_reads > 0);
                CHECK(x.x_max[HS_REC_CUT_PLAIN] < x.bound_plain);
                hs_check_free(&r);
            }
        }
        unload();
    }
}

/* The negative controls: refining past the bound fails; a soup builder
 * records nothing (bad input). */
static void overshoot_fails(void) {
    CHECK(load("courtyard", 8000));
    for (int lazy = 0; lazy < 4; lazy++) {
        hs_check_result r;
        hs_claim_cut x = measure(lazy < 2 ? "hier" : "bvh-hier", lazy & 1, 5, &r);
        CHECK(r.verdict == HS_VERDICT_FAILS);
        CHECK(x.over_plain > 0 && x.reads_below == 0 && x.prims_below == 0);
        CHECK(strstr(r.reason, "a + F_I"));
        hs_check_free(&r);
    }
    hs_claim_cut_opts o;
    hs_claim_cut_opts_default(&o);
    o.builder = hs_accel_builder_find("kd", "sort");
    hs_accel_params_default(o.builder, &o.accel);
    hs_claim_cut x;
    hs_check_result r;
    hs_err err = {{0}};
    CHECK(hs_claim_cut_run(&o, g_hier, "test", &x, &r, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "soup"));
    hs_check_free(&r);
    unload();
}

/* ==== the command ====================================================== */

static char out_buf[1 << 16];

static int run(const char *args) {
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s 2>&1", HS_HIERSAH_EXE, args);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out_buf, 1, sizeof out_buf - 1, p);
    out_buf[n] = 0;
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void cli_cut(void) {
    CHECK(run("check cut --help") == 0 && strstr(out_buf, "x < a + F_I"));
    CHECK(run("check --help") == 0 && strstr(out_buf, "check cut"));
    CHECK(run("check cut --family courtyard --n 10k") == 0 && strstr(out_buf, "HOLDS") &&
          strstr(out_buf, "F_I 3200"));
    CHECK(run("check cut --family conference --n 10k --kd hier --lazy --json") == 0);
    CHECK(json_valid(out_buf) && strstr(out_buf, "\"claim\":\"cut\"") &&
          strstr(out_buf, "\"verdict\":\"holds\""));
    CHECK(run("check cut --family courtyard --n 10k --kd sort") == 2 && strstr(out_buf, "soup"));
    CHECK(run("check cut --family nope") == 2);
    CHECK(run("check cut /nonexistent.glb") == 2);
    CHECK(run("check cut --bogus") == 2);
}

HS_TEST_MAIN(HS_CASE(replay_rules), HS_CASE(record_complete), HS_CASE(holds_families),
             HS_CASE(overshoot_fails), HS_CASE(cli_cut))
