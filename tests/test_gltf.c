/* tests/test_gltf.c: glTF import/export (scenes/gltf.h) and the bad-input
 * corpus.
 *
 * corpus_*: every .gltf/.glb of Debian's assimp-testmodels (glTF2, and the
 * glTF 1.0 directory beside it) with the expected outcome per file.
 * gen_*: files written at test time into a temporary directory (malformed
 * containers, accessors, node graphs, and the features the loader must
 * decode: strides, offsets, normalized, sparse, uint8, TRS, cameras).
 * roundtrip_*, save_*, large_instanced, khronos_validator: export.
 * hostile_*: files a hostile user would write (offsets that wrap, uris
 * leading out of the folder, FIFOs, declared sizes and instance counts
 * beyond the limits, 10^5 cameras), each once a loader defect. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "check.h"
#include "scenes/gltf.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

#ifndef HS_REPO_ROOT
#define HS_REPO_ROOT "."
#endif

/* ==== temporary directory ============================================= */

static char g_tmp[512];

static int rm_entry(const char *p, const struct stat *sb, int flag, struct FTW *ftw) {
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(p);
}
static void rm_tmp(void) {
    if (g_tmp[0] && !getenv("HS_KEEP_TMP")) nftw(g_tmp, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}
static const char *tmpdir(void) {
    if (!g_tmp[0]) {
        const char *base = getenv("TMPDIR");
        snprintf(g_tmp, sizeof g_tmp, "%s/hs_gltf_XXXXXX", base && *base ? base : "/tmp");
        if (!mkdtemp(g_tmp)) {
            fprintf(stderr, "mkdtemp %s: %s\n", g_tmp, strerror(errno));
            exit(1);
        }
        atexit(rm_tmp);
    }
    return g_tmp;
}
/* Path of a file in the temporary directory (8 rotating buffers). */
static const char *tp(const char *name) {
    static char buf[8][1024];
    static int k;
    char *b = buf[k++ & 7];
    if (snprintf(b, sizeof buf[0], "%s/%s", tmpdir(), name) >= (int)sizeof buf[0]) {
        fprintf(stderr, "temporary path too long\n");
        exit(1);
    }
    return b;
}

static int wfile(const char *path, const void *d, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    int ok = fwrite(d, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}
static unsigned char *rfile(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *d = hs_xmalloc((size_t)len + 1);
    *n = fread(d, 1, (size_t)len, f);
    fclose(f);
    return d;
}

/* Replaces the first occurrence of each (from, to) pair; NULL-terminated.
 * Returns NULL if a 'from' is missing (a test bug). */
static char *subst(const char *src, va_list ap) {
    char *s = hs_strdup(src);
    const char *from;
    while ((from = va_arg(ap, const char *)) != NULL) {
        const char *to = va_arg(ap, const char *);
        char *at = strstr(s, from);
        if (!at) {
            fprintf(stderr, "test bug: '%s' not in the JSON\n", from);
            hs_free(s);
            return NULL;
        }
        size_t lf = strlen(from), lt = strlen(to), ls = strlen(s);
        char *r = hs_xmalloc(ls - lf + lt + 1);
        memcpy(r, s, (size_t)(at - s));
        memcpy(r + (at - s), to, lt);
        strcpy(r + (at - s) + lt, at + lf);
        hs_free(s);
        s = r;
    }
    return s;
}

static char *subst_l(const char *src, ...) {
    va_list ap;
    va_start(ap, src);
    char *r = subst(src, ap);
    va_end(ap);
    return r;
}

/* ==== a small hand-made asset ========================================= */

/* quad.bin: 4 float positions (48 bytes) then u16 indices 0 1 2 0 2 3. */
static void quad_bin(unsigned char b[60]) {
    float p[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    uint16_t ix[6] = {0, 1, 2, 0, 2, 3};
    memcpy(b, p, 48);
    memcpy(b + 48, ix, 12);
}

static const char *QUAD =
    "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
    "\"nodes\":[{\"mesh\":0}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
    "\"buffers\":[{\"uri\":\"BIN\",\"byteLength\":60}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48},"
    "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12}],"
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
    "{\"bufferView\":1,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}";

/* Writes <name>.gltf (JSON made from base with the substitutions, "BIN"
 * replaced by <name>.bin) and <name>.bin; returns the .gltf path or NULL. */
static const char *make_asset(const char *name, const char *base, const void *bin, size_t binlen,
                              ...) {
    va_list ap;
    va_start(ap, binlen);
    char *j = subst(base, ap);
    va_end(ap);
    if (!j) return NULL;
    char binname[256], uri[270];
    snprintf(binname, sizeof binname, "%s.bin", name);
    snprintf(uri, sizeof uri, "\"%s\"", binname);
    char *at = strstr(j, "\"BIN\"");
    if (at) {
        char *r = hs_xmalloc(strlen(j) + strlen(uri) + 1);
        memcpy(r, j, (size_t)(at - j));
        strcpy(r + (at - j), uri);
        strcat(r, at + 5);
        hs_free(j);
        j = r;
    }
    char gname[256];
    snprintf(gname, sizeof gname, "%s.gltf", name);
    const char *path = tp(gname);
    int ok = wfile(path, j, strlen(j)) && (!bin || wfile(tp(binname), bin, binlen));
    hs_free(j);
    return ok ? path : NULL;
}

static int has_bytes(const unsigned char *d, size_t n, const char *s) {
    size_t m = strlen(s);
    for (size_t i = 0; i + m <= n; i++)
        if (memcmp(d + i, s, m) == 0) return 1;
    return 0;
}

static int contains_ci(const char *hay, const char *needle) {
    size_t n = strlen(needle);
    for (; *hay; hay++) {
        size_t k = 0;
        while (k < n && hay[k] && (hay[k] | 32) == (needle[k] | 32)) k++;
        if (k == n) return 1;
    }
    return n == 0;
}

/* Loads path and requires status st with a message containing sub. */
static int expect_fail(const char *path, hs_status st, const char *sub) {
    hs_scene *s = NULL;
    hs_err err;
    err.msg[0] = 0;
    hs_status got = hs_gltf_load(path, &s, NULL, &err);
    if (got == HS_OK) {
        fprintf(stderr, "%s: loaded, but %s (\"%s\") was expected\n", path, hs_status_str(st), sub);
        hs_scene_free(s);
        return 0;
    }
    if (s) {
        fprintf(stderr, "%s: failed but returned a scene\n", path);
        return 0;
    }
    if (got != st || !err.msg[0] || !contains_ci(err.msg, sub)) {
        fprintf(stderr, "%s: got %s \"%s\", expected %s containing \"%s\"\n", path,
                hs_status_str(got), err.msg, hs_status_str(st), sub);
        return 0;
    }
    printf("  %s -> %s: %s\n", strrchr(path, '/') + 1, hs_status_str(got), err.msg);
    return 1;
}

/* Loads path, validates the scene and builds its hierarchy. */
static hs_scene *load_ok(const char *path, hs_gltf_report *rep, hs_hier **h) {
    hs_scene *s = NULL;
    hs_err err;
    hs_gltf_report r;
    if (hs_gltf_load(path, &s, rep ? rep : &r, &err) != HS_OK) {
        fprintf(stderr, "%s: %s\n", path, err.msg);
        return NULL;
    }
    if (hs_scene_validate(s, &err) != HS_OK) {
        fprintf(stderr, "%s: loaded scene does not validate: %s\n", path, err.msg);
        hs_scene_free(s);
        return NULL;
    }
    if (h) {
        if (hs_hier_from_scene(s, NULL, h, &err) != HS_OK || hs_hier_validate(*h, &err) != HS_OK) {
            fprintf(stderr, "%s: hierarchy: %s\n", path, err.msg);
            hs_hier_free(*h);
            *h = NULL;
            hs_scene_free(s);
            return NULL;
        }
    }
    return s;
}

static uint64_t world_tris(const hs_scene *s) {
    hs_scene_stats st;
    hs_scene_stats_get(s, &st);
    return st.triangles;
}

/* ==== the assimp corpus =============================================== */

typedef struct corpus_exp {
    const char *rel; /* under HS_ASSIMP_GLTF2; "../glTF/" for the 1.0 files */
    hs_status st;
    const char *msg; /* st != HS_OK: a substring of the message */
    uint64_t tris;   /* st == HS_OK: world-space triangles */
    uint32_t views, skipped_prims, skipped_cams;
} corpus_exp;

#define OKF(rel, tris, views, sp, sc) \
    { rel, HS_OK, NULL, tris, views, sp, sc }
#define BAD(rel, st, msg) \
    { rel, st, msg, 0, 0, 0, 0 }

/* Expected outcomes. Rejected: malformed per the glTF 2.0 schema or spec
 * in any part, or broken geometry/transforms/node graph. Accepted: problems
 * only in data hiersah does not use (normals, texture coordinates,
 * materials), which the Khronos validator reports but geometry survives. */
static const corpus_exp k_corpus[] = {
    OKF("2CylinderEngine-glTF-Binary/2CylinderEngine.glb", 121496, 1, 0, 0),
    OKF("BoxBadNormals-glTF-Binary/BoxBadNormals.glb", 12, 0, 0, 0),
    OKF("BoxTexcoords-glTF/boxTexcoords.gltf", 12, 0, 0, 0),
    OKF("BoxTextured-glTF-Binary/BoxTextured.glb", 12, 0, 0, 0),
    OKF("BoxTextured-glTF-Embedded/BoxTextured.gltf", 12, 0, 0, 0),
    OKF("BoxTextured-glTF-pbrSpecularGlossiness/BoxTextured.gltf", 12, 0, 0, 0),
    OKF("BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf", 12, 0, 0, 0),
    OKF("BoxTextured-glTF/BoxTextured.gltf", 12, 0, 0, 0),
    BAD("BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", HS_ERR_INPUT, "non-finite"),
    OKF("ClearCoat-glTF/ClearCoatTest.gltf", 37116, 0, 0, 0),
    BAD("IncorrectVertexArrays/Cube.gltf", HS_ERR_INPUT, "runs past the end of buffer"),
    BAD("IndexOutOfRange/AllIndicesOutOfRange.gltf", HS_ERR_INPUT,
        "index 0 is 65535 but POSITION has 24"),
    BAD("IndexOutOfRange/IndexOutOfRange.gltf", HS_ERR_INPUT,
        "is 255 but POSITION has 24 vertices"),
    BAD("MissingBin/BoxTextured.gltf", HS_ERR_IO, "BoxTextured0.bin"),
    BAD("RecursiveNodes/RecursiveNodes.gltf", HS_ERR_INPUT, "cycle: node 0 -> node 1 -> node 0"),
    BAD("SchemaFailures/sceneWrongType.gltf", HS_ERR_INPUT, "/scene: expected an index"),
    BAD("TestNoRootNode/NoScene.gltf", HS_ERR_INPUT,
        "/scene: refers to scenes[0] but the file has 0"),
    BAD("TestNoRootNode/SceneWithoutNodes.gltf", HS_ERR_INPUT, "scene 0 has no nodes"),
    OKF("cameras/Cameras.gltf", 2, 1, 0, 1),
    BAD("draco/2CylinderEngine.gltf", HS_ERR_INPUT, "KHR_draco_mesh_compression"),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_00.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_01.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_02.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_03.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_04.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_05.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_06.gltf", 2, 0, 0, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_07.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_08.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_09.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_10.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_11.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_12.gltf", 0, 0, 1, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_13.gltf", 2, 0, 0, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_14.gltf", 2, 0, 0, 0),
    OKF("glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_15.gltf", 2, 0, 0, 0),
    OKF("glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf", 12, 0, 0, 0),
    OKF("issue_3269/texcoord_crash.gltf", 10, 0, 0, 0),
    OKF("simple_skin/simple_skin.gltf", 8, 0, 0, 0),
    OKF("textureTransform/TextureTransformTest.gltf", 24, 0, 0, 0),
    BAD("wrongTypes/badArray.gltf", HS_ERR_INPUT, "/meshes/0/primitives: expected an array"),
    BAD("wrongTypes/badExtension.gltf", HS_ERR_INPUT, "KHR_texture_transform: expected an object"),
    BAD("wrongTypes/badNumber.gltf", HS_ERR_INPUT, "/materials/0/normalTexture"),
    BAD("wrongTypes/badObject.gltf", HS_ERR_INPUT,
        "/materials/0/pbrMetallicRoughness: expected an object"),
    BAD("wrongTypes/badString.gltf", HS_ERR_INPUT, "/scenes/0/name: expected a string"),
    BAD("wrongTypes/badUint.gltf", HS_ERR_INPUT, "baseColorTexture/index: expected an index"),
    BAD("../glTF/BoxTextured-glTF-Binary/BoxTextured.glb", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/BoxTextured-glTF-Embedded/BoxTextured.gltf", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/BoxTextured-glTF-MaterialsCommon/BoxTextured.gltf", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/BoxTextured-glTF/BoxTextured.gltf", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/CesiumMilkTruck/CesiumMilkTruck.gltf", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/IncorrectVertexArrays/Cube_v1.gltf", HS_ERR_INPUT, "glTF 1.0"),
    BAD("../glTF/TwoBoxes/TwoBoxes.gltf", HS_ERR_INPUT, "glTF 1.0"),
};
#define NCORPUS (sizeof k_corpus / sizeof k_corpus[0])

static int corpus_present(void) {
    struct stat st;
    if (stat(HS_ASSIMP_GLTF2, &st) != 0 || !S_ISDIR(st.st_mode)) {
        fprintf(stderr,
                "the glTF corpus %s is missing: install the Debian package assimp-testmodels "
                "(apt-get install assimp-testmodels; ./setup.sh does)\n",
                HS_ASSIMP_GLTF2);
        return 0;
    }
    return 1;
}

/* Checks one file against its expectation. */
static int corpus_check(const corpus_exp *e) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", HS_ASSIMP_GLTF2, e->rel);
    if (e->st != HS_OK) return expect_fail(path, e->st, e->msg);
    hs_gltf_report rep;
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, &rep, &h);
    if (!s) return 0;
    int ok = 1;
    uint64_t t = world_tris(s);
    if (t != e->tris || h->ntris != e->tris || s->nviews != e->views ||
        rep.skipped_primitives != e->skipped_prims || rep.skipped_cameras != e->skipped_cams) {
        fprintf(stderr,
                "%s: %llu triangles (hierarchy %u), %u views, %u/%u skipped primitives/cameras; "
                "expected %llu, %u, %u/%u\n",
                e->rel, (unsigned long long)t, h->ntris, s->nviews, rep.skipped_primitives,
                rep.skipped_cameras, (unsigned long long)e->tris, e->views, e->skipped_prims,
                e->skipped_cams);
        ok = 0;
    } else {
        printf("  %s: %llu triangles, %u views, %u skipped\n", e->rel, (unsigned long long)t,
               s->nviews, rep.skipped_primitives);
    }
    hs_hier_free(h);
    hs_scene_free(s);
    return ok;
}

/* Runs the expectations whose path starts with prefix; there must be one. */
static int corpus_prefix(const char *prefix) {
    if (!corpus_present()) return 0;
    int n = 0, ok = 1;
    for (size_t i = 0; i < NCORPUS; i++)
        if (strncmp(k_corpus[i].rel, prefix, strlen(prefix)) == 0) {
            n++;
            if (!corpus_check(&k_corpus[i])) ok = 0;
        }
    if (!n) fprintf(stderr, "no corpus entry starts with %s\n", prefix);
    return ok && n > 0;
}

/* The walk: every file either loads (and validates, and gives a valid
 * hierarchy) or fails with HS_ERR_INPUT/HS_ERR_IO and a message; files in
 * the table also meet their expectation, and every table entry exists. */
static int g_walk_files, g_walk_bad, g_walk_known;
static uint8_t g_seen[NCORPUS];
static const char *g_walk_root;

static int walk_entry(const char *p, const struct stat *sb, int flag, struct FTW *ftw) {
    (void)sb;
    (void)ftw;
    if (flag != FTW_F) return 0;
    size_t n = strlen(p);
    if (!(n > 5 && strcmp(p + n - 5, ".gltf") == 0) && !(n > 4 && strcmp(p + n - 4, ".glb") == 0))
        return 0;
    g_walk_files++;
    const char *rel = p + strlen(g_walk_root) + 1;
    char key[1024];
    if (strcmp(g_walk_root, HS_ASSIMP_GLTF2) == 0)
        snprintf(key, sizeof key, "%s", rel);
    else
        snprintf(key, sizeof key, "../glTF/%s", rel);
    for (size_t i = 0; i < NCORPUS; i++)
        if (strcmp(k_corpus[i].rel, key) == 0) {
            g_seen[i] = 1;
            g_walk_known++;
            if (!corpus_check(&k_corpus[i])) g_walk_bad++;
            return 0;
        }
    /* Not in the table: the general contract only. */
    hs_scene *s = NULL;
    hs_err err;
    err.msg[0] = 0;
    hs_status st = hs_gltf_load(p, &s, NULL, &err);
    if (st == HS_OK) {
        hs_hier *h = NULL;
        if (hs_scene_validate(s, &err) != HS_OK || hs_hier_from_scene(s, NULL, &h, &err) != HS_OK ||
            hs_hier_validate(h, &err) != HS_OK) {
            fprintf(stderr, "%s: loaded but: %s\n", key, err.msg);
            g_walk_bad++;
        } else {
            printf("  %s (not in the table): loads, %u triangles\n", key, h->ntris);
        }
        hs_hier_free(h);
        hs_scene_free(s);
    } else if ((st != HS_ERR_INPUT && st != HS_ERR_IO) || !err.msg[0] || s) {
        fprintf(stderr, "%s: failed with %s \"%s\"\n", key, hs_status_str(st), err.msg);
        g_walk_bad++;
    } else {
        printf("  %s (not in the table): %s: %s\n", key, hs_status_str(st), err.msg);
    }
    return 0;
}

static void corpus_walk(void) {
    CHECK(corpus_present());
    memset(g_seen, 0, sizeof g_seen);
    g_walk_files = g_walk_bad = g_walk_known = 0;
    g_walk_root = HS_ASSIMP_GLTF2;
    CHECK(nftw(g_walk_root, walk_entry, 16, FTW_PHYS) == 0);
    g_walk_root = HS_ASSIMP_GLTF2 "/../glTF";
    struct stat st;
    if (stat(g_walk_root, &st) == 0) CHECK(nftw(g_walk_root, walk_entry, 16, FTW_PHYS) == 0);
    printf("corpus: %d files, %d in the table, %d failed\n", g_walk_files, g_walk_known,
           g_walk_bad);
    CHECK_EQ_U(g_walk_bad, 0);
    for (size_t i = 0; i < NCORPUS; i++)
        CHECK_MSG(g_seen[i], "table entry %s not found", k_corpus[i].rel);
    CHECK(g_walk_files >= (int)NCORPUS);
}

static void corpus_index_out_of_range(void) { CHECK(corpus_prefix("IndexOutOfRange/")); }
static void corpus_infinites(void) { CHECK(corpus_prefix("BoxWithInfinites")); }
static void corpus_missing_bin(void) { CHECK(corpus_prefix("MissingBin/")); }
static void corpus_recursive_nodes(void) { CHECK(corpus_prefix("RecursiveNodes/")); }
static void corpus_incorrect_vertex_arrays(void) { CHECK(corpus_prefix("IncorrectVertexArrays/")); }
static void corpus_wrong_types(void) { CHECK(corpus_prefix("wrongTypes/")); }
static void corpus_schema_failures(void) { CHECK(corpus_prefix("SchemaFailures/")); }
static void corpus_no_root_node(void) { CHECK(corpus_prefix("TestNoRootNode/")); }
static void corpus_draco(void) { CHECK(corpus_prefix("draco/")); }
static void corpus_gltf1(void) { CHECK(corpus_prefix("../glTF/")); }
static void corpus_engine(void) { CHECK(corpus_prefix("2CylinderEngine-glTF-Binary/")); }
static void corpus_box_textured(void) { CHECK(corpus_prefix("BoxTextured-")); }
static void corpus_primitive_modes(void) {
    CHECK(corpus_prefix("glTF-Asset-Generator/Mesh_PrimitiveMode/"));
}
static void corpus_issue_3269(void) { CHECK(corpus_prefix("issue_3269/")); }

static void corpus_cameras(void) {
    CHECK(corpus_prefix("cameras/"));
    hs_scene *s = load_ok(HS_ASSIMP_GLTF2 "/cameras/Cameras.gltf", NULL, NULL);
    CHECK(s);
    /* The perspective camera: node translation (0.5 0.5 3), yfov 0.7 rad. */
    const hs_view *v = &s->views[0];
    CHECK(fabs(v->eye[0] - 0.5) < 1e-12 && fabs(v->eye[1] - 0.5) < 1e-12 &&
          fabs(v->eye[2] - 3) < 1e-12);
    CHECK(fabs(v->target[2] - 2) < 1e-12 && fabs(v->target[0] - 0.5) < 1e-12);
    CHECK(fabs(v->up[1] - 1) < 1e-12);
    CHECK(fabs(v->fov_y - 0.7 * 180 / 3.14159265358979323846) < 1e-9);
    CHECK(v->aspect == 1.0);
    /* Camera-only root nodes are views, not roots: one root (the mesh). */
    CHECK_EQ_U(s->nroots, 1);
    hs_scene_free(s);
}

/* ==== generated files: malformed ====================================== */

static void gen_truncated_glb(void) {
    /* A valid .glb from the writer, then cut or corrupted. */
    hs_scene *s = hs_scene_new();
    float *p = hs_xmalloc(9 * sizeof(float));
    float pv[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    memcpy(p, pv, sizeof pv);
    uint32_t *ix = hs_xmalloc(3 * sizeof(uint32_t));
    ix[0] = 0, ix[1] = 1, ix[2] = 2;
    uint32_t m = hs_scene_add_mesh(s, "tri", 3, p, 1, ix);
    hs_scene_add_root(s, hs_scene_add_node(s, "n", NULL, m));
    hs_err err;
    const char *path = tp("good.glb");
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    hs_scene_free(s);
    size_t n;
    unsigned char *d = rfile(path, &n);
    CHECK(d && n > 40);
    hs_hier *h = NULL;
    hs_scene *ok = load_ok(path, NULL, &h);
    CHECK(ok && h->ntris == 1);
    hs_hier_free(h);
    hs_scene_free(ok);
    size_t cuts[] = {0, 3, 11, 16, 19, 24, n / 2, n - 8, n - 1};
    for (size_t k = 0; k < sizeof cuts / sizeof cuts[0]; k++) {
        const char *t = tp("cut.glb");
        CHECK(wfile(t, d, cuts[k]));
        hs_status want = HS_ERR_INPUT;
        const char *sub = cuts[k] == 0 ? "empty" : (cuts[k] < 4 ? "not a glTF" : "truncated");
        CHECK_MSG(expect_fail(t, want, sub), "cut at %zu of %zu", cuts[k], n);
    }
    /* Header length larger than the file, a bad version, bad chunk types. */
    unsigned char *c = hs_xmalloc(n);
    memcpy(c, d, n);
    uint32_t big = (uint32_t)n + 100;
    memcpy(c + 8, &big, 4);
    CHECK(wfile(tp("long.glb"), c, n) && expect_fail(tp("long.glb"), HS_ERR_INPUT, "truncated"));
    memcpy(c, d, n);
    c[4] = 1;
    CHECK(wfile(tp("v1.glb"), c, n) && expect_fail(tp("v1.glb"), HS_ERR_INPUT, "glTF 1.0"));
    memcpy(c, d, n);
    c[16] = 'X';
    CHECK(wfile(tp("chunk.glb"), c, n) && expect_fail(tp("chunk.glb"), HS_ERR_INPUT, "not JSON"));
    memcpy(c, d, n);
    uint32_t jlen;
    memcpy(&jlen, d + 12, 4);
    c[20 + jlen + 4] = 'X';
    CHECK(wfile(tp("bin.glb"), c, n) && expect_fail(tp("bin.glb"), HS_ERR_INPUT, "not BIN"));
    memcpy(c, d, n);
    uint32_t blen;
    memcpy(&blen, d + 20 + jlen, 4);
    blen += 4;
    memcpy(c + 20 + jlen, &blen, 4);
    CHECK(wfile(tp("binlen.glb"), c, n) &&
          expect_fail(tp("binlen.glb"), HS_ERR_INPUT, "BIN chunk"));
    /* JSON chunk with garbage. */
    memcpy(c, d, n);
    c[20] = '[';
    CHECK(wfile(tp("json.glb"), c, n) && expect_fail(tp("json.glb"), HS_ERR_INPUT, "JSON"));
    hs_free(c);
    hs_free(d);
}

static void gen_not_gltf(void) {
    CHECK(expect_fail(tp("does-not-exist.gltf"), HS_ERR_IO, "cannot open"));
    CHECK(expect_fail(tmpdir(), HS_ERR_IO, "directory"));
    CHECK(wfile(tp("empty.gltf"), "", 0) &&
          expect_fail(tp("empty.gltf"), HS_ERR_INPUT, "empty file"));
    CHECK(wfile(tp("text.gltf"), "hello", 5) &&
          expect_fail(tp("text.gltf"), HS_ERR_INPUT, "not a glTF"));
    const char *j = "{\"asset\":{\"version\":\"2.0\"},\"nodes\":[{]}";
    CHECK(wfile(tp("syntax.gltf"), j, strlen(j)) &&
          expect_fail(tp("syntax.gltf"), HS_ERR_INPUT, "JSON syntax error"));
    j = "{\"asset\":{\"version\":\"1.0\"},\"meshes\":{}}";
    CHECK(wfile(tp("v1.gltf"), j, strlen(j)) &&
          expect_fail(tp("v1.gltf"), HS_ERR_INPUT, "glTF 1.0"));
    j = "{\"meshes\":[]}";
    CHECK(wfile(tp("noasset.gltf"), j, strlen(j)) &&
          expect_fail(tp("noasset.gltf"), HS_ERR_INPUT, "asset"));
    j = "{\"asset\":{\"version\":\"3.0\"}}";
    CHECK(wfile(tp("v3.gltf"), j, strlen(j)) && expect_fail(tp("v3.gltf"), HS_ERR_INPUT, "3.0"));
    j = "{\"asset\":{\"version\":\"2.0\",\"minVersion\":\"2.1\"}}";
    CHECK(wfile(tp("minv.gltf"), j, strlen(j)) &&
          expect_fail(tp("minv.gltf"), HS_ERR_INPUT, "minVersion"));
    /* Deep nesting in extras would recurse inside tinygltf. */
    size_t depth = 100000;
    char *deep = hs_xmalloc(2 * depth + 64);
    strcpy(deep, "{\"asset\":{\"version\":\"2.0\"},\"extras\":");
    size_t at = strlen(deep);
    for (size_t k = 0; k < depth; k++) deep[at++] = '[';
    for (size_t k = 0; k < depth; k++) deep[at++] = ']';
    deep[at++] = '}';
    CHECK(wfile(tp("deep.gltf"), deep, at) &&
          expect_fail(tp("deep.gltf"), HS_ERR_INPUT, "nested deeper"));
    /* Long strings (cut before parsing) must still be valid JSON strings: a
     * raw control character, a bad escape. */
    strcpy(deep, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"");
    at = strlen(deep);
    for (size_t k = 0; k < 6000; k++) deep[at++] = k == 3000 ? '\t' : 'x';
    strcpy(deep + at, "\"}}");
    CHECK(wfile(tp("ctl.gltf"), deep, strlen(deep)) &&
          expect_fail(tp("ctl.gltf"), HS_ERR_INPUT, "JSON syntax error"));
    deep[at - 3000] = '\\';
    deep[at - 2999] = 'q';
    CHECK(wfile(tp("esc.gltf"), deep, strlen(deep)) &&
          expect_fail(tp("esc.gltf"), HS_ERR_INPUT, "JSON syntax error"));
    hs_free(deep);
}

static void gen_cycle(void) {
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset(
        "cycle", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[2]},{\"children\":[0]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "cycle: node 0 -> node 1 -> node 2 -> node 0"));
    p = make_asset("selfloop", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0},{\"children\":[1]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "cycle: node 1 -> node 1"));
    p = make_asset("badchild", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0,\"children\":[5]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "/nodes/0/children/0: refers to nodes[5]"));
    p = make_asset("badmesh", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]", "\"nodes\":[{\"mesh\":1}]",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "refers to meshes[1]"));
    p = make_asset("badroot", QUAD, b, 60, "\"scenes\":[{\"nodes\":[0]}]",
                   "\"scenes\":[{\"nodes\":[3]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "/scenes/0/nodes/0: refers to nodes[3]"));
    p = make_asset("badscene", QUAD, b, 60, "\"scene\":0", "\"scene\":2", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "/scene: refers to scenes[2]"));
}

static void gen_nonfinite(void) {
    unsigned char b[60];
    quad_bin(b);
    float bad[2] = {NAN, INFINITY};
    for (int k = 0; k < 2; k++) {
        memcpy(b + 4 * 7, &bad[k], 4); /* vertex 2, y */
        const char *p = make_asset(k ? "inf" : "nan", QUAD, b, 60, NULL);
        CHECK(p && expect_fail(p, HS_ERR_INPUT, "vertex 2 has a non-finite coordinate"));
    }
    quad_bin(b);
    const char *p = make_asset("nanmatrix", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                               "\"nodes\":[{\"mesh\":0,\"translation\":[1e999,0,0]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "number overflow parsing '1e999'"));
}

static void gen_accessor_past_buffer(void) {
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset("acc_count", QUAD, b, 60, "\"count\":4", "\"count\":5", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "accessor 0: 5 elements of 12 bytes"));
    p = make_asset("acc_offset", QUAD, b, 60, "\"componentType\":5123,\"count\":6",
                   "\"componentType\":5123,\"byteOffset\":2,\"count\":6", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "need 14 bytes but bufferView 1 has 12"));
    p = make_asset("bv_past", QUAD, b, 60, "\"byteOffset\":48,\"byteLength\":12",
                   "\"byteOffset\":52,\"byteLength\":12", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "runs past the end of buffer 0"));
    p = make_asset("bv_stride", QUAD, b, 60, "{\"buffer\":0,\"byteLength\":48}",
                   "{\"buffer\":0,\"byteLength\":48,\"byteStride\":8}", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "byteStride 8 is smaller"));
    p = make_asset("bv_stride2", QUAD, b, 60, "{\"buffer\":0,\"byteLength\":48}",
                   "{\"buffer\":0,\"byteLength\":48,\"byteStride\":14}", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "multiple of 4"));
    /* The buffer file is shorter than byteLength. */
    p = make_asset("short_bin", QUAD, b, 50, NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "has 50 bytes but byteLength is 60"));
    /* Sparse data past its bufferView. */
    p = make_asset(
        "sparse_past", QUAD, b, 60, "\"count\":4,\"type\":\"VEC3\"}",
        "\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":1,"
        "\"componentType\":5123,\"byteOffset\":10},\"values\":{\"bufferView\":0}}}",
        NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "sparse indices from offset 10 run past"));
    p = make_asset("zero_count", QUAD, b, 60, "\"count\":4", "\"count\":0", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "count 0"));
}

static void gen_wrong_types(void) {
    unsigned char b[60];
    quad_bin(b);
    /* 3 float indices fit the 12-byte view: the type check is reached. */
    const char *p = make_asset("idx_float", QUAD, b, 60, "\"componentType\":5123,\"count\":6",
                               "\"componentType\":5126,\"count\":3", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT,
                           "indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT"));
    p = make_asset("idx_short", QUAD, b, 60, "\"componentType\":5123", "\"componentType\":5122",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "has componentType SHORT"));
    p = make_asset("idx_vec2", QUAD, b, 60, "\"count\":6,\"type\":\"SCALAR\"",
                   "\"count\":3,\"type\":\"VEC2\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "not SCALAR"));
    p = make_asset("pos_u16", QUAD, b, 60, "\"componentType\":5126", "\"componentType\":5123",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "requires FLOAT"));
    p = make_asset("pos_vec2", QUAD, b, 60, "\"count\":4,\"type\":\"VEC3\"",
                   "\"count\":4,\"type\":\"VEC2\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "not VEC3"));
    p = make_asset("pos_int", QUAD, b, 60, "\"componentType\":5126", "\"componentType\":5124",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "componentType 5124 (INT) is not allowed"));
    p = make_asset("bad_type", QUAD, b, 60, "\"type\":\"VEC3\"", "\"type\":\"VEC5\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "unknown type"));
    p = make_asset("count_str", QUAD, b, 60, "\"count\":4", "\"count\":\"4\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "/accessors/0/count: expected an integer"));
    p = make_asset("mesh_float", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0.5}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "/nodes/0/mesh: expected an index"));
    p = make_asset("matrix_len", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0,\"matrix\":[1,0,0]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "expected 16 numbers"));
    p = make_asset("no_attr", QUAD, b, 60, "{\"attributes\":{\"POSITION\":0},\"indices\":1}",
                   "{\"indices\":1}", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "required property 'attributes' is missing"));
    p = make_asset("mode9", QUAD, b, 60, "\"indices\":1}", "\"indices\":1,\"mode\":9}", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "mode 9"));
    p = make_asset(
        "trs_and_matrix", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0,\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1],\"scale\":[2,2,2]}]",
        NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "both a matrix and"));
    p = make_asset("projective", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0,\"matrix\":[1,0,0,0.5,0,1,0,0,0,0,1,0,0,0,0,1]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "not affine"));
    p = make_asset("zero_quat", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                   "\"nodes\":[{\"mesh\":0,\"rotation\":[0,0,0,0]}]", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "zero quaternion"));
    b[48 + 2 * 4] = 4; /* index 4 of a 4-vertex mesh */
    p = make_asset("idx_oob", QUAD, b, 60, NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "index 4 is 4 but POSITION has 4 vertices"));
    quad_bin(b);
    p = make_asset("ext_req", QUAD, b, 60, "\"asset\"",
                   "\"extensionsRequired\":[\"EXT_made_up\"],\"asset\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "required extension EXT_made_up is not supported"));
    p = make_asset("draco_nofallback", QUAD, b, 60, "\"asset\"",
                   "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],\"asset\"",
                   "{\"bufferView\":0,\"componentType\":5126", "{\"componentType\":5126",
                   "\"indices\":1}",
                   "\"indices\":1,\"extensions\":{\"KHR_draco_mesh_compression\":{\"bufferView\":0,"
                   "\"attributes\":{\"POSITION\":0}}}}",
                   NULL);
    CHECK(p && expect_fail(
                   p, HS_ERR_INPUT,
                   "KHR_draco_mesh_compression (not supported) and has no uncompressed fallback"));
    p = make_asset("no_uri", QUAD, b, 60, "\"uri\":\"BIN\",", "", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "buffer 0 has no uri"));
    p = make_asset("bad_data_uri", QUAD, b, 60, "\"uri\":\"BIN\"",
                   "\"uri\":\"data:application/octet-stream,abc\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "base64"));
    p = make_asset("cam_type", QUAD, b, 60, "\"asset\"",
                   "\"cameras\":[{\"type\":\"fisheye\"}],\"asset\"", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "neither perspective nor orthographic"));
    p = make_asset("non_multiple", QUAD, b, 60, "\"componentType\":5123,\"count\":6",
                   "\"componentType\":5123,\"count\":5", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "multiple of 3 indices, got 5"));
}

static void gen_empty_scene(void) {
    const char *j = "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[]}]}";
    CHECK(wfile(tp("empty_scene.gltf"), j, strlen(j)) &&
          expect_fail(tp("empty_scene.gltf"), HS_ERR_INPUT, "no nodes"));
    j = "{\"asset\":{\"version\":\"2.0\"}}";
    CHECK(wfile(tp("nothing.gltf"), j, strlen(j)) &&
          expect_fail(tp("nothing.gltf"), HS_ERR_INPUT, "nothing to load"));
    j = "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"camera\":0}],"
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":1,\"znear\":0.1}}]}";
    CHECK(wfile(tp("only_camera.gltf"), j, strlen(j)) &&
          expect_fail(tp("only_camera.gltf"), HS_ERR_INPUT, "only camera nodes"));
    /* A scene of empty nodes is a scene graph without geometry: it loads. */
    j = "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"name\":\"x\"}]"
        "}";
    CHECK(wfile(tp("empty_node.gltf"), j, strlen(j)));
    hs_hier *h = NULL;
    hs_scene *s = load_ok(tp("empty_node.gltf"), NULL, &h);
    CHECK(s && h->ntris == 0);
    hs_hier_free(h);
    hs_scene_free(s);
}

/* ==== generated files: features ======================================= */

/* World-space triangle t of the hierarchy equals (a, b, c) within tol. */
static int tri_is(const hs_hier *h, uint32_t t, const float *abc, float tol) {
    for (int v = 0; v < 3; v++) {
        const hs_vec3 *p = &h->tris[t].v[v];
        if (fabsf(p->x - abc[3 * v]) > tol || fabsf(p->y - abc[3 * v + 1]) > tol ||
            fabsf(p->z - abc[3 * v + 2]) > tol) {
            fprintf(stderr, "triangle %u vertex %d is (%g %g %g), expected (%g %g %g)\n", t, v,
                    p->x, p->y, p->z, abc[3 * v], abc[3 * v + 1], abc[3 * v + 2]);
            return 0;
        }
    }
    return 1;
}

static void gen_non_indexed(void) {
    float p[18] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1};
    const char *path = make_asset(
        "nonindexed", QUAD, p, sizeof p, ",\"indices\":1", "", "\"byteLength\":60",
        "\"byteLength\":72",
        "{\"buffer\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12}",
        "{\"buffer\":0,\"byteLength\":72}",
        "\"count\":4,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}",
        "\"count\":6,\"type\":\"VEC3\"}", NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    CHECK_EQ_U(h->ntris, 2);
    CHECK(tri_is(h, 1, p + 9, 0));
    hs_hier_free(h);
    hs_scene_free(s);
    path = make_asset("nonindexed5", QUAD, p, sizeof p, ",\"indices\":1", "", "\"byteLength\":60",
                      "\"byteLength\":72", "{\"buffer\":0,\"byteLength\":48}",
                      "{\"buffer\":0,\"byteLength\":72}", "\"count\":4,\"type\":\"VEC3\"}",
                      "\"count\":5,\"type\":\"VEC3\"}", NULL);
    CHECK(path && expect_fail(path, HS_ERR_INPUT, "multiple of 3 vertices, got 5"));
}

static void gen_uint8_indices(void) {
    unsigned char b[60];
    quad_bin(b);
    unsigned char ix[8] = {2, 1, 0, 3, 2, 0, 0, 0}; /* 6 indices + 2 padding bytes */
    memcpy(b + 48, ix, 8);
    const char *path = make_asset("u8", QUAD, b, 56, "\"byteLength\":60", "\"byteLength\":56",
                                  "\"byteOffset\":48,\"byteLength\":12",
                                  "\"byteOffset\":48,\"byteLength\":6", "\"componentType\":5123",
                                  "\"componentType\":5121", NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    CHECK_EQ_U(h->ntris, 2);
    float t0[9] = {1, 1, 0, 1, 0, 0, 0, 0, 0}, t1[9] = {0, 1, 0, 1, 1, 0, 0, 0, 0};
    CHECK(tri_is(h, 0, t0, 0) && tri_is(h, 1, t1, 0));
    hs_hier_free(h);
    hs_scene_free(s);
    /* uint32 indices too. */
    uint32_t i32[6] = {0, 1, 2, 0, 2, 3};
    unsigned char b2[72];
    quad_bin(b2);
    memcpy(b2 + 48, i32, 24);
    path = make_asset("u32", QUAD, b2, 72, "\"byteLength\":60", "\"byteLength\":72",
                      "\"byteOffset\":48,\"byteLength\":12", "\"byteOffset\":48,\"byteLength\":24",
                      "\"componentType\":5123", "\"componentType\":5125", NULL);
    s = load_ok(path, NULL, &h);
    CHECK(s && h->ntris == 2);
    hs_hier_free(h);
    hs_scene_free(s);
    /* The primitive-restart value 255 with enough vertices is still refused. */
    unsigned char b3[256 * 12 + 8];
    memset(b3, 0, sizeof b3);
    unsigned char r[8] = {0, 1, 255, 0, 0, 0, 0, 0};
    memcpy(b3 + 256 * 12, r, 8);
    path = make_asset("restart", QUAD, b3, sizeof b3, "\"byteLength\":60", "\"byteLength\":3080",
                      "{\"buffer\":0,\"byteLength\":48}", "{\"buffer\":0,\"byteLength\":3072}",
                      "\"byteOffset\":48,\"byteLength\":12", "\"byteOffset\":3072,\"byteLength\":3",
                      "\"count\":4,\"type\":\"VEC3\"", "\"count\":256,\"type\":\"VEC3\"",
                      "\"componentType\":5123,\"count\":6", "\"componentType\":5121,\"count\":3",
                      NULL);
    CHECK(path && expect_fail(path, HS_ERR_INPUT, "primitive-restart"));
}

static void gen_trs_nodes(void) {
    unsigned char b[60];
    quad_bin(b);
    /* Parent: translation (10, 0, 0); child: rotation 90 deg about z, scale 2. */
    const char *path = make_asset("trs", QUAD, b, 60, "\"scenes\":[{\"nodes\":[0]}]",
                                  "\"scenes\":[{\"nodes\":[1]}]", "\"nodes\":[{\"mesh\":0}]",
                                  "\"nodes\":[{\"mesh\":0,\"rotation\":[0,0,0.7071067811865476,0."
                                  "7071067811865476],\"scale\":[2,2,2]},"
                                  "{\"translation\":[10,0,0],\"children\":[0]}]",
                                  NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    CHECK_EQ_U(h->ntris, 2);
    /* (1,0,0) -> rot -> (0,1,0) -> scale -> (0,2,0) -> +10x. */
    float t0[9] = {10, 0, 0, 10, 2, 0, 8, 2, 0};
    CHECK(tri_is(h, 0, t0, 1e-5f));
    hs_hier_free(h);
    hs_scene_free(s);
    /* The same as a column-major matrix on the child. */
    path = make_asset("matrix", QUAD, b, 60, "\"scenes\":[{\"nodes\":[0]}]",
                      "\"scenes\":[{\"nodes\":[1]}]", "\"nodes\":[{\"mesh\":0}]",
                      "\"nodes\":[{\"mesh\":0,\"matrix\":[0,2,0,0,-2,0,0,0,0,0,2,0,0,0,0,1]},"
                      "{\"matrix\":[1,0,0,0,0,1,0,0,0,0,1,0,10,0,0,1],\"children\":[0]}]",
                      NULL);
    s = load_ok(path, NULL, &h);
    CHECK(s && tri_is(h, 0, t0, 0));
    hs_hier_free(h);
    hs_scene_free(s);
}

static void gen_interleaved(void) {
    /* Positions interleaved with normals (stride 24), POSITION at byteOffset
     * 12 of a view that starts 12 bytes into the buffer. */
    unsigned char b[12 + 4 * 24 + 12];
    memset(b, 0x7f, sizeof b);
    float q[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    for (int v = 0; v < 4; v++) {
        float nrm[3] = {0, 0, 1};
        memcpy(b + 12 + 24 * v, nrm, 12);
        memcpy(b + 12 + 24 * v + 12, q + 3 * v, 12);
    }
    uint16_t ix[6] = {0, 1, 2, 0, 2, 3};
    memcpy(b + 12 + 96, ix, 12);
    const char *path = make_asset(
        "interleaved", QUAD, b, sizeof b, "\"byteLength\":60", "\"byteLength\":120",
        "{\"buffer\":0,\"byteLength\":48}",
        "{\"buffer\":0,\"byteOffset\":12,\"byteLength\":96,\"byteStride\":24}",
        "\"byteOffset\":48,\"byteLength\":12", "\"byteOffset\":108,\"byteLength\":12",
        "{\"bufferView\":0,\"componentType\":5126,\"count\":4",
        "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":4", NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    CHECK_EQ_U(h->ntris, 2);
    float t1[9] = {0, 0, 0, 1, 1, 0, 0, 1, 0};
    CHECK(tri_is(h, 1, t1, 0));
    hs_hier_free(h);
    hs_scene_free(s);
}

static void gen_sparse(void) {
    /* Base positions from the view, vertex 2 replaced by (5, 6, 7); then the
     * same without a base bufferView (zeros + substitutions). */
    unsigned char b[60 + 4 + 12];
    quad_bin(b);
    uint16_t si[2] = {2, 0};
    float sv[3] = {5, 6, 7};
    memcpy(b + 60, si, 4);
    memcpy(b + 64, sv, 12);
    const char *sparse = "\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":1,"
                         "\"indices\":{\"bufferView\":2,\"componentType\":5123},"
                         "\"values\":{\"bufferView\":3}}}";
    const char *path = make_asset(
        "sparse", QUAD, b, sizeof b, "\"byteLength\":60", "\"byteLength\":76",
        "\"byteLength\":12}]",
        "\"byteLength\":12},{\"buffer\":0,\"byteOffset\":60,"
        "\"byteLength\":2},{\"buffer\":0,\"byteOffset\":64,\"byteLength\":12}]",
        "\"count\":4,\"type\":\"VEC3\"}", sparse, NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    float t0[9] = {0, 0, 0, 1, 0, 0, 5, 6, 7};
    CHECK(tri_is(h, 0, t0, 0));
    hs_hier_free(h);
    hs_scene_free(s);
    path = make_asset(
        "sparse0", QUAD, b, sizeof b, "\"byteLength\":60", "\"byteLength\":76",
        "\"byteLength\":12}]",
        "\"byteLength\":12},{\"buffer\":0,\"byteOffset\":60,"
        "\"byteLength\":2},{\"buffer\":0,\"byteOffset\":64,\"byteLength\":12}]",
        "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}",
        "{\"componentType\":5126,\"count\":4,\"type\":\"VEC3\",\"sparse\":{\"count\":1,"
        "\"indices\":{\"bufferView\":2,\"componentType\":5123},\"values\":{\"bufferView\":3}}}",
        NULL);
    CHECK(path);
    s = load_ok(path, NULL, &h);
    CHECK(s);
    float z0[9] = {0, 0, 0, 0, 0, 0, 5, 6, 7};
    CHECK(tri_is(h, 0, z0, 0));
    hs_hier_free(h);
    hs_scene_free(s);
    /* Sparse indices must increase and stay below count. */
    si[0] = 9;
    memcpy(b + 60, si, 4);
    path = make_asset("sparse_oob", QUAD, b, sizeof b, "\"byteLength\":60", "\"byteLength\":76",
                      "\"byteLength\":12}]",
                      "\"byteLength\":12},{\"buffer\":0,\"byteOffset\":60,"
                      "\"byteLength\":2},{\"buffer\":0,\"byteOffset\":64,\"byteLength\":12}]",
                      "\"count\":4,\"type\":\"VEC3\"}", sparse, NULL);
    CHECK(path && expect_fail(path, HS_ERR_INPUT, "sparse index 0 is 9"));
}

static void gen_quantized(void) {
    /* KHR_mesh_quantization: normalized SHORT positions, 8 bytes per vertex
     * (stride 8), scaled back by the node. */
    unsigned char b[32 + 12];
    int16_t q[16] = {0, 0, 0, 0, 32767, 0, 0, 0, 32767, 32767, 0, 0, -32767, 32767, 0, 0};
    memcpy(b, q, 32);
    uint16_t ix[6] = {0, 1, 2, 0, 2, 3};
    memcpy(b + 32, ix, 12);
    const char *path = make_asset(
        "quant", QUAD, b, sizeof b, "\"asset\"",
        "\"extensionsUsed\":[\"KHR_mesh_quantization\"],"
        "\"extensionsRequired\":[\"KHR_mesh_quantization\"],\"asset\"",
        "\"byteLength\":60", "\"byteLength\":44", "{\"buffer\":0,\"byteLength\":48}",
        "{\"buffer\":0,\"byteLength\":32,\"byteStride\":8}", "\"byteOffset\":48,\"byteLength\":12",
        "\"byteOffset\":32,\"byteLength\":12", "\"componentType\":5126,\"count\":4",
        "\"componentType\":5122,\"normalized\":true,\"count\":4", "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0,\"scale\":[4,4,4]}]", NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    float t1[9] = {0, 0, 0, 4, 4, 0, -4, 4, 0};
    CHECK(tri_is(h, 1, t1, 1e-6f));
    hs_hier_free(h);
    hs_scene_free(s);
    /* Without the extension, integer positions are refused. */
    path = make_asset("quant_noext", QUAD, b, sizeof b, "\"byteLength\":60", "\"byteLength\":44",
                      "{\"buffer\":0,\"byteLength\":48}",
                      "{\"buffer\":0,\"byteLength\":32,\"byteStride\":8}",
                      "\"byteOffset\":48,\"byteLength\":12", "\"byteOffset\":32,\"byteLength\":12",
                      "\"componentType\":5126,\"count\":4",
                      "\"componentType\":5122,\"normalized\":true,\"count\":4", NULL);
    CHECK(path && expect_fail(path, HS_ERR_INPUT, "KHR_mesh_quantization"));
}

static void b64(const unsigned char *d, size_t n, char *out) {
    static const char T[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0) |
                     (i + 2 < n ? d[i + 2] : 0);
        out[o++] = T[v >> 18 & 63];
        out[o++] = T[v >> 12 & 63];
        out[o++] = i + 1 < n ? T[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? T[v & 63] : '=';
    }
    out[o] = 0;
}

static void gen_data_uri(void) {
    unsigned char b[60];
    quad_bin(b);
    char enc[128], uri[200];
    b64(b, 60, enc);
    snprintf(uri, sizeof uri, "\"uri\":\"data:application/octet-stream;base64,%s\"", enc);
    const char *path = make_asset("datauri", QUAD, NULL, 0, "\"uri\":\"BIN\"", uri, NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s && h->ntris == 2);
    hs_hier_free(h);
    hs_scene_free(s);
    /* Decoded length differs from byteLength. */
    path = make_asset("datauri_len", QUAD, NULL, 0, "\"uri\":\"BIN\"", uri, "\"byteLength\":60",
                      "\"byteLength\":64", NULL);
    CHECK(path &&
          expect_fail(path, HS_ERR_INPUT, "data URI decodes to 60 bytes but byteLength is 64"));
}

/* Data URIs above 4096 characters are decoded by the loader itself (not by
 * tinygltf): the same checks must hold on that path, and long strings
 * elsewhere (a name) must reach the scene intact. */
static uint32_t add_random_mesh(hs_scene *s, const char *name, uint32_t nv, uint32_t nt,
                                uint64_t seed);
static hs_scene *roundtrip_scene(int shear);
static int same_tris(const hs_hier *a, const hs_hier *b);

static void gen_data_uri_large(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_random_mesh(s, "blob", 1000, 2000, 3);
    char longname[5001];
    for (int k = 0; k < 5000; k++) longname[k] = (char)('a' + k % 26);
    longname[5000] = 0;
    hs_scene_add_root(s, hs_scene_add_node(s, longname, NULL, m));
    hs_err err;
    hs_hier *h0 = NULL, *h1 = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h0, &err), &err);
    const char *path = tp("big.gltf");
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    CHECK_OK(hs_gltf_save(s, tp("big.glb"), &err), &err);
    hs_scene_free(s);
    const char *paths[2] = {path, tp("big.glb")};
    for (int k = 0; k < 2; k++) {
        hs_scene *r = load_ok(paths[k], NULL, &h1);
        CHECK(r);
        CHECK(same_tris(h0, h1));
        CHECK(r->nodes[0].name && strcmp(r->nodes[0].name, longname) == 0);
        hs_hier_free(h1);
        hs_scene_free(r);
    }
    size_t n;
    char *text = (char *)rfile(path, &n);
    CHECK(text);
    text[n] = 0;
    char *uri = strstr(text, "base64,");
    CHECK(uri && strlen(uri) > 20000);
    /* Escaped slashes ("\/", legal JSON) decode to the same buffer. */
    size_t cap = 2 * n + 1, o = 0;
    char *esc = hs_xmalloc(cap);
    for (size_t i = 0; i < n; i++) {
        if (text[i] == '/' && text + i > uri) esc[o++] = '\\';
        esc[o++] = text[i];
    }
    CHECK(wfile(tp("big-esc.gltf"), esc, o));
    hs_free(esc);
    hs_scene *r = load_ok(tp("big-esc.gltf"), NULL, &h1);
    CHECK(r && same_tris(h0, h1));
    hs_hier_free(h1);
    hs_scene_free(r);
    /* A character outside the base64 alphabet. */
    char keep = uri[5000];
    uri[5000] = '*';
    CHECK(wfile(tp("big-bad.gltf"), text, n) &&
          expect_fail(tp("big-bad.gltf"), HS_ERR_INPUT, "not valid base64"));
    uri[5000] = keep;
    /* byteLength that the data does not decode to. */
    char *bl = strstr(text, "\"buffers\":[{\"byteLength\":");
    CHECK(bl);
    bl += strlen("\"buffers\":[{\"byteLength\":");
    CHECK(bl[0] >= '1' && bl[0] <= '8');
    bl[0]++;
    CHECK(wfile(tp("big-len.gltf"), text, n) &&
          expect_fail(tp("big-len.gltf"), HS_ERR_INPUT, "data URI decodes to"));
    hs_free(text);
    hs_hier_free(h0);
}

static void gen_missing_image(void) {
    unsigned char b[60];
    quad_bin(b);
    const char *path = make_asset(
        "noimage", QUAD, b, 60, "\"asset\"",
        "\"images\":[{\"uri\":\"no-such-texture.png\"}],\"textures\":[{\"source\":0}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],\"asset\"",
        "\"indices\":1}", "\"indices\":1,\"material\":0}", NULL);
    CHECK(path);
    hs_gltf_report rep;
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, &rep, &h);
    CHECK(s && h->ntris == 2);
    CHECK(rep.warnings >= 1);
    CHECK_MSG(strstr(rep.first_warning, "no-such-texture.png"), "first warning: %s",
              rep.first_warning);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void gen_instancing(void) {
    /* Mesh 0 on nodes 0 and 1; node 2 (holding node 0) is a child of both
     * node 3 and node 4: a DAG, loaded as instancing. */
    unsigned char b[60];
    quad_bin(b);
    const char *path = make_asset(
        "dag", QUAD, b, 60, "\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[3,4,1]}]",
        "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0},{\"mesh\":0,\"translation\":[0,0,5]},{\"children\":[0]},"
        "{\"children\":[2],\"translation\":[10,0,0]},{\"children\":[2],\"translation\":[20,0,0]}]",
        NULL);
    CHECK(path);
    hs_hier *h = NULL;
    hs_scene *s = load_ok(path, NULL, &h);
    CHECK(s);
    CHECK_EQ_U(s->nmeshes, 1);
    CHECK_EQ_U(h->ntris, 6);
    CHECK_EQ_U(world_tris(s), 6);
    /* Instance x offsets 10 and 20, and z 5. */
    int seen10 = 0, seen20 = 0, seen5 = 0;
    for (uint32_t t = 0; t < h->ntris; t++) {
        if (h->tris[t].v[0].x == 10) seen10++;
        if (h->tris[t].v[0].x == 20) seen20++;
        if (h->tris[t].v[0].z == 5) seen5++;
    }
    CHECK(seen10 == 2 && seen20 == 2 && seen5 == 2);
    hs_hier_free(h);
    hs_scene_free(s);
    /* No scene at all: the parentless nodes are the roots. */
    path = make_asset("noscene", QUAD, b, 60, "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],", "",
                      NULL);
    hs_gltf_report rep;
    s = load_ok(path, &rep, &h);
    CHECK(s && h->ntris == 2 && rep.warnings == 1);
    hs_hier_free(h);
    hs_scene_free(s);
}

static void gen_camera(void) {
    unsigned char b[60];
    quad_bin(b);
    /* Camera node: translation (1, 2, 3), rotation 90 deg about +y, under a
     * parent translated by (0, 0, 1). -z maps to -x. */
    const char *path = make_asset(
        "camera", QUAD, b, 60, "\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[0,2,3]}]",
        "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0},{\"camera\":0,\"name\":\"cam node\",\"translation\":[1,2,3],"
        "\"rotation\":[0,0.7071067811865476,0,0.7071067811865476]},"
        "{\"translation\":[0,0,1],\"children\":[1]},{\"camera\":1}]",
        "\"asset\"",
        "\"cameras\":[{\"type\":\"perspective\",\"name\":\"main\",\"perspective\":{\"yfov\":0.5,"
        "\"aspectRatio\":1.5,\"znear\":0.1}},{\"type\":\"orthographic\",\"orthographic\":{\"xmag\":"
        "1,"
        "\"ymag\":1,\"zfar\":10,\"znear\":0.1}}],\"asset\"",
        NULL);
    CHECK(path);
    hs_gltf_report rep;
    hs_scene *s = load_ok(path, &rep, NULL);
    CHECK(s);
    CHECK_EQ_U(s->nviews, 1);
    CHECK_EQ_U(rep.skipped_cameras, 1);
    /* Node 2 (with the camera below it) stays a root; the bare camera 3 not. */
    CHECK_EQ_U(s->nroots, 2);
    const hs_view *v = hs_scene_find_view(s, "main");
    CHECK(v);
    double want_eye[3] = {1, 2, 4}, want_t[3] = {0, 2, 4};
    for (int k = 0; k < 3; k++) {
        CHECK(fabs(v->eye[k] - want_eye[k]) < 1e-12);
        CHECK(fabs(v->target[k] - want_t[k]) < 1e-12);
        CHECK(fabs(v->up[k] - (k == 1)) < 1e-12);
    }
    CHECK(fabs(v->fov_y - 0.5 * 180 / 3.14159265358979323846) < 1e-12);
    CHECK(v->aspect == 1.5);
    hs_scene_free(s);
    path = make_asset("badfov", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
                      "\"nodes\":[{\"mesh\":0,\"camera\":0}]", "\"asset\"",
                      "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":4,"
                      "\"znear\":0.1}}],\"asset\"",
                      NULL);
    CHECK(path && expect_fail(path, HS_ERR_INPUT, "yfov"));
}

/* ==== mutations ======================================================= */

/* Loads a mutated file: it must load (and give a valid hierarchy) or fail
 * with HS_ERR_INPUT/IO/LIMIT and a message; never crash, never INTERNAL. */
static int mutant_ok(const char *path, int *loaded) {
    hs_scene *s = NULL;
    hs_err err;
    err.msg[0] = 0;
    hs_status st = hs_gltf_load(path, &s, NULL, &err);
    if (st == HS_OK) {
        hs_hier *h = NULL;
        hs_status hs = hs_scene_validate(s, &err);
        if (hs == HS_OK) hs = hs_hier_from_scene(s, NULL, &h, &err);
        if (hs == HS_OK) hs = hs_hier_validate(h, &err);
        hs_hier_free(h);
        hs_scene_free(s);
        (*loaded)++;
        /* world coordinates may overflow float: an input error, fine */
        if (hs != HS_OK && hs != HS_ERR_INPUT) {
            fprintf(stderr, "%s: loaded, then %s: %s\n", path, hs_status_str(hs), err.msg);
            return 0;
        }
        return 1;
    }
    if (s || !err.msg[0] || (st != HS_ERR_INPUT && st != HS_ERR_IO && st != HS_ERR_LIMIT)) {
        fprintf(stderr, "%s: %s \"%s\"\n", path, hs_status_str(st), err.msg);
        return 0;
    }
    return 1;
}

/* Deterministic mutations of valid files (JSON numbers, bytes, lengths). */
static void gen_mutations(void) {
    /* Sources: the quad asset, a saved .glb and .gltf of the round-trip
     * scene with cameras. */
    unsigned char b[60];
    quad_bin(b);
    const char *quad = make_asset(
        "mq", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
        "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"mesh\":0,\"translation\":[1,2,3]}]", NULL);
    CHECK(quad);
    hs_scene *rs = roundtrip_scene(0);
    hs_err err;
    CHECK_OK(hs_gltf_save(rs, tp("m.glb"), &err), &err);
    CHECK_OK(hs_gltf_save(rs, tp("m.gltf"), &err), &err);
    hs_scene_free(rs);
    const char *src[4] = {quad, tp("m.glb"), tp("m.gltf"),
                          HS_ASSIMP_GLTF2 "/2CylinderEngine-glTF-Binary/2CylinderEngine.glb"};
    struct stat cst;
    int nsrc = stat(src[3], &cst) == 0 ? 4 : 3; /* the corpus file when installed */
    hs_rng r;
    hs_rng_seed(&r, 2024);
    int total = 0, loaded = 0, bad = 0;
    for (int k = 0; k < nsrc; k++) {
        size_t n;
        unsigned char *d = rfile(src[k], &n);
        CHECK(d);
        unsigned char *m = hs_xmalloc(n + 64);
        const char *env = getenv("HS_GLTF_MUTATIONS"); /* more for a longer fuzz run */
        int iters = env && atoi(env) > 0 ? atoi(env) : 600;
        if (k == 3) iters = iters / 6; /* 1.8 MB and 121k triangles per load */
        for (int it = 0; it < iters; it++) {
            memcpy(m, d, n);
            size_t len = n;
            int kind = (int)hs_rng_below(&r, 5);
            for (int rep = 0; rep < 1 + (int)hs_rng_below(&r, 3); rep++) {
                size_t at = hs_rng_below(&r, (uint32_t)len);
                if (kind <= 1) { /* a digit of a JSON number */
                    size_t j = at;
                    while (j < len && !(m[j] >= '0' && m[j] <= '9')) j++;
                    if (j < len) m[j] = kind ? (unsigned char)('0' + hs_rng_below(&r, 10)) : '9';
                } else if (kind == 2) { /* any byte */
                    m[at] = (unsigned char)hs_rng_below(&r, 256);
                } else if (kind == 3) { /* truncate */
                    len = at;
                } else { /* a sign or an exponent before a number */
                    size_t j = at;
                    while (j < len && !(m[j] >= '0' && m[j] <= '9')) j++;
                    if (j < len && len + 4 < n + 64) {
                        memmove(m + j + 1, m + j, len - j);
                        m[j] = hs_rng_below(&r, 2) ? '-' : '1';
                        len++;
                    }
                }
            }
            char name[32];
            const char *ext = k == 1 || k == 3 ? "glb" : "gltf";
            snprintf(name, sizeof name, "mut%d.%s", k, ext);
            CHECK(wfile(tp(name), m, len));
            total++;
            if (!mutant_ok(tp(name), &loaded)) {
                bad++;
                char keep[48];
                snprintf(keep, sizeof keep, "bad-mut%d-%d.%s", k, it, ext);
                wfile(tp(keep), m, len);
            }
        }
        hs_free(m);
        hs_free(d);
    }
    printf("mutations: %d files, %d loaded, %d broke the contract\n", total, loaded, bad);
    CHECK_EQ_U(bad, 0);
    CHECK(loaded > 0 && loaded < total);
}

/* ==== export ========================================================== */

static uint32_t add_mesh(hs_scene *s, const char *name, uint32_t nv, const float *pos, uint32_t nt,
                         const uint32_t *idx) {
    float *p = hs_xmalloc(12 * (size_t)nv);
    uint32_t *ix = hs_xmalloc(12 * (size_t)nt);
    memcpy(p, pos, 12 * (size_t)nv);
    memcpy(ix, idx, 12 * (size_t)nt);
    return hs_scene_add_mesh(s, name, nv, p, nt, ix);
}

/* A deterministic random mesh of nt triangles over nv vertices. */
static uint32_t add_random_mesh(hs_scene *s, const char *name, uint32_t nv, uint32_t nt,
                                uint64_t seed) {
    hs_rng r;
    hs_rng_seed(&r, seed);
    float *p = hs_xmalloc(12 * (size_t)nv);
    uint32_t *ix = hs_xmalloc(12 * (size_t)nt);
    for (uint32_t k = 0; k < 3 * nv; k++) p[k] = (float)hs_rng_range(&r, -1, 1);
    for (uint32_t k = 0; k < 3 * nt; k++) ix[k] = hs_rng_below(&r, nv);
    return hs_scene_add_mesh(s, name, nv, p, nt, ix);
}

/* The round-trip scene: an instanced mesh, TRS and matrix nodes (one with a
 * large scale, one mirrored), a subtree shared by two parents, two views. */
static hs_scene *roundtrip_scene(int shear) {
    hs_scene *s = hs_scene_new();
    float quad[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    uint32_t qi[6] = {0, 1, 2, 0, 2, 3};
    uint32_t mq = add_mesh(s, "quad", 4, quad, 2, qi);
    uint32_t mr = add_random_mesh(s, "blob", 50, 80, 7);
    double m[16], t[3], q[4], sc[3];
    uint32_t root = hs_scene_add_node(s, "root", NULL, HS_NONE);
    hs_scene_add_root(s, root);
    /* TRS: translate, rotate about a tilted axis, non-uniform scale. */
    t[0] = 3, t[1] = -1, t[2] = 2;
    double ax[3] = {1, 2, 3}, an = 0.7, al = sqrt(14.0);
    q[0] = sin(an / 2) * ax[0] / al, q[1] = sin(an / 2) * ax[1] / al,
    q[2] = sin(an / 2) * ax[2] / al, q[3] = cos(an / 2);
    sc[0] = 1.5, sc[1] = 0.5, sc[2] = 2;
    hs_mat_from_trs(t, q, sc, m);
    uint32_t a = hs_scene_add_node(s, "trs", m, mq);
    /* A matrix written by hand: rotation about z by 30 deg, translation. */
    double c30 = cos(0.5235987755982988), s30 = sin(0.5235987755982988);
    double mm[16] = {c30, s30, 0, 0, -s30, c30, 0, 0, 0, 0, 1, 0, -4, 5, 0.25, 1};
    uint32_t bnode = hs_scene_add_node(s, "matrix", mm, mr);
    /* Large scale (the validator's float32 matrix test fails: TRS path). */
    t[0] = 1000, t[1] = 0, t[2] = -50;
    sc[0] = sc[1] = sc[2] = 2500;
    hs_mat_from_trs(t, q, sc, m);
    uint32_t big = hs_scene_add_node(s, "big", m, mq);
    /* Mirrored (negative determinant). */
    double mir[16] = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 7, 7, 7, 1};
    uint32_t mirror = hs_scene_add_node(s, "mirror", mir, mr);
    /* Shared subtree: S (mesh quad, translated) with child S2 (mesh blob). */
    t[0] = 0, t[1] = 0, t[2] = 10;
    double qi4[4] = {0, 0, 0, 1}, one[3] = {1, 1, 1};
    hs_mat_from_trs(t, qi4, one, m);
    uint32_t S = hs_scene_add_node(s, "shared", m, mq);
    uint32_t S2 = hs_scene_add_node(s, "shared-child", NULL, mr);
    hs_scene_add_child(s, S, S2);
    hs_scene_add_child(s, root, a);
    hs_scene_add_child(s, root, bnode);
    hs_scene_add_child(s, root, big);
    hs_scene_add_child(s, root, mirror);
    hs_scene_add_child(s, a, S);
    hs_scene_add_child(s, bnode, S);
    /* An empty, unnamed leaf (must still be written as a valid node). */
    hs_scene_add_child(s, root, hs_scene_add_node(s, NULL, NULL, HS_NONE));
    if (shear) {
        double sh[16] = {1, 0, 0, 0, 0.8, 1, 0.3, 0, 0.2, 0, 1.3, 0, 1, 2, 3, 1};
        uint32_t shn = hs_scene_add_node(s, "sheared", sh, mr);
        hs_scene_add_child(s, root, shn);
        hs_scene_add_child(s, shn, S);
        double flat[16] = {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; /* zero y scale */
        hs_scene_add_child(s, root, hs_scene_add_node(s, "flat", flat, mq));
    }
    hs_view v;
    memset(&v, 0, sizeof v);
    v.name = (char *)"front";
    v.eye[0] = 0, v.eye[1] = 1, v.eye[2] = 30;
    v.target[0] = 0, v.target[1] = 0, v.target[2] = 0;
    v.up[0] = 0, v.up[1] = 1, v.up[2] = 0.2; /* not orthogonal to the view */
    v.fov_y = 45;
    v.aspect = 16.0 / 9;
    hs_scene_add_view(s, &v);
    v.name = (char *)"top";
    v.eye[0] = 5, v.eye[1] = 100, v.eye[2] = -3;
    v.target[0] = 5, v.target[1] = 0, v.target[2] = -3; /* straight down */
    v.up[0] = 0, v.up[1] = 0, v.up[2] = -1;
    v.fov_y = 60;
    v.aspect = 0;
    hs_scene_add_view(s, &v);
    return s;
}

static int same_views(const hs_scene *a, const hs_scene *b) {
    if (a->nviews != b->nviews) {
        fprintf(stderr, "views: %u vs %u\n", a->nviews, b->nviews);
        return 0;
    }
    for (uint32_t i = 0; i < a->nviews; i++) {
        const hs_view *x = &a->views[i], *y = hs_scene_find_view(b, x->name);
        if (!y) {
            fprintf(stderr, "view %s lost\n", x->name);
            return 0;
        }
        double dx[3], dy[3], lx = 0, ly = 0;
        for (int k = 0; k < 3; k++) {
            dx[k] = x->target[k] - x->eye[k];
            dy[k] = y->target[k] - y->eye[k];
            lx += dx[k] * dx[k];
            ly += dy[k] * dy[k];
        }
        lx = sqrt(lx), ly = sqrt(ly);
        /* up, orthogonalized against the view direction. */
        double ux[3], uy[3], d = 0, nu = 0, nv = 0;
        for (int k = 0; k < 3; k++) d += x->up[k] * dx[k] / lx;
        for (int k = 0; k < 3; k++) {
            ux[k] = x->up[k] - d * dx[k] / lx;
            nu += ux[k] * ux[k];
        }
        d = 0;
        for (int k = 0; k < 3; k++) d += y->up[k] * dy[k] / ly;
        for (int k = 0; k < 3; k++) {
            uy[k] = y->up[k] - d * dy[k] / ly;
            nv += uy[k] * uy[k];
        }
        nu = sqrt(nu), nv = sqrt(nv);
        for (int k = 0; k < 3; k++)
            if (fabs(x->eye[k] - y->eye[k]) > 1e-12 * (1 + fabs(x->eye[k])) ||
                fabs(dx[k] / lx - dy[k] / ly) > 1e-12 || fabs(ux[k] / nu - uy[k] / nv) > 1e-12) {
                fprintf(stderr, "view %s differs (axis %d)\n", x->name, k);
                return 0;
            }
        if (fabs(x->fov_y - y->fov_y) > 1e-12 || x->aspect != y->aspect) {
            fprintf(stderr, "view %s: fov %g/%g aspect %g/%g\n", x->name, x->fov_y, y->fov_y,
                    x->aspect, y->aspect);
            return 0;
        }
    }
    return 1;
}

/* Same triangles (depth-first order) to float precision. */
static int same_tris(const hs_hier *a, const hs_hier *b) {
    if (a->ntris != b->ntris) {
        fprintf(stderr, "triangles: %u vs %u\n", a->ntris, b->ntris);
        return 0;
    }
    float ext = 0;
    ext = hs_maxf(ext, hs_maxf(fabsf(a->bounds.lo.x), fabsf(a->bounds.hi.x)));
    ext = hs_maxf(ext, hs_maxf(fabsf(a->bounds.lo.y), fabsf(a->bounds.hi.y)));
    ext = hs_maxf(ext, hs_maxf(fabsf(a->bounds.lo.z), fabsf(a->bounds.hi.z)));
    float tol = 4 * FLT_EPSILON * (ext > 1 ? ext : 1);
    for (uint32_t t = 0; t < a->ntris; t++)
        for (int v = 0; v < 3; v++) {
            const hs_vec3 *p = &a->tris[t].v[v], *q = &b->tris[t].v[v];
            if (fabsf(p->x - q->x) > tol || fabsf(p->y - q->y) > tol || fabsf(p->z - q->z) > tol) {
                fprintf(stderr,
                        "triangle %u vertex %d: (%.9g %.9g %.9g) vs (%.9g %.9g %.9g), tol %g\n", t,
                        v, p->x, p->y, p->z, q->x, q->y, q->z, tol);
                return 0;
            }
        }
    return 1;
}

static int same_hier(const hs_hier *a, const hs_hier *b) {
    if (a->nnodes != b->nnodes || a->fanout_max != b->fanout_max || a->depth_max != b->depth_max) {
        fprintf(stderr, "hierarchy: %u/%u nodes, fanout %u/%u, depth %u/%u\n", a->nnodes, b->nnodes,
                a->fanout_max, b->fanout_max, a->depth_max, b->depth_max);
        return 0;
    }
    for (uint32_t i = 0; i < a->nnodes; i++) {
        const hs_hnode *x = &a->nodes[i], *y = &b->nodes[i];
        if (x->nchildren != y->nchildren || x->ndirect != y->ndirect || x->nprims != y->nprims ||
            x->kind != y->kind || x->prim_first != y->prim_first || x->depth != y->depth) {
            fprintf(stderr, "hierarchy node %u differs\n", i);
            return 0;
        }
    }
    return same_tris(a, b);
}

static void roundtrip(const char *name, int shear) {
    hs_scene *s = roundtrip_scene(shear);
    hs_err err;
    CHECK_OK(hs_scene_validate(s, &err), &err);
    hs_hier *h0 = NULL, *h1 = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h0, &err), &err);
    const char *path = tp(name);
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    {
        size_t n;
        unsigned char *d = rfile(path, &n);
        CHECK(d);
        int glb = n >= 4 && memcmp(d, "glTF", 4) == 0;
        CHECK(glb == (strstr(name, ".glb") != NULL));
        CHECK(has_bytes(d, n, "\"generator\":\"hiersah ") &&
              has_bytes(d, n, "\"version\":\"2.0\""));
        CHECK(glb || has_bytes(d, n, "\"uri\":\"data:application/octet-stream;base64,"));
        hs_free(d);
    }
    hs_gltf_report rep;
    hs_scene *r = load_ok(path, &rep, &h1);
    CHECK(r);
    CHECK_EQ_U(rep.warnings, 0);
    if (shear) {
        /* The sheared node becomes two glTF nodes (TRS, then a rotation):
         * same geometry, one more hierarchy node per sheared path. */
        CHECK(same_tris(h0, h1));
        CHECK_EQ_U(h1->nnodes, h0->nnodes + 1);
    } else {
        CHECK(same_hier(h0, h1));
    }
    CHECK(same_views(s, r));
    CHECK_EQ_U(r->nmeshes, s->nmeshes);
    /* Names survive; the shared subtree is written once per parent. */
    uint32_t shared = 0;
    for (uint32_t i = 0; i < r->nnodes; i++)
        if (r->nodes[i].name && strcmp(r->nodes[i].name, "shared") == 0) shared++;
    CHECK_EQ_U(shared, shear ? 3 : 2);
    /* Saving the reloaded scene again gives the same hierarchy. */
    hs_hier *h2 = NULL;
    char again[64];
    snprintf(again, sizeof again, "again-%s", name);
    CHECK_OK(hs_gltf_save(r, tp(again), &err), &err);
    hs_scene *r2 = load_ok(tp(again), NULL, &h2);
    CHECK(r2 && same_hier(h1, h2) && same_views(r, r2));
    hs_hier_free(h2);
    hs_scene_free(r2);
    hs_hier_free(h0);
    hs_hier_free(h1);
    hs_scene_free(r);
    hs_scene_free(s);
}

static void roundtrip_glb(void) { roundtrip("rt.glb", 0); }
static void roundtrip_gltf(void) { roundtrip("rt.gltf", 0); }
static void roundtrip_shear(void) { roundtrip("rt-shear.glb", 1); }

/* Real files: load, save, reload; the hierarchy and views survive (their
 * matrices, printed with 6-7 digits, must not turn into extra nodes). */
static const char *k_rt_corpus[] = {
    "2CylinderEngine-glTF-Binary/2CylinderEngine.glb", "cameras/Cameras.gltf",
    "ClearCoat-glTF/ClearCoatTest.gltf", "textureTransform/TextureTransformTest.gltf",
    "glTF-Asset-Generator/Mesh_PrimitiveMode/Mesh_PrimitiveMode_15.gltf"};

static void roundtrip_corpus(void) {
    CHECK(corpus_present());
    for (size_t k = 0; k < sizeof k_rt_corpus / sizeof k_rt_corpus[0]; k++) {
        char src[1024], dst[64];
        snprintf(src, sizeof src, "%s/%s", HS_ASSIMP_GLTF2, k_rt_corpus[k]);
        snprintf(dst, sizeof dst, "corpus-%zu.%s", k, k % 2 ? "gltf" : "glb");
        hs_hier *h0 = NULL, *h1 = NULL;
        hs_scene *s = load_ok(src, NULL, &h0);
        CHECK(s);
        hs_err err;
        CHECK_OK(hs_gltf_save(s, tp(dst), &err), &err);
        hs_scene *r = load_ok(tp(dst), NULL, &h1);
        CHECK(r);
        CHECK_MSG(same_hier(h0, h1) && same_views(s, r), "%s", k_rt_corpus[k]);
        printf("  %s: %u triangles, %u hierarchy nodes, %u views survive\n", k_rt_corpus[k],
               h1->ntris, h1->nnodes, r->nviews);
        hs_hier_free(h0);
        hs_hier_free(h1);
        hs_scene_free(s);
        hs_scene_free(r);
    }
}

static int tmp_leftovers(void) {
    int n = 0;
    char cmd[700];
    snprintf(cmd, sizeof cmd, "ls %s | grep -c '\\.tmp\\.'", tmpdir());
    FILE *p = popen(cmd, "r");
    if (p) {
        if (fscanf(p, "%d", &n) != 1) n = -1;
        pclose(p);
    }
    return n;
}

static void save_errors(void) {
    hs_scene *s = roundtrip_scene(0);
    hs_err err;
    /* Directory missing: an I/O error naming the temporary file. */
    CHECK(hs_gltf_save(s, tp("no/such/dir/x.glb"), &err) == HS_ERR_IO);
    CHECK(strstr(err.msg, "cannot create") != NULL);
    /* Replacing an existing file. */
    const char *path = tp("replace.glb");
    CHECK(wfile(path, "junk", 4));
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    hs_scene *r = load_ok(path, NULL, NULL);
    CHECK(r);
    hs_scene_free(r);
    /* An invalid scene is refused before any file is written. */
    s->meshes[1].pos[5] = NAN;
    const char *bad = tp("bad.glb");
    CHECK(hs_gltf_save(s, bad, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "non-finite") != NULL);
    struct stat st;
    CHECK(stat(bad, &st) != 0);
    s->meshes[1].pos[5] = 0;
    /* A view without direction. */
    s->views[0].target[0] = s->views[0].eye[0];
    s->views[0].target[1] = s->views[0].eye[1];
    s->views[0].target[2] = s->views[0].eye[2];
    CHECK(hs_gltf_save(s, bad, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "target equals eye") != NULL);
    CHECK(stat(bad, &st) != 0);
    /* A projective node transform. */
    s->views[0].target[2] = 0;
    s->nodes[1].m[3] = 0.5;
    CHECK(hs_gltf_save(s, bad, &err) == HS_ERR_INPUT);
    CHECK(strstr(err.msg, "projective") != NULL);
    CHECK(stat(bad, &st) != 0);
    CHECK(hs_gltf_save(NULL, bad, &err) == HS_ERR_INPUT);
    CHECK_EQ_U(tmp_leftovers(), 0);
    hs_scene_free(s);
}

/* A few million instanced triangles: 40 groups x 50 instances of a 1000-
 * triangle mesh, plus one big unique mesh; saved and reloaded. */
static void large_instanced(void) {
    hs_scene *s = hs_scene_new();
    uint32_t m = add_random_mesh(s, "part", 600, 1000, 11);
    uint32_t u = add_random_mesh(s, "unique", 100000, 200000, 12);
    uint32_t root = hs_scene_add_node(s, "root", NULL, u);
    hs_scene_add_root(s, root);
    hs_rng r;
    hs_rng_seed(&r, 5);
    for (int g = 0; g < 40; g++) {
        double t[3] = {hs_rng_range(&r, -100, 100), 0, hs_rng_range(&r, -100, 100)},
               q[4] = {0, 0, 0, 1}, sc[3] = {1, 1, 1}, mm[16];
        hs_mat_from_trs(t, q, sc, mm);
        uint32_t gn = hs_scene_add_node(s, "group", mm, HS_NONE);
        hs_scene_add_child(s, root, gn);
        for (int i = 0; i < 50; i++) {
            double a = hs_rng_range(&r, 0, 6.283185307179586);
            double t2[3] = {hs_rng_range(&r, -10, 10), hs_rng_range(&r, 0, 5),
                            hs_rng_range(&r, -10, 10)},
                   q2[4] = {0, sin(a / 2), 0, cos(a / 2)}, s2[3] = {1, 1, 1};
            hs_mat_from_trs(t2, q2, s2, mm);
            hs_scene_add_child(s, gn, hs_scene_add_node(s, NULL, mm, m));
        }
    }
    hs_err err;
    hs_hier *h0 = NULL, *h1 = NULL;
    CHECK_OK(hs_hier_from_scene(s, NULL, &h0, &err), &err);
    CHECK_EQ_U(h0->ntris, 2000 * 1000 + 200000);
    const char *path = tp("large.glb");
    double t0 = hs_now();
    CHECK_OK(hs_gltf_save(s, path, &err), &err);
    double t1 = hs_now();
    hs_scene *l = load_ok(path, NULL, NULL);
    double t2 = hs_now();
    CHECK(l);
    CHECK_OK(hs_hier_from_scene(l, NULL, &h1, &err), &err);
    CHECK(same_hier(h0, h1));
    printf("large_instanced: %u world triangles, save %.3f s, load %.3f s\n", h0->ntris, t1 - t0,
           t2 - t1);
    hs_hier_free(h0);
    hs_hier_free(h1);
    hs_scene_free(l);
    hs_scene_free(s);
}

/* Runs the Khronos validator on files written by hs_gltf_save. */
static void khronos_validator(void) {
    char mod[700], script[700];
    snprintf(mod, sizeof mod, "%s/tools/node_modules/gltf-validator/package.json", HS_REPO_ROOT);
    snprintf(script, sizeof script, "%s/tools/gltf_validate.js", HS_REPO_ROOT);
    struct stat st;
    if (system("node --version > /dev/null 2>&1") != 0) {
        printf("skipped: node is not installed (apt-get install nodejs)\n");
        exit(77);
    }
    if (stat(mod, &st) != 0) {
        printf("skipped: %s missing (run: npm install --prefix %s/tools)\n", mod, HS_REPO_ROOT);
        exit(77);
    }
    const char *files[] = {"val.glb", "val.gltf", "val-shear.glb"};
    for (int k = 0; k < 3; k++) {
        hs_scene *s = roundtrip_scene(k == 2);
        hs_err err;
        const char *path = tp(files[k]);
        CHECK_OK(hs_gltf_save(s, path, &err), &err);
        hs_scene_free(s);
        char cmd[2000];
        snprintf(cmd, sizeof cmd, "node '%s' '%s'", script, path);
        int rc = system(cmd);
        CHECK_MSG(rc == 0, "validator on %s exited with %d", files[k], rc);
    }
    /* Re-exported real files. */
    struct stat cs;
    if (stat(HS_ASSIMP_GLTF2, &cs) == 0)
        for (size_t k = 0; k < sizeof k_rt_corpus / sizeof k_rt_corpus[0]; k++) {
            char src[1024], dst[64], cmd[2000];
            snprintf(src, sizeof src, "%s/%s", HS_ASSIMP_GLTF2, k_rt_corpus[k]);
            snprintf(dst, sizeof dst, "val-corpus-%zu.%s", k, k % 2 ? "gltf" : "glb");
            hs_scene *s = load_ok(src, NULL, NULL);
            CHECK(s);
            hs_err err;
            CHECK_OK(hs_gltf_save(s, tp(dst), &err), &err);
            hs_scene_free(s);
            snprintf(cmd, sizeof cmd, "node '%s' '%s'", script, tp(dst));
            CHECK_MSG(system(cmd) == 0, "validator on the re-exported %s", k_rt_corpus[k]);
        }
    /* A scene with no geometry at all is still a valid file. */
    hs_scene *e = hs_scene_new();
    hs_scene_add_root(e, hs_scene_add_node(e, NULL, NULL, HS_NONE));
    hs_err err;
    CHECK_OK(hs_gltf_save(e, tp("empty.glb"), &err), &err);
    hs_scene_free(e);
    char cmd[2000];
    snprintf(cmd, sizeof cmd, "node '%s' '%s'", script, tp("empty.glb"));
    CHECK(system(cmd) == 0);
}

/* ==== hostile files =================================================== */

/* A wedged load (a FIFO opened for reading waits for a writer) fails the
 * case through SIGALRM instead of hanging until ctest's timeout. */
static void guard(unsigned seconds) { alarm(seconds); }

/* Writes text to path (relative to the temporary directory). */
static const char *wtext(const char *name, const char *text) {
    const char *p = tp(name);
    return wfile(p, text, strlen(text)) ? p : NULL;
}

/* Loads path with opts and requires st and a message containing sub (and,
 * when not NULL, not containing nsub). */
static int expect_fail_opts(const char *path, const hs_gltf_opts *o, hs_status st, const char *sub,
                            const char *nsub) {
    hs_scene *s = NULL;
    hs_err err;
    err.msg[0] = 0;
    hs_status got = hs_gltf_load_opts(path, o, &s, NULL, &err);
    if (got == HS_OK) {
        fprintf(stderr, "%s: loaded, but %s (\"%s\") was expected\n", path, hs_status_str(st), sub);
        hs_scene_free(s);
        return 0;
    }
    if (s || got != st || !contains_ci(err.msg, sub) || (nsub && contains_ci(err.msg, nsub))) {
        fprintf(stderr, "%s: got %s \"%s\", expected %s containing \"%s\"%s%s\n", path,
                hs_status_str(got), err.msg, hs_status_str(st), sub, nsub ? " and not " : "",
                nsub ? nsub : "");
        return 0;
    }
    printf("  %s -> %s: %s\n", strrchr(path, '/') + 1, hs_status_str(got), err.msg);
    return 1;
}

/* QUAD with its buffer uri replaced and a byteLength of len. */
static char *quad_uri(const char *uri, unsigned len) {
    if (strlen(uri) > 1200) return NULL;
    char from[64], to[1400];
    snprintf(from, sizeof from, "\"uri\":\"BIN\",\"byteLength\":60");
    snprintf(to, sizeof to, "\"uri\":\"%s\",\"byteLength\":%u", uri, len);
    return subst_l(QUAD, from, to, NULL);
}

/* Offsets whose sums wrap past 2^64 passed the layout checks: the loader
 * read 8 bytes before the buffer, or crashed. */
static void hostile_offset_wrap(void) {
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset("wrap_acc", QUAD, b, 60, "{\"bufferView\":0,",
                               "{\"bufferView\":0,\"byteOffset\":18446744073709551608,", NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "accessor 0"));
    p = make_asset("wrap_bv", QUAD, b, 60, "{\"buffer\":0,\"byteLength\":48}",
                   "{\"buffer\":0,\"byteOffset\":18446744004990074880,\"byteLength\":68719476784}",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "runs past the end of buffer 0"));
    /* count * stride wraps: 12 * (count - 1) + 12 = 2^64 + 8. */
    p = make_asset("wrap_count", QUAD, b, 60, "\"count\":4,", "\"count\":1537228672809129302,",
                   NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "accessor 0"));
    /* The same count of sparse values, without a base view. */
    p = make_asset(
        "wrap_sparse", QUAD, b, 60,
        "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}",
        "{\"componentType\":5126,\"count\":1537228672809129302,\"type\":\"VEC3\",\"sparse\":{"
        "\"count\":1537228672809129302,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":0}}}",
        NULL);
    CHECK(p && expect_fail(p, HS_ERR_INPUT, "sparse"));
}

/* Buffer uris leading out of the scene file's folder were read. */
static void hostile_uri_outside(void) {
    unsigned char b[61];
    quad_bin(b);
    b[60] = 0;
    char d1[1024], d2[1024], link[1200], target[1200];
    snprintf(d1, sizeof d1, "%s/a", tmpdir());
    snprintf(d2, sizeof d2, "%s/a/b", tmpdir());
    CHECK(mkdir(d1, 0777) == 0 && mkdir(d2, 0777) == 0);
    /* Outside: 61 bytes, so a size in a message would show it was looked at. */
    CHECK(wfile(tp("secret.bin"), b, 61));
    CHECK(wfile(tp("a/b/q.bin"), b, 60));
    static const char *const out[] = {"../../secret.bin", "%2e%2e/%2e%2e/secret.bin",
                                      "x/../../../secret.bin", "..%2f..%2fsecret.bin"};
    for (size_t k = 0; k < sizeof out / sizeof out[0]; k++) {
        char *j = quad_uri(out[k], 60);
        CHECK(j);
        const char *p = wtext("a/b/out.gltf", j);
        hs_free(j);
        CHECK_MSG(
            p && expect_fail_opts(p, NULL, HS_ERR_INPUT, "outside the scene file's folder", "61"),
            "%s", out[k]);
    }
    char abs[1200];
    snprintf(abs, sizeof abs, "%s", tp("secret.bin"));
    char *j = quad_uri(abs, 60);
    const char *p = wtext("a/b/abs.gltf", j);
    hs_free(j);
    CHECK(p && expect_fail_opts(p, NULL, HS_ERR_INPUT, "absolute uri refused", "61"));
    /* A symbolic link inside the folder leading out of it. */
    snprintf(link, sizeof link, "%s", tp("a/b/link.bin"));
    snprintf(target, sizeof target, "%s", tp("secret.bin"));
    CHECK(symlink(target, link) == 0);
    j = quad_uri("link.bin", 60);
    p = wtext("a/b/link.gltf", j);
    hs_free(j);
    CHECK(p && expect_fail_opts(p, NULL, HS_ERR_INPUT, "symbolic link", "61"));
    /* Inside: a relative path through a subfolder, and a link to a file
     * inside, load. */
    CHECK(mkdir(tp("a/b/sub"), 0777) == 0);
    CHECK(symlink("q.bin", tp("a/b/in.bin")) == 0);
    static const char *const in[] = {"q.bin", "sub/../q.bin", "./q.bin", "in.bin", "%71.bin"};
    for (size_t k = 0; k < sizeof in / sizeof in[0]; k++) {
        j = quad_uri(in[k], 60);
        p = wtext("a/b/in.gltf", j);
        hs_free(j);
        hs_hier *h = NULL;
        hs_scene *s = p ? load_ok(p, NULL, &h) : NULL;
        CHECK_MSG(s && h->ntris == 2, "%s", in[k]);
        hs_hier_free(h);
        hs_scene_free(s);
    }
    /* allow_uri_outside reads what it names (the first 60 bytes of 61 are
     * not a match: the size is checked). */
    hs_gltf_opts o;
    hs_gltf_opts_default(&o);
    o.allow_uri_outside = 1;
    CHECK(wfile(tp("outside.bin"), b, 60));
    j = quad_uri("../../outside.bin", 60);
    p = wtext("a/b/allowed.gltf", j);
    hs_free(j);
    hs_scene *s = NULL;
    hs_err err;
    CHECK_OK(hs_gltf_load_opts(p, &o, &s, NULL, &err), &err);
    CHECK(s->nmeshes == 1 && s->meshes[0].ntris == 2);
    hs_scene_free(s);
    j = quad_uri("../../secret.bin", 60);
    p = wtext("a/b/allowed2.gltf", j);
    hs_free(j);
    CHECK(expect_fail_opts(p, &o, HS_ERR_INPUT,
                           "'../../secret.bin' has 61 bytes but byteLength is 60", NULL));
}

/* FIFOs, directories and huge files: the scene file, a buffer or an image
 * that is a FIFO hung the loader; a directory image exited with "out of
 * memory"; a 1 GB image was read whole. Images are never opened now. */
static void hostile_special_files(void) {
    guard(60);
    unsigned char b[60];
    quad_bin(b);
    CHECK(mkfifo(tp("fifo.gltf"), 0600) == 0);
    CHECK(expect_fail(tp("fifo.gltf"), HS_ERR_IO, "not a regular file"));
    CHECK(mkfifo(tp("fifo.bin"), 0600) == 0);
    char *j = quad_uri("fifo.bin", 60);
    const char *p = wtext("fifobuf.gltf", j);
    hs_free(j);
    CHECK(p && expect_fail(p, HS_ERR_IO, "not a regular file"));
    CHECK(mkdir(tp("dir.bin"), 0777) == 0);
    j = quad_uri("dir.bin", 60);
    p = wtext("dirbuf.gltf", j);
    hs_free(j);
    CHECK(p && expect_fail(p, HS_ERR_IO, "directory"));
    /* Images: a FIFO, a directory, a sparse 1 GiB file, one outside the
     * folder. All load (no image is read); the missing one warns. */
    CHECK(mkfifo(tp("fifo.png"), 0600) == 0);
    CHECK(mkdir(tp("dir.png"), 0777) == 0);
    FILE *f = fopen(tp("huge.png"), "wb");
    CHECK(f && ftruncate(fileno(f), 1ll << 30) == 0 && fclose(f) == 0);
    static const char *const img[] = {"fifo.png", "dir.png", "huge.png", "../outside.png"};
    for (size_t k = 0; k < sizeof img / sizeof img[0]; k++) {
        char im[256];
        snprintf(im, sizeof im,
                 "\"images\":[{\"uri\":\"%s\"}],\"textures\":[{\"source\":0}],"
                 "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
                 "\"asset\"",
                 img[k]);
        p = make_asset("img", QUAD, b, 60, "\"asset\"", im, "\"indices\":1}",
                       "\"indices\":1,\"material\":0}", NULL);
        hs_gltf_report rep;
        hs_hier *h = NULL;
        hs_scene *s = p ? load_ok(p, &rep, &h) : NULL;
        CHECK_MSG(s && h->ntris == 2, "image %s", img[k]);
        if (k == 3)
            CHECK_MSG(rep.warnings >= 1 && strstr(rep.first_warning, "outside"), "%s",
                      rep.first_warning);
        hs_hier_free(h);
        hs_scene_free(s);
    }
    guard(0);
}

/* A 500-byte file declaring 3e8 vertices (a sparse accessor without a
 * bufferView) ran out of memory (exit 3); now the budget refuses it before
 * anything is allocated. */
static void hostile_declared_sizes(void) {
    guard(60);
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset(
        "bigsparse", QUAD, b, 60,
        "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}",
        "{\"componentType\":5126,\"count\":300000000,\"type\":\"VEC3\",\"sparse\":{\"count\":1,"
        "\"indices\":{\"bufferView\":1,\"componentType\":5123},\"values\":{\"bufferView\":0}}}",
        ",\"indices\":1}", "}", NULL);
    CHECK(p && expect_fail(p, HS_ERR_LIMIT, "memory budget"));
    /* The same in a small budget; a declared buffer over the budget. */
    hs_gltf_opts o;
    hs_gltf_opts_default(&o);
    p = make_asset("small", QUAD, b, 60, NULL);
    struct stat sb;
    CHECK(p && stat(p, &sb) == 0);
    uint64_t fsz = (uint64_t)sb.st_size;
    o.max_bytes = 100; /* below the file */
    CHECK(expect_fail_opts(p, &o, HS_ERR_LIMIT, "above the memory budget of 100 bytes", NULL));
    o.max_bytes = fsz + 59; /* below the file and its 60-byte buffer */
    CHECK(expect_fail_opts(p, &o, HS_ERR_LIMIT, "declare 60 bytes, above the memory budget", NULL));
    o.max_bytes = fsz + 60 + 71; /* 4 vertices and 6 indices decode to 72 */
    CHECK(expect_fail_opts(p, &o, HS_ERR_LIMIT, "decoded meshes need", NULL));
    o.max_bytes = fsz + 60 + 72;
    hs_scene *s = NULL;
    hs_err err;
    CHECK_OK(hs_gltf_load_opts(p, &o, &s, NULL, &err), &err);
    hs_scene_free(s);
    hs_gltf_opts_default(&o);
    o.max_triangles = 1;
    CHECK(expect_fail_opts(p, &o, HS_ERR_LIMIT, "2 world-space triangles", NULL));
    guard(0);
}

/* A chain of n nodes each listing the next twice: 2^n instances of the
 * quad at the end. */
static const char *dag_asset(const char *name, int n) {
    size_t cap = 64 * (size_t)n + 64;
    char *nodes = hs_xmalloc(cap);
    size_t at = (size_t)snprintf(nodes, cap, "\"nodes\":[");
    for (int i = 0; i < n; i++)
        at += (size_t)snprintf(nodes + at, cap - at, "{\"children\":[%d,%d]},", i + 1, i + 1);
    snprintf(nodes + at, cap - at, "{\"mesh\":0}]");
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset(name, QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]", nodes, NULL);
    hs_free(nodes);
    return p;
}

/* A 3 KB node DAG expanding to 2^27 instances exited 3 (out of memory);
 * 2^25 took 43 s and 6.5 GB before failing. Both are refused at load. */
static void hostile_instances(void) {
    guard(60);
    const char *p = dag_asset("dag27", 27);
    CHECK(p && expect_fail(p, HS_ERR_LIMIT, "134217728 mesh instances"));
    p = dag_asset("dag25", 25);
    CHECK(p && expect_fail(p, HS_ERR_LIMIT, "memory budget"));
    hs_gltf_opts o;
    hs_gltf_opts_default(&o);
    o.max_instances = 1000;
    p = dag_asset("dag10", 10);
    CHECK(p &&
          expect_fail_opts(p, &o, HS_ERR_LIMIT, "1024 mesh instances; the limit is 1000", NULL));
    hs_hier *h = NULL;
    hs_scene *s = load_ok(p, NULL, &h);
    CHECK(s && h->ntris == 2048);
    hs_hier_free(h);
    hs_scene_free(s);
    guard(0);
}

/* 10^5 camera nodes with one name: naming the views was cubic (4,000
 * took 29 s). The names stay "c", "c#2", ... */
static void hostile_cameras(void) {
    guard(120);
    const uint32_t n = 100000;
    size_t cap = 64 * (size_t)n + 1024;
    char *nodes = hs_xmalloc(cap), *roots = hs_xmalloc(12 * (size_t)n + 64);
    size_t at = (size_t)snprintf(
        nodes, cap,
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":"
        "{\"yfov\":0.8,\"znear\":0.1,\"name\":\"c\"}}],\"nodes\":[{\"mesh\":0}");
    size_t rt = (size_t)sprintf(roots, "\"nodes\":[0");
    for (uint32_t i = 0; i < n; i++) {
        at += (size_t)snprintf(nodes + at, cap - at,
                               ",{\"camera\":0,\"name\":\"c\",\"translation\":[%u,0,5]}", i);
        rt += (size_t)sprintf(roots + rt, ",%u", i + 1);
    }
    snprintf(nodes + at, cap - at, "]");
    strcpy(roots + rt, "]}]");
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset("cams", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]", nodes,
                               "\"nodes\":[0]}]", roots, NULL);
    hs_free(nodes);
    hs_free(roots);
    CHECK(p);
    hs_scene *s = load_ok(p, NULL, NULL);
    CHECK(s && s->nviews == n);
    CHECK(strcmp(s->views[0].name, "c") == 0 && strcmp(s->views[1].name, "c#2") == 0);
    CHECK(strcmp(s->views[n - 1].name, "c#100000") == 0 && s->views[n - 1].eye[0] == n - 1);
    hs_scene_free(s);
    guard(0);
}

/* A camera whose eye overflows float failed in the tracer, without the
 * file's name; the loader names the camera now. */
static void hostile_camera_overflow(void) {
    unsigned char b[60];
    quad_bin(b);
    const char *p = make_asset(
        "camfar", QUAD, b, 60, "\"nodes\":[{\"mesh\":0}]",
        "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.1}}],"
        "\"nodes\":[{\"mesh\":0},{\"camera\":0,\"name\":\"far\",\"translation\":[1e39,0,0]}]",
        "\"nodes\":[0]}]", "\"nodes\":[0,1]}]", NULL);
    CHECK(p &&
          expect_fail(p, HS_ERR_INPUT,
                      "camera 0 (node 1, \"far\"): its position (1e+39, 0, 0) overflows float"));
}

/* The CLI: exit 2 and the file's name for a uri outside the folder; the
 * option lets it load. */
static void hostile_cli(void) {
    unsigned char b[60];
    quad_bin(b);
    CHECK(mkdir(tp("c"), 0777) == 0 && wfile(tp("cli.bin"), b, 60));
    char *j = quad_uri("../cli.bin", 60);
    const char *p = wtext("c/cli.gltf", j);
    hs_free(j);
    CHECK(p);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' info '%s' > '%s' 2>&1", HS_HIERSAH_EXE, p, tp("cli.out"));
    int rc = system(cmd);
    CHECK_MSG(WIFEXITED(rc) && WEXITSTATUS(rc) == 2, "exit %d", rc);
    size_t n = 0;
    unsigned char *out = rfile(tp("cli.out"), &n);
    CHECK(out);
    out[n] = 0;
    CHECK_MSG(strstr((char *)out, "cli.gltf: buffer 0: '../cli.bin': the uri leads outside"), "%s",
              (char *)out);
    hs_free(out);
    snprintf(cmd, sizeof cmd, "'%s' info '%s' --allow-uri-outside > '%s' 2>&1", HS_HIERSAH_EXE, p,
             tp("cli.out"));
    rc = system(cmd);
    CHECK_MSG(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "exit %d", rc);
    snprintf(cmd, sizeof cmd, "'%s' info '%s' --allow-uri-outside --max-memory 100 > '%s' 2>&1",
             HS_HIERSAH_EXE, p, tp("cli.out"));
    rc = system(cmd);
    CHECK_MSG(WIFEXITED(rc) && WEXITSTATUS(rc) == 2, "exit %d", rc);
}

HS_TEST_MAIN(HS_CASE(corpus_walk), HS_CASE(corpus_index_out_of_range), HS_CASE(corpus_infinites),
             HS_CASE(corpus_missing_bin), HS_CASE(corpus_recursive_nodes),
             HS_CASE(corpus_incorrect_vertex_arrays), HS_CASE(corpus_wrong_types),
             HS_CASE(corpus_schema_failures), HS_CASE(corpus_no_root_node), HS_CASE(corpus_draco),
             HS_CASE(corpus_gltf1), HS_CASE(corpus_engine), HS_CASE(corpus_box_textured),
             HS_CASE(corpus_cameras), HS_CASE(corpus_primitive_modes), HS_CASE(corpus_issue_3269),
             HS_CASE(gen_truncated_glb), HS_CASE(gen_not_gltf), HS_CASE(gen_cycle),
             HS_CASE(gen_nonfinite), HS_CASE(gen_accessor_past_buffer), HS_CASE(gen_wrong_types),
             HS_CASE(gen_empty_scene), HS_CASE(gen_non_indexed), HS_CASE(gen_uint8_indices),
             HS_CASE(gen_trs_nodes), HS_CASE(gen_interleaved), HS_CASE(gen_sparse),
             HS_CASE(gen_quantized), HS_CASE(gen_data_uri), HS_CASE(gen_data_uri_large),
             HS_CASE(gen_missing_image), HS_CASE(gen_instancing), HS_CASE(gen_camera),
             HS_CASE(gen_mutations), HS_CASE(roundtrip_glb), HS_CASE(roundtrip_gltf),
             HS_CASE(roundtrip_shear), HS_CASE(roundtrip_corpus), HS_CASE(save_errors),
             HS_CASE(large_instanced), HS_CASE(khronos_validator), HS_CASE(hostile_offset_wrap),
             HS_CASE(hostile_uri_outside), HS_CASE(hostile_special_files),
             HS_CASE(hostile_declared_sizes), HS_CASE(hostile_instances), HS_CASE(hostile_cameras),
             HS_CASE(hostile_camera_overflow), HS_CASE(hostile_cli))
