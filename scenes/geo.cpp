// scenes/geo.cpp: the GeographicLib adapter behind scenes/geo.h.
// Every entry point catches every exception (GeographicLib throws
// GeographicErr for out-of-range arguments; std::bad_alloc is possible in
// principle) and turns it into an hs_status.
#include "geo.h"

#include <GeographicLib/Constants.hpp>
#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <GeographicLib/Math.hpp>
#include <cmath>
#include <exception>
#include <new>
#include <vector>

namespace {

hs_status check_pos(const hs_geo_pos &p, const char *what, hs_err *err) {
    if (!std::isfinite(p.lat) || !std::isfinite(p.lon) || !std::isfinite(p.h))
        return hs_fail(err, HS_ERR_INPUT, "%s: geodetic position is not finite", what);
    if (p.lat < -90.0 || p.lat > 90.0)
        return hs_fail(err, HS_ERR_INPUT, "%s: latitude %g is outside [-90, 90] degrees", what,
                       p.lat);
    return HS_OK;
}

} // namespace

extern "C" hs_status hs_geo_to_ecef(hs_geo_pos p, double ecef[3], double rot[9], hs_err *err) {
    hs_status st = check_pos(p, "geocentric conversion", err);
    if (st != HS_OK) return st;
    try {
        const GeographicLib::Geocentric &earth = GeographicLib::Geocentric::WGS84();
        std::vector<double> m(9);
        earth.Forward(p.lat, p.lon, p.h, ecef[0], ecef[1], ecef[2], m);
        if (rot)
            for (int i = 0; i < 9; i++) rot[i] = m[i];
        return HS_OK;
    } catch (const std::bad_alloc &) {
        return hs_fail(err, HS_ERR_NOMEM, "out of memory in GeographicLib");
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INPUT, "GeographicLib: %s", e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "GeographicLib: unknown exception");
    }
}

extern "C" hs_status hs_geo_to_enu(hs_geo_pos origin, size_t n, const hs_geo_pos *p, double *enu,
                                   double *rot, hs_err *err) {
    hs_status st = check_pos(origin, "local cartesian origin", err);
    if (st != HS_OK) return st;
    for (size_t i = 0; i < n; i++) {
        st = check_pos(p[i], "local cartesian conversion", err);
        if (st != HS_OK) return st;
    }
    try {
        GeographicLib::LocalCartesian lc(origin.lat, origin.lon, origin.h,
                                         GeographicLib::Geocentric::WGS84());
        std::vector<double> m(9);
        for (size_t i = 0; i < n; i++) {
            double *o = enu + 3 * i;
            if (rot) {
                lc.Forward(p[i].lat, p[i].lon, p[i].h, o[0], o[1], o[2], m);
                for (int k = 0; k < 9; k++) rot[9 * i + k] = m[k];
            } else {
                lc.Forward(p[i].lat, p[i].lon, p[i].h, o[0], o[1], o[2]);
            }
        }
        return HS_OK;
    } catch (const std::bad_alloc &) {
        return hs_fail(err, HS_ERR_NOMEM, "out of memory in GeographicLib");
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INPUT, "GeographicLib: %s", e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "GeographicLib: unknown exception");
    }
}

extern "C" hs_status hs_geo_metres_per_degree(hs_geo_pos p, double *per_lat, double *per_lon,
                                              hs_err *err) {
    hs_status st = check_pos(p, "metres per degree", err);
    if (st != HS_OK) return st;
    try {
        // Meridional radius M and prime-vertical radius N of WGS84 at lat.
        const double a = GeographicLib::Constants::WGS84_a();
        const double f = GeographicLib::Constants::WGS84_f();
        const double e2 = f * (2 - f);
        const double deg = GeographicLib::Math::pi() / 180.0;
        const double phi = p.lat * deg;
        const double s = std::sin(phi), w = std::sqrt(1 - e2 * s * s);
        const double Mr = a * (1 - e2) / (w * w * w), Nr = a / w;
        *per_lat = (Mr + p.h) * deg;
        *per_lon = (Nr + p.h) * std::cos(phi) * deg;
        return HS_OK;
    } catch (const std::exception &e) {
        return hs_fail(err, HS_ERR_INPUT, "GeographicLib: %s", e.what());
    } catch (...) {
        return hs_fail(err, HS_ERR_INTERNAL, "GeographicLib: unknown exception");
    }
}
