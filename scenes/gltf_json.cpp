/* scenes/gltf_json.cpp: the JSON phase of glTF import (gltf_int.hpp):
 * parsing (long strings cut, data URIs decoded once), asset.version, the
 * schema walk (types and references of every core property, like the
 * Khronos validator's TYPE_MISMATCH / UNRESOLVED_REFERENCE checks),
 * required extensions, and the byte layout of buffers, bufferViews and
 * accessors, checked without overflow before tinygltf reads anything.
 * External buffers are read here (inside the scene file's folder unless
 * allowed, regular files only); images are never opened. */
#include "scenes/gltf_int.hpp"

#include <algorithm>
#include <cstdlib>

namespace hs_gltf {
namespace {

/* Strict base64 (standard alphabet, '=' only at the end); false if invalid. */
bool base64_decode_strict(const char *s, size_t n, std::vector<unsigned char> &out) {
    out.resize(n / 4 * 3);
    size_t len = 0;
    if (!hs__base64_decode(s, n, out.data(), &len)) return false;
    out.resize(len);
    return true;
}

/* Builds the DOM like nlohmann's json_sax_dom_parser, but cuts long
 * strings and stops at a nesting limit (tinygltf recurses on extras). The
 * callback-based parse is not an option: its end_object scans the parent,
 * quadratic in the number of nodes. */
struct DomSax {
    Parsed &out;
    const char *base; /* the original text (cut spans index it) */
    bool decode_uris;
    std::vector<json *> stack;
    json *elem = nullptr;
    std::string last_key, error;
    static const size_t kMaxDepth = 256;

    template <class V> json *put(V &&v) {
        if (stack.empty()) {
            out.root = json(std::forward<V>(v));
            return &out.root;
        }
        json *top = stack.back();
        if (top->is_array()) {
            top->emplace_back(std::forward<V>(v));
            return &top->back();
        }
        *elem = json(std::forward<V>(v));
        return elem;
    }
    bool null() {
        put(nullptr);
        return true;
    }
    bool boolean(bool v) {
        put(v);
        return true;
    }
    bool number_integer(json::number_integer_t v) {
        put(v);
        return true;
    }
    bool number_unsigned(json::number_unsigned_t v) {
        put(v);
        return true;
    }
    bool number_float(json::number_float_t v, const std::string &) {
        put(v);
        return true;
    }
    bool string(std::string &v) {
        size_t k = cut_index(v);
        if (k == SIZE_MAX) {
            put(std::move(v));
            return true;
        }
        /* A string cut by precut(): decode it if it is a data URI. */
        CutString &c = out.cut[k];
        const char *str = base + c.start + 1;
        size_t n = c.end - c.start - 2;
        std::string unesc;
        if (memchr(str, '\\', n)) { /* escapes (rare): unescape a copy */
            try {
                unesc =
                    json::parse(std::string(base + c.start, c.end - c.start)).get<std::string>();
            } catch (const json::exception &e) {
                std::string m = json_msg(e);
                size_t col = m.find("line 1, column ");
                if (col != std::string::npos) m = m.substr(m.find(':', col) + 2);
                error = "JSON syntax error in the string at byte " + std::to_string(c.start) +
                        ": " + m;
                return false;
            }
            str = unesc.data();
            n = unesc.size();
        }
        c.len = n;
        while (c.pad < 2 && c.pad < n && str[n - 1 - c.pad] == '=') c.pad++;
        const char *b64 = n > 5 && memcmp(str, "data:", 5) == 0 ? strstr_n(str, n, ";base64,")
                                                                : nullptr;
        if (decode_uris && b64 && !stack.empty() && stack.back()->is_object() &&
            last_key == "uri") {
            out.blobs.emplace_back();
            c.bad = !base64_decode_strict(b64 + 8, n - (size_t)(b64 + 8 - str), out.blobs.back());
            for (const char *q = str; q < b64; q++) /* the media type: printable ASCII */
                if ((unsigned char)*q < 0x20 || (unsigned char)*q > 0x7e) c.bad = true;
            c.blob = (int64_t)out.blobs.size() - 1;
        }
        put(std::string(str, std::min<size_t>(n, 256)) + '\x01' + std::to_string(k));
        return true;
    }
    static const char *strstr_n(const char *s, size_t n, const char *needle) {
        size_t m = strlen(needle);
        for (size_t i = 0; i + m <= n && i < 512; i++)
            if (memcmp(s + i, needle, m) == 0) return s + i;
        return nullptr;
    }
    /* The index of a precut() placeholder "\x01cut<k>", or SIZE_MAX. */
    size_t cut_index(const std::string &v) const {
        if (v.size() < 5 || v.size() > 24 ||
            v.compare(0, 4,
                      "\x01"
                      "cut") != 0)
            return SIZE_MAX;
        char *e = nullptr;
        unsigned long long k = strtoull(v.c_str() + 4, &e, 10);
        return e && !*e && k < out.cut.size() ? (size_t)k : SIZE_MAX;
    }
    bool binary(json::binary_t &) {
        error = "binary value in JSON";
        return false;
    }
    bool start_object(size_t) {
        if (stack.size() >= kMaxDepth) return deep();
        stack.push_back(put(json::value_t::object));
        return true;
    }
    bool key(std::string &k) {
        elem = &(*stack.back())[k];
        last_key = k;
        return true;
    }
    bool end_object() {
        stack.pop_back();
        return true;
    }
    bool start_array(size_t) {
        if (stack.size() >= kMaxDepth) return deep();
        stack.push_back(put(json::value_t::array));
        /* Most glTF arrays are short (a translation, a quaternion, children):
         * one allocation instead of growing 1, 2, 4. */
        stack.back()->get_ref<json::array_t &>().reserve(4);
        return true;
    }
    bool end_array() {
        stack.pop_back();
        return true;
    }
    bool deep() {
        error = "JSON is nested deeper than " + std::to_string(kMaxDepth) + " levels";
        return false;
    }
    template <class E> bool parse_error(size_t, const std::string &, const E &ex) {
        error = std::string(ex.id == 406 ? "JSON number out of range: " : "JSON syntax error: ") +
                json_msg(ex);
        return false;
    }
};

bool has_control(const char *s, size_t n) {
    for (size_t i = 0; i < n; i++)
        if ((unsigned char)s[i] < 0x20) return true;
    return false;
}

/* Copies the JSON text with every string token longer than 4096 bytes
 * replaced by "\u0001cut<k>" (its raw span recorded in out.cut): nlohmann's
 * lexer then never copies a data URI character by character. The scan only
 * tracks quotes and escapes; the parser validates everything else. */
std::string precut(const char *s, size_t n, Parsed &out) {
    std::string o;
    size_t at = 0, i = 0;
    while (i < n) {
        if (s[i] != '"') {
            i++;
            continue;
        }
        size_t start = i++;
        while (i < n && s[i] != '"') i += s[i] == '\\' ? 2 : 1;
        if (i >= n) break; /* unterminated: left to the parser */
        size_t end = ++i;
        /* Raw control characters are left for the parser to reject. */
        if (end - start - 2 > 4096 && !has_control(s + start, end - start)) {
            if (o.empty()) o.reserve(n / 8);
            o.append(s + at, start - at);
            o += "\"\\u0001cut" + std::to_string(out.cut.size()) + "\"";
            out.cut.push_back(CutString{end - start - 2, 0, -1, false, start, end});
            at = end;
        }
    }
    if (out.cut.empty()) return std::string();
    o.append(s + at, n - at);
    return o;
}

} // namespace

void parse_json(const char *s, size_t n, bool decode_uris, Parsed &out) {
    std::string cut = precut(s, n, out);
    const char *t = cut.empty() ? s : cut.data();
    size_t tn = cut.empty() ? n : cut.size();
    DomSax sax{out, s, decode_uris, {}, nullptr, {}, {}};
    bool ok = json::sax_parse(t, t + tn, &sax, json::input_format_t::json, true, false);
    if (!ok || !sax.error.empty())
        fail(HS_ERR_INPUT, "%s", sax.error.empty() ? "JSON syntax error" : sax.error.c_str());
    if (!out.root.is_object()) fail(HS_ERR_INPUT, "the JSON root is not an object");
}

/* The JSON text for tinygltf: decoded data URIs replaced by their names. */
std::string rewrite_json(const char *s, size_t n, const Parsed &p) {
    std::string o;
    size_t at = 0;
    for (const CutString &c : p.cut) {
        if (c.blob < 0) continue;
        o.append(s + at, c.start - at);
        o += "\"\\u0001hsmem" + std::to_string(c.blob) + "\"";
        at = c.end;
    }
    o.append(s + at, n - at);
    return o;
}

namespace {

/* Decoded length of a base64 data URI, or -1 if it is not one tinygltf
 * decodes (";base64," and a payload of whole 4-character groups). */
int64_t data_uri_bytes(const std::string &uri, const std::vector<CutString> &cut) {
    size_t b = uri.find(";base64,");
    if (b == std::string::npos) return -1;
    size_t len = uri.size(), pad = 0;
    size_t mark = uri.find('\x01');
    if (mark != std::string::npos && mark == 256) {
        size_t k = strtoull(uri.c_str() + mark + 1, nullptr, 10);
        if (k < cut.size()) {
            len = cut[k].len;
            pad = cut[k].pad;
        }
    } else {
        while (pad < 2 && pad < len && uri[len - 1 - pad] == '=') pad++;
    }
    size_t payload = len - (b + 8);
    if (payload % 4) return -1;
    return (int64_t)(payload / 4 * 3) - (int64_t)pad;
}

/* ==== JSON checks ===================================================== */

std::string snippet(const json &v) {
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

const char *type_desc(const json &v) {
    switch (v.type()) {
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::null: return "null";
    case json::value_t::number_float: return "a number";
    default: return "an integer";
    }
}

[[noreturn]] void mismatch(const json &v, const char *want, const std::string &path) {
    fail(HS_ERR_INPUT, "%s: expected %s, got %s %s", path.c_str(), want, type_desc(v),
         snippet(v).c_str());
}

bool is_uint(const json &v) {
    return v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
}

} // namespace

void check_version(const json &root) {
    auto a = root.find("asset");
    if (a == root.end())
        fail(HS_ERR_INPUT,
             "no 'asset' object: not a glTF 2.0 file (glTF 2.0 requires asset.version)");
    if (!a->is_object()) mismatch(*a, "an object", "/asset");
    auto v = a->find("version");
    if (v == a->end()) fail(HS_ERR_INPUT, "asset.version is missing: not a glTF 2.0 file");
    if (!v->is_string()) {
        if (v->is_number())
            fail(HS_ERR_INPUT,
                 "asset.version is the number %s: a glTF 1.0 file? Only glTF 2.0 is supported",
                 snippet(*v).c_str());
        mismatch(*v, "a string", "/asset/version");
    }
    const std::string &vs = v->get_ref<const std::string &>();
    unsigned major = 0, minor = 0;
    char tail;
    if (sscanf(vs.c_str(), "%u.%u%c", &major, &minor, &tail) != 2)
        fail(HS_ERR_INPUT, "asset.version \"%s\" is not of the form major.minor", vs.c_str());
    if (major < 2)
        fail(HS_ERR_INPUT,
             "glTF %s files are not supported (asset.version \"%s\"); only glTF 2.0 is", vs.c_str(),
             vs.c_str());
    if (major > 2) fail(HS_ERR_INPUT, "unsupported glTF version \"%s\" (only 2.x)", vs.c_str());
    auto mv = a->find("minVersion");
    if (mv != a->end() && mv->is_string()) {
        unsigned M = 0, m = 0;
        if (sscanf(mv->get_ref<const std::string &>().c_str(), "%u.%u", &M, &m) == 2 &&
            (M > 2 || (M == 2 && m > 0)))
            fail(HS_ERR_INPUT,
                 "the file requires glTF %u.%u (asset.minVersion); only 2.0 is supported", M, m);
    }
}

namespace {

/* The glTF 2.0 core schema, as far as types and references go. */
enum Kind : uint8_t { K_ANY, K_STR, K_BOOL, K_NUM, K_INT, K_UINT, K_ID, K_OBJ, K_ARR };

struct Schema;
struct Field {
    const char *key;
    Kind kind;
    Kind elem; /* K_ARR: kind of the elements */
    bool req;
    const Schema *sub; /* K_OBJ, or K_ARR of K_OBJ */
    const char *ref;   /* K_ID, or K_ARR of K_ID: root collection */
    uint8_t len;       /* K_ARR: exact length, 0 = any */
};
struct Schema {
    const Field *f;
    size_t n;
    Kind wild; /* kind of every unlisted member (K_ANY: unchecked) */
    const char *wild_ref;
};

#define F(key, kind) \
    { key, kind, K_ANY, false, nullptr, nullptr, 0 }
#define FR(key, kind) \
    { key, kind, K_ANY, true, nullptr, nullptr, 0 }
#define FID(key, ref) \
    { key, K_ID, K_ANY, false, nullptr, ref, 0 }
#define FIDR(key, ref) \
    { key, K_ID, K_ANY, true, nullptr, ref, 0 }
#define FOBJ(key, sub) \
    { key, K_OBJ, K_ANY, false, &sub, nullptr, 0 }
#define FOBJR(key, sub) \
    { key, K_OBJ, K_ANY, true, &sub, nullptr, 0 }
#define FARR(key, elem, len) \
    { key, K_ARR, elem, false, nullptr, nullptr, len }
#define FARRID(key, ref) \
    { key, K_ARR, K_ID, false, nullptr, ref, 0 }
#define FARROBJ(key, sub, req) \
    { key, K_ARR, K_OBJ, req, &sub, nullptr, 0 }
#define SCHEMA(name, ...)                   \
    const Field name##_f[] = {__VA_ARGS__}; \
    const Schema name = {name##_f, sizeof name##_f / sizeof name##_f[0], K_ANY, nullptr}

SCHEMA(S_texinfo, FIDR("index", "textures"), F("texCoord", K_UINT));
SCHEMA(S_normaltex, FIDR("index", "textures"), F("texCoord", K_UINT), F("scale", K_NUM));
SCHEMA(S_occltex, FIDR("index", "textures"), F("texCoord", K_UINT), F("strength", K_NUM));
SCHEMA(S_pbr, FARR("baseColorFactor", K_NUM, 4), FOBJ("baseColorTexture", S_texinfo),
       F("metallicFactor", K_NUM), F("roughnessFactor", K_NUM),
       FOBJ("metallicRoughnessTexture", S_texinfo));
SCHEMA(S_material, FOBJ("pbrMetallicRoughness", S_pbr), FOBJ("normalTexture", S_normaltex),
       FOBJ("occlusionTexture", S_occltex), FOBJ("emissiveTexture", S_texinfo),
       FARR("emissiveFactor", K_NUM, 3), F("alphaMode", K_STR), F("alphaCutoff", K_NUM),
       F("doubleSided", K_BOOL), F("name", K_STR));
SCHEMA(S_sp_indices, FIDR("bufferView", "bufferViews"), F("byteOffset", K_UINT),
       FR("componentType", K_INT));
SCHEMA(S_sp_values, FIDR("bufferView", "bufferViews"), F("byteOffset", K_UINT));
SCHEMA(S_sparse, FR("count", K_INT), FOBJR("indices", S_sp_indices), FOBJR("values", S_sp_values));
SCHEMA(S_accessor, FID("bufferView", "bufferViews"), F("byteOffset", K_UINT),
       FR("componentType", K_INT), F("normalized", K_BOOL), FR("count", K_INT), FR("type", K_STR),
       FARR("max", K_NUM, 0), FARR("min", K_NUM, 0), FOBJ("sparse", S_sparse), F("name", K_STR));
SCHEMA(S_target, FID("node", "nodes"), FR("path", K_STR));
SCHEMA(S_channel, FR("sampler", K_UINT), FOBJR("target", S_target));
SCHEMA(S_asampler, FIDR("input", "accessors"), F("interpolation", K_STR),
       FIDR("output", "accessors"));
SCHEMA(S_animation, FARROBJ("channels", S_channel, true), FARROBJ("samplers", S_asampler, true),
       F("name", K_STR));
SCHEMA(S_asset, F("copyright", K_STR), F("generator", K_STR), FR("version", K_STR),
       F("minVersion", K_STR));
SCHEMA(S_buffer, F("uri", K_STR), FR("byteLength", K_INT), F("name", K_STR));
SCHEMA(S_bufferview, FIDR("buffer", "buffers"), F("byteOffset", K_UINT), FR("byteLength", K_INT),
       F("byteStride", K_INT), F("target", K_INT), F("name", K_STR));
SCHEMA(S_ortho, FR("xmag", K_NUM), FR("ymag", K_NUM), FR("zfar", K_NUM), FR("znear", K_NUM));
SCHEMA(S_persp, F("aspectRatio", K_NUM), FR("yfov", K_NUM), F("zfar", K_NUM), FR("znear", K_NUM));
SCHEMA(S_camera, FOBJ("orthographic", S_ortho), FOBJ("perspective", S_persp), FR("type", K_STR),
       F("name", K_STR));
SCHEMA(S_image, F("uri", K_STR), F("mimeType", K_STR), FID("bufferView", "bufferViews"),
       F("name", K_STR));
const Field S_attributes_f[] = {F("extensions", K_ANY)};
const Schema S_attributes = {S_attributes_f, 1, K_ID, "accessors"};
SCHEMA(S_primitive, FOBJR("attributes", S_attributes), FID("indices", "accessors"),
       FID("material", "materials"), F("mode", K_INT), FARROBJ("targets", S_attributes, false));
SCHEMA(S_mesh, FARROBJ("primitives", S_primitive, true), FARR("weights", K_NUM, 0),
       F("name", K_STR));
SCHEMA(S_node, FID("camera", "cameras"), FARRID("children", "nodes"), FID("skin", "skins"),
       FARR("matrix", K_NUM, 16), FID("mesh", "meshes"), FARR("rotation", K_NUM, 4),
       FARR("scale", K_NUM, 3), FARR("translation", K_NUM, 3), FARR("weights", K_NUM, 0),
       F("name", K_STR));
SCHEMA(S_sampler, F("magFilter", K_INT), F("minFilter", K_INT), F("wrapS", K_INT),
       F("wrapT", K_INT), F("name", K_STR));
SCHEMA(S_scene, FARRID("nodes", "nodes"), F("name", K_STR));
SCHEMA(S_skin, FID("inverseBindMatrices", "accessors"), FID("skeleton", "nodes"),
       {"joints", K_ARR, K_ID, true, nullptr, "nodes", 0}, F("name", K_STR));
SCHEMA(S_texture, FID("sampler", "samplers"), FID("source", "images"), F("name", K_STR));
SCHEMA(S_root, FARR("extensionsUsed", K_STR, 0), FARR("extensionsRequired", K_STR, 0),
       FOBJR("asset", S_asset), FARROBJ("accessors", S_accessor, false),
       FARROBJ("animations", S_animation, false), FARROBJ("buffers", S_buffer, false),
       FARROBJ("bufferViews", S_bufferview, false), FARROBJ("cameras", S_camera, false),
       FARROBJ("images", S_image, false), FARROBJ("materials", S_material, false),
       FARROBJ("meshes", S_mesh, false), FARROBJ("nodes", S_node, false),
       FARROBJ("samplers", S_sampler, false), FID("scene", "scenes"),
       FARROBJ("scenes", S_scene, false), FARROBJ("skins", S_skin, false),
       FARROBJ("textures", S_texture, false));

#undef F
#undef FR
#undef FID
#undef FIDR
#undef FOBJ
#undef FOBJR
#undef FARR
#undef FARRID
#undef FARROBJ
#undef SCHEMA

struct SchemaWalk {
    const json &root;

    size_t count(const char *coll) const {
        auto it = root.find(coll);
        return it != root.end() && it->is_array() ? it->size() : 0;
    }

    void value(const json &v, Kind k, const Schema *sub, const char *ref,
               const std::string &path) const {
        switch (k) {
        case K_ANY: return;
        case K_STR:
            if (!v.is_string()) mismatch(v, "a string", path);
            return;
        case K_BOOL:
            if (!v.is_boolean()) mismatch(v, "a boolean", path);
            return;
        case K_NUM:
            if (!v.is_number()) mismatch(v, "a number", path);
            return;
        case K_INT:
            if (!v.is_number_integer()) mismatch(v, "an integer", path);
            return;
        case K_UINT:
            if (!is_uint(v)) mismatch(v, "a non-negative integer", path);
            return;
        case K_ID: {
            if (!is_uint(v)) mismatch(v, "an index (a non-negative integer)", path);
            uint64_t i = v.get<uint64_t>();
            size_t n = count(ref);
            if (i >= n)
                fail(HS_ERR_INPUT, "%s: refers to %s[%llu] but the file has %zu %s", path.c_str(),
                     ref, (unsigned long long)i, n, ref);
            return;
        }
        case K_OBJ:
            if (!v.is_object()) mismatch(v, "an object", path);
            object(v, *sub, path);
            return;
        case K_ARR: return; /* arrays are handled by the field */
        }
    }

    void object(const json &o, const Schema &s, const std::string &path) const {
        for (size_t i = 0; i < s.n; i++) {
            const Field &f = s.f[i];
            auto it = o.find(f.key);
            if (it == o.end()) {
                if (f.req)
                    fail(HS_ERR_INPUT, "%s: required property '%s' is missing",
                         path.empty() ? "(root)" : path.c_str(), f.key);
                continue;
            }
            std::string p = path + "/" + f.key;
            if (f.kind == K_ARR) {
                if (!it->is_array()) mismatch(*it, "an array", p);
                if (f.len && it->size() != f.len)
                    fail(HS_ERR_INPUT, "%s: expected %u numbers, got %zu", p.c_str(), f.len,
                         it->size());
                size_t k = 0;
                for (const json &e : *it)
                    value(e, f.elem, f.sub, f.ref, p + "/" + std::to_string(k++));
            } else {
                value(*it, f.kind, f.sub, f.ref, p);
            }
        }
        if (s.wild != K_ANY)
            for (auto it = o.begin(); it != o.end(); ++it) {
                if (it.key() == "extensions" || it.key() == "extras") continue;
                value(it.value(), s.wild, nullptr, s.wild_ref, path + "/" + it.key());
            }
        auto e = o.find("extensions");
        if (e != o.end()) {
            if (!e->is_object()) mismatch(*e, "an object", path + "/extensions");
            for (auto it = e->begin(); it != e->end(); ++it)
                if (!it->is_object()) mismatch(*it, "an object", path + "/extensions/" + it.key());
        }
    }
};

} // namespace

void check_schema(const json &root) { SchemaWalk{root}.object(root, S_root, ""); }

bool str_in(const json &root, const char *list, const char *name) {
    auto it = root.find(list);
    if (it == root.end() || !it->is_array()) return false;
    for (const json &e : *it)
        if (e.is_string() && e.get_ref<const std::string &>() == name) return true;
    return false;
}

/* Required extensions that change no geometry or transform, or that this
 * file implements (KHR_mesh_quantization). Anything else is refused. */
namespace {

bool ext_supported(const std::string &e) {
    static const char *const ok[] = {"KHR_mesh_quantization",
                                     "KHR_texture_transform",
                                     "KHR_texture_basisu",
                                     "EXT_texture_webp",
                                     "EXT_texture_avif",
                                     "KHR_lights_punctual",
                                     "KHR_materials_variants",
                                     "KHR_xmp_json_ld",
                                     "EXT_lights_image_based",
                                     "MSFT_texture_dds",
                                     "KHR_materials_pbrSpecularGlossiness",
                                     "KHR_technique_webgl",
                                     "KHR_techniques_webgl",
                                     "KHR_materials_common"};
    for (const char *k : ok)
        if (e == k) return true;
    return e.compare(0, 14, "KHR_materials_") == 0;
}

} // namespace

void check_extensions(const json &root, Warnings &warn) {
    auto it = root.find("extensionsRequired");
    if (it != root.end())
        for (const json &e : *it) {
            const std::string &n = e.get_ref<const std::string &>();
            if (n == "KHR_draco_mesh_compression")
                fail(HS_ERR_INPUT,
                     "required extension KHR_draco_mesh_compression is not supported "
                     "(Draco-compressed meshes cannot be read; re-export without Draco)");
            if (n == "EXT_meshopt_compression")
                fail(HS_ERR_INPUT, "required extension EXT_meshopt_compression is not supported "
                                   "(compressed buffers cannot be read)");
            if (!ext_supported(n))
                fail(HS_ERR_INPUT, "required extension %s is not supported", n.c_str());
        }
    static const char *const geo[] = {"EXT_mesh_gpu_instancing", "EXT_meshopt_compression"};
    for (const char *g : geo)
        if (str_in(root, "extensionsUsed", g) && !str_in(root, "extensionsRequired", g))
            warn.add(std::string(g) + " is used but not supported: its fallback is loaded");
}

namespace {

uint64_t ju(const json &o, const char *k, uint64_t def = 0) {
    auto it = o.find(k);
    return it == o.end() ? def : it->get<uint64_t>();
}
int64_t ji(const json &o, const char *k, int64_t def = 0) {
    auto it = o.find(k);
    return it == o.end() ? def : it->get<int64_t>();
}

uint64_t sat_add(uint64_t a, uint64_t b) { return a + b < a ? UINT64_MAX : a + b; }

std::string decode_uri(const std::string &uri) {
    size_t n = 0;
    char *d = hs__uri_decode(uri.data(), uri.size(), &n);
    if (!d) throw std::bad_alloc();
    std::string r(d, n);
    hs_free(d);
    return r;
}

/* Reads buffer i's external file (uri as in the JSON) into p.blobs. */
void read_buffer(Parsed &p, size_t i, const std::string &uri, uint64_t len, const char *path,
                 const hs_gltf_opts &o) {
    std::string dec = decode_uri(uri);
    hs_err e;
    char *file = nullptr;
    hs_status st = hs__uri_resolve(path, dec.data(), dec.size(), o.allow_uri_outside, &file, &e);
    if (st != HS_OK) fail(st, "buffer %zu: '%s': %s", i, uri.c_str(), e.msg);
    std::unique_ptr<char, HsFree> fp(file);
    hs__file f;
    /* One byte more than declared: a longer file is a size mismatch, read
     * no further than that. */
    st = hs__file_read(file, "", len + 1, &f, &e);
    if (st == HS_ERR_LIMIT)
        fail(HS_ERR_INPUT, "buffer %zu: '%s' is longer than its byteLength %llu", i, uri.c_str(),
             (unsigned long long)len);
    if (st != HS_OK) fail(st, "buffer %zu: '%s': %s", i, uri.c_str(), e.msg);
    std::unique_ptr<unsigned char, HsFree> fd(f.data);
    if (f.size != len)
        fail(HS_ERR_INPUT, "buffer %zu: '%s' has %llu bytes but byteLength is %llu", i, uri.c_str(),
             (unsigned long long)f.size, (unsigned long long)len);
    p.blobs.emplace_back(f.data, f.data + f.size);
    p.files[dec].push_back(p.blobs.size() - 1);
}

} // namespace

/* Long (about 210 lines) on purpose: one check per glTF array, in the
 * order the arrays refer to each other (buffers, images, bufferViews,
 * accessors, meshes, cameras, nodes), each reading the sizes the ones
 * before it recorded; kept together so that every bound a later check
 * relies on is visibly established above it (docs/threat-model.md). */
std::vector<uint64_t> check_layout(Parsed &pj, const hs__glb &c, const char *path,
                                   const hs_gltf_opts &o, uint64_t budget, Warnings &warn) {
    const json &root = pj.root;
    const std::vector<CutString> &cut = pj.cut;
    std::vector<uint64_t> buf_len, bv_off, bv_len, bv_stride;
    if (root.contains("buffers")) {
        size_t i = 0;
        uint64_t total = 0;
        for (const json &b : root["buffers"]) {
            int64_t len = ji(b, "byteLength");
            if (len < 1)
                fail(HS_ERR_INPUT, "/buffers/%zu/byteLength: %lld, must be at least 1", i,
                     (long long)len);
            total = sat_add(total, (uint64_t)len);
            if (total > budget)
                fail(HS_ERR_LIMIT,
                     "buffers 0..%zu declare %llu bytes, above the memory budget of %llu bytes "
                     "(--max-memory)",
                     i, (unsigned long long)total, (unsigned long long)budget);
            buf_len.push_back((uint64_t)len);
            i++;
        }
        i = 0;
        for (const json &b : root["buffers"]) {
            uint64_t len = buf_len[i];
            auto u = b.find("uri");
            if (u == b.end()) {
                if (!c.glb)
                    fail(HS_ERR_INPUT,
                         "buffer %zu has no uri (only a .glb may store a buffer in its BIN chunk)",
                         i);
                if (i != 0)
                    fail(HS_ERR_INPUT,
                         "buffer %zu has no uri (only buffer 0 may use the .glb BIN chunk)", i);
                if (!c.bin)
                    fail(HS_ERR_INPUT,
                         "buffer 0 refers to the .glb BIN chunk but the file has none");
                if (len > c.bin_len)
                    fail(HS_ERR_INPUT,
                         "buffer 0 has byteLength %llu but the .glb BIN chunk has only %zu bytes",
                         (unsigned long long)len, c.bin_len);
            } else {
                const std::string &uri = u->get_ref<const std::string &>();
                if (uri.compare(0, 5, "data:") == 0) {
                    if (uri.find(";base64,") == std::string::npos)
                        fail(HS_ERR_INPUT, "buffer %zu: only base64 data URIs are supported", i);
                    int64_t dl = data_uri_bytes(uri, cut);
                    size_t mark = uri.find('\x01');
                    if (mark == 256) { /* decoded while parsing: its size is exact */
                        size_t k = strtoull(uri.c_str() + mark + 1, nullptr, 10);
                        if (k < cut.size() && cut[k].blob >= 0)
                            dl = cut[k].bad ? -1 : (int64_t)pj.blobs[(size_t)cut[k].blob].size();
                    }
                    if (dl < 0)
                        fail(HS_ERR_INPUT, "buffer %zu: its data URI is not valid base64", i);
                    if ((uint64_t)dl != len)
                        fail(
                            HS_ERR_INPUT,
                            "buffer %zu: its data URI decodes to %lld bytes but byteLength is %llu",
                            i, (long long)dl, (unsigned long long)len);
                } else {
                    read_buffer(pj, i, uri, len, path, o);
                }
            }
            i++;
        }
    }
    if (root.contains("images")) {
        /* Never opened: a missing image (or one outside the folder) is a
         * warning, as images are not used. */
        size_t i = 0;
        for (const json &im : root["images"]) {
            auto u = im.find("uri");
            if (u != im.end() && u->get_ref<const std::string &>().compare(0, 5, "data:") != 0) {
                const std::string &uri = u->get_ref<const std::string &>();
                std::string dec = decode_uri(uri);
                hs_err e;
                char *file = nullptr;
                hs_status st = hs__uri_resolve(path, dec.data(), dec.size(), o.allow_uri_outside,
                                               &file, &e);
                hs_free(file);
                if (st == HS_ERR_NOMEM) throw std::bad_alloc();
                if (st != HS_OK)
                    warn.add("image " + std::to_string(i) + ": '" + clean_msg(uri) + "': " + e.msg +
                             " (images are not read)");
            }
            i++;
        }
    }
    if (root.contains("bufferViews")) {
        size_t i = 0;
        for (const json &v : root["bufferViews"]) {
            uint64_t b = ju(v, "buffer"), off = ju(v, "byteOffset");
            int64_t len = ji(v, "byteLength"), stride = ji(v, "byteStride", 0);
            if (len < 1)
                fail(HS_ERR_INPUT, "/bufferViews/%zu/byteLength: %lld, must be at least 1", i,
                     (long long)len);
            if (!hs__range_in(off, (uint64_t)len, buf_len[b]))
                fail(HS_ERR_INPUT,
                     "bufferView %zu (%llu bytes from offset %llu) runs past the end of buffer "
                     "%llu (%llu bytes)",
                     i, (unsigned long long)len, (unsigned long long)off, (unsigned long long)b,
                     (unsigned long long)buf_len[b]);
            if (v.contains("byteStride") && (stride < 4 || stride > 252 || stride % 4))
                fail(HS_ERR_INPUT,
                     "bufferView %zu: byteStride %lld is not a multiple of 4 in [4, 252]", i,
                     (long long)stride);
            bv_off.push_back(off);
            bv_len.push_back((uint64_t)len);
            bv_stride.push_back(v.contains("byteStride") ? (uint64_t)stride : 0);
            i++;
        }
    }
    if (root.contains("accessors")) {
        size_t i = 0;
        for (const json &a : root["accessors"]) {
            int64_t ct = ji(a, "componentType"), count = ji(a, "count");
            int cs = hs__gl_comp_size((int)ct), cols = 1;
            if (!cs)
                fail(HS_ERR_INPUT,
                     "accessor %zu: componentType %lld (%s) is not allowed in glTF 2.0", i,
                     (long long)ct, hs__gl_comp_name((int)ct));
            const std::string &type = a["type"].get_ref<const std::string &>();
            int comps = hs__gl_type_comps(type.c_str(), &cols);
            if (!comps) fail(HS_ERR_INPUT, "accessor %zu: unknown type \"%s\"", i, type.c_str());
            if (count < 1)
                fail(HS_ERR_INPUT, "accessor %zu: count %lld, must be at least 1", i,
                     (long long)count);
            uint64_t es = hs__gl_elem_size(comps, cols, cs);
            uint64_t aoff = ju(a, "byteOffset");
            if (a.contains("bufferView")) {
                uint64_t bv = ju(a, "bufferView");
                uint64_t stride = bv_stride[bv] ? bv_stride[bv] : es;
                if (stride < es)
                    fail(HS_ERR_INPUT,
                         "accessor %zu: bufferView %llu's byteStride %llu is smaller than one %s "
                         "%s element (%llu bytes)",
                         i, (unsigned long long)bv, (unsigned long long)stride, type.c_str(),
                         hs__gl_comp_name((int)ct), (unsigned long long)es);
                uint64_t need;
                if (!hs__span_end(aoff, stride, (uint64_t)count, es, &need) || need > bv_len[bv])
                    fail(HS_ERR_INPUT,
                         "accessor %zu: %lld elements of %llu bytes from offset %llu need %s%llu "
                         "bytes but bufferView %llu has %llu",
                         i, (long long)count, (unsigned long long)es, (unsigned long long)aoff,
                         need == UINT64_MAX ? "more than " : "", (unsigned long long)need,
                         (unsigned long long)bv, (unsigned long long)bv_len[bv]);
            } else if (aoff) {
                fail(HS_ERR_INPUT, "accessor %zu has a byteOffset but no bufferView", i);
            }
            auto sp = a.find("sparse");
            if (sp != a.end()) {
                int64_t sc = ji(*sp, "count");
                if (sc < 1 || sc > count)
                    fail(HS_ERR_INPUT, "accessor %zu: sparse count %lld is not in [1, %lld]", i,
                         (long long)sc, (long long)count);
                const json &ix = (*sp)["indices"], &vx = (*sp)["values"];
                int ict = (int)ji(ix, "componentType");
                if (ict != HS_GL_UNSIGNED_BYTE && ict != HS_GL_UNSIGNED_SHORT &&
                    ict != HS_GL_UNSIGNED_INT)
                    fail(HS_ERR_INPUT,
                         "accessor %zu: sparse indices have componentType %d (%s), not an unsigned "
                         "type",
                         i, ict, hs__gl_comp_name(ict));
                uint64_t ibv = ju(ix, "bufferView"), ioff = ju(ix, "byteOffset");
                uint64_t vbv = ju(vx, "bufferView"), voff = ju(vx, "byteOffset");
                if (ioff > 0x7fffffff || voff > 0x7fffffff)
                    fail(HS_ERR_LIMIT,
                         "accessor %zu: sparse byteOffset above 2^31 is not supported", i);
                uint64_t ics = (uint64_t)hs__gl_comp_size(ict), iend, vend;
                if (!hs__span_end(ioff, ics, (uint64_t)sc, ics, &iend) || iend > bv_len[ibv])
                    fail(HS_ERR_INPUT,
                         "accessor %zu: %lld sparse indices from offset %llu run past bufferView "
                         "%llu (%llu bytes)",
                         i, (long long)sc, (unsigned long long)ioff, (unsigned long long)ibv,
                         (unsigned long long)bv_len[ibv]);
                if (!hs__span_end(voff, es, (uint64_t)sc, es, &vend) || vend > bv_len[vbv])
                    fail(HS_ERR_INPUT,
                         "accessor %zu: %lld sparse values from offset %llu run past bufferView "
                         "%llu (%llu bytes)",
                         i, (long long)sc, (unsigned long long)voff, (unsigned long long)vbv,
                         (unsigned long long)bv_len[vbv]);
            }
            i++;
        }
    }
    /* Primitive modes, cameras, node transforms: values tinygltf passes on
     * unchecked. */
    if (root.contains("meshes")) {
        size_t mi = 0;
        for (const json &m : root["meshes"]) {
            size_t pi = 0;
            for (const json &p : m["primitives"]) {
                int64_t mode = ji(p, "mode", 4);
                if (mode < 0 || mode > 6)
                    fail(HS_ERR_INPUT,
                         "mesh %zu primitive %zu: mode %lld is not a glTF primitive mode", mi, pi,
                         (long long)mode);
                auto ex = p.find("extensions");
                if (ex != p.end() && ex->contains("KHR_draco_mesh_compression")) {
                    /* Used but not required: the uncompressed fallback must exist. */
                    const json &acc = root["accessors"];
                    bool ok = true;
                    auto chk = [&](uint64_t ai) {
                        const json &a = acc[ai];
                        if (!a.contains("bufferView") && !a.contains("sparse")) ok = false;
                    };
                    for (auto it = p["attributes"].begin(); it != p["attributes"].end(); ++it)
                        if (it.key() == "POSITION") chk(it->get<uint64_t>());
                    if (p.contains("indices")) chk(p["indices"].get<uint64_t>());
                    if (!ok)
                        fail(HS_ERR_INPUT,
                             "mesh %zu primitive %zu is compressed with KHR_draco_mesh_compression "
                             "(not "
                             "supported) and has no uncompressed fallback",
                             mi, pi);
                }
                pi++;
            }
            mi++;
        }
    }
    if (root.contains("cameras")) {
        size_t i = 0;
        for (const json &cam : root["cameras"]) {
            const std::string &t = cam["type"].get_ref<const std::string &>();
            if (t != "perspective" && t != "orthographic")
                fail(HS_ERR_INPUT,
                     "camera %zu: type \"%s\" is neither perspective nor orthographic", i,
                     t.c_str());
            if (!cam.contains(t))
                fail(HS_ERR_INPUT, "camera %zu: type is %s but '%s' is missing", i, t.c_str(),
                     t.c_str());
            i++;
        }
    }
    if (root.contains("nodes")) {
        size_t i = 0;
        for (const json &n : root["nodes"]) {
            if (n.contains("matrix") &&
                (n.contains("translation") || n.contains("rotation") || n.contains("scale")))
                fail(HS_ERR_INPUT, "node %zu has both a matrix and translation/rotation/scale", i);
            i++;
        }
    }
    return buf_len;
}

} // namespace hs_gltf
