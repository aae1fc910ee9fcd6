# Required Debian packages. Each is wrapped in an INTERFACE target so that
# only the module that may use it links it, PRIVATE (layering: CMakeLists.txt).
find_package(PkgConfig REQUIRED)

pkg_check_modules(TINYGLTF QUIET tinygltf)
find_path(TINYGLTF_HEADER tiny_gltf.h)
if(NOT TINYGLTF_FOUND OR NOT TINYGLTF_HEADER)
  message(FATAL_ERROR "tinygltf not found: install the Debian package libtinygltf-dev "
                      "(apt-get install libtinygltf-dev), or run ./test.sh which installs it")
endif()
add_library(hs_dep_tinygltf INTERFACE)
target_include_directories(hs_dep_tinygltf INTERFACE ${TINYGLTF_INCLUDE_DIRS})
target_link_libraries(hs_dep_tinygltf INTERFACE ${TINYGLTF_LINK_LIBRARIES})
find_path(NLOHMANN_JSON_HEADER nlohmann/json.hpp)
if(NOT NLOHMANN_JSON_HEADER)
  message(FATAL_ERROR "nlohmann/json.hpp not found (tinygltf needs it): install nlohmann-json3-dev")
endif()

pkg_check_modules(GEOGRAPHICLIB QUIET geographiclib)
if(NOT GEOGRAPHICLIB_FOUND)
  message(FATAL_ERROR "GeographicLib not found: install the Debian package libgeographiclib-dev")
endif()
add_library(hs_dep_geographiclib INTERFACE)
target_include_directories(hs_dep_geographiclib INTERFACE ${GEOGRAPHICLIB_INCLUDE_DIRS})
target_link_libraries(hs_dep_geographiclib INTERFACE ${GEOGRAPHICLIB_LINK_LIBRARIES})

find_path(CGAL_HEADER CGAL/Exact_predicates_exact_constructions_kernel.h)
find_library(GMP_LIB gmp)
find_library(MPFR_LIB mpfr)
if(NOT CGAL_HEADER OR NOT GMP_LIB OR NOT MPFR_LIB)
  message(FATAL_ERROR "CGAL not found: install the Debian package libcgal-dev "
                      "(it brings libgmp-dev and libmpfr-dev)")
endif()
add_library(hs_dep_cgal INTERFACE)
target_include_directories(hs_dep_cgal INTERFACE ${CGAL_HEADER})
target_compile_options(hs_dep_cgal INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-frounding-math>)
target_link_libraries(hs_dep_cgal INTERFACE ${MPFR_LIB} ${GMP_LIB})

find_package(PNG)
if(NOT PNG_FOUND)
  message(FATAL_ERROR "libpng not found: install the Debian package libpng-dev")
endif()
add_library(hs_dep_png INTERFACE)
target_link_libraries(hs_dep_png INTERFACE PNG::PNG)

# Optional peer for side-by-side benchmarks only (`hiersah bench --peer
# embree`, analysis/peer_embree.c): Embree 3 (libembree-dev), found by its
# CMake package or, failing that, by library and header. Nothing needs it:
# without it analysis/peer_embree.c is left out and HS_HAVE_EMBREE is 0.
# -DHS_WITH_EMBREE=OFF leaves it out even when it is installed.
option(HS_WITH_EMBREE "Compile in the optional Embree peer when it is installed" ON)
add_library(hs_dep_embree INTERFACE)
if(HS_WITH_EMBREE)
  find_package(embree 3 QUIET)
endif()
if(NOT HS_WITH_EMBREE)
  set(HS_HAVE_EMBREE OFF)
  message(STATUS "Embree peer left out (HS_WITH_EMBREE=OFF)")
elseif(embree_FOUND AND TARGET embree)
  set(HS_HAVE_EMBREE ON)
  target_link_libraries(hs_dep_embree INTERFACE embree)
  message(STATUS "Embree ${embree_VERSION} found: `hiersah bench --peer embree` compares against it")
else()
  find_library(EMBREE_LIB embree3)
  find_path(EMBREE_HEADER embree3/rtcore.h)
  if(EMBREE_LIB AND EMBREE_HEADER)
    set(HS_HAVE_EMBREE ON)
    target_include_directories(hs_dep_embree INTERFACE ${EMBREE_HEADER})
    target_link_libraries(hs_dep_embree INTERFACE ${EMBREE_LIB})
    message(STATUS "Embree 3 found (${EMBREE_LIB}): `hiersah bench --peer embree` compares against it")
  else()
    set(HS_HAVE_EMBREE OFF)
    message(STATUS "Embree 3 not found: `hiersah bench --peer embree` is off "
                   "(apt-get install libembree-dev, then reconfigure)")
  endif()
endif()

# JSON parsing of record files (analysis/jsonl_in.c, analysis/report.c):
# a well-kept parser instead of hand-written parsing.
pkg_check_modules(JANSSON QUIET jansson)
if(NOT JANSSON_FOUND)
  message(FATAL_ERROR "jansson not found: install the Debian package libjansson-dev")
endif()
add_library(hs_dep_jansson INTERFACE)
target_include_directories(hs_dep_jansson INTERFACE ${JANSSON_INCLUDE_DIRS})
target_link_libraries(hs_dep_jansson INTERFACE ${JANSSON_LINK_LIBRARIES})
