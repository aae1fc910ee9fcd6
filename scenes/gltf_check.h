/* scenes/gltf_check.h: the parts of glTF import that need no JSON and no
 * tinygltf type (private to scenes/gltf*.{c,cpp}; gltf_check.c):
 *  - checked byte-range arithmetic (every offset + length sum of the
 *    layout checks goes through it: no sum wraps past 2^64);
 *  - the .glb container (header and chunk lengths);
 *  - uri decoding and containment: a uri names a file inside the scene
 *    file's folder (after percent-decoding, with symbolic links resolved)
 *    unless the caller allows more;
 *  - reading a regular file, never anything else (opened with O_NONBLOCK,
 *    so a FIFO cannot block; fstat'ed, then refused unless regular);
 *  - strict base64, component sizes and accessor element sizes.
 * Errors fill an hs_err: messages say what and where, without the scene
 * file's name (callers prefix it). Thread-safety: reentrant. */
#ifndef HS_GLTF_CHECK_H
#define HS_GLTF_CHECK_H

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* glTF componentType values. */
enum {
    HS_GL_BYTE = 5120,
    HS_GL_UNSIGNED_BYTE = 5121,
    HS_GL_SHORT = 5122,
    HS_GL_UNSIGNED_SHORT = 5123,
    HS_GL_INT = 5124,
    HS_GL_UNSIGNED_INT = 5125,
    HS_GL_FLOAT = 5126,
    HS_GL_DOUBLE = 5130
};

/* Bytes of a glTF 2.0 accessor component, 0 if not allowed (INT, DOUBLE). */
int hs__gl_comp_size(int ct);
const char *hs__gl_comp_name(int ct);
/* Components of an accessor type ("VEC3"...), 0 if unknown; *cols: the
 * matrix columns (1 for non-matrices). */
int hs__gl_type_comps(const char *type, int *cols);
/* Bytes of one element: matrix columns start on 4-byte boundaries. */
uint64_t hs__gl_elem_size(int comps, int cols, int cs);

/* *out = a + b; 0 if it wraps. */
int hs__add_u64(uint64_t a, uint64_t b, uint64_t *out);
/* *out = a * b; 0 if it wraps. */
int hs__mul_u64(uint64_t a, uint64_t b, uint64_t *out);
/* The end of count elements of es bytes, stride apart, from off:
 * off + stride * (count - 1) + es (count >= 1). 0 if it wraps. */
int hs__span_end(uint64_t off, uint64_t stride, uint64_t count, uint64_t es, uint64_t *end);
/* 1 if [off, off + len) lies within [0, size). */
int hs__range_in(uint64_t off, uint64_t len, uint64_t size);

/* The .glb container of d[0..n). */
typedef struct hs__glb {
    int glb;          /* 1: a .glb; 0: JSON text */
    const char *json; /* the JSON text (into d) */
    size_t json_len;
    const unsigned char *bin; /* the BIN chunk payload, NULL if none */
    size_t bin_len;
} hs__glb;
#define HS_GLB_CHUNK_JSON 0x4E4F534Au
#define HS_GLB_CHUNK_BIN 0x004E4942u
hs_status hs__glb_parse(const unsigned char *d, size_t n, hs__glb *out, hs_err *err);

/* Percent-decodes s[0..n) as tinygltf does ('+' is a space, "%XX" a byte,
 * a malformed escape stays as is). Returns a malloc'd NUL-terminated
 * string (*len bytes, which may include NUL bytes), NULL on OOM. */
char *hs__uri_decode(const char *s, size_t n, size_t *len);

/* A malloc'd regular file's contents. */
typedef struct hs__file {
    unsigned char *data;
    uint64_t size;
} hs__file;

/* Reads path, a regular file of at most max_size bytes (larger:
 * HS_ERR_LIMIT). what names it in messages ("" for the scene file itself).
 * Never blocks on a FIFO or device and never reads one: HS_ERR_IO "is not
 * a regular file". Errors: HS_ERR_IO, HS_ERR_LIMIT, HS_ERR_NOMEM. */
hs_status hs__file_read(const char *path, const char *what, uint64_t max_size, hs__file *out,
                        hs_err *err);

/* Resolves a decoded uri (dec[0..n)) against the folder of the scene file
 * scene_path. Unless allow_outside, the uri must be relative, must not
 * climb out of the folder with "..", and its real path (symbolic links
 * resolved) must lie inside the folder's real path; nothing outside the
 * folder is touched (no stat, no open) before that is known, except to
 * resolve symbolic links inside it. *out: a malloc'd path to open.
 * Errors: HS_ERR_INPUT (empty, a NUL byte, outside the folder), HS_ERR_IO
 * (does not exist), HS_ERR_NOMEM. */
hs_status hs__uri_resolve(const char *scene_path, const char *dec, size_t n, int allow_outside,
                          char **out, hs_err *err);

/* Strict base64 (standard alphabet, '=' only at the end) of s[0..n) into
 * out (room for n / 4 * 3 bytes); *len: the decoded length. 0 if invalid. */
int hs__base64_decode(const char *s, size_t n, unsigned char *out, size_t *len);
/* Decoded length of a strict base64 payload of n characters ending in pad
 * '=' characters, or -1 if n is not a multiple of 4. */
int64_t hs__base64_len(size_t n, size_t pad);

#ifdef __cplusplus
}
#endif
#endif
