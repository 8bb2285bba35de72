#pragma once
/// @file
/// Fine patches: where a row's light concentrates, a patch splits into Side x Side fine
/// patches, equal steps in both of its (z, phi) coordinates, so that each covers 1 / Side^2 of
/// its solid angle and sampling can aim at a source far smaller than a patch. A pool of rows
/// of fine values, shared by the guide's states, each state holding up to `slots` split
/// patches (docs/design.md, Fine patches).
///
/// Direction ids: a patch k < Patches::count, no_patch = count, and a fine patch j of patch k
/// count + 1 + k Side^2 + j; the guide hands them out and takes them back.
///
/// Concurrency: the table's update() and the const members from any number of threads;
/// build() of different rows beside them (the guide's refresh); split(), release() and
/// resize() alone.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/q_table.hpp"
#include "rlpg/sampler.hpp"
#include "rlpg/state_index.hpp"

namespace rlpg {

struct FinePatchSettings {
    /// Split patches the guide holds per state, on average (0: none): the pool grows with the
    /// states refine() adds.
    float per_state = 0.5f;
    /// A patch splits when its row samples it at least min_gain times as often as a uniform
    /// row would, once it has been visited min_visits times; it merges again when it falls
    /// below min_gain / 2.
    float min_gain = 4.0f;
    std::uint32_t min_visits = 64;
    /// Share of the uniform distribution over a split patch's fine patches: a fine patch whose
    /// light its few visits missed is sampled at least this share as often as its patch alone
    /// would sample it, the variance there at most 1 / uniform_floor times the patch's.
    float uniform_floor = 0.5f;

    [[nodiscard]] bool valid() const {
        return per_state >= 0.0f && per_state <= float(slots_per_state) && min_gain >= 1.0f &&
               min_gain <= 1e6f && uniform_floor > 0.0f && uniform_floor <= 1.0f;
    }
    /// Split patches one state may hold.
    static constexpr unsigned slots_per_state = 4;
};

/// A state's split patches and the pool rows that hold their fine values.
struct FineSlots {
    static constexpr unsigned count = FinePatchSettings::slots_per_state;
    static constexpr std::uint16_t empty = 0xFFFF;
    std::array<std::uint16_t, count> patch{empty, empty, empty, empty};
    std::array<std::uint16_t, count> row{};

    /// The slot of `p`, or count.
    [[nodiscard]] unsigned find(unsigned p) const {
        unsigned slot = count;
        for (unsigned i = 0; i < count; ++i) {
            slot = patch[i] == p ? i : slot;
        }
        return slot;
    }
    [[nodiscard]] unsigned used() const { return count - unsigned(free()); }
    [[nodiscard]] unsigned free() const {
        return unsigned(std::count(patch.begin(), patch.end(), empty));
    }
};

/// @tparam Patches a patch layout whose direction(patch, u) maps [0, 1)^2 onto the patch with
///                 equal areas to equal solid angles and z affine in u.x (PatchGrid), and
///                 invert() its inverse.
/// @tparam Side    fine patches along each coordinate of a split patch
template <class Patches, unsigned Side = 8>
class FinePatches {
    static_assert(Side >= 2 && Side <= 16, "a split patch has 4 to 256 fine patches");

  public:
    static constexpr unsigned side = Side;
    /// Fine patches in a split patch.
    static constexpr unsigned count = Side * Side;
    static constexpr unsigned no_patch = Patches::count;
    static constexpr unsigned first_id = no_patch + 1;
    /// The largest pool: rows are numbered in 16 bits.
    static constexpr std::size_t max_rows = FineSlots::empty;

    [[nodiscard]] static constexpr bool is_fine(unsigned id) { return id > no_patch; }
    /// The patch of a direction id (no_patch stays no_patch).
    [[nodiscard]] static constexpr unsigned patch_of(unsigned id) {
        return is_fine(id) ? (id - first_id) / count : id;
    }
    [[nodiscard]] static constexpr unsigned fine_of(unsigned id) { return (id - first_id) % count; }
    [[nodiscard]] static constexpr unsigned id(unsigned patch, unsigned fine) {
        return first_id + patch * count + fine;
    }
    [[nodiscard]] static constexpr unsigned max_id() { return id(no_patch - 1, count - 1); }

    /// The fine patch of a unit local direction inside its patch.
    [[nodiscard]] static unsigned locate(const glm::vec3& local) {
        const glm::vec2 u = Patches::invert(local).second;
        const auto cell = [](float x) { return std::min(unsigned(x * float(Side)), Side - 1); };
        return cell(u.x) * Side + cell(u.y);
    }
    /// A unit local direction uniform in solid angle inside fine patch `fine` of `patch`.
    [[nodiscard]] static glm::vec3 direction(unsigned patch, unsigned fine, const glm::vec2& u) {
        const glm::vec2 at(float(fine / Side) + u.x, float(fine % Side) + u.y);
        return Patches::direction(patch, at * (1.0f / float(Side)));
    }
    /// The mean cosine over fine band i of `patch` (z affine in u.x: its centre's z).
    [[nodiscard]] static float mean_cosine(unsigned patch, unsigned band) {
        const float u = (float(band) + 0.5f) / float(Side);
        return std::max(0.0f, Patches::direction(patch, glm::vec2(u, 0.5f)).z);
    }

    /// A pool of `rows` rows, all free.
    explicit FinePatches(std::size_t rows = 0) { resize(rows); }

    [[nodiscard]] std::size_t rows() const { return owners_.size(); }
    [[nodiscard]] std::size_t used() const { return rows() - free_.size(); }
    /// The state and patch a row holds, or nullopt where it is free.
    [[nodiscard]] std::optional<std::pair<StateId, unsigned>> owner(std::size_t row) const {
        const Owner& o = owners_[row];
        return o.patch == FineSlots::empty ? std::nullopt
                                           : std::optional(std::pair(o.state, unsigned(o.patch)));
    }

    /// Grows or shrinks the pool to `rows`, keeping the first used rows that fit, renumbered
    /// (owner() tells where each went).
    void resize(std::size_t rows) {
        rows = std::min(rows, max_rows);
        std::optional<QTable<count>> table;
        if (rows > 0) {
            table.emplace(rows);
        }
        std::unique_ptr<Cdf<count>[]> cdfs(new Cdf<count>[rows]);
        std::vector<Owner> owners(rows);
        std::size_t next = 0;
        for (std::size_t r = 0; r < owners_.size() && next < rows; ++r) {
            if (owners_[r].patch == FineSlots::empty) {
                continue;
            }
            for (unsigned j = 0; j < count; ++j) {
                table->store(next, j, table_->value(r, j), table_->visits(r, j));
            }
            cdfs[next] = cdfs_[r];
            owners[next] = owners_[r];
            ++next;
        }
        table_ = std::move(table);
        cdfs_ = std::move(cdfs);
        owners_ = std::move(owners);
        free_.clear();
        for (std::size_t r = rows; r-- > next;) {
            free_.push_back(r);
        }
    }

    /// Splits `patch` of `state` into a free row, every fine value starting at `value`
    /// unvisited. Returns the row, or nullopt when the pool is full.
    std::optional<std::uint16_t> split(StateId state, unsigned patch, float value) {
        if (free_.empty()) {
            return std::nullopt;
        }
        const std::size_t r = free_.back();
        free_.pop_back();
        for (unsigned j = 0; j < count; ++j) {
            table_->store(r, j, value, 0);
        }
        cdfs_[r].set_uniform();
        owners_[r] = {state, std::uint16_t(patch)};
        return std::uint16_t(r);
    }
    void release(std::size_t row) {
        RLPG_ASSERT(owners_[row].patch != FineSlots::empty, "releasing a free row");
        owners_[row] = {};
        free_.push_back(row);
    }
    [[nodiscard]] const Cdf<count>& cdf(std::size_t row) const { return cdfs_[row]; }
    [[nodiscard]] const QTable<count>& table() const { return *table_; }
    [[nodiscard]] QTable<count>& table() { return *table_; }

    /// Rebuilds a row's distribution from its values, each an estimate with prior_visits of
    /// `prior` (its patch's value) mixed in; weighs each by its band's cosine where
    /// `cosine_product` says so. Returns the mean weight: the patch's in its row.
    float build(std::size_t row, float prior, float prior_visits, bool cosine_product,
                float uniform_floor) {
        float values[count];
        std::uint32_t visits[count];
        table_->read_row(row, values, visits);
        const unsigned patch = owners_[row].patch;
        double sum = 0.0;
        for (unsigned j = 0; j < count; ++j) {
            const double n = visits[j];
            const double estimate =
                n + prior_visits > 0.0 ? (n * values[j] + prior_visits * prior) / (n + prior_visits)
                                       : double(values[j]);
            values[j] = float(cosine_product ? estimate * mean_cosine(patch, j / Side) : estimate);
            sum += values[j];
        }
        return cdfs_[row].build(values, uniform_floor) ? float(sum / count) : 0.0f;
    }

    /// Whether every fine value is finite and >= 0 and every used row's distribution valid.
    [[nodiscard]] bool valid() const {
        for (std::size_t r = 0; r < rows(); ++r) {
            if (owners_[r].patch == FineSlots::empty) {
                continue;
            }
            for (unsigned j = 0; j < count; ++j) {
                const float v = table_->value(r, j);
                if (!(v >= 0.0f) || !std::isfinite(v)) {
                    return false;
                }
            }
            if (!cdfs_[r].valid()) {
                return false;
            }
        }
        return true;
    }

    [[nodiscard]] static constexpr std::size_t bytes_per_row() {
        return QTable<count>::row_bytes() + 1 + sizeof(Cdf<count>) + sizeof(Owner) +
               sizeof(std::size_t);
    }
    [[nodiscard]] std::size_t bytes_used() const {
        return sizeof(*this) + rows() * bytes_per_row();
    }

  private:
    struct Owner {
        StateId state = 0;
        std::uint16_t patch = FineSlots::empty;
    };
    std::optional<QTable<count>> table_;
    std::unique_ptr<Cdf<count>[]> cdfs_;
    std::vector<Owner> owners_;
    std::vector<std::size_t> free_; ///< free rows, the lowest last
};

} // namespace rlpg
