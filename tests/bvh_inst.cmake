# bvh-instanced (builders/bvh_inst.h) and the hierarchy's instance table:
# instanced scenes against brute force, the walk, built once per distinct
# mesh, the box-inflation negative control, corrupted tables, bad options.
hs_test(test_bvh_inst ${CMAKE_CURRENT_LIST_DIR}/test_bvh_inst.c
  CASES brute far_and_control built_once no_table table_corrupt bad_params)
