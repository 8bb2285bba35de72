# Finds nanoflann as the target nanoflann::nanoflann: through its own CMake package where it
# ships one (upstream installs, vcpkg), else by its header alone (Debian's libnanoflann-dev).
include(FindPackageHandleStandardArgs)

find_package(nanoflann CONFIG QUIET NO_MODULE)
if(nanoflann_FOUND AND TARGET nanoflann::nanoflann)
  find_package_handle_standard_args(nanoflann CONFIG_MODE)
  return()
endif()

find_path(nanoflann_INCLUDE_DIR nanoflann.hpp)
if(nanoflann_INCLUDE_DIR)
  file(STRINGS ${nanoflann_INCLUDE_DIR}/nanoflann.hpp _nanoflann_version_line
    REGEX "#define NANOFLANN_VERSION 0x")
  string(REGEX MATCH "0x([0-9A-Fa-f]+)" _ "${_nanoflann_version_line}")
  set(_hex ${CMAKE_MATCH_1})
  # 0x142 is 1.4.2; 0x010C01 is 1.12.1.
  string(LENGTH "${_hex}" _length)
  if(_length EQUAL 3)
    string(SUBSTRING ${_hex} 0 1 _major)
    string(SUBSTRING ${_hex} 1 1 _minor)
    string(SUBSTRING ${_hex} 2 1 _patch)
  else()
    math(EXPR _offset "${_length} - 4")
    string(SUBSTRING ${_hex} 0 ${_offset} _major)
    string(SUBSTRING ${_hex} ${_offset} 2 _minor)
    math(EXPR _offset "${_offset} + 2")
    string(SUBSTRING ${_hex} ${_offset} 2 _patch)
  endif()
  math(EXPR _major "0x${_major}")
  math(EXPR _minor "0x${_minor}")
  math(EXPR _patch "0x${_patch}")
  set(nanoflann_VERSION ${_major}.${_minor}.${_patch})
endif()

find_package_handle_standard_args(nanoflann
  REQUIRED_VARS nanoflann_INCLUDE_DIR VERSION_VAR nanoflann_VERSION)

if(nanoflann_FOUND AND NOT TARGET nanoflann::nanoflann)
  add_library(nanoflann::nanoflann INTERFACE IMPORTED)
  set_target_properties(nanoflann::nanoflann PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES ${nanoflann_INCLUDE_DIR})
endif()
mark_as_advanced(nanoflann_INCLUDE_DIR)
