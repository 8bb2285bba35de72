#pragma once
// Turns a fuzzer's bytes into the values the harnesses need. Running out of bytes yields zeros,
// so every input is a valid program.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace rlpg_fuzz {

class Input {
  public:
    Input(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
    [[nodiscard]] bool empty() const { return offset_ >= size_; }

    std::uint8_t byte() { return offset_ < size_ ? data_[offset_++] : 0; }
    /// Any float bit pattern: NaN, infinities, denormals included.
    float raw_float() {
        std::uint32_t bits = 0;
        for (int i = 0; i < 4; ++i) {
            bits = bits << 8 | byte();
        }
        float value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
    }
    /// In [0, 1].
    float unit() { return float(std::uint16_t(byte() << 8 | byte())) / 65535.0f; }
    /// A unit vector from two angles.
    glm::vec3 direction() {
        const float z = 2.0f * unit() - 1.0f;
        const float phi = 6.2831853f * unit();
        const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        return glm::normalize(glm::vec3(r * std::cos(phi), r * std::sin(phi), z));
    }
    glm::vec2 square() {
        const float u = unit();
        return {u, unit()};
    }

  private:
    const std::uint8_t* data_;
    std::size_t size_;
    std::size_t offset_ = 0;
};

/// Fails the run loudly: libFuzzer records the input as a crash.
inline void require(bool condition, const char* what) {
    if (!condition) {
        std::fprintf(stderr, "invariant broken: %s\n", what);
        std::abort();
    }
}

} // namespace rlpg_fuzz
