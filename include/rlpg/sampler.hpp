#pragma once
/// @file
/// Discrete sampling from a row of weights through its cumulative distribution.
///
/// build() normalizes a row and mixes in a uniform floor: P(k) = (1 - floor) w_k / sum(w) +
/// floor / Size, so that with floor > 0 every patch keeps a positive probability and a guided
/// estimator stays unbiased wherever the BSDF is non-zero. A row that is all zero, or holds a
/// negative, NaN or infinite weight, yields the uniform distribution (and build() says so).
///
/// sample(u) finds the first k with cdf[k] > u by counting the entries at most u (the CDF
/// rises, so the count is k), so that any u in [0, 1) maps to an index in range and never to a
/// zero-probability entry.
///
/// Concurrency: a built Cdf is immutable; any number of threads may sample it. build() must
/// not run while others sample the same object.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "rlpg/assert.hpp"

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

  public:
    static constexpr unsigned size = Size;
    static constexpr float one_minus_epsilon = 1.0f - std::numeric_limits<float>::epsilon() / 2;

    /// The uniform distribution.
    Cdf() { set_uniform(); }

    /// Builds from weights[0 .. Size) with a uniform floor in [0, 1]. Returns false when it
    /// fell back to uniform (all zero or invalid weights).
    bool build(const float* weights, float floor) {
        RLPG_ASSERT(floor >= 0.0f && floor <= 1.0f, "uniform floor outside [0, 1]");
        double total = 0.0;
        for (unsigned k = 0; k < Size; ++k) {
            // Negative and NaN both fail this test; +inf makes the total infinite.
            if (!(weights[k] >= 0.0f)) {
                set_uniform();
                return false;
            }
            total += weights[k];
        }
        if (!(total > 0.0) || !std::isfinite(total)) {
            set_uniform();
            return false;
        }
        const double scale = (1.0 - floor) / total;
        const double uniform = double(floor) / Size;
        double running = 0.0;
        unsigned last_positive = 0;
        for (unsigned k = 0; k < Size; ++k) {
            const double p = weights[k] * scale + uniform;
            running += p;
            cdf_[k] = float(running);
            last_positive = p > 0.0 ? k : last_positive;
        }
        // The last entry with mass ends at exactly 1, so that u < 1 always finds it, and the
        // zero-mass entries after it keep probability 0.
        std::fill(cdf_ + last_positive, cdf_ + Size, 1.0f);
        for (unsigned k = 1; k < Size; ++k) {
            cdf_[k] = std::max(cdf_[k], cdf_[k - 1]);
        }
        return true;
    }

    void set_uniform() {
        for (unsigned k = 0; k < Size; ++k) {
            cdf_[k] = k + 1 == Size ? 1.0f : float(double(k + 1) / Size);
        }
    }

    /// u in [0, 1); values outside are clamped into it, NaN counts as 0.
    [[nodiscard]] DiscreteSample sample(float u) const {
        u = u > 0.0f ? std::min(u, one_minus_epsilon) : 0.0f;
        // Counted, not searched: the blocks whose last entry is at most u, then the entries
        // of the block that holds u. The comparisons are independent and vectorize, where a
        // binary search waits on a load at every level (docs/benchmarks.md, Sampling).
        unsigned first = 0;
        for (unsigned end = block - 1; end + 1 < Size; end += block) {
            first += unsigned(cdf_[end] <= u);
        }
        first *= block;
        unsigned lo = first;
        for (unsigned k = 0; k < block; ++k) {
            lo += unsigned(cdf_[first + k] <= u);
        }
        RLPG_ASSERT(lo < Size, "the last entry is not 1");
        const float begin = lo ? cdf_[lo - 1] : 0.0f;
        const float probability = cdf_[lo] - begin;
        const float remapped = std::min((u - begin) / probability, one_minus_epsilon);
        return {lo, probability, std::max(remapped, 0.0f)};
    }

    [[nodiscard]] float probability(unsigned index) const {
        RLPG_ASSERT(index < Size, "index out of range");
        return cdf_[index] - (index ? cdf_[index - 1] : 0.0f);
    }

    [[nodiscard]] const float* data() const { return cdf_; }

  private:
    /// Entries in a block: the largest power of two that divides Size, up to 32 or a quarter of
    /// Size (the best of the sizes tried at 32, 128 and 512 entries, with and without AVX2).
    static constexpr unsigned largest_block(unsigned b) {
        return b > 1 && (Size % b != 0 || b > std::max(32u, Size / 4)) ? largest_block(b / 2) : b;
    }
    static constexpr unsigned block = largest_block(1u << 30);
    float cdf_[Size];
};

} // namespace rlpg
