#pragma once
/// @file
/// The guide: state index, Q-table, sampler and learning rule composed into what a path tracer
/// calls at each vertex (vertex(), and the Vertex it returns) and between passes (end_pass()),
/// saves and merges; GuideStates, beneath it, works by state (docs/design.md, Layers).
///
/// A row holds directions in its state's own frame about the query's shading normal, so one
/// world direction falls in one patch at every normal the state's queries bring (design.md,
/// Frames). Sampling reads a snapshot that refresh() rebuilds for the rows that changed, fixed
/// within a pass; every update lands in the table at once.
///
/// Concurrency (design.md, Concurrency contract): vertices, lookups, samples and updates from
/// any number of threads; refresh() beside updates, not beside sampling; end_pass(), refine()
/// and moves alone.

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <istream>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/colour.hpp"
#include "rlpg/detail/binary_io.hpp"
#include "rlpg/detail/counter.hpp"
#include "rlpg/detail/hash.hpp"
#include "rlpg/detail/prefetch.hpp"
#include "rlpg/detail/sum.hpp"
#include "rlpg/frame.hpp"
#include "rlpg/patches.hpp"
#include "rlpg/points.hpp"
#include "rlpg/q_table.hpp"
#include "rlpg/refinement.hpp"
#include "rlpg/sampler.hpp"
#include "rlpg/share.hpp"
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
    /// What the table's values mean (see LearnedRadiance); PathLearner builds targets by it.
    /// `all` is right for a renderer without light sampling; one with light sampling learns
    /// best with `mis_weighted` and its MIS weights (MisWeights), and correctly with any.
    LearnedRadiance learns = LearnedRadiance::all;
    /// How an RGB target becomes the table's scalar (once, for the whole product: PathLearner
    /// carries colour to the end), and what a state's tint is normalised by (ColourLearner).
    ColourReduction reduction = ColourReduction::luminance;
    StateIndexSettings index{};
    /// The guide's share of the mixture with the BSDF (Vertex::share), learned per state or
    /// fixed.
    ShareSettings share{};
    /// A memory budget within which refine() adds states where paths arrive; needs
    /// Lookup::by_cell.
    RefinementSettings refinement{};
    /// The renderer's fingerprint of its scene (0: none), saved with the guide, so that a
    /// renderer loading one can tell a guide learned on another scene; merge() refuses two.
    std::uint64_t scene_fingerprint = 0;
};

/// A direction drawn by the guide; pdf with respect to solid angle.
struct DirectionSample {
    glm::vec3 direction;
    float pdf;
    unsigned patch; ///< the direction's patch, for the patch overloads of pdf() and update()
};

enum class UpdateStatus { stored, clamped, rejected, outside_domain };

/// Which technique of a one-sample mixture drew a direction.
enum class Technique { guide, bsdf };

/// A direction drawn by Guide::Vertex::sample_mixture: `pdf` the mixture's density (solid
/// angle; 0: no sample), `patch` the direction's (no_patch below the hemisphere). `delta`: a
/// delta lobe drew it, and `pdf` is that draw's probability, (1 - share) times the BSDF's.
/// `share` (the one it was drawn with) and `guide_pdf` teach the state its share.
struct MixtureSample {
    glm::vec3 direction;
    float pdf;
    Technique technique;
    unsigned patch;
    bool delta = false;
    float share = 0.0f;
    float guide_pdf = 0.0f;
};

/// What the renderer's BSDF sampler returns to sample_mixture: a unit world direction and its
/// density with respect to solid angle; pdf 0 (or NaN) means it drew nothing. A BSDF with a
/// delta lobe beside smooth ones (a plastic's smooth coat over its diffuse base) sets `delta`
/// for the lobe's draws and gives the probability it chose the lobe as `pdf`: the guide never
/// draws those directions, so they are not mixed. A vertex whose BSDF is a delta lobe alone
/// (glass, a mirror) is passed through instead (PathLearner).
struct BsdfDirection {
    glm::vec3 direction;
    float pdf;
    bool delta = false;
};

struct GuideStatistics {
    std::uint64_t updates = 0;          ///< entries' visit counts, summed
    std::uint64_t rejected_targets = 0; ///< NaN, infinite or negative targets
    std::uint64_t clamped_targets = 0;  ///< targets above max_target
    std::uint64_t outside_domain = 0;   ///< updates whose direction lay below the hemisphere
    std::size_t states = 0;
    std::size_t visited_states = 0; ///< states with at least one update
    std::size_t refreshed_rows = 0; ///< rows rebuilt by refresh, over all refreshes
    /// Rows updated since their last refresh: what sampling does not see yet. Positive after a
    /// pass means refresh() was not called; a guide never refreshed samples uniformly.
    std::size_t stale_rows = 0;
    std::size_t cached_cells = 0;   ///< StateIndex::cached_cells()
    std::uint64_t tree_queries = 0; ///< lookups the k-d tree answered (StateIndex::tree_queries)

    /// True when the k-d tree answered more than 5% of the lookups (counted as updates) beyond
    /// the one that fills each cached cell: the cache is too small for the cells paths visit,
    /// and those lookups cost a tree query each. Raise StateIndexSettings::max_cached_cells.
    [[nodiscard]] bool cache_too_small() const {
        return tree_queries > cached_cells + updates / 20;
    }
};

/// @tparam Patches a hemisphere patch layout (see is_patch_layout_v), e.g.
///                 HemispherePatches<8, 16>. Rows hold the hemisphere above the shading normal
///                 (see Frames), and the cosine weights of the bounce term and of the sampling
///                 product vanish below it, so a full-sphere layout could not learn
///                 transmission: it is refused at compile time.
template <class Patches = DefaultPatches>
class Guide {
    static_assert(is_patch_layout_v<Patches>, "Guide<Patches> needs a patch layout");
    static_assert(!detail::covers_sphere_v<Patches>,
                  "Guide needs a hemisphere patch layout: rows cannot learn transmission");

  public:
    using PatchLayout = Patches;
    static constexpr unsigned patch_count = Patches::count;
    /// Marks a direction below the hemisphere of a normal.
    static constexpr unsigned no_patch = patch_count;

    /// Throws std::invalid_argument for an empty or non-finite point set, bad settings, or
    /// more states than the memory budget holds.
    explicit Guide(std::vector<StatePoint> states, const GuideSettings& settings = {})
        : Guide(states.size(), std::move(states), settings) {}
    /// A guide that knows only the scene's bounds: `count` states without normals on a Halton
    /// set in the box, which refine() replaces by states where the paths arrive. For a
    /// renderer with no placement of its own; needs a memory budget.
    Guide(const glm::vec3& lo, const glm::vec3& hi, std::size_t count,
          const GuideSettings& settings)
        : Guide(points_in_box(lo, hi, count), bounded(settings)) {}
    Guide(Guide&&) noexcept = default;
    Guide& operator=(Guide&&) noexcept = default;

    class Vertex;

    /// The guide at a surface point: its state (found, and its sampling data prefetched, here).
    /// `normal` is the unit shading normal on the side the path arrives from (facing the
    /// incoming ray, flipped if need be): rows hold the hemisphere above it.
    [[nodiscard]] Vertex vertex(const glm::vec3& position, const glm::vec3& normal) const {
        const glm::vec3 n = unit(normal);
        return Vertex(*this, lookup(position, n), n);
    }

    /// vertex(position, normal) in two stages, to hide two dependent cache misses behind the
    /// renderer's work: locate() as soon as the hit point is known starts loading the cell;
    /// vertex(where, normal) after some work starts loading the state's snapshot. The stages
    /// are hints: the state found is vertex(position, normal)'s (docs/integration.md).
    using Location = StateIndex::Location;
    [[nodiscard]] Location locate(const glm::vec3& position) const {
        return index_.locate(position);
    }
    [[nodiscard]] Vertex vertex(const Location& where, const glm::vec3& normal) const {
        return Vertex(*this, where, normal);
    }

    /// Between passes, alone, in one call: refresh(), then, after the 1st, 2nd, 4th, 8th, ...
    /// call, refine() (nothing without a memory budget). Returns the states refine() added.
    /// Refining after every pass instead moves states before their rows have learned
    /// (docs/design.md, Refinement). A renderer that refreshes from several threads calls
    /// refresh_range() and refine() on such a schedule itself.
    std::size_t end_pass() {
        refresh();
        ++passes_;
        return (passes_ & (passes_ - 1)) == 0 ? refine() : 0;
    }
    /// Rebuilds the snapshot of every row that changed since its last refresh.
    void refresh() { refresh_range(0, index_.size()); }
    /// The same for states [first, last): split the states among threads.
    void refresh_range(std::size_t first, std::size_t last) {
        RLPG_ASSERT(first <= last && last <= index_.size(), "refresh range out of bounds");
        refreshing_.add(1);
        std::size_t rebuilt = 0;
        for (std::size_t s = first; s < last; ++s) {
            if (table_.take_changed(s)) {
                rebuild_snapshot(s);
                ++rebuilt;
            }
        }
        refreshed_.add(rebuilt);
        refreshing_.subtract(1);
    }

    /// True if every table entry is finite and >= 0 and every snapshot is a valid
    /// distribution. Costs a pass over the whole table.
    [[nodiscard]] bool validate() const {
        RLPG_ASSERT(refreshing_.load() == 0, "validate() during refresh()");
        for (std::size_t s = 0; s < index_.size(); ++s) {
            float row[patch_count];
            table_.read_row(s, row);
            for (unsigned k = 0; k < patch_count; ++k) {
                if (!(row[k] >= 0.0f) || !std::isfinite(row[k])) {
                    return false;
                }
            }
            const Snapshot& snap = snapshots_[s];
            if (!snap.cdf.valid() || !std::isfinite(snap.cosine_integral) ||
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
            stats.stale_rows += table_.changed(s);
        }
        stats.rejected_targets = rejected_.load();
        stats.clamped_targets = clamped_.load();
        stats.outside_domain = outside_domain_.load();
        stats.refreshed_rows = std::size_t(refreshed_.load());
        stats.cached_cells = index_.cached_cells();
        stats.tree_queries = index_.tree_queries();
        return stats;
    }

    [[nodiscard]] std::size_t bytes_used() const {
        return sizeof(*this) + index_.bytes_used() + table_.bytes_used() +
               index_.size() * (sizeof(Snapshot) + ShareLearner::bytes_per_state() +
                                ColourLearner::bytes_per_state());
    }
    /// The most bytes_used() can reach with `states` states under Lookup::by_cell.
    [[nodiscard]] static std::size_t bytes_for(std::size_t states, const GuideSettings& settings) {
        return sizeof(Guide) + StateIndex::bytes_for(states, live_index(settings, states, 0.0f)) +
               sizeof(QTable<patch_count>) +
               states * (QTable<patch_count>::row_bytes() + 1 + sizeof(Snapshot) +
                         ShareLearner::bytes_per_state() + ColourLearner::bytes_per_state());
    }

    /// Splits the busiest states where their lookups landed, within the memory budget, each
    /// child starting from its parent's row, share and half its visits (docs/design.md,
    /// Refinement). Returns the states added (0 without a budget). Exclusive; StateIds,
    /// vertices and locations from before are void after.
    std::size_t refine() {
        const RefinementSettings& r = settings_.refinement;
        if (r.memory_budget == 0) {
            return 0;
        }
        const std::size_t max_states = states_within(r.memory_budget, settings_);
        std::vector<StatePoint> points(index_.size());
        std::vector<std::uint64_t> updates(index_.size());
        std::uint64_t all_updates = 0;
        for (std::size_t s = 0; s < index_.size(); ++s) {
            points[s] = index_.point(StateId(s));
            for (unsigned k = 0; k < patch_count; ++k) {
                updates[s] += table_.visits(s, k);
            }
            all_updates += updates[s];
        }
        std::vector<Arrival> arrivals;
        index_.for_each_answer([&](const Arrival& a) { arrivals.push_back(a); });
        const std::size_t answered = arrivals.size();
        const RefinementPlan plan = plan_refinement(points, updates, std::move(arrivals),
                                                    max_states, split_threshold(r, all_updates));
        const std::size_t n = plan.points.size();
        if (answered == 0 || (plan.added() == 0 && answered >= n && answered < 3 * n)) {
            return 0; // nothing to split, and cells of the right size
        }
        // Cells for two answers a state, half what the cache holds, over the surfaces the paths
        // met: cells shrink as states are added, or where states have too few cells to split
        // by, and grow where the cache would fill.
        const float scaled =
            index_.cell_size() * float(std::sqrt(double(answered) / double(2 * n)));
        // A scene whose spacing overflows keeps the cell the spacing gives.
        const float cell = scaled > 0.0f && std::isfinite(scaled) ? scaled : 0.0f;
        StateIndex index(plan.points, live_index(settings_, n, cell));
        QTable<patch_count> table(plan.points.size(), settings_.initial_value);
        ShareLearner shares(plan.points.size(), settings_.share);
        ColourLearner colours(plan.points.size());
        std::unique_ptr<Snapshot[]> snapshots(new Snapshot[n]);
        for (std::size_t s = 0; s < n; ++s) {
            const StateId from = plan.source[s];
            for (unsigned k = 0; k < patch_count; ++k) {
                const std::uint32_t visits = table_.visits(from, k);
                table.store(s, k, table_.value(from, k), plan.child[s] ? visits / 2 : visits);
            }
            shares.restore(s, shares_.parameter(from));
            colours.restore(s, colours_.mean(from), colours_.weight(from));
            // A child on its parent's plane keeps its parent's frame, as its row does.
            snapshots[s].tangent = plan.points[s].normal == points[from].normal
                                       ? snapshots_[from].tangent
                                       : tangent_of(plan.points[s].normal);
        }
        index_ = std::move(index);
        table_ = std::move(table);
        shares_ = std::move(shares);
        colours_ = std::move(colours);
        snapshots_ = std::move(snapshots);
        for (std::size_t s = 0; s < n; ++s) {
            (void)table_.take_changed(s);
            rebuild_snapshot(s);
        }
        return plan.added();
    }

    /// Writes the guide, its patch layout, settings, state points and table (values and visit
    /// counts), in the versioned little-endian format of docs/design.md (Saved guides). The
    /// snapshots are not saved: load() rebuilds them. During update() the file holds each
    /// entry before or after any one update, as read_row() does.
    void save(std::ostream& out) const {
        detail::BinaryWriter w(out);
        w.raw(file_magic, sizeof file_magic);
        w.u32(file_version);
        w.u32(patch_count);
        for (const std::uint32_t n : layout_grid()) {
            w.u32(n);
        }
        w.u8(std::uint8_t(settings_.rule));
        w.f32(settings_.learning_rate.constant);
        w.f32(settings_.uniform_floor);
        w.f32(settings_.max_target);
        w.f32(settings_.initial_value);
        w.f32(settings_.prior_visits);
        w.u8(settings_.cosine_product ? 1 : 0);
        w.u8(std::uint8_t(settings_.learns));
        w.u8(std::uint8_t(settings_.reduction));
        const ShareSettings& share = settings_.share;
        w.u8(share.learned ? 1 : 0);
        w.f32(share.initial);
        w.f32(share.min);
        w.f32(share.max);
        w.f32(share.learning_rate);
        const StateIndexSettings& index = index_.settings();
        w.f32(index.min_normal_cos);
        w.f32(index.cell_size_factor);
        w.u64(index.max_cached_cells);
        w.u8(std::uint8_t(index.lookup));
        w.f32(index.cell_size);
        w.u64(settings_.refinement.memory_budget);
        w.f32(settings_.refinement.split_factor);
        w.u64(settings_.scene_fingerprint);
        w.u64(index_.size());
        for (std::size_t s = 0; s < index_.size(); ++s) {
            const StatePoint& p = index_.point(StateId(s));
            w.vec3(p.position);
            w.vec3(p.normal);
            w.vec3(snapshots_[s].tangent);
        }
        w.u64(states_fingerprint());
        for (std::size_t s = 0; s < index_.size(); ++s) {
            float row[patch_count];
            std::uint32_t visits[patch_count];
            table_.read_row(s, row, visits);
            for (unsigned k = 0; k < patch_count; ++k) {
                w.f32(row[k]);
                w.u32(visits[k]);
            }
        }
        for (std::size_t s = 0; s < index_.size(); ++s) {
            w.f32(shares_.parameter(s));
        }
        for (std::size_t s = 0; s < index_.size(); ++s) {
            w.vec3(colours_.mean(s));
            w.f32(colours_.weight(s));
        }
    }

    /// A guide that save() wrote, refreshed and ready to sample; or, for anything else (another
    /// format, version or patch layout, a truncated stream, settings, points or values a guide
    /// cannot hold, a lookup cache above 64 cells per state), nothing, with the reason in `error`
    /// if given. Reads one guide and leaves the stream after it; allocates in proportion to
    /// what the stream holds.
    [[nodiscard]] static std::optional<Guide> load(std::istream& in, std::string* error = nullptr) {
        std::string reason;
        std::optional<Guide> guide = read(in, reason);
        if (!guide && error) {
            *error = "rlpg::Guide::load: " + reason;
        }
        return guide;
    }

    enum class MergeStatus { merged, different_states, different_settings };

    /// Pools what `other` learned over the same states with the same settings, entry by entry
    /// weighted by visits (q = (n1 q1 + n2 q2) / (n1 + n2)), shares and colours alike; other
    /// states or settings are refused, nothing changed, the first difference named in
    /// `difference` (docs/design.md, Saved guides). Call refresh() after. Exclusive: nothing
    /// may update either guide meanwhile.
    MergeStatus merge(const Guide& other, std::string* difference = nullptr) {
        const auto refuse = [&](MergeStatus status, const std::string& what) {
            if (difference) {
                *difference = what;
            }
            return status;
        };
        if (const char* setting = first_difference(settings_, other.settings_)) {
            return refuse(MergeStatus::different_settings,
                          std::string("settings differ: ") + setting);
        }
        if (other.index_.size() != index_.size()) {
            return refuse(MergeStatus::different_states, std::to_string(index_.size()) +
                                                             " states against " +
                                                             std::to_string(other.index_.size()));
        }
        for (std::size_t s = 0; s < index_.size(); ++s) {
            const StatePoint& a = index_.point(StateId(s));
            const StatePoint& b = other.index_.point(StateId(s));
            if (a.position != b.position || a.normal != b.normal ||
                snapshots_[s].tangent != other.snapshots_[s].tangent) {
                return refuse(MergeStatus::different_states,
                              "state " + std::to_string(s) + " lies elsewhere");
            }
        }
        for (std::size_t s = 0; s < index_.size(); ++s) {
            pool_shares(other, s);
            pool_colours(other, s);
            for (unsigned k = 0; k < patch_count; ++k) {
                const double n1 = table_.visits(s, k);
                const double n2 = other.table_.visits(s, k);
                if (n2 == 0.0) {
                    continue;
                }
                const double value =
                    (n1 * table_.value(s, k) + n2 * other.table_.value(s, k)) / (n1 + n2);
                const double visits = std::min(n1 + n2, double(QTable<patch_count>::max_visits));
                table_.store(s, k, float(value), std::uint32_t(visits));
            }
        }
        rejected_.add(other.rejected_.load());
        clamped_.add(other.clamped_.load());
        outside_domain_.add(other.outside_domain_.load());
        return MergeStatus::merged;
    }

    [[nodiscard]] const GuideSettings& settings() const { return settings_; }
    [[nodiscard]] std::size_t state_count() const { return index_.size(); }

  private:
    friend class Vertex;
    template <class G>
    friend class GuideStates;

    // The layer by state beneath Vertex, PathLearner and UpdateBuffer, which GuideStates
    // publishes.

    /// The state a surface point (position, unit shading normal) learns and samples in.
    [[nodiscard]] StateId lookup(const glm::vec3& position, const glm::vec3& normal) const {
        return index_.nearest(position, normal);
    }

    /// Starts loading the state's sampling data into cache. Call it as soon as the state is
    /// known and do other work (a shadow ray) before sample() or pdf(): a cold snapshot is
    /// several dependent cache misses otherwise.
    void prefetch(StateId state) const {
        RLPG_ASSERT(state < index_.size(), "state out of range");
        detail::prefetch(&snapshots_[state], sizeof(Snapshot));
    }
    /// The state's frame at a query's unit normal (see Frames): what its patches mean there.
    [[nodiscard]] Frame<float> frame(StateId state, const glm::vec3& normal) const {
        return Frame<float>::about(unit(normal), tangent(state));
    }

    /// A world direction from the state's distribution, in the hemisphere of `normal`; u in
    /// [0, 1)^2. Density with respect to solid angle.
    [[nodiscard]] DirectionSample sample(StateId state, const glm::vec3& normal,
                                         const glm::vec2& u) const {
        return sample(state, frame(state, normal), u);
    }

    /// Density of sample() for a unit world direction, with respect to solid angle; 0 below the
    /// hemisphere. Equals sample().pdf except on patch borders, a set of measure zero.
    [[nodiscard]] float pdf(StateId state, const glm::vec3& normal,
                            const glm::vec3& direction) const {
        return pdf(state, patch(frame(state, normal), direction));
    }
    /// The same for a direction's patch (or no_patch, density 0).
    [[nodiscard]] float pdf(StateId state, unsigned patch) const {
        return patch == no_patch ? 0.0f
                                 : snapshot(state).cdf.probability(patch) * inverse_solid_angle;
    }

    /// What Q has learned to arrive through a patch (reduced, with the row's prior), as of the
    /// last refresh: for roulette and splitting (WeightWindow). Read back from the snapshot, so
    /// it costs no cache line beyond pdf()'s, to within 2^-16 of the row's weight. 0 for
    /// no_patch, for a row that learned nothing, and under uniform_floor 1.
    [[nodiscard]] float radiance(StateId state, unsigned patch) const {
        if (patch == no_patch) {
            return 0.0f;
        }
        const Snapshot& s = snapshot(state);
        const float share = s.cdf.probability(patch) - settings_.uniform_floor / float(patch_count);
        const float weight = settings_.cosine_product ? mean_cosines<Patches>[patch] : 1.0f;
        return share > 0.0f && weight > 0.0f ? share * s.radiance_scale / weight : 0.0f;
    }

    /// The patch a unit world direction falls in at the state, in the normal's hemisphere, or
    /// no_patch. The direction-taking members map each direction they are given; a renderer
    /// that needs the same direction's pdf, prefetch and update maps it once here (sample()
    /// returns its patch) and passes the patch instead.
    [[nodiscard]] unsigned patch(StateId state, const glm::vec3& normal,
                                 const glm::vec3& direction) const {
        return patch(frame(state, normal), direction);
    }

    /// The bounce term of the update target for a segment ending at state y, from the snapshot:
    /// expected SARSA: albedo / pi * integral of cos+ Q(y, .); max rule: albedo * max Q(y, .).
    /// `albedo` is the diffuse reflectance at y (or, for the max rule, any attenuation).
    [[nodiscard]] float reflected(StateId y, float albedo) const {
        const Snapshot& s = snapshot(y);
        return settings_.rule == UpdateRule::expected_sarsa
                   ? albedo * s.cosine_integral * float(1.0 / Patches::pi)
                   : albedo * s.max_value;
    }

    /// Expected-SARSA bounce term for any BSDF at y, from the live row (with the same prior
    /// as the snapshot): sum over patches of bsdf(w_k) cos_k Q(y, w_k) dw, where
    /// bsdf(world_direction) -> scalar f_s. Costs patch_count BSDF calls; prefer
    /// reflected(y, albedo) for diffuse surfaces.
    template <class Bsdf>
    [[nodiscard]] auto reflected(StateId y, const glm::vec3& normal, Bsdf&& bsdf) const {
        float row[patch_count];
        std::uint32_t visits[patch_count];
        table_.read_row(y, row, visits);
        shrink_towards_mean(row, visits);
        return bsdf_integral<Patches>(row, frame(y, normal), bsdf);
    }

    /// Teaches Q(x, direction) the target Le(y, -direction) + bounce term at y (0 when the ray
    /// left the scene). Bad targets are counted and never stored.
    UpdateStatus update(StateId x, const glm::vec3& normal, const glm::vec3& direction,
                        float target) {
        return update(x, patch(x, normal, direction), target);
    }
    /// The same for the direction's patch at x (see patch()); no_patch counts as outside.
    UpdateStatus update(StateId x, unsigned patch, float target) {
        return learn(x, patch, target, glm::vec3(target));
    }
    /// The same for an RGB target: the table learns it reduced (GuideSettings::reduction), the
    /// state's tint its colour (ColourLearner). A target with a negative or non-finite channel
    /// is rejected.
    UpdateStatus update(StateId x, unsigned patch, const glm::vec3& target) {
        const bool valid = ColourLearner::valid(target);
        return learn(x, patch, valid ? reduce(target, settings_.reduction) : -1.0f, target);
    }

    /// One step of the state's share (ShareSettings::learned) along a gradient estimate,
    /// ShareLearner::gradient_factor times the direction's target; PathLearner makes it.
    /// Seen by sampling after the next refresh().
    void learn_share(StateId x, float gradient) {
        RLPG_ASSERT(x < index_.size(), "state out of range");
        if (shares_.learn(x, gradient)) {
            table_.mark_changed(x);
        }
    }

    /// Starts loading the table entry that update(state, normal, direction, ...) will change.
    /// A renderer calls it when it has chosen the direction, before it traces the ray, so
    /// that the update after the hit finds the entry in cache.
    void prefetch_update(StateId state, const glm::vec3& normal, const glm::vec3& direction) const {
        prefetch_update(state, patch(state, normal, direction));
    }
    void prefetch_update(StateId state, unsigned patch) const {
        if (patch != no_patch) {
            table_.prefetch(state, patch);
        }
        shares_.prefetch(state);
        colours_.prefetch(state);
    }

    [[nodiscard]] const StateIndex& index() const { return index_; }
    [[nodiscard]] const QTable<patch_count>& table() const { return table_; }
    /// Direct table access, for loading a saved table and for tests; call refresh() after.
    [[nodiscard]] QTable<patch_count>& table() { return table_; }

    /// update() with the target reduced and its colour.
    UpdateStatus learn(StateId x, unsigned patch, float target, const glm::vec3& colour) {
        RLPG_ASSERT(patch <= no_patch, "patch out of range");
        const ScreenedTarget screened = screen_target(target, settings_.max_target);
        if (screened.status == TargetStatus::rejected) {
            rejected_.add(1);
            return UpdateStatus::rejected;
        }
        if (patch == no_patch) {
            outside_domain_.add(1);
            return UpdateStatus::outside_domain;
        }
        // Before the table's compare-and-swap, whose release publishes it (colour.hpp).
        colours_.learn(x, screened.status == TargetStatus::clamped
                              ? colour * (screened.value / target)
                              : colour);
        table_.update(x, patch, screened.value, settings_.learning_rate);
        if (screened.status == TargetStatus::clamped) {
            clamped_.add(1);
            return UpdateStatus::clamped;
        }
        return UpdateStatus::stored;
    }

    DirectionSample sample(StateId state, const Frame<float>& frame, const glm::vec2& u) const {
        const DiscreteSample pick = snapshot(state).cdf.sample(u.x);
        const glm::vec3 local = Patches::direction(pick.index, glm::vec2(pick.remapped, u.y));
        return {frame.to_world(local), pick.probability * inverse_solid_angle, pick.index};
    }

    static unsigned patch(const Frame<float>& frame, const glm::vec3& direction) {
        // A longer or shorter vector would land in another band: a caller's bug, which
        // release builds correct (or, for no direction at all, refuse).
        const float length2 = glm::dot(direction, direction);
        RLPG_ASSERT(detail::near_unit(direction), "direction not unit length");
        glm::vec3 local = frame.to_local(direction);
        if (!(std::abs(length2 - 1.0f) <= unit_tolerance)) {
            if (!(length2 > 0.0f) || !std::isfinite(length2)) {
                return no_patch;
            }
            local /= std::sqrt(length2);
        }
        return Patches::contains(local) ? Patches::index(local) : no_patch;
    }

    /// A normal as given within unit_tolerance (rounding); beyond it a caller's bug, asserted,
    /// and renormalised in release builds.
    static glm::vec3 unit(const glm::vec3& v) {
        const bool rounded = detail::near_unit(v);
        RLPG_ASSERT(rounded, "normal not unit length");
        return rounded ? v : v * (1.0f / std::sqrt(glm::dot(v, v)));
    }

    /// Whether a tangent can be its state's: a unit vector orthogonal to the normal, or zero
    /// for a state without one.
    static bool tangent_fits(const glm::vec3& tangent, const glm::vec3& normal) {
        if (detail::is_zero(normal)) {
            return detail::is_zero(tangent);
        }
        return detail::near_unit(tangent) && std::abs(glm::dot(tangent, normal)) <= unit_tolerance;
    }

    /// A state's tangent (see Frames): the axis after its normal's largest component, made
    /// orthogonal to the normal; zero for a state without one.
    static glm::vec3 tangent_of(const glm::vec3& normal) {
        if (detail::is_zero(normal)) {
            return glm::vec3(0.0f);
        }
        return Frame<float>::about(normal, Frame<float>::axis_tangent(normal)).s;
    }

    /// `count` is states.size(), taken before the index's argument moves from it.
    Guide(std::size_t count, std::vector<StatePoint>&& states, const GuideSettings& settings)
        : settings_(checked(settings, count)),
          index_(std::move(states), live_index(settings, count, settings.index.cell_size)),
          table_(index_.size(), settings.initial_value), shares_(index_.size(), settings.share),
          colours_(index_.size()), snapshots_(new Snapshot[index_.size()]) {
        for (std::size_t s = 0; s < index_.size(); ++s) {
            snapshots_[s].tangent = tangent_of(index_.point(StateId(s)).normal);
            rebuild_snapshot(s);
        }
    }

    struct alignas(64) Snapshot {
        Cdf<patch_count> cdf;
        float cosine_integral = 0.0f;
        float max_value = 0.0f;
        /// The CDF's weight sum over (1 - uniform_floor), so that radiance() can undo the
        /// normalisation; 0 where the CDF fell back to uniform.
        float radiance_scale = 0.0f;
        float share = 0.0f;      ///< the state's share, ShareLearner::share
        glm::vec3 tangent{0.0f}; ///< the state's tangent (see Frames); set once
        glm::vec3 tint{1.0f};    ///< ColourLearner::tint
    };

    static constexpr float inverse_solid_angle = float(1.0 / Patches::solid_angle);

    static constexpr char file_magic[8] = {'r', 'l', 'p', 'g', 'Q', 't', 'b', 'l'};
    static constexpr std::uint32_t file_version = 6;
    static constexpr std::uint64_t max_cells_per_state = 64;
    /// The layout's bands and sectors where it has them (a PatchGrid), else 0 and 0.
    static constexpr std::array<std::uint32_t, 2> layout_grid() {
        if constexpr (detail::has_grid_v<Patches>) {
            return {Patches::cos_count, Patches::phi_count};
        } else {
            return {0, 0};
        }
    }

    static std::optional<Guide> read(std::istream& in, std::string& reason) {
        detail::BinaryReader r(in);
        std::uint32_t version = 0;
        std::uint64_t states = 0;
        const std::optional<GuideSettings> settings = read_header(r, reason, version, states);
        if (!settings) {
            return std::nullopt;
        }
        std::vector<StatePoint> points;
        std::vector<glm::vec3> tangents;
        for (std::uint64_t s = 0; s < states; ++s) { // grows with what the stream holds
            StatePoint p;
            p.position = r.vec3();
            p.normal = r.vec3();
            tangents.push_back(version >= 6 ? r.vec3() : glm::vec3(0.0f));
            if (!r.ok()) {
                reason = "truncated in the state points";
                return std::nullopt;
            }
            points.push_back(p);
        }
        std::optional<Guide> guide;
        try {
            guide.emplace(std::move(points), *settings);
        } catch (const std::invalid_argument& e) {
            reason = e.what();
            return std::nullopt;
        }
        if (!guide->read_frames(tangents, version, reason)) {
            return std::nullopt;
        }
        if (version >= 6 && r.u64() != guide->states_fingerprint()) {
            reason = r.ok() ? "the state points do not match their fingerprint: the file is damaged"
                            : "truncated after the state points";
            return std::nullopt;
        }
        if (!guide->read_rows(r, version, reason)) {
            return std::nullopt;
        }
        guide->refresh();
        return guide;
    }

    /// The file's header up to its state count: its version, layout and settings, checked.
    static std::optional<GuideSettings> read_header(detail::BinaryReader& r, std::string& reason,
                                                    std::uint32_t& version, std::uint64_t& states) {
        if (!r.matches(file_magic, sizeof file_magic)) {
            reason = "not a saved rlpg guide (wrong magic)";
            return std::nullopt;
        }
        version = r.u32();
        if (r.ok() && (version < 1 || version > file_version)) {
            reason = "format version " + std::to_string(version) + ", this build reads 1 to " +
                     std::to_string(file_version);
            return std::nullopt;
        }
        const std::uint32_t count = r.u32();
        const std::array<std::uint32_t, 2> grid{r.u32(), r.u32()};
        if (r.ok() && (count != patch_count || grid != layout_grid())) {
            const auto layout = [](std::uint32_t n, const std::array<std::uint32_t, 2>& g) {
                return std::to_string(n) + " patches (" + std::to_string(g[0]) + " x " +
                       std::to_string(g[1]) + ")";
            };
            reason = "saved with " + layout(count, grid) + ", this guide has " +
                     layout(patch_count, layout_grid());
            return std::nullopt;
        }
        SavedSettings saved = read_settings(r, version);
        states = r.u64();
        if (!r.ok()) {
            reason = "truncated in the header";
            return std::nullopt;
        }
        if (!saved.meaningful) {
            reason = "rule, cosine_product, learns, reduction, share.learned or "
                     "index.lookup has no meaning";
            return std::nullopt;
        }
        if (states == 0 || states >= std::numeric_limits<StateId>::max()) {
            reason = "state count " + std::to_string(states) + " out of range";
            return std::nullopt;
        }
        // The lookup cache is allocated up front: bounded by the states, so that a file
        // cannot make its reader allocate far more than the file holds.
        if (saved.max_cells > max_cells_per_state * states) {
            reason = "max_cached_cells above " + std::to_string(max_cells_per_state) + " per state";
            return std::nullopt;
        }
        saved.settings.index.max_cached_cells = std::size_t(saved.max_cells);
        if (saved.budget > std::numeric_limits<std::size_t>::max()) {
            reason = "memory budget above this machine's address space";
            return std::nullopt;
        }
        saved.settings.refinement.memory_budget = std::size_t(saved.budget);
        return saved.settings;
    }

    /// Settings as a file holds them, before they are checked.
    struct SavedSettings {
        GuideSettings settings;
        std::uint64_t max_cells;
        std::uint64_t budget;
        bool meaningful; ///< every enumeration's byte names one of its values
    };

    static SavedSettings read_settings(detail::BinaryReader& r, std::uint32_t version) {
        GuideSettings settings;
        const std::uint8_t rule = r.u8();
        settings.rule = rule == 0 ? UpdateRule::expected_sarsa : UpdateRule::max;
        settings.learning_rate.constant = r.f32();
        settings.uniform_floor = r.f32();
        settings.max_target = r.f32();
        settings.initial_value = r.f32();
        settings.prior_visits = r.f32();
        const std::uint8_t cosine_product = r.u8();
        settings.cosine_product = cosine_product != 0;
        // Version 1 predates these two: its tables learned all radiance, by luminance.
        const std::uint8_t learns = version >= 2 ? r.u8() : 0;
        const std::uint8_t reduction = version >= 2 ? r.u8() : 0;
        settings.learns = LearnedRadiance(learns);
        settings.reduction = ColourReduction(reduction);
        // Versions 1 and 2 predate learned shares: their guides start with the defaults'.
        std::uint8_t learned = 0;
        if (version >= 3) {
            learned = r.u8();
            settings.share.learned = learned != 0;
            settings.share.initial = r.f32();
            settings.share.min = r.f32();
            settings.share.max = r.f32();
            settings.share.learning_rate = r.f32();
        }
        settings.index.min_normal_cos = r.f32();
        settings.index.cell_size_factor = r.f32();
        const std::uint64_t max_cells = r.u64();
        // Versions 1 to 3 predate the lookup modes: their states were found exactly.
        const std::uint8_t lookup = version >= 4 ? r.u8() : 0;
        settings.index.lookup = Lookup(lookup);
        // Versions 1 to 4 predate refinement: their guides keep their states.
        settings.index.cell_size = version >= 5 ? r.f32() : 0.0f;
        const std::uint64_t budget = version >= 5 ? r.u64() : 0;
        settings.refinement.split_factor =
            version >= 5 ? r.f32() : settings.refinement.split_factor;
        // Versions 1 to 5 predate fingerprints.
        settings.scene_fingerprint = version >= 6 ? r.u64() : 0;
        const bool meaningful = rule <= 1 && cosine_product <= 1 && learns <= 2 && reduction <= 2 &&
                                learned <= 1 && lookup <= 1;
        return {settings, max_cells, budget, meaningful};
    }

    /// Each state's tangent, as read; files before version 6 learned their rows in Duff's
    /// frame of the query's normal, at the state's normal the same frame (a state without a
    /// normal reads its row in the new one).
    bool read_frames(std::vector<glm::vec3>& tangents, std::uint32_t version, std::string& reason) {
        for (std::size_t s = 0; s < tangents.size(); ++s) {
            const glm::vec3& normal = index_.point(StateId(s)).normal;
            if (version < 6 && !detail::is_zero(normal)) {
                tangents[s] = Frame<float>::from_normal(normal).s;
            }
            if (!tangent_fits(tangents[s], normal)) {
                reason = "a state's tangent is not a unit vector orthogonal to its normal (or "
                         "not zero where it has no normal)";
                return false;
            }
            snapshots_[s].tangent = tangents[s];
        }
        return true;
    }

    /// Every state's row of the table, its share (version 3 on) and its colour (version 6
    /// on; before, states start grey), checked.
    bool read_rows(detail::BinaryReader& r, std::uint32_t version, std::string& reason) {
        const std::size_t states = index_.size();
        for (std::size_t s = 0; s < states; ++s) {
            for (unsigned k = 0; k < patch_count; ++k) {
                const float value = r.f32();
                const std::uint32_t visits = r.u32();
                if (!r.ok()) {
                    reason = "truncated in the table";
                    return false;
                }
                if (!(value >= 0.0f) || !std::isfinite(value)) {
                    reason = "a table value is negative or not finite";
                    return false;
                }
                table_.store(s, k, value, visits);
            }
        }
        for (std::size_t s = 0; version >= 3 && s < states; ++s) {
            const float parameter = r.f32();
            if (!r.ok()) {
                reason = "truncated in the shares";
                return false;
            }
            if (!shares_.restore(s, parameter)) {
                reason = "a share's parameter is not finite or outside its bounds";
                return false;
            }
        }
        for (std::size_t s = 0; version >= 6 && s < states; ++s) {
            const glm::vec3 mean = r.vec3();
            const float weight = r.f32();
            if (!r.ok()) {
                reason = "truncated in the colours";
                return false;
            }
            if (!colours_.restore(s, mean, weight)) {
                reason = "a state's colour is negative or not finite, or its weight out of range";
                return false;
            }
        }
        return true;
    }

    /// FNV-1a of the states' positions, normals and tangents, bit for bit: what a saved guide
    /// checks its state points by.
    std::uint64_t states_fingerprint() const {
        detail::Fnv1a hash;
        for (std::size_t s = 0; s < index_.size(); ++s) {
            const StatePoint& p = index_.point(StateId(s));
            hash.add(p.position);
            hash.add(p.normal);
            hash.add(snapshots_[s].tangent);
        }
        return hash.value();
    }

    /// The first setting, by name, in which two guides differ (the cell size as the index has
    /// it), or null.
    static const char* first_difference(const GuideSettings& a, const GuideSettings& b) {
        const ShareSettings& sa = a.share;
        const ShareSettings& sb = b.share;
        const StateIndexSettings& ia = a.index;
        const StateIndexSettings& ib = b.index;
        const std::pair<const char*, bool> same[] = {
            {"rule", a.rule == b.rule},
            {"learning_rate", a.learning_rate.constant == b.learning_rate.constant},
            {"uniform_floor", a.uniform_floor == b.uniform_floor},
            {"max_target", a.max_target == b.max_target},
            {"initial_value", a.initial_value == b.initial_value},
            {"prior_visits", a.prior_visits == b.prior_visits},
            {"cosine_product", a.cosine_product == b.cosine_product},
            {"learns", a.learns == b.learns},
            {"reduction", a.reduction == b.reduction},
            {"share", sa.learned == sb.learned && sa.initial == sb.initial && sa.min == sb.min &&
                          sa.max == sb.max && sa.learning_rate == sb.learning_rate},
            {"index", ia.min_normal_cos == ib.min_normal_cos &&
                          ia.cell_size_factor == ib.cell_size_factor && ia.lookup == ib.lookup},
            {"refinement", a.refinement.memory_budget == b.refinement.memory_budget &&
                               a.refinement.split_factor == b.refinement.split_factor},
            {"scene_fingerprint", a.scene_fingerprint == b.scene_fingerprint},
        };
        for (const auto& [name, equal] : same) {
            if (!equal) {
                return name;
            }
        }
        return nullptr;
    }

    /// The shares' thetas of both guides, weighted by the state's visits in each, where both
    /// learn them.
    void pool_shares(const Guide& other, std::size_t state) {
        if (!settings_.share.learned || !other.settings_.share.learned) {
            return;
        }
        double n1 = 0.0;
        double n2 = 0.0;
        for (unsigned k = 0; k < patch_count; ++k) {
            n1 += table_.visits(state, k);
            n2 += other.table_.visits(state, k);
        }
        if (n2 > 0.0) {
            const double pooled =
                (n1 * shares_.parameter(state) + n2 * other.shares_.parameter(state)) / (n1 + n2);
            shares_.restore(state, float(pooled));
        }
    }

    /// The states' colours of both guides, weighted by their weights.
    void pool_colours(const Guide& other, std::size_t state) {
        const float n1 = colours_.weight(state);
        const float n2 = other.colours_.weight(state);
        if (n2 > 0.0f) {
            // Each mean weighed first: their sum cannot overflow where each is finite.
            const glm::vec3 pooled = colours_.mean(state) * (n1 / (n1 + n2)) +
                                     other.colours_.mean(state) * (n2 / (n1 + n2));
            colours_.restore(state, pooled, std::min(n1 + n2, ColourLearner::max_weight));
        }
    }

    /// The index's settings for `states` states: under refinement the guide sizes the lookup
    /// cache, four answers a state, and picks the cell size (0: from the states' spacing).
    static StateIndexSettings live_index(const GuideSettings& settings, std::size_t states,
                                         float cell_size) {
        StateIndexSettings index = settings.index;
        if (settings.refinement.memory_budget > 0) {
            index.max_cached_cells = 4 * states;
            index.cell_size = cell_size;
        }
        return index;
    }

    /// The most states whose bytes_for() fits the budget (at least 1 for the search).
    static std::size_t states_within(std::size_t budget, const GuideSettings& settings) {
        std::size_t fits = 0;
        std::size_t above = std::size_t(std::numeric_limits<StateId>::max());
        while (above - fits > 1) {
            const std::size_t middle = fits + (above - fits) / 2;
            (bytes_for(middle, settings) <= budget ? fits : above) = middle;
        }
        return fits;
    }

    static const GuideSettings& bounded(const GuideSettings& s) {
        if (s.refinement.memory_budget == 0) {
            throw std::invalid_argument("rlpg::Guide: a guide from bounds needs "
                                        "refinement.memory_budget > 0 to place its states");
        }
        return s;
    }

    static const GuideSettings& checked(const GuideSettings& s, std::size_t states) {
        const auto refuse = [](const std::string& what) {
            throw std::invalid_argument("rlpg::Guide: " + what);
        };
        const RefinementSettings& r = s.refinement;
        if (r.memory_budget > 0) {
            if (s.index.lookup != Lookup::by_cell) {
                refuse("refinement (memory_budget > 0) needs index.lookup = Lookup::by_cell");
            }
            if (!(r.split_factor > 0.0f) || !std::isfinite(r.split_factor)) {
                refuse("refinement.split_factor must be finite and > 0");
            }
            if (states > states_within(r.memory_budget, s)) {
                refuse(std::to_string(states) + " states take more than the memory budget of " +
                       std::to_string(r.memory_budget) + " bytes, which holds " +
                       std::to_string(states_within(r.memory_budget, s)));
            }
        }
        if (!s.learning_rate.valid()) {
            refuse("learning_rate must be harmonic() or fixed(rate) with rate in (0, 1]");
        }
        if (!(s.uniform_floor >= 0.0f && s.uniform_floor <= 1.0f)) {
            refuse("uniform_floor must be in [0, 1]");
        }
        if (!(s.prior_visits >= 0.0f) || !std::isfinite(s.prior_visits)) {
            refuse("prior_visits must be finite and >= 0");
        }
        if (!(s.max_target > 0.0f)) {
            refuse("max_target must be > 0 (infinity allowed)");
        }
        return s;
    }

    /// The state's snapshot, which refresh() writes: reading it meanwhile is a caller's bug
    /// that asserting builds catch where they see it happen (a relaxed count of refreshes
    /// under way, read only by the assertion).
    const Snapshot& snapshot(StateId state) const {
        RLPG_ASSERT(state < index_.size(), "state out of range");
        RLPG_ASSERT(refreshing_.load() == 0, "sampling during refresh()");
        return snapshots_[state];
    }
    /// The state's tangent, which nothing writes after construction: update() may read it
    /// during refresh().
    const glm::vec3& tangent(StateId state) const {
        RLPG_ASSERT(state < index_.size(), "state out of range");
        return snapshots_[state].tangent;
    }

    void rebuild_snapshot(std::size_t state) {
        float row[patch_count];
        std::uint32_t visits[patch_count];
        table_.read_row(state, row, visits);
        Snapshot& s = snapshots_[state];
        s.share = shares_.share(state);
        s.tint = colours_.tint(state, settings_.reduction);
        shrink_towards_mean(row, visits);
        s.max_value = row_max(row, patch_count); // the prior applies to both bounce terms
        s.cosine_integral = cosine_integral<Patches>(row);
        if (settings_.cosine_product) {
            for (unsigned k = 0; k < patch_count; ++k) {
                row[k] *= mean_cosines<Patches>[k]; // <= 1: cannot overflow
            }
        }
        double total;
        const bool learned = s.cdf.build(row, settings_.uniform_floor, total);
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
        const double total = detail::sum_in_lanes<double>(
            patch_count, [&](unsigned k) { return double(visits[k]); });
        if (total == 0.0 || settings_.prior_visits == 0.0f) {
            return;
        }
        const double weighted = detail::sum_in_lanes<double>(
            patch_count, [&](unsigned k) { return double(visits[k]) * row[k]; });
        const double prior = settings_.prior_visits;
        const double mean = weighted / total;
        for (unsigned k = 0; k < patch_count; ++k) {
            row[k] = float((visits[k] * double(row[k]) + prior * mean) / (visits[k] + prior));
        }
    }

    GuideSettings settings_;
    StateIndex index_;
    QTable<patch_count> table_;
    ShareLearner shares_;
    ColourLearner colours_;
    std::unique_ptr<Snapshot[]> snapshots_;
    detail::Counter rejected_;
    detail::Counter clamped_;
    detail::Counter outside_domain_;
    detail::Counter refreshed_;
    detail::Counter refreshing_; ///< refresh_range() calls under way
    std::uint64_t passes_ = 0;   ///< end_pass() calls
};

/// The guide at one surface point, from Guide::vertex(): what a renderer samples, evaluates and
/// learns with there. Directions are unit world vectors (asserted), densities are with
/// respect to solid angle. A small value that refers to its guide: valid while the guide lives,
/// and, like the guide's own sample() and pdf(), not to be used during refresh(); any number
/// of threads may use vertices at once, each its own (a vertex keeps its frame once built).
template <class Patches>
class Guide<Patches>::Vertex {
  public:
    /// An empty vertex, for a renderer that renders without a guide through the same code: a
    /// vertex of a guide that knows nothing (nowhere()), so that share() and reflected() are 0
    /// and sample_mixture(share(), ...) returns the BSDF's draw as it is. Only a PathLearner
    /// without a guide takes it.
    Vertex() : Vertex(nowhere(), 0, glm::vec3(0.0f, 0.0f, 1.0f)) { empty_ = true; }

    [[nodiscard]] StateId state() const { return state_; }
    /// The state's frame at this vertex's normal (see Frames): the guide's, not the renderer's.
    /// Built at the first call, which reads the state's snapshot, and kept.
    [[nodiscard]] const Frame<float>& frame() const {
        if (!framed_) {
            frame_ = Frame<float>::about(frame_.n, guide_->tangent(state_));
            framed_ = true;
        }
        return frame_;
    }

    /// A direction from the state's distribution, in the hemisphere above the normal; u in
    /// [0, 1)^2.
    [[nodiscard]] DirectionSample sample(const glm::vec2& u) const {
        return guide_->sample(state_, frame(), u);
    }
    /// The direction's patch here, or no_patch below the hemisphere.
    [[nodiscard]] unsigned patch(const glm::vec3& direction) const {
        return Guide::patch(frame(), direction);
    }
    /// Density of sample(); 0 below the hemisphere.
    [[nodiscard]] float pdf(const glm::vec3& direction) const { return pdf(patch(direction)); }
    /// The same for a direction's patch (no_patch: 0).
    [[nodiscard]] float pdf(unsigned patch) const { return guide_->pdf(state_, patch); }
    /// The state's share of the mixture with the BSDF, as of the last refresh: what to pass
    /// sample_mixture() and mixture_pdf() (GuideSettings::share).
    [[nodiscard]] float share() const { return guide_->snapshot(state_).share; }

    /// One-sample MIS: the guide with probability `share`, chosen by u_select, drawing with u;
    /// else sample_bsdf() -> BsdfDirection. The pdf is share * guide pdf + (1 - share) * BSDF
    /// pdf, with bsdf_pdf(direction) (the smooth lobes' density) called for the guide's draws
    /// only, and sample_bsdf() for the BSDF's only (docs/integration.md).
    template <class SampleBsdf, class BsdfPdf>
    [[nodiscard]] MixtureSample sample_mixture(float share, float u_select, const glm::vec2& u,
                                               SampleBsdf&& sample_bsdf, BsdfPdf&& bsdf_pdf) const {
        static_assert(std::is_convertible_v<std::invoke_result_t<SampleBsdf&>, BsdfDirection>,
                      "sample_bsdf() must return an rlpg::BsdfDirection");
        static_assert(
            std::is_convertible_v<std::invoke_result_t<BsdfPdf&, const glm::vec3&>, float>,
            "bsdf_pdf(direction) must return the BSDF's density as a float");
        RLPG_ASSERT(share >= 0.0f && share <= 1.0f, "share outside [0, 1]");
        RLPG_ASSERT(share == 0.0f || !empty_, "an empty vertex has nothing to draw");
        if (u_select < share) {
            const DirectionSample g = sample(u);
            const float pdf = share * g.pdf + (1.0f - share) * bsdf_pdf(g.direction);
            return {g.direction, pdf, Technique::guide, g.patch, false, share, g.pdf};
        }
        const BsdfDirection b = sample_bsdf();
        if (!(b.pdf > 0.0f)) {
            return {b.direction, 0.0f, Technique::bsdf, no_patch};
        }
        if (empty_) { // nothing to mix in, nothing to learn through
            return {b.direction, b.pdf, Technique::bsdf, no_patch, b.delta};
        }
        const unsigned k = patch(b.direction);
        if (b.delta) {
            return {b.direction, (1.0f - share) * b.pdf, Technique::bsdf, k, true, share};
        }
        const float guided = this->pdf(k);
        const float pdf = share * guided + (1.0f - share) * b.pdf;
        return {b.direction, pdf, Technique::bsdf, k, false, share, guided};
    }
    /// The density of sample_mixture() for a direction whose BSDF density is bsdf_pdf: what MIS
    /// weighs a light sample against.
    [[nodiscard]] float mixture_pdf(float share, const glm::vec3& direction, float bsdf_pdf) const {
        const float guided = share == 0.0f ? 0.0f : pdf(direction);
        return share * guided + (1.0f - share) * bsdf_pdf;
    }

    /// What Q has learned to arrive through a patch, as Guide::radiance: for Russian roulette.
    [[nodiscard]] float radiance(unsigned patch) const { return guide_->radiance(state_, patch); }

    /// The colour of the light arriving here, as of the last refresh (ColourLearner::tint):
    /// Q's scalar times it is the light per channel.
    [[nodiscard]] glm::vec3 tint() const { return guide_->snapshot(state_).tint; }

    /// What Q says this vertex reflects towards the path, by the guide's rule: the bounce term
    /// of the target that the vertex before it learns (PathLearner::arrive), and what a
    /// splitting decision weighs. For a Lambertian surface of this albedo, from the snapshot;
    /// an RGB albedo gives RGB, the albedo times the tint.
    [[nodiscard]] float reflected(float albedo) const { return guide_->reflected(state_, albedo); }
    [[nodiscard]] glm::vec3 reflected(const glm::vec3& albedo) const {
        return albedo * tint() * reflected(1.0f);
    }
    /// The same for any BSDF: bsdf(world direction) -> f_s towards the path (a float, or RGB,
    /// which gives RGB times the tint), from the live row; costs patch_count calls. Under the
    /// max rule the attenuation is the BSDF's albedo summed over the patches.
    template <class Bsdf, class = std::enable_if_t<std::is_invocable_v<Bsdf&, const glm::vec3&>>>
    [[nodiscard]] auto reflected(Bsdf&& bsdf) const {
        using Value = std::decay_t<std::invoke_result_t<Bsdf&, const glm::vec3&>>;
        static_assert(std::is_same_v<Value, float> || std::is_same_v<Value, glm::vec3>,
                      "bsdf(direction) must return f_s as a float or a glm::vec3");
        const auto coloured = [&](const auto& grey) {
            if constexpr (std::is_same_v<std::decay_t<decltype(grey)>, glm::vec3>) {
                return grey * tint();
            } else {
                return grey;
            }
        };
        if (guide_->settings().rule == UpdateRule::expected_sarsa) {
            return coloured(guide_->reflected(state_, frame_.n, bsdf));
        }
        float ones[patch_count];
        std::fill(ones, ones + patch_count, 1.0f);
        return coloured(bsdf_integral<Patches>(ones, frame(), bsdf) * reflected(1.0f));
    }

    [[nodiscard]] const Guide* guide() const { return guide_; }

    /// guide.vertex(where, normal), built where it is to live: `v.emplace(guide, where,
    /// normal)` for a std::optional. A vertex returned and then copied into place is written
    /// and read back at once, in pieces of other sizes, which the processor cannot forward.
    Vertex(const Guide& guide, const Location& where, const glm::vec3& normal) : guide_(&guide) {
        frame_.n = Guide::unit(normal);
        state_ = guide.index_.nearest(where, frame_.n);
        guide.prefetch(state_);
    }

  private:
    friend class Guide;
    /// The vertex of a state just looked up: starts its snapshot's load.
    Vertex(const Guide& guide, StateId state, const glm::vec3& unit_normal)
        : guide_(&guide), state_(state) {
        frame_.n = unit_normal;
        guide.prefetch(state);
    }

    /// The guide of empty vertices: one state without a normal that has learned nothing (Q 0
    /// everywhere) and a fixed share of 0.
    static const Guide& nowhere() {
        static const Guide guide = [] {
            GuideSettings settings;
            settings.share.learned = false;
            settings.share.initial = 0.0f;
            return Guide({StatePoint{}}, settings);
        }();
        return guide;
    }

    const Guide* guide_;
    StateId state_ = 0;
    bool empty_ = false; ///< guide_ is nowhere(); a flag, so the hot branch tests no static
    mutable bool framed_ = false;
    mutable Frame<float> frame_; ///< n from the start, s and t once framed_
};

/// The guide by state: the layer beneath Guide::Vertex, PathLearner and UpdateBuffer, for a
/// renderer that manages states itself, and for tests and benchmarks; states(guide) makes one.
/// Each function is the Guide's private one of the same name, documented there.
/// @tparam G a Guide, or a const one, whose view cannot update. Concurrency: as the Guide's.
template <class G>
class GuideStates {
    using Guide = std::remove_const_t<G>;
    static_assert(std::is_same_v<Guide, rlpg::Guide<typename Guide::PatchLayout>>,
                  "GuideStates views a Guide");
    static constexpr bool writable = !std::is_const_v<G>;

  public:
    explicit GuideStates(G& guide) : guide_(&guide) {}

    [[nodiscard]] StateId lookup(const glm::vec3& position, const glm::vec3& normal) const {
        return guide_->lookup(position, normal);
    }
    void prefetch(StateId state) const { guide_->prefetch(state); }
    [[nodiscard]] Frame<float> frame(StateId state, const glm::vec3& normal) const {
        return guide_->frame(state, normal);
    }
    [[nodiscard]] DirectionSample sample(StateId state, const glm::vec3& normal,
                                         const glm::vec2& u) const {
        return guide_->sample(state, normal, u);
    }
    [[nodiscard]] float pdf(StateId state, const glm::vec3& normal,
                            const glm::vec3& direction) const {
        return guide_->pdf(state, normal, direction);
    }
    [[nodiscard]] float pdf(StateId state, unsigned patch) const {
        return guide_->pdf(state, patch);
    }
    [[nodiscard]] float radiance(StateId state, unsigned patch) const {
        return guide_->radiance(state, patch);
    }
    [[nodiscard]] unsigned patch(StateId state, const glm::vec3& normal,
                                 const glm::vec3& direction) const {
        return guide_->patch(state, normal, direction);
    }
    [[nodiscard]] float reflected(StateId y, float albedo) const {
        return guide_->reflected(y, albedo);
    }
    template <class Bsdf>
    [[nodiscard]] auto reflected(StateId y, const glm::vec3& normal, Bsdf&& bsdf) const {
        return guide_->reflected(y, normal, std::forward<Bsdf>(bsdf));
    }
    template <class Target>
    UpdateStatus update(StateId x, const glm::vec3& normal, const glm::vec3& direction,
                        const Target& target) const {
        return update(x, guide_->patch(x, normal, direction), target);
    }
    template <class Target>
    UpdateStatus update(StateId x, unsigned patch, const Target& target) const {
        static_assert(writable, "update() needs a mutable guide");
        static_assert(std::is_same_v<Target, float> || std::is_same_v<Target, glm::vec3>,
                      "a target is a float (grey) or a glm::vec3 (RGB)");
        if constexpr (writable) {
            return guide_->update(x, patch, target);
        }
    }
    void learn_share(StateId x, float gradient) const {
        static_assert(writable, "learn_share() needs a mutable guide");
        if constexpr (writable) {
            guide_->learn_share(x, gradient);
        }
    }
    void prefetch_update(StateId state, const glm::vec3& normal, const glm::vec3& direction) const {
        guide_->prefetch_update(state, normal, direction);
    }
    void prefetch_update(StateId state, unsigned patch) const {
        guide_->prefetch_update(state, patch);
    }
    [[nodiscard]] const StateIndex& index() const { return guide_->index(); }
    /// The table itself, for loading a saved one and for tests: refresh() the guide after.
    [[nodiscard]] auto& table() const { return guide_->table(); }

  private:
    G* guide_;
};

/// The guide by state (GuideStates), for reading and, from a mutable guide, for learning.
template <class Patches>
[[nodiscard]] GuideStates<Guide<Patches>> states(Guide<Patches>& guide) {
    return GuideStates<Guide<Patches>>(guide);
}
template <class Patches>
[[nodiscard]] GuideStates<const Guide<Patches>> states(const Guide<Patches>& guide) {
    return GuideStates<const Guide<Patches>>(guide);
}

} // namespace rlpg
