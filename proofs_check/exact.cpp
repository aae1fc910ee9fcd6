// proofs_check/exact.cpp: the CGAL adapter behind proofs_check/exact.h.
//
// The only C++ translation unit of proofs_check/ (CGAL takes 10-13 s and
// ~700 MB to compile one): keep everything CGAL-related here. Compiled with
// -frounding-math (the hs_dep_cgal target), which CGAL's interval
// arithmetic needs. Every extern "C" entry point catches every exception.
#include "exact.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Interval_nt.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <new>
#include <stdexcept>
#include <utility>
#include <vector>

namespace {

typedef CGAL::Epick IK;
typedef CGAL::Epeck EK;
typedef CGAL::Interval_nt<false> IA; // needs the rounding mode set upward
typedef CGAL::Exact_rational QQ;

thread_local hs_exact_stats g_stats;

// ==== triangle / box clipping ===========================================

// Largest polygon the clip may produce. A convex polygon (a flat one too:
// a segment traversed there and back) gains at most one vertex per
// half-space, so a triangle stays below 3 + 6; the slack only guards
// against a bug.
enum { POLY_CAP = 32 };

template <class NT> struct V3 { NT c[3]; };

template <class NT> struct Poly {
    int n;
    V3<NT> v[POLY_CAP];
};

// out = the part of in with coordinate ax >= val (ge) or <= val (!ge),
// boundary included. A new vertex is constructed on the segment and its
// coordinate ax set to val, which is exact (it lies on the plane).
template <class NT>
void clip_half(Poly<NT> &out, const Poly<NT> &in, int ax, const NT &val, bool ge) {
    out.n = 0;
    if (in.n == 0) return;
    NT d[POLY_CAP];
    bool inside[POLY_CAP];
    for (int i = 0; i < in.n; i++) {
        d[i] = ge ? in.v[i].c[ax] - val : val - in.v[i].c[ax];
        inside[i] = static_cast<bool>(d[i] >= NT(0)); // throws when uncertain
    }
    for (int i = 0; i < in.n; i++) {
        int j = i + 1 == in.n ? 0 : i + 1;
        if (inside[i]) {
            if (out.n == POLY_CAP) throw std::length_error("exact clip: polygon too large");
            out.v[out.n++] = in.v[i];
        }
        if (inside[i] == inside[j]) continue;
        // A crossing; skip it when the inside end lies on the plane (it is
        // that end, already or soon emitted).
        if (inside[i] && !static_cast<bool>(d[i] > NT(0))) continue;
        if (inside[j] && !static_cast<bool>(d[j] > NT(0))) continue;
        NT lam = d[i] / (d[i] - d[j]);
        V3<NT> x;
        for (int k = 0; k < 3; k++)
            x.c[k] = k == ax ? val : in.v[i].c[k] + (in.v[j].c[k] - in.v[i].c[k]) * lam;
        if (out.n == POLY_CAP) throw std::length_error("exact clip: polygon too large");
        out.v[out.n++] = x;
    }
}

// Clips the triangle to the closed box [lo, hi]; returns the number of
// vertices left (0: misses the closed box) in p.
template <class NT>
int clip_tri(const hs_tri *t, const double lo[3], const double hi[3], Poly<NT> &p) {
    Poly<NT> q;
    p.n = 3;
    for (int i = 0; i < 3; i++) {
        p.v[i].c[0] = NT((double)t->v[i].x);
        p.v[i].c[1] = NT((double)t->v[i].y);
        p.v[i].c[2] = NT((double)t->v[i].z);
    }
    for (int ax = 0; ax < 3 && p.n; ax++) {
        clip_half(q, p, ax, NT(lo[ax]), true);
        clip_half(p, q, ax, NT(hi[ax]), false);
    }
    return p.n;
}

// Does the triangle meet the cell? (see exact.h for the centroid rule)
template <class NT>
bool cell_test(const hs_tri *t, const double lo[3], const double hi[3], unsigned open) {
    Poly<NT> p;
    int n = clip_tri<NT>(t, lo, hi, p);
    if (n == 0) return false;
    for (int ax = 0; ax < 3; ax++) {
        if (!(open & (1u << ax))) continue;
        NT s(0);
        for (int i = 0; i < n; i++) s += p.v[i].c[ax];
        NT nn((double)n);
        if (!static_cast<bool>(s > nn * NT(lo[ax]))) return false;
        if (!static_cast<bool>(s < nn * NT(hi[ax]))) return false;
    }
    return true;
}

bool finite_tri(const hs_tri *t) {
    for (int i = 0; i < 3; i++)
        if (!std::isfinite(t->v[i].x) || !std::isfinite(t->v[i].y) || !std::isfinite(t->v[i].z))
            return false;
    return true;
}

bool finite_box(hs_aabb b) {
    return std::isfinite(b.lo.x) && std::isfinite(b.lo.y) && std::isfinite(b.lo.z) &&
           std::isfinite(b.hi.x) && std::isfinite(b.hi.y) && std::isfinite(b.hi.z);
}

// Vertex shortcuts, exact on float input: 1 meets, 0 misses, -1 unknown.
int cell_shortcut(const hs_tri *t, const double lo[3], const double hi[3], unsigned open) {
    for (int ax = 0; ax < 3; ax++) {
        bool op = (open >> ax) & 1u;
        int below = 0, above = 0;
        for (int i = 0; i < 3; i++) {
            double x = hs_vget(t->v[i], ax);
            below += op ? x <= lo[ax] : x < lo[ax];
            above += op ? x >= hi[ax] : x > hi[ax];
        }
        if (below == 3 || above == 3) return 0;
    }
    for (int i = 0; i < 3; i++) {
        bool in = true;
        for (int ax = 0; ax < 3 && in; ax++) {
            double x = hs_vget(t->v[i], ax);
            in = ((open >> ax) & 1u) ? (x > lo[ax] && x < hi[ax]) : (x >= lo[ax] && x <= hi[ax]);
        }
        if (in) return 1;
    }
    return -1;
}

bool cell_exact(const hs_tri *t, const double lo[3], const double hi[3], unsigned open) {
    g_stats.tests++;
    try {
        CGAL::Protect_FPU_rounding<true> guard;
        return cell_test<IA>(t, lo, hi, open);
    } catch (CGAL::Uncertain_conversion_exception &) {
    }
    g_stats.fallbacks++;
    return cell_test<QQ>(t, lo, hi, open);
}

// Smallest float >= q (up) or largest float <= q (!up); q within float range
// since it is a coordinate of a clipped float triangle.
float round_q(const QQ &q, bool up) {
    float f = (float)CGAL::to_double(q);
    if (up) {
        while (QQ((double)f) < q) f = std::nextafter(f, INFINITY);
        for (;;) {
            float g = std::nextafter(f, -INFINITY);
            if (QQ((double)g) >= q)
                f = g;
            else
                break;
        }
    } else {
        while (QQ((double)f) > q) f = std::nextafter(f, -INFINITY);
        for (;;) {
            float g = std::nextafter(f, INFINITY);
            if (QQ((double)g) <= q)
                f = g;
            else
                break;
        }
    }
    return f;
}

void box_arrays(hs_aabb b, double lo[3], double hi[3]) {
    lo[0] = b.lo.x;
    lo[1] = b.lo.y;
    lo[2] = b.lo.z;
    hi[0] = b.hi.x;
    hi[1] = b.hi.y;
    hi[2] = b.hi.z;
}

hs_status fail_exception(hs_err *err, const char *what) {
    try {
        throw;
    } catch (const std::bad_alloc &) {
        return hs_fail(err, HS_ERR_NOMEM, "%s: out of memory", what);
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INTERNAL, "%s: %s", what, e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "%s: unknown exception", what);
    }
}

// ==== rays ===============================================================

IK::Point_3 ipt(hs_vec3 v) { return IK::Point_3(v.x, v.y, v.z); }
EK::Point_3 ept(hs_vec3 v) { return EK::Point_3(v.x, v.y, v.z); }

int dominant_axis(hs_vec3 d) {
    double ax = std::fabs(d.x), ay = std::fabs(d.y), az = std::fabs(d.z);
    return ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2);
}

double point_seg_dist(const double p[3], const double a[3], const double b[3]) {
    double ab[3], ap[3], l2 = 0, dt = 0;
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ap[k] = p[k] - a[k];
        l2 += ab[k] * ab[k];
        dt += ap[k] * ab[k];
    }
    double u = l2 > 0 ? std::min(1.0, std::max(0.0, dt / l2)) : 0.0, s = 0;
    for (int k = 0; k < 3; k++) {
        double e = ap[k] - u * ab[k];
        s += e * e;
    }
    return std::sqrt(s);
}

double edge_distance(const hs_tri *t, const double p[3]) {
    double v[3][3];
    for (int i = 0; i < 3; i++) {
        v[i][0] = t->v[i].x;
        v[i][1] = t->v[i].y;
        v[i][2] = t->v[i].z;
    }
    return std::min(point_seg_dist(p, v[0], v[1]),
                    std::min(point_seg_dist(p, v[1], v[2]), point_seg_dist(p, v[2], v[0])));
}

// One exact ray/triangle test; the exact t is kept for comparisons.
struct RayCtx {
    EK::Point_3 o;
    EK::Vector_3 d;
    EK::Ray_3 ray;
    IK::Ray_3 iray;
    bool use_iray; // the ray starts at o (tmin' = 0) and o + d is exact in
                   // double: Epick can filter
    bool bounded;
    EK::FT tmax;
    int k;
    double od[3], dd[3];
};

bool ray_usable(const hs_ray *r) {
    const float c[6] = {r->org.x, r->org.y, r->org.z, r->dir.x, r->dir.y, r->dir.z};
    for (float x : c)
        if (!std::isfinite(x)) return false;
    if (std::isnan(r->tmin) || std::isnan(r->tmax)) return false;
    return r->dir.x != 0.0f || r->dir.y != 0.0f || r->dir.z != 0.0f;
}

void ray_setup(RayCtx &c, const hs_ray *r) {
    c.o = ept(r->org);
    c.d = EK::Vector_3(r->dir.x, r->dir.y, r->dir.z);
    double tmin = r->tmin > 0 ? (double)r->tmin : 0.0;
    // Epick's Ray_3(p, v) stores p and the point p + v, rounded to double:
    // when that sum is not exact (a direction far smaller than the origin,
    // e.g. d = (0, -1, 0) at 1e30) the filter would test another ray, or a
    // degenerate one (p + v == p), and report misses the exact ray does
    // not have. Filter only when every p + v is exact (Two-Sum error 0).
    bool sum_exact = true;
    const float oc[3] = {r->org.x, r->org.y, r->org.z}, dc[3] = {r->dir.x, r->dir.y, r->dir.z};
    for (int k = 0; k < 3; k++) {
        double a = oc[k], b = dc[k], sm = a + b, bv = sm - a, av = sm - bv;
        if ((a - av) + (b - bv) != 0.0) sum_exact = false;
    }
    c.use_iray = tmin == 0.0 && sum_exact;
    c.ray = c.use_iray ? EK::Ray_3(c.o, c.d) : EK::Ray_3(c.o + c.d * EK::FT(tmin), c.d);
    c.iray = IK::Ray_3(ipt(r->org), IK::Vector_3(r->dir.x, r->dir.y, r->dir.z));
    c.bounded = std::isfinite(r->tmax);
    c.tmax = c.bounded ? EK::FT((double)r->tmax) : EK::FT(0);
    c.k = dominant_axis(r->dir);
    c.od[0] = r->org.x;
    c.od[1] = r->org.y;
    c.od[2] = r->org.z;
    c.dd[0] = r->dir.x;
    c.dd[1] = r->dir.y;
    c.dd[2] = r->dir.z;
}

EK::FT param_of(const RayCtx &c, const EK::Point_3 &p) { return (p[c.k] - c.o[c.k]) / c.d[c.k]; }

// Returns 1 on a hit (t, rt filled), 0 on a miss. A ray lying in the
// triangle's plane does not hit it (rt->coplanar says whether it meets it).
int ray_tri_exact(const RayCtx &c, const hs_tri *t, EK::FT *tout, hs_exact_rt *rt) {
    rt->hit = rt->coplanar = rt->degenerate = 0;
    rt->t = rt->edge_dist = 0;
    IK::Point_3 ia = ipt(t->v[0]), ib = ipt(t->v[1]), ic = ipt(t->v[2]);
    if (CGAL::collinear(ia, ib, ic)) {
        rt->degenerate = 1;
        return 0;
    }
    if (c.use_iray && !CGAL::do_intersect(c.iray, IK::Triangle_3(ia, ib, ic))) return 0;
    EK::Point_3 a = ept(t->v[0]), b = ept(t->v[1]), cc = ept(t->v[2]);
    EK::Triangle_3 tri(a, b, cc);
    auto res = CGAL::intersection(c.ray, tri);
    if (!res) return 0;
    if (CGAL::orientation(a, b, cc, c.o) == CGAL::COPLANAR &&
        CGAL::cross_product(b - a, cc - a) * c.d == 0) {
        rt->coplanar = 1;
        return 0;
    }
    const EK::Point_3 *p = boost::get<EK::Point_3>(&*res);
    if (!p) throw std::logic_error("ray/triangle intersection: a segment off the plane");
    EK::FT tt = param_of(c, *p);
    if (c.bounded && tt > c.tmax) return 0;
    *tout = tt;
    rt->hit = 1;
    rt->t = CGAL::to_double(tt) + 0.0; // no -0
    double q[3] = {CGAL::to_double(p->x()), CGAL::to_double(p->y()), CGAL::to_double(p->z())};
    rt->edge_dist = edge_distance(t, q);
    return 1;
}

} // namespace

struct hs_exact_oracle {
    const hs_hier *h;
    std::vector<float> lo[3], hi[3];
    double scale; // largest absolute coordinate of the triangles
};

extern "C" {

// ==== triangle / box ====================================================

hs_status hs_exact_tri_cell(const hs_tri *t, hs_aabb b, unsigned open_mask, int *meets,
                            hs_err *err) {
    *meets = 0;
    if (!t || !finite_tri(t))
        return hs_fail(err, HS_ERR_INPUT, "exact triangle/box: non-finite triangle");
    if (!finite_box(b)) return hs_fail(err, HS_ERR_INPUT, "exact triangle/box: non-finite box");
    double lo[3], hi[3];
    box_arrays(b, lo, hi);
    for (int ax = 0; ax < 3; ax++) {
        if (lo[ax] > hi[ax]) return HS_OK;                              // empty box
        if (((open_mask >> ax) & 1u) && lo[ax] == hi[ax]) return HS_OK; // empty interval
    }
    int s = cell_shortcut(t, lo, hi, open_mask);
    if (s >= 0) {
        *meets = s;
        return HS_OK;
    }
    try {
        *meets = cell_exact(t, lo, hi, open_mask) ? 1 : 0;
        return HS_OK;
    } catch (...) {
        return fail_exception(err, "exact triangle/box");
    }
}

int hs_exact_tri_box(const hs_tri *t, hs_aabb b, int open) {
    int m = 0;
    hs_err err;
    if (hs_exact_tri_cell(t, b, open ? HS_EXACT_OPEN_ALL : 0u, &m, &err) != HS_OK) return -1;
    return m;
}

hs_status hs_exact_clip_bounds(const hs_tri *t, hs_aabb b, hs_aabb *out, hs_err *err) {
    *out = hs_aabb_empty();
    if (!t || !finite_tri(t)) return hs_fail(err, HS_ERR_INPUT, "exact clip: non-finite triangle");
    if (!finite_box(b)) return hs_fail(err, HS_ERR_INPUT, "exact clip: non-finite box");
    if (hs_aabb_is_empty(b)) return HS_OK;
    try {
        double lo[3], hi[3];
        box_arrays(b, lo, hi);
        g_stats.tests++;
        g_stats.fallbacks++;
        Poly<QQ> p;
        int n = clip_tri<QQ>(t, lo, hi, p);
        if (n == 0) return HS_OK;
        float r[2][3];
        for (int ax = 0; ax < 3; ax++) {
            QQ mn = p.v[0].c[ax], mx = p.v[0].c[ax];
            for (int i = 1; i < n; i++) {
                if (p.v[i].c[ax] < mn) mn = p.v[i].c[ax];
                if (p.v[i].c[ax] > mx) mx = p.v[i].c[ax];
            }
            r[0][ax] = round_q(mn, false);
            r[1][ax] = round_q(mx, true);
        }
        out->lo = hs_vec3{r[0][0], r[0][1], r[0][2]};
        out->hi = hs_vec3{r[1][0], r[1][1], r[1][2]};
        return HS_OK;
    } catch (...) {
        return fail_exception(err, "exact clip");
    }
}

int hs_exact_tri_box_cgal(const hs_tri *t, hs_aabb b, int open) {
    if (!t || !finite_tri(t) || !finite_box(b)) return -1;
    if (!(b.lo.x < b.hi.x && b.lo.y < b.hi.y && b.lo.z < b.hi.z)) return -1;
    try {
        IK::Point_3 a = ipt(t->v[0]), bb = ipt(t->v[1]), c = ipt(t->v[2]);
        if (CGAL::collinear(a, bb, c)) return -1;
        if (!open) {
            IK::Iso_cuboid_3 box(ipt(b.lo), ipt(b.hi));
            return CGAL::do_intersect(IK::Triangle_3(a, bb, c), box) ? 1 : 0;
        }
        EK::Iso_cuboid_3 box(ept(b.lo), ept(b.hi));
        EK::Triangle_3 tri(ept(t->v[0]), ept(t->v[1]), ept(t->v[2]));
        auto res = CGAL::intersection(box, tri);
        if (!res) return 0;
        std::vector<EK::Point_3> pts;
        if (const EK::Point_3 *p = boost::get<EK::Point_3>(&*res)) {
            pts.push_back(*p);
        } else if (const EK::Segment_3 *s = boost::get<EK::Segment_3>(&*res)) {
            pts.push_back(s->source());
            pts.push_back(s->target());
        } else if (const EK::Triangle_3 *tr = boost::get<EK::Triangle_3>(&*res)) {
            for (int i = 0; i < 3; i++) pts.push_back(tr->vertex(i));
        } else if (const std::vector<EK::Point_3> *v = boost::get<std::vector<EK::Point_3>>(
                       &*res)) {
            pts = *v;
        }
        if (pts.empty()) return 0;
        EK::FT n((double)pts.size());
        EK::Point_3 lo = ept(b.lo), hi = ept(b.hi);
        for (int ax = 0; ax < 3; ax++) {
            EK::FT s(0);
            for (const EK::Point_3 &p : pts) s += p[ax];
            if (!(s > n * lo[ax] && s < n * hi[ax])) return 0;
        }
        return 1;
    } catch (...) {
        return -1;
    }
}

void hs_exact_stats_get(hs_exact_stats *out) { *out = g_stats; }
void hs_exact_stats_reset(void) { g_stats = hs_exact_stats{0, 0}; }

// ==== rays ==============================================================

int hs_exact_ray_ok(const hs_ray *r) { return r && ray_usable(r) ? 1 : 0; }

hs_status hs_exact_ray_tri(const hs_ray *r, const hs_tri *t, hs_exact_rt *out, hs_err *err) {
    *out = hs_exact_rt{0, 0, 0, 0.0, 0.0};
    if (!r || !ray_usable(r)) return hs_fail(err, HS_ERR_INPUT, "exact ray: unusable ray");
    if (!t || !finite_tri(t)) return hs_fail(err, HS_ERR_INPUT, "exact ray: non-finite triangle");
    try {
        RayCtx c;
        ray_setup(c, r);
        EK::FT tt;
        ray_tri_exact(c, t, &tt, out);
        return HS_OK;
    } catch (...) {
        return fail_exception(err, "exact ray/triangle");
    }
}

hs_status hs_exact_ray_cmp(const hs_ray *r, const hs_tri *a, const hs_tri *b, int *cmp,
                           hs_err *err) {
    *cmp = 0;
    if (!r || !ray_usable(r)) return hs_fail(err, HS_ERR_INPUT, "exact ray: unusable ray");
    if (!a || !b || !finite_tri(a) || !finite_tri(b))
        return hs_fail(err, HS_ERR_INPUT, "exact ray: non-finite triangle");
    try {
        RayCtx c;
        ray_setup(c, r);
        EK::FT ta, tb;
        hs_exact_rt ra, rb;
        if (!ray_tri_exact(c, a, &ta, &ra) || !ray_tri_exact(c, b, &tb, &rb))
            return hs_fail(err, HS_ERR_INPUT, "exact ray compare: a triangle is not hit");
        *cmp = ta < tb ? -1 : (tb < ta ? 1 : 0);
        return HS_OK;
    } catch (...) {
        return fail_exception(err, "exact ray compare");
    }
}

hs_status hs_exact_oracle_new(const hs_hier *h, hs_exact_oracle **out, hs_err *err) {
    *out = nullptr;
    if (!h || (h->ntris && !h->tris))
        return hs_fail(err, HS_ERR_INPUT, "exact oracle: no hierarchy");
    hs_exact_oracle *o = nullptr;
    try {
        o = new hs_exact_oracle;
        o->h = h;
        o->scale = 0;
        for (int k = 0; k < 3; k++) {
            o->lo[k].resize(h->ntris);
            o->hi[k].resize(h->ntris);
        }
        for (uint32_t i = 0; i < h->ntris; i++) {
            const hs_tri *t = &h->tris[i];
            if (!finite_tri(t)) {
                delete o;
                return hs_fail(err, HS_ERR_INPUT, "exact oracle: triangle %u is not finite", i);
            }
            hs_aabb b = hs_tri_bounds(t);
            const float l[3] = {b.lo.x, b.lo.y, b.lo.z}, u[3] = {b.hi.x, b.hi.y, b.hi.z};
            for (int k = 0; k < 3; k++) {
                o->lo[k][i] = l[k];
                o->hi[k][i] = u[k];
                o->scale = std::max(o->scale,
                                    std::max(std::fabs((double)l[k]), std::fabs((double)u[k])));
            }
        }
        *out = o;
        return HS_OK;
    } catch (...) {
        delete o;
        return fail_exception(err, "exact oracle");
    }
}

void hs_exact_oracle_free(hs_exact_oracle *o) { delete o; }

hs_status hs_exact_oracle_first_hit(const hs_exact_oracle *o, const hs_ray *ray, hs_exact_hit *hit,
                                    hs_err *err) {
    *hit = hs_exact_hit();
    hit->prim = HS_NONE;
    if (!o) return hs_fail(err, HS_ERR_INPUT, "exact first hit: no oracle");
    if (!ray || !ray_usable(ray))
        return hs_fail(err, HS_ERR_INPUT, "exact first hit: unusable ray");
    try {
        RayCtx c;
        ray_setup(c, ray);
        const double od[3] = {c.od[0], c.od[1], c.od[2]}, dd[3] = {c.dd[0], c.dd[1], c.dd[2]};
        double scale = o->scale;
        for (int k = 0; k < 3; k++) scale = std::max(scale, std::fabs(od[k]));
        // Boxes grown by 2^-30 of the scale: the double slab test below
        // errs by ~2^-51 of it, so a triangle the exact ray hits at t has
        // its grown box met at an entry <= t (exact.h).
        const double grow = std::ldexp(scale, -30) + 0x1p-140;
        double inv[3];
        for (int k = 0; k < 3; k++) inv[k] = dd[k] != 0 ? 1.0 / dd[k] : 0.0;
        const double t_lo = ray->tmin > 0 ? (double)ray->tmin : 0.0;
        const double t_hi = (double)ray->tmax;
        std::vector<std::pair<double, uint32_t>> cand;
        const uint32_t n = o->h->ntris;
        const float *lo[3] = {o->lo[0].data(), o->lo[1].data(), o->lo[2].data()};
        const float *hi[3] = {o->hi[0].data(), o->hi[1].data(), o->hi[2].data()};
        for (uint32_t i = 0; i < n; i++) {
            double t0 = t_lo, t1 = t_hi;
            bool ok = true;
            for (int k = 0; k < 3 && ok; k++) {
                double l = (double)lo[k][i] - grow, u = (double)hi[k][i] + grow;
                if (dd[k] == 0) {
                    ok = od[k] >= l && od[k] <= u;
                } else {
                    double ta = (l - od[k]) * inv[k], tb = (u - od[k]) * inv[k];
                    if (ta > tb) std::swap(ta, tb);
                    t0 = std::max(t0, ta);
                    t1 = std::min(t1, tb);
                    ok = t0 <= t1;
                }
            }
            if (ok) cand.emplace_back(t0, i);
        }
        hit->candidates = cand.size();
        std::sort(cand.begin(), cand.end());
        bool have = false;
        EK::FT best;
        std::vector<uint32_t> ties;
        hs_exact_rt best_rt = hs_exact_rt{0, 0, 0, 0.0, 0.0};
        uint32_t best_prim = HS_NONE;
        for (const auto &cd : cand) {
            if (have && EK::FT(cd.first) > best) break;
            EK::FT tt;
            hs_exact_rt rt;
            hit->exact_tests++;
            if (!ray_tri_exact(c, &o->h->tris[cd.second], &tt, &rt)) {
                hit->coplanar_skipped += rt.coplanar;
                continue;
            }
            if (!have || tt < best) {
                have = true;
                best = tt;
                ties.assign(1, cd.second);
                best_rt = rt;
                best_prim = cd.second;
            } else if (tt == best) {
                ties.push_back(cd.second);
            }
        }
        if (!have) return HS_OK;
        std::sort(ties.begin(), ties.end());
        hit->hit = 1;
        hit->t = CGAL::to_double(best) + 0.0;
        hit->prim = ties[0];
        hit->nties = (uint32_t)ties.size();
        for (size_t i = 0; i < ties.size() && i < HS_EXACT_MAX_TIES; i++) hit->ties[i] = ties[i];
        // The edge distance and plane flag of the lowest index (the one
        // reported), which may not be the first one found.
        if (ties[0] != best_prim) {
            EK::FT tt;
            hs_exact_rt rt;
            if (ray_tri_exact(c, &o->h->tris[ties[0]], &tt, &rt)) best_rt = rt;
        }
        hit->edge_dist = best_rt.edge_dist;
        return HS_OK;
    } catch (...) {
        return fail_exception(err, "exact first hit");
    }
}

hs_status hs_exact_first_hit(const hs_hier *h, const hs_ray *ray, hs_exact_hit *hit, hs_err *err) {
    hs_exact_oracle *o = nullptr;
    *hit = hs_exact_hit();
    hit->prim = HS_NONE;
    hs_status st = hs_exact_oracle_new(h, &o, err);
    if (st != HS_OK) return st;
    st = hs_exact_oracle_first_hit(o, ray, hit, err);
    hs_exact_oracle_free(o);
    return st;
}

} // extern "C"
