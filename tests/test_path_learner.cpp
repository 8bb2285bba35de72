#include "support.hpp"

#include <rlpg/path_learner.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <thread>
#include <vector>

namespace {
using Patches = rlpg::HemispherePatches<8, 16>;
using Guide = rlpg::Guide<Patches>;
using Learner = rlpg::PathLearner<Guide>;
using Vertex = Guide::Vertex;

const glm::vec3 up(0, 0, 1);

/// One state at the origin facing up: every vertex of these tests is that state, as every
/// point of a furnace is alike.
Guide one_state(const rlpg::GuideSettings& settings = {}) {
    return Guide({{glm::vec3(0.0f), up}}, settings);
}
/// The same, learning as `learns` says.
Guide one_state(rlpg::LearnedRadiance learns) {
    rlpg::GuideSettings settings;
    settings.learns = learns;
    return one_state(settings);
}

/// The entry a fresh table learned exactly, since the first update of an entry under the
/// harmonic rate replaces it with the target.
float entry(const Guide& guide, unsigned patch) {
    return rlpg::states(guide).table().value(0, patch);
}

constexpr unsigned some_patch = 37;
} // namespace

TEST_CASE("a target is the emission and weights along the path to the next guided vertex",
          "[learner]") {
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner learner(guide);
    CHECK(learner.learning());
    CHECK_FALSE(learner.pending());
    learner.scatter(x, some_patch);
    CHECK(learner.pending());
    learner.pass_through(0.5f, 0.8f); // a glass vertex that glows a little
    learner.pass_through(0.25f, 0.5f);
    learner.arrive(2.0f, 3.0f, 7.0f); // y: emission, reflected, and a light sample left out
    CHECK_FALSE(learner.pending());
    CHECK(entry(guide, some_patch) == Approx(0.5 + 0.8 * 0.25 + 0.8 * 0.5 * (2.0 + 3.0)));
    CHECK(rlpg::states(guide).table().visits(0, some_patch) == 1);
    // The RGB overloads reduce by luminance: grey stays itself.
    learner.scatter(x, some_patch + 1);
    learner.pass_through(glm::vec3(0.0f), glm::vec3(0.5f));
    learner.arrive(glm::vec3(1.0f), glm::vec3(1.0f), glm::vec3(9.0f));
    CHECK(entry(guide, some_patch + 1) == 0.5f * (1.0f + 1.0f));
}

TEST_CASE("colour is carried to the end and reduced once: the luminance of the product",
          "[learner][colour]") {
    const auto luminance = [](const glm::vec3& c) {
        return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
    };
    // Through red glass, then green glass, to a white lamp: the product of the tints is a dim
    // yellow; the product of their luminances would be half as bright again.
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner learner(guide);
    const glm::vec3 red_glass(1.0f, 0.2f, 0.2f);
    const glm::vec3 green_glass(0.2f, 1.0f, 0.2f);
    learner.scatter(x, 1);
    learner.pass_through(glm::vec3(0.0f), red_glass);
    learner.pass_through(glm::vec3(0.0f), green_glass);
    learner.arrive(glm::vec3(5.0f), glm::vec3(0.0f));
    CHECK(entry(guide, 1) == Approx(luminance(red_glass * green_glass * 5.0f)));
    CHECK(entry(guide, 1) < 0.75 * luminance(red_glass) * luminance(green_glass) * 5.0);

    // A red wall y under an orange light: y's state learns the light's colour from its own
    // targets, and what x learns of y's reflection is the luminance of albedo times light
    // (19% more than the product of the luminances).
    Guide scene({{glm::vec3(0.0f), up}, {glm::vec3(10.0f, 0.0f, 0.0f), up}});
    const glm::vec3 light(17.0f, 12.0f, 4.0f);
    const glm::vec3 red(0.63f, 0.065f, 0.05f);
    for (unsigned k = 0; k < Patches::count; ++k) {
        rlpg::states(scene).update(1, k, light); // y sees the light in every direction
    }
    scene.refresh();
    const Vertex y = scene.vertex(glm::vec3(10.0f, 0.0f, 0.0f), up);
    const Vertex from = scene.vertex(glm::vec3(0.0f), up);
    CHECK(y.tint().r == Approx(light.r / luminance(light)));
    const float grey = y.reflected(1.0f); // pi * L / pi: the luminance of the light
    CHECK(grey == Approx(luminance(light)).epsilon(1e-4));
    Learner teaches(scene);
    teaches.scatter(from, 2);
    teaches.arrive(glm::vec3(0.0f), y.reflected(red));
    CHECK(rlpg::states(scene).table().value(0, 2) == Approx(luminance(red * light)).epsilon(1e-4));
    CHECK(rlpg::states(scene).table().value(0, 2) > 1.15 * luminance(red) * luminance(light));
}

TEST_CASE("delta lights enter the target from every light sample on the way, under every setting",
          "[learner]") {
    for (const auto learns : {rlpg::LearnedRadiance::all, rlpg::LearnedRadiance::unsampled,
                              rlpg::LearnedRadiance::mis_weighted}) {
        Guide guide = one_state(learns);
        const Vertex x = guide.vertex(glm::vec3(0.0f), up);
        Learner learner(guide);
        // y lit by a point light only: no Q can hold it, so it enters either way.
        learner.scatter(x, 1, true);
        learner.arrive(0.0f, 1.0f, 0.0f, 4.0f);
        CHECK(entry(guide, 1) == Approx(1.0 + 4.0));
        // A glossy vertex the guide passes through, lit by the sun, before y: its light
        // sample enters at the carry before its own weight.
        learner.scatter(x, 2, true);
        learner.pass_through(0.0f, 0.5f, 3.0f);
        learner.arrive(0.0f, 1.0f, 0.0f, 4.0f);
        CHECK(entry(guide, 2) == Approx(3.0 + 0.5 * (1.0 + 4.0)));
        // The path ends at such a vertex: what its light sample found is still the target.
        learner.scatter(x, 3, true);
        learner.pass_through(0.0f, 0.5f, 3.0f);
        learner.escape();
        CHECK(entry(guide, 3) == Approx(3.0));
    }
}

TEST_CASE("learning what light sampling misses: direct emission out, the next light sample in",
          "[learner]") {
    Guide guide = one_state(rlpg::LearnedRadiance::unsampled);
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner learner(guide);
    // x sampled the light: the light reached next is left out, y's light sample goes in.
    learner.scatter(x, 1, true);
    learner.arrive(5.0f, 1.0f, 2.0f);
    CHECK(entry(guide, 1) == Approx(1.0 + 2.0));
    // Seen through glass, x's light sample could not find it: it stays in.
    learner.scatter(x, 2, true);
    learner.pass_through(0.0f, 0.5f);
    learner.arrive(5.0f, 1.0f, 2.0f);
    CHECK(entry(guide, 2) == Approx(0.5 * (5.0 + 1.0 + 2.0)));
    // An x that took no light sample learns all of it (and y's light sample, which Q(y) omits).
    learner.scatter(x, 3, false);
    learner.arrive(5.0f, 1.0f, 2.0f);
    CHECK(entry(guide, 3) == Approx(5.0 + 1.0 + 2.0));
    // The environment counts as a light the light sample finds.
    learner.scatter(x, 4, true);
    learner.escape(3.0f);
    CHECK(entry(guide, 4) == 0.0f);
    CHECK(rlpg::states(guide).table().visits(0, 4) == 1);
}

TEST_CASE("learning what directions bring beside light samples: both enter by their MIS weights",
          "[learner]") {
    const rlpg::MisWeights mis{0.25f, 0.6f};
    const auto learned = [&](rlpg::LearnedRadiance learns) {
        Guide guide = one_state(learns);
        const Vertex x = guide.vertex(glm::vec3(0.0f), up);
        Learner learner(guide);
        // x sampled the light: emission 5 reached straight, y reflects 1, y's light sample 2.
        learner.scatter(x, 1, true);
        learner.arrive(5.0f, 1.0f, 2.0f, 0.0f, mis);
        // A glowing pane reached straight, then, seen through it, what x's light sample could
        // not find: that enters whole.
        learner.scatter(x, 2, true);
        learner.pass_through(2.0f, 0.5f, 0.0f, {0.1f, 1.0f});
        learner.arrive(5.0f, 1.0f, 2.0f, 0.0f, mis);
        // An x without a light sample: no weight can apply to what it reached.
        learner.scatter(x, 3, false);
        learner.arrive(5.0f, 1.0f, 2.0f, 0.0f, mis);
        // The sky, weighed as the image weighed it.
        learner.scatter(x, 4, true);
        learner.escape(3.0f, 0.4f);
        // A NaN weight is a rejected target, under mis_weighted only.
        learner.scatter(x, 5, true);
        learner.arrive(5.0f, 1.0f, 0.0f, 0.0f, {std::nanf(""), 1.0f});
        const bool weighed = learns == rlpg::LearnedRadiance::mis_weighted;
        CHECK(guide.statistics().rejected_targets == (weighed ? 1u : 0u));
        return std::array<float, 4>{entry(guide, 1), entry(guide, 2), entry(guide, 3),
                                    entry(guide, 4)};
    };
    const auto weighted = learned(rlpg::LearnedRadiance::mis_weighted);
    CHECK(weighted[0] == Approx(0.25 * 5.0 + 1.0 + 0.6 * 2.0));
    CHECK(weighted[1] == Approx(0.1 * 2.0 + 0.5 * (5.0 + 1.0 + 0.6 * 2.0)));
    CHECK(weighted[2] == Approx(5.0 + 1.0 + 0.6 * 2.0));
    CHECK(weighted[3] == Approx(0.4 * 3.0));
    // The other settings ignore the weights: a weight of 0 and 1 for what x's light sample
    // finds, and y's light sample whole or not at all.
    const auto unsampled = learned(rlpg::LearnedRadiance::unsampled);
    CHECK(unsampled[0] == Approx(1.0 + 2.0));
    CHECK(unsampled[1] == Approx(0.5 * (5.0 + 1.0 + 2.0)));
    CHECK(unsampled[3] == 0.0f);
    const auto all = learned(rlpg::LearnedRadiance::all);
    CHECK(all[0] == Approx(5.0 + 1.0));
    CHECK(all[1] == Approx(2.0 + 0.5 * (5.0 + 1.0)));
    CHECK(all[3] == Approx(3.0));
}

TEST_CASE("escape to a constant sky teaches every patch the sky", "[learner]") {
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    rlpg_test::Random random(5);
    for (int i = 0; i < 20000; ++i) {
        Learner learner(guide);
        const rlpg::DirectionSample s = x.sample(glm::vec2(random.uniform(), random.uniform()));
        learner.scatter(x, s.patch);
        learner.escape(glm::vec3(2.0f, 2.0f, 2.0f));
    }
    for (unsigned k = 0; k < Patches::count; ++k) {
        REQUIRE(entry(guide, k) == Approx(2.0f));
    }
}

TEST_CASE("a kill teaches nothing, and the path may scatter again", "[learner]") {
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner learner(guide);
    learner.scatter(x, 5);
    learner.pass_through(1.0f, 1.0f);
    learner.kill();
    CHECK_FALSE(learner.pending());
    learner.arrive(4.0f, 4.0f); // nothing pending: nothing learned
    learner.escape(4.0f);
    CHECK(rlpg::states(guide).table().visits(0, 5) == 0);
    CHECK(guide.statistics().updates == 0);
    learner.scatter(x, 6);
    learner.escape(1.0f);
    CHECK(entry(guide, 6) == 1.0f);
}

TEST_CASE("a second scatter before the first update is made asserts", "[learner]") {
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner learner(guide);
    learner.scatter(x, 1);
    CHECK_THROWS_AS(learner.scatter(x, 2), rlpg_test::AssertionFailure);
    Guide other = one_state();
    Learner stranger(other);
    CHECK_THROWS_AS(stranger.scatter(x, 1), rlpg_test::AssertionFailure);
}

TEST_CASE("a default learner, as for a frozen guide, learns nothing", "[learner]") {
    Guide guide = one_state();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    Learner frozen;
    CHECK_FALSE(frozen.learning());
    frozen.scatter(x, 1);
    CHECK_FALSE(frozen.pending());
    frozen.pass_through(1.0f, 1.0f);
    frozen.arrive(1.0f, 1.0f, 1.0f);
    frozen.escape(1.0f);
    CHECK(guide.statistics().updates == 0);
}

TEST_CASE("an empty vertex, for a render without a guide, samples by the BSDF and teaches nothing",
          "[learner][vertex]") {
    const Vertex empty;
    CHECK(empty.share() == 0.0f);
    CHECK(empty.reflected(0.5f) == 0.0f);
    CHECK(empty.reflected(glm::vec3(0.5f)) == glm::vec3(0.0f));
    CHECK(empty.reflected([](const glm::vec3&) { return 1.0f; }) == 0.0f);
    CHECK(empty.reflected([](const glm::vec3&) { return glm::vec3(1.0f); }) == glm::vec3(0.0f));
    const glm::vec3 w = glm::normalize(glm::vec3(0.3f, 0.1f, 0.9f));
    int bsdf_pdf_calls = 0;
    const auto bsdf_pdf = [&](const glm::vec3&) { return float(++bsdf_pdf_calls); };
    for (const bool delta : {false, true}) {
        const rlpg::MixtureSample s = empty.sample_mixture(
            empty.share(), 0.0f, glm::vec2(0.5f),
            [&] {
                return rlpg::BsdfDirection{w, 0.7f, delta};
            },
            bsdf_pdf);
        CHECK(s.direction == w);
        CHECK(s.pdf == 0.7f); // the BSDF's own: nothing mixed in
        CHECK(s.technique == rlpg::Technique::bsdf);
        CHECK(s.patch == Guide::no_patch);
        CHECK(s.delta == delta);
        Learner frozen;
        frozen.scatter(empty, s, 1.0f);
        frozen.arrive(1.0f, 1.0f);
        CHECK_FALSE(frozen.pending());
    }
    CHECK(bsdf_pdf_calls == 0);
    CHECK(empty.mixture_pdf(0.0f, w, 0.4f) == 0.4f);
    // Nothing to draw from, and a guide's learner cannot teach through it.
    CHECK_THROWS_AS(empty.sample_mixture(
                        0.5f, 0.0f, glm::vec2(0.5f),
                        [&] {
                            return rlpg::BsdfDirection{w, 1.0f};
                        },
                        bsdf_pdf),
                    rlpg_test::AssertionFailure);
    Guide guide = one_state();
    Learner learner(guide);
    CHECK_THROWS_AS(learner.scatter(empty, 1), rlpg_test::AssertionFailure);
}

namespace {
/// The furnace: every vertex is diffuse with albedo `albedo` and emits `emitted`, and between
/// two of them lies a lossless glass slab (a pass-through of weight 1). Paths end at a depth
/// limit of `max_depth` vertices, where Q completes the target. Returns the mean of the row.
double furnace(rlpg::UpdateRule rule, int max_depth, bool glass) {
    rlpg::GuideSettings settings;
    settings.rule = rule;
    // A constant rate forgets the first passes' low targets: the fixed point is reached
    // geometrically, where the harmonic mean would drag them along.
    settings.learning_rate = rlpg::LearningRate::fixed(0.2f);
    Guide guide = one_state(settings);
    rlpg_test::Random random(11);
    const float emitted = 1.0f;
    const float albedo = 0.5f;
    for (int pass = 0; pass < 40; ++pass) {
        for (int path = 0; path < 2000; ++path) {
            Learner learner(guide);
            for (int depth = 0;; ++depth) {
                const Vertex y = guide.vertex(glm::vec3(0.0f), up);
                learner.arrive(emitted, y.reflected(albedo));
                if (depth + 1 >= max_depth) {
                    break;
                }
                const rlpg::DirectionSample s =
                    y.sample(glm::vec2(random.uniform(), random.uniform()));
                learner.scatter(y, s.patch);
                if (glass) {
                    learner.pass_through(0.0f, 1.0f);
                }
            }
        }
        guide.refresh();
    }
    double sum = 0.0;
    for (unsigned k = 0; k < Patches::count; ++k) {
        sum += entry(guide, k);
    }
    REQUIRE(guide.validate());
    return sum / Patches::count;
}
} // namespace

TEST_CASE("a furnace seen through glass learns Le / (1 - albedo), whatever the depth limit",
          "[learner]") {
    // Le + albedo Q = Q: Q = 1 / (1 - 0.5) = 2, under both rules (all entries are alike).
    for (const bool glass : {false, true}) {
        for (const int depth : {2, 8}) {
            INFO("glass " << glass << ", depth limit " << depth);
            CHECK(furnace(rlpg::UpdateRule::expected_sarsa, depth, glass) ==
                  Approx(2.0).epsilon(0.03));
            CHECK(furnace(rlpg::UpdateRule::max, depth, glass) == Approx(2.0).epsilon(0.03));
        }
    }
}

namespace {
/// Tile `tile`'s paths: each leaves x in a patch of its own and escapes to a random sky.
void trace_tile(Learner learner, const Vertex& x, int tile) {
    rlpg_test::Random random(std::uint64_t(100 + tile));
    for (int path = 0; path < 5000; ++path) {
        Learner l = learner;
        l.scatter(x, unsigned(random.next() % Patches::count));
        l.escape(random.uniform() * 10.0f);
    }
}
} // namespace

TEST_CASE("buffered updates applied in a fixed order give the same table as applied at once",
          "[learner][threads]") {
    constexpr int tiles = 4;
    Guide in_order = one_state();
    const Vertex x1 = in_order.vertex(glm::vec3(0.0f), up);
    for (int tile = 0; tile < tiles; ++tile) {
        trace_tile(Learner(in_order), x1, tile);
    }

    Guide buffered = one_state();
    const Vertex x2 = buffered.vertex(glm::vec3(0.0f), up);
    std::vector<rlpg::UpdateBuffer> buffers(tiles);
    std::vector<std::thread> threads;
    for (int tile = tiles - 1; tile >= 0; --tile) { // started out of order, finishing in any
        threads.emplace_back(
            [&, tile] { trace_tile(Learner(buffered, &buffers[std::size_t(tile)]), x2, tile); });
    }
    for (std::thread& t : threads) {
        t.join();
    }
    CHECK(buffered.statistics().updates == 0); // nothing lands before the buffers are applied
    for (rlpg::UpdateBuffer& b : buffers) {
        CHECK(b.size() == 5000);
        b.apply(buffered);
        CHECK(b.size() == 0);
    }
    for (unsigned k = 0; k < Patches::count; ++k) {
        REQUIRE(rlpg::states(buffered).table().value(0, k) ==
                rlpg::states(in_order).table().value(0, k)); // bit for bit
        REQUIRE(rlpg::states(buffered).table().visits(0, k) ==
                rlpg::states(in_order).table().visits(0, k));
    }
}

namespace {
/// A guide that learns its share, from 0.5.
Guide learning_share() {
    rlpg::GuideSettings settings;
    settings.share.initial = 0.5f;
    return one_state(settings);
}

/// Paths that leave x by `draws` directions of density twice the BSDF's and find `sky`: where
/// the guide's density is above the mixture's, light found asks for more of the guide.
void teach_share(Learner learner, const Vertex& x, float sky, int draws) {
    const float guide_pdf = x.pdf(some_patch);
    const float bsdf_pdf = 0.5f * guide_pdf;
    for (int i = 0; i < draws; ++i) {
        Learner l = learner;
        const float c = x.share();
        const rlpg::MixtureSample m{glm::vec3(0, 0, 1),
                                    c * guide_pdf + (1 - c) * bsdf_pdf,
                                    rlpg::Technique::guide,
                                    some_patch,
                                    false,
                                    c,
                                    guide_pdf};
        l.scatter(x, m, 1.0f / m.pdf);
        l.escape(sky);
    }
}
} // namespace

TEST_CASE("a mixture's draw teaches its state's share, seen after a refresh", "[learner]") {
    Guide guide = learning_share();
    const Vertex x = guide.vertex(glm::vec3(0.0f), up);
    REQUIRE(x.share() == Approx(0.5f));
    teach_share(Learner(guide), x, 1.0f, 100);
    CHECK(x.share() == Approx(0.5f)); // sampling sees the last refresh
    guide.refresh();
    CHECK(x.share() > 0.6f);
    CHECK(x.share() <= guide.settings().share.max);

    // Nothing found, a delta lobe's draw, and a guide with a fixed share teach no share.
    Guide dark = learning_share();
    const Vertex d = dark.vertex(glm::vec3(0.0f), up);
    teach_share(Learner(dark), d, 0.0f, 100);
    Learner l(dark);
    l.scatter(d, rlpg::MixtureSample{up, 0.5f, rlpg::Technique::bsdf, some_patch, true, 0.5f},
              1.0f);
    l.escape(1.0f);
    dark.refresh();
    CHECK(d.share() == Approx(0.5f));
    rlpg::GuideSettings fixed;
    fixed.share.learned = false;
    fixed.share.initial = 0.75f;
    Guide fixed_guide = one_state(fixed);
    const Vertex f = fixed_guide.vertex(glm::vec3(0.0f), up);
    teach_share(Learner(fixed_guide), f, 1.0f, 100);
    fixed_guide.refresh();
    CHECK(f.share() == 0.75f);
}

TEST_CASE("a buffered share learns as one taught at once", "[learner]") {
    Guide at_once = learning_share();
    Guide buffered = learning_share();
    teach_share(Learner(at_once), at_once.vertex(glm::vec3(0.0f), up), 2.0f, 50);
    rlpg::UpdateBuffer buffer;
    teach_share(Learner(buffered, &buffer), buffered.vertex(glm::vec3(0.0f), up), 2.0f, 50);
    buffer.apply(buffered);
    at_once.refresh();
    buffered.refresh();
    CHECK(buffered.vertex(glm::vec3(0.0f), up).share() ==
          at_once.vertex(glm::vec3(0.0f), up).share()); // bit for bit
}

TEST_CASE("a light path teaches the light it carried through delta vertices, and only that",
          "[learner][light]") {
    Guide guide = one_state();
    const glm::vec3 towards_light = glm::normalize(glm::vec3(0.3f, -0.2f, 0.9f));
    const unsigned patch = rlpg::states(guide).patch(0, up, towards_light);
    // Straight from the light: light sampling finds it, nothing is taught.
    rlpg::LightPathLearner<Guide> direct(guide, glm::vec3(5.0f));
    CHECK_FALSE(direct.arrive(glm::vec3(0.0f), up, towards_light));
    CHECK(guide.statistics().updates == 0);
    // Through two glass vertices: their weights times the emission, in colour, reduced once.
    rlpg::LightPathLearner<Guide> caustic(guide, glm::vec3(4.0f, 2.0f, 1.0f));
    caustic.pass_through(glm::vec3(0.9f));
    caustic.pass_through(glm::vec3(0.5f, 1.0f, 1.0f));
    CHECK(caustic.arrive(glm::vec3(0.0f), up, towards_light));
    const glm::vec3 carried = glm::vec3(4.0f, 2.0f, 1.0f) * glm::vec3(0.45f, 0.9f, 0.9f);
    CHECK(entry(guide, patch) == Approx(rlpg::reduce(carried, rlpg::ColourReduction::luminance)));
    CHECK(guide.statistics().updates == 1);
    // The path ends there: a second arrival teaches nothing.
    CHECK_FALSE(caustic.arrive(glm::vec3(0.0f), up, towards_light));
    // A NaN weight is rejected and counted, never stored.
    rlpg::LightPathLearner<Guide> broken(guide, glm::vec3(1.0f));
    broken.pass_through(glm::vec3(NAN));
    CHECK_FALSE(broken.arrive(glm::vec3(0.0f), up, towards_light));
    CHECK(guide.statistics().rejected_targets == 1);
    CHECK(guide.validate());
}
