#pragma once
/// @file
/// The learning rule: what a path segment x -> y teaches the entry Q(x, w).
///
/// Expected SARSA (the paper's rendering-equation form):
///   Q(x, w) <- (1 - a) Q(x, w) + a (Le(y, -w) + (2 pi / n) sum_k f_s(w_k, y, -w) cos_k Q(y, w_k))
/// Max rule (the paper's pseudo code):
///   Q(x, w) <- (1 - a) Q(x, w) + a (Le(y, -w) + attenuation * max_k Q(y, w_k))
/// The functions here compute the bounce term from a row of Q(y, .); the table applies the
/// rate. Values are scalar radiance: PathLearner carries a path's colour to the end and reduces
/// the whole target once, by GuideSettings::reduction.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include <glm/vec3.hpp>

#include "rlpg/detail/sum.hpp"
#include "rlpg/frame.hpp"
#include "rlpg/patches.hpp"

namespace rlpg {

enum class UpdateRule { expected_sarsa, max };

/// How an RGB value becomes the scalar a table holds: `luminance` (Rec. 709 weights, what the
/// eye sees of the noise), the `mean` of the channels, or their `max` (no colour of light is
/// undervalued, at the price of steering towards saturated light that looks dim).
enum class ColourReduction { luminance, mean, max };

/// A grey value reduces to itself, exactly.
[[nodiscard]] inline float reduce(const glm::vec3& rgb, ColourReduction how) {
    if (rgb.r == rgb.g && rgb.g == rgb.b) {
        return rgb.r;
    }
    switch (how) {
    case ColourReduction::mean:
        return (rgb.r + rgb.g + rgb.b) * (1.0f / 3.0f);
    case ColourReduction::max:
        return std::max(rgb.r, std::max(rgb.g, rgb.b));
    case ColourReduction::luminance:
        break;
    }
    return 0.2126f * rgb.r + 0.7152f * rgb.g + 0.0722f * rgb.b;
}

/// What Q(x, w) learns. `all`: the radiance arriving at x along w. `unsampled`: all but what
/// x's own light sample can find (the emission reached before any pass-through vertex), with
/// the next guided vertex's light sample in its place. `mis_weighted`: what a direction
/// brings beside light sampling, both by their MIS weights. The last two are for renderers
/// that sample lights at guided vertices (docs/design.md, What a path teaches).
enum class LearnedRadiance { all, unsampled, mis_weighted };

enum class TargetStatus { accepted, clamped, rejected };

struct ScreenedTarget {
    float value;
    TargetStatus status;
};

/// NaN, infinite and negative targets are rejected; finite targets above `max_target` are
/// clamped to it (a firefly must not own a row).
[[nodiscard]] inline ScreenedTarget screen_target(float target, float max_target) {
    if (!(target >= 0.0f) || !std::isfinite(target)) {
        return {0.0f, TargetStatus::rejected};
    }
    if (target > max_target) {
        return {max_target, TargetStatus::clamped};
    }
    return {target, TargetStatus::accepted};
}

namespace detail {
/// scale times the mean of max(0, cos) over each patch (z is uniform inside a patch).
template <class Patches>
constexpr std::array<float, Patches::count> scaled_mean_cosines(double scale) {
    std::array<float, Patches::count> values{};
    for (unsigned k = 0; k < Patches::count; ++k) {
        values[k] = float(scale * Patches::mean_positive_cos(k));
    }
    return values;
}

/// Entries up to the float maximum can integrate to more than it: saturate rather than let an
/// infinite bounce term reach a snapshot. NaN (from a caller's BSDF) passes through, and the
/// target it makes is rejected.
[[nodiscard]] inline float saturate_sum(float sum) {
    return std::min(sum, std::numeric_limits<float>::max());
}
[[nodiscard]] inline glm::vec3 saturate_sum(const glm::vec3& sum) {
    return glm::vec3(saturate_sum(sum.r), saturate_sum(sum.g), saturate_sum(sum.b));
}
} // namespace detail

/// Mean of max(0, cos) over each patch, in [0, 1]: the weight of a patch in a product with a
/// Lambertian BSDF, since all patches have the same solid angle.
template <class Patches>
inline constexpr auto mean_cosines = detail::scaled_mean_cosines<Patches>(1.0);

/// Per-patch weights of the reflection integral: solid angle times the mean of max(0, cos)
/// over the patch, so that sum_k weight_k q_k = integral of cos+ Q over the domain.
template <class Patches>
inline constexpr auto cosine_weights = detail::scaled_mean_cosines<Patches>(Patches::solid_angle);

/// Integral of cos+ Q over the domain; times albedo / pi it is a Lambertian surface's bounce
/// term. One dot product with a constant table.
template <class Patches>
[[nodiscard]] float cosine_integral(const float* q_row) {
    return detail::saturate_sum(detail::sum_in_lanes<float>(
        Patches::count, [&](unsigned k) { return cosine_weights<Patches>[k] * q_row[k]; }));
}

/// The expected-SARSA bounce term for any BSDF: sum_k bsdf(w_k) cos_k Q_k times the patch
/// solid angle, with w_k the world direction of patch k's centre at y. `bsdf(world_direction)`
/// returns f_s for the fixed outgoing direction, a float or an RGB glm::vec3, and the sum is
/// of its type. Costs Patches::count calls.
template <class Patches, class Bsdf>
[[nodiscard]] auto bsdf_integral(const float* q_row, const Frame<float>& frame_y, Bsdf&& bsdf) {
    using Value = std::decay_t<std::invoke_result_t<Bsdf&, const glm::vec3&>>;
    static_assert(std::is_same_v<Value, glm::vec3> || std::is_convertible_v<Value, float>,
                  "bsdf(direction) must return a float or a glm::vec3");
    using Sum = std::conditional_t<std::is_same_v<Value, glm::vec3>, glm::vec3, float>;
    Sum sum(0.0f);
    for (unsigned k = 0; k < Patches::count; ++k) {
        const Sum f(bsdf(frame_y.to_world(Patches::template centre<float>(k))));
        sum += cosine_weights<Patches>[k] * q_row[k] * f;
    }
    return detail::saturate_sum(sum);
}

/// The Lambertian BSDF as the callable bsdf_integral and Guide::reflected take: albedo / pi
/// in every direction.
struct Lambertian {
    float albedo;
    [[nodiscard]] float operator()(const glm::vec3& /*world_direction*/) const {
        return albedo * float(1.0 / 3.14159265358979323846);
    }
};

[[nodiscard]] inline float row_max(const float* q_row, unsigned count) {
    float best = 0.0f;
    for (unsigned k = 0; k < count; ++k) {
        best = std::max(best, q_row[k]);
    }
    return best;
}

} // namespace rlpg
