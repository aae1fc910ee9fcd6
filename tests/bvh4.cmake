# The 4-wide BVH bvh4-binned (builders/bvh4.c, the collapse of bvh-binned):
# structure, the binary tree's leaves kept, counters, and hits equal to the
# binary tree's and brute force on every family and on hard cases.
hs_test(test_bvh4 ${CMAKE_CURRENT_LIST_DIR}/test_bvh4.c
  CASES courtyard conference city forest soup random chain wide overlap hard_family hard overflow tiny
        corrupt bad_params)
