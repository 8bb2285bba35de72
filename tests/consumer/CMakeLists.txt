# A renderer taking rlpg in one of three ways, chosen by RLPG_CONSUME.
cmake_minimum_required(VERSION 3.20)
project(rlpg_consumer LANGUAGES CXX)

if(RLPG_CONSUME STREQUAL "find_package")
  find_package(rlpg 0.1 REQUIRED CONFIG)
elseif(RLPG_CONSUME STREQUAL "add_subdirectory")
  add_subdirectory(${RLPG_SOURCE_DIR} rlpg)
elseif(RLPG_CONSUME STREQUAL "fetch_content")
  include(FetchContent)
  FetchContent_Declare(rlpg SOURCE_DIR ${RLPG_SOURCE_DIR})
  FetchContent_MakeAvailable(rlpg)
else()
  message(FATAL_ERROR "RLPG_CONSUME must be find_package, add_subdirectory or fetch_content")
endif()

if(TARGET rlpg-tests)
  message(FATAL_ERROR "rlpg built its tests as a subproject; they must be off by default")
endif()

add_executable(rlpg-consumer main.cpp)
target_link_libraries(rlpg-consumer PRIVATE rlpg::rlpg)
