#pragma once
// Light from infinitely far away, as Mitsuba's `constant` and `envmap` emitters give it: one
// radiance from every direction, or a latitude-longitude image in Mitsuba's layout (the image's
// top row looks along the local +y, its left edge along -z, u growing towards +x), turned by a
// rotation. The image is piecewise constant over its texels, so that the sampler in lights.hpp
// draws exactly the density it reports.

#include <algorithm>
#include <cmath>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "image.hpp"
#include "math.hpp"

namespace pt {

struct Environment {
    /// The radiance from every direction; with an image, its scale (Mitsuba's `scale`).
    Colour radiance{0.0f};
    Image image;              ///< empty: a constant environment
    glm::mat3 to_world{1.0f}; ///< orthonormal: directions keep their solid angle

    [[nodiscard]] bool present() const { return max_component(radiance) > 0.0f; }

    /// Image coordinates in [0, 1)^2 of a direction in the environment's own frame.
    [[nodiscard]] static glm::vec2 uv_of(const glm::vec3& local) {
        float u = std::atan2(local.x, -local.z) * (0.5f / pi);
        u = u < 0.0f ? u + 1.0f : u;
        return {std::min(u, 0x1.fffffep-1f), std::acos(std::clamp(local.y, -1.0f, 1.0f)) / pi};
    }
    /// The direction of image coordinates, in the environment's own frame; its sin(theta)
    /// is the solid angle's share of a texel's area in (u, v).
    [[nodiscard]] static glm::vec3 direction_of(const glm::vec2& uv) {
        const float theta = pi * uv.y;
        const float phi = 2.0f * pi * uv.x;
        const float s = std::sin(theta);
        return {s * std::sin(phi), std::cos(theta), -s * std::cos(phi)};
    }
    /// The texel a direction of the environment's frame falls in.
    [[nodiscard]] std::size_t texel_of(const glm::vec3& local) const {
        const glm::vec2 uv = uv_of(local);
        const int x = std::min(int(uv.x * float(image.width)), image.width - 1);
        const int y = std::min(int(uv.y * float(image.height)), image.height - 1);
        return std::size_t(y) * std::size_t(image.width) + std::size_t(x);
    }

    /// The radiance arriving from far away along the world direction -direction, that is,
    /// seen by a ray that travels along `direction` and escapes.
    [[nodiscard]] Colour eval(const glm::vec3& direction) const {
        if (image.pixels.empty()) {
            return radiance;
        }
        return radiance * image.pixels[texel_of(glm::transpose(to_world) * direction)];
    }
};

} // namespace pt
