# The BVH builders (builders/bvh.h): bvh-sweep, bvh-binned, bvh-hier over
# every generated family, eager and lazy, against brute force; quality,
# determinism, corrupted trees, the hierarchy builder's cut.
hs_test(test_bvh ${CMAKE_CURRENT_LIST_DIR}/test_bvh.c
  CASES courtyard conference city forest soup random chain wide overlap hard quality corrupt metrics threads lazy_work
        hier_cut bad_params)
