/* scenes/views.c: views made from bounds (see views.h). */
#include "views.h"

#include <math.h>
#include <string.h>

int hs_view_from_bounds(hs_aabb b, int far, hs_view *v) {
    if (hs_aabb_is_empty(b)) return 0;
    double c[3] = {0.5 * ((double)b.lo.x + b.hi.x), 0.5 * ((double)b.lo.y + b.hi.y),
                   0.5 * ((double)b.lo.z + b.hi.z)};
    double d[3] = {(double)b.hi.x - b.lo.x, (double)b.hi.y - b.lo.y, (double)b.hi.z - b.lo.z};
    double diag = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (diag == 0) diag = 1;
    /* From the +x +y +z octant, slightly raised; far sees it all. */
    double dir[3] = {0.6, 0.5, 0.62}, dist = far ? 1.6 * diag : 0.4 * diag;
    memset(v, 0, sizeof *v);
    v->name = (char *)(far ? "far" : "near");
    for (int k = 0; k < 3; k++) {
        v->eye[k] = c[k] + dir[k] * dist;
        v->target[k] = c[k];
    }
    v->up[1] = 1;
    v->fov_y = 45;
    return 1;
}
