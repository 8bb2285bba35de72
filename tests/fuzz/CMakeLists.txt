# libFuzzer harnesses over the public API (clang only). Each runs for a bounded time from the
# seed corpus; any input in regressions/<harness>/ is replayed as a test.
set(RLPG_FUZZ_SECONDS 15 CACHE STRING "How long ctest runs each fuzzer")
foreach(harness fuzz_sampler fuzz_guide fuzz_state_index fuzz_patches)
  add_executable(${harness} ${harness}.cpp)
  target_link_libraries(${harness} PRIVATE rlpg::rlpg rlpg_project_options)
  target_compile_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=all)
  target_link_options(${harness} PRIVATE -fsanitize=fuzzer,address,undefined)
  # The fuzzer adds to a copy of the corpus, never to the source tree.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${harness})
  add_test(NAME ${harness}
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
            $<TARGET_FILE:${harness}> -max_total_time=${RLPG_FUZZ_SECONDS} -rss_limit_mb=2048
            -print_final_stats=1 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness})
  set_tests_properties(${harness} PROPERTIES LABELS fuzz
    FIXTURES_REQUIRED ${harness}_corpus)
  add_test(NAME ${harness}_corpus COMMAND ${CMAKE_COMMAND} -E make_directory ${work})
  set_tests_properties(${harness}_corpus PROPERTIES FIXTURES_SETUP ${harness}_corpus LABELS fuzz)
  file(GLOB regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${harness}/*)
  if(regressions)
    add_test(NAME ${harness}_regressions COMMAND $<TARGET_FILE:${harness}> ${regressions})
    set_tests_properties(${harness}_regressions PROPERTIES LABELS fuzz)
  endif()
endforeach()
