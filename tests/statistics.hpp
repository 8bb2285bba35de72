#pragma once
// The statistics the tests share: Sidak-corrected chi-square tests and a seeded generator.

#include <string>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace rlpg_test {

/// Significance for one of `tests` chi-square tests such that all of them together have
/// false-failure probability `alpha` (Sidak correction).
inline double sidak_alpha(double alpha, int tests) {
    return 1.0 - std::pow(1.0 - alpha, 1.0 / tests);
}

/// Regularized upper incomplete gamma function Q(a, x), series below a + 1, continued fraction
/// above (Lentz's method).
inline double gamma_q(double a, double x) {
    if (x <= 0.0) {
        return 1.0;
    }
    const double log_prefix = a * std::log(x) - x - std::lgamma(a);
    if (x < a + 1.0) {
        double term = 1.0 / a;
        double sum = term;
        for (int n = 1; n < 10000 && std::abs(term) > 1e-16 * std::abs(sum); ++n) {
            term *= x / (a + n);
            sum += term;
        }
        return 1.0 - sum * std::exp(log_prefix);
    }
    const double tiny = 1e-300;
    double b = x + 1.0 - a;
    double c = 1.0 / tiny;
    double d = 1.0 / b;
    double h = d;
    for (int i = 1; i < 10000; ++i) {
        const double an = -i * (i - a);
        b += 2.0;
        d = an * d + b;
        d = std::abs(d) < tiny ? tiny : d;
        c = b + an / c;
        c = std::abs(c) < tiny ? tiny : c;
        d = 1.0 / d;
        const double step = d * c;
        h *= step;
        if (std::abs(step - 1.0) < 1e-15) {
            break;
        }
    }
    return std::exp(log_prefix) * h;
}

struct ChiSquareResult {
    bool passed;
    double p_value;
    std::string reason;
};

/// Pearson's chi-square test of observed counts against expected counts. Cells expecting fewer
/// than 5 samples are pooled; any sample in a cell of zero expectation fails outright.
inline ChiSquareResult chi_square(const std::vector<double>& observed,
                                  const std::vector<double>& expected, double significance) {
    std::vector<std::size_t> order(observed.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
        order[i] = i;
        if (expected[i] == 0.0 && observed[i] > 0.0) {
            return {false, 0.0, "a sample fell in a cell of zero probability"};
        }
    }
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return expected[a] < expected[b]; });
    double chi2 = 0.0;
    int cells = 0;
    double pooled_observed = 0.0;
    double pooled_expected = 0.0;
    for (const std::size_t i : order) {
        if (expected[i] == 0.0) {
            continue;
        }
        if (expected[i] < 5.0 || pooled_expected > 0.0) {
            pooled_observed += observed[i];
            pooled_expected += expected[i];
            if (pooled_expected < 5.0) {
                continue;
            }
            chi2 += (pooled_observed - pooled_expected) * (pooled_observed - pooled_expected) /
                    pooled_expected;
            pooled_observed = pooled_expected = 0.0;
        } else {
            chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
        }
        ++cells;
    }
    if (pooled_expected > 0.0) {
        chi2 += (pooled_observed - pooled_expected) * (pooled_observed - pooled_expected) /
                pooled_expected;
        ++cells;
    }
    if (cells < 2) {
        return {true, 1.0, "too few cells to test"};
    }
    const double p = gamma_q(0.5 * (cells - 1), 0.5 * chi2);
    return {p >= significance, p, p >= significance ? "" : "chi-square rejected"};
}

/// A small, fast, seeded generator (SplitMix64), so that tests are reproducible everywhere.
struct Random {
    std::uint64_t state;
    explicit Random(std::uint64_t seed) : state(seed) {}
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1).
    float uniform() { return float(next() >> 40) * 0x1.0p-24f; }
    double uniform_double() { return double(next() >> 11) * 0x1.0p-53; }
};

} // namespace rlpg_test
