hs_test(gen ${CMAKE_CURRENT_LIST_DIR}/test_gen.c
  CASES families_listed bad_input counts_exact deterministic pinned all_valid
        views_see_geometry fanout_bounded courtyard_structure wide_fanout chain_depth
        soup_and_random overlap_siblings hard_numerics occluded city_enu_ecef
        geo_adapter gltf_roundtrip view_fractions memory_lean hier_vs_oracle
        anim_frames)
