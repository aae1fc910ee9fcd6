/* scenes/geo.h: geodetic coordinates on the WGS84 ellipsoid, through
 * GeographicLib 2.1 (Debian libgeographiclib-dev) in geo.cpp.
 *
 * Two conversions, the ones the city family needs:
 *  - geodetic (latitude, longitude, ellipsoidal height) -> Earth-centred,
 *    Earth-fixed (ECEF) metres, with the point's local east-north-up (ENU)
 *    axes expressed in ECEF (GeographicLib::Geocentric::WGS84());
 *  - geodetic -> local east-north-up metres around an origin, with the
 *    point's own ENU axes expressed in the origin's frame
 *    (GeographicLib::LocalCartesian).
 * Rotation matrices are row-major 3x3 and map a vector given in the point's
 * ENU axes to the target frame: v_target = M * v_enu (so the columns of M are
 * the point's east, north and up unit vectors in the target frame).
 *
 * Errors: HS_ERR_INPUT for a non-finite value or a latitude outside
 * [-90, 90] degrees; a GeographicLib exception becomes HS_ERR_INPUT (or
 * HS_ERR_NOMEM) with its message. No C++ exception crosses this interface.
 * Ownership: the caller owns every array. Thread-safety: reentrant.
 * Complexity: O(1) per point (closed-form formulas, no iteration). */
#ifndef HS_GEO_H
#define HS_GEO_H

#include "base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A geodetic position: degrees, degrees, metres above the ellipsoid. */
typedef struct hs_geo_pos {
    double lat, lon, h;
} hs_geo_pos;

/* ECEF position of p; rot (may be NULL) receives the ENU-at-p -> ECEF
 * rotation. */
hs_status hs_geo_to_ecef(hs_geo_pos p, double ecef[3], double rot[9], hs_err *err);

/* Local ENU coordinates of the n points p[] relative to origin (metres,
 * x east, y north, z up at the origin), into enu[3 * n]; rot (may be NULL)
 * receives n row-major rotations, ENU-at-p[i] -> origin ENU, 9 doubles each. */
hs_status hs_geo_to_enu(hs_geo_pos origin, size_t n, const hs_geo_pos *p, double *enu, double *rot,
                        hs_err *err);

/* Metres per degree of latitude and of longitude at p (the radii of
 * curvature of the ellipsoid), to lay out a grid in degrees. */
hs_status hs_geo_metres_per_degree(hs_geo_pos p, double *per_lat, double *per_lon, hs_err *err);

#ifdef __cplusplus
}
#endif
#endif
