/* tests/fuzz/fuzz_gltf.c: libFuzzer harness for glTF/GLB import
 * (scenes/gltf.h).
 *
 * Each input is written to a private folder as scene.glb (when it starts
 * with "glTF") or scene.gltf, next to two external files an input may
 * reference: b.bin (256 bytes: float and index data) and img.png. Then:
 *  - hs_gltf_load must return a status, never crash or read out of bounds
 *    (ASan), and on success the scene must pass hs_scene_validate;
 *  - a loaded scene of at most 10^5 world-space triangles gets its
 *    hierarchy built (hs_hier_from_scene) and validated;
 *  - it is saved (hs_gltf_save) and the saved file must load again with
 *    the same number of world-space triangles: hiersah must read what it
 *    writes.
 * A broken oracle calls abort(). Inputs over 64 KiB are skipped (run with
 * -max_len below that); -timeout and -rss_limit_mb bound time and memory
 * per input (tests/fuzz/CMakeLists.txt). */
#define _XOPEN_SOURCE 700
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz.h"
#include "scenes/gltf.h"
#include "scenes/hier.h"
#include "scenes/scene.h"

static char g_dir[512], g_in_glb[600], g_in_gltf[600], g_out[600], g_out2[600];

static void cleanup(void) {
    const char *names[] = {"scene.glb", "scene.gltf", "b.bin", "img.png", "out.glb", "out.gltf"};
    char p[700];
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", g_dir, names[i]);
        unlink(p);
    }
    rmdir(g_dir);
}

static int put_file(const char *path, const void *d, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    int ok = fwrite(d, 1, n, f) == n;
    return fclose(f) == 0 && ok;
}

int LLVMFuzzerInitialize(int *argc, char ***argv) {
    (void)argc, (void)argv;
    const char *base = getenv("TMPDIR");
    if (!base || !*base || strlen(base) > 400) base = "/tmp";
    snprintf(g_dir, sizeof g_dir, "%s/hs-fuzz-gltf.XXXXXX", base);
    if (!mkdtemp(g_dir)) {
        perror("mkdtemp");
        exit(1);
    }
    atexit(cleanup);
    snprintf(g_in_glb, sizeof g_in_glb, "%s/scene.glb", g_dir);
    snprintf(g_in_gltf, sizeof g_in_gltf, "%s/scene.gltf", g_dir);
    snprintf(g_out, sizeof g_out, "%s/out.glb", g_dir);
    snprintf(g_out2, sizeof g_out2, "%s/out.gltf", g_dir);
    /* b.bin: 3 float32 vertices of a triangle, then uint16 indices 0 1 2,
     * then a ramp of bytes. */
    unsigned char bin[256];
    const float v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    memcpy(bin, v, sizeof v);
    const uint16_t ix[3] = {0, 1, 2};
    memcpy(bin + 36, ix, sizeof ix);
    for (int i = 42; i < 256; i++) bin[i] = (unsigned char)i;
    char p[700];
    snprintf(p, sizeof p, "%s/b.bin", g_dir);
    if (!put_file(p, bin, sizeof bin)) exit(1);
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    snprintf(p, sizeof p, "%s/img.png", g_dir);
    if (!put_file(p, png, sizeof png)) exit(1);
    return 0;
}

static void fail(const char *what, const char *msg) {
    fprintf(stderr, "fuzz_gltf: %s: %s\n", what, msg);
    abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    if (size > 65536) return 0;
    int glb = size >= 4 && memcmp(data, "glTF", 4) == 0;
    const char *in = glb ? g_in_glb : g_in_gltf;
    if (!put_file(in, data, size)) fail("cannot write the input", in);
    hs_scene *s = NULL;
    hs_gltf_report rep;
    hs_err err;
    hs_status st = hs_gltf_load(in, &s, &rep, &err);
    if (st == HS_ERR_INTERNAL) fail("hs_gltf_load returned an internal error", err.msg);
    if (st != HS_OK) {
        if (s) fail("hs_gltf_load failed but returned a scene", err.msg);
        return 0;
    }
    if (!s) fail("hs_gltf_load returned HS_OK and no scene", "");
    if (hs_scene_validate(s, &err) != HS_OK) fail("loaded scene does not validate", err.msg);
    hs_scene_stats ss;
    hs_scene_stats_get(s, &ss);
    if (ss.triangles <= 100000 && ss.node_visits <= 100000) {
        hs_hier *h = NULL;
        st = hs_hier_from_scene(s, NULL, &h, &err);
        if (st == HS_OK) {
            if (hs_hier_validate(h, &err) != HS_OK) fail("hierarchy does not validate", err.msg);
            if (h->ntris != ss.triangles)
                fail("hierarchy triangle count", "differs from the stats");
            hs_hier_free(h);
        } else if (st == HS_ERR_INTERNAL) {
            fail("hs_hier_from_scene internal error", err.msg);
        }
        /* Round trip: what we save we must read back. */
        const char *out = (size & 1) ? g_out : g_out2;
        st = hs_gltf_save(s, out, &err);
        if (st == HS_OK) {
            hs_scene *r = NULL;
            st = hs_gltf_load(out, &r, NULL, &err);
            if (st != HS_OK) fail("a saved scene does not load", err.msg);
            hs_scene_stats rs;
            hs_scene_stats_get(r, &rs);
            if (rs.triangles != ss.triangles) {
                char msg[128];
                snprintf(msg, sizeof msg, "%llu triangles saved, %llu loaded",
                         (unsigned long long)ss.triangles, (unsigned long long)rs.triangles);
                fail("round trip changed the triangle count", msg);
            }
            hs_scene_free(r);
        } else if (st == HS_ERR_INTERNAL) {
            fail("hs_gltf_save internal error", err.msg);
        }
    }
    hs_scene_free(s);
    return 0;
}
