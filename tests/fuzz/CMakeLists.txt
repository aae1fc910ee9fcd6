# Fuzzing (tests/fuzz). Two harnesses, each built twice:
#  - replay_<name>: the harness with a plain main (driver.c) in every build
#    tree, run by ctest over the seed corpus and the regression inputs
#    (fuzz.replay_<name>, part of the ordinary suite and ./test.sh);
#  - fuzz_<name>: the libFuzzer binary, only with -DHS_FUZZ=ON (clang),
#    run by ctest for HS_FUZZ_SECONDS under the label `fuzz`
#    (ctest -L fuzz; ./test.sh never configures HS_FUZZ, so never runs it).
# Inputs: corpus/<name>/ (seeds, tests/fuzz/make_corpus.sh) and
# regress/<name>/ (inputs that once broke an oracle). New inputs found by a
# run go to the build tree (work-<name>/), crashes to artifacts/.
set(HS_FUZZ_SECONDS 60 CACHE STRING "Seconds per harness for the fuzz-labelled tests")
set(fz ${CMAKE_CURRENT_SOURCE_DIR})

function(hs_fuzz_harness name maxlen)
  set(inputs ${fz}/corpus/${name} ${fz}/regress/${name})
  add_executable(replay_${name} ${fz}/fuzz_${name}.c ${fz}/driver.c)
  target_link_libraries(replay_${name} PRIVATE hs_builders)
  set_target_properties(replay_${name} PROPERTIES LINKER_LANGUAGE CXX)
  add_test(NAME fuzz.replay_${name} COMMAND replay_${name} ${inputs})
  # fuzz_kd replays every input through every registered builder (a new
  # builder shifts the one-builder-per-input choice of fuzzing runs).
  set_tests_properties(fuzz.replay_${name} PROPERTIES TIMEOUT 600 ENVIRONMENT HS_FUZZ_ALL_BUILDERS=1)
  if(HS_FUZZ)
    add_executable(fuzz_${name} ${fz}/fuzz_${name}.c)
    target_link_libraries(fuzz_${name} PRIVATE hs_builders)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES LINKER_LANGUAGE CXX)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/work-${name})
    set(art ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
    set(dict "")
    if(EXISTS ${fz}/${name}.dict)
      set(dict -dict=${fz}/${name}.dict)
    endif()
    add_test(NAME fuzz.${name}
      COMMAND sh -c "mkdir -p '${work}' '${art}' && exec \"$0\" \"$@\"" $<TARGET_FILE:fuzz_${name}>
              -max_total_time=${HS_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
              -max_len=${maxlen} -print_final_stats=1 -artifact_prefix=${art}/${name}- ${dict}
              ${work} ${inputs})
    math(EXPR limit "${HS_FUZZ_SECONDS} + 300")
    set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${limit})
  endif()
endfunction()

hs_fuzz_harness(gltf 65536)
hs_fuzz_harness(kd 4096)
