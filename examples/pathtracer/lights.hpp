#pragma once
// Area lights: emissive triangles chosen in proportion to their power, then a uniform point on
// the chosen one. Emission is one-sided, along the triangle's winding normal.

#include <algorithm>
#include <cstdint>
#include <vector>

#include <glm/geometric.hpp>

#include "math.hpp"
#include "scene.hpp"

namespace pt {

struct LightSample {
    glm::vec3 position;
    glm::vec3 normal;
    Colour emission;
    float pdf_area; ///< with respect to area on the light
};

class LightSampler {
  public:
    explicit LightSampler(const Scene& scene) : probability_(scene.triangle_count(), 0.0f) {
        double total = 0.0;
        std::vector<double> powers;
        for (std::uint32_t t = 0; t < scene.triangle_count(); ++t) {
            const Colour& e = scene.materials[scene.material_of[t]].emission;
            const float power = luminance(e) * area(scene, t);
            if (power > 0.0f) {
                emitters_.push_back(t);
                powers.push_back(power);
                total += power;
            }
        }
        double running = 0.0;
        for (std::size_t i = 0; i < emitters_.size(); ++i) {
            probability_[emitters_[i]] = float(powers[i] / total);
            cdf_.push_back((running += powers[i]) / total);
        }
    }

    [[nodiscard]] bool empty() const { return emitters_.empty(); }
    [[nodiscard]] std::size_t count() const { return emitters_.size(); }

    [[nodiscard]] LightSample sample(const Scene& scene, float u_pick, glm::vec2 u) const {
        const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), double(u_pick));
        const std::uint32_t t =
            emitters_[std::min<std::size_t>(std::size_t(it - cdf_.begin()), emitters_.size() - 1)];
        const glm::vec3 a = scene.vertex(t, 0);
        const glm::vec3 b = scene.vertex(t, 1);
        const glm::vec3 c = scene.vertex(t, 2);
        const float root = std::sqrt(u.x);
        const glm::vec3 p = (1.0f - root) * a + root * (1.0f - u.y) * b + root * u.y * c;
        const glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
        return {p, n, scene.materials[scene.material_of[t]].emission, pdf_area(scene, t)};
    }

    /// Density of sample() at a point of triangle t, with respect to area.
    [[nodiscard]] float pdf_area(const Scene& scene, std::uint32_t t) const {
        return probability_[t] > 0.0f ? probability_[t] / area(scene, t) : 0.0f;
    }

    static float area(const Scene& scene, std::uint32_t t) {
        return 0.5f * glm::length(glm::cross(scene.vertex(t, 1) - scene.vertex(t, 0),
                                             scene.vertex(t, 2) - scene.vertex(t, 0)));
    }

  private:
    std::vector<std::uint32_t> emitters_;
    std::vector<double> cdf_;
    std::vector<float> probability_; ///< per triangle of the scene
};

} // namespace pt
