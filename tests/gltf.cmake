# glTF import/export and the bad-input corpus (tests/test_gltf.c).
hs_test(gltf ${CMAKE_CURRENT_LIST_DIR}/test_gltf.c
  CASES corpus_walk corpus_index_out_of_range corpus_infinites corpus_missing_bin
        corpus_recursive_nodes corpus_incorrect_vertex_arrays corpus_wrong_types
        corpus_schema_failures corpus_no_root_node corpus_draco corpus_gltf1
        corpus_engine corpus_box_textured corpus_cameras corpus_primitive_modes
        corpus_issue_3269
        gen_truncated_glb gen_not_gltf gen_cycle gen_nonfinite gen_accessor_past_buffer
        gen_wrong_types gen_empty_scene gen_non_indexed gen_uint8_indices gen_trs_nodes
        gen_interleaved gen_sparse gen_quantized gen_data_uri gen_data_uri_large gen_missing_image
        gen_instancing gen_camera gen_mutations
        roundtrip_glb roundtrip_gltf roundtrip_shear roundtrip_corpus save_errors large_instanced
        khronos_validator
        hostile_offset_wrap hostile_uri_outside hostile_special_files hostile_declared_sizes
        hostile_instances hostile_cameras hostile_camera_overflow hostile_cli)
# The validator test runs tools/gltf_validate.js from the source tree.
target_compile_definitions(gltf PRIVATE HS_REPO_ROOT="${CMAKE_SOURCE_DIR}")
set_tests_properties(gltf.khronos_validator PROPERTIES SKIP_RETURN_CODE 77)
