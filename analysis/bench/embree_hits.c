/* analysis/bench/embree_hits.c: traces the camera of a `hiersah trace
 * --hits-out` file with Embree 3 (RTC_SCENE_FLAG_ROBUST, one triangle
 * geometry in hiersah's primitive order) and compares pixel by pixel.
 *
 *   embree_hits HITS.txt FILE|--family F [--n N] [--seed S] [--ecef] [-o OUT.txt]
 *
 * Rays are hs_camera_ray's (the same float origin and direction as
 * hiersah's), tnear 0, tfar FLT_MAX. Prints how many pixels agree, differ
 * in hit or miss, hit another primitive at the same float t (a tie), or
 * hit another primitive at another t, and lists the first few. -o writes
 * Embree's hits in the same format (builder "embree-robust"), for
 * `hiersah check hits FILE --hits HITS.txt --hits OUT.txt`, which judges
 * both against the exact oracle. Exit 0 (2 on bad input). */
#include <embree3/rtcore.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analysis/hits.h"
#include "builders/view_trace.h"
#include "scenes/gen.h"
#include "scenes/gltf.h"

static int fail(const char *m) {
    fprintf(stderr, "embree_hits: %s\n", m);
    return 2;
}

int main(int argc, char **argv) {
    if (argc < 3)
        return fail(
            "usage: embree_hits HITS.txt FILE|--family F [--n N] [--seed S] [--ecef] [-o OUT]");
    const char *hits_path = argv[1], *file = NULL, *family = NULL, *out = NULL;
    uint64_t n = 0, seed = 1;
    int ecef = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--family") && i + 1 < argc)
            family = argv[++i];
        else if (!strcmp(argv[i], "--n") && i + 1 < argc)
            n = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--ecef"))
            ecef = 1;
        else if (!strcmp(argv[i], "-o") && i + 1 < argc)
            out = argv[++i];
        else
            file = argv[i];
    }
    hs_hits in, eh;
    hs_err err;
    if (hs_hits_read(hits_path, &in, &err) != HS_OK) return fail(err.msg);
    unsigned w = in.w, h = in.h;
    if (hs_hits_init(&eh, w, h, "embree-robust", &in.view, &err) != HS_OK) return fail(err.msg);
    hs_scene *s = NULL;
    hs_status st;
    if (family) {
        hs_gen_params gp = {family, n, seed, 0, ecef};
        st = hs_gen(&gp, &s, &err);
    } else {
        st = file ? hs_gltf_load_opts(file, NULL, &s, NULL, &err) : HS_ERR_INPUT;
    }
    if (st != HS_OK) return fail(file || family ? err.msg : "no scene");
    hs_hier *hi;
    if (hs_hier_from_scene(s, NULL, &hi, &err) != HS_OK) return fail(err.msg);
    RTCDevice dev = rtcNewDevice(NULL);
    RTCScene sc = rtcNewScene(dev);
    rtcSetSceneFlags(sc, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_HIGH);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), 3 * (size_t)hi->ntris);
    unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           3 * sizeof(unsigned), hi->ntris);
    if (!vb || !ib) return fail("embree: out of memory");
    memcpy(vb, hi->tris, sizeof(float) * 9 * (size_t)hi->ntris);
    for (unsigned i = 0; i < 3 * hi->ntris; i++) ib[i] = i;
    rtcCommitGeometry(g);
    rtcAttachGeometry(sc, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(sc);
    hs_camera cam;
    if (hs_camera_init(&cam, &in.view, w, h, &err) != HS_OK) return fail(err.msg);
    uint64_t agree = 0, hitmiss = 0, tie = 0, other = 0, shown = 0;
    for (uint64_t p = 0; p < (uint64_t)w * h; p++) {
        int prim = in.prim[p];
        hs_ray r = hs_camera_ray(&cam, (uint32_t)(p % w), (uint32_t)(p / w));
        struct RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        struct RTCRayHit rh;
        memset(&rh, 0, sizeof rh);
        rh.ray.org_x = r.org.x;
        rh.ray.org_y = r.org.y;
        rh.ray.org_z = r.org.z;
        rh.ray.dir_x = r.dir.x;
        rh.ray.dir_y = r.dir.y;
        rh.ray.dir_z = r.dir.z;
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = FLT_MAX;
        rh.ray.mask = 0xffffffffu;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(sc, &ctx, &rh);
        int eprim = rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1 : (int)rh.hit.primID;
        float ht = in.t[p];
        if (eprim >= 0) {
            eh.prim[p] = eprim;
            eh.t[p] = rh.ray.tfar;
        }
        const char *what = NULL;
        if (eprim == prim) {
            agree++;
        } else if ((eprim < 0) != (prim < 0)) {
            hitmiss++;
            what = "hit/miss";
        } else if (rh.ray.tfar == ht) {
            tie++;
            what = "tie";
        } else {
            other++;
            what = "other";
        }
        if (what && shown++ < 10)
            printf("pixel %llu (%u, %u): hiersah %d t %.9g, embree %d t %.9g (%s)\n",
                   (unsigned long long)p, (unsigned)(p % w), (unsigned)(p / w), prim, ht, eprim,
                   eprim >= 0 ? rh.ray.tfar : INFINITY, what);
    }
    printf("pixels %llu: agree %llu, hit vs miss %llu, other primitive at the same t %llu, other "
           "primitive at another t %llu (hiersah builder %s)\n",
           (unsigned long long)w * h, (unsigned long long)agree, (unsigned long long)hitmiss,
           (unsigned long long)tie, (unsigned long long)other, in.builder);
    if (out && hs_hits_write(out, &eh, &err) != HS_OK) return fail(err.msg);
    rtcReleaseScene(sc);
    rtcReleaseDevice(dev);
    hs_hier_free(hi);
    hs_scene_free(s);
    hs_hits_free(&in);
    hs_hits_free(&eh);
    return 0;
}
