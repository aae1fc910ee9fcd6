# Every k-d builder, eager and lazy, on generated families and a real glTF
# scene: validator, first hits against brute force, repeatable counters.
hs_test(kd_families ${CMAKE_CURRENT_LIST_DIR}/test_kd_families.c
  CASES courtyard conference city forest hard random engine)
