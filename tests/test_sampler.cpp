#include "support.hpp"

#include <rlpg/sampler.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace {
template <unsigned N>
void check_distribution(const rlpg::Cdf<N>& cdf, const std::vector<double>& expected_p,
                        rlpg_test::Random& random, double significance) {
    const int samples = 50000;
    std::vector<double> observed(N, 0.0);
    for (int i = 0; i < samples; ++i) {
        const auto s = cdf.sample(random.uniform());
        REQUIRE(s.index < N);
        REQUIRE(s.probability == cdf.probability(s.index));
        REQUIRE(s.probability > 0.0f);
        observed[s.index] += 1;
    }
    std::vector<double> expected(N);
    for (unsigned k = 0; k < N; ++k) {
        expected[k] = expected_p[k] * samples;
    }
    const auto result = rlpg_test::chi_square(observed, expected, significance);
    INFO("p = " << result.p_value << " " << result.reason);
    REQUIRE(result.passed);
}

/// Random rows of N entries, each sampled and chi-square tested against its probabilities.
template <unsigned N>
void check_random_rows(int rows, std::uint64_t seed) {
    const double significance = rlpg_test::sidak_alpha(0.01, rows);
    rlpg_test::Random random(seed);
    for (int r = 0; r < rows; ++r) {
        std::vector<float> w(N);
        for (unsigned k = 0; k < N; ++k) {
            // A mix of dense, sparse (many exact zeros) and peaked rows.
            const float u = random.uniform();
            w[k] = r % 3 == 0 ? u : (r % 3 == 1 ? (u < 0.8f ? 0.0f : u) : 1.0f);
        }
        if (r % 3 == 2) {
            w[random.next() % N] = 1e6f; // one patch a million times the rest
        }
        const float floor = r % 2 ? 0.0f : 0.1f;
        rlpg::Cdf<N> cdf;
        REQUIRE(cdf.build(w.data(), floor));
        double total = 0.0;
        for (const float x : w) {
            total += x;
        }
        // Each entry within one unit of its share, but those with mass below one unit, which
        // get one unit, lent by the largest entries.
        const double unit = 1.0 / rlpg::Cdf<N>::resolution;
        unsigned lent = 0;
        double paid = 0.0;
        std::vector<double> p(N);
        for (unsigned k = 0; k < N; ++k) {
            const double target = (1.0 - floor) * w[k] / total + floor / N;
            p[k] = cdf.probability(k);
            INFO(N << " entries, row " << r << ", entry " << k);
            if (target > 0.0 && target < unit) {
                CHECK(p[k] == unit);
                ++lent;
            } else {
                CHECK(p[k] <= target + unit);
                paid += std::max(0.0, target - unit - p[k]);
            }
        }
        CHECK(paid <= lent * unit + 1e-12);
        INFO(N << " entries, row " << r);
        check_distribution(cdf, p, random, significance);
    }
}
} // namespace

TEST_CASE("sample() follows the row's probabilities (chi-square, Sidak over all rows)",
          "[sampler]") {
    check_random_rows<128>(60, 23);
}

namespace {
/// Where each entry ends: the running sum of its probabilities, exact (they are multiples of
/// 2^-16).
template <unsigned N>
std::vector<float> entry_ends(const rlpg::Cdf<N>& cdf) {
    std::vector<float> ends(N);
    float running = 0.0f;
    for (unsigned k = 0; k < N; ++k) {
        running += cdf.probability(k);
        ends[k] = running;
    }
    return ends;
}

/// The definition sample() implements: the first entry whose end exceeds u.
unsigned first_above(const std::vector<float>& ends, float u) {
    unsigned k = 0;
    while (k + 1 < ends.size() && !(ends[k] > u)) {
        ++k;
    }
    return k;
}

template <unsigned N>
void check_against_definition(std::uint64_t seed) {
    rlpg_test::Random random(seed);
    for (int r = 0; r < 20; ++r) {
        std::vector<float> w(N);
        for (unsigned k = 0; k < N; ++k) {
            const float u = random.uniform();
            w[k] = r % 2 ? u : (u < 0.7f ? 0.0f : u); // dense, or with runs of zeros
        }
        w[random.next() % N] = 1.0f;
        rlpg::Cdf<N> cdf;
        REQUIRE(cdf.build(w.data(), r % 4 < 2 ? 0.0f : 0.05f));
        const std::vector<float> ends = entry_ends(cdf);
        REQUIRE(ends.back() == 1.0f);
        std::vector<float> us;
        for (const float end : ends) { // every boundary, and just below it
            us.push_back(end);
            us.push_back(std::nextafter(end, 0.0f));
        }
        for (int i = 0; i < 200; ++i) {
            us.push_back(random.uniform());
        }
        for (const float u : us) {
            if (u < 1.0f) {
                INFO(N << " entries, row " << r << ", u = " << u);
                const rlpg::DiscreteSample s = cdf.sample(u);
                const unsigned k = first_above(ends, u);
                REQUIRE(s.index == k);
                const float begin = k ? ends[k - 1] : 0.0f;
                REQUIRE(s.remapped >= 0.0f);
                REQUIRE(s.remapped < 1.0f);
                REQUIRE(std::abs(s.remapped - (u - begin) / s.probability) <= 1e-5f);
            }
        }
    }
}
} // namespace

// sample() counts blocks, then entries: blocks of one at 7 entries, one block at 32, blocks
// of 32 at 96 and 128, blocks of 128 at 512.
TEST_CASE("sample() picks the first entry above u, at sizes with other blocks", "[sampler]") {
    check_against_definition<7>(41);
    check_against_definition<32>(43);
    check_against_definition<96>(47);
    check_against_definition<128>(53);
    check_against_definition<512>(59);
}

TEST_CASE("zero-probability entries are never chosen, at any u", "[sampler]") {
    const float w[8] = {0, 0, 3, 0, 0, 1, 0, 0};
    rlpg::Cdf<8> cdf;
    REQUIRE(cdf.build(w, 0.0f));
    const float edge = std::nextafter(1.0f, 0.0f);
    CHECK(cdf.sample(0.0f).index == 2);
    CHECK(cdf.sample(edge).index == 5);
    CHECK(cdf.sample(0.75f).index == 5); // u on a boundary belongs to the upper entry
    CHECK(cdf.sample(std::nextafter(0.75f, 0.0f)).index == 2);
    CHECK(cdf.sample(1.0f).index == 5); // clamped into [0, 1)
    CHECK(cdf.sample(-3.0f).index == 2);
    CHECK(cdf.sample(NAN).index < 8);
    for (int i = 0; i <= 1000; ++i) {
        const auto s = cdf.sample(std::min(float(i) / 1000.0f, edge));
        CHECK((s.index == 2 || s.index == 5));
        CHECK(s.remapped >= 0.0f);
        CHECK(s.remapped < 1.0f);
    }
}

TEST_CASE("remapped u is uniform within the chosen entry", "[sampler]") {
    const float w[4] = {1, 2, 3, 4};
    rlpg::Cdf<4> cdf;
    REQUIRE(cdf.build(w, 0.0f));
    rlpg_test::Random random(29);
    std::vector<double> observed(10, 0.0);
    int chosen = 0;
    for (int i = 0; i < 100000; ++i) {
        const auto s = cdf.sample(random.uniform());
        if (s.index == 2) {
            observed[std::min(9, int(s.remapped * 10))] += 1;
            ++chosen;
        }
    }
    const std::vector<double> expected(10, chosen / 10.0);
    CHECK(rlpg_test::chi_square(observed, expected, 0.01).passed);
}

TEST_CASE("invalid rows fall back to uniform", "[sampler]") {
    const float inf = std::numeric_limits<float>::infinity();
    const std::vector<std::vector<float>> rows{
        {0, 0, 0, 0}, {1, NAN, 1, 1}, {1, inf, 1, 1}, {1, -1, 1, 1}, {1e38f, 1e38f, 1e38f, 1e38f}};
    for (const auto& row : rows) {
        rlpg::Cdf<4> cdf;
        cdf.build(row.data(), 0.0f);
        for (unsigned k = 0; k < 4; ++k) {
            CHECK(cdf.probability(k) == 0.25f);
        }
    }
    rlpg::Cdf<4> cdf;
    CHECK_FALSE(cdf.build(rows[1].data(), 0.1f));
    CHECK(cdf.build(rows[4].data(), 0.1f)); // huge but finite: the double sum copes
    // The weights' sum, for the caller that needs it: 0 where the row fell back.
    for (const auto& row : rows) {
        double total = -1.0;
        const bool built = cdf.build(row.data(), 0.1f, total);
        CHECK(total == (built ? 4.0 * double(1e38f) : 0.0));
    }
    const float w[4] = {1, 2, 0, 0.5f};
    double total = 0.0;
    REQUIRE(cdf.build(w, 0.25f, total));
    CHECK(total == 3.5);
}

TEST_CASE("denormal and tiny weights stay well defined", "[sampler]") {
    const float tiny = std::numeric_limits<float>::denorm_min();
    const float w[4] = {tiny, 0, tiny, 3 * tiny};
    rlpg::Cdf<4> cdf;
    REQUIRE(cdf.build(w, 0.0f));
    const double unit = 1.0 / rlpg::Cdf<4>::resolution;
    CHECK(cdf.probability(0) == Approx(0.2).margin(unit));
    CHECK(cdf.probability(1) == 0.0f);
    CHECK(cdf.probability(3) == Approx(0.6).margin(unit));
    rlpg_test::Random random(31);
    check_distribution(cdf, {0.2, 0.0, 0.2, 0.6}, random, 0.01);
}

TEST_CASE("a one-entry distribution always answers 0", "[sampler]") {
    const float w[1] = {5};
    rlpg::Cdf<1> cdf;
    REQUIRE(cdf.build(w, 0.5f));
    CHECK(cdf.sample(0.7f).index == 0);
    CHECK(cdf.sample(0.7f).probability == 1.0f);
    CHECK(cdf.sample(0.7f).remapped == Approx(0.7f));
    CHECK_THROWS_AS(cdf.build(w, 1.5f), rlpg_test::AssertionFailure);
}

TEST_CASE("16-bit counts: exact uniform rows, whole sums, and a unit for every entry with mass",
          "[sampler][hard]") {
    const double unit = 1.0 / rlpg::Cdf<128>::resolution;
    rlpg::Cdf<128> uniform;
    CHECK(uniform.valid());
    for (unsigned k = 0; k < 128; ++k) {
        CHECK(uniform.probability(k) == 1.0f / 128); // a power of two divides the whole
    }
    rlpg::Cdf<7> odd;
    for (unsigned k = 0; k < 7; ++k) {
        CHECK(odd.probability(k) == Approx(1.0 / 7).margin(unit));
    }
    CHECK(entry_ends(odd).back() == 1.0f);

    // The most any row can owe: every entry but one below a unit, at the largest size.
    std::vector<float> w(4096, 1e-30f);
    w[1234] = 1e30f;
    w[77] = 0.0f;
    rlpg::Cdf<4096> extreme;
    REQUIRE(extreme.build(w.data(), 0.0f));
    CHECK(extreme.valid());
    CHECK(entry_ends(extreme).back() == 1.0f);
    CHECK(extreme.probability(77) == 0.0f);
    CHECK(extreme.probability(0) == float(unit));
    CHECK(extreme.probability(4095) == float(unit));
    CHECK(extreme.probability(1234) == float(1.0 - 4094 * unit));
    rlpg_test::Random random(37);
    for (int i = 0; i < 1000; ++i) {
        CHECK(extreme.sample(random.uniform()).index != 77);
    }

    // Trailing entries without mass: the last unit belongs to the last entry with mass.
    const float tail[8] = {1, 0, 2, 1, 0, 0, 0, 0};
    rlpg::Cdf<8> cdf;
    REQUIRE(cdf.build(tail, 0.0f));
    CHECK(cdf.valid());
    CHECK(cdf.sample(std::nextafter(1.0f, 0.0f)).index == 3);
    CHECK(cdf.sample(0.74999f).index == 2);
    CHECK(cdf.sample(0.75f).index == 3);
    for (unsigned k = 4; k < 8; ++k) {
        CHECK(cdf.probability(k) == 0.0f);
    }
}

TEST_CASE("every entry holds its share to within a unit and the units make the whole",
          "[sampler]") {
    // The running sum is rounded without dividing by its own total (which is 1 to within
    // ulps): every entry's probability stays within one unit of its share, but for the largest
    // (in units), which lends a unit to each entry with mass that rounded to none.
    const double unit = 1.0 / rlpg::Cdf<128>::resolution;
    rlpg_test::Random random(41);
    for (int r = 0; r < 3000; ++r) {
        std::vector<float> w(128);
        for (float& x : w) {
            const float u = random.uniform();
            // Dense, sparse, spiky (a few entries own the row) and tiny beside large.
            x = r % 4 == 0   ? u
                : r % 4 == 1 ? (u < 0.9f ? 0.0f : u)
                : r % 4 == 2 ? std::pow(u, 30.0f) * 1e6f
                             : (u < 0.5f ? 1e-30f * u : 1e5f * u);
        }
        const float floor = r % 3 == 0 ? 0.0f : (r % 3 == 1 ? 0.1f : 0.5f);
        rlpg::Cdf<128> cdf;
        if (!cdf.build(w.data(), floor)) {
            continue; // an all-zero row, uniform by definition
        }
        REQUIRE(cdf.valid());
        double total = 0.0;
        for (const float x : w) {
            total += x;
        }
        const auto share = [&](unsigned k) {
            return w[k] * (1.0 - floor) / total + double(floor) / 128;
        };
        double sum = 0.0;
        int beyond_a_unit = 0; // the lender, one entry at most
        for (unsigned k = 0; k < 128; ++k) {
            sum += cdf.probability(k);
            CHECK((cdf.probability(k) > 0.0f) == (share(k) > 0.0));
            const double error = std::abs(cdf.probability(k) - share(k));
            if (share(k) >= unit && error > unit * (1 + 1e-9)) {
                ++beyond_a_unit;
                INFO("row " << r << ", entry " << k);
                CHECK(error <= 128 * unit); // it lends a unit to each of the others at most
            }
        }
        CHECK(sum == 1.0);
        CHECK(beyond_a_unit <= 1);
    }
}
