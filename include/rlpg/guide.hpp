#pragma once
/// @file
/// The guide: state index, Q-table, sampler and learning rule composed into what a path tracer
/// calls at each vertex.
///
/// Frames. A row holds directions in the local frame of the *querying* point, built from its
/// shading normal by Frame<float>::from_normal. sample(), pdf() and update() all take that
/// frame, so for a given frame they agree on every direction's patch, and the hemisphere of a
/// row is exactly the hemisphere above the surface being shaded: a sample never falls below it,
/// and with uniform_floor > 0 the pdf is positive wherever a reflecting BSDF is.
///
/// Passes. sample(), pdf(), radiance() and bounce_value() read a snapshot of the table (a CDF,
/// the cosine integral, the maximum and the weight sum per state), which refresh() rebuilds for
/// the rows that changed.
/// Within a pass the sampling distribution is therefore fixed, which keeps the pdf that MIS
/// evaluates equal to the one that was sampled, makes results independent of thread timing
/// within a pass, and turns the cold 128-entry prefix sum into a per-pass cost. Learning itself
/// is online: every update() lands in the table at once.
///
/// Concurrency: lookup(), sample(), pdf(), radiance(), bounce_value() and update() may run
/// concurrently from any number of threads. refresh() and refresh_range() may run concurrently
/// with update() but not with sample(), pdf(), radiance() or bounce_value(); refresh_range() calls
/// on disjoint ranges may run concurrently with each other. statistics(), validate() and
/// bytes_used() may run at any time; during updates they see some recent state.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/detail/prefetch.hpp"
#include "rlpg/frame.hpp"
#include "rlpg/patches.hpp"
#include "rlpg/points.hpp"
#include "rlpg/q_table.hpp"
#include "rlpg/sampler.hpp"
#include "rlpg/state_index.hpp"
#include "rlpg/update.hpp"

namespace rlpg {

struct GuideSettings {
    UpdateRule rule = UpdateRule::expected_sarsa;
    LearningRate learning_rate = LearningRate::harmonic();
    /// Share of the uniform distribution mixed into every sampling distribution.
    float uniform_floor = 0.1f;
    /// Finite targets above this are clamped to it.
    float max_target = std::numeric_limits<float>::max();
    /// Q of every entry before its first visit.
    float initial_value = 0.0f;
    /// Pseudo-visits of the row's mean in each entry's estimate, for sampling and the bounce
    /// term: an entry seen n times counts as (n Q + prior_visits mean) / (n + prior_visits),
    /// where mean is the row's visit-weighted mean. An entry no path has tried yet thus
    /// weighs as much as the row's average, not zero: a few lucky or unlucky samples do not
    /// lock a direction out, and rarely tried directions keep a pdf that matches their light.
    float prior_visits = 4.0f;
    /// Sample in proportion to Q times each patch's mean cosine, i.e. to the product with a
    /// Lambertian BSDF: what a diffuse surface's integral needs, up to the patch resolution.
    /// false samples Q alone, as the paper's pseudo code does, and wastes samples near the
    /// horizon where the cosine cancels most of what arrives.
    bool cosine_product = true;
    StateIndexSettings index{};
};

/// A direction drawn by the guide; pdf with respect to solid angle.
struct DirectionSample {
    glm::vec3 direction;
    float pdf;
    unsigned patch; ///< the direction's patch, for the patch overloads of pdf() and update()
};

enum class UpdateStatus { stored, clamped, rejected, outside_domain };

struct GuideStatistics {
    std::uint64_t updates = 0;          ///< entries' visit counts, summed
    std::uint64_t rejected_targets = 0; ///< NaN, infinite or negative targets
    std::uint64_t clamped_targets = 0;  ///< targets above max_target
    std::uint64_t outside_domain = 0;   ///< updates whose direction lay below the hemisphere
    std::size_t states = 0;
    std::size_t visited_states = 0; ///< states with at least one update
    std::size_t refreshed_rows = 0; ///< rows rebuilt by refresh, over all refreshes
    std::size_t cached_cells = 0;   ///< cells in the lookup cache
};

/// @tparam Patches a patch layout (see is_patch_layout_v), e.g. HemispherePatches<8, 16>.
template <class Patches = DefaultPatches>
class Guide {
    static_assert(is_patch_layout_v<Patches>, "Guide<Patches> needs a patch layout");

  public:
    using PatchLayout = Patches;
    static constexpr unsigned patch_count = Patches::count;

    /// Throws std::invalid_argument for an empty or non-finite point set or bad settings.
    explicit Guide(std::vector<StatePoint> states, const GuideSettings& settings = {})
        : settings_(checked(settings)), index_(std::move(states), settings.index),
          table_(index_.size(), settings.initial_value), snapshots_(new Snapshot[index_.size()]) {
        for (std::size_t s = 0; s < index_.size(); ++s) {
            rebuild_snapshot(s);
        }
    }

    /// The state a surface point (position, shading normal) learns and samples in.
    [[nodiscard]] StateId lookup(const glm::vec3& position, const glm::vec3& normal) const {
        return index_.nearest(position, normal);
    }

    /// Starts loading the state's sampling data into cache. Call it as soon as the state is
    /// known and do other work (a shadow ray) before sample() or pdf(): a cold snapshot is
    /// several dependent cache misses otherwise.
    void prefetch(StateId state) const { detail::prefetch(&snapshot(state), sizeof(Snapshot)); }

    /// A world direction from the state's distribution, in the hemisphere of `frame.n`; u in
    /// [0, 1)^2. Density with respect to solid angle.
    [[nodiscard]] DirectionSample sample(StateId state, const Frame<float>& frame,
                                         const glm::vec2& u) const {
        const DiscreteSample pick = snapshot(state).cdf.sample(u.x);
        const glm::vec3 local = Patches::direction(pick.index, glm::vec2(pick.remapped, u.y));
        return {frame.to_world(local), pick.probability * inverse_solid_angle, pick.index};
    }

    /// Density of sample() for a unit world direction, with respect to solid angle; 0 below the
    /// hemisphere. Equals sample().pdf except on patch borders, a set of measure zero.
    [[nodiscard]] float pdf(StateId state, const Frame<float>& frame,
                            const glm::vec3& direction) const {
        return pdf(state, patch(frame, direction));
    }
    /// The same for a direction's patch (or no_patch, density 0).
    [[nodiscard]] float pdf(StateId state, unsigned patch) const {
        return patch == no_patch ? 0.0f
                                 : snapshot(state).cdf.probability(patch) * inverse_solid_angle;
    }

    /// The radiance Q has learned to arrive at the state through a patch (luminance, with the
    /// row prior of GuideSettings::prior_visits), as of the last refresh: what a path that
    /// leaves in that patch should expect to find, for Russian roulette and splitting
    /// (WeightWindow). Read back from the sampling snapshot, so it costs no more cache lines
    /// than pdf(); 0 for no_patch, for a row that has learned nothing, and under uniform_floor 1
    /// (the snapshot then keeps no trace of Q).
    [[nodiscard]] float radiance(StateId state, unsigned patch) const {
        if (patch == no_patch) {
            return 0.0f;
        }
        const Snapshot& s = snapshot(state);
        const float share = s.cdf.probability(patch) - settings_.uniform_floor / float(patch_count);
        const float weight = settings_.cosine_product ? mean_cosines<Patches>[patch] : 1.0f;
        return share > 0.0f && weight > 0.0f ? share * s.radiance_scale / weight : 0.0f;
    }

    /// Marks a direction below the hemisphere of a frame.
    static constexpr unsigned no_patch = patch_count;
    /// The patch a unit world direction falls in, in the frame's hemisphere, or no_patch. The
    /// direction-taking members map each direction they are given; a renderer that needs the
    /// same direction's pdf, prefetch and update maps it once here (sample() returns its patch)
    /// and passes the patch instead.
    [[nodiscard]] static unsigned patch(const Frame<float>& frame, const glm::vec3& direction) {
        const glm::vec3 local = frame.to_local(direction);
        return Patches::contains(local) ? Patches::index(local) : no_patch;
    }

    /// The bounce term of the update target for a segment ending at state y, from the snapshot:
    /// expected SARSA: albedo / pi * integral of cos+ Q(y, .); max rule: albedo * max Q(y, .).
    /// `albedo` is the diffuse reflectance at y (or, for the max rule, any attenuation).
    [[nodiscard]] float bounce_value(StateId y, float albedo) const {
        const Snapshot& s = snapshot(y);
        return settings_.rule == UpdateRule::expected_sarsa
                   ? albedo * s.cosine_integral * float(1.0 / Patches::pi)
                   : albedo * s.max_value;
    }

    /// Expected-SARSA bounce term for any BSDF at y, from the live row (with the same prior
    /// as the snapshot): sum over patches of bsdf(w_k) cos_k Q(y, w_k) dw, where
    /// bsdf(world_direction) -> scalar f_s. Costs patch_count BSDF calls; prefer
    /// bounce_value(y, albedo) for diffuse surfaces.
    template <class Bsdf>
    [[nodiscard]] float bounce_value(StateId y, const Frame<float>& frame_y, Bsdf&& bsdf) const {
        float row[patch_count];
        std::uint32_t visits[patch_count];
        table_.read_row(y, row, visits);
        shrink_towards_mean(row, visits);
        return bsdf_integral<Patches>(row, frame_y, bsdf);
    }

    /// Teaches Q(x, direction) the target Le(y, -direction) + bounce term at y (0 when the ray
    /// left the scene). Bad targets are counted and never stored.
    UpdateStatus update(StateId x, const Frame<float>& frame_x, const glm::vec3& direction,
                        float target) {
        return update(x, patch(frame_x, direction), target);
    }
    /// The same for the direction's patch at x (see patch()); no_patch counts as outside.
    UpdateStatus update(StateId x, unsigned patch, float target) {
        RLPG_ASSERT(patch <= no_patch, "patch out of range");
        const ScreenedTarget screened = screen_target(target, settings_.max_target);
        if (screened.status == TargetStatus::rejected) {
            rejected_.fetch_add(1, std::memory_order_relaxed);
            return UpdateStatus::rejected;
        }
        if (patch == no_patch) {
            outside_domain_.fetch_add(1, std::memory_order_relaxed);
            return UpdateStatus::outside_domain;
        }
        table_.update(x, patch, screened.value, settings_.learning_rate);
        if (screened.status == TargetStatus::clamped) {
            clamped_.fetch_add(1, std::memory_order_relaxed);
            return UpdateStatus::clamped;
        }
        return UpdateStatus::stored;
    }

    /// Starts loading the table entry that update(state, frame, direction, ...) will change.
    /// A renderer calls it when it has chosen the direction, before it traces the ray, so
    /// that the update after the hit finds the entry in cache.
    void prefetch_update(StateId state, const Frame<float>& frame,
                         const glm::vec3& direction) const {
        prefetch_update(state, patch(frame, direction));
    }
    void prefetch_update(StateId state, unsigned patch) const {
        if (patch != no_patch) {
            table_.prefetch(state, patch);
        }
    }

    /// Rebuilds the snapshot of every row that changed since its last refresh.
    void refresh() { refresh_range(0, index_.size()); }
    /// The same for states [first, last): split the states among threads.
    void refresh_range(std::size_t first, std::size_t last) {
        RLPG_ASSERT(first <= last && last <= index_.size(), "refresh range out of bounds");
        std::size_t rebuilt = 0;
        for (std::size_t s = first; s < last; ++s) {
            if (table_.take_changed(s)) {
                rebuild_snapshot(s);
                ++rebuilt;
            }
        }
        refreshed_.fetch_add(rebuilt, std::memory_order_relaxed);
    }

    /// True if every table entry is finite and >= 0 and every snapshot is a valid
    /// distribution. Costs a pass over the whole table.
    [[nodiscard]] bool validate() const {
        for (std::size_t s = 0; s < index_.size(); ++s) {
            float row[patch_count];
            table_.read_row(s, row);
            const Snapshot& snap = snapshots_[s];
            float previous = 0.0f;
            for (unsigned k = 0; k < patch_count; ++k) {
                const float c = snap.cdf.data()[k];
                if (!(row[k] >= 0.0f) || !std::isfinite(row[k]) || !(c >= previous)) {
                    return false;
                }
                previous = c;
            }
            if (previous != 1.0f || !std::isfinite(snap.cosine_integral) ||
                !std::isfinite(snap.max_value)) {
                return false;
            }
        }
        return true;
    }

    [[nodiscard]] GuideStatistics statistics() const {
        GuideStatistics stats;
        stats.states = index_.size();
        for (std::size_t s = 0; s < index_.size(); ++s) {
            std::uint64_t row_visits = 0;
            for (unsigned k = 0; k < patch_count; ++k) {
                row_visits += table_.visits(s, k);
            }
            stats.updates += row_visits;
            stats.visited_states += row_visits > 0;
        }
        stats.rejected_targets = rejected_.load(std::memory_order_relaxed);
        stats.clamped_targets = clamped_.load(std::memory_order_relaxed);
        stats.outside_domain = outside_domain_.load(std::memory_order_relaxed);
        stats.refreshed_rows = refreshed_.load(std::memory_order_relaxed);
        stats.cached_cells = index_.cached_cells();
        return stats;
    }

    [[nodiscard]] std::size_t bytes_used() const {
        return sizeof(*this) + index_.bytes_used() + table_.bytes_used() +
               index_.size() * sizeof(Snapshot);
    }

    [[nodiscard]] const GuideSettings& settings() const { return settings_; }
    [[nodiscard]] const StateIndex& index() const { return index_; }
    [[nodiscard]] const QTable<patch_count>& table() const { return table_; }
    /// Direct table access, for loading a saved table and for tests; call refresh() after.
    [[nodiscard]] QTable<patch_count>& table() { return table_; }

  private:
    struct alignas(64) Snapshot {
        Cdf<patch_count> cdf;
        float cosine_integral = 0.0f;
        float max_value = 0.0f;
        /// The CDF's weight sum over (1 - uniform_floor), so that radiance() can undo the
        /// normalisation; 0 where the CDF fell back to uniform.
        float radiance_scale = 0.0f;
    };

    static constexpr float inverse_solid_angle = float(1.0 / Patches::solid_angle);

    static const GuideSettings& checked(const GuideSettings& s) {
        if (!s.learning_rate.valid() || !(s.uniform_floor >= 0.0f && s.uniform_floor <= 1.0f) ||
            !(s.prior_visits >= 0.0f) || !std::isfinite(s.prior_visits) || !(s.max_target > 0.0f) ||
            std::isnan(s.max_target)) {
            throw std::invalid_argument("rlpg::Guide: settings out of range");
        }
        return s;
    }

    const Snapshot& snapshot(StateId state) const {
        RLPG_ASSERT(state < index_.size(), "state out of range");
        return snapshots_[state];
    }

    void rebuild_snapshot(std::size_t state) {
        float row[patch_count];
        std::uint32_t visits[patch_count];
        table_.read_row(state, row, visits);
        Snapshot& s = snapshots_[state];
        s.max_value = row_max(row, patch_count);
        shrink_towards_mean(row, visits);
        s.cosine_integral = cosine_integral<Patches>(row);
        double total = 0.0;
        for (unsigned k = 0; k < patch_count; ++k) {
            if (settings_.cosine_product) {
                row[k] *= mean_cosines<Patches>[k]; // <= 1: cannot overflow
            }
            total += row[k];
        }
        const bool learned = s.cdf.build(row, settings_.uniform_floor);
        s.radiance_scale = learned && settings_.uniform_floor < 1.0f
                               ? float(std::min(total / (1.0 - settings_.uniform_floor),
                                                double(std::numeric_limits<float>::max())))
                               : 0.0f;
        if (!learned) {
            // All zero, or corrupted by a caller writing the table directly (NaN, infinite or
            // negative entries): sample uniformly and reflect nothing until overwritten.
            s.max_value = 0.0f;
            s.cosine_integral = 0.0f;
        }
    }

    /// The row's estimates with prior_visits of the row's mean mixed into each entry (see
    /// GuideSettings::prior_visits); a row no one visited keeps its values.
    void shrink_towards_mean(float* row, const std::uint32_t* visits) const {
        double weighted = 0.0;
        double total = 0.0;
        for (unsigned k = 0; k < patch_count; ++k) {
            weighted += double(visits[k]) * row[k];
            total += visits[k];
        }
        if (total == 0.0 || settings_.prior_visits == 0.0f) {
            return;
        }
        const double prior = settings_.prior_visits;
        const double mean = weighted / total;
        for (unsigned k = 0; k < patch_count; ++k) {
            row[k] = float((visits[k] * double(row[k]) + prior * mean) / (visits[k] + prior));
        }
    }

    GuideSettings settings_;
    StateIndex index_;
    QTable<patch_count> table_;
    std::unique_ptr<Snapshot[]> snapshots_;
    std::atomic<std::uint64_t> rejected_{0};
    std::atomic<std::uint64_t> clamped_{0};
    std::atomic<std::uint64_t> outside_domain_{0};
    std::atomic<std::size_t> refreshed_{0};
};

} // namespace rlpg
