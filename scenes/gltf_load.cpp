/* scenes/gltf_load.cpp: glTF import, the tinygltf adapter (gltf.h).
 *
 * tinygltf 2.7.0 accepts many malformed files silently and reads out of
 * bounds on some of them, so import runs in four phases, each one
 * rejecting what the next would mishandle:
 *  1. container: read the file (a regular file only); check the .glb
 *     header and chunk lengths (gltf_check.c);
 *  2. JSON (gltf_json.cpp): asset.version, the type and the references of
 *     every core glTF 2.0 property, required extensions, the byte ranges of
 *     buffers, bufferViews and accessors (overflow-checked); external
 *     buffers are read there, inside the scene file's folder unless allowed;
 *  3. tinygltf: parses the JSON and takes the buffers from memory through
 *     file-system callbacks that open nothing; images are never read or
 *     decoded (the image callback ignores them);
 *  4. geometry: the declared mesh sizes and the instanced scene are checked
 *     against the limits (hs_gltf_opts), then POSITION and indices are
 *     decoded (strides, offsets, normalized and sparse accessors, every
 *     range checked again against the loaded buffers), their values, the
 *     node graph (cycles), transforms and cameras checked, and the hs_scene
 *     built.
 *
 * Mapping: glTF node i is hs_node i and glTF mesh i is hs_mesh i (all its
 * TRIANGLES primitives merged; a POSITION accessor shared by primitives is
 * decoded once). A node listed as a child of several parents is instancing
 * (a DAG), not an error; a cycle is. */
#include "scenes/gltf_int.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include <tiny_gltf.h>

#include "scenes/hier.h"
#include "scenes/xform.h"

namespace hs_gltf {
namespace {

const double kPi = 3.14159265358979323846;

double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm3(const double a[3]) { return std::sqrt(dot3(a, a)); }

/* ==== tinygltf ======================================================== */

bool skip_image(tinygltf::Image *, const int, std::string *, std::string *, int, int,
                const unsigned char *, int, void *) {
    return true; /* no pixels needed */
}

/* ==== accessor decoding =============================================== */

double read_comp(const unsigned char *p, int ct, bool norm) {
    switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
        int8_t v;
        memcpy(&v, p, 1);
        return norm ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return norm ? *p / 255.0 : *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t v;
        memcpy(&v, p, 2);
        return norm ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t v;
        memcpy(&v, p, 2);
        return norm ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t v;
        memcpy(&v, p, 4);
        return v;
    }
    default: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    }
}

uint32_t read_uint(const unsigned char *p, int ct) {
    if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) return *p;
    if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

/* The bytes of count elements of es bytes, stride apart, from byte off of
 * bufferView bv, checked against the view and the loaded buffer (the JSON
 * phase checked the same ranges; this guards what tinygltf parsed). */
const unsigned char *view_span(const tinygltf::Model &m, int bv, uint64_t off, uint64_t stride,
                               uint64_t count, uint64_t es, const char *what) {
    if (bv < 0 || (size_t)bv >= m.bufferViews.size())
        fail(HS_ERR_INPUT, "%s: no bufferView %d", what, bv);
    const tinygltf::BufferView &v = m.bufferViews[(size_t)bv];
    if (v.buffer < 0 || (size_t)v.buffer >= m.buffers.size())
        fail(HS_ERR_INPUT, "%s: bufferView %d has no buffer", what, bv);
    const std::vector<unsigned char> &d = m.buffers[(size_t)v.buffer].data;
    uint64_t end;
    if (!hs__range_in(v.byteOffset, v.byteLength, d.size()) ||
        !hs__span_end(off, stride, count, es, &end) || end > v.byteLength)
        fail(HS_ERR_INPUT,
             "%s: bufferView %d: %llu elements from offset %llu run past its %llu bytes", what, bv,
             (unsigned long long)count, (unsigned long long)off, (unsigned long long)v.byteLength);
    return d.data() + v.byteOffset + off;
}

/* Applies a sparse accessor's substitutions: for each (index, value),
 * set(element, pointer to the packed value). */
template <class Set>
void apply_sparse(const tinygltf::Model &m, const tinygltf::Accessor &a, size_t esize,
                  const char *what, Set set) {
    const auto &sp = a.sparse;
    int ics = hs__gl_comp_size(sp.indices.componentType);
    if (sp.count < 1 || (size_t)sp.count > a.count || !ics)
        fail(HS_ERR_INPUT, "%s: sparse count %d is not in [1, %zu]", what, sp.count, a.count);
    const unsigned char *ip = view_span(m, sp.indices.bufferView, (uint64_t)sp.indices.byteOffset,
                                        (uint64_t)ics, (uint64_t)sp.count, (uint64_t)ics, what);
    const unsigned char *vp = view_span(m, sp.values.bufferView, (uint64_t)sp.values.byteOffset,
                                        esize, (uint64_t)sp.count, esize, what);
    uint64_t prev = 0;
    for (size_t k = 0; k < (size_t)sp.count; k++) {
        uint32_t e = read_uint(ip + k * ics, sp.indices.componentType);
        if (e >= a.count)
            fail(HS_ERR_INPUT, "%s: sparse index %zu is %u but the accessor has %zu elements", what,
                 k, e, a.count);
        if (k && e <= prev)
            fail(HS_ERR_INPUT, "%s: sparse indices are not strictly increasing (%u after %llu)",
                 what, e, (unsigned long long)prev);
        prev = e;
        set((size_t)e, vp + k * esize);
    }
}

/* Decodes a POSITION accessor to float x y z into out[3 * count]. */
void decode_positions(const tinygltf::Model &m, int ai, bool quantized, float *out,
                      const char *what) {
    const tinygltf::Accessor &a = m.accessors[(size_t)ai];
    if (a.type != TINYGLTF_TYPE_VEC3)
        fail(HS_ERR_INPUT, "%s: POSITION accessor %d is not VEC3", what, ai);
    int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        if (!quantized)
            fail(HS_ERR_INPUT,
                 "%s: POSITION accessor %d has componentType %s; glTF 2.0 requires FLOAT "
                 "(integer positions need KHR_mesh_quantization)",
                 what, ai, hs__gl_comp_name(ct));
        if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(HS_ERR_INPUT,
                 "%s: POSITION accessor %d has componentType UNSIGNED_INT, not allowed", what, ai);
    } else if (a.normalized) {
        fail(HS_ERR_INPUT, "%s: POSITION accessor %d is FLOAT but marked normalized", what, ai);
    }
    size_t n = a.count, cs = (size_t)hs__gl_comp_size(ct), es = 3 * cs;
    if (a.bufferView < 0) {
        memset(out, 0, n * 3 * sizeof(float));
    } else {
        const tinygltf::BufferView &bv = m.bufferViews[(size_t)a.bufferView];
        size_t stride = bv.byteStride ? bv.byteStride : es;
        const unsigned char *p = view_span(m, a.bufferView, a.byteOffset, stride, n, es, what);
        if (ct == TINYGLTF_COMPONENT_TYPE_FLOAT && stride == 12) {
            memcpy(out, p, n * 12);
        } else {
            for (size_t i = 0; i < n; i++, p += stride)
                for (int c = 0; c < 3; c++)
                    out[3 * i + c] = (float)read_comp(p + c * cs, ct, a.normalized);
        }
    }
    if (a.sparse.isSparse)
        apply_sparse(m, a, es, what, [&](size_t e, const unsigned char *v) {
            for (int c = 0; c < 3; c++)
                out[3 * e + c] = (float)read_comp(v + c * cs, ct, a.normalized);
        });
    for (size_t i = 0; i < 3 * n; i++)
        if (!std::isfinite(out[i]))
            fail(HS_ERR_INPUT,
                 "%s: POSITION accessor %d: vertex %zu has a non-finite coordinate (%g)", what, ai,
                 i / 3, (double)out[i]);
}

/* Decodes an index accessor (or the implicit 0..n-1) to out[count], each
 * value checked against nverts and offset by base. */
void decode_indices(const tinygltf::Model &m, int ai, uint32_t nverts, uint32_t base, uint32_t *out,
                    const char *what) {
    const tinygltf::Accessor &a = m.accessors[(size_t)ai];
    if (a.type != TINYGLTF_TYPE_SCALAR)
        fail(HS_ERR_INPUT, "%s: indices accessor %d is not SCALAR", what, ai);
    int ct = a.componentType;
    if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(HS_ERR_INPUT,
             "%s: indices accessor %d has componentType %s; indices must be UNSIGNED_BYTE, "
             "UNSIGNED_SHORT or UNSIGNED_INT",
             what, ai, hs__gl_comp_name(ct));
    if (a.normalized) fail(HS_ERR_INPUT, "%s: indices accessor %d is marked normalized", what, ai);
    size_t n = a.count, cs = (size_t)hs__gl_comp_size(ct);
    if (a.bufferView < 0) {
        memset(out, 0, n * sizeof(uint32_t));
    } else {
        const tinygltf::BufferView &bv = m.bufferViews[(size_t)a.bufferView];
        size_t stride = bv.byteStride ? bv.byteStride : cs;
        const unsigned char *p = view_span(m, a.bufferView, a.byteOffset, stride, n, cs, what);
        if (cs == 4 && stride == 4)
            memcpy(out, p, n * 4);
        else
            for (size_t i = 0; i < n; i++, p += stride) out[i] = read_uint(p, ct);
    }
    if (a.sparse.isSparse)
        apply_sparse(m, a, cs, what,
                     [&](size_t e, const unsigned char *v) { out[e] = read_uint(v, ct); });
    uint32_t restart = cs == 1 ? 0xFFu : (cs == 2 ? 0xFFFFu : 0xFFFFFFFFu);
    for (size_t i = 0; i < n; i++) {
        if (out[i] >= nverts)
            fail(HS_ERR_INPUT, "%s: index %zu is %u but POSITION has %u vertices", what, i, out[i],
                 nverts);
        if (out[i] == restart)
            fail(HS_ERR_INPUT,
                 "%s: index %zu is the primitive-restart value %u, not allowed in glTF", what, i,
                 out[i]);
        out[i] += base;
    }
}

/* ==== building the scene ============================================== */

struct SceneFree {
    void operator()(hs_scene *s) const { hs_scene_free(s); }
};

uint64_t sat_add(uint64_t a, uint64_t b) { return a + b < a ? UINT64_MAX : a + b; }

/* What a mesh's TRIANGLES primitives declare, before anything is decoded. */
struct MeshPlan {
    std::map<int, uint32_t> pos_at; /* POSITION accessor -> first vertex */
    std::vector<int> pos_order;
    std::vector<size_t> prims;
    uint64_t nverts = 0, nidx = 0;
};

MeshPlan plan_mesh(const tinygltf::Model &model, size_t mi, hs_gltf_report &rep, Warnings &warn) {
    const tinygltf::Mesh &gm = model.meshes[mi];
    MeshPlan pl;
    for (size_t pi = 0; pi < gm.primitives.size(); pi++) {
        const tinygltf::Primitive &p = gm.primitives[pi];
        int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES) {
            rep.skipped_primitives++;
            continue;
        }
        auto it = p.attributes.find("POSITION");
        if (it == p.attributes.end()) {
            rep.skipped_primitives++;
            warn.add("mesh " + std::to_string(mi) + " primitive " + std::to_string(pi) +
                     " has no POSITION: skipped");
            continue;
        }
        const tinygltf::Accessor &pa = model.accessors[(size_t)it->second];
        uint64_t ni = p.indices >= 0 ? model.accessors[(size_t)p.indices].count : pa.count;
        if (ni % 3)
            fail(HS_ERR_INPUT,
                 "mesh %zu primitive %zu: TRIANGLES needs a multiple of 3 %s, got %llu", mi, pi,
                 p.indices >= 0 ? "indices" : "vertices", (unsigned long long)ni);
        if (!pl.pos_at.count(it->second)) {
            pl.pos_at[it->second] = (uint32_t)std::min<uint64_t>(pl.nverts, UINT32_MAX);
            pl.pos_order.push_back(it->second);
            pl.nverts = sat_add(pl.nverts, pa.count);
        }
        pl.nidx = sat_add(pl.nidx, ni);
        pl.prims.push_back(pi);
    }
    if (pl.nverts >= HS_NONE || pl.nidx / 3 >= HS_NONE)
        fail(HS_ERR_LIMIT, "mesh %zu has %llu vertices and %llu triangles; the limit is %u each",
             mi, (unsigned long long)pl.nverts, (unsigned long long)(pl.nidx / 3), HS_NONE - 1);
    return pl;
}

/* Decodes mesh mi as planned into m (its counts already set). */
void fill_mesh(const tinygltf::Model &model, size_t mi, const MeshPlan &pl, bool quantized,
               hs_mesh *m) {
    const tinygltf::Mesh &gm = model.meshes[mi];
    char what[96];
    hs_ptr<float> pos((float *)hs_trymalloc((size_t)pl.nverts * 3 * sizeof(float)));
    hs_ptr<uint32_t> idx((uint32_t *)hs_trymalloc((size_t)pl.nidx * sizeof(uint32_t)));
    if (!pos || !idx)
        fail(HS_ERR_NOMEM, "out of memory for mesh %zu (%llu triangles)", mi,
             (unsigned long long)(pl.nidx / 3));
    for (int ai : pl.pos_order) {
        snprintf(what, sizeof what, "mesh %zu", mi);
        decode_positions(model, ai, quantized, pos.get() + 3 * (size_t)pl.pos_at.at(ai), what);
    }
    size_t at = 0;
    for (size_t pi : pl.prims) {
        const tinygltf::Primitive &p = gm.primitives[pi];
        int pai = p.attributes.at("POSITION");
        uint32_t nv = (uint32_t)model.accessors[(size_t)pai].count, base = pl.pos_at.at(pai);
        snprintf(what, sizeof what, "mesh %zu primitive %zu", mi, pi);
        if (p.indices >= 0) {
            decode_indices(model, p.indices, nv, base, idx.get() + at, what);
            at += model.accessors[(size_t)p.indices].count;
        } else {
            for (uint32_t k = 0; k < nv; k++) idx.get()[at++] = base + k;
        }
    }
    m->pos = pos.release();
    m->idx = idx.release();
}

void node_matrix(const tinygltf::Node &n, size_t i, double m[16], Warnings &warn) {
    if (!n.matrix.empty()) {
        for (int k = 0; k < 16; k++) {
            m[k] = n.matrix[(size_t)k];
            if (!std::isfinite(m[k]))
                fail(HS_ERR_INPUT, "node %zu: matrix element %d is not finite", i, k);
        }
        if (!hs_xform_is_affine(m))
            fail(HS_ERR_INPUT, "node %zu: matrix is not affine (last row %g %g %g %g)", i, m[3],
                 m[7], m[11], m[15]);
        m[3] = m[7] = m[11] = 0;
        m[15] = 1;
        return;
    }
    double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
    for (size_t k = 0; k < n.translation.size() && k < 3; k++) t[k] = n.translation[k];
    for (size_t k = 0; k < n.rotation.size() && k < 4; k++) q[k] = n.rotation[k];
    for (size_t k = 0; k < n.scale.size() && k < 3; k++) s[k] = n.scale[k];
    for (int k = 0; k < 3; k++)
        if (!std::isfinite(t[k]) || !std::isfinite(s[k]))
            fail(HS_ERR_INPUT, "node %zu: translation or scale is not finite", i);
    double ql = 0;
    for (int k = 0; k < 4; k++) {
        if (!std::isfinite(q[k])) fail(HS_ERR_INPUT, "node %zu: rotation is not finite", i);
        ql += q[k] * q[k];
    }
    ql = std::sqrt(ql);
    if (ql == 0) fail(HS_ERR_INPUT, "node %zu: rotation is the zero quaternion", i);
    if (std::fabs(ql - 1) > 0.00769) /* the validator's tolerance */
        warn.add("node " + std::to_string(i) +
                 ": rotation quaternion is not unit length; normalized");
    hs_mat_from_trs(t, q, s, m);
}

/* Cycles among all nodes (reachable or not), reported with their path. */
void check_node_cycles(const tinygltf::Model &model) {
    size_t n = model.nodes.size();
    std::vector<uint8_t> col(n, 0);
    std::vector<std::pair<size_t, size_t>> stk; /* node, next child */
    for (size_t r = 0; r < n; r++) {
        if (col[r]) continue;
        stk.push_back({r, 0});
        col[r] = 1;
        while (!stk.empty()) {
            auto &top = stk.back();
            const auto &ch = model.nodes[top.first].children;
            if (top.second < ch.size()) {
                size_t c = (size_t)ch[top.second++];
                if (col[c] == 1) {
                    std::string path;
                    size_t k = 0;
                    while (stk[k].first != c) k++;
                    for (size_t j = k; j < stk.size() && j < k + 8; j++)
                        path += "node " + std::to_string(stk[j].first) + " -> ";
                    if (stk.size() - k > 8) path += "... -> ";
                    path += "node " + std::to_string(c);
                    fail(HS_ERR_INPUT, "node graph has a cycle: %s", path.c_str());
                }
                if (col[c] == 0) {
                    col[c] = 1;
                    stk.push_back({c, 0});
                }
            } else {
                col[top.first] = 2;
                stk.pop_back();
            }
        }
    }
}

/* Unique view names: a name used before gets "#2", "#3"... (the first free
 * one). Hashed, and each name's next suffix remembered: the first free
 * suffix only grows, as names are only added. */
struct ViewNames {
    std::unordered_set<std::string> used;
    std::unordered_map<std::string, uint64_t> next;
    std::string take(const std::string &name) {
        if (used.insert(name).second) return name;
        uint64_t &k = next.emplace(name, 2).first->second;
        for (;; k++) {
            std::string c = name + "#" + std::to_string(k);
            if (used.insert(c).second) return c;
        }
    }
};

/* 1 if every coordinate of p is finite as a float. */
bool float_finite3(const double p[3]) {
    for (int k = 0; k < 3; k++)
        if (!std::isfinite((float)p[k])) return false;
    return true;
}

/* Views from the perspective cameras reachable from the roots; each node is
 * expanded once (its first depth-first path), so a DAG costs O(nodes). */
void convert_cameras(const tinygltf::Model &model, const std::vector<uint32_t> &roots, hs_scene *s,
                     hs_gltf_report &rep) {
    if (model.cameras.empty()) return;
    struct Fr {
        uint32_t node;
        double w[16];
    };
    std::vector<uint8_t> seen(s->nnodes, 0);
    std::vector<Fr> stk;
    stk.reserve(roots.size() + 64);
    ViewNames names;
    size_t ncam = 0;
    for (const tinygltf::Node &n : model.nodes) ncam += n.camera >= 0;
    names.used.reserve(ncam);
    for (size_t r = roots.size(); r-- > 0;) {
        Fr f;
        f.node = roots[r];
        hs_mat_identity(f.w);
        stk.push_back(f);
    }
    while (!stk.empty()) {
        Fr f = stk.back();
        stk.pop_back();
        if (seen[f.node]) continue;
        seen[f.node] = 1;
        const hs_node &sn = s->nodes[f.node];
        double w[16];
        hs_mat_mul(f.w, sn.m, w);
        int ci = model.nodes[f.node].camera;
        if (ci >= 0) {
            const tinygltf::Camera &c = model.cameras[(size_t)ci];
            if (c.type != "perspective") {
                rep.skipped_cameras++;
            } else {
                double yfov = c.perspective.yfov, ar = c.perspective.aspectRatio;
                if (!(yfov > 0 && yfov < kPi) || !std::isfinite(yfov))
                    fail(HS_ERR_INPUT, "camera %d: yfov %g is not in (0, pi) radians", ci, yfov);
                if (!(ar >= 0) || !std::isfinite(ar))
                    fail(HS_ERR_INPUT, "camera %d: aspectRatio %g is not positive", ci, ar);
                hs_view v;
                memset(&v, 0, sizeof v);
                double fwd[3] = {-w[8], -w[9], -w[10]}, up[3] = {w[4], w[5], w[6]};
                double fl = norm3(fwd);
                if (!(fl > 0) || !std::isfinite(fl))
                    fail(HS_ERR_INPUT, "camera node %u has a degenerate world transform", f.node);
                for (int k = 0; k < 3; k++) fwd[k] /= fl;
                double d = dot3(up, fwd);
                for (int k = 0; k < 3; k++) up[k] -= d * fwd[k];
                double ul = norm3(up);
                if (!(ul > 1e-12 * norm3(&w[4])) || !std::isfinite(ul))
                    fail(HS_ERR_INPUT,
                         "camera node %u: its up axis is parallel to its view direction", f.node);
                for (int k = 0; k < 3; k++) {
                    v.eye[k] = w[12 + k];
                    v.target[k] = w[12 + k] + fwd[k];
                    v.up[k] = up[k] / ul;
                }
                v.fov_y = yfov * 180.0 / kPi;
                v.aspect = ar;
                std::string name = !c.name.empty() ? c.name
                                   : !model.nodes[f.node].name.empty()
                                       ? model.nodes[f.node].name
                                       : "camera" + std::to_string(f.node);
                if (!float_finite3(v.eye) || !float_finite3(v.target))
                    fail(HS_ERR_INPUT,
                         "camera %d (node %u, \"%s\"): its position (%g, %g, %g) overflows float",
                         ci, f.node, clean_msg(name).c_str(), v.eye[0], v.eye[1], v.eye[2]);
                name = names.take(name);
                v.name = const_cast<char *>(name.c_str());
                if (hs_scene_add_view(s, &v) != HS_OK)
                    fail(HS_ERR_NOMEM, "out of memory adding a view");
            }
        }
        for (uint32_t k = sn.nchildren; k-- > 0;) {
            Fr c;
            c.node = sn.children[k];
            memcpy(c.w, w, sizeof w);
            stk.push_back(c);
        }
    }
}

/* The tinygltf file-system callbacks: nothing is opened. A name in
 * Parsed::files is served from memory (each blob once, in the order
 * tinygltf reads buffers); any other name is an image (buffers were all
 * read by check_layout), served as one byte for the image callback, which
 * ignores it. */
bool fs_exists(const std::string &, void *) { return true; }
std::string fs_expand(const std::string &path, void *) { return path; }
bool fs_read(std::vector<unsigned char> *out, std::string *, const std::string &path, void *u) {
    Parsed &p = *(Parsed *)u;
    auto it = p.files.find(path);
    if (it == p.files.end() || it->second.empty()) {
        out->assign(1, 0);
        return true;
    }
    out->swap(p.blobs[it->second.front()]); /* read once: the buffer takes it over */
    it->second.erase(it->second.begin());
    return true;
}
bool fs_write(std::string *err, const std::string &, const std::vector<unsigned char> &, void *) {
    if (err) *err = "hiersah never writes through tinygltf's loader";
    return false;
}

[[noreturn]] void over_budget(const char *what, uint64_t need, uint64_t budget) {
    fail(HS_ERR_LIMIT,
         "%s %llu bytes (%.3g GiB), above the memory budget of %llu bytes (%.3g GiB; --max-memory)",
         what, (unsigned long long)need, need / 1073741824.0, (unsigned long long)budget,
         budget / 1073741824.0);
}

/* Long (about 170 lines) on purpose: the load in the order its limits
 * apply (read, .glb container, JSON schema and layout against the budget,
 * tinygltf, meshes with their declared sizes, roots, the instanced scene);
 * each step bounds what the next may allocate, and one function keeps the
 * budget and the warnings in one place. */
hs_scene *load_impl(const char *path, const hs_gltf_opts &o, hs_gltf_report &rep) {
    Warnings warn;
    hs_err e;
    const uint64_t budget = o.max_bytes;
    hs__file file;
    hs_status rst = hs__file_read(path, "", std::min<uint64_t>(budget, 0xFFFFFFFEull), &file, &e);
    if (rst == HS_ERR_LIMIT && budget < 0xFFFFFFFEull)
        fail(HS_ERR_LIMIT, "%s: above the memory budget of %llu bytes (--max-memory)", e.msg,
             (unsigned long long)budget);
    if (rst == HS_ERR_LIMIT)
        fail(HS_ERR_LIMIT, "%s: glTF files of 4 GiB or more are not supported", e.msg);
    check(rst, e);
    hs_ptr<unsigned char> data(file.data);
    if (file.size == 0) fail(HS_ERR_INPUT, "empty file");
    hs__glb c;
    check(hs__glb_parse(file.data, (size_t)file.size, &c, &e), e);
    bool quantized;
    std::vector<uint64_t> buf_len;
    Parsed pj;
    uint64_t buf_bytes = 0;
    size_t counts[6] = {0, 0, 0, 0, 0, 0};
    {
        parse_json(c.json, c.json_len, !c.glb, pj);
        const json &root = pj.root;
        check_version(root);
        check_schema(root);
        check_extensions(root, warn);
        buf_len = check_layout(pj, c, path, o, budget - file.size, warn);
        for (uint64_t l : buf_len) buf_bytes = sat_add(buf_bytes, l);
        quantized = str_in(root, "extensionsUsed", "KHR_mesh_quantization") ||
                    str_in(root, "extensionsRequired", "KHR_mesh_quantization");
        if (root.contains("nodes") && root["nodes"].size() >= HS_NONE)
            fail(HS_ERR_LIMIT, "too many nodes");
        static const char *const coll[6] = {"nodes",     "cameras",     "meshes",
                                            "accessors", "bufferViews", "materials"};
        for (int k = 0; k < 6; k++) counts[k] = root.contains(coll[k]) ? root[coll[k]].size() : 0;
    }
    pj.root = json(); /* the DOM is not needed any more */
    std::string text;
    if (!pj.blobs.empty()) text = rewrite_json(c.json, c.json_len, pj);
    for (const CutString &cs : pj.cut)
        if (cs.blob >= 0) pj.files[kMemPrefix + std::to_string(cs.blob)].push_back((size_t)cs.blob);

    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(skip_image, nullptr);
    tinygltf::FsCallbacks fs = {fs_exists, fs_expand, fs_read, fs_write, &pj};
    loader.SetFsCallbacks(fs);
    tinygltf::Model model;
    /* tinygltf clear()s these and appends one by one: reserved, 10^5 nodes
     * are not moved log2(10^5) times. */
    model.nodes.reserve(counts[0]);
    model.cameras.reserve(counts[1]);
    model.meshes.reserve(counts[2]);
    model.accessors.reserve(counts[3]);
    model.bufferViews.reserve(counts[4]);
    model.materials.reserve(counts[5]);
    std::string terr, twarn;
    /* basedir "": tinygltf asks the callbacks for the uris as they are. */
    bool ok = c.glb          ? loader.LoadBinaryFromMemory(&model, &terr, &twarn, file.data,
                                                           (unsigned int)file.size, "")
              : text.empty() ? loader.LoadASCIIFromString(&model, &terr, &twarn, c.json,
                                                          (unsigned int)c.json_len, "")
                             : loader.LoadASCIIFromString(&model, &terr, &twarn, text.data(),
                                                          (unsigned int)text.size(), "");
    {
        size_t a = 0;
        while (a < twarn.size()) {
            size_t b = twarn.find('\n', a);
            if (b == std::string::npos) b = twarn.size();
            if (b > a) warn.add(clean_msg(twarn.substr(a, b - a)));
            a = b + 1;
        }
    }
    if (!ok)
        fail(HS_ERR_INPUT, "%s",
             terr.empty() ? "tinygltf failed to load the file" : clean_msg(terr).c_str());
    data.reset(); /* buffers are copies */
    std::string().swap(text);
    if (model.buffers.size() != buf_len.size())
        fail(HS_ERR_INTERNAL, "tinygltf loaded %zu buffers, the file declares %zu",
             model.buffers.size(), buf_len.size());
    for (size_t i = 0; i < model.buffers.size(); i++)
        if (model.buffers[i].data.size() < buf_len[i])
            fail(HS_ERR_INPUT, "buffer %zu: %zu bytes loaded but byteLength is %llu", i,
                 model.buffers[i].data.size(), (unsigned long long)buf_len[i]);

    check_node_cycles(model);

    std::unique_ptr<hs_scene, SceneFree> s(hs_scene_new());
    if (!s) fail(HS_ERR_NOMEM, "out of memory");
    /* Meshes with their declared sizes first: the budget is checked on
     * them and on the instanced scene before any geometry is decoded. */
    std::vector<MeshPlan> plans;
    plans.reserve(model.meshes.size());
    uint64_t mesh_bytes = 0;
    for (size_t mi = 0; mi < model.meshes.size(); mi++) {
        plans.push_back(plan_mesh(model, mi, rep, warn));
        const MeshPlan &pl = plans.back();
        mesh_bytes = sat_add(mesh_bytes, sat_add(12 * pl.nverts, 4 * pl.nidx));
        if (sat_add(sat_add(file.size, buf_bytes), mesh_bytes) > budget)
            over_budget("the file, its buffers and its decoded meshes need",
                        sat_add(sat_add(file.size, buf_bytes), mesh_bytes), budget);
        const tinygltf::Mesh &gm = model.meshes[mi];
        if (hs_scene_add_mesh(s.get(), gm.name.empty() ? nullptr : gm.name.c_str(),
                              (uint32_t)pl.nverts, nullptr, (uint32_t)(pl.nidx / 3),
                              nullptr) == HS_NONE)
            fail(HS_ERR_NOMEM, "out of memory adding mesh %zu", mi);
    }
    for (size_t i = 0; i < model.nodes.size(); i++) {
        const tinygltf::Node &n = model.nodes[i];
        double m[16];
        node_matrix(n, i, m, warn);
        if (hs_scene_add_node(s.get(), n.name.empty() ? nullptr : n.name.c_str(), m,
                              n.mesh >= 0 ? (uint32_t)n.mesh : HS_NONE) == HS_NONE)
            fail(HS_ERR_NOMEM, "out of memory adding node %zu", i);
    }
    for (size_t i = 0; i < model.nodes.size(); i++)
        for (int ch : model.nodes[i].children)
            if (hs_scene_add_child(s.get(), (uint32_t)i, (uint32_t)ch) != HS_OK)
                fail(HS_ERR_NOMEM, "out of memory");
    /* Roots: the default scene, else scene 0, else the parentless nodes.
     * A root that holds only a camera is a view, not geometry: it is not
     * made a scene root (so a saved scene's camera nodes do not add roots
     * to the hierarchy on reload). */
    std::vector<uint32_t> groots;
    if (!model.scenes.empty()) {
        size_t si = model.defaultScene >= 0 ? (size_t)model.defaultScene : 0;
        if (model.defaultScene < 0 && model.scenes.size() > 1)
            warn.add("no default scene among " + std::to_string(model.scenes.size()) +
                     " scenes: loading scene 0");
        if (model.scenes[si].nodes.empty())
            fail(HS_ERR_INPUT, "scene %zu has no nodes: nothing to load", si);
        for (int r : model.scenes[si].nodes) groots.push_back((uint32_t)r);
    } else {
        if (model.nodes.empty())
            fail(HS_ERR_INPUT, "the file has no scenes and no nodes: nothing to load");
        std::vector<uint8_t> child(model.nodes.size(), 0);
        for (const auto &n : model.nodes)
            for (int ch : n.children) child[(size_t)ch] = 1;
        for (size_t i = 0; i < model.nodes.size(); i++)
            if (!child[i]) groots.push_back((uint32_t)i);
        warn.add("the file has no scene: using its " + std::to_string(groots.size()) +
                 " parentless nodes as roots");
    }
    for (uint32_t r : groots) {
        const tinygltf::Node &n = model.nodes[r];
        if (n.camera >= 0 && n.mesh < 0 && n.children.empty()) continue;
        if (hs_scene_add_root(s.get(), r) != HS_OK) fail(HS_ERR_NOMEM, "out of memory");
    }
    if (s->nroots == 0) fail(HS_ERR_INPUT, "the scene has only camera nodes: nothing to load");

    /* The instanced scene: O(nodes), nothing per instance. */
    {
        hs_scene_stats ss;
        hs_scene_stats_get(s.get(), &ss);
        if (ss.instances > o.max_instances)
            fail(HS_ERR_LIMIT,
                 "the node graph expands to %llu mesh instances; the limit is %llu "
                 "(--max-instances)",
                 (unsigned long long)ss.instances, (unsigned long long)o.max_instances);
        if (ss.triangles > o.max_triangles)
            fail(HS_ERR_LIMIT, "the scene expands to %llu world-space triangles; the limit is %llu",
                 (unsigned long long)ss.triangles, (unsigned long long)o.max_triangles);
        hs_hier_size hz;
        check(hs_hier_size_get(s.get(), nullptr, &hz, &e), e);
        if (sat_add(mesh_bytes, hz.bytes) > budget)
            over_budget(("its meshes and the hierarchy of its instances (" +
                         std::to_string(ss.triangles) + " world-space triangles) need")
                            .c_str(),
                        sat_add(mesh_bytes, hz.bytes), budget);
    }
    for (size_t mi = 0; mi < model.meshes.size(); mi++)
        fill_mesh(model, mi, plans[mi], quantized, &s->meshes[mi]);
    convert_cameras(model, groots, s.get(), rep);

    hs_status st = hs_scene_validate(s.get(), &e);
    if (st != HS_OK) fail(st, "%s", e.msg);
    rep.warnings = warn.n;
    snprintf(rep.first_warning, sizeof rep.first_warning, "%s", warn.first.c_str());
    return s.release();
}

} // namespace
} // namespace hs_gltf

using namespace hs_gltf;

extern "C" void hs_gltf_opts_default(hs_gltf_opts *o) {
    memset(o, 0, sizeof *o);
    o->max_bytes = HS_GLTF_DEFAULT_MAX_BYTES;
    o->max_instances = HS_GLTF_DEFAULT_MAX_INSTANCES;
    o->max_triangles = HS_HIER_MAX_PRIMS;
}

extern "C" hs_status hs_gltf_load_opts(const char *path, const hs_gltf_opts *opts, hs_scene **out,
                                       hs_gltf_report *rep, hs_err *err) {
    hs_gltf_report local;
    memset(&local, 0, sizeof local);
    if (out) *out = nullptr;
    hs_gltf_opts o;
    hs_gltf_opts_default(&o);
    if (opts) o = *opts;
    if (o.max_triangles > HS_HIER_MAX_PRIMS) o.max_triangles = HS_HIER_MAX_PRIMS;
    hs_status st = guarded(err, [&] {
        if (!path || !out) fail(HS_ERR_INPUT, "no path or no output");
        *out = load_impl(path, o, local);
    });
    if (rep) *rep = local;
    return st;
}

extern "C" hs_status hs_gltf_load(const char *path, hs_scene **out, hs_gltf_report *rep,
                                  hs_err *err) {
    return hs_gltf_load_opts(path, nullptr, out, rep, err);
}
