cmake_minimum_required(VERSION 3.20)

# The version lives in one place: include/rlpg/version.hpp.
file(STRINGS include/rlpg/version.hpp rlpg_version_lines REGEX "#define RLPG_VERSION_")
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "RLPG_VERSION_${part} ([0-9]+)" _ "${rlpg_version_lines}")
  set(rlpg_version_${part} ${CMAKE_MATCH_1})
endforeach()

project(rlpg
  VERSION ${rlpg_version_MAJOR}.${rlpg_version_MINOR}.${rlpg_version_PATCH}
  DESCRIPTION "Path guiding by reinforcement learning, header-only"
  LANGUAGES CXX)

if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(rlpg_top_level ON)
else()
  set(rlpg_top_level OFF)
endif()

option(RLPG_BUILD_TESTS "Build rlpg's tests" ${rlpg_top_level})
option(RLPG_BUILD_EXAMPLES "Build rlpg's examples" ${rlpg_top_level})
option(RLPG_BUILD_BENCHMARKS "Build rlpg's benchmarks (needs Google Benchmark)" OFF)
option(RLPG_BUILD_FUZZERS "Build rlpg's libFuzzer harnesses (needs clang)" OFF)
option(RLPG_INSTALL "Generate rlpg's install rules" ${rlpg_top_level})
set(RLPG_SANITIZE "" CACHE STRING "Sanitizers for rlpg's own targets: address,undefined or thread")

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(glm CONFIG REQUIRED)
find_package(nanoflann REQUIRED)

add_library(rlpg INTERFACE)
add_library(rlpg::rlpg ALIAS rlpg)
target_include_directories(rlpg INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rlpg INTERFACE glm::glm nanoflann::nanoflann)
target_compile_features(rlpg INTERFACE cxx_std_17)

# Warnings and sanitizers for our own targets only; consumers get neither.
add_library(rlpg_project_options INTERFACE)
target_compile_options(rlpg_project_options INTERFACE
  -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion)
if(RLPG_SANITIZE)
  target_compile_options(rlpg_project_options INTERFACE
    -fsanitize=${RLPG_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(rlpg_project_options INTERFACE -fsanitize=${RLPG_SANITIZE})
endif()

if(RLPG_INSTALL)
  include(CMakePackageConfigHelpers)
  install(DIRECTORY include/rlpg DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS rlpg EXPORT rlpgTargets)
  set(rlpg_cmake_dir ${CMAKE_INSTALL_DATADIR}/cmake/rlpg)
  install(EXPORT rlpgTargets NAMESPACE rlpg:: DESTINATION ${rlpg_cmake_dir})
  configure_package_config_file(cmake/rlpgConfig.cmake.in
    ${PROJECT_BINARY_DIR}/rlpgConfig.cmake INSTALL_DESTINATION ${rlpg_cmake_dir})
  # Header-only: any architecture may use it.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/rlpgConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES
    ${PROJECT_BINARY_DIR}/rlpgConfig.cmake
    ${PROJECT_BINARY_DIR}/rlpgConfigVersion.cmake
    cmake/Findnanoflann.cmake
    DESTINATION ${rlpg_cmake_dir})
endif()

if(RLPG_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(RLPG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RLPG_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(RLPG_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()

