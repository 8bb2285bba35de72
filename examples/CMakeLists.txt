add_executable(rlpg-demo demo.cpp)
target_link_libraries(rlpg-demo PRIVATE rlpg::rlpg rlpg_project_options)
find_package(Threads REQUIRED)
target_link_libraries(rlpg-demo PRIVATE Threads::Threads)
