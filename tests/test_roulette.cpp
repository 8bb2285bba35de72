#include "support.hpp"

#include <rlpg/roulette.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace {
/// E[copies x weight] over u, exactly: the decision is piecewise constant in u, so a fine
/// midpoint grid integrates it to within one cell.
template <class Decide>
double expected_weight(Decide&& decide) {
    constexpr int cells = 1 << 16;
    double sum = 0.0;
    for (int i = 0; i < cells; ++i) {
        const rlpg::RouletteDecision d = decide((float(i) + 0.5f) / cells);
        sum += double(d.copies) * d.weight;
    }
    return sum / cells;
}

double expected_weight(const rlpg::WeightWindow& window, float expected, float estimate,
                       float min_survival) {
    return expected_weight(
        [&](float u) { return window.decide(expected, estimate, min_survival, u); });
}
} // namespace

TEST_CASE("the window's edges have the asked width around 1", "[roulette]") {
    const rlpg::WeightWindow window({5.0f, 4});
    CHECK(window.lower() == Approx(1.0 / 3.0));
    CHECK(window.upper() == Approx(5.0 / 3.0));
    CHECK(window.upper() / window.lower() == Approx(5.0));
    CHECK((window.lower() + window.upper()) / 2 == Approx(1.0));
}

TEST_CASE("every decision keeps the expected weight at 1: roulette and splitting are unbiased",
          "[roulette]") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (const float width : {1.5f, 5.0f, 20.0f}) {
        for (const unsigned max_split : {1u, 2u, 4u, 16u}) {
            const rlpg::WeightWindow window({width, max_split});
            for (const float ratio : {0.0f, 1e-6f, 0.01f, 0.2f, 0.5f, 1.0f, 1.9f, 2.5f, 7.3f, 40.0f,
                                      1e9f, -1.0f, nan, inf}) {
                for (const float floor : {0.05f, 0.3f, 1.0f, 2.0f, nan}) {
                    INFO("width " << width << ", max_split " << max_split << ", ratio " << ratio
                                  << ", min_survival " << floor);
                    CHECK(expected_weight(window, ratio * 3.0f, 3.0f, floor) ==
                          Approx(1.0).epsilon(2e-4));
                }
            }
        }
    }
}

TEST_CASE("split() and roulette() alone keep the expected weight at 1 - neither does the other's "
          "job",
          "[roulette]") {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const rlpg::WeightWindow window({5.0f, 4});
    for (const float ratio : {0.0f, 0.01f, 0.2f, 1.0f, 1.7f, 3.0f, 7.3f, 1e9f, -1.0f, nan}) {
        INFO("ratio " << ratio);
        CHECK(expected_weight([&](float u) { return window.split(ratio, 1.0f, u); }) ==
              Approx(1.0).epsilon(2e-4));
        CHECK(expected_weight([&](float u) { return window.roulette(ratio, 1.0f, 0.1f, u); }) ==
              Approx(1.0).epsilon(2e-4));
        for (const float u : {0.0f, 0.5f, 0.999f}) {
            CHECK(window.split(ratio, 1.0f, u).copies >= 1);
            CHECK(window.roulette(ratio, 1.0f, 0.1f, u).copies <= 1);
        }
    }
    CHECK(window.split(5.0f, 1.0f, 0.5f).copies == 3);
    CHECK(window.split(1.0f, 1.0f, 0.99f).copies == 1); // inside the window
    CHECK(window.roulette(5.0f, 1.0f, 0.0f, 0.99f).copies == 1);
    CHECK(window.roulette(5.0f, 1.0f, 0.0f, 0.99f).weight == 1.0f);
}

TEST_CASE("a split makes r / upper copies on average, at most max_split, each of weight 1 / copies",
          "[roulette]") {
    // copies x weight is 1 by construction: what a split must get right is how many copies,
    // the stochastic rounding of r / upper, so that each copy's ratio lands in the window.
    const rlpg::WeightWindow window({5.0f, 4});
    for (const float ratio : {2.0f, 2.5f, 3.3f, 4.9f, 6.1f, 100.0f}) {
        constexpr int cells = 1 << 14;
        double copies = 0.0;
        for (int i = 0; i < cells; ++i) {
            const rlpg::RouletteDecision d = window.split(ratio, 1.0f, (float(i) + 0.5f) / cells);
            copies += d.copies;
            REQUIRE(d.weight * float(d.copies) == Approx(1.0f));
        }
        const double wanted = std::min(double(ratio) / window.upper(), 4.0);
        INFO("ratio " << ratio);
        CHECK(copies / cells == Approx(wanted).epsilon(1e-3));
    }
}

TEST_CASE("inside the window a path goes on unchanged - below it plays roulette - above it splits",
          "[roulette]") {
    const rlpg::WeightWindow window({5.0f, 4});
    for (const float u : {0.0f, 0.3f, 0.99f}) {
        const auto inside = window.decide(1.0f, 1.0f, 0.2f, u);
        CHECK(inside.copies == 1);
        CHECK(inside.weight == 1.0f);
    }
    // r = 0.1: survival r / lower = 0.3, above the renderer's 0.2.
    CHECK(window.decide(0.1f, 1.0f, 0.2f, 0.29f).copies == 1);
    CHECK(window.decide(0.1f, 1.0f, 0.2f, 0.29f).weight == Approx(1.0 / 0.3));
    CHECK(window.decide(0.1f, 1.0f, 0.2f, 0.31f).copies == 0);
    // The renderer's survival is a floor: the window never kills more often.
    CHECK(window.decide(0.01f, 1.0f, 0.5f, 0.49f).copies == 1);
    CHECK(window.decide(0.01f, 1.0f, 0.5f, 0.49f).weight == Approx(2.0));
    // r = 5: r / upper = 3 copies of weight 1/3.
    const auto split = window.decide(5.0f, 1.0f, 0.2f, 0.5f);
    CHECK(split.copies == 3);
    CHECK(split.weight == Approx(1.0 / 3.0));
    // Far above the window: max_split copies, never more.
    CHECK(window.decide(1e6f, 1.0f, 0.2f, 0.99f).copies == 4);
    CHECK(window.decide(1e6f, 1.0f, 0.2f, 0.99f).weight == Approx(0.25));
}

TEST_CASE("a survival floor of 0 lets the window alone decide, and ends paths Q calls dark",
          "[roulette][hard]") {
    const rlpg::WeightWindow window({5.0f, 4});
    for (const float floor : {0.0f, -1.0f}) {
        CHECK(expected_weight(window, 0.2f, 1.0f, floor) == Approx(1.0).epsilon(2e-4));
        // Certain death where nothing is expected: unbiased only if Q is right, which is why
        // renderers pass their own roulette's survival instead.
        CHECK(expected_weight(window, 0.0f, 1.0f, floor) == 0.0);
    }
}

TEST_CASE("without information the renderer's roulette decides alone", "[roulette][hard]") {
    const rlpg::WeightWindow window;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (const auto& [expected, estimate] : std::vector<std::pair<float, float>>{{1.0f, 0.0f},
                                                                                 {1.0f, -1.0f},
                                                                                 {1.0f, nan},
                                                                                 {1.0f, inf},
                                                                                 {nan, 1.0f},
                                                                                 {-1.0f, 1.0f},
                                                                                 {inf, 1.0f},
                                                                                 {0.0f, 1.0f},
                                                                                 {1e30f, 1e-30f}}) {
        INFO(expected << " against " << estimate);
        CHECK(window.decide(expected, estimate, 0.25f, 0.24f).copies == 1);
        CHECK(window.decide(expected, estimate, 0.25f, 0.24f).weight == Approx(4.0));
        CHECK(window.decide(expected, estimate, 0.25f, 0.26f).copies == 0);
        CHECK(window.decide(expected, estimate, 1.0f, 0.99f).copies == 1);
    }
}

TEST_CASE("a window that is no window is refused, naming the setting", "[roulette][hard]") {
    for (const float width : {1.0f, 0.5f, -2.0f, std::numeric_limits<float>::quiet_NaN(),
                              std::numeric_limits<float>::infinity()}) {
        CHECK_THROWS_WITH(rlpg::WeightWindow({width, 4}), rlpg_test::contains("width"));
    }
    CHECK_THROWS_WITH(rlpg::WeightWindow({5.0f, 0}), rlpg_test::contains("max_split"));
}
