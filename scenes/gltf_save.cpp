/* scenes/gltf_save.cpp: glTF export through tinygltf (gltf.h).
 *
 * Export builds a tinygltf::Model (two bufferViews and accessors per mesh
 * with triangles: float32 POSITION with min/max, uint32 indices; the DAG
 * written once per path; a camera node per view) whose one buffer is a
 * placeholder: tinygltf serializes the JSON, and the geometry is streamed
 * from the scene into the file (raw into the .glb BIN chunk, or base64 into
 * the data URI), so it is never copied. Node transforms are encoded by
 * hs_xform_encode (xform.h). The output is opened with scenes/outfile.h:
 * a regular file is written to a temporary file, fsync'ed and renamed into
 * place; a character device, FIFO or "-" is written through. */
#include "scenes/gltf_int.hpp"
#include "scenes/outfile.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <sstream>

#include <tiny_gltf.h>

#include "scenes/xform.h"

namespace hs_gltf {
namespace {

const double kPi = 3.14159265358979323846;

void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm3(const double a[3]) { return std::sqrt(dot3(a, a)); }

hs_xform_enc encode_transform(const double m[16], uint32_t node) {
    hs_xform_enc e;
    hs_err err;
    check(hs_xform_encode(m, node, &e, &err), err);
    return e;
}

void set_trs(tinygltf::Node &n, const double t[3], const double q[4], const double s[3]) {
    if (t[0] != 0 || t[1] != 0 || t[2] != 0) n.translation.assign(t, t + 3);
    if (q[0] != 0 || q[1] != 0 || q[2] != 0 || q[3] != 1) n.rotation.assign(q, q + 4);
    if (s[0] != 1 || s[1] != 1 || s[2] != 1) n.scale.assign(s, s + 3);
}

/* ==== export ========================================================== */

bool ends_with_glb(const char *p) {
    size_t n = strlen(p);
    return n >= 4 && p[n - 4] == '.' && (p[n - 3] | 32) == 'g' && (p[n - 2] | 32) == 'l' &&
           (p[n - 1] | 32) == 'b';
}

/* Names go into JSON: replace bytes that are not valid UTF-8. */
std::string utf8_clean(const char *s) {
    std::string o;
    const unsigned char *p = (const unsigned char *)s;
    while (*p) {
        int n = *p < 0x80 ? 1 : (*p >> 5) == 6 ? 2 : (*p >> 4) == 14 ? 3 : (*p >> 3) == 30 ? 4 : 0;
        bool ok = n > 0;
        for (int k = 1; ok && k < n; k++) ok = (p[k] >> 6) == 2;
        if (ok) {
            o.append((const char *)p, (size_t)n);
            p += n;
        } else {
            o += '?';
            p++;
        }
    }
    return o;
}

/* An hs_outfile (scenes/outfile.h) aborted unless committed, so a thrown
 * error removes the temporary file. */
struct OutFile {
    hs_outfile o;
    bool open = false;
    ~OutFile() {
        if (open) hs_outfile_abort(&o);
    }
};

/* Streams bytes, optionally base64-encoded, to a FILE. */
struct Out {
    FILE *f;
    const std::string &name;
    Out(FILE *file, const std::string &n) : f(file), name(n) {}
    bool b64 = false;
    unsigned char carry[3] = {0, 0, 0};
    size_t ncarry = 0;
    uint64_t written = 0;

    void raw(const void *d, size_t n) {
        if (n && fwrite(d, 1, n, f) != n)
            fail(HS_ERR_IO, "write error on '%s': %s", name.c_str(), strerror(errno));
        written += n;
    }
    void put(const void *d, size_t n) {
        if (!b64) {
            raw(d, n);
            return;
        }
        static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        const unsigned char *p = (const unsigned char *)d;
        char buf[4 * 4096];
        size_t o = 0;
        while (n) {
            while (ncarry < 3 && n) {
                carry[ncarry++] = *p++;
                n--;
            }
            if (ncarry < 3) break;
            /* whole groups straight from the input */
            uint32_t w = (uint32_t)carry[0] << 16 | (uint32_t)carry[1] << 8 | carry[2];
            ncarry = 0;
            buf[o++] = T[w >> 18];
            buf[o++] = T[w >> 12 & 63];
            buf[o++] = T[w >> 6 & 63];
            buf[o++] = T[w & 63];
            for (; n >= 3 && o + 4 <= sizeof buf; n -= 3, p += 3) {
                w = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
                buf[o++] = T[w >> 18];
                buf[o++] = T[w >> 12 & 63];
                buf[o++] = T[w >> 6 & 63];
                buf[o++] = T[w & 63];
            }
            if (o + 4 > sizeof buf) {
                raw(buf, o);
                o = 0;
            }
        }
        raw(buf, o);
    }
    void b64_end() {
        static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        if (ncarry) {
            uint32_t w = (uint32_t)carry[0] << 16 | (ncarry > 1 ? (uint32_t)carry[1] << 8 : 0);
            char q[4] = {T[w >> 18], T[w >> 12 & 63], ncarry > 1 ? T[w >> 6 & 63] : '=', '='};
            raw(q, 4);
            ncarry = 0;
        }
        b64 = false;
    }
};

void put32(Out &o, uint32_t v) {
    unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    o.raw(b, 4);
}

/* The geometry bytes in bufferView order: per mesh with triangles, its
 * positions then its indices (both multiples of 4 bytes). */
void put_geometry(Out &o, const hs_scene *s) {
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh &m = s->meshes[i];
        if (!m.ntris) continue;
        o.put(m.pos, 12 * (size_t)m.nverts);
        o.put(m.idx, 12 * (size_t)m.ntris);
    }
}

/* Serializes the model with tinygltf, swaps its placeholder buffer for the
 * real one and writes .gltf (data URI) or .glb (BIN chunk) through an
 * hs_outfile. */
void write_file(const tinygltf::Model &model, const hs_scene *s, uint64_t bytes, bool glb,
                const char *path) {
    std::ostringstream js;
    tinygltf::TinyGLTF w;
    w.WriteGltfSceneToStream(&model, js, false, false);
    std::string text = js.str();
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    const std::string ph =
        "{\"byteLength\":1,\"uri\":\"data:application/octet-stream;base64,AA==\"}";
    size_t at = std::string::npos;
    if (!model.buffers.empty()) {
        at = text.find(ph);
        if (at == std::string::npos || text.find(ph, at + 1) != std::string::npos)
            fail(HS_ERR_INTERNAL, "tinygltf output has no unique buffer placeholder");
    }
    OutFile of;
    {
        hs_err e;
        hs_status st = hs_outfile_open(&of.o, path, &e);
        if (st != HS_OK) fail(st, "%s", e.msg);
    }
    of.open = true;
    FILE *f = of.o.fp;
    const std::string name(path);
    Out o(f, name);
    if (!glb) {
        if (at == std::string::npos) {
            o.raw(text.data(), text.size());
        } else {
            std::string head = text.substr(0, at) + "{\"byteLength\":" + std::to_string(bytes) +
                               ",\"uri\":\"data:application/octet-stream;base64,";
            o.raw(head.data(), head.size());
            o.b64 = true;
            put_geometry(o, s);
            o.b64_end();
            o.raw("\"}", 2);
            o.raw(text.data() + at + ph.size(), text.size() - at - ph.size());
        }
        o.raw("\n", 1);
    } else {
        if (at != std::string::npos)
            text = text.substr(0, at) + "{\"byteLength\":" + std::to_string(bytes) + "}" +
                   text.substr(at + ph.size());
        while (text.size() % 4) text += ' ';
        uint64_t total = 12 + 8 + text.size() + (at != std::string::npos ? 8 + bytes : 0);
        if (total > 0xFFFFFFFFull)
            fail(HS_ERR_LIMIT, "the .glb would be %llu bytes; the format's limit is 4 GiB",
                 (unsigned long long)total);
        o.raw("glTF", 4);
        put32(o, 2);
        put32(o, (uint32_t)total);
        put32(o, (uint32_t)text.size());
        put32(o, HS_GLB_CHUNK_JSON);
        o.raw(text.data(), text.size());
        if (at != std::string::npos) {
            put32(o, (uint32_t)bytes);
            put32(o, HS_GLB_CHUNK_BIN);
            put_geometry(o, s);
        }
        if (o.written != total)
            fail(HS_ERR_INTERNAL, "wrote %llu bytes, expected %llu", (unsigned long long)o.written,
                 (unsigned long long)total);
    }
    of.open = false;
    hs_err e;
    hs_status st = hs_outfile_commit(&of.o, &e); /* flush, fsync, rename */
    if (st != HS_OK) fail(st, "%s", e.msg);
}

/* Builds the tinygltf model and writes it. Long (about 230 lines) on
 * purpose: one pass in file order (geometry layout, buffer views and
 * accessors, meshes, the nodes with the DAG expanded per path, the views
 * as cameras), each stage numbering what the next refers to; split, the
 * stages would hand most of the model's index bookkeeping to each other. */
void save_impl(const hs_scene *s, const char *path) {
    if (!s || !path || !*path) fail(HS_ERR_INPUT, "no scene or no path");
    {
        hs_err e;
        hs_status st = hs_scene_validate(s, &e);
        if (st != HS_OK) fail(st, "cannot save an invalid scene: %s", e.msg);
    }
    const uint64_t kMaxNodes = HS_GLTF_MAX_SAVE_NODES;
    hs_scene_stats stats;
    hs_scene_stats_get(s, &stats);
    if (stats.node_visits + s->nviews > kMaxNodes)
        fail(HS_ERR_LIMIT,
             "the scene expands to %llu glTF nodes (a shared subtree is written once per parent); "
             "the limit is %llu",
             (unsigned long long)stats.node_visits, (unsigned long long)kMaxNodes);
    bool glb = ends_with_glb(path);

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = std::string("hiersah ") + HS_VERSION;

    /* Geometry: positions then indices per mesh, all 4-byte aligned. */
    uint64_t bytes = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++)
        if (s->meshes[i].ntris) bytes += 12ull * s->meshes[i].nverts + 12ull * s->meshes[i].ntris;
    if (bytes > 0xFFFFFFFFull - (1u << 20) * 64)
        fail(HS_ERR_LIMIT,
             "the scene's geometry is %llu bytes; glTF buffers are limited to 4 GiB here",
             (unsigned long long)bytes);
    /* The buffer is a 1-byte placeholder in the model: the geometry is
     * streamed from the scene into the file (write_file), never copied. */
    model.buffers.resize(1);
    model.buffers[0].data.assign(1, 0);
    std::vector<int> mesh_map(s->nmeshes, -1);
    std::vector<hs_aabb> mesh_box(s->nmeshes, hs_aabb_empty());
    size_t at = 0;
    for (uint32_t i = 0; i < s->nmeshes; i++) {
        const hs_mesh &m = s->meshes[i];
        if (!m.ntris) continue;
        hs_aabb box = hs_aabb_empty();
        for (uint32_t v = 0; v < m.nverts; v++) {
            hs_vec3 p = {m.pos[3 * v], m.pos[3 * v + 1], m.pos[3 * v + 2]};
            box = hs_aabb_add(box, p);
        }
        mesh_box[i] = box;
        int bvp = (int)model.bufferViews.size();
        tinygltf::BufferView vp, vi;
        vp.buffer = 0;
        vp.byteOffset = at;
        vp.byteLength = 12ull * m.nverts;
        vp.target = TINYGLTF_TARGET_ARRAY_BUFFER;
        at += vp.byteLength;
        vi.buffer = 0;
        vi.byteOffset = at;
        vi.byteLength = 12ull * m.ntris;
        vi.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
        at += vi.byteLength;
        model.bufferViews.push_back(vp);
        model.bufferViews.push_back(vi);
        tinygltf::Accessor ap, ai;
        ap.bufferView = bvp;
        ap.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        ap.count = m.nverts;
        ap.type = TINYGLTF_TYPE_VEC3;
        ap.minValues = {box.lo.x, box.lo.y, box.lo.z};
        ap.maxValues = {box.hi.x, box.hi.y, box.hi.z};
        ai.bufferView = bvp + 1;
        ai.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        ai.count = 3ull * m.ntris;
        ai.type = TINYGLTF_TYPE_SCALAR;
        int api = (int)model.accessors.size();
        model.accessors.push_back(ap);
        model.accessors.push_back(ai);
        tinygltf::Mesh gm;
        if (m.name) gm.name = utf8_clean(m.name);
        tinygltf::Primitive pr;
        pr.attributes["POSITION"] = api;
        pr.indices = api + 1;
        pr.mode = TINYGLTF_MODE_TRIANGLES;
        gm.primitives.push_back(pr);
        mesh_map[i] = (int)model.meshes.size();
        model.meshes.push_back(std::move(gm));
    }

    /* Nodes: the DAG expanded once per path, preorder. */
    model.scenes.resize(1);
    model.defaultScene = 0;
    tinygltf::Scene &scene = model.scenes[0];
    scene.name = s->family ? utf8_clean(s->family) : "hiersah";
    hs_aabb world = hs_aabb_empty();
    struct Fr {
        uint32_t node;
        int parent;
        double w[16];
    };
    std::vector<Fr> stk;
    model.nodes.reserve((size_t)stats.node_visits + s->nviews);
    for (uint32_t r = s->nroots; r-- > 0;) {
        Fr f;
        f.node = s->roots[r];
        f.parent = -1;
        hs_mat_identity(f.w);
        stk.push_back(f);
    }
    std::vector<hs_xform_enc> enc(s->nnodes);
    std::vector<uint8_t> enc_done(s->nnodes, 0);
    while (!stk.empty()) {
        Fr f = stk.back();
        stk.pop_back();
        const hs_node &n = s->nodes[f.node];
        if (!enc_done[f.node]) {
            enc[f.node] = encode_transform(n.m, f.node);
            enc_done[f.node] = 1;
        }
        const hs_xform_enc &e = enc[f.node];
        int top = (int)model.nodes.size();
        model.nodes.emplace_back();
        {
            tinygltf::Node &gn = model.nodes.back();
            if (n.name) gn.name = utf8_clean(n.name);
            if (e.kind == HS_XF_MATRIX) {
                gn.matrix.assign(n.m, n.m + 16);
                gn.matrix[3] = gn.matrix[7] = gn.matrix[11] = 0;
                gn.matrix[15] = 1;
            }
            if (e.kind == HS_XF_TRS || e.kind == HS_XF_SPLIT) set_trs(gn, e.t, e.q, e.s);
        }
        int attach = top;
        if (e.kind == HS_XF_SPLIT) {
            attach = (int)model.nodes.size();
            model.nodes.emplace_back();
            static const double z[3] = {0, 0, 0}, one[3] = {1, 1, 1};
            set_trs(model.nodes.back(), z, e.q2, one);
            model.nodes[(size_t)top].children.push_back(attach);
        }
        if (f.parent >= 0)
            model.nodes[(size_t)f.parent].children.push_back(top);
        else
            scene.nodes.push_back(top);
        double w[16];
        hs_mat_mul(f.w, n.m, w);
        if (n.mesh != HS_NONE && mesh_map[n.mesh] >= 0) {
            model.nodes[(size_t)attach].mesh = mesh_map[n.mesh];
            const hs_aabb &b = mesh_box[n.mesh];
            for (int k = 0; k < 8; k++) {
                double p[3] = {k & 1 ? b.hi.x : b.lo.x, k & 2 ? b.hi.y : b.lo.y,
                               k & 4 ? b.hi.z : b.lo.z},
                       q[3];
                hs_mat_apply(w, p, q);
                hs_vec3 v = {(float)q[0], (float)q[1], (float)q[2]};
                world = hs_aabb_add(world, v);
            }
        }
        {
            tinygltf::Node &gn = model.nodes[(size_t)top];
            /* tinygltf writes a node without properties as null: give it one. */
            if (gn.name.empty() && e.kind == HS_XF_IDENTITY && n.nchildren == 0 &&
                (n.mesh == HS_NONE || mesh_map[n.mesh] < 0)) {
                double id[16];
                hs_mat_identity(id);
                gn.matrix.assign(id, id + 16);
            }
        }
        for (uint32_t k = n.nchildren; k-- > 0;) {
            Fr c;
            c.node = n.children[k];
            c.parent = attach;
            memcpy(c.w, w, sizeof w);
            stk.push_back(c);
        }
    }

    /* Views: a perspective camera on a root node looking down its -Z. */
    for (uint32_t v = 0; v < s->nviews; v++) {
        hs_vec3 e = {(float)s->views[v].eye[0], (float)s->views[v].eye[1],
                     (float)s->views[v].eye[2]};
        world = hs_aabb_add(world, e);
    }
    double diag = 1;
    if (!hs_aabb_is_empty(world)) {
        double dx = (double)world.hi.x - world.lo.x, dy = (double)world.hi.y - world.lo.y,
               dz = (double)world.hi.z - world.lo.z;
        double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d > 0 && std::isfinite(d)) diag = d;
    }
    for (uint32_t vi = 0; vi < s->nviews; vi++) {
        const hs_view &v = s->views[vi];
        double fwd[3], up[3], right[3], up2[3];
        for (int k = 0; k < 3; k++) {
            fwd[k] = v.target[k] - v.eye[k];
            up[k] = v.up[k];
        }
        double fl = norm3(fwd);
        if (!(fl > 0))
            fail(HS_ERR_INPUT, "view %u (%s): target equals eye, no view direction", vi,
                 v.name ? v.name : "");
        for (int k = 0; k < 3; k++) fwd[k] /= fl;
        cross3(fwd, up, right);
        double rl = norm3(right);
        if (!(rl > 1e-9 * norm3(up))) { /* up parallel to the view: any perpendicular */
            double ax[3] = {0, 0, 0};
            ax[std::fabs(fwd[1]) < 0.9 ? 1 : 2] = 1;
            cross3(fwd, ax, right);
            rl = norm3(right);
        }
        for (int k = 0; k < 3; k++) right[k] /= rl;
        cross3(right, fwd, up2);
        double m[16] = {right[0], right[1], right[2], 0, up2[0],   up2[1],   up2[2],   0,
                        -fwd[0],  -fwd[1],  -fwd[2],  0, v.eye[0], v.eye[1], v.eye[2], 1};
        tinygltf::Camera cam;
        cam.type = "perspective";
        if (v.name) cam.name = utf8_clean(v.name);
        cam.perspective.yfov = v.fov_y * kPi / 180.0;
        cam.perspective.aspectRatio = v.aspect > 0 ? v.aspect : 0;
        cam.perspective.znear = 1e-4 * diag;
        cam.perspective.zfar = 1e3 * diag;
        int ci = (int)model.cameras.size();
        model.cameras.push_back(cam);
        tinygltf::Node gn;
        if (v.name) gn.name = utf8_clean(v.name);
        gn.camera = ci;
        hs_xform_enc e = encode_transform(m, HS_NONE);
        if (e.kind == HS_XF_MATRIX)
            gn.matrix.assign(m, m + 16);
        else
            set_trs(gn, e.t, e.q, e.s); /* orthonormal: never SPLIT */
        scene.nodes.push_back((int)model.nodes.size());
        model.nodes.push_back(std::move(gn));
    }
    if (model.nodes.size() > kMaxNodes) /* sheared nodes are written twice */
        fail(HS_ERR_LIMIT, "the scene needs %zu glTF nodes; the limit is %llu", model.nodes.size(),
             (unsigned long long)kMaxNodes);
    if (model.meshes.empty()) model.buffers.clear();
    write_file(model, s, bytes, glb, path);
}

} // namespace
} // namespace hs_gltf

extern "C" hs_status hs_gltf_save(const hs_scene *s, const char *path, hs_err *err) {
    return hs_gltf::guarded(err, [&] { hs_gltf::save_impl(s, path); });
}
