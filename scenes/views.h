/* scenes/views.h: views made from a bounding box, for scenes that have no
 * cameras (a glTF file without them) and for tests.
 *
 * hs_view_from_bounds makes "near" or "far": both look at the centre of b
 * from the +x +y +z octant, slightly raised (direction (0.6, 0.5, 0.62)
 * from the centre), up +y, fov_y 45 degrees, aspect from the image; "far"
 * stands 1.6 box diagonals away and sees the whole box, "near" 0.4
 * diagonals away (a quarter of far's distance). A box of zero diagonal
 * counts as diagonal 1.
 * Ownership: the view's name points at a static string; nothing is
 * allocated. Thread-safety: reentrant. Complexity: O(1). */
#ifndef HS_VIEWS_H
#define HS_VIEWS_H

#include "base.h"
#include "scene.h"

#ifdef __cplusplus
extern "C" {
#endif

/* far = 1: the far view, 0: the near view. Returns 0 (and leaves v
 * untouched) when b is empty. */
int hs_view_from_bounds(hs_aabb b, int far, hs_view *v);

#ifdef __cplusplus
}
#endif
#endif
