#pragma once
/// @file
/// Discrete sampling from a row of weights through its cumulative distribution, with a uniform
/// floor: P(k) = (1 - floor) w_k / sum(w) + floor / Size. Probabilities are whole multiples of
/// 2^-16 in 16-bit running counts (four cache lines for 128 entries); an entry with any weight
/// keeps at least one unit, and sample() and probability() report the stored probability,
/// the one drawn from. A row that is all zero or holds a negative, NaN or infinite weight is
/// uniform (docs/design.md, Snapshots).
///
/// Concurrency: a built Cdf is immutable and any number of threads may sample it; build() must
/// not run while others sample the same object.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "rlpg/assert.hpp"
#include "rlpg/detail/sum.hpp"

namespace rlpg {

/// Result of a discrete sample.
struct DiscreteSample {
    unsigned index;
    float probability;
    /// u mapped back to [0, 1) within the chosen entry, to reuse as a fresh uniform number.
    float remapped;
};

template <unsigned Size>
class Cdf {
    static_assert(Size > 0, "a distribution needs at least one entry");
    static_assert(Size <= 4096, "at 2^-16 resolution, entries of more than 4096 lose their shape");

  public:
    static constexpr unsigned size = Size;
    /// Units in the whole distribution: every probability is a multiple of 1 / resolution.
    static constexpr std::uint32_t resolution = 1u << 16;
    static constexpr float one_minus_epsilon = 1.0f - std::numeric_limits<float>::epsilon() / 2;

    /// The uniform distribution.
    Cdf() { set_uniform(); }

    /// Builds from weights[0 .. Size) with a uniform floor in [0, 1]. Returns false when it
    /// fell back to uniform (all zero or invalid weights).
    bool build(const float* weights, float floor) {
        double total;
        return build(weights, floor, total);
    }
    /// The same, reporting the weights' sum in `total` (0 where it fell back to uniform), for
    /// a caller that needs it too and would otherwise add the row up again.
    bool build(const float* weights, float floor, double& total) {
        RLPG_ASSERT(floor >= 0.0f && floor <= 1.0f, "uniform floor outside [0, 1]");
        bool non_negative = true;
        for (unsigned k = 0; k < Size; ++k) {
            non_negative &= weights[k] >= 0.0f; // negative and NaN both fail; +inf passes
        }
        total = detail::sum_in_lanes<double>(
            Size, [&](unsigned k) { return double(weights[k]); }); // +inf makes it infinite
        if (!non_negative || !(total > 0.0) || !std::isfinite(total)) {
            total = 0.0;
            set_uniform();
            return false;
        }
        const double scale = (1.0 - floor) / total;
        const double uniform = double(floor) / Size;
        const auto share = [&](unsigned k) { return weights[k] * scale + uniform; };
        // Rounding the running sum gives each entry its share to within one unit and makes the
        // units add up; entries with mass that got none then take one from the largest. The
        // shares add up to 1 to within a few ulps, far below half a unit, so the sum ends at
        // the whole without being divided by its own total.
        std::uint32_t units[Size];
        double running = 0.0;
        std::uint32_t previous = 0;
        std::uint32_t owed = 0;
        for (unsigned k = 0; k < Size; ++k) {
            running += share(k);
            const std::uint32_t end = k + 1 < Size ? round_to_units(running) : resolution;
            units[k] = end - previous;
            previous = end;
            if (units[k] == 0 && share(k) > 0.0) {
                units[k] = 1;
                ++owed;
            }
        }
        // At most Size - 1 units are owed, and the largest entry holds resolution / Size or
        // more: a round or two pays the debt.
        while (owed > 0) {
            const unsigned largest = unsigned(std::max_element(units, units + Size) - units);
            const std::uint32_t paid = std::min(owed, units[largest] - 1);
            units[largest] -= paid;
            owed -= paid;
        }
        set_units(units);
        return true;
    }

    void set_uniform() {
        std::uint32_t units[Size];
        for (unsigned k = 0; k < Size; ++k) {
            units[k] = std::uint32_t((std::uint64_t(k + 1) * resolution) / Size -
                                     (std::uint64_t(k) * resolution) / Size);
        }
        set_units(units);
    }

    /// u in [0, 1); values outside are clamped into it, NaN counts as 0.
    [[nodiscard]] DiscreteSample sample(float u) const {
        u = u > 0.0f ? std::min(u, one_minus_epsilon) : 0.0f;
        const float position = u * float(resolution); // exact: a power of two
        const std::uint16_t unit = std::uint16_t(position);
        // Counted, not searched: the blocks whose last count is at most the unit, then the
        // counts of the block that holds it. The comparisons are independent and vectorize,
        // where a binary search waits on a load at every level (docs/benchmarks.md, Sampling).
        unsigned first = 0;
        for (unsigned end = block - 1; end + 1 < Size; end += block) {
            first += unsigned(ends_[end] <= unit);
        }
        first *= block;
        // 32-bit lanes, though 16-bit ones are a little faster: GCC at -O3 has added 16-bit
        // comparisons as their masks (-1 each) in a path it specialised for u = 0, wrong code
        // that tests/test_sampler.cpp catches.
        unsigned in_block = 0;
        for (unsigned i = 0; i < block; ++i) {
            in_block += unsigned(ends_[first + i] <= unit);
        }
        unsigned k = first + in_block;
        // The counts from the last entry with mass on are stored as resolution - 1, which
        // the last unit reaches.
        k = std::min(k, unsigned(last_));
        const std::uint32_t begin = begin_of(k);
        const std::uint32_t units = end_of(k) - begin;
        const float remapped = (position - float(begin)) / float(units);
        return {k, float(units) * unit_probability, std::min(remapped, one_minus_epsilon)};
    }

    [[nodiscard]] float probability(unsigned index) const {
        RLPG_ASSERT(index < Size, "index out of range");
        return float(end_of(index) - begin_of(index)) * unit_probability;
    }

    /// True if the counts describe a distribution (they rise, to the whole at the last entry
    /// with mass): what build() makes, for checks against stray writes.
    [[nodiscard]] bool valid() const {
        if (last_ >= Size || end_of(last_) <= begin_of(last_)) {
            return false;
        }
        for (unsigned k = 1; k < Size; ++k) {
            if (ends_[k] < ends_[k - 1] || (k >= last_ && ends_[k] != resolution - 1)) {
                return false;
            }
        }
        return ends_[last_] == resolution - 1;
    }

  private:
    static constexpr float unit_probability = 1.0f / float(resolution);

    /// Stores running counts; units[k] > 0 for some k, and they sum to resolution.
    void set_units(const std::uint32_t* units) {
        std::uint32_t running = 0;
        for (unsigned k = 0; k < Size; ++k) {
            running += units[k];
            last_ = units[k] ? std::uint16_t(k) : last_;
            // The whole, 2^16, does not fit: resolution - 1 stands for it (see end_of).
            ends_[k] = std::uint16_t(std::min(running, resolution - 1));
        }
    }
    /// A fraction of the whole in [0, 1 + a few ulps], in units rounded half up and at most
    /// the whole: std::round for x >= 0, inlined (std::round is a library call).
    [[nodiscard]] static std::uint32_t round_to_units(double fraction) {
        const double x = fraction * resolution;
        const double whole = std::floor(x);
        return std::min(std::uint32_t(whole) + std::uint32_t(x - whole >= 0.5), resolution);
    }
    [[nodiscard]] std::uint32_t begin_of(unsigned k) const { return k ? ends_[k - 1] : 0; }
    [[nodiscard]] std::uint32_t end_of(unsigned k) const {
        return ends_[k] + std::uint32_t(k == last_); // no branch: the last is stored as 2^16 - 1
    }

    /// Entries in a block: the largest power of two that divides Size, up to 32 (a cache line
    /// of counts) or a quarter of Size (the best of the sizes tried at 32, 128 and 512 entries,
    /// with and without AVX2).
    static constexpr unsigned largest_block(unsigned b) {
        return b > 1 && (Size % b != 0 || b > std::max(32u, Size / 4)) ? largest_block(b / 2) : b;
    }
    static constexpr unsigned block = largest_block(1u << 30);
    std::uint16_t ends_[Size];
    std::uint16_t last_ = 0; ///< the last entry with mass
};

} // namespace rlpg
