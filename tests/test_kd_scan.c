/* tests/test_kd_scan.c: the split evaluators (builders/sah_eval.h) against
 * brute force, and the `scan` k-d method on hand-made scenes. */
#include "check.h"
#include "testutil.h"
#include "kd_testlib.h"
#include "builders/sah_eval.h"

/* The rules the evaluators are called with: the defaults, with the
 * thin-slab rules as set_thin last set them (a test's before/after
 * switch; the tests run one at a time). */
static int t_thin = 1;
static int set_thin(int on) {
    int was = t_thin;
    t_thin = on != 0;
    return was;
}
static const hs_sah_rules *RU(const hs_sah *sah) {
    static hs_sah_rules r;
    hs_sah_rules_default(&r, sah);
    r.thin = t_thin;
    return &r;
}

/* ==== evaluators ======================================================== */

/* Random boxes on a coarse grid (shared bounds, flat boxes, boxes on the
 * voxel boundary), weights 1..4. */
static hs_wbox *random_boxes(size_t m, hs_aabb vox, int grid, uint64_t seed) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    hs_wbox *b = hs_xmalloc(m * sizeof *b);
    for (size_t i = 0; i < m; i++) {
        float lo[3], hi[3];
        for (int k = 0; k < 3; k++) {
            float vl = hs_vget(vox.lo, k), vh = hs_vget(vox.hi, k);
            float a = vl + (vh - vl) * (float)hs_rng_below(&r, (uint32_t)grid + 1) / grid;
            float c = vl + (vh - vl) * (float)hs_rng_below(&r, (uint32_t)grid + 1) / grid;
            if (hs_rng_below(&r, 5) == 0) c = a; /* flat */
            lo[k] = hs_minf(a, c);
            hi[k] = hs_maxf(a, c);
        }
        b[i].box = (hs_aabb){{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
        b[i].weight = 1 + hs_rng_below(&r, 4);
        b[i].id = (uint32_t)i;
    }
    return b;
}

/* O(m^2) reference: every bound strictly inside that passes the thin-slab
 * rule (a child under 16 floats and under 2^-10 of the voxel's largest
 * extent wide only when no box reaches into the other child), both planar
 * sides, and the plane 2^-20 of the extent inside a face that a flat box
 * lies on when no bound lies between it and the face and the voxel's face
 * across the axis is at least 2^-20 of half its area; all under the slab
 * rule (in a voxel whose extent on the axis is under 2^-16 of its largest,
 * boxes must reach into both children) (sah_eval.h). thin: the
 * set_thin setting. */
static double brute_best(const hs_wbox *b, size_t m, hs_aabb vox, const hs_sah *sah) {
    double best = INFINITY;
    double A = hs_aabb_area(vox);
    int flat = hs_aabb_flat(vox);
    int thin = set_thin(1);
    set_thin(thin);
    double ext[3], dmax = 0;
    for (int k = 0; k < 3; k++) {
        ext[k] = (double)hs_vget(vox.hi, k) - hs_vget(vox.lo, k);
        dmax = fmax(dmax, ext[k]);
    }
    for (int k = 0; k < 3; k++)
        for (size_t j = 0; j < 2 * m + 2; j++) {
            float vl = hs_vget(vox.lo, k), vh = hs_vget(vox.hi, k), p;
            double e1 = ext[(k + 1) % 3], e2 = ext[(k + 2) % 3];
            if (j < 2 * m) {
                p = j % 2 ? hs_vget(b[j / 2].box.hi, k) : hs_vget(b[j / 2].box.lo, k);
                if (thin && p > vl && p < vh) {
                    int tb = tu_floats_between(vl, p) < 16 && (double)p - vl < 0x1p-10 * dmax;
                    int ta = tu_floats_between(p, vh) < 16 && (double)vh - p < 0x1p-10 * dmax;
                    int below = 0, above = 0; /* boxes reaching into each child */
                    for (size_t i = 0; i < m; i++) {
                        below |= hs_vget(b[i].box.lo, k) < p;
                        above |= hs_vget(b[i].box.hi, k) > p;
                    }
                    if ((tb && above) || (ta && below)) continue;
                }
                if (thin && ext[k] < 0x1p-16 * dmax && p > vl && p < vh) { /* slab rule */
                    int below = 0, above = 0;
                    for (size_t i = 0; i < m; i++) {
                        below |= hs_vget(b[i].box.lo, k) < p;
                        above |= hs_vget(b[i].box.hi, k) > p;
                    }
                    if (!below || !above) continue;
                }
            } else {
                if (!(A > 0) || !(e1 * e2 >= 0x1p-20 * (A / 2))) continue;
                float face = j == 2 * m ? vl : vh, d = (vh - vl) * 0x1p-20f;
                p = j == 2 * m ? vl + d : vh - d;
                int any = 0, between = 0;
                for (size_t i = 0; i < m; i++) {
                    float lo = hs_vget(b[i].box.lo, k), hi = hs_vget(b[i].box.hi, k);
                    any |= lo == face && hi == face;
                    for (int q = 0; q < 2; q++) {
                        float x = q ? hi : lo;
                        between |= j == 2 * m ? (x > vl && x <= p) : (x >= p && x < vh);
                    }
                }
                if (!any || between) continue;
                if (thin && ext[k] < 0x1p-16 * dmax) { /* slab rule */
                    int below = 0, above = 0;
                    for (size_t i = 0; i < m; i++) {
                        below |= hs_vget(b[i].box.lo, k) < p;
                        above |= hs_vget(b[i].box.hi, k) > p;
                    }
                    if (!below || !above) continue;
                }
            }
            if (!(p > vl && p < vh)) continue;
            for (int pb = 0; pb < 2; pb++) {
                double nl = 0, nr = 0;
                for (size_t i = 0; i < m; i++) {
                    int s = hs_sah_side(&b[i].box, k, p, pb);
                    if (s & HS_SIDE_BELOW) nl += b[i].weight;
                    if (s & HS_SIDE_ABOVE) nr += b[i].weight;
                }
                double al, ar;
                hs_sah_halves(vox, k, p, &al, &ar);
                double c = hs_sah_split(sah, A, al, ar, nl, nr, flat);
                if (c < best) best = c;
            }
        }
    return best;
}

static void sweep_bruteforce(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{-1, 0, 2}, {3, 1, 2.5f}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    for (uint64_t seed = 1; seed <= 40; seed++) {
        size_t m = 1 + (size_t)(seed * 7 % 90);
        hs_wbox *b = random_boxes(m, vox, 8 + (int)(seed % 5), seed);
        hs_split sp;
        CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &sp, &err), &err);
        double ref = brute_best(b, m, vox, &sah);
        CHECK_MSG(fabs(sp.cost - ref) <= 1e-9 * ref, "seed %llu: sweep %.12g brute %.12g",
                  (unsigned long long)seed, sp.cost, ref);
        /* The reported counts are the ones of the chosen plane. */
        double nl = 0, nr = 0;
        for (size_t i = 0; i < m; i++) {
            int sd = hs_sah_side(&b[i].box, sp.axis, sp.pos, sp.planar_below);
            if (sd & HS_SIDE_BELOW) nl += b[i].weight;
            if (sd & HS_SIDE_ABOVE) nr += b[i].weight;
        }
        CHECK(nl == sp.nl && nr == sp.nr);
        CHECK(sp.pos > hs_vget(vox.lo, sp.axis) && sp.pos < hs_vget(vox.hi, sp.axis));
        hs_free(b);
    }
    hs_sah_scratch_free(s);
}

/* k floats above x (nextafterf k times). */
static float up_floats(float x, int k) {
    while (k-- > 0) x = nextafterf(x, INFINITY);
    return x;
}

/* Whether the plane (axis, pos) passes the thin-slab rule over b[0..m) in
 * vox, from its definition (as in brute_best). */
static int width_rule_holds(const hs_wbox *b, size_t m, hs_aabb vox, int k, float p) {
    double dmax = 0;
    for (int a = 0; a < 3; a++) dmax = fmax(dmax, (double)hs_vget(vox.hi, a) - hs_vget(vox.lo, a));
    float vl = hs_vget(vox.lo, k), vh = hs_vget(vox.hi, k);
    int tb = tu_floats_between(vl, p) < 16 && (double)p - vl < 0x1p-10 * dmax;
    int ta = tu_floats_between(p, vh) < 16 && (double)vh - p < 0x1p-10 * dmax;
    int below = 0, above = 0;
    for (size_t i = 0; i < m; i++) {
        below |= hs_vget(b[i].box.lo, k) < p;
        above |= hs_vget(b[i].box.hi, k) > p;
    }
    return !(tb && above) && !(ta && below);
}

/* The sweep against brute force where bounds lie a few floats from each
 * other and from the voxel's faces (grid values moved up by 0..24 floats),
 * with the thin-slab rule on and off: equal costs both ways, the rule
 * changes some optimum, and the scan (with refinement) never returns a
 * plane the rule forbids. */
static void thin_bruteforce(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{1, 1, 1}, {2, 1.5f, 3}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    int changed = 0;
    for (uint64_t seed = 1; seed <= 100; seed++) {
        size_t m = 4 + (size_t)(seed * 13 % 60);
        hs_wbox *b = random_boxes(m, vox, 4 + (int)(seed % 4), seed);
        hs_rng r;
        hs_rng_seed(&r, seed + 1000);
        for (size_t i = 0; i < m; i++) {
            float lo[3], hi[3];
            for (int k = 0; k < 3; k++) {
                float vh = hs_vget(vox.hi, k);
                int flat = hs_vget(b[i].box.lo, k) == hs_vget(b[i].box.hi, k);
                lo[k] = hs_minf(up_floats(hs_vget(b[i].box.lo, k), (int)hs_rng_below(&r, 25)), vh);
                hi[k] = flat
                            ? lo[k]
                            : hs_minf(up_floats(hs_vget(b[i].box.hi, k), (int)hs_rng_below(&r, 25)),
                                      vh);
                hi[k] = hs_maxf(hi[k], lo[k]);
            }
            b[i].box = (hs_aabb){{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}};
        }
        double cost[2];
        for (int on = 0; on < 2; on++) {
            int was = set_thin(on);
            hs_split sp;
            CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &sp, &err), &err);
            double ref = brute_best(b, m, vox, &sah);
            set_thin(was);
            CHECK_MSG(fabs(sp.cost - ref) <= 1e-9 * ref,
                      "seed %llu rule %d: sweep %.12g brute %.12g", (unsigned long long)seed, on,
                      sp.cost, ref);
            CHECK(!on || !sp.found || width_rule_holds(b, m, vox, sp.axis, sp.pos));
            cost[on] = sp.cost;
        }
        CHECK(cost[1] >= cost[0]);
        changed += cost[1] > cost[0];
        hs_free(b);
    }
    printf("  the rule changed the optimum in %d of 100 cases\n", changed);
    CHECK(changed >= 8);
    /* The scan and its refinement: 3000 boxes within floats of each other. */
    size_t m = 3000;
    hs_wbox *b = random_boxes(m, vox, 6, 77);
    hs_rng r;
    hs_rng_seed(&r, 78);
    for (size_t i = 0; i < m; i++)
        if (hs_vget(b[i].box.lo, 0) < hs_vget(b[i].box.hi, 0))
            b[i].box.hi.x = hs_minf(up_floats(b[i].box.lo.x, 1 + (int)hs_rng_below(&r, 20)), 2.0f);
    hs_split sc;
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 16, s, NULL, &sc, &err), &err);
    CHECK(sc.found && width_rule_holds(b, m, vox, sc.axis, sc.pos));
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* A wall two floats thick on the voxel's low x face (100 boxes tiling it)
 * crossed by 20 boxes reaching far into the voxel: without the thin-slab
 * rule the sweep (and the scan) cut the wall's slab off at its bound, two
 * floats from the face, with the crossing boxes on both sides; with it they
 * do not. Without the crossing boxes the same plane only cuts empty space
 * off the wall, and the rule keeps it. */
static void thin_slab(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{1, 0, 0}, {2, 1, 1}};
    size_t m = 120;
    hs_wbox *b = hs_xmalloc(m * sizeof *b);
    float wall = up_floats(1.0f, 2);
    for (size_t i = 0; i < 100; i++) {
        float y = (float)(i % 10) * 0.1f, z = (float)(i / 10) * 0.1f;
        b[i].box = (hs_aabb){{1.0f, y, z}, {wall, y + 0.1f, z + 0.1f}};
    }
    for (size_t i = 100; i < m; i++) {
        float y = 0.05f + (float)(i % 5) * 0.2f, z = 0.05f + (float)((i / 5) % 4) * 0.25f;
        b[i].box = (hs_aabb){{1.0f, y, z}, {1.9f, y + 0.01f, z + 0.01f}};
    }
    for (size_t i = 0; i < m; i++) {
        b[i].weight = 1;
        b[i].id = (uint32_t)i;
    }
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_split old, now, sc;
    int was = set_thin(0);
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &old, &err), &err);
    set_thin(was);
    printf("  without the rule: axis %d at %.9g (cost %.6g), below %g above %g\n", old.axis,
           (double)old.pos, old.cost, old.nl, old.nr);
    CHECK_MSG(old.axis == 0 && old.pos == wall && old.nl == (double)m && old.nr == 20.0,
              "the sweep without the rule chose axis %d at %.9g", old.axis, (double)old.pos);
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &now, &err), &err);
    printf("  with the rule: axis %d at %.9g (cost %.6g)\n", now.axis, (double)now.pos, now.cost);
    CHECK(now.found && !(now.axis == 0 && tu_floats_between(1.0f, now.pos) < 16));
    CHECK(now.cost > old.cost);
    CHECK(width_rule_holds(b, m, vox, now.axis, now.pos));
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 8, s, NULL, &sc, &err), &err);
    CHECK(sc.found && !(sc.axis == 0 && tu_floats_between(1.0f, sc.pos) < 16));
    /* The wall alone: its bound cuts only empty space off, and stays. */
    CHECK_OK(hs_sah_sweep(b, 100, vox, RU(&sah), s, NULL, &now, &err), &err);
    CHECK_MSG(now.axis == 0 && now.pos == wall && now.nl == 100.0 && now.nr == 0,
              "the wall alone: axis %d at %.9g", now.axis, (double)now.pos);
    CHECK_OK(hs_sah_scan(b, 100, vox, RU(&sah), 8, s, NULL, &sc, &err), &err);
    CHECK(sc.axis == 0 && sc.pos == wall);
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* Face candidates do not nest (the slab rule): four sheets covering the
 * floor of a cube get the face candidate 2^-20 of the height above the
 * floor; in the slab below that plane (the child holding them; its height
 * is under 2^-16 of its width) the same sheets get no plane on that axis
 * with an empty side, where the empty bonus alone would make the next
 * face candidate, 2^-40 of the height up, look cheaper than a leaf, and
 * the next, down to the depth cap; neither the sweep nor the scan's
 * samples. With a box reaching above the sheets inside the slab, the face
 * candidate separates them and stays. */
static void face_nesting(void) {
    hs_sah sah = hs_sah_default();
    size_t m = 4;
    hs_wbox b[4];
    for (size_t i = 0; i < m; i++) {
        b[i].box = (hs_aabb){{0, 0, 0}, {10, 10, 0}};
        b[i].weight = 1;
        b[i].id = (uint32_t)i;
    }
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_split sp;
    hs_aabb cube = {{0, 0, 0}, {10, 10, 10}};
    CHECK_OK(hs_sah_sweep(b, m, cube, RU(&sah), s, NULL, &sp, &err), &err);
    float up = 10.0f * 0x1p-20f;
    CHECK_MSG(sp.axis == 2 && sp.pos == up && sp.cost < hs_sah_leaf(&sah, 4.0),
              "cube: axis %d at %g", sp.axis, (double)sp.pos);
    CHECK(sp.cost == brute_best(b, m, cube, &sah));
    hs_aabb slab = {{0, 0, 0}, {10, 10, up}};
    /* The candidate the guard removes would beat the leaf. */
    double al, ar;
    hs_sah_halves(slab, 2, up * 0x1p-20f, &al, &ar);
    CHECK(hs_sah_split(&sah, hs_aabb_area(slab), al, ar, 4, 0, 0) < hs_sah_leaf(&sah, 4.0));
    int was = set_thin(0); /* as before the guard: the nested plane */
    CHECK_OK(hs_sah_sweep(b, m, slab, RU(&sah), s, NULL, &sp, &err), &err);
    set_thin(was);
    CHECK_MSG(sp.found && sp.axis == 2 && sp.pos == up * 0x1p-20f,
              "slab without the guard: axis %d at %g", sp.axis, (double)sp.pos);
    CHECK_OK(hs_sah_sweep(b, m, slab, RU(&sah), s, NULL, &sp, &err), &err);
    CHECK_MSG(!sp.found, "slab: a candidate on axis %d at %g", sp.axis, (double)sp.pos);
    CHECK(isinf(brute_best(b, m, slab, &sah)));
    CHECK_OK(hs_sah_scan(b, m, slab, RU(&sah), 2, s, NULL, &sp, &err), &err);
    CHECK(!sp.found);
    hs_wbox b5[5];
    memcpy(b5, b, sizeof b);
    b5[4] = (hs_wbox){{{0, 0, up * 0.5f}, {10, 10, up}}, 1, 4};
    CHECK_OK(hs_sah_sweep(b5, 5, slab, RU(&sah), s, NULL, &sp, &err), &err);
    CHECK(sp.cost == brute_best(b5, 5, slab, &sah));
    CHECK_MSG(sp.found && sp.axis == 2 && sp.pos == up * 0x1p-20f && sp.nl == 4 && sp.nr == 1,
              "slab with a box: axis %d at %g", sp.axis, (double)sp.pos);
    hs_sah_scratch_free(s);
}

/* Any order of the same boxes gives the same plane (lazy == eager relies on
 * it), for the sweep and the scan. */
static void order_independent(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {10, 10, 10}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    size_t m = 3000;
    hs_wbox *b = random_boxes(m, vox, 40, 99);
    hs_split a1, a2, b1, b2;
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &a1, &err), &err);
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 32, s, NULL, &b1, &err), &err);
    hs_rng r;
    hs_rng_seed(&r, 5);
    for (size_t i = m; i-- > 1;) {
        size_t j = hs_rng_below(&r, (uint32_t)i + 1);
        hs_wbox t = b[i];
        b[i] = b[j];
        b[j] = t;
    }
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &a2, &err), &err);
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 32, s, NULL, &b2, &err), &err);
    CHECK(a1.axis == a2.axis && a1.pos == a2.pos && a1.cost == a2.cost &&
          a1.planar_below == a2.planar_below);
    CHECK(b1.axis == b2.axis && b1.pos == b2.pos && b1.cost == b2.cost &&
          b1.planar_below == b2.planar_below && b1.candidates == b2.candidates);
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* Scan is never better than the exact optimum, costs far fewer planes, and
 * on smooth random input lands within a few percent of it. */
static void scan_vs_sweep(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {100, 50, 20}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    for (uint64_t seed = 1; seed <= 10; seed++) {
        size_t m = 2000 + 500 * seed;
        hs_wbox *b = random_boxes(m, vox, 100000, seed);
        hs_split ex, sc;
        hs_counters c1, c2;
        memset(&c1, 0, sizeof c1);
        memset(&c2, 0, sizeof c2);
        CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, &c1, &ex, &err), &err);
        CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 32, s, &c2, &sc, &err), &err);
        CHECK(sc.cost >= ex.cost * (1 - 1e-12));
        CHECK_MSG(sc.cost <= ex.cost * 1.03, "seed %llu: scan %g exact %g",
                  (unsigned long long)seed, sc.cost, ex.cost);
        CHECK(c2.candidates < c1.candidates / 4);
        CHECK(c2.sort_work < c1.sort_work / 4);
        CHECK_EQ_U(c1.candidates, ex.candidates);
        hs_free(b);
    }
    hs_sah_scratch_free(s);
}

/* The scan is linear in its input: each event is binned once at the top
 * and the adaptive refinement reads a shrinking interval (about 2 / (S + 1)
 * of the events per level), so events read stay under 2.5 per event given
 * at every size, and the one sort at the end is of at most 4 S events per
 * axis (or of events at one position). Checked on 10^3 to 10^6 boxes
 * with fine positions (no sheets). */
static void scan_linear(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {100, 50, 20}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    for (size_t m = 1000; m <= 1000000; m *= 10) {
        hs_wbox *b = random_boxes(m, vox, 1 << 22, 40 + m);
        hs_counters c;
        memset(&c, 0, sizeof c);
        hs_split sc;
        CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 32, s, &c, &sc, &err), &err);
        uint64_t given = 0; /* events the box API makes: 2 per box and axis, 1 if flat */
        for (size_t i = 0; i < m; i++)
            for (int k = 0; k < 3; k++)
                given += hs_vget(b[i].box.lo, k) == hs_vget(b[i].box.hi, k) ? 1 : 2;
        printf("m %zu: events read %llu of %llu given, sorted %llu, candidates %llu\n", m,
               (unsigned long long)c.events, (unsigned long long)given,
               (unsigned long long)c.sorted, (unsigned long long)c.candidates);
        CHECK(c.events >= given);
        CHECK_MSG(c.events * 2 <= given * 5, "m %zu: %llu events read", m,
                  (unsigned long long)c.events);
        CHECK_MSG(c.sorted <= 3 * 4 * 32, "m %zu: %llu sorted", m, (unsigned long long)c.sorted);
        CHECK(sc.found);
        hs_free(b);
    }
    hs_sah_scratch_free(s);
}

/* A ground sheet lying on the voxel's floor and nothing else low down: the
 * only plane that cuts the empty space off it lies just above the floor
 * (2^-20 of the voxel's height); the sweep and the scan both find it (without it the exact sweep
 * has no candidate at all on that axis and leaves the sheet in a tall leaf:
 * see builders/sah_eval.h, hs_sah_face_keys). */
static void face_candidates(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {10, 10, 10}};
    size_t m = 200;
    hs_wbox *b = hs_xmalloc(m * sizeof *b);
    for (size_t i = 0; i < m; i++) {
        float x = (float)(i % 20) * 0.5f, y = (float)(i / 20) * 1.0f;
        b[i].box = (hs_aabb){{x, y, 0}, {x + 0.5f, y + 1.0f, 0}};
        b[i].weight = 1;
        b[i].id = (uint32_t)i;
    }
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_split ex, sc;
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &ex, &err), &err);
    CHECK_OK(hs_sah_scan(b, 2, vox, RU(&sah), 32, s, NULL, &sc, &err), &err);
    float up = 10.0f * 0x1p-20f;
    CHECK_MSG(ex.axis == 2 && ex.pos == up, "sweep chose axis %d at %g", ex.axis, (double)ex.pos);
    CHECK(ex.nl == (double)m && ex.nr == 0);
    CHECK(ex.cost < hs_sah_leaf(&sah, (double)m));
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 16, s, NULL, &sc, &err), &err);
    CHECK_MSG(sc.axis == 2 && sc.pos == up, "scan chose axis %d at %g", sc.axis, (double)sc.pos);
    CHECK(sc.cost == ex.cost);
    /* The same on the ceiling: one float below it, the sheet above. */
    for (size_t i = 0; i < m; i++) b[i].box.lo.z = b[i].box.hi.z = 10;
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &ex, &err), &err);
    CHECK(ex.axis == 2 && ex.pos == 10.0f - 10.0f * 0x1p-20f && ex.nr == (double)m && ex.nl == 0);
    /* A box between the floor and that plane: no face candidate (its own
     * bound is the candidate there). */
    for (size_t i = 0; i < m; i++) b[i].box.lo.z = b[i].box.hi.z = 0;
    b[0].box.hi.z = 10.0f * 0x1p-21f;
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &ex, &err), &err);
    CHECK(ex.axis == 2 && ex.pos == 10.0f * 0x1p-21f);
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* A flat sheet of many boxes at x = 3.1372549 (off every sample) next to
 * sparse clutter: the exact optimum cuts exactly at the sheet, and the scan
 * must find that very plane through its refinement step. */
static void scan_finds_flat_sheet(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {10, 10, 10}};
    size_t m = 1500;
    hs_wbox *b = hs_xmalloc(m * sizeof *b);
    hs_rng r;
    hs_rng_seed(&r, 3);
    const float X = 3.1372549f;
    for (size_t i = 0; i < m; i++) {
        float y = (float)hs_rng_range(&r, 0, 9.5), z = (float)hs_rng_range(&r, 0, 9.5);
        if (i < 1200) {
            b[i].box = (hs_aabb){{X, y, z}, {X, y + 0.5f, z + 0.5f}};
        } else {
            float x = (float)hs_rng_range(&r, 0, 9.8);
            b[i].box = (hs_aabb){{x, y, z}, {x + 0.2f, y + 0.5f, z + 0.5f}};
        }
        b[i].weight = 1;
        b[i].id = (uint32_t)i;
    }
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_split ex, sc;
    CHECK_OK(hs_sah_sweep(b, m, vox, RU(&sah), s, NULL, &ex, &err), &err);
    CHECK_OK(hs_sah_scan(b, m, vox, RU(&sah), 32, s, NULL, &sc, &err), &err);
    CHECK(ex.axis == 0 && ex.pos == X);
    CHECK_MSG(sc.axis == 0 && sc.pos == X, "scan chose axis %d at %.9g", sc.axis, (double)sc.pos);
    CHECK(sc.cost == ex.cost);
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* Small inputs (m <= 2 S) are swept exactly; bad sample counts are refused. */
static void scan_small_is_sweep(void) {
    hs_sah sah = hs_sah_default();
    hs_aabb vox = {{0, 0, 0}, {1, 1, 1}};
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_wbox *b = random_boxes(64, vox, 16, 8);
    hs_split a, c;
    CHECK_OK(hs_sah_sweep(b, 64, vox, RU(&sah), s, NULL, &a, &err), &err);
    CHECK_OK(hs_sah_scan(b, 64, vox, RU(&sah), 32, s, NULL, &c, &err), &err);
    CHECK(a.cost == c.cost && a.pos == c.pos && a.axis == c.axis);
    CHECK(hs_sah_scan(b, 64, vox, RU(&sah), 1, s, NULL, &c, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "samples") != NULL);
    /* Nothing to split: no boxes, or a voxel flat on every axis. */
    CHECK_OK(hs_sah_sweep(b, 0, vox, RU(&sah), s, NULL, &a, &err), &err);
    CHECK(!a.found);
    hs_aabb pt = {{1, 1, 1}, {1, 1, 1}};
    for (int i = 0; i < 64; i++) b[i].box = pt;
    CHECK_OK(hs_sah_scan(b, 64, pt, RU(&sah), 32, s, NULL, &a, &err), &err);
    CHECK(!a.found);
    hs_free(b);
    hs_sah_scratch_free(s);
}

/* Event keys sort like the floats they hold (negative, -0, +0, huge). */
static void event_keys(void) {
    float v[] = {-1e30f, -2.5f, -1e-30f, -0.0f, 0.0f, 1e-30f, 1.0f, 3e38f};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        hs_sah_event e = hs_sah_event_make(v[i], HS_EV_PLANAR, 12345);
        CHECK(hs_sah_event_pos(e) == v[i]);
        CHECK(hs_sah_event_id(e) == 12345 && hs_sah_event_type(e) == HS_EV_PLANAR);
        if (i > 0) {
            hs_sah_event p = hs_sah_event_make(v[i - 1], HS_EV_END, 0);
            CHECK((e >> 32) >= (p >> 32));
            CHECK(((e >> 32) == (p >> 32)) == (v[i] == v[i - 1]));
        }
    }
    /* Every size class of the sort (insertion, quicksort, radix) orders by
     * (position, type); a stable sort keeps ties in input order (ids
     * ascending here), which the sort methods' leaves depend on. */
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_rng r;
    hs_rng_seed(&r, 11);
    const size_t sizes[] = {10, 60, 200, 900, 5000};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (int stable = 0; stable < 2; stable++) {
            size_t n = sizes[si];
            hs_sah_event *a = hs_xmalloc(n * sizeof *a);
            for (size_t i = 0; i < n; i++)
                a[i] = hs_sah_event_make((float)(int)hs_rng_range(&r, -20, 20),
                                         (unsigned)hs_rng_below(&r, 3), (uint32_t)i);
            hs_counters c;
            memset(&c, 0, sizeof c);
            CHECK_OK(hs_sah_sort(a, n, stable, s, &c, &err), &err);
            CHECK_EQ_U(c.sorted, n);
            for (size_t i = 1; i < n; i++) {
                CHECK(hs_sah_event_order(a[i]) >= hs_sah_event_order(a[i - 1]));
                if (stable && hs_sah_event_order(a[i]) == hs_sah_event_order(a[i - 1]))
                    CHECK_MSG(hs_sah_event_id(a[i]) > hs_sah_event_id(a[i - 1]),
                              "n %zu: stable sort reordered a tie", n);
            }
            hs_free(a);
        }
    hs_sah_scratch_free(s);
}

/* The merge (hs_sah_merge) equals the plain two-pointer merge (a's first
 * among equal (position, type), each list's order kept) at every ratio of
 * the two lengths: the branch-free path for comparable lengths and the
 * galloping one for a short b, with runs of ties across the two. */
static void event_merge(void) {
    hs_sah_scratch *s = hs_sah_scratch_new();
    hs_err err;
    hs_rng r;
    hs_rng_seed(&r, 12);
    const size_t sizes[][2] = {{0, 0},    {0, 5},    {7, 0},     {1, 1},  {300, 300}, {500, 40},
                               {1000, 3}, {2000, 1}, {5000, 17}, {64, 4}, {3, 900}};
    for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++)
        for (int range = 2; range <= 2000; range *= 10) {
            size_t na = sizes[si][0], nb = sizes[si][1];
            hs_sah_event *a = hs_xmalloc((na + 1) * sizeof *a),
                         *b = hs_xmalloc((nb + 1) * sizeof *b);
            hs_sah_event *o = hs_xmalloc((na + nb + 1) * sizeof *o);
            hs_sah_event *ref = hs_xmalloc((na + nb + 1) * sizeof *ref);
            for (size_t i = 0; i < na; i++)
                a[i] = hs_sah_event_make((float)(int)hs_rng_range(&r, 0, range),
                                         (unsigned)hs_rng_below(&r, 3), (uint32_t)i);
            for (size_t i = 0; i < nb; i++)
                b[i] = hs_sah_event_make((float)(int)hs_rng_range(&r, 0, range),
                                         (unsigned)hs_rng_below(&r, 3), (uint32_t)(100000 + i));
            hs_counters c;
            memset(&c, 0, sizeof c);
            CHECK_OK(hs_sah_sort(a, na, 1, s, &c, &err), &err);
            CHECK_OK(hs_sah_sort(b, nb, 1, s, &c, &err), &err);
            size_t i = 0, j = 0, k = 0;
            while (i < na || j < nb)
                ref[k++] = j < nb &&
                                   (i == na || hs_sah_event_order(b[j]) < hs_sah_event_order(a[i]))
                               ? b[j++]
                               : a[i++];
            hs_sah_merge(a, na, b, nb, o);
            CHECK_MSG(na + nb == 0 || memcmp(o, ref, (na + nb) * sizeof *o) == 0,
                      "merge of %zu and %zu events (positions 0..%d) differs", na, nb, range);
            hs_free(a);
            hs_free(b);
            hs_free(o);
            hs_free(ref);
        }
    hs_sah_scratch_free(s);
}

/* ==== the scan builder ================================================== */

static hs_kd_tree *build(const hs_hier *h, int lazy, hs_counters *c) {
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_SCAN);
    p.lazy = lazy;
    hs_kd_tree *t = NULL;
    hs_err err;
    if (c) memset(c, 0, sizeof *c);
    if (hs_kd_build(h, &p, c, &t, &err) != HS_OK) {
        fprintf(stderr, "build: %s\n", err.msg);
        return NULL;
    }
    return t;
}

static void check_scene(hs_scene *s) {
    hs_hier *h = tl_hier(s, 0);
    hs_scene_free(s);
    CHECK(h);
    hs_counters c1, c2;
    hs_kd_tree *t = build(h, 0, &c1), *t2 = build(h, 0, &c2);
    CHECK(t && t2);
    char msg[512];
    CHECK_MSG(tl_validate(t, msg), "%s", msg);
    CHECK(memcmp(&c1, &c2, sizeof c1) == 0); /* repeatable counters */
    CHECK(tl_same_node(t->root, t2->root, msg));
    CHECK_EQ_U(c1.nodes, t->nodes);
    CHECK_EQ_U(c1.prims_touched, h->ntris);
    CHECK(c1.candidates > 0 && c1.sift > 0);
    hs_kd_free(t);
    hs_kd_free(t2);
    hs_hier_free(h);
}

static void valid_soup(void) { check_scene(tl_soup(20000, 1, 0, 1.0, 1)); }
static void valid_courtyard(void) { check_scene(tl_courtyard(4, 4, 8, 2)); }
static void valid_hard(void) { check_scene(tl_hard(3)); }

/* Lazy build: the root's state needs every primitive (prims_touched = n
 * before the first split); fully expanded it is the eager tree. */
static void lazy_equals_eager(void) {
    hs_scene *s = tl_courtyard(4, 4, 8, 4);
    hs_hier *h = tl_hier(s, 0);
    hs_scene_free(s);
    CHECK(h);
    hs_counters ce, cl;
    hs_kd_tree *e = build(h, 0, &ce), *l = build(h, 1, &cl);
    CHECK(e && l);
    CHECK_EQ_U(l->nodes, 0);
    CHECK_EQ_U(cl.prims_touched, h->ntris);
    hs_counters cx;
    memset(&cx, 0, sizeof cx);
    CHECK(hs_kd_expand(l, l->root, &cx) < 3);
    CHECK_EQ_U(cx.sift, h->ntris); /* the first split sifts all n */
    hs_err err;
    CHECK_OK(hs_kd_expand_all(l, &cx, &err), &err);
    char msg[512];
    CHECK_MSG(tl_same_node(e->root, l->root, msg), "%s", msg);
    CHECK_EQ_U(e->nodes, l->nodes);
    CHECK_EQ_U(e->refs, l->refs);
    CHECK_MSG(tl_validate(l, msg), "%s", msg);
    /* Same work in the end, lazily or not. */
    hs_counters_add(&cl, &cx);
    CHECK_EQ_U(cl.candidates, ce.candidates);
    CHECK_EQ_U(cl.sift, ce.sift);
    hs_kd_free(e);
    hs_kd_free(l);
    hs_hier_free(h);
}

static void empty_scene(void) {
    hs_scene *s = hs_scene_new();
    hs_scene_add_root(s, hs_scene_add_node(s, "empty", NULL, HS_NONE));
    hs_hier *h = tl_hier(s, 0);
    hs_scene_free(s);
    CHECK(h);
    CHECK_EQ_U(h->ntris, 0);
    hs_kd_tree *t = build(h, 0, NULL);
    CHECK(t);
    CHECK(hs_kd_kind(t->root) == HS_KD_LEAF && t->root->u.count == 0);
    CHECK_EQ_U(t->nodes, 1);
    hs_kd_free(t);
    hs_hier_free(h);
}

/* Scan trees cost little more than the exact sweep would give: compare with
 * a scan run whose sample count makes every node an exact sweep. */
static void quality_vs_exact(void) {
    hs_scene *s = tl_soup(30000, 1, 0, 0.8, 6);
    hs_hier *h = tl_hier(s, 0);
    hs_scene_free(s);
    CHECK(h);
    hs_kd_params p;
    hs_kd_params_default(&p, HS_KD_SCAN);
    hs_kd_tree *a = NULL, *b = NULL;
    hs_err err;
    CHECK_OK(hs_kd_build(h, &p, NULL, &a, &err), &err);
    p.scan_samples = 4096; /* m <= 8192: exact below the top levels */
    CHECK_OK(hs_kd_build(h, &p, NULL, &b, &err), &err);
    double ca = tl_csam(a), cb = tl_csam(b);
    printf("C_SAM scan(32) %.3f scan(4096) %.3f\n", ca, cb);
    CHECK_MSG(ca <= cb * 1.05, "scan %g vs near-exact %g", ca, cb);
    hs_kd_free(a);
    hs_kd_free(b);
    hs_hier_free(h);
}

HS_TEST_MAIN(HS_CASE(sweep_bruteforce), HS_CASE(order_independent), HS_CASE(scan_vs_sweep),
             HS_CASE(scan_linear), HS_CASE(scan_finds_flat_sheet), HS_CASE(face_candidates),
             HS_CASE(thin_bruteforce), HS_CASE(thin_slab), HS_CASE(face_nesting),
             HS_CASE(scan_small_is_sweep), HS_CASE(event_keys), HS_CASE(event_merge),
             HS_CASE(valid_soup), HS_CASE(valid_courtyard), HS_CASE(valid_hard),
             HS_CASE(lazy_equals_eager), HS_CASE(empty_scene), HS_CASE(quality_vs_exact))
