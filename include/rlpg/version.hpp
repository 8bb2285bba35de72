#pragma once
// The single source of the version: CMake reads these three lines.
#define RLPG_VERSION_MAJOR 0
#define RLPG_VERSION_MINOR 1
#define RLPG_VERSION_PATCH 0

namespace rlpg {
inline constexpr int version_major = RLPG_VERSION_MAJOR;
inline constexpr int version_minor = RLPG_VERSION_MINOR;
inline constexpr int version_patch = RLPG_VERSION_PATCH;
} // namespace rlpg
