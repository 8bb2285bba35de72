find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
add_executable(rlpg-bench bench.cpp)
target_link_libraries(rlpg-bench PRIVATE rlpg::rlpg rlpg_project_options benchmark::benchmark
  Threads::Threads)

if(RLPG_BUILD_TESTS)
  add_test(NAME bench-smoke COMMAND rlpg-bench --benchmark_filter=DirectionMap|CdfSample/32
           --benchmark_min_time=0.01)
  set_tests_properties(bench-smoke PROPERTIES LABELS unit)
endif()
