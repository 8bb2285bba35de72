#pragma once
/// @file
/// Sums over a row in independent partial sums.

namespace rlpg::detail {

/// term(0) + ... + term(n - 1), in `Lanes` partial sums joined pairwise at the end. A single
/// running sum waits an add's latency for every term (the compiler may not reorder floating
/// point); the lanes do not wait on each other, and vectorize. The order is fixed, so the
/// result does not change from run to run.
template <class T, unsigned Lanes = 8, class Term>
[[nodiscard]] T sum_in_lanes(unsigned n, Term&& term) {
    static_assert(Lanes > 0 && (Lanes & (Lanes - 1)) == 0, "lanes must be a power of two");
    T lane[Lanes] = {};
    unsigned k = 0;
    for (; k + Lanes <= n; k += Lanes) {
        for (unsigned j = 0; j < Lanes; ++j) {
            lane[j] += term(k + j);
        }
    }
    for (unsigned j = 0; k + j < n; ++j) {
        lane[j] += term(k + j);
    }
    for (unsigned width = Lanes / 2; width > 0; width /= 2) {
        for (unsigned j = 0; j < width; ++j) {
            lane[j] += lane[j + width];
        }
    }
    return lane[0];
}

} // namespace rlpg::detail
