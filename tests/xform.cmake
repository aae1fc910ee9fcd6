# Transform maths: TRS round trips, reflections, shears, degenerate
# matrices, quaternions and the Jacobi eigen-solver (tests/test_xform.c).
hs_test(test_xform ${CMAKE_CURRENT_LIST_DIR}/test_xform.c
  CASES trs_roundtrip reflections shears degenerate special quat_from_rot sym_eigen)
