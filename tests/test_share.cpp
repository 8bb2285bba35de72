#include "support.hpp"

#include <rlpg/q_table.hpp>
#include <rlpg/share.hpp>

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <thread>

namespace {
/// A state whose guide draws x in [0, 1) with density 2x and whose BSDF draws it uniformly,
/// learning from `steps` samples of the mixture whose integrand is
///   guide_part * 2x + (1 - guide_part),
/// which the mixture matches exactly at share guide_part: the KL divergence's minimum. Returns
/// the mean share over the second half of the steps: a single share moves by the noise of
/// every step (about 0.08 at the default rate), its average settles at the minimum.
float learned_share(float guide_part, int steps, const rlpg::ShareSettings& settings) {
    rlpg::ShareLearner learner(1, settings);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    double sum = 0.0;
    for (int i = 0; i < steps; ++i) {
        const float c = learner.share(0);
        const float x = uniform(rng) < c ? std::sqrt(uniform(rng)) : uniform(rng);
        const float guide_pdf = 2.0f * x;
        const float pdf = c * guide_pdf + (1.0f - c);
        const float integrand = guide_part * guide_pdf + (1.0f - guide_part);
        // f_s cos is 1 here, so the sample's weight is 1 / pdf and its target the integrand.
        learner.learn(0, rlpg::ShareLearner::gradient_factor(1.0f / pdf, guide_pdf, pdf, c, c) *
                             integrand);
        sum += i >= steps / 2 ? learner.share(0) : 0.0;
    }
    return float(sum / (steps - steps / 2));
}

rlpg::ShareSettings learning(float initial = 0.5f) {
    rlpg::ShareSettings s;
    s.initial = initial;
    s.min = 0.05f;
    s.max = 0.95f;
    return s;
}
} // namespace

TEST_CASE("a state's share goes where the mixture matches the integrand", "[share]") {
    CHECK(learned_share(0.5f, 20000, learning(0.2f)) == Approx(0.5f).margin(0.03f));
    CHECK(learned_share(0.5f, 20000, learning(0.9f)) == Approx(0.5f).margin(0.03f));
    CHECK(learned_share(0.8f, 20000, learning(0.5f)) == Approx(0.8f).margin(0.03f));
}

TEST_CASE("the gradient factor's mean is the divergence's derivative, a scaled share too",
          "[share]") {
    // The guide draws x in [0, 1) with density 2x, the BSDF uniformly; the integrand is
    // 0.3 2x + 0.7; the mixture's share is scale * sigmoid(theta), as a plastic scales it.
    const auto mixture = [](double c, double x) { return c * 2.0 * x + (1.0 - c); };
    const auto integrand = [](double x) { return 0.3 * 2.0 * x + 0.7; };
    const auto sigmoid = [](double theta) { return 1.0 / (1.0 + std::exp(-theta)); };
    constexpr int cells = 1 << 14;
    for (const double scale : {1.0, 0.5}) {
        for (const double theta : {-1.5, 0.0, 2.0}) {
            // The divergence up to a constant, -integral of f log p, by the midpoint rule.
            const auto divergence = [&](double t) {
                double sum = 0.0;
                for (int i = 0; i < cells; ++i) {
                    const double x = (i + 0.5) / cells;
                    sum -= integrand(x) * std::log(mixture(scale * sigmoid(t), x));
                }
                return sum / cells;
            };
            const double h = 1e-3;
            const double derivative = (divergence(theta + h) - divergence(theta - h)) / (2 * h);
            // The estimate's mean over the mixture's draws: the integral of p g.
            const float share = float(sigmoid(theta));
            const float c = float(scale) * share;
            double mean = 0.0;
            for (int i = 0; i < cells; ++i) {
                const double x = (i + 0.5) / cells;
                const double p = mixture(c, x);
                mean += p * integrand(x) *
                        rlpg::ShareLearner::gradient_factor(float(1.0 / p), float(2.0 * x),
                                                            float(p), c, share);
            }
            INFO("scale " << scale << ", theta " << theta);
            CHECK(mean / cells == Approx(derivative).margin(1e-4));
        }
    }
}

TEST_CASE("a share stops at its bounds where one technique alone is best", "[share]") {
    // The integrand is the guide's density: the guide alone would be exact.
    CHECK(learned_share(1.0f, 20000, learning()) == Approx(0.95f).margin(0.02f));
    // The integrand is the BSDF's.
    CHECK(learned_share(0.0f, 20000, learning()) == Approx(0.05f).margin(0.02f));
}

TEST_CASE("a share that is not learned stays where it started", "[share]") {
    rlpg::ShareSettings fixed;
    fixed.learned = false;
    fixed.initial = 0.75f;
    CHECK(learned_share(1.0f, 1000, fixed) == 0.75f);
    const rlpg::ShareLearner learner(3, learning(0.3f));
    CHECK(learner.share(2) == Approx(0.3f));
}

TEST_CASE("gradients that cannot teach are ignored, never stored", "[share]") {
    rlpg::ShareLearner learner(1, learning(0.5f));
    for (const float bad : {std::numeric_limits<float>::quiet_NaN(), 0.0f, -0.0f, 1e-19f,
                            std::numeric_limits<float>::denorm_min()}) {
        CHECK_FALSE(learner.learn(0, bad));
        CHECK(learner.share(0) == Approx(0.5f));
    }
    // Huge and tiny gradients in turn move theta by about a step each, to a finite share.
    for (const float g : {-std::numeric_limits<float>::infinity(), 1e-18f,
                          -std::numeric_limits<float>::max(), 1.0f}) {
        CHECK(learner.learn(0, g));
        CHECK(std::isfinite(learner.share(0)));
    }
    CHECK(learner.share(0) == Approx(0.5f).margin(0.04f));

    using L = rlpg::ShareLearner;
    CHECK(L::gradient_factor(1.0f, 1.0f, 0.0f, 0.5f, 0.5f) == 0.0f); // no density
    CHECK(L::gradient_factor(1.0f, 1.0f, 1.0f, 1.0f, 1.0f) == 0.0f); // the guide alone
    CHECK(L::gradient_factor(1.0f, 1.0f, 1.0f, 0.0f, 0.5f) == 0.0f); // the BSDF alone
    CHECK(L::gradient_factor(std::numeric_limits<float>::quiet_NaN(), 1.0f, 1.0f, 0.5f, 0.5f) ==
          0.0f);
    // Where the guide's density is above the mixture's, a bright sample asks for more guide.
    CHECK(L::gradient_factor(1.0f, 2.0f, 1.0f, 0.5f, 0.5f) < 0.0f);
    CHECK(L::gradient_factor(1.0f, 0.5f, 1.0f, 0.5f, 0.5f) > 0.0f);
}

TEST_CASE("bad share settings are refused, naming the setting", "[share]") {
    const auto refused = [](auto change) {
        rlpg::ShareSettings s = learning();
        change(s);
        CHECK_THROWS_WITH(rlpg::ShareLearner(1, s), rlpg_test::contains("rlpg::ShareSettings"));
    };
    refused([](rlpg::ShareSettings& s) { s.min = 0.0f; });
    refused([](rlpg::ShareSettings& s) { s.max = 1.0f; });
    refused([](rlpg::ShareSettings& s) { s.min = 0.6f, s.max = 0.4f; });
    refused([](rlpg::ShareSettings& s) { s.initial = 0.99f; });
    refused([](rlpg::ShareSettings& s) { s.learning_rate = 0.0f; });
    refused(
        [](rlpg::ShareSettings& s) { s.learning_rate = std::numeric_limits<float>::infinity(); });
    // Not learned, the bounds do not matter: a renderer may keep any fixed share.
    rlpg::ShareSettings fixed;
    fixed.learned = false;
    fixed.initial = 1.0f;
    CHECK_NOTHROW(rlpg::ShareLearner(1, fixed));
}

namespace {
/// Spins until `counter` reaches `value`, yielding after a while (the machine may be busy).
void wait_for(const std::atomic<int>& counter, int value) {
    for (int spins = 0; counter.load(std::memory_order_acquire) < value; ++spins) {
        if (spins > 1000) {
            std::this_thread::yield();
        }
    }
}
} // namespace

TEST_CASE("litmus: a refresh that takes the change flag sees the share step it stood for",
          "[share][threads]") {
    // The store-buffering shape of Guide::learn_share against refresh(): one thread steps
    // theta, then finds the flag already set and leaves it; the other clears the flag, then
    // reads the share. Forbidden: the flag left clear and the old share read, a step lost until
    // the state changes again. With theta stored relaxed, x86's store buffer allows it: this
    // test then fails in most runs (docs/design.md, "Concurrency").
    rlpg::ShareSettings settings;
    settings.learning_rate = 0.5f;
    rlpg::ShareLearner shares(1, settings);
    rlpg::QTable<1> table(1);
    constexpr int rounds = 200000;
    std::atomic<int> go{0};
    std::atomic<int> done{0};
    std::thread stepper([&] {
        for (int round = 1; round <= rounds; ++round) {
            wait_for(go, round);
            shares.learn(0, round % 2 ? 1.0f : -1.0f);
            table.mark_changed(0);
            done.fetch_add(1, std::memory_order_release);
        }
    });
    int lost = 0;
    for (int round = 1; round <= rounds; ++round) {
        (void)shares.restore(0, 0.0f);
        table.store(0, 0, 0.0f, 0); // the flag set: the stepper leaves it be, unless cleared
        const float before = shares.share(0);
        go.store(round, std::memory_order_release);
        // A delay that sweeps across the stepper's wake-up: the window is a few dozen ns.
        for (int spin = round % 4096; spin > 0; --spin) {
            std::atomic_signal_fence(std::memory_order_seq_cst);
        }
        const bool took = table.take_changed(0);
        const float seen = shares.share(0);
        wait_for(done, round);
        lost += !table.changed(0) && took && seen == before && shares.share(0) != before;
    }
    stepper.join();
    CHECK(lost == 0);
}
