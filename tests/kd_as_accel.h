/* tests/kd_as_accel.h: a k-d tree of a test (built by hs_kd_build, by the
 * reference builder of refbuild.h or by hand) seen through hs_accel, as
 * the view tracer (builders/view_trace.h), the metrics and the checks take
 * it. TA(t) is a borrowed view (hs_accel_borrow_kd: no allocation, not to
 * be freed) that lives to the end of the enclosing block. Tests and the
 * bench programs in analysis/bench only. */
#ifndef HS_TEST_KD_AS_ACCEL_H
#define HS_TEST_KD_AS_ACCEL_H

#include "builders/accel.h"
#include "builders/kdtree.h"

static inline hs_accel *ta_borrow(hs_kd_tree *t, hs_accel *a) {
    hs_accel_borrow_kd(t, a);
    return a;
}
#define TA(t) ta_borrow((t), &(hs_accel){0})

#endif
