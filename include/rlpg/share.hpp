#pragma once
/// @file
/// The guide's share of a one-sample mixture with the BSDF, learned per state after Mueller,
/// "Practical Path Guiding in Production" (2019): c = sigmoid(theta), moved by Adam down a
/// one-sample gradient of the KL divergence from f_s cos L_i to the mixture (docs/design.md,
/// The share). Sample and pdf use the same share, fixed within a pass: no bias.
///
/// Concurrency: share(), parameter(), prefetch() and learn() from any number of threads, for
/// any states; two learn() calls on one state at once may lose a step, no value is torn, and
/// every stored one is finite. restore() is exclusive with learn() on its state. theta is
/// stored and read sequentially consistent: the guide's refresh sees every step it was flagged
/// for (design.md, Concurrency contract).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>

#include "rlpg/detail/prefetch.hpp"

namespace rlpg {

struct ShareSettings {
    /// Learn each state's share (from PathLearner::scatter's mixture samples); false keeps
    /// `initial` everywhere.
    bool learned = true;
    /// Every state's share before it has learned, in [min, max].
    float initial = 0.75f;
    /// Bounds of a learned share, in (0, 1): above 0 the guide keeps drawing the directions it
    /// would have to learn a larger share from; below 1 the BSDF's draws bound a direction's
    /// weight where Q has missed light (1 / (1 - max) times the BSDF's own).
    float min = 0.1f;
    float max = 0.9f;
    /// Adam's step size on theta.
    float learning_rate = 0.01f;
};

class ShareLearner {
  public:
    /// Throws std::invalid_argument, naming the setting, when learned and the bounds lie outside
    /// (0, 1), the initial share outside them, or the learning rate is not positive and finite.
    ShareLearner(std::size_t states, const ShareSettings& settings)
        : settings_(settings.learned ? checked(settings) : settings), lowest_(logit(settings.min)),
          highest_(logit(settings.max)), optimisers_(new Optimiser[states]) {
        const float theta = settings_.learned ? logit(settings.initial) : 0.0f;
        for (std::size_t s = 0; s < states; ++s) {
            optimisers_[s].theta.store(theta, std::memory_order_relaxed);
        }
    }

    /// The state's share as of the last learn(): in [min, max]; `initial` unless learned.
    [[nodiscard]] float share(std::size_t state) const {
        if (!settings_.learned) {
            return settings_.initial;
        }
        const float theta = optimisers_[state].theta.load(std::memory_order_seq_cst);
        return std::clamp(1.0f / (1.0f + std::exp(-theta)), settings_.min, settings_.max);
    }

    /// The factor that turns the target L_i of a direction drawn from the mixture into the
    /// gradient's estimate: -weight (guide_pdf / mixture_pdf - 1) c (1 - share) / (1 - c).
    /// `weight` is the sample's f_s cos / mixture_pdf, `drawn_share` c the share
    /// sample_mixture was given (the state's share times whatever the renderer scales it by,
    /// such as a plastic's non-coat probability), `share` the state's. 0 where the mixture
    /// cannot move: c at 0 or 1, or no density.
    [[nodiscard]] static float gradient_factor(float weight, float guide_pdf, float mixture_pdf,
                                               float drawn_share, float share) {
        if (!(mixture_pdf > 0.0f) || !(drawn_share > 0.0f && drawn_share < 1.0f) ||
            !std::isfinite(weight) || !std::isfinite(guide_pdf)) {
            return 0.0f;
        }
        // Over one denominator: one division where the path waits on the factor.
        return -weight * (guide_pdf - mixture_pdf) * drawn_share * (1.0f - share) /
               (mixture_pdf * (1.0f - drawn_share));
    }

    /// Starts loading the state's optimiser, which learn() will change; nothing unless learned.
    void prefetch(std::size_t state) const {
        if (settings_.learned) {
            detail::prefetch(&optimisers_[state], sizeof(Optimiser), true);
        }
    }

    /// One Adam step on the state's theta; false, and nothing changes, for a gradient below
    /// 1e-18 in size (0 among them) or NaN, or when not learned. Adam's bias correction is
    /// left out: without it the first steps are up to about 3 learning rates long instead of
    /// one, a few hundredths of theta, for two fields and two divisions less per step.
    bool learn(std::size_t state, float gradient) {
        // Between these, no square of a gradient, and no moment made of them, overflows or
        // vanishes: a larger gradient takes the step of the largest, a smaller none.
        constexpr float smallest = 1e-18f;
        constexpr float largest = 1e18f;
        if (!settings_.learned || !(std::abs(gradient) >= smallest)) {
            return false; // NaN fails the test as well; infinity is the largest
        }
        constexpr float beta1 = 0.9f;
        constexpr float beta2 = 0.999f;
        const float g = std::clamp(gradient, -largest, largest);
        Optimiser& o = optimisers_[state];
        const float m = beta1 * o.m.load(std::memory_order_relaxed) + (1.0f - beta1) * g;
        const float v = beta2 * o.v.load(std::memory_order_relaxed) + (1.0f - beta2) * g * g;
        const float step = settings_.learning_rate * m / std::sqrt(v); // v > 0: g is not tiny
        // Clamped to the bounds' thetas: beyond them a share could not come back in time.
        const float theta =
            std::clamp(o.theta.load(std::memory_order_relaxed) - step, lowest_, highest_);
        o.m.store(m, std::memory_order_relaxed);
        o.v.store(v, std::memory_order_relaxed);
        o.theta.store(theta, std::memory_order_seq_cst); // before Guide::learn_share's flag
        return true;
    }

    /// The state's theta, the share's logit (0 unless learned): what Guide::save keeps.
    [[nodiscard]] float parameter(std::size_t state) const {
        return optimisers_[state].theta.load(std::memory_order_relaxed);
    }
    /// Sets the state's theta, as Guide::load and merge do, with Adam's moments cleared;
    /// refuses (false) a theta that is not finite or, when learned, outside the bounds'.
    /// Exclusive with learn() on the state.
    bool restore(std::size_t state, float theta) {
        if (!std::isfinite(theta) ||
            (settings_.learned && !(theta >= lowest_ && theta <= highest_))) {
            return false;
        }
        Optimiser& o = optimisers_[state];
        o.theta.store(theta, std::memory_order_relaxed);
        o.m.store(0.0f, std::memory_order_relaxed);
        o.v.store(0.0f, std::memory_order_relaxed);
        return true;
    }

    [[nodiscard]] const ShareSettings& settings() const { return settings_; }
    [[nodiscard]] static constexpr std::size_t bytes_per_state() { return sizeof(Optimiser); }

  private:
    struct alignas(16) Optimiser { // never across two cache lines
        std::atomic<float> theta{0.0f};
        std::atomic<float> m{0.0f}; ///< Adam's moments of the gradient
        std::atomic<float> v{0.0f};
    };

    static float logit(float c) { return std::log(c / (1.0f - c)); }

    static const ShareSettings& checked(const ShareSettings& s) {
        const auto refuse = [](const char* what) {
            throw std::invalid_argument(std::string("rlpg::ShareSettings: ") + what);
        };
        if (!(s.min > 0.0f && s.min <= s.max && s.max < 1.0f)) {
            refuse("min and max must satisfy 0 < min <= max < 1");
        }
        if (!(s.initial >= s.min && s.initial <= s.max)) {
            refuse("initial must be in [min, max]");
        }
        if (!(s.learning_rate > 0.0f) || !std::isfinite(s.learning_rate)) {
            refuse("learning_rate must be positive and finite");
        }
        return s;
    }

    ShareSettings settings_;
    float lowest_;
    float highest_;
    std::unique_ptr<Optimiser[]> optimisers_;
};

} // namespace rlpg
