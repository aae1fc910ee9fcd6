cmake_minimum_required(VERSION 3.25)
project(hiersah VERSION 0.1.0 LANGUAGES C CXX)

# Build options -------------------------------------------------------------
option(HS_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(HS_WERROR "Treat warnings as errors" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
# Debug: HS_ASSERT and assert() live; -O1 keeps the suite fast and gcc's
# flow-based warnings (-Wmaybe-uninitialized) on; libstdc++ and glibc
# bounds checks on.
set(CMAKE_C_FLAGS_DEBUG "-O1 -g -D_FORTIFY_SOURCE=2")
set(CMAKE_CXX_FLAGS_DEBUG "-O1 -g -D_FORTIFY_SOURCE=2 -D_GLIBCXX_ASSERTIONS")

# Warnings: the strictest set that gcc 12 and clang 14 both pass on this
# code (README "Warnings" gives the count of every flag tried and left out).
add_compile_options(-Wall -Wextra -Wshadow -Wpointer-arith -Wvla -Wundef -Wformat=2
  -Wmissing-declarations -Wimplicit-fallthrough
  "$<$<COMPILE_LANGUAGE:C>:-Wmissing-prototypes;-Wstrict-prototypes;-Wold-style-definition;-Wnested-externs>"
  "$<$<COMPILE_LANG_AND_ID:C,GNU>:-Wlogical-op;-Wduplicated-cond;-Wduplicated-branches>"
  "$<$<COMPILE_LANG_AND_ID:CXX,GNU>:-Wlogical-op;-Wduplicated-cond;-Wduplicated-branches>"
  "$<$<COMPILE_LANG_AND_ID:C,Clang>:-Wmissing-variable-declarations>")
if(HS_WERROR)
  add_compile_options(-Werror)
endif()
if(HS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer harnesses (tests/fuzz): every file instrumented for coverage,
# ASan and UBSan; the harnesses link libFuzzer's main. A separate build tree.
option(HS_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang only)" OFF)
if(HS_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HS_FUZZ=ON needs clang and clang++ (libFuzzer)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_definitions(HS_VERSION="${PROJECT_VERSION}")

find_package(Threads REQUIRED)
include(cmake/deps.cmake)

# Modules: each directory is one library; files are picked up by glob so that
# adding a source file needs no edit here. Layering:
#   scenes <- builders <- analysis <- proofs_check <- cli
# a module includes only headers of the modules to its left. This is
# enforced, not only written: there is no global include path. Every module
# gets a directory of its own, ${HS_INC}/<module>, that holds one symlink
# <module> -> the source directory, so that "<module>/x.h" resolves there
# and nowhere else. A module's library puts that directory on its PUBLIC
# include path and links the module to its left PUBLIC, so a module sees its
# own headers and those of the modules to its left, never those to its
# right (the layering.* tests compile probes that prove it). Headers of the
# same directory are included by plain name ("kdtree.h").
set(HS_INC ${CMAKE_BINARY_DIR}/hs_include)
function(hs_module_include tgt mod scope)
  if(NOT EXISTS ${HS_INC}/${mod}/${mod})
    file(MAKE_DIRECTORY ${HS_INC}/${mod})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${mod} ${HS_INC}/${mod}/${mod} SYMBOLIC)
  endif()
  target_include_directories(${tgt} ${scope} ${HS_INC}/${mod})
endfunction()

file(GLOB HS_SCENES_SRC CONFIGURE_DEPENDS scenes/*.c scenes/*.cpp)
add_library(hs_scenes STATIC ${HS_SCENES_SRC})
hs_module_include(hs_scenes scenes PUBLIC)
# Third-party libraries are PRIVATE to the module that uses them: the
# modules to its right link them (static libraries) but do not see their
# headers or flags.
target_link_libraries(hs_scenes PRIVATE hs_dep_tinygltf hs_dep_geographiclib PUBLIC Threads::Threads m)

file(GLOB HS_BUILDERS_SRC CONFIGURE_DEPENDS builders/*.c)
if(HS_FUZZ)
  # The exact-arithmetic expansions (straight-line double arithmetic whose
  # comparisons carry no input structure) keep edge coverage but not
  # comparison tracing: traced, they took half of fuzz_kd's time.
  set_source_files_properties(builders/ray_exact.c PROPERTIES COMPILE_OPTIONS
                              -fno-sanitize-coverage=trace-cmp)
endif()
file(GLOB HS_ANALYSIS_SRC CONFIGURE_DEPENDS analysis/*.c)
if(NOT HS_HAVE_EMBREE)
  list(FILTER HS_ANALYSIS_SRC EXCLUDE REGEX "/peer_embree\\.c$")
endif()
file(GLOB HS_PROOFS_SRC CONFIGURE_DEPENDS proofs_check/*.c proofs_check/*.cpp)
file(GLOB HS_CLI_SRC CONFIGURE_DEPENDS cli/*.c)

# Everything above scenes/ is built twice: with the work counters compiled
# in (hiersah: checks, counters, tests) and compiled out (hiersah-lean:
# timings and benchmarks, builders/counters.h). Both must make the same
# trees. hs_module_set(<suffix> <counters 0|1> <exe name>) defines
# hs_builders<suffix>, hs_analysis<suffix>, hs_proofs<suffix> and the exe,
# and sets HS_TOP_LIB<suffix> to the top library for tests and benchmarks.
# HS_ENABLE_COUNTERS is PUBLIC on hs_builders and every link above it is
# PUBLIC, so each module's own sources are compiled with the set's value.
function(hs_module_set sfx counters exe)
  add_library(hs_builders${sfx} STATIC ${HS_BUILDERS_SRC})
  target_compile_definitions(hs_builders${sfx} PUBLIC HS_ENABLE_COUNTERS=${counters})
  hs_module_include(hs_builders${sfx} builders PUBLIC)
  target_link_libraries(hs_builders${sfx} PUBLIC hs_scenes Threads::Threads m)
  if(HS_ANALYSIS_SRC)
    add_library(hs_analysis${sfx} STATIC ${HS_ANALYSIS_SRC})
    set(scope PUBLIC)
    set(private PRIVATE)
  else()
    add_library(hs_analysis${sfx} INTERFACE)
    set(scope INTERFACE)
    set(private INTERFACE)
  endif()
  hs_module_include(hs_analysis${sfx} analysis ${scope})
  target_link_libraries(hs_analysis${sfx} ${scope} hs_builders${sfx} m ${private} hs_dep_png
                        hs_dep_jansson hs_dep_embree)
  # HS_HAVE_EMBREE: 1 when the optional Embree peer is compiled in
  # (cmake/deps.cmake, analysis/peer_embree.h).
  if(HS_HAVE_EMBREE)
    target_compile_definitions(hs_analysis${sfx} ${scope} HS_HAVE_EMBREE=1)
  else()
    target_compile_definitions(hs_analysis${sfx} ${scope} HS_HAVE_EMBREE=0)
  endif()
  set(top hs_analysis${sfx})
  if(HS_PROOFS_SRC)
    add_library(hs_proofs${sfx} STATIC ${HS_PROOFS_SRC})
    hs_module_include(hs_proofs${sfx} proofs_check PUBLIC)
    target_link_libraries(hs_proofs${sfx} PUBLIC hs_analysis${sfx} PRIVATE hs_dep_cgal)
    set(top hs_proofs${sfx})
  endif()
  add_executable(${exe} ${HS_CLI_SRC})
  hs_module_include(${exe} cli PRIVATE)
  target_link_libraries(${exe} PRIVATE ${top})
  # The C++ adapters need the C++ runtime at link time.
  set_target_properties(${exe} PROPERTIES LINKER_LANGUAGE CXX)
  set(HS_TOP_LIB${sfx} ${top} PARENT_SCOPE)
endfunction()

hs_module_set("" 1 hiersah)
hs_module_set("_lean" 0 hiersah-lean)

enable_testing()
include(cmake/layering.cmake)
add_subdirectory(tests)
add_subdirectory(tests/fuzz) # corpus replay always; libFuzzer runs with HS_FUZZ
file(GLOB HS_BENCH_CMAKE CONFIGURE_DEPENDS analysis/bench/CMakeLists.txt)
if(HS_BENCH_CMAKE)
  add_subdirectory(analysis/bench)
endif()
