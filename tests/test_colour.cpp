#include "support.hpp"

#include <rlpg/colour.hpp>

#include <cmath>
#include <limits>
#include <thread>
#include <vector>

TEST_CASE("a state's colour is the running mean of its targets, then a moving average",
          "[colour]") {
    rlpg::ColourLearner colours(2);
    CHECK(colours.tint(0, rlpg::ColourReduction::luminance) == glm::vec3(1.0f)); // nothing yet
    colours.learn(0, glm::vec3(2.0f, 1.0f, 0.0f));
    colours.learn(0, glm::vec3(4.0f, 3.0f, 0.0f));
    CHECK(colours.mean(0) == glm::vec3(3.0f, 2.0f, 0.0f));
    CHECK(colours.weight(0) == 2.0f);
    CHECK(colours.mean(1) == glm::vec3(0.0f)); // states apart
    // The tint is the mean over its reduction.
    const glm::vec3 tint = colours.tint(0, rlpg::ColourReduction::max);
    CHECK(tint == glm::vec3(1.0f, 2.0f / 3.0f, 0.0f));
    CHECK(rlpg::reduce(colours.tint(0, rlpg::ColourReduction::luminance),
                       rlpg::ColourReduction::luminance) == Approx(1.0f));
    // Black arrivals weigh, but leave the tint's colour.
    colours.learn(0, glm::vec3(0.0f));
    CHECK(colours.weight(0) == 3.0f);
    CHECK(glm::length(colours.tint(0, rlpg::ColourReduction::max) - tint) < 1e-6f);
    // From max_weight on, a constant rate: the colour follows a light that changes.
    for (int i = 0; i < 20000; ++i) {
        colours.learn(1, glm::vec3(0.0f, 0.0f, 1.0f));
    }
    CHECK(colours.weight(1) == rlpg::ColourLearner::max_weight);
    for (int i = 0; i < 20000; ++i) {
        colours.learn(1, glm::vec3(1.0f, 0.0f, 0.0f));
    }
    CHECK(colours.mean(1).r == Approx(1.0f).margin(1e-3));
    CHECK(colours.mean(1).b == Approx(0.0f).margin(1e-3));
}

TEST_CASE("bad colours are ignored, and restore refuses what learn could not reach",
          "[colour][hard]") {
    rlpg::ColourLearner colours(1);
    const float inf = std::numeric_limits<float>::infinity();
    for (const glm::vec3& bad : {glm::vec3(NAN, 1, 1), glm::vec3(1, -1, 1), glm::vec3(inf, 0, 0)}) {
        colours.learn(0, bad);
        CHECK_FALSE(colours.restore(0, bad, 1.0f));
    }
    CHECK(colours.weight(0) == 0.0f);
    CHECK(colours.mean(0) == glm::vec3(0.0f));
    CHECK_FALSE(colours.restore(0, glm::vec3(1.0f), -1.0f));
    CHECK_FALSE(colours.restore(0, glm::vec3(1.0f), rlpg::ColourLearner::max_weight + 1));
    CHECK(colours.restore(0, glm::vec3(0.5f, 0.25f, 0.0f), 7.0f));
    CHECK(colours.mean(0) == glm::vec3(0.5f, 0.25f, 0.0f));
    CHECK(colours.weight(0) == 7.0f);
    // The largest finite colour keeps a finite tint.
    const float big = std::numeric_limits<float>::max();
    CHECK(colours.restore(0, glm::vec3(big, big, 0.0f), 1.0f));
    const glm::vec3 tint = colours.tint(0, rlpg::ColourReduction::mean);
    CHECK((std::isfinite(tint.r) && std::isfinite(tint.g) && std::isfinite(tint.b)));
}

TEST_CASE("threads learning one state's colour keep each channel within its targets' range",
          "[colour][threads]") {
    rlpg::ColourLearner colours(1);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([&colours, t] {
            for (int i = 0; i < 20000; ++i) {
                colours.learn(0, t % 2 ? glm::vec3(1.0f, 0.0f, 0.5f) : glm::vec3(0.0f, 1.0f, 0.5f));
            }
        });
    }
    for (std::thread& t : threads) {
        t.join();
    }
    // Racing learners mix channels of different targets, so the mean leaves the segment
    // between them (r + g = 1) by a little, but never a channel's range: each store is a
    // convex combination of a value in range and a target's channel.
    const glm::vec3 mean = colours.mean(0);
    CHECK((mean.r >= 0.0f && mean.r <= 1.0f && mean.g >= 0.0f && mean.g <= 1.0f));
    CHECK(mean.b == Approx(0.5f).epsilon(1e-4));
    CHECK(mean.r + mean.g == Approx(1.0f).epsilon(0.1));
}
