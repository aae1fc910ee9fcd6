/* scenes/gen.h: deterministic generated scene families.
 *
 * A scene is a pure function of (family, n, seed, occluded, options): the
 * same inputs give the same bytes on every machine. n is the requested
 * triangle count; a family meets it exactly or as nearly as its structure
 * allows (hs_scene.requested_n keeps the request; `info` prints both);
 * every family meets it exactly (see hs_gen_min_n).
 * Every family ships views named "near" and "far", and can add `occluded`
 * extra triangles sealed inside a closed box placed outside every view's
 * frustum, so that n grows while the visible set stays the same. The
 * box's own 12 triangles count in `occluded`: the scene then has exactly
 * n + occluded world-space triangles (hs_scene.occluded_tris = occluded),
 * and the rest of the scene (views included) is bit-identical to the one
 * made without them; in the input hierarchy the sealed subtree is the
 * root's last child, so its triangles come last.
 *
 * Families (README "gen: generate a scene family"):
 *   courtyard   instanced buildings around courts; leaf fanout in the
 *               thousands (the paper's Courtyard 64)
 *   conference  a room of clustered furniture (the paper's Conference)
 *   city        buildings placed by latitude/longitude (GeographicLib),
 *               local east-north-up, or raw Earth-centred (ecef = 1)
 *   forest      many instances of a few tree meshes
 *   soup        no hierarchy: one root over all triangles
 *   random      adversarial: a hierarchy grouping triangles at random
 *   chain       adversarial: fanout-1 chains above every mesh
 *   wide        adversarial: one node of fanout n
 *   overlap     adversarial: siblings whose bounds overlap heavily
 *   hard        adversarial numerics: huge offsets, slivers, zero-area and
 *               axis-aligned planar triangles, coincident duplicates
 *   anim        frames of an animated scene (rigid motion through node
 *               transforms, one deforming mesh): frame t of (seed, n) has
 *               the same triangles in the same order as frame t-1
 * Views were designed at 1024 x 768 pixels (the tracer's default): in
 * courtyard and conference "near" sees about 2% and "far" 15-30% of the
 * primitives at the default n, like the paper's Figures 3 and 4 (each
 * family's source file gives the measured fractions).
 * Ownership: the returned scene is the caller's (hs_scene_free).
 * Thread-safety: reentrant (no global state).
 * Complexity: O(n) time; memory O(n) for the non-instanced families and
 * far less for the instanced ones (courtyard, conference, city, forest
 * store no per-instance vertices: about 1-4 bytes per world triangle).
 * A request the machine's memory cannot hold is refused (HS_ERR_LIMIT). */
#ifndef HS_GEN_H
#define HS_GEN_H

#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hs_gen_params {
    const char *family;
    uint64_t n; /* requested triangles (0: the family's default) */
    uint64_t seed;
    uint64_t occluded; /* extra sealed-in triangles (0: none) */
    int ecef;          /* city only: 1 = raw Earth-centred coordinates */
} hs_gen_params;

/* NULL-terminated list of family names, in the order above. */
const char *const *hs_gen_families(void);
/* One-line description of a family, or NULL if unknown. */
const char *hs_gen_family_help(const char *family);
/* Default n of a family (what `gen FAMILY` makes without --n). */
uint64_t hs_gen_default_n(const char *family);

/* Smallest n a family can make (0 if unknown). Every family makes exactly
 * n + occluded world-space triangles for any n in [hs_gen_min_n, HS_GEN_MAX_N]
 * (a filler mesh of the remainder pads the family's regular structure). */
uint64_t hs_gen_min_n(const char *family);
#define HS_GEN_MAX_N (1ull << 30)
/* Smallest non-zero --occluded: the sealing box has 12 triangles and holds
 * at least one more. At most HS_GEN_MAX_N. */
#define HS_GEN_OCCLUDED_MIN 16u

/* Generates the scene. HS_ERR_INPUT for an unknown family or an n the
 * family cannot make (the message says the range). */
hs_status hs_gen(const hs_gen_params *p, hs_scene **out, hs_err *err);
/* Frame `frame` of an animated family (anim: time frame / 30 s); hs_gen
 * is frame 0. HS_ERR_INPUT for a non-zero frame of any other family. */
hs_status hs_gen_frame(const hs_gen_params *p, uint32_t frame, hs_scene **out, hs_err *err);

/* The city's frame: its east-north-up coordinates (ecef = 0) map to its
 * Earth-centred ones (ecef = 1) by x_ecef = o_ecef + rot x_enu (rot
 * row-major, columns east, north, up at the centre), in double, before
 * either is rounded to float. */
hs_status hs_gen_city_frame(double o_ecef[3], double rot[9], hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
