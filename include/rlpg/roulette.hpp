#pragma once
/// @file
/// Russian roulette and splitting driven by the learned radiance: a weight window after Vorba
/// and Krivanek, "Adjoint-driven Russian roulette and splitting in light transport simulation"
/// (2016). It weighs what a path is expected to bring (its throughput times what Q learned)
/// against what a path of its pixel brings on average: below the window the path plays
/// roulette, above it splits, inside it goes on. The copies' expected weight is always 1, so
/// a poor estimate costs variance, never bias; with the renderer's own survival as the floor
/// it never kills more often than the renderer would (docs/design.md, Roulette and splitting).
///
/// Concurrency: a WeightWindow is immutable; any number of threads may use it at once.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rlpg {

struct WeightWindowSettings {
    /// Ratio of the window's upper to its lower edge (Vorba and Krivanek's s); > 1.
    float width = 5.0f;
    /// Copies one decision makes at most (>= 1; 1 never splits): bounds the work a path can
    /// cause. A renderer bounds a whole path's copies on top (see the example renderer).
    unsigned max_split = 4;
};

/// What a path does next: go on as `copies` independent paths (0: it ends), each with its
/// throughput multiplied by `weight`.
struct RouletteDecision {
    unsigned copies;
    float weight;
};

class WeightWindow {
  public:
    /// Throws std::invalid_argument, naming the setting, when width is not above 1 (or not
    /// finite) or max_split is 0.
    explicit WeightWindow(const WeightWindowSettings& settings = {})
        : lower_(2.0f / (1.0f + settings.width)), upper_(settings.width * lower_),
          max_split_(settings.max_split) {
        if (!(settings.width > 1.0f) || !std::isfinite(settings.width)) {
            throw std::invalid_argument("rlpg::WeightWindow: width must be finite and above 1");
        }
        if (settings.max_split == 0) {
            throw std::invalid_argument("rlpg::WeightWindow: max_split must be at least 1");
        }
    }

    /// The whole window at one point of a path: split above it, roulette below. `expected` is
    /// what the path would bring (throughput times learned radiance), `pixel_estimate` what a
    /// path of its pixel brings on average; u in [0, 1); min_survival the least survival (NaN
    /// or above 1: 1). A non-finite or negative `expected`, or a pixel_estimate not positive
    /// and finite, carries no information: roulette with min_survival alone.
    [[nodiscard]] RouletteDecision decide(float expected, float pixel_estimate, float min_survival,
                                          float u) const {
        return ratio(expected, pixel_estimate) > upper_
                   ? split(expected, pixel_estimate, u)
                   : roulette(expected, pixel_estimate, min_survival, u);
    }

    /// The window's upper half alone: 1 copy of weight 1 at or below the upper edge (and
    /// without information), n copies of weight 1 / n above it. A renderer splits before it
    /// draws the next direction, so that every copy draws its own, weighing the path's
    /// throughput times what Q expects the vertex to reflect (Guide::reflected).
    [[nodiscard]] RouletteDecision split(float expected, float pixel_estimate, float u) const {
        const float r = ratio(expected, pixel_estimate);
        if (!(r > upper_)) {
            return {1, 1.0f};
        }
        const float wanted = std::min(r / upper_, float(max_split_));
        const auto copies = std::min(unsigned(std::max(1.0f, std::floor(wanted + u))), max_split_);
        return {copies, 1.0f / float(copies)};
    }

    /// The window's lower half alone: survival max(min_survival, min(1, r / lower)), weight
    /// 1 / survival; without information, min_survival alone. Played once the direction is
    /// drawn, on the throughput after the vertex times Q of that direction (Vertex::radiance),
    /// so that a path heading where Q saw no light is the one that ends (docs/design.md,
    /// Roulette and splitting).
    [[nodiscard]] RouletteDecision roulette(float expected, float pixel_estimate,
                                            float min_survival, float u) const {
        const float floor = min_survival >= 0.0f ? std::min(min_survival, 1.0f)
                                                 : (std::isnan(min_survival) ? 1.0f : 0.0f);
        const float r = ratio(expected, pixel_estimate);
        const float survival = std::isnan(r) ? floor : std::max(floor, std::min(1.0f, r / lower_));
        if (survival >= 1.0f) {
            return {1, 1.0f};
        }
        return u < survival ? RouletteDecision{1, 1.0f / survival} : RouletteDecision{0, 0.0f};
    }

    [[nodiscard]] float lower() const { return lower_; }
    [[nodiscard]] float upper() const { return upper_; }
    [[nodiscard]] unsigned max_split() const { return max_split_; }

  private:
    /// expected / pixel_estimate, or NaN where they carry no information.
    [[nodiscard]] static float ratio(float expected, float pixel_estimate) {
        const float r = expected / pixel_estimate;
        return expected >= 0.0f && pixel_estimate > 0.0f && std::isfinite(pixel_estimate) &&
                       std::isfinite(r)
                   ? r
                   : std::numeric_limits<float>::quiet_NaN();
    }

    float lower_;
    float upper_;
    unsigned max_split_;
};

} // namespace rlpg
