#pragma once
// Small numeric pieces the tracer shares: rays, colours, random numbers, warps.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace pt {

using Colour = glm::vec3;
inline constexpr float pi = 3.14159265358979323846f;

struct Ray {
    glm::vec3 origin;
    glm::vec3 direction;
};

[[nodiscard]] inline float luminance(const Colour& c) {
    return 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
}
[[nodiscard]] inline float max_component(const Colour& c) {
    return std::max(c.r, std::max(c.g, c.b));
}
/// Every channel finite and at least 0 (which NaN is not), as radiance must be.
[[nodiscard]] inline bool finite_non_negative(const Colour& c) {
    return c.r >= 0.0f && c.g >= 0.0f && c.b >= 0.0f && std::isfinite(max_component(c));
}

/// An axis-aligned box, empty until it grows.
struct Bounds {
    glm::vec3 lo{std::numeric_limits<float>::infinity()};
    glm::vec3 hi{-std::numeric_limits<float>::infinity()};
    void grow(const glm::vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    void grow(const Bounds& b) {
        lo = glm::min(lo, b.lo);
        hi = glm::max(hi, b.hi);
    }
    [[nodiscard]] float diagonal() const { return glm::length(hi - lo); }
    [[nodiscard]] float area() const {
        const glm::vec3 d = hi - lo;
        return d.x < 0.0f ? 0.0f : 2.0f * (d.x * d.y + d.y * d.z + d.z * d.x);
    }
};

/// PCG32 (O'Neill): small state, good statistics, one stream per pixel and pass.
class Rng {
  public:
    explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) : increment_(stream << 1 | 1) {
        next();
        state_ += seed;
        next();
    }
    std::uint32_t next() {
        const std::uint64_t old = state_;
        state_ = old * 6364136223846793005ull + increment_;
        const auto xorshifted = std::uint32_t(((old >> 18) ^ old) >> 27);
        const auto rotation = std::uint32_t(old >> 59);
        return (xorshifted >> rotation) | (xorshifted << ((32 - rotation) & 31));
    }
    /// Uniform in [0, 1).
    float uniform() { return float(next() >> 8) * 0x1.0p-24f; }
    glm::vec2 uniform2() {
        const float u = uniform();
        return {u, uniform()};
    }

  private:
    std::uint64_t state_ = 0;
    std::uint64_t increment_;
};

/// A 64-bit mix (SplitMix64's finalizer), to derive independent seeds.
[[nodiscard]] inline std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// Cosine-weighted direction about +z, by Malley's method; pdf = z / pi.
[[nodiscard]] inline glm::vec3 cosine_hemisphere(const glm::vec2& u) {
    const float r = std::sqrt(u.x);
    const float phi = 2.0f * pi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u.x))};
}

/// Power heuristic (beta = 2) weight of the strategy with pdf a against one with pdf b.
[[nodiscard]] inline float power_heuristic(float a, float b) {
    const float a2 = a * a;
    const float b2 = b * b;
    return a2 + b2 > 0.0f ? a2 / (a2 + b2) : 0.0f;
}

} // namespace pt
