# Test suites. Each module's tests live in tests/<module>.cmake (included
# below), one executable per test file and one add_test per case, named
# module.case. A test program takes the case name as argv[1].
#
# hs_test(<exe> <source> CASES <case>... [LABELS <label>...])
function(hs_test exe src)
  cmake_parse_arguments(T "" "" "CASES;LABELS" ${ARGN})
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE ${HS_TOP_LIB})
  # Tests may include any module's headers (and sources), cli/ included.
  target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(${exe} PROPERTIES LINKER_LANGUAGE CXX)
  target_compile_definitions(${exe} PRIVATE
    HS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    HS_ASSIMP_GLTF2="/usr/share/assimp/models/glTF2"
    HS_HIERSAH_EXE="$<TARGET_FILE:hiersah>")
  foreach(c ${T_CASES})
    add_test(NAME ${exe}.${c} COMMAND ${exe} ${c})
    set_tests_properties(${exe}.${c} PROPERTIES TIMEOUT 600)
    if(T_LABELS)
      set_tests_properties(${exe}.${c} PROPERTIES LABELS "${T_LABELS}")
    endif()
  endforeach()
endfunction()

file(GLOB HS_TEST_CMAKES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${HS_TEST_CMAKES})
  include(${f})
endforeach()
