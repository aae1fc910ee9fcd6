/* scenes/gltf_int.hpp: what the C++ parts of glTF import and export share
 * (private to scenes/gltf_*.cpp): errors thrown as Fail inside them and
 * turned into an hs_status at the C boundary (guarded), warnings, and the
 * JSON phase's results (gltf_json.cpp) that the tinygltf adapter
 * (gltf_load.cpp) consumes. C++ exceptions never leave these files. */
#ifndef HS_GLTF_INT_HPP
#define HS_GLTF_INT_HPP

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "scenes/gltf.h"
#include "scenes/gltf_check.h"

namespace hs_gltf {

using json = nlohmann::json;

/* ==== errors ========================================================== */

/* Thrown inside the glTF C++ files only; caught at the C boundary. */
struct Fail {
    hs_status st;
    std::string msg;
};

[[noreturn]] inline void fail(hs_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
inline void fail(hs_status st, const char *fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    throw Fail{st, buf};
}

struct Warnings {
    uint32_t n = 0;
    std::string first;
    void add(const std::string &w) {
        if (n == 0) first = w;
        n++;
    }
};

/* A message from tinygltf: first line only, never a whole data URI. */
inline std::string clean_msg(const std::string &m) {
    std::string s = m.substr(0, m.find('\n'));
    size_t d = s.find("data:");
    if (d != std::string::npos && s.size() > d + 48) s = s.substr(0, d + 48) + "...";
    if (s.size() > 300) s = s.substr(0, 300) + "...";
    return s;
}

/* An nlohmann message without its "[json.exception...] " tag, and with
 * "last read: '...'" cut to a readable length. */
inline std::string json_msg(const std::exception &e) {
    std::string w = e.what();
    size_t p = w.find("] ");
    if (w.compare(0, 16, "[json.exception.") == 0 && p != std::string::npos) w = w.substr(p + 2);
    size_t lr = w.find("; last read: '");
    if (lr != std::string::npos && w.size() > lr + 14 + 40) w = w.substr(0, lr + 14 + 40) + "...'";
    return w;
}

/* hs_free deleter for arrays handed to the scene. */
struct HsFree {
    void operator()(void *p) const { hs_free(p); }
};
template <class T> using hs_ptr = std::unique_ptr<T, HsFree>;

/* Throws the status in e if it is not HS_OK. */
inline void check(hs_status st, const hs_err &e) {
    if (st != HS_OK) throw Fail{st, e.msg};
}

/* Runs f, turning what it throws into a status and a message. */
template <class F> hs_status guarded(hs_err *err, F f) {
    try {
        f();
        return HS_OK;
    } catch (const Fail &e) {
        return hs_fail(err, e.st, "%s", e.msg.c_str());
    } catch (const std::bad_alloc &) {
        return hs_fail(err, HS_ERR_NOMEM, "out of memory");
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INTERNAL, "unexpected error: %s", e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "unexpected C++ exception");
    }
}

/* ==== the JSON phase (gltf_json.cpp) ================================== */

/* Long strings are cut before parsing (precut): the checks need the start
 * of a data URI and its decoded length only. In the DOM a cut string is its
 * first 256 bytes and "\x01<k>", k indexing Parsed::cut. In a .gltf, long
 * base64 data URIs under "uri" are also decoded here (tinygltf 2.7.0's
 * decoder and its string copies took 30 s for 10^7 triangles) and the JSON
 * given to tinygltf names them "\u0001hsmem<k>" instead. */
struct CutString {
    size_t len;        /* length (unescaped) */
    size_t pad;        /* trailing '=' characters */
    int64_t blob;      /* index in Parsed::blobs, -1 if not decoded here */
    bool bad;          /* decoded here, but not valid base64 */
    size_t start, end; /* raw span of the JSON string, quotes included */
};

struct Parsed {
    json root;
    std::vector<CutString> cut;
    /* Decoded data URIs, then the external buffers read by check_layout. */
    std::vector<std::vector<unsigned char>> blobs;
    /* The file name tinygltf asks for (its decoding of a buffer uri, or
     * "\x01hsmem<k>") -> blob, for the file-system callbacks. */
    std::map<std::string, std::vector<size_t>> files;
};

/* Parses the JSON text s[0..n) into out (decode_uris: decode long data
 * URIs, for a .gltf). */
void parse_json(const char *s, size_t n, bool decode_uris, Parsed &out);
/* The JSON text for tinygltf: decoded data URIs replaced by their names. */
std::string rewrite_json(const char *s, size_t n, const Parsed &p);
const char kMemPrefix[] = "\x01hsmem";

void check_version(const json &root);
/* Types and references of every core glTF 2.0 property. */
void check_schema(const json &root);
void check_extensions(const json &root, Warnings &warn);
bool str_in(const json &root, const char *list, const char *name);

/* Byte ranges of buffers, bufferViews and accessors, primitive modes,
 * cameras and node properties. External buffers are resolved
 * (hs__uri_resolve: inside the scene file's folder unless allowed), read
 * (hs__file_read) into p.blobs and entered in p.files; images are only
 * looked up (a missing one is a warning), never opened. Returns the
 * declared byteLength of every buffer. budget: the bytes buffers may take
 * in all (HS_ERR_LIMIT above). */
std::vector<uint64_t> check_layout(Parsed &p, const hs__glb &c, const char *path,
                                   const hs_gltf_opts &o, uint64_t budget, Warnings &warn);

} // namespace hs_gltf

#endif
