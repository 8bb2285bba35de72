#pragma once
/// @file
/// The state index: which state a surface point belongs to. The nearest state among those whose
/// normal is compatible with the point's (dot >= min_normal_cos, or either normal zero), else
/// the nearest of all: a point on one side of a wall never learns in a row facing the other
/// way. Lookup::by_cell (the default) answers by a grid's cells instead of the Voronoi cells:
/// a hash and one load. Lookup::exact answers exactly, by a nanoflann 3D k-d tree behind a
/// sparse grid cache, filled by the first query in each cell, that is exact too. Memory follows
/// the cells paths visit (docs/design.md, States).
///
/// Concurrency: nearest() and every const member from any number of threads (the cache fills
/// lock-free, insert-only); construction, move and destruction alone.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <nanoflann.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/detail/counter.hpp"
#include "rlpg/detail/prefetch.hpp"
#include "rlpg/frame.hpp"
#include "rlpg/points.hpp"

namespace rlpg {

using StateId = std::uint32_t;

/// One cached answer of Lookup::by_cell: a cell's centre, the face it was asked for (2 axis + 1
/// if the normal's major component is negative) and the state that answers it: where queries
/// landed (StateIndex::for_each_answer).
struct Arrival {
    glm::vec3 centre;
    unsigned face;
    StateId state;
};

/// How a query finds its state.
enum class Lookup : std::uint8_t {
    /// The nearest compatible state: Voronoi cells with the normal rule (see the file comment).
    exact,
    /// The default: the state nearest to the query's cache cell's centre among those
    /// compatible with the major axis of the query's normal. A hash and one load; the same
    /// answer for any thread count, cached or not (docs/design.md, Lookup by cell). A query
    /// with a zero normal, or beyond the grid, gets the exact answer.
    by_cell,
};

struct StateIndexSettings {
    /// A state is compatible with a query when the cosine between their normals is at least
    /// this. 0.5 (60 degrees) accepts the spread of normals over one state's cell on curved
    /// surfaces and rejects perpendicular and opposite surfaces.
    float min_normal_cos = 0.5f;
    /// Edge of a cache cell, in units of the median nearest-neighbour spacing of the states.
    float cell_size_factor = 1.0f;
    /// Edge of a cache cell in the scene's units, when > 0, in place of cell_size_factor.
    float cell_size = 0.0f;
    /// Upper bound on cached cells (under Lookup::by_cell, on cached answers: a cell's for each
    /// axis asked); 0: default_max_cells(states, lookup). Past it, queries in new cells go to
    /// the tree.
    std::size_t max_cached_cells = 0;
    Lookup lookup = Lookup::by_cell;
};

/// Four cells per state up to 16384 cells (65536 under Lookup::by_cell), and one per state
/// beyond. Paths visit more cells than there are states, and at one a state a room sends many
/// of its queries to the tree; a larger table stops fitting in the caches (docs/defaults.md,
/// the cache). An answer by cell is 12 bytes that the tree query a full cache would make
/// anyway fills, where an exact cell also holds a candidate list that costs a radius search
/// to build.
[[nodiscard]] constexpr std::size_t default_max_cells(std::size_t states, Lookup lookup) {
    const std::size_t small =
        std::min<std::size_t>(4 * states, lookup == Lookup::by_cell ? 65536 : 16384);
    return states > small ? states : small;
}

namespace detail {

#if defined(NANOFLANN_VERSION) && NANOFLANN_VERSION >= 0x150
using NanoflannSearchParams = nanoflann::SearchParameters;
using NanoflannMatch = nanoflann::ResultItem<std::uint32_t, float>;
#else
using NanoflannSearchParams = nanoflann::SearchParams;
using NanoflannMatch = std::pair<std::uint32_t, float>;
#endif

/// nanoflann's dataset concept over our own points.
struct StatePointCloud {
    const std::vector<StatePoint>* points;
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return points->size(); }
    [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t axis) const {
        return (*points)[i].position[int(axis)];
    }
    template <class Box>
    bool kdtree_get_bbox(Box&) const {
        return false;
    }
};

using StateTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, StatePointCloud>,
                                        StatePointCloud, 3, std::uint32_t>;

inline float distance2(const glm::vec3& a, const glm::vec3& b) {
    const glm::vec3 d = a - b;
    return glm::dot(d, d);
}

} // namespace detail

class StateIndex {
  public:
    /// Throws std::invalid_argument for an empty set, a non-finite position or normal, a normal
    /// neither unit length nor zero, more than 2^32 - 1 states, or a setting out of range (the
    /// message names it).
    explicit StateIndex(std::vector<StatePoint> points, const StateIndexSettings& settings = {})
        : impl_(std::make_unique<Impl>(std::move(points), settings)) {}

    /// A position with its cache cell, found once for the stages of a lookup (locate(),
    /// prefetch_candidates(), nearest()), which would each hash the position again otherwise.
    /// One from another index still gets the exact answer: a cell's list proves its answer
    /// for a query anywhere, or leaves it to the tree. Under Lookup::by_cell it gets the answer
    /// of this grid's cell of the same integer coordinates, which need not hold the position.
    class Location {
        friend class StateIndex;

      public:
        /// False beyond the grid's 2^20 cells an axis, where the tree answers every lookup.
        [[nodiscard]] bool in_grid() const { return key_ != no_key; }

      private:
        glm::vec3 position_{0.0f};
        glm::vec3 cell_{0.0f};  ///< the cell's integer coordinates
        std::uint64_t key_ = 0; ///< no_key: beyond the grid, the tree answers
        std::size_t home_slot_ = 0;
    };

    /// The state a surface point belongs to (see the file comment); cached, exact. The normal
    /// is unit length, or zero for none (asserted).
    [[nodiscard]] StateId nearest(const glm::vec3& position, const glm::vec3& normal) const {
        return impl_->nearest(impl_->locate(position), normal);
    }
    /// The same for a located position: the lookup in stages, for a renderer that has work to
    /// put between its dependent loads. locate() as soon as the hit point is known: it starts
    /// loading the cell's cache slot. prefetch_candidates() after some work: it reads the slot
    /// and starts loading the cell's first candidates (under Lookup::by_cell, which has none,
    /// it does nothing). nearest() after more. Any position may be located, and no answer
    /// depends on the stages.
    [[nodiscard]] Location locate(const glm::vec3& position) const {
        Location where = impl_->locate(position);
        impl_->prefetch_slot(where);
        return where;
    }
    void prefetch_candidates(const Location& where) const { impl_->prefetch_candidates(where); }
    [[nodiscard]] StateId nearest(const Location& where, const glm::vec3& normal) const {
        return impl_->nearest(where, normal);
    }
    /// The same answer from the k-d tree alone: the reference the cache is tested against.
    [[nodiscard]] StateId nearest_uncached(const glm::vec3& position,
                                           const glm::vec3& normal) const {
        return impl_->nearest_in_tree(position, normal);
    }

    [[nodiscard]] std::size_t size() const { return impl_->points.size(); }
    [[nodiscard]] const StatePoint& point(StateId id) const { return impl_->points[id]; }
    [[nodiscard]] const StateIndexSettings& settings() const { return impl_->settings; }
    [[nodiscard]] float cell_size() const { return impl_->cell_size; }
    /// The centre of a located position's cache cell, which Lookup::by_cell answers for; the
    /// position itself beyond the grid.
    [[nodiscard]] glm::vec3 cell_centre(const Location& where) const {
        return where.key_ == no_key ? where.position_ : impl_->cell_centre(where.cell_);
    }
    /// Cells in the cache; under Lookup::by_cell, answers (a cell's for each axis asked).
    [[nodiscard]] std::size_t cached_cells() const {
        return impl_->cells_used.load(std::memory_order_relaxed);
    }
    /// Lookups the k-d tree answered, nearest_uncached() among them: those the cache could
    /// not answer (a full cache, a position beyond the grid; under Lookup::exact a cell whose
    /// list proves nothing for the position, under Lookup::by_cell a zero normal) and, under
    /// Lookup::by_cell, the first query of each cell and axis, which fills its slot. A share
    /// of the lookups that stays high once the cache has filled says max_cached_cells is too
    /// small for the scene.
    [[nodiscard]] std::uint64_t tree_queries() const { return impl_->tree_queries.load(); }
    /// Bytes held: points, tree nodes, cache table and cached cells.
    [[nodiscard]] std::size_t bytes_used() const { return impl_->bytes_used(); }
    /// Under Lookup::by_cell, the most bytes_used() can reach with `states` states: the points,
    /// the tree, the cache table, which holds every cached answer.
    [[nodiscard]] static std::size_t bytes_for(std::size_t states,
                                               const StateIndexSettings& settings) {
        RLPG_ASSERT(settings.lookup == Lookup::by_cell, "bytes_for needs Lookup::by_cell");
        const std::size_t max_cells = settings.max_cached_cells
                                          ? settings.max_cached_cells
                                          : default_max_cells(states, settings.lookup);
        // nanoflann: an index a point, at most one leaf a point and as many inner nodes, and a
        // pool block.
        const std::size_t tree = states * (sizeof(std::uint32_t) + 2 * tree_node_bytes) + 8192;
        return sizeof(Impl) + states * sizeof(StatePoint) + tree +
               capacity_for(max_cells, true) * sizeof(AnswerBucket);
    }
    /// Under Lookup::by_cell, f(Arrival) for every cached answer: a cell and axis that a query
    /// asked for, and its state. Where the paths landed, for refinement (refinement.hpp). May
    /// run concurrently with lookups, which it then sees in part.
    template <class F>
    void for_each_answer(F&& f) const {
        for (std::size_t b = 0; impl_->answers && b <= impl_->slot_mask; ++b) {
            const AnswerBucket& bucket = impl_->answers[b];
            for (unsigned lane = 0; lane < AnswerBucket::lanes; ++lane) {
                const std::uint64_t key = bucket.key[lane].load(std::memory_order_relaxed);
                const StateId plus_one =
                    bucket.state_plus_one[lane].load(std::memory_order_relaxed);
                if (key != no_key && plus_one != 0) {
                    const std::uint64_t cell = (key >> face_bits) - 1;
                    const std::uint64_t mask = (std::uint64_t(1) << key_bits) - 1;
                    const glm::vec3 c(
                        float(std::int64_t((cell >> 2 * key_bits) & mask) - key_offset),
                        float(std::int64_t((cell >> key_bits) & mask) - key_offset),
                        float(std::int64_t(cell & mask) - key_offset));
                    f(Arrival{impl_->cell_centre(c), unsigned(key & ((1u << face_bits) - 1)),
                              plus_one - 1});
                }
            }
        }
    }

  private:
    /// A cell's candidates, four to a block of two cache lines, one array per coordinate: a
    /// block's distances and normal tests are computed together and without a branch per
    /// candidate, which mispredicted often enough to cost more than the arithmetic. Blocks of
    /// eight are slower where the lists are out of cache (docs/benchmarks.md, Lookup).
    static constexpr unsigned block_size = 4;
    struct alignas(64) CandidateBlock {
        float x[block_size], y[block_size], z[block_size];
        float nx[block_size], ny[block_size], nz[block_size];
        StateId id[block_size];
        /// Distance from the cell's centre to the next block's nearest candidate.
        float next_distance;
        /// Bit i: lane i's state has no normal, and is compatible with every query.
        std::uint32_t without_normal;
    };
    /// A cached cell, kept in its hash slot so that a lookup costs two dependent loads: the
    /// slot, then its candidates. The claiming thread writes reach and blocks before it
    /// publishes the candidates (release); readers read them after loading the pointer
    /// (acquire).
    struct Slot {
        static constexpr unsigned lanes = 1; ///< keys a slot holds (probe())
        std::atomic<std::uint64_t> key[lanes]{};
        std::atomic<const CandidateBlock*> candidates{nullptr};
        float reach = 0.0f; ///< the list holds every state this near the cell's centre
        std::uint32_t blocks = 0;
    };
    /// Under Lookup::by_cell, answers are kept per cell and signed axis (major_face), since
    /// most cells are asked for one axis, their surface's: five to a cache line, the bucket
    /// that the cell's hash picks for all its axes and that locate() prefetches. An answer is
    /// stored as the state's id + 1 by the first query that needs it (0: not yet stored);
    /// racing queries compute the same answer, so a plain store publishes it.
    struct alignas(64) AnswerBucket {
        static constexpr unsigned lanes = 5;
        std::atomic<std::uint64_t> key[lanes]{}; ///< the cell's key << face_bits | its face
        std::atomic<StateId> state_plus_one[lanes]{};
    };
    static constexpr std::uint64_t no_key = 0;
    static constexpr std::size_t tree_node_bytes = 64;
    /// Buckets for max_cells: at most half the slots in use, or four fifths of the answers;
    /// with room for the threads that claim at once past the bound.
    static constexpr std::size_t capacity_for(std::size_t max_cells, bool by_cell) {
        const std::size_t wanted = by_cell ? (max_cells + 64 + 3) / 4 : 2 * max_cells + 64;
        std::size_t capacity = 16;
        while (capacity < wanted) {
            capacity *= 2;
        }
        return capacity;
    }
    static constexpr int face_bits = 3;
    static constexpr int key_bits = 20; // three axes, the empty key's offset and a face: 64 bits
    static constexpr std::int64_t key_offset = std::int64_t(1) << (key_bits - 1);
    static_assert(3 * key_bits + 1 + face_bits <= 64, "a cell's key and face exceed 64 bits");

    struct Impl {
        std::vector<StatePoint> points;
        StateIndexSettings settings;
        detail::StatePointCloud cloud{&points};
        detail::StateTree tree;
        glm::vec3 origin{0.0f};
        float cell_size = 1.0f;
        /// A product rounds like the quotient up to rounding_slack, which half_diagonal holds.
        float inverse_cell_size = 1.0f;
        float half_diagonal = 0.0f;
        float rounding_slack = 0.0f; ///< bounds the rounding of a distance in the scene's scale
        std::size_t max_cells = 0;
        std::size_t slot_mask = 0;
        int slot_shift = 64;                     ///< 64 - log2(slot count)
        std::unique_ptr<Slot[]> slots;           ///< Lookup::exact
        std::unique_ptr<AnswerBucket[]> answers; ///< Lookup::by_cell
        mutable std::atomic<std::size_t> cells_used{0};
        mutable std::atomic<std::size_t> cached_blocks{0};
        mutable detail::Counter tree_queries;

        Impl(std::vector<StatePoint> input, const StateIndexSettings& s)
            : points(check(std::move(input), s)), settings(s),
              tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
            glm::vec3 lo = points[0].position;
            glm::vec3 hi = lo;
            for (const StatePoint& p : points) {
                lo = glm::min(lo, p.position);
                hi = glm::max(hi, p.position);
            }
            cell_size = settings.cell_size > 0.0f
                            ? settings.cell_size
                            : settings.cell_size_factor * typical_spacing(lo, hi);
            inverse_cell_size = 1.0f / cell_size;
            origin = lo;
            // Slack for the rounding of a query's cell coordinates, in the scene's own scale.
            const float magnitude = glm::max(glm::length(lo), glm::length(hi)) + cell_size;
            rounding_slack = 8.0f * magnitude * std::numeric_limits<float>::epsilon();
            half_diagonal = 0.5f * std::sqrt(3.0f) * cell_size * 1.001f + rounding_slack;
            max_cells = settings.max_cached_cells
                            ? settings.max_cached_cells
                            : default_max_cells(points.size(), settings.lookup);
            const bool by_cell = settings.lookup == Lookup::by_cell;
            const std::size_t capacity = capacity_for(max_cells, by_cell);
            slot_mask = capacity - 1;
            slot_shift = 64;
            for (std::size_t c = capacity; c > 1; c /= 2) {
                --slot_shift;
            }
            if (by_cell) {
                answers = std::make_unique<AnswerBucket[]>(capacity);
            } else {
                slots = std::make_unique<Slot[]>(capacity);
            }
        }
        Impl(const Impl&) = delete;
        Impl& operator=(const Impl&) = delete;
        ~Impl() {
            for (std::size_t i = 0; slots && i <= slot_mask; ++i) {
                delete[] slots[i].candidates.load(std::memory_order_relaxed);
            }
        }

        static std::vector<StatePoint> check(std::vector<StatePoint> points,
                                             const StateIndexSettings& s) {
            if (points.empty()) {
                throw std::invalid_argument("rlpg::StateIndex: the point set is empty");
            }
            if (points.size() >= std::numeric_limits<StateId>::max()) {
                throw std::invalid_argument("rlpg::StateIndex: more than 2^32 - 1 states");
            }
            for (const StatePoint& p : points) {
                if (!detail::finite(p.position) || !detail::finite(p.normal)) {
                    throw std::invalid_argument("rlpg::StateIndex: a state point is not finite");
                }
                if (!unit_or_zero(p.normal)) {
                    throw std::invalid_argument(
                        "rlpg::StateIndex: a state point's normal is neither unit length nor zero");
                }
            }
            if (!(s.min_normal_cos >= -1.0f && s.min_normal_cos <= 1.0f)) {
                throw std::invalid_argument("rlpg::StateIndex: min_normal_cos must be in [-1, 1]");
            }
            if (std::uint64_t(s.max_cached_cells) > (std::uint64_t(1) << 32)) {
                throw std::invalid_argument(
                    "rlpg::StateIndex: max_cached_cells must be at most 2^32");
            }
            if (!(s.cell_size_factor > 0.0f) || !std::isfinite(s.cell_size_factor)) {
                throw std::invalid_argument(
                    "rlpg::StateIndex: cell_size_factor must be finite and > 0");
            }
            if (!(s.cell_size >= 0.0f) || !std::isfinite(s.cell_size)) {
                throw std::invalid_argument("rlpg::StateIndex: cell_size must be finite and >= 0");
            }
            if (s.lookup != Lookup::exact && s.lookup != Lookup::by_cell) {
                throw std::invalid_argument(
                    "rlpg::StateIndex: lookup is neither exact nor by_cell");
            }
            return points;
        }

        /// Median distance to the nearest distinct position, over up to 1024 states; scale-free.
        /// Coincident states (one per side of a two-sided surface) do not count.
        float typical_spacing(const glm::vec3& lo, const glm::vec3& hi) const {
            const std::size_t n = points.size();
            const std::size_t probes = std::min<std::size_t>(n, 1024);
            constexpr std::size_t k = 16;
            std::vector<float> spacing;
            spacing.reserve(probes);
            for (std::size_t j = 0; j < probes && n > 1; ++j) {
                const glm::vec3& p = points[j * n / probes].position;
                std::uint32_t ids[k];
                float d2[k];
                const std::size_t found = tree.knnSearch(&p.x, k, ids, d2);
                const float* distinct =
                    std::find_if(d2, d2 + found, [](float d) { return d > 0.0f; });
                if (distinct != d2 + found) {
                    spacing.push_back(std::sqrt(*distinct));
                }
            }
            if (!spacing.empty()) {
                std::nth_element(spacing.begin(),
                                 spacing.begin() + std::ptrdiff_t(spacing.size() / 2),
                                 spacing.end());
                return spacing[spacing.size() / 2];
            }
            const float extent = glm::length(hi - lo);
            return extent > 0.0f ? extent / std::cbrt(float(n)) : 1.0f;
        }

        bool compatible(const glm::vec3& state_normal, const glm::vec3& query_normal) const {
            return normals_compatible(state_normal, query_normal, settings.min_normal_cos);
        }

        /// nanoflann's result-set concept, keeping the nearest compatible state only: the
        /// tree prunes by the best compatible distance so far, so one traversal is exact.
        struct NearestCompatible {
            // Newer nanoflann asks a result set for its types.
            using DistanceType = float;
            using IndexType = std::uint32_t;
            const Impl& impl;
            const glm::vec3& normal;
            float best2 = std::numeric_limits<float>::infinity();
            StateId best = std::numeric_limits<StateId>::max();
            [[nodiscard]] float worstDist() const { return best2; }
            [[nodiscard]] bool full() const {
                return best2 < std::numeric_limits<float>::infinity();
            }
            void sort() const {}
            bool addPoint(float d2, std::uint32_t id) {
                if (d2 < best2 && impl.compatible(impl.points[id].normal, normal)) {
                    best2 = d2;
                    best = id;
                }
                return true;
            }
        };

        /// Zero means "no normal"; anything else must be unit length for the cosine rule.
        static bool unit_or_zero(const glm::vec3& n) {
            return detail::is_zero(n) || detail::near_unit(n);
        }

        StateId nearest_in_tree(const glm::vec3& position, const glm::vec3& normal) const {
            RLPG_ASSERT(detail::finite(position), "non-finite query position");
            tree_queries.add();
            NearestCompatible result{*this, normal};
            (void)tree.findNeighbors(result, &position.x, detail::NanoflannSearchParams());
            if (result.full()) {
                return result.best;
            }
            StateId id = 0;
            float d2;
            (void)tree.knnSearch(&position.x, 1, &id, &d2);
            return id;
        }

        /// The key of the cell holding `position`, and the cell's coordinates in `c`.
        bool cell_key(const glm::vec3& position, std::uint64_t& key, glm::vec3& c) const {
            c = glm::floor((position - origin) * inverse_cell_size);
            key = 0;
            for (int axis = 0; axis < 3; ++axis) {
                const float shifted = c[axis] + float(key_offset);
                if (!(shifted >= 0.0f && shifted < float(std::int64_t(1) << key_bits))) {
                    return false;
                }
                key = (key << key_bits) | std::uint64_t(shifted);
            }
            key += 1; // 0 marks an empty slot
            return true;
        }

        glm::vec3 cell_centre(const glm::vec3& c) const { return origin + (c + 0.5f) * cell_size; }

        /// Fills a claimed slot with every state that can answer a query in its cell.
        void build_cell(Slot& slot, const glm::vec3& c) const {
            const glm::vec3 centre = cell_centre(c);
            std::uint32_t id;
            float d2;
            (void)tree.knnSearch(&centre.x, 1, &id, &d2);
            const float reach = std::sqrt(d2) + 2.0f * half_diagonal;
            std::vector<detail::NanoflannMatch> matches;
            (void)tree.radiusSearch(&centre.x, reach * reach * 1.0001f, matches,
                                    detail::NanoflannSearchParams());
            struct Candidate {
                StateId id;
                float centre_distance;
            };
            std::vector<Candidate> order(matches.size());
            for (std::size_t i = 0; i < matches.size(); ++i) {
                const glm::vec3& p = points[matches[i].first].position;
                order[i] = {matches[i].first, std::sqrt(detail::distance2(p, centre))};
            }
            // Nearest to the centre first, for the scan's stop rule.
            std::sort(order.begin(), order.end(), [](const Candidate& a, const Candidate& b) {
                return a.centre_distance < b.centre_distance ||
                       (a.centre_distance == b.centre_distance && a.id < b.id);
            });
            const std::size_t blocks = (order.size() + block_size - 1) / block_size;
            auto* candidates = new CandidateBlock[blocks];
            for (std::size_t i = 0; i < blocks * block_size; ++i) {
                // The last block is padded with copies of the last candidate: a repeat cannot
                // be strictly nearer than itself, so it never changes the answer.
                const Candidate& k = order[std::min(i, order.size() - 1)];
                const StatePoint& p = points[k.id];
                CandidateBlock& b = candidates[i / block_size];
                const std::size_t lane = i % block_size;
                b.x[lane] = p.position.x;
                b.y[lane] = p.position.y;
                b.z[lane] = p.position.z;
                b.nx[lane] = p.normal.x;
                b.ny[lane] = p.normal.y;
                b.nz[lane] = p.normal.z;
                if (lane == 0) {
                    b.without_normal = 0;
                }
                b.without_normal |= std::uint32_t(detail::is_zero(p.normal)) << lane;
                b.id[lane] = k.id;
            }
            for (std::size_t j = 0; j < blocks; ++j) {
                candidates[j].next_distance = j + 1 < blocks
                                                  ? order[(j + 1) * block_size].centre_distance
                                                  : std::numeric_limits<float>::infinity();
            }
            slot.reach = reach;
            slot.blocks = std::uint32_t(blocks);
            slot.candidates.store(candidates, std::memory_order_release);
            cached_blocks.fetch_add(blocks, std::memory_order_relaxed);
        }

        /// Fibonacci hashing: the product's top bits depend on every bit of the key.
        std::size_t home_slot(std::uint64_t key) const {
            return std::size_t((key * 0x9E3779B97F4A7C15ull) >> slot_shift);
        }

        /// Where a located position's probe starts, masked: another index's Location may point
        /// past this one's slots.
        std::size_t home_slot(const Location& where) const { return where.home_slot_ & slot_mask; }

        /// The filled slot of a located cell, built if this thread is first to claim it; null
        /// when another thread is still building it or the cache is full.
        const Slot* find_cell(const Location& where) const {
            const Place<Slot> place = probe(slots.get(), where, where.key_);
            if (place.bucket && place.claimed) {
                build_cell(*place.bucket, where.cell_);
                return place.bucket;
            }
            return place.bucket && place.bucket->candidates.load(std::memory_order_acquire)
                       ? place.bucket
                       : nullptr;
        }

        /// Where a key is kept: its bucket (a Slot or an AnswerBucket) and lane.
        template <class Bucket>
        struct Place {
            Bucket* bucket = nullptr; ///< null: the key is new and the cache is full
            unsigned lane = 0;
            bool claimed = false; ///< the key was new, and this call claimed its lane
        };

        /// The place of `key` in `table`, probed from the located cell's home bucket and
        /// claimed if the key is new and the cache has room. Keys are never removed, so the
        /// first empty lane ends the search.
        template <class Bucket>
        Place<Bucket> probe(Bucket* table, const Location& where, std::uint64_t key) const {
            for (std::size_t index = home_slot(where);; index = (index + 1) & slot_mask) {
                Bucket& bucket = table[index];
                for (unsigned lane = 0; lane < Bucket::lanes; ++lane) {
                    std::atomic<std::uint64_t>& slot_key = bucket.key[lane];
                    std::uint64_t seen = slot_key.load(std::memory_order_acquire);
                    if (seen == no_key) {
                        if (cells_used.load(std::memory_order_relaxed) >= max_cells) {
                            return {};
                        }
                        if (slot_key.compare_exchange_strong(seen, key,
                                                             std::memory_order_acq_rel)) {
                            cells_used.fetch_add(1, std::memory_order_relaxed);
                            return {&bucket, lane, true};
                        }
                    }
                    if (seen == key) {
                        return {&bucket, lane, false};
                    }
                }
            }
        }

        /// 2 axis + 1 if the component is negative, for the normal's largest component.
        /// In integers, from the bits (magnitudes order as theirs do): the axis changes from
        /// surface to surface, and branches on it (glm's indexing is a switch) mispredicted.
        static unsigned major_face(const glm::vec3& n) {
            const std::uint32_t bx = detail::float_bits(n.x);
            const std::uint32_t by = detail::float_bits(n.y);
            const std::uint32_t bz = detail::float_bits(n.z);
            const std::uint32_t magnitude = 0x7fffffffu;
            const std::uint32_t ax = bx & magnitude, ay = by & magnitude, az = bz & magnitude;
            const std::uint32_t x = std::uint32_t(ax >= ay) & std::uint32_t(ax >= az);
            const std::uint32_t y = (1u - x) & std::uint32_t(ay >= az);
            const std::uint32_t z = 1u - x - y;
            const std::uint32_t negative = ((bx & -x) | (by & -y) | (bz & -z)) >> 31;
            return 2u * (2u - 2u * x - y) + negative;
        }

        StateId answer_by_cell(const glm::vec3& c, unsigned face) const {
            glm::vec3 axis(0.0f);
            axis[int(face / 2)] = face % 2 ? -1.0f : 1.0f;
            return nearest_in_tree(cell_centre(c), axis);
        }

        /// 1 + the bucket's lane that holds `key`, or 0: without a branch per lane, since the
        /// lane varies from cell to cell and mispredicted. A key is in one lane at most
        /// (probe() claims each once).
        template <std::size_t... Lane>
        static unsigned lane_plus_one(const AnswerBucket& bucket, std::uint64_t key,
                                      std::index_sequence<Lane...>) {
            return ((unsigned(bucket.key[Lane].load(std::memory_order_relaxed) == key) *
                     unsigned(Lane + 1)) |
                    ...);
        }

        StateId nearest_by_cell(const Location& where, const glm::vec3& normal) const {
            if (where.key_ == no_key || detail::is_zero(normal)) {
                return nearest_in_tree(where.position_, normal);
            }
            const unsigned face = major_face(normal);
            const std::uint64_t key = where.key_ << face_bits | face;
            // Most answers are in the home bucket, whose lanes are all compared; no lane found
            // reads lane 0 and masks it off.
            const AnswerBucket& home = answers[home_slot(where)];
            const unsigned lane =
                lane_plus_one(home, key, std::make_index_sequence<AnswerBucket::lanes>());
            const StateId in_home =
                home.state_plus_one[lane - (lane != 0)].load(std::memory_order_relaxed) &
                (StateId(0) - StateId(lane != 0));
            if (in_home) {
                return in_home - 1;
            }
            const Place<AnswerBucket> place = probe(answers.get(), where, key);
            if (!place.bucket) {
                return answer_by_cell(where.cell_, face);
            }
            std::atomic<StateId>& cached = place.bucket->state_plus_one[place.lane];
            const StateId seen = cached.load(std::memory_order_relaxed);
            if (seen) {
                return seen - 1;
            }
            const StateId answer = answer_by_cell(where.cell_, face);
            cached.store(answer + 1, std::memory_order_relaxed);
            return answer;
        }

        Location locate(const glm::vec3& position) const {
            Location where;
            // By component: a renderer has often just stored its hit point so, and one wider
            // load of two of those stores waits for them to reach the cache, where loads of
            // their own size take their values from the store buffer.
            where.position_ = glm::vec3(position.x, position.y, position.z);
            if (cell_key(position, where.key_, where.cell_)) {
                where.home_slot_ = home_slot(where.key_);
            } else {
                where.key_ = no_key;
            }
            return where;
        }

        void prefetch_slot(const Location& where) const {
            if (where.key_ != no_key) {
                if (answers) {
                    detail::prefetch(&answers[home_slot(where)], 1);
                    return;
                }
                const Slot* slot = &slots[home_slot(where)];
                detail::prefetch(slot, 1);
                detail::prefetch(reinterpret_cast<const char*>(slot + 1) - 1, 1);
            }
        }

        void prefetch_candidates(const Location& where) const {
            if (slots && where.key_ != no_key) {
                const Slot& slot = slots[home_slot(where)];
                if (slot.key[0].load(std::memory_order_relaxed) == where.key_) {
                    const CandidateBlock* b = slot.candidates.load(std::memory_order_acquire);
                    if (b) {
                        detail::prefetch(b, sizeof(CandidateBlock));
                    }
                }
            }
        }

        StateId nearest(const Location& where, const glm::vec3& normal) const {
            RLPG_ASSERT(unit_or_zero(normal), "query normal neither unit length nor zero");
            if (answers) {
                return nearest_by_cell(where, normal);
            }
            const glm::vec3& position = where.position_;
            const Slot* cell = where.key_ != no_key ? find_cell(where) : nullptr;
            // A cell's list is empty only where distances overflow.
            if (cell && cell->blocks) {
                // The stop bound carries slack for the rounding of the distances.
                const float offset =
                    std::sqrt(detail::distance2(position, cell_centre(where.cell_))) * 1.0001f +
                    4.0f * rounding_slack;
                const bool any_normal = detail::is_zero(normal);
                const float min_cos = settings.min_normal_cos;
                // The nearest compatible candidate so far, as the bits of its squared distance
                // (non-negative floats order as their bits do) above its place in the cell:
                // one integer minimum, free of branches, keeps the first of equal distances.
                std::uint64_t best = ~std::uint64_t(0);
                float best2 = std::numeric_limits<float>::infinity();
                const CandidateBlock* blocks = cell->candidates.load(std::memory_order_relaxed);
                for (std::uint32_t j = 0;; ++j) {
                    const CandidateBlock& b = blocks[j];
                    for (unsigned i = 0; i < block_size; ++i) {
                        const float dx = b.x[i] - position.x;
                        const float dy = b.y[i] - position.y;
                        const float dz = b.z[i] - position.z;
                        const float cosine =
                            b.nx[i] * normal.x + b.ny[i] * normal.y + b.nz[i] * normal.z;
                        const bool ok =
                            (cosine >= min_cos) | any_normal | bool((b.without_normal >> i) & 1u);
                        const std::uint64_t ranked =
                            std::uint64_t(detail::float_bits(dx * dx + dy * dy + dz * dz)) << 32 |
                            (j * block_size + i);
                        best = std::min(best, ranked | (std::uint64_t(ok) - 1));
                    }
                    best2 = detail::bits_float(std::uint32_t(best >> 32));
                    // By the triangle inequality no later candidate can be nearer.
                    // Squared, so that no square root waits on the block's minimum.
                    const float later = b.next_distance * (1.0f / 1.0001f) - offset;
                    if (j + 1 == cell->blocks || (later > 0.0f && later * later > best2)) {
                        break;
                    }
                }
                // No state outside the list is nearer than reach - |query - centre|.
                const float proven = cell->reach - offset;
                if (proven > 0.0f && best2 <= proven * proven) {
                    const std::uint32_t k = std::uint32_t(best);
                    return blocks[k / block_size].id[k % block_size];
                }
            }
            return nearest_in_tree(position, normal);
        }

        std::size_t bytes_used() const {
            // nanoflann 1.4 declares usedMemory non-const; it only reads.
            auto& tree_view = const_cast<detail::StateTree&>(tree);
            return sizeof(*this) + points.capacity() * sizeof(StatePoint) +
                   tree_view.usedMemory(tree_view) +
                   (slot_mask + 1) * (answers ? sizeof(AnswerBucket) : sizeof(Slot)) +
                   cached_blocks.load(std::memory_order_relaxed) * sizeof(CandidateBlock);
        }
    };

    std::unique_ptr<Impl> impl_;
};

} // namespace rlpg
