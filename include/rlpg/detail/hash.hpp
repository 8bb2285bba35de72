#pragma once
/// @file
/// FNV-1a over 32-bit words: the fingerprints a saved guide carries of its states and, from
/// the renderer, of its scene. Not a cryptographic hash: it tells a damaged or foreign file,
/// not a forged one.

#include <cstdint>
#include <cstring>

#include <glm/vec3.hpp>

namespace rlpg::detail {

class Fnv1a {
  public:
    void add(std::uint32_t word) { hash_ = (hash_ ^ word) * 1099511628211ull; }
    /// A vector's floats, bit for bit.
    void add(const glm::vec3& v) {
        for (int axis = 0; axis < 3; ++axis) {
            std::uint32_t bits;
            std::memcpy(&bits, &v[axis], sizeof bits);
            add(bits);
        }
    }
    [[nodiscard]] std::uint64_t value() const { return hash_; }

  private:
    std::uint64_t hash_ = 14695981039346656037ull;
};

} // namespace rlpg::detail
