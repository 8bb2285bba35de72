#pragma once
// Light sampling: emissive triangles chosen in proportion to their power, then a uniform point
// on the chosen one (emission is one-sided, along the winding normal); the environment,
// uniform over the sphere when constant, else texel by texel in proportion to luminance times
// solid angle; and delta lights (point, spot, directional), one chosen uniformly. Each kind
// the scene has is chosen with the same probability: 1/2 with two kinds, 1/3 with three.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include <glm/geometric.hpp>

#include "environment.hpp"
#include "math.hpp"
#include "scene.hpp"

namespace pt {

/// A point drawn on an area light.
struct LightPoint {
    glm::vec3 position;
    glm::vec3 normal;
    Colour emission;
    float pdf_area; ///< with respect to area on the light, among area lights
};

/// A light sample as the point it lights sees it.
struct LightSample {
    glm::vec3 direction; ///< unit, towards the light
    float distance;      ///< to the light's point; infinity for the environment, directional light
    glm::vec3 position;  ///< on an area light, or a point or spot light (the shadow ray's far end)
    glm::vec3 normal;    ///< an area light's; zero for the others
    /// Radiance; from a delta light, the irradiance on a surface facing it.
    Colour emission;
    /// With respect to solid angle, the choice of light included; from a delta light, the
    /// probability of its choice alone. 0: no sample.
    float pdf;
    /// From a delta light: no other technique can find it, so its MIS weight is 1.
    bool delta = false;
};

/// The environment's directions: the sampling half of an Environment, which it refers to and
/// must not outlive (as a LightSampler must not outlive its scene).
class EnvironmentSampler {
  public:
    explicit EnvironmentSampler(const Environment& environment) : environment_(&environment) {
        const Image& image = environment.image;
        if (image.pixels.empty()) {
            return;
        }
        const auto w = std::size_t(image.width);
        const auto h = std::size_t(image.height);
        // Row y's texels cover sin(theta) of solid angle per unit of (u, v), theta at its middle.
        rows_.assign(h + 1, 0.0);
        columns_.assign(h * (w + 1), 0.0);
        for (std::size_t y = 0; y < h; ++y) {
            const double sin_theta = std::sin(pi * (double(y) + 0.5) / double(h));
            double* row = &columns_[y * (w + 1)];
            for (std::size_t x = 0; x < w; ++x) {
                row[x + 1] = row[x] + luminance(image.pixels[y * w + x]) * sin_theta;
            }
            rows_[y + 1] = rows_[y] + row[w];
            if (row[w] > 0.0) {
                for (std::size_t x = 1; x <= w; ++x) {
                    row[x] /= row[w];
                }
            }
        }
        if (rows_[h] > 0.0) {
            for (double& r : rows_) {
                r /= rows_[h];
            }
        }
    }

    /// A direction (world), the radiance from it and its solid-angle pdf (0: none drawn).
    [[nodiscard]] LightSample sample(glm::vec2 u) const {
        const Environment& env = *environment_;
        LightSample s{{}, std::numeric_limits<float>::infinity(), {}, {}, {}, 0.0f};
        if (env.image.pixels.empty()) {
            const float z = 1.0f - 2.0f * u.x;
            const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
            const float phi = 2.0f * pi * u.y;
            s.direction = {r * std::cos(phi), r * std::sin(phi), z};
            s.emission = env.radiance;
            s.pdf = 1.0f / (4.0f * pi);
            return s;
        }
        if (!(rows_.back() > 0.0)) {
            return s; // a black image
        }
        const auto w = std::size_t(env.image.width);
        const auto [y, v] = pick(rows_.data(), rows_.size() - 1, u.y);
        const auto [x, uu] = pick(&columns_[y * (w + 1)], w, u.x);
        const glm::vec2 uv((float(x) + uu) / float(w), (float(y) + v) / float(env.image.height));
        const glm::vec3 local = Environment::direction_of(uv);
        s.direction = glm::normalize(env.to_world * local);
        // The drawn texel's own radiance and density: mapping the direction back could land
        // in a neighbour by rounding.
        s.emission = env.radiance * env.image.pixels[y * w + x];
        s.pdf = pdf_texel(x, y, std::sin(pi * uv.y)); // exact near the poles, unlike from y
        return s;
    }

    /// Density of sample() in the world direction d, with respect to solid angle.
    [[nodiscard]] float pdf(const glm::vec3& d) const {
        if (environment_->image.pixels.empty()) {
            return 1.0f / (4.0f * pi);
        }
        return pdf_local(glm::transpose(environment_->to_world) * d);
    }

  private:
    [[nodiscard]] float pdf_local(const glm::vec3& local) const {
        const auto w = std::size_t(environment_->image.width);
        const std::size_t texel = environment_->texel_of(local);
        return pdf_texel(texel % w, texel / w, std::sqrt(std::max(0.0f, 1.0f - local.y * local.y)));
    }
    [[nodiscard]] float pdf_texel(std::size_t x, std::size_t y, float sin_theta) const {
        const Image& image = environment_->image;
        if (!(rows_.back() > 0.0) || !(sin_theta > 0.0f)) {
            return 0.0f;
        }
        const auto w = std::size_t(image.width);
        const double* row = &columns_[y * (w + 1)];
        const double p = (rows_[y + 1] - rows_[y]) * (row[x + 1] - row[x]);
        // Uniform in (u, v) within the texel; (u, v) spans 2 pi^2 sin(theta) of solid angle.
        return float(p * double(w) * double(image.height) / (2.0 * double(pi) * double(pi))) /
               sin_theta;
    }

    /// The cell [cdf[i], cdf[i + 1]) of a normalised cdf of n cells that u falls in, and u's
    /// place within it; cells of no weight are never picked.
    static std::pair<std::size_t, float> pick(const double* cdf, std::size_t n, float u) {
        const std::size_t i = std::min<std::size_t>(
            std::size_t(std::upper_bound(cdf + 1, cdf + n, double(u)) - (cdf + 1)), n - 1);
        const double width = cdf[i + 1] - cdf[i];
        const float within = width > 0.0 ? float((double(u) - cdf[i]) / width) : 0.5f;
        return {i, std::clamp(within, 0.0f, 0x1.fffffep-1f)};
    }

    const Environment* environment_;
    std::vector<double> rows_;    ///< the cdf over rows, h + 1 entries from 0 to 1
    std::vector<double> columns_; ///< per row, its cdf over columns, w + 1 entries
};

class LightSampler {
  public:
    explicit LightSampler(const Scene& scene)
        : probability_(scene.triangle_count(), 0.0f), environment_(scene.environment) {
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
        const bool area_lights = !emitters_.empty();
        const bool environment = scene.environment.present();
        const bool delta_lights = !scene.delta_lights.empty();
        const int kinds = int(area_lights) + int(environment) + int(delta_lights);
        const float share = kinds > 0 ? 1.0f / float(kinds) : 0.0f;
        area_probability_ = area_lights ? share : 0.0f;
        environment_probability_ = environment ? share : 0.0f;
        delta_probability_ = delta_lights ? share : 0.0f;
    }

    [[nodiscard]] bool empty() const {
        return area_probability_ == 0.0f && environment_probability_ == 0.0f &&
               delta_probability_ == 0.0f;
    }
    /// Emissive triangles.
    [[nodiscard]] std::size_t count() const { return emitters_.size(); }

    /// A light sample for point p, from u_pick (which light) and u (where on it).
    [[nodiscard]] LightSample sample(const Scene& scene, const glm::vec3& p, float u_pick,
                                     glm::vec2 u) const {
        if (u_pick < environment_probability_) {
            LightSample s = environment_.sample(u);
            s.pdf *= environment_probability_;
            return s;
        }
        u_pick -= environment_probability_;
        if (u_pick < delta_probability_) {
            const std::size_t n = scene.delta_lights.size();
            const auto i = std::min(std::size_t(u_pick / delta_probability_ * float(n)), n - 1);
            return delta_sample(scene.delta_lights[i], p, delta_probability_ / float(n));
        }
        u_pick -= delta_probability_;
        if (emitters_.empty()) {
            return {{}, 0.0f, {}, {}, {}, 0.0f}; // only by rounding at the last kind's edge
        }
        const LightPoint light =
            sample_point(scene, std::min(u_pick / area_probability_, 0x1.fffffep-1f), u);
        const glm::vec3 to_light = light.position - p;
        const float distance2 = glm::dot(to_light, to_light);
        const float distance = std::sqrt(distance2);
        const glm::vec3 wi = to_light / distance;
        const float cos_light = -glm::dot(light.normal, wi);
        const float pdf = cos_light > 0.0f ? light.pdf_area * distance2 / cos_light : 0.0f;
        return {wi,           distance,       light.position,
                light.normal, light.emission, pdf * area_probability_};
    }

    /// What a delta light sends to point p: its sample, chosen with `probability`. A spot's
    /// intensity falls off linearly in the angle from its beam to its cutoff, as Mitsuba's.
    [[nodiscard]] static LightSample delta_sample(const DeltaLight& light, const glm::vec3& p,
                                                  float probability) {
        LightSample s{-light.direction,
                      std::numeric_limits<float>::infinity(),
                      light.position,
                      glm::vec3(0.0f),
                      light.intensity,
                      probability,
                      true};
        if (light.kind == DeltaLight::Kind::directional) {
            return s;
        }
        const glm::vec3 to_light = light.position - p;
        const float distance2 = glm::dot(to_light, to_light);
        float falloff = distance2 > 0.0f ? 1.0f : 0.0f;
        s.distance = std::sqrt(distance2);
        s.direction = falloff > 0.0f ? to_light / s.distance : glm::vec3(0.0f, 0.0f, 1.0f);
        if (light.kind == DeltaLight::Kind::spot) {
            const float off_axis =
                std::acos(std::clamp(-glm::dot(s.direction, light.direction), -1.0f, 1.0f));
            falloff *= off_axis <= light.beam ? 1.0f
                       : off_axis >= light.cutoff
                           ? 0.0f
                           : (light.cutoff - off_axis) / (light.cutoff - light.beam);
        }
        if (!(falloff > 0.0f)) {
            s.pdf = 0.0f; // no light arrives: no shadow ray either
            return s;
        }
        s.emission = light.intensity * (falloff / distance2);
        return s;
    }

    /// A uniform point on an area light chosen by power.
    [[nodiscard]] LightPoint sample_point(const Scene& scene, float u_pick, glm::vec2 u) const {
        const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), double(u_pick));
        const std::uint32_t t =
            emitters_[std::min<std::size_t>(std::size_t(it - cdf_.begin()), emitters_.size() - 1)];
        const glm::vec3 a = scene.vertex(t, 0);
        const glm::vec3 b = scene.vertex(t, 1);
        const glm::vec3 c = scene.vertex(t, 2);
        const float root = std::sqrt(u.x);
        const glm::vec3 q = (1.0f - root) * a + root * (1.0f - u.y) * b + root * u.y * c;
        const glm::vec3 n = glm::normalize(glm::cross(b - a, c - a));
        return {q, n, scene.materials[scene.material_of[t]].emission, pdf_area(scene, t)};
    }

    /// Density of sample_point() at a point of triangle t, with respect to area.
    [[nodiscard]] float pdf_area(const Scene& scene, std::uint32_t t) const {
        return probability_[t] > 0.0f ? probability_[t] / area(scene, t) : 0.0f;
    }
    /// Density of sample() reaching triangle t's point at distance d from the point lit, its
    /// normal at cos_light to the sample's direction: solid angle, the choice included.
    [[nodiscard]] float pdf_hit(const Scene& scene, std::uint32_t t, float d,
                                float cos_light) const {
        return pdf_area(scene, t) * d * d / cos_light * area_probability_;
    }
    /// Density of sample() in an escaping world direction: solid angle, the choice included.
    [[nodiscard]] float pdf_environment(const glm::vec3& d) const {
        return environment_probability_ * environment_.pdf(d);
    }

    static float area(const Scene& scene, std::uint32_t t) {
        return 0.5f * glm::length(glm::cross(scene.vertex(t, 1) - scene.vertex(t, 0),
                                             scene.vertex(t, 2) - scene.vertex(t, 0)));
    }

  private:
    std::vector<std::uint32_t> emitters_;
    std::vector<double> cdf_;
    std::vector<float> probability_; ///< per triangle of the scene
    EnvironmentSampler environment_;
    float area_probability_ = 0.0f; ///< the chance of each kind of light
    float environment_probability_ = 0.0f;
    float delta_probability_ = 0.0f;
};

} // namespace pt
