#pragma once
/// @file
/// The colour of the light that arrives at each state: its targets' mean RGB, so that the RGB
/// bounce term is albedo * tint * (the grey term), exact where the light arriving at a state
/// has one colour and never worse than the grey term (docs/design.md, Colour).
///
/// Concurrency: learn(), mean(), weight(), tint() and prefetch() from any number of threads;
/// two learn() calls on one state at once may lose one of the two or mix their channels (each
/// field is a relaxed atomic: no value is torn, every stored one is finite and >= 0, and each
/// channel stays within its targets' range). restore() is exclusive with learn() on its state.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <memory>

#include <glm/vec3.hpp>

#include "rlpg/detail/prefetch.hpp"
#include "rlpg/update.hpp"

namespace rlpg {

class ColourLearner {
  public:
    /// The weight at which the mean turns from the running mean of all targets into an
    /// exponential moving average, so that it follows the light as the guide learns.
    static constexpr float max_weight = 1024.0f;

    explicit ColourLearner(std::size_t states) : colours_(new Colour[states]) {}

    /// Moves the state's mean towards a target by 1 / (1 + weight); targets that are not
    /// finite and >= 0 in every channel are ignored.
    void learn(std::size_t state, const glm::vec3& rgb) {
        if (!valid(rgb)) {
            return;
        }
        Colour& c = colours_[state];
        const float weight = c.weight.load(std::memory_order_relaxed);
        const float rate = 1.0f / (1.0f + weight);
        for (int i = 0; i < 3; ++i) {
            const float mean = c.rgb[i].load(std::memory_order_relaxed);
            c.rgb[i].store(mean + rate * (rgb[i] - mean), std::memory_order_relaxed);
        }
        c.weight.store(std::min(weight + 1.0f, max_weight), std::memory_order_relaxed);
    }

    [[nodiscard]] glm::vec3 mean(std::size_t state) const {
        const Colour& c = colours_[state];
        return {c.rgb[0].load(std::memory_order_relaxed), c.rgb[1].load(std::memory_order_relaxed),
                c.rgb[2].load(std::memory_order_relaxed)};
    }
    [[nodiscard]] float weight(std::size_t state) const {
        return colours_[state].weight.load(std::memory_order_relaxed);
    }

    /// The mean over its reduction: reduce(tint) is 1, or tint is (1, 1, 1) where nothing
    /// but black has arrived.
    [[nodiscard]] glm::vec3 tint(std::size_t state, ColourReduction how) const {
        const glm::vec3 rgb = mean(state);
        const float grey = reduce(rgb, how);
        return grey > 0.0f && std::isfinite(grey) ? rgb / grey : glm::vec3(1.0f);
    }

    /// Sets the state's mean and weight, as Guide::load, merge and refine do; refuses (false)
    /// a mean that learn() could not have reached or a weight outside [0, max_weight].
    bool restore(std::size_t state, const glm::vec3& rgb, float weight) {
        if (!valid(rgb) || !(weight >= 0.0f && weight <= max_weight)) {
            return false;
        }
        Colour& c = colours_[state];
        for (int i = 0; i < 3; ++i) {
            c.rgb[i].store(rgb[i], std::memory_order_relaxed);
        }
        c.weight.store(weight, std::memory_order_relaxed);
        return true;
    }

    /// Starts loading the state's colour, which learn() will change.
    void prefetch(std::size_t state) const {
        detail::prefetch(&colours_[state], sizeof(Colour), true);
    }

    [[nodiscard]] static constexpr std::size_t bytes_per_state() { return sizeof(Colour); }

    /// Whether a colour is finite and >= 0 in every channel: what learn() and restore() take.
    [[nodiscard]] static bool valid(const glm::vec3& rgb) {
        return rgb.r >= 0.0f && rgb.g >= 0.0f && rgb.b >= 0.0f && std::isfinite(rgb.r) &&
               std::isfinite(rgb.g) && std::isfinite(rgb.b);
    }

  private:
    struct alignas(16) Colour { // never across two cache lines
        std::atomic<float> rgb[3] = {0.0f, 0.0f, 0.0f};
        std::atomic<float> weight{0.0f};
    };

    std::unique_ptr<Colour[]> colours_;
};

} // namespace rlpg
