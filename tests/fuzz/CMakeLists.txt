# libFuzzer harnesses over the public API (clang only). Each runs from the seed corpus with a
# fixed seed and number of inputs, so that a local ctest run explores what CI's does; explore with
# RLPG_FUZZ_SEED=0 (random), RLPG_FUZZ_RUNS=-1 and a time limit. Any input in
# regressions/<harness>/ is replayed as a test.
set(RLPG_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed for ctest's runs (0: random)")
set(RLPG_FUZZ_RUNS 100000 CACHE STRING "libFuzzer -runs for ctest's runs (-1: unbounded)")
set(RLPG_FUZZ_SECONDS 0 CACHE STRING "libFuzzer -max_total_time for ctest's runs (0: none)")
foreach(harness fuzz_sampler fuzz_guide fuzz_state_index fuzz_patches fuzz_load fuzz_scene)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE rlpg::rlpg rlpg_project_options)
  target_compile_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=all)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined)
  # The fuzzer adds to a fresh copy of the corpus, never to the source tree.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${harness})
  add_test(NAME ${harness}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
            $<TARGET_FILE:${harness}> -seed=${RLPG_FUZZ_SEED} -runs=${RLPG_FUZZ_RUNS}
            -max_total_time=${RLPG_FUZZ_SECONDS} -rss_limit_mb=2048
            -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness})
  set_tests_properties(${harness} PROPERTIES LABELS fuzz
    FIXTURES_REQUIRED ${harness}_corpus)
  add_test(NAME ${harness}_corpus
    COMMAND ${CMAKE_COMMAND} -Ddir=${work} -P ${CMAKE_CURRENT_SOURCE_DIR}/fresh_dir.cmake)
  set_tests_properties(${harness}_corpus PROPERTIES FIXTURES_SETUP ${harness}_corpus LABELS fuzz)
  file(GLOB regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${harness}/*)
  if(regressions)
    add_test(NAME ${harness}_regressions COMMAND $<TARGET_FILE:${harness}> ${regressions})
    set_tests_properties(${harness}_regressions PROPERTIES LABELS fuzz)
  endif()
endforeach()

# The scene harness builds the path tracer's loaders itself, instrumented (the examples are not
# built in the fuzz preset).
include(${PROJECT_SOURCE_DIR}/cmake/PathtracerDependencies.cmake)
set(pathtracer ${PROJECT_SOURCE_DIR}/examples/pathtracer)
target_sources(fuzz_scene PRIVATE ${pathtracer}/bvh.cpp ${pathtracer}/image.cpp
  ${pathtracer}/meshes.cpp ${pathtracer}/mitsuba.cpp ${pathtracer}/obj.cpp
  ${pathtracer}/scenes.cpp ${pathtracer}/texture.cpp)
target_include_directories(fuzz_scene PRIVATE ${pathtracer} ${RLPG_STB_INCLUDE_DIR})
target_link_libraries(fuzz_scene PRIVATE ${RLPG_PATHTRACER_LIBRARIES})
