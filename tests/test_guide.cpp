#include "support.hpp"

#include <rlpg/guide.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

namespace {
constexpr float pi = 3.14159265358979f;
using Patches = rlpg::HemispherePatches<8, 16>;
using Guide = rlpg::Guide<Patches>;

std::vector<rlpg::StatePoint> floor_states(std::size_t count) {
    const std::vector<glm::vec3> v{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    return rlpg::points_on_mesh(v, {0, 1, 2, 0, 2, 3}, count);
}

/// Radiance 10 from a cone of half-angle 0.3 rad around `axis`, as a small light would send.
float cone_light(const glm::vec3& direction, const glm::vec3& axis) {
    return glm::dot(direction, axis) > std::cos(0.3f) ? 10.0f : 0.0f;
}

/// A world direction uniform over the frame's hemisphere.
glm::vec3 uniform_direction(const rlpg::Frame<float>& frame, rlpg_test::Random& random) {
    const float z = random.uniform();
    const float phi = 2 * pi * random.uniform();
    const float r = std::sqrt(1 - z * z);
    return frame.to_world(glm::vec3(r * std::cos(phi), r * std::sin(phi), z));
}

/// Teaches one state the cone light with uniformly chosen directions, then refreshes.
void learn_cone(Guide& guide, rlpg::StateId state, const rlpg::Frame<float>& frame,
                const glm::vec3& axis, rlpg_test::Random& random) {
    for (int i = 0; i < 40000; ++i) {
        const glm::vec3 w = uniform_direction(frame, random);
        rlpg::states(guide).update(state, frame.n, w, cone_light(w, axis));
    }
    guide.refresh();
}

struct Scene {
    glm::vec3 normal = glm::normalize(glm::vec3(0.3f, -0.2f, 1.0f));
    rlpg::Frame<float> frame = rlpg::Frame<float>::from_normal(normal);
    glm::vec3 axis = glm::normalize(normal + glm::vec3(0.5f, 0.4f, 0.0f));
};

/// A guide whose state at `position` has learned the cone light of the scene.
struct LearnedCone : Scene {
    rlpg_test::Random random;
    Guide guide;
    rlpg::StateId state;
    LearnedCone(std::uint64_t seed, const glm::vec3& position,
                const rlpg::GuideSettings& settings = {})
        : random(seed), guide(floor_states(4), settings),
          state(rlpg::states(guide).lookup(position, normal)) {
        frame = rlpg::states(guide).frame(
            state, normal); // the state's patches, for tests that bin by them
        learn_cone(guide, state, frame, axis, random);
    }
};
struct Estimate {
    double mean;
    double standard_error;
};

/// The guided estimate of the irradiance integral of `light(w) cos` at the scene's surface.
template <class Light>
Estimate guided_irradiance(const Guide& guide, rlpg::StateId state, const Scene& scene,
                           Light&& light, rlpg_test::Random& random, int samples) {
    double sum = 0.0;
    double sum2 = 0.0;
    for (int i = 0; i < samples; ++i) {
        const auto s = rlpg::states(guide).sample(state, scene.frame.n,
                                                  glm::vec2(random.uniform(), random.uniform()));
        REQUIRE(std::isfinite(s.pdf));
        const double f =
            light(s.direction) * std::max(0.0f, glm::dot(s.direction, scene.normal)) / s.pdf;
        sum += f;
        sum2 += f * f;
    }
    const double mean = sum / samples;
    return {mean, std::sqrt((sum2 / samples - mean * mean) / samples)};
}
} // namespace

TEST_CASE("sample() and pdf() agree (chi-square on cells finer than the patches)", "[guide]") {
    const float floors[] = {0.0f, 0.1f};
    for (const float floor : floors) {
        rlpg::GuideSettings settings;
        settings.uniform_floor = floor;
        LearnedCone c(41, glm::vec3(0.5f, 0.5f, 0.0f), settings);
        const Scene& scene = c;
        Guide& guide = c.guide;
        const rlpg::StateId state = c.state;
        rlpg_test::Random& random = c.random;

        using Fine = rlpg::HemispherePatches<16, 32>; // each fine cell inside one patch
        const int samples = 200000;
        std::vector<double> observed(Fine::count, 0.0);
        for (int i = 0; i < samples; ++i) {
            const auto s = rlpg::states(guide).sample(
                state, scene.frame.n, glm::vec2(random.uniform(), random.uniform()));
            const glm::vec3 local = scene.frame.to_local(s.direction);
            REQUIRE(local.z >= -1e-6f);
            REQUIRE(std::abs(glm::length(s.direction) - 1.0f) < 1e-5f);
            REQUIRE(s.pdf > 0.0f);
            observed[Fine::index(glm::vec3(local.x, local.y, std::max(local.z, 0.0f)))] += 1;
        }
        std::vector<double> expected(Fine::count);
        for (unsigned cell = 0; cell < Fine::count; ++cell) {
            const glm::vec3 centre = scene.frame.to_world(Fine::centre<float>(cell));
            expected[cell] =
                samples * rlpg::states(guide).pdf(state, scene.frame.n, centre) * Fine::solid_angle;
        }
        const auto result =
            rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 2));
        INFO("floor " << floor << ": p = " << result.p_value << " " << result.reason);
        CHECK(result.passed);
        // Learned: towards the light the pdf is many times the uniform 1 / (2 pi).
        CHECK(rlpg::states(guide).pdf(state, scene.frame.n, scene.axis) > 2.0f);
    }
}

TEST_CASE("pdf() is zero below the surface and positive above it with a floor", "[guide]") {
    LearnedCone c(43, glm::vec3(0.2f, 0.2f, 0.0f));
    const Scene& scene = c;
    const Guide& guide = c.guide;
    const rlpg::StateId state = c.state;
    rlpg_test::Random& random = c.random;
    for (int i = 0; i < 1000; ++i) {
        const glm::vec3 w = uniform_direction(scene.frame, random);
        // The floor's share of a patch, to within the one unit of 2^-16 its rounding may lose.
        CHECK(rlpg::states(guide).pdf(state, scene.frame.n, w) >=
              (0.1f / Patches::count - 1.0f / rlpg::Cdf<Patches::count>::resolution) /
                  Patches::solid_angle);
        CHECK(rlpg::states(guide).pdf(state, scene.frame.n, -w) == 0.0f);
    }
}

TEST_CASE("guided estimates are unbiased", "[guide]") {
    // The irradiance from the cone light: 10 * integral of cos over the cone.
    LearnedCone c(47, glm::vec3(0.8f, 0.8f, 0.0f));
    const Scene& scene = c;
    const Guide& guide = c.guide;
    const rlpg::StateId state = c.state;
    rlpg_test::Random& random = c.random;
    double reference = 0.0;
    double second_moment = 0.0; // of f / p for uniform sampling, p = 1 / (2 pi)
    const int grid = 2000;
    for (int i = 0; i < grid; ++i) { // midpoint rule in (z, phi) over the hemisphere
        for (int j = 0; j < grid; ++j) {
            const float z = (float(i) + 0.5f) / float(grid);
            const float phi = 2 * pi * (float(j) + 0.5f) / float(grid);
            const float r = std::sqrt(1 - z * z);
            const glm::vec3 w =
                scene.frame.to_world(glm::vec3(r * std::cos(phi), r * std::sin(phi), z));
            const double f = cone_light(w, scene.axis) * z;
            reference += f * (2 * pi) / (double(grid) * grid);
            second_moment += f * f * (2 * pi) * (2 * pi) / (double(grid) * grid);
        }
    }
    const int samples = 100000;
    const auto [mean, standard_error] = guided_irradiance(
        guide, state, scene, [&](const glm::vec3& w) { return cone_light(w, scene.axis); }, random,
        samples);
    INFO("estimate " << mean << " +- " << standard_error << ", reference " << reference);
    CHECK(std::abs(mean - reference) < 4 * standard_error + 1e-3 * reference);
    // And it beats uniform sampling, whose variance is known in closed form here.
    const double uniform_variance = second_moment - reference * reference;
    CHECK(standard_error * standard_error * samples < 0.5 * uniform_variance);
}

TEST_CASE("learning a furnace converges to Le / (1 - albedo)", "[guide]") {
    for (const auto rule : {rlpg::UpdateRule::expected_sarsa, rlpg::UpdateRule::max}) {
        rlpg::GuideSettings settings;
        settings.rule = rule;
        settings.learning_rate = rlpg::LearningRate::fixed(0.5f);
        Guide guide(floor_states(1), settings);
        const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
        const float emitted = 1.0f;
        const float albedo = 0.5f;
        for (int pass = 0; pass < 40; ++pass) {
            for (unsigned k = 0; k < Guide::patch_count; ++k) {
                const glm::vec3 w = Patches::centre<float>(k);
                rlpg::states(guide).update(0, frame.n, w,
                                           emitted + rlpg::states(guide).reflected(0, albedo));
            }
            guide.refresh();
        }
        for (unsigned k = 0; k < Guide::patch_count; ++k) {
            CHECK(rlpg::states(guide).table().value(0, k) ==
                  Approx(emitted / (1 - albedo)).epsilon(1e-4));
        }
        CHECK(guide.validate());
    }
}

TEST_CASE("the general BSDF path equals the diffuse path for a Lambertian BSDF", "[guide]") {
    const LearnedCone c(53, glm::vec3(0.5f, 0.5f, 0.0f));
    const Scene& scene = c;
    const Guide& guide = c.guide;
    const rlpg::StateId state = c.state;
    const float albedo = 0.7f;
    const float general =
        rlpg::states(guide).reflected(state, scene.frame.n, rlpg::Lambertian{albedo});
    CHECK(general == Approx(rlpg::states(guide).reflected(state, albedo)).epsilon(1e-5));
}

TEST_CASE("statistics say when the lookup cache is too small for the cells paths visit",
          "[guide]") {
    // 256 states on the floor, lookups and updates all over it: as many cells as states, many
    // more than a bound of 64 holds, and every lookup learns.
    for (const std::size_t bound : {std::size_t(0), std::size_t(64)}) {
        rlpg::GuideSettings settings;
        settings.index.max_cached_cells = bound;
        Guide guide(floor_states(256), settings);
        rlpg_test::Random random(12);
        const glm::vec3 up(0, 0, 1);
        for (int pass = 0; pass < 4; ++pass) {
            for (int i = 0; i < 20000; ++i) {
                const glm::vec3 p(random.uniform(), random.uniform(), 0.0f);
                const rlpg::StateId state = rlpg::states(guide).lookup(p, up);
                (void)rlpg::states(guide).update(state, up, up, 1.0f);
            }
        }
        const rlpg::GuideStatistics stats = guide.statistics();
        INFO("bound " << bound << ": " << stats.tree_queries << " tree queries, "
                      << stats.cached_cells << " cached, " << stats.updates << " updates");
        CHECK(stats.updates == 80000);
        CHECK(stats.cache_too_small() == (bound != 0));
    }
}

TEST_CASE("bad targets are counted and never stored", "[guide]") {
    rlpg::GuideSettings settings;
    settings.max_target = 100.0f;
    Guide guide(floor_states(4), settings);
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
    const glm::vec3 up(0, 0, 1);
    const float inf = std::numeric_limits<float>::infinity();
    CHECK(rlpg::states(guide).update(0, frame.n, up, NAN) == rlpg::UpdateStatus::rejected);
    CHECK(rlpg::states(guide).update(0, frame.n, up, inf) == rlpg::UpdateStatus::rejected);
    CHECK(rlpg::states(guide).update(0, frame.n, up, -1.0f) == rlpg::UpdateStatus::rejected);
    CHECK(rlpg::states(guide).update(0, frame.n, up, 1e30f) == rlpg::UpdateStatus::clamped);
    CHECK(rlpg::states(guide).update(0, frame.n, -up, 1.0f) == rlpg::UpdateStatus::outside_domain);
    CHECK(rlpg::states(guide).update(0, frame.n, up, 2.0f) == rlpg::UpdateStatus::stored);
    guide.refresh();
    const auto stats = guide.statistics();
    CHECK(stats.rejected_targets == 3);
    CHECK(stats.clamped_targets == 1);
    CHECK(stats.outside_domain == 1);
    CHECK(stats.updates == 2);
    CHECK(stats.visited_states == 1);
    CHECK(stats.refreshed_rows == 1);
    CHECK(stats.tree_queries == 0); // no lookups yet
    (void)rlpg::states(guide).lookup(glm::vec3(0.5f, 0.5f, 0.0f), up);
    CHECK(guide.statistics().tree_queries == rlpg::states(guide).index().tree_queries());
    CHECK(rlpg::states(guide).table().value(0, Patches::index(up)) ==
          51.0f); // the mean of 100 (clamped) and 2
    CHECK(guide.validate());
    CHECK(guide.bytes_used() > rlpg::states(guide).table().bytes_used());

    rlpg::states(guide).table().store(1, 3, NAN, 1); // a buggy caller writes the table directly
    guide.refresh();
    CHECK_FALSE(guide.validate());
}

TEST_CASE("a direction's patch, mapped once, gives what the direction gives", "[guide]") {
    LearnedCone learned(71, glm::vec3(0.5f, 0.5f, 0.0f));
    Guide& guide = learned.guide;
    const rlpg::StateId state = learned.state;
    const rlpg::Frame<float>& frame = learned.frame;
    for (int i = 0; i < 2000; ++i) {
        const auto s = rlpg::states(guide).sample(
            state, frame.n, glm::vec2(learned.random.uniform(), learned.random.uniform()));
        const unsigned patch = rlpg::states(guide).patch(state, frame.n, s.direction);
        CHECK(patch == s.patch);
        CHECK(rlpg::states(guide).pdf(state, patch) ==
              rlpg::states(guide).pdf(state, frame.n, s.direction));
        CHECK(rlpg::states(guide).pdf(state, patch) == s.pdf);
    }
    const glm::vec3 below = -learned.normal;
    CHECK(rlpg::states(guide).patch(state, frame.n, below) == Guide::no_patch);
    CHECK(rlpg::states(guide).pdf(state, Guide::no_patch) == 0.0f);
    rlpg::states(guide).prefetch_update(state, Guide::no_patch); // nothing to load, and no fault

    // The two update overloads move the same entry the same way, and agree on bad input.
    Guide by_direction(floor_states(4));
    Guide by_patch(floor_states(4));
    for (int i = 0; i < 500; ++i) {
        const glm::vec3 w = uniform_direction(frame, learned.random);
        const float target = learned.random.uniform();
        CHECK(
            rlpg::states(by_direction).update(1, frame.n, w, target) ==
            rlpg::states(by_patch).update(1, rlpg::states(by_patch).patch(1, frame.n, w), target));
    }
    for (unsigned k = 0; k < Patches::count; ++k) {
        CHECK(rlpg::states(by_direction).table().value(1, k) ==
              rlpg::states(by_patch).table().value(1, k));
        CHECK(rlpg::states(by_direction).table().visits(1, k) ==
              rlpg::states(by_patch).table().visits(1, k));
    }
    CHECK(rlpg::states(by_patch).update(1, Guide::no_patch, 1.0f) ==
          rlpg::UpdateStatus::outside_domain);
    CHECK(rlpg::states(by_patch).update(1, 0, NAN) == rlpg::UpdateStatus::rejected);
    CHECK_THROWS_AS(rlpg::states(by_patch).update(1, Guide::no_patch + 1, 1.0f),
                    rlpg_test::AssertionFailure);
}

TEST_CASE("a state has one distribution whatever the sign of a zero in its queries' normals",
          "[guide][frame]") {
    // A wall facing +x, as Y-up scenes have them: its triangles' normals disagree on the sign
    // of z, or carry a rounding error of either sign. Duff's frame of the query put one world
    // direction in patches half a turn apart; the state's own frame puts it in one.
    const std::vector<glm::vec3> normals{
        {1, 0, 0.0f}, {1, 0, -0.0f}, {1, 0, 1e-7f}, {1, 0, -1e-7f}};
    const glm::vec3 axis = glm::normalize(glm::vec3(0.5f, 0.6f, -0.3f));
    const glm::vec3 wall(0.0f, 0.5f, 0.5f);
    for (const glm::vec3 state_normal : {glm::vec3(1, 0, 0), glm::vec3(0.0f)}) {
        Guide guide({{wall, state_normal}});
        rlpg_test::Random random(19);
        for (int i = 0; i < 40000; ++i) {
            const glm::vec3 n = glm::normalize(normals[std::size_t(i) % normals.size()]);
            const glm::vec3 w = uniform_direction(rlpg::Frame<float>::from_normal(n), random);
            rlpg::states(guide).update(0, n, w, cone_light(w, axis));
        }
        guide.refresh();
        INFO("state normal " << state_normal.x);
        CHECK(rlpg::states(guide).pdf(0, glm::vec3(1, 0, 0), axis) >
              1.5f); // learned: uniform is 0.16
        for (int i = 0; i < 2000; ++i) {
            const glm::vec3 w =
                uniform_direction(rlpg::Frame<float>::from_normal(normals[0]), random);
            const float pdf = rlpg::states(guide).pdf(0, normals[0], w);
            for (const glm::vec3& n : normals) {
                REQUIRE(rlpg::states(guide).pdf(0, glm::normalize(n), w) == pdf);
            }
        }
    }
}

TEST_CASE("settings out of range are refused, by name", "[guide]") {
    const auto refused = [](const rlpg::GuideSettings& bad, const char* name) {
        INFO(name);
        CHECK_THROWS_WITH(Guide(floor_states(4), bad), rlpg_test::contains(name));
    };
    rlpg::GuideSettings bad;
    bad.uniform_floor = 2.0f;
    refused(bad, "uniform_floor");
    bad = {};
    bad.learning_rate = rlpg::LearningRate::fixed(-0.5f);
    refused(bad, "learning_rate");
    // A fixed rate of 0 would never learn: refused, not read as the harmonic rate.
    CHECK_FALSE(rlpg::LearningRate::fixed(0.0f).valid());
    CHECK_FALSE(rlpg::LearningRate::fixed(NAN).valid());
    CHECK(rlpg::LearningRate::fixed(1.0f).valid());
    bad.learning_rate = rlpg::LearningRate::fixed(0.0f);
    refused(bad, "learning_rate");
    bad = {};
    bad.prior_visits = -1.0f;
    refused(bad, "prior_visits");
    bad = {};
    bad.max_target = NAN;
    refused(bad, "max_target");
    bad = {};
    bad.initial_value = -1.0f;
    refused(bad, "initial_value");
    bad = {};
    bad.index.cell_size_factor = 0.0f;
    refused(bad, "cell_size_factor");
    bad = {};
    bad.index.min_normal_cos = 2.0f;
    refused(bad, "min_normal_cos");
    CHECK_THROWS_AS(Guide({}), std::invalid_argument);
}

TEST_CASE("directions and normals must be unit length", "[guide]") {
    const Scene scene;
    const Guide guide(floor_states(4));
    const glm::vec3 w = scene.frame.to_world(glm::normalize(glm::vec3(0.3f, 0.2f, 0.5f)));
    CHECK(rlpg::states(guide).patch(0, scene.normal, w) < Guide::no_patch);
    CHECK_THROWS_AS(rlpg::states(guide).patch(0, scene.normal, 5.0f * w),
                    rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::states(guide).pdf(0, scene.frame.n, 0.5f * w),
                    rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::states(guide).lookup(glm::vec3(0.5f), 2.0f * scene.normal),
                    rlpg_test::AssertionFailure);
    CHECK_NOTHROW(rlpg::states(guide).lookup(glm::vec3(0.5f), glm::vec3(0.0f))); // no normal
    CHECK_THROWS_WITH(Guide({{{0, 0, 0}, {0, 0, 2}}}), rlpg_test::contains("unit length"));
}

TEST_CASE("the max rule's bounce term takes the row prior, as sampling does", "[guide]") {
    rlpg::GuideSettings settings;
    settings.rule = rlpg::UpdateRule::max;
    settings.prior_visits = 4.0f;
    Guide guide(floor_states(4), settings);
    // One lucky visit of 10 against 100 visits of 0: the row's mean is 10 / 101.
    rlpg::states(guide).table().store(0, 3, 10.0f, 1);
    rlpg::states(guide).table().store(0, 7, 0.0f, 100);
    guide.refresh();
    const double mean = 10.0 / 101.0;
    CHECK(rlpg::states(guide).reflected(0, 1.0f) == Approx((10.0 + 4.0 * mean) / 5.0));
    settings.prior_visits = 0.0f;
    Guide raw(floor_states(4), settings);
    rlpg::states(raw).table().store(0, 3, 10.0f, 1);
    raw.refresh();
    CHECK(rlpg::states(raw).reflected(0, 0.5f) == Approx(5.0));
}

TEST_CASE("a guide moves with what it learned", "[guide]") {
    static_assert(std::is_nothrow_move_constructible_v<Guide>);
    static_assert(std::is_nothrow_move_assignable_v<Guide>);
    static_assert(!std::is_copy_constructible_v<Guide>);
    LearnedCone learned(5, glm::vec3(0.5f, 0.5f, 0.0f));
    const float pdf = rlpg::states(learned.guide).pdf(learned.state, learned.frame.n, learned.axis);
    const rlpg::GuideStatistics before = learned.guide.statistics();
    Guide moved(std::move(learned.guide));
    CHECK(rlpg::states(moved).pdf(learned.state, learned.frame.n, learned.axis) == pdf);
    CHECK(moved.statistics().updates == before.updates);
    CHECK(moved.statistics().refreshed_rows == before.refreshed_rows);
    Guide assigned(floor_states(8));
    assigned = std::move(moved);
    CHECK(rlpg::states(assigned).pdf(learned.state, learned.frame.n, learned.axis) == pdf);
    CHECK(rlpg::states(assigned).index().size() == 4);
}

TEST_CASE("a refresh beside updates loses none: after the last refresh every snapshot is the "
          "table's",
          "[guide][threads]") {
    const Scene scene;
    rlpg::GuideSettings exact; // each state's position finds it (below)
    exact.index.lookup = rlpg::Lookup::exact;
    Guide guide(floor_states(32), exact);
    std::atomic<bool> learning{true};
    std::vector<std::thread> learners;
    for (int t = 0; t < 2; ++t) {
        learners.emplace_back([&, t] {
            rlpg_test::Random random(std::uint64_t(90 + t));
            for (int i = 0; i < 40000; ++i) {
                const rlpg::StateId state = rlpg::StateId(random.next() % 32);
                const glm::vec3 w = uniform_direction(scene.frame, random);
                const float light = cone_light(w, scene.axis);
                const glm::vec3 colour = light * glm::vec3(1.0f, random.uniform(), 0.2f);
                rlpg::states(guide).update(
                    state, rlpg::states(guide).patch(state, scene.frame.n, w), colour);
                rlpg::states(guide).learn_share(state, random.uniform() - 0.5f);
            }
        });
    }
    // Refreshes run beside the updates (allowed); nothing samples meanwhile (not allowed).
    std::thread refresher([&] {
        while (learning.load()) {
            guide.refresh();
        }
    });
    for (std::thread& t : learners) {
        t.join();
    }
    learning = false;
    refresher.join();
    guide.refresh();
    // A guide built from the final table alone: its snapshots must be the same.
    Guide fresh(floor_states(32));
    for (std::size_t s = 0; s < 32; ++s) {
        for (unsigned k = 0; k < Patches::count; ++k) {
            rlpg::states(fresh).table().store(s, k, rlpg::states(guide).table().value(s, k),
                                              rlpg::states(guide).table().visits(s, k));
        }
    }
    fresh.refresh();
    for (rlpg::StateId s = 0; s < 32; ++s) {
        for (unsigned k = 0; k < Patches::count; ++k) {
            REQUIRE(rlpg::states(guide).pdf(s, k) == rlpg::states(fresh).pdf(s, k));
        }
    }
    CHECK(guide.validate());
    // What the guide keeps beside the rows, the shares and colours: a copy through a file
    // builds its snapshots from what was learned last, and they must be the guide's.
    std::stringstream file;
    guide.save(file);
    const std::optional<Guide> copy = Guide::load(file);
    REQUIRE(copy);
    for (rlpg::StateId s = 0; s < 32; ++s) {
        const rlpg::StatePoint& p = rlpg::states(guide).index().point(s);
        const Guide::Vertex v = guide.vertex(p.position, p.normal);
        const Guide::Vertex c = copy->vertex(p.position, p.normal);
        REQUIRE(v.state() == s);
        REQUIRE(v.share() == c.share());
        REQUIRE(v.tint() == c.tint());
    }
}

TEST_CASE("sampling or validate() during refresh() asserts, where the assertion sees it",
          "[guide][threads]") {
    if (rlpg_test::thread_sanitizer) {
        SUCCEED("the race is this test's point: not run under ThreadSanitizer");
        return;
    }
    constexpr std::size_t states = 256;
    Guide guide(floor_states(states));
    std::atomic<bool> stop{false};
    std::thread refresher([&] {
        while (!stop.load()) {
            for (std::size_t s = 0; s < states; ++s) {
                rlpg::states(guide).table().store(
                    s, 0, 1.0f, 1); // every row changed: each refresh takes a while
            }
            guide.refresh();
        }
    });
    int sampled = 0;
    int validated = 0;
    for (int i = 0; i < 20000000 && (sampled == 0 || validated == 0); ++i) {
        try {
            (void)rlpg::states(guide).pdf(rlpg::StateId(std::size_t(i) % states), 0);
        } catch (const rlpg_test::AssertionFailure&) {
            ++sampled;
        }
        try {
            if (i % 256 == 0) {
                (void)guide.validate();
            }
        } catch (const rlpg_test::AssertionFailure&) {
            ++validated;
        }
    }
    stop = true;
    refresher.join();
    CHECK(sampled > 0);
    CHECK(validated > 0);
    CHECK_NOTHROW(rlpg::states(guide).pdf(0, 0)); // and nothing asserts once the refresh is done
    CHECK_NOTHROW(guide.validate());
}

TEST_CASE("threads learn and sample concurrently without losing updates", "[guide][threads]") {
    const Scene scene;
    Guide guide(floor_states(64));
    constexpr int threads = 4;
    constexpr int vertices = 20000;
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t) {
        workers.emplace_back([&, t] {
            rlpg_test::Random random(std::uint64_t(60 + t));
            for (int i = 0; i < vertices; ++i) {
                const glm::vec3 p(random.uniform(), random.uniform(), 0.0f);
                const rlpg::StateId state = rlpg::states(guide).lookup(p, scene.normal);
                const auto s = rlpg::states(guide).sample(
                    state, scene.frame.n, glm::vec2(random.uniform(), random.uniform()));
                const float target = cone_light(s.direction, scene.axis) +
                                     rlpg::states(guide).reflected(state, 0.5f);
                rlpg::states(guide).update(state, scene.frame.n, s.direction, target);
            }
        });
    }
    for (auto& w : workers) {
        w.join();
    }
    const auto stats = guide.statistics();
    CHECK(stats.updates == std::uint64_t(threads * vertices));
    CHECK(stats.visited_states == 64);
    guide.refresh();
    CHECK(guide.validate());
}

TEST_CASE("a tiny, very bright light: finite, peaked, and still unbiased", "[guide][hard]") {
    // A cone of half-angle 0.05 rad (0.008 sr, a sixth of a patch) of radiance 1e6.
    const Scene scene;
    const float half_angle = 0.05f;
    const float radiance = 1e6f;
    const auto light = [&](const glm::vec3& w) {
        return glm::dot(w, scene.axis) > std::cos(half_angle) ? radiance : 0.0f;
    };
    Guide guide(floor_states(4));
    const rlpg::StateId state =
        rlpg::states(guide).lookup(glm::vec3(0.5f, 0.5f, 0.0f), scene.normal);
    rlpg_test::Random random(59);
    for (unsigned k = 0; k < Guide::patch_count; ++k) { // stratified over every patch
        for (int i = 0; i < 400; ++i) {
            const glm::vec3 w = scene.frame.to_world(
                Patches::direction(k, glm::vec2(random.uniform(), random.uniform())));
            rlpg::states(guide).update(state, scene.frame.n, w, light(w));
        }
    }
    guide.refresh();
    REQUIRE(guide.validate());
    CHECK(rlpg::states(guide).pdf(state, scene.frame.n, scene.axis) > 10.0f); // uniform is 0.16

    // The projected solid angle of a cap above the horizon is exactly pi sin^2 cos(axis).
    const double exact = radiance * 3.14159265358979 * std::pow(std::sin(half_angle), 2) *
                         glm::dot(scene.axis, scene.normal);
    const auto [mean, standard_error] =
        guided_irradiance(guide, state, scene, light, random, 200000);
    INFO("estimate " << mean << " +- " << standard_error << ", exact " << exact);
    CHECK(std::abs(mean - exact) < 4 * standard_error);
    CHECK(standard_error < 0.05 * exact);
}

TEST_CASE("rows a buggy caller filled with NaN or infinity still sample safely", "[guide][hard]") {
    const Scene scene;
    Guide guide(floor_states(4));
    rlpg::states(guide).table().store(1, 5, NAN, 1);
    rlpg::states(guide).table().store(2, 7, std::numeric_limits<float>::infinity(), 3);
    rlpg::states(guide).table().store(3, 9, -2.0f, 3);
    guide.refresh();
    CHECK_FALSE(guide.validate());
    rlpg_test::Random random(61);
    for (rlpg::StateId state = 1; state <= 3; ++state) {
        for (int i = 0; i < 200; ++i) {
            const auto s = rlpg::states(guide).sample(
                state, scene.frame.n, glm::vec2(random.uniform(), random.uniform()));
            CHECK(s.patch < Guide::patch_count);
            CHECK(glm::dot(s.direction, scene.normal) >= -1e-6f);
            CHECK(s.pdf == Approx(1.0 / (2 * pi))); // the uniform fallback
            CHECK(rlpg::states(guide).pdf(state, scene.frame.n, s.direction) ==
                  Approx(1.0 / (2 * pi)));
        }
        CHECK(rlpg::states(guide).reflected(state, 0.5f) == 0.0f);
    }
}

TEST_CASE("samples on the horizon keep their pdf (found by fuzz_guide)", "[guide][hard]") {
    Guide guide(floor_states(4));
    rlpg_test::Random random(67);
    for (int i = 0; i < 2000; ++i) {
        const float z = 2 * random.uniform() - 1;
        const float phi = 2 * pi * random.uniform();
        const float r = std::sqrt(1 - z * z);
        const glm::vec3 normal = glm::normalize(glm::vec3(r * std::cos(phi), r * std::sin(phi), z));
        const auto frame = rlpg::Frame<float>::from_normal(normal);
        const auto s = rlpg::states(guide).sample(0, frame.n, glm::vec2(0.0f, random.uniform()));
        CHECK(rlpg::states(guide).pdf(0, frame.n, s.direction) == s.pdf);
    }
}

TEST_CASE("entries at the float maximum keep every snapshot finite (found by fuzz_guide)",
          "[guide][hard]") {
    const float biggest = std::numeric_limits<float>::max();
    for (const auto rule : {rlpg::UpdateRule::expected_sarsa, rlpg::UpdateRule::max}) {
        rlpg::GuideSettings settings;
        settings.rule = rule;
        Guide guide(floor_states(4), settings);
        const rlpg::Frame<float> frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
        for (unsigned k = 0; k < Patches::count; ++k) {
            const glm::vec3 w = frame.to_world(Patches::centre<float>(k));
            CHECK(rlpg::states(guide).update(0, frame.n, w, biggest) == rlpg::UpdateStatus::stored);
        }
        guide.refresh();
        CHECK(guide.validate());
        const float bounce = rlpg::states(guide).reflected(0, 1.0f);
        CHECK(std::isfinite(bounce));
        CHECK(bounce > 0.1f * biggest);
        CHECK(std::isfinite(rlpg::states(guide).reflected(0, frame.n, rlpg::Lambertian{1.0f})));
        const auto s = rlpg::states(guide).sample(0, frame.n, glm::vec2(0.3f, 0.6f));
        CHECK(rlpg::states(guide).pdf(0, frame.n, s.direction) == s.pdf);
    }
}

TEST_CASE("prefetch hints touch only valid memory", "[guide]") {
    Guide guide(floor_states(16));
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
    for (rlpg::StateId s = 0; s < rlpg::states(guide).index().size(); ++s) {
        rlpg::states(guide).prefetch(s);
        rlpg::states(guide).prefetch_update(s, frame.n, glm::vec3(0, 0, 1));
        rlpg::states(guide).prefetch_update(s, frame.n,
                                            glm::vec3(0, 0, -1)); // below: nothing to prefetch
    }
    CHECK_THROWS_AS(rlpg::states(guide).prefetch(rlpg::StateId(rlpg::states(guide).index().size())),
                    rlpg_test::AssertionFailure);
    CHECK(guide.statistics().updates == 0);
}

TEST_CASE("the guide samples Q times each patch's mean cosine, or Q alone, over the floor",
          "[guide]") {
    for (const bool product : {true, false}) {
        rlpg::GuideSettings settings;
        settings.cosine_product = product;
        settings.prior_visits = 0.0f;
        settings.uniform_floor = 0.2f;
        Guide guide({{glm::vec3(0.0f), glm::vec3(0, 0, 1)}}, settings);
        double total = 0.0;
        const auto q = [](unsigned k) { return float(1 + k % 7); };
        for (unsigned k = 0; k < Patches::count; ++k) {
            rlpg::states(guide).table().store(0, k, q(k), 1);
            total += q(k) * (product ? Patches::mean_positive_cos(k) : 1.0);
        }
        guide.refresh();
        const rlpg::Frame<float> frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
        for (unsigned k = 0; k < Patches::count; ++k) {
            const double weight = q(k) * (product ? Patches::mean_positive_cos(k) : 1.0);
            const double probability = 0.8 * weight / total + 0.2 / Patches::count;
            INFO("patch " << k << (product ? ", product" : ", Q alone"));
            CHECK(rlpg::states(guide).pdf(0, frame.n, frame.to_world(Patches::centre<float>(k))) ==
                  Approx(probability / Patches::solid_angle)
                      .margin(1.0 / rlpg::Cdf<Patches::count>::resolution / Patches::solid_angle));
        }
    }
}

TEST_CASE("radiance() reads back what each patch learned, with the row prior", "[guide]") {
    for (const bool product : {true, false}) {
        for (const float floor : {0.0f, 0.1f, 0.7f}) {
            rlpg::GuideSettings settings;
            settings.cosine_product = product;
            settings.uniform_floor = floor;
            Guide guide({{glm::vec3(0.0f), glm::vec3(0, 0, 1)}}, settings);
            const auto q = [](unsigned k) { return k % 5 == 0 ? 0.0f : float(1 + k % 7); };
            const auto visits = [](unsigned k) { return std::uint32_t(1 + k % 3); };
            double weighted = 0.0;
            double total = 0.0;
            for (unsigned k = 0; k < Patches::count; ++k) {
                rlpg::states(guide).table().store(0, k, q(k), visits(k));
                weighted += double(visits(k)) * q(k);
                total += visits(k);
            }
            CHECK(rlpg::states(guide).radiance(0, 3) ==
                  0.0f); // not refreshed yet: the snapshot is empty
            guide.refresh();
            const double mean = weighted / total;
            const double prior = settings.prior_visits;
            const auto expected = [&](unsigned k) {
                return (visits(k) * double(q(k)) + prior * mean) / (visits(k) + prior);
            };
            const auto weight = [&](unsigned k) {
                return product ? double(rlpg::mean_cosines<Patches>[k]) : 1.0;
            };
            // Read back from probabilities in units of 2^-16: to within one unit of the row.
            double row = 0.0;
            for (unsigned k = 0; k < Patches::count; ++k) {
                row += expected(k) * weight(k);
            }
            const double unit = row / (1.0 - floor) / rlpg::Cdf<Patches::count>::resolution;
            for (unsigned k = 0; k < Patches::count; ++k) {
                INFO("patch " << k << ", floor " << floor << (product ? ", product" : ""));
                CHECK(rlpg::states(guide).radiance(0, k) ==
                      Approx(expected(k)).epsilon(1e-5).margin(unit / weight(k)));
            }
            CHECK(rlpg::states(guide).radiance(0, Guide::no_patch) == 0.0f);
        }
    }
}

TEST_CASE("radiance() is 0 where the snapshot keeps nothing of Q", "[guide][hard]") {
    rlpg::GuideSettings uniform;
    uniform.uniform_floor = 1.0f;
    Guide guide(floor_states(4), uniform);
    Guide corrupt(floor_states(4));
    for (unsigned k = 0; k < Patches::count; ++k) {
        rlpg::states(guide).table().store(0, k, 2.0f, 1);
        rlpg::states(corrupt).table().store(0, k, k == 9 ? NAN : 2.0f, 1);
    }
    guide.refresh();
    corrupt.refresh();
    for (unsigned k = 0; k < Patches::count; ++k) {
        CHECK(rlpg::states(guide).radiance(0, k) == 0.0f);
        CHECK(rlpg::states(corrupt).radiance(0, k) == 0.0f);
        CHECK(rlpg::states(corrupt).radiance(1, k) == 0.0f); // never visited
    }
}

namespace {
std::string saved(const Guide& guide) {
    std::ostringstream out;
    guide.save(out);
    return out.str();
}
std::optional<Guide> loaded(const std::string& bytes, std::string* error = nullptr) {
    std::istringstream in(bytes);
    return Guide::load(in, error);
}
} // namespace

TEST_CASE("a saved guide loads back bit for bit and samples as before", "[guide][io]") {
    rlpg::GuideSettings settings;
    settings.prior_visits = 2.5f;
    settings.uniform_floor = 0.2f;
    settings.learns = rlpg::LearnedRadiance::mis_weighted;
    settings.reduction = rlpg::ColourReduction::max;
    settings.share.max = 0.95f;
    settings.index.lookup = rlpg::Lookup::by_cell;
    settings.scene_fingerprint = 0x0123456789abcdefull;
    LearnedCone learned(8, glm::vec3(0.5f, 0.5f, 0.0f), settings);
    rlpg::states(learned.guide).learn_share(learned.state, -1.0f); // a share above its initial one
    learned.guide.refresh();
    const std::string bytes = saved(learned.guide);
    std::string error;
    std::optional<Guide> copy = loaded(bytes, &error);
    INFO(error);
    REQUIRE(copy);
    CHECK(saved(*copy) == bytes);
    CHECK(copy->settings().prior_visits == 2.5f);
    CHECK(copy->settings().uniform_floor == 0.2f);
    CHECK(copy->settings().learns == rlpg::LearnedRadiance::mis_weighted);
    CHECK(copy->settings().reduction == rlpg::ColourReduction::max);
    CHECK(copy->settings().share.learned);
    CHECK(copy->settings().share.max == 0.95f);
    CHECK(copy->settings().index.lookup == rlpg::Lookup::by_cell);
    CHECK(copy->settings().scene_fingerprint == settings.scene_fingerprint);
    const auto share = [&](const Guide& g) {
        return g.vertex(glm::vec3(0.5f, 0.5f, 0.0f), learned.normal).share();
    };
    CHECK(share(learned.guide) > settings.share.initial);
    CHECK(share(*copy) == share(learned.guide));
    for (unsigned k = 0; k < Patches::count; ++k) {
        CHECK(rlpg::states(*copy).pdf(learned.state, k) ==
              rlpg::states(learned.guide).pdf(learned.state, k));
        CHECK(rlpg::states(*copy).radiance(learned.state, k) ==
              rlpg::states(learned.guide).radiance(learned.state, k));
    }
    CHECK(copy->validate());
    // The header's layout: magic, version 6, then the patch count, little-endian.
    CHECK(bytes.substr(0, 8) == "rlpgQtbl");
    CHECK(bytes.substr(8, 4) == std::string("\6\0\0\0", 4));
    CHECK(bytes.substr(12, 4) == std::string("\x80\0\0\0", 4));
}

TEST_CASE("version 1 to 5 files load, with the default shares, the exact lookup, no "
          "refinement and Duff's frames",
          "[guide][io]") {
    rlpg::GuideSettings settings;
    settings.learns = rlpg::LearnedRadiance::unsampled;
    settings.share.initial = 0.5f;
    settings.index.lookup = rlpg::Lookup::exact; // all that versions 1 to 3 knew
    LearnedCone learned(10, glm::vec3(0.5f, 0.5f, 0.0f), settings);
    const std::string bytes = saved(learned.guide);
    const std::size_t lookup_at = 8 + 4 * 4 + 1 + 5 * 4 + 1 + 2 + 1 + 4 * 4 + 2 * 4 + 8;
    const std::size_t points_at = lookup_at + 1 + 4 + 8 + 4 + 8 + 8;
    const std::size_t states = rlpg::states(learned.guide).index().size();
    // Version 5 is version 6 without the scene's fingerprint before the state count, each
    // state's tangent after its normal, the states' fingerprint after them and the colours at
    // the end.
    const auto version_5 = [&](std::string file) {
        file.resize(file.size() - 16 * states);
        file.erase(points_at + states * 36, 8);
        for (std::size_t s = states; s-- > 0;) {
            file.erase(points_at + s * 36 + 24, 12);
        }
        file.erase(points_at - 16, 8);
        file[8] = 5;
        return file;
    };
    const std::string v5 = version_5(bytes);
    // Version 4 is version 5 without the cell size and refinement after the lookup mode, and
    // version 3 is version 4 without the lookup mode after the lookup's other settings.
    std::string v4 = v5;
    v4.erase(lookup_at + 1, 4 + 8 + 4);
    v4[8] = 4;
    std::string v3 = v4;
    v3.erase(lookup_at, 1);
    v3[8] = 3;
    // Version 2 is version 3 without the shares: their settings after the colour reduction,
    // and their parameters after the table.
    const std::size_t learns_at = 8 + 4 * 4 + 1 + 5 * 4 + 1;
    std::string v2 = v3.substr(0, v3.size() - 4 * rlpg::states(learned.guide).index().size());
    v2.erase(learns_at + 2, 1 + 4 * 4);
    v2[8] = 2;
    // Version 1 is version 2 without the two bytes after cosine_product.
    std::string v1 = v2;
    v1.erase(learns_at, 2);
    v1[8] = 1;
    for (const std::string& file : {v1, v2, v3, v4, v5}) {
        std::string error;
        std::optional<Guide> old = loaded(file, &error);
        INFO(error);
        REQUIRE(old);
        CHECK(old->settings().index.lookup == rlpg::Lookup::exact);
        CHECK(old->settings().refinement.memory_budget == 0);
        // Their rows were learned in Duff's frame of the query's normal: at a state's normal,
        // they are read in that frame still.
        for (rlpg::StateId s = 0; s < states; ++s) {
            const glm::vec3 n = rlpg::states(*old).index().point(s).normal;
            CHECK(rlpg::states(*old).frame(s, n).s == rlpg::Frame<float>::from_normal(n).s);
        }
        if (file[8] >= 3) {
            CHECK(version_5(saved(*old)) == v5);
            continue;
        }
        const bool version_1 = file[8] == 1;
        CHECK(old->settings().learns ==
              (version_1 ? rlpg::LearnedRadiance::all : rlpg::LearnedRadiance::unsampled));
        CHECK(old->settings().reduction == rlpg::ColourReduction::luminance);
        CHECK(old->settings().share.initial == rlpg::ShareSettings{}.initial);
        for (unsigned k = 0; k < Patches::count; ++k) {
            CHECK(rlpg::states(*old).pdf(learned.state, k) ==
                  rlpg::states(learned.guide).pdf(learned.state, k));
        }
    }
}

TEST_CASE("anything but a saved guide of the same layout is refused with its reason",
          "[guide][io]") {
    LearnedCone learned(9, glm::vec3(0.5f, 0.5f, 0.0f));
    const std::string bytes = saved(learned.guide);
    std::string error;
    // Every truncation, and not a crash among them.
    for (std::size_t length = 0; length < bytes.size(); length += 1 + length / 64) {
        INFO("length " << length);
        CHECK_FALSE(loaded(bytes.substr(0, length), &error));
        CHECK(error.find("rlpg::Guide::load: ") == 0);
    }
    CHECK_FALSE(loaded("not a guide at all, longer than a header would be", &error));
    CHECK_THAT(error, rlpg_test::contains("magic"));
    std::string version = bytes;
    version[8] = 7;
    CHECK_FALSE(loaded(version, &error));
    CHECK_THAT(error, rlpg_test::contains("version 7"));
    version[8] = 0;
    CHECK_FALSE(loaded(version, &error));
    CHECK_THAT(error, rlpg_test::contains("version 0"));
    std::string meaningless = bytes;
    meaningless[8 + 4 * 4 + 1 + 5 * 4 + 1 + 1] = 3; // colour reduction
    CHECK_FALSE(loaded(meaningless, &error));
    CHECK_THAT(error, rlpg_test::contains("has no meaning"));
    meaningless = bytes;
    meaningless[8 + 4 * 4 + 1 + 5 * 4 + 1] = 3; // what Q learns
    CHECK_FALSE(loaded(meaningless, &error));
    CHECK_THAT(error, rlpg_test::contains("has no meaning"));
    meaningless = bytes;
    meaningless[8 + 4 * 4 + 1 + 5 * 4 + 1 + 2] = 2; // whether shares are learned
    CHECK_FALSE(loaded(meaningless, &error));
    CHECK_THAT(error, rlpg_test::contains("has no meaning"));
    // Another layout: the same file read by a guide of 4 x 8 patches.
    std::istringstream in(bytes);
    CHECK_FALSE(rlpg::Guide<rlpg::HemispherePatches<4, 8>>::load(in, &error));
    CHECK_THAT(error, rlpg_test::contains("128 patches (8 x 16)"));
    // A NaN in the table, a negative value, a hostile state count, a bad setting.
    const std::size_t shares_at =
        bytes.size() - (4 + 16) * rlpg::states(learned.guide).index().size();
    std::string nan_value = bytes;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(&nan_value[shares_at - 8], &nan, 4);
    CHECK_FALSE(loaded(nan_value, &error));
    CHECK_THAT(error, rlpg_test::contains("a table value is negative or not finite"));
    std::string nan_share = bytes;
    std::memcpy(&nan_share[shares_at], &nan, 4);
    CHECK_FALSE(loaded(nan_share, &error));
    CHECK_THAT(error, rlpg_test::contains("share's parameter is not finite"));
    std::string negative_colour = bytes;
    const float minus_one = -1.0f;
    std::memcpy(&negative_colour[bytes.size() - 16], &minus_one, 4);
    CHECK_FALSE(loaded(negative_colour, &error));
    CHECK_THAT(error, rlpg_test::contains("colour is negative"));
    const std::size_t lookup_at = 8 + 4 * 4 + 1 + 5 * 4 + 1 + 2 + 1 + 4 * 4 + 2 * 4 + 8;
    meaningless = bytes;
    meaningless[lookup_at] = 2;
    CHECK_FALSE(loaded(meaningless, &error));
    CHECK_THAT(error, rlpg_test::contains("has no meaning"));
    const std::size_t states_at = lookup_at + 1 + 4 + 8 + 4 + 8;
    std::string hostile = bytes.substr(0, states_at + 8);
    for (int i = 0; i < 8; ++i) {
        hostile[states_at + std::size_t(i)] = i < 4 ? '\xff' : '\0'; // 2^32 - 1 states
    }
    CHECK_FALSE(loaded(hostile, &error));
    CHECK_THAT(error, rlpg_test::contains("out of range"));
    hostile[states_at + 3] = '\0'; // 2^24 - 1 states, none of them in the stream
    CHECK_FALSE(loaded(hostile, &error));
    CHECK_THAT(error, rlpg_test::contains("truncated in the state points"));
    // A tangent that is not orthogonal to its state's normal (0, 0, 1): the first state's z.
    std::string tilted = bytes;
    const float half = 0.5f;
    std::memcpy(&tilted[states_at + 8 + 24 + 8], &half, 4);
    CHECK_FALSE(loaded(tilted, &error));
    CHECK_THAT(error, rlpg_test::contains("tangent"));
    // A flipped bit in a position: a guide that would load, and learn somewhere else.
    std::string flipped = bytes;
    flipped[states_at + 8 + 1] = char(flipped[states_at + 8 + 1] ^ 0x10);
    CHECK_FALSE(loaded(flipped, &error));
    CHECK_THAT(error, rlpg_test::contains("fingerprint"));
    std::string floor = bytes;
    const float two = 2.0f;
    std::memcpy(&floor[8 + 4 * 4 + 1 + 4], &two, 4); // uniform_floor
    CHECK_FALSE(loaded(floor, &error));
    CHECK_THAT(error, rlpg_test::contains("uniform_floor"));
    std::string share_bounds = bytes;
    const std::size_t share_at = 8 + 4 * 4 + 1 + 5 * 4 + 1 + 2;
    // A bound of 2 (the default learns).
    std::memcpy(&share_bounds[share_at + 1 + 2 * 4], &two, 4);
    CHECK_FALSE(loaded(share_bounds, &error));
    CHECK_THAT(error, rlpg_test::contains("ShareSettings"));
}

TEST_CASE("merging two halves of a run gives the run", "[guide][io]") {
    const Scene scene;
    Guide first(floor_states(16));
    Guide second(floor_states(16));
    Guide both(floor_states(16));
    rlpg_test::Random random(31);
    for (int i = 0; i < 60000; ++i) {
        const rlpg::StateId state = rlpg::StateId(random.next() % 16);
        const glm::vec3 w = uniform_direction(scene.frame, random);
        const float target = cone_light(w, scene.axis) * (0.5f + random.uniform());
        rlpg::states((i < 30000 ? first : second)).update(state, scene.frame.n, w, target);
        rlpg::states(both).update(state, scene.frame.n, w, target);
    }
    // State 3's share rises in the first half and falls in the second; the merge pools the
    // shares' logits by the row's visits.
    const auto share = [](Guide& g) {
        g.refresh();
        const rlpg::StatePoint& p = rlpg::states(g).index().point(3);
        return double(g.vertex(p.position, p.normal).share());
    };
    const auto visits = [](const Guide& g) {
        double n = 0.0;
        for (unsigned k = 0; k < Patches::count; ++k) {
            n += rlpg::states(g).table().visits(3, k);
        }
        return n;
    };
    for (int i = 0; i < 20; ++i) {
        rlpg::states(first).learn_share(3, -1.0f);
        rlpg::states(second).learn_share(3, 1.0f);
    }
    const auto logit = [](double c) { return std::log(c / (1.0 - c)); };
    const double n1 = visits(first);
    const double n2 = visits(second);
    const double pooled = (n1 * logit(share(first)) + n2 * logit(share(second))) / (n1 + n2);
    REQUIRE(share(first) > share(second));
    REQUIRE(first.merge(second) == Guide::MergeStatus::merged);
    CHECK(share(first) == Approx(1.0 / (1.0 + std::exp(-pooled))).epsilon(1e-4));
    first.refresh();
    both.refresh();
    for (std::size_t s = 0; s < 16; ++s) {
        for (unsigned k = 0; k < Patches::count; ++k) {
            // Under the harmonic rate both are the mean of the same targets.
            REQUIRE(rlpg::states(first).table().visits(s, k) ==
                    rlpg::states(both).table().visits(s, k));
            REQUIRE(rlpg::states(first).table().value(s, k) ==
                    Approx(rlpg::states(both).table().value(s, k)).epsilon(1e-4).margin(1e-6));
        }
        CHECK(rlpg::states(first).pdf(rlpg::StateId(s), 0) ==
              Approx(rlpg::states(both).pdf(rlpg::StateId(s), 0)).epsilon(1e-3));
    }
    CHECK(first.statistics().updates == both.statistics().updates);
    // Refused, named, and nothing changed: other states, other settings, another scene.
    const std::string before = saved(first);
    std::string difference;
    Guide other_states(floor_states(17));
    CHECK(first.merge(other_states, &difference) == Guide::MergeStatus::different_states);
    CHECK_THAT(difference, rlpg_test::contains("16 states against 17"));
    std::vector<rlpg::StatePoint> moved = floor_states(16);
    moved[5].position.x += 1e-3f;
    CHECK(first.merge(Guide(moved), &difference) == Guide::MergeStatus::different_states);
    CHECK_THAT(difference, rlpg_test::contains("state 5"));
    rlpg::GuideSettings other;
    other.learns = rlpg::LearnedRadiance::unsampled;
    CHECK(first.merge(Guide(floor_states(16), other), &difference) ==
          Guide::MergeStatus::different_settings);
    CHECK_THAT(difference, rlpg_test::contains("learns"));
    other = {};
    other.scene_fingerprint = 42;
    CHECK(first.merge(Guide(floor_states(16), other), &difference) ==
          Guide::MergeStatus::different_settings);
    CHECK_THAT(difference, rlpg_test::contains("scene_fingerprint"));
    CHECK(saved(first) == before);
}

TEST_CASE("a vertex is its state and frame: it samples, evaluates and reflects as the guide does",
          "[guide][vertex]") {
    LearnedCone c(61, glm::vec3(0.5f, 0.5f, 0.0f));
    const glm::vec3 p(0.5f, 0.5f, 0.0f);
    const Guide::Vertex v = c.guide.vertex(p, c.normal);
    CHECK(v.state() == c.state);
    CHECK(c.guide.vertex(p, c.frame.n).state() == c.state);
    const Guide::Location where = c.guide.locate(p); // the lookup in stages: the same state
    rlpg::states(c.guide).index().prefetch_candidates(where);
    CHECK(c.guide.vertex(where, c.frame.n).state() == c.state);
    std::optional<Guide::Vertex> in_place; // built where it lives: the same vertex
    in_place.emplace(c.guide, where, c.frame.n);
    CHECK(in_place->state() == c.state);
    CHECK(in_place->frame().n == c.frame.n);
    CHECK(in_place->guide() == &c.guide);
    CHECK(v.frame().n == c.frame.n);
    rlpg_test::Random random(62);
    for (int i = 0; i < 1000; ++i) {
        const glm::vec2 u(random.uniform(), random.uniform());
        const rlpg::DirectionSample a = v.sample(u);
        const rlpg::DirectionSample b = rlpg::states(c.guide).sample(c.state, c.frame.n, u);
        REQUIRE(a.direction == b.direction);
        REQUIRE(a.pdf == b.pdf);
        REQUIRE(v.patch(a.direction) ==
                rlpg::states(c.guide).patch(c.state, c.normal, a.direction));
        REQUIRE(v.pdf(a.direction) == rlpg::states(c.guide).pdf(c.state, c.frame.n, a.direction));
        REQUIRE(v.radiance(a.patch) == rlpg::states(c.guide).radiance(c.state, a.patch));
    }
    CHECK(v.reflected(0.5f) == rlpg::states(c.guide).reflected(c.state, 0.5f));
    // An RGB albedo reflects per channel, times the state's tint: white where grey arrived.
    const glm::vec3 rgb(0.2f, 0.5f, 0.8f);
    CHECK(v.tint() == glm::vec3(1.0f));
    CHECK(v.reflected(rgb) == rgb * v.reflected(1.0f));
    // A Lambertian BSDF through the general path gives the snapshot's value, scalar or RGB.
    CHECK(v.reflected(rlpg::Lambertian{0.5f}) == Approx(v.reflected(0.5f)).epsilon(1e-5));
    const glm::vec3 general = v.reflected([&](const glm::vec3&) { return rgb / pi; });
    for (int channel = 0; channel < 3; ++channel) {
        CHECK(general[channel] == Approx(v.reflected(rgb)[channel]).epsilon(1e-5));
    }
}

TEST_CASE("colour reductions", "[guide][vertex]") {
    const glm::vec3 rgb(0.1f, 0.4f, 1.0f);
    CHECK(rlpg::reduce(rgb, rlpg::ColourReduction::luminance) ==
          Approx(0.2126 * 0.1 + 0.7152 * 0.4 + 0.0722 * 1.0));
    CHECK(rlpg::reduce(rgb, rlpg::ColourReduction::mean) == Approx(0.5));
    CHECK(rlpg::reduce(rgb, rlpg::ColourReduction::max) == 1.0f);
    for (const auto how : {rlpg::ColourReduction::luminance, rlpg::ColourReduction::mean,
                           rlpg::ColourReduction::max}) {
        CHECK(rlpg::reduce(glm::vec3(0.7f), how) == 0.7f); // grey: itself, exactly
    }
}

namespace {
/// A cosine-weighted BSDF sampler about the frame's normal, as a renderer would pass it.
struct CosineSampler {
    const rlpg::Frame<float>& frame;
    rlpg_test::Random& random;
    rlpg::BsdfDirection operator()() const {
        const float r = std::sqrt(random.uniform());
        const float phi = 2 * pi * random.uniform();
        const glm::vec3 local(r * std::cos(phi), r * std::sin(phi), std::sqrt(1 - r * r));
        return {frame.to_world(local), local.z / pi};
    }
};
} // namespace

TEST_CASE("the one-sample mixture samples the density it reports (chi-square)", "[guide][vertex]") {
    LearnedCone c(63, glm::vec3(0.5f, 0.5f, 0.0f));
    const Guide::Vertex v = c.guide.vertex(glm::vec3(0.5f, 0.5f, 0.0f), c.normal);
    rlpg_test::Random& random = c.random;
    const auto cosine_pdf = [&](const glm::vec3& w) {
        return std::max(0.0f, glm::dot(w, c.normal)) / pi;
    };
    using Fine = rlpg::HemispherePatches<16, 32>;
    const float probabilities[] = {0.0f, 0.3f, 1.0f};
    for (const float p : probabilities) {
        const int samples = 200000;
        std::vector<double> observed(Fine::count, 0.0);
        int guided = 0;
        int borders = 0;
        for (int i = 0; i < samples; ++i) {
            const rlpg::MixtureSample m =
                v.sample_mixture(p, random.uniform(), glm::vec2(random.uniform(), random.uniform()),
                                 CosineSampler{c.frame, random}, cosine_pdf);
            REQUIRE(m.pdf > 0.0f);
            // The reported density is the mixture's, whichever technique drew, except where a
            // guided direction on a patch border maps back to the neighbouring patch.
            if (m.patch != v.patch(m.direction)) {
                REQUIRE(m.technique == rlpg::Technique::guide);
                ++borders;
            } else {
                REQUIRE(
                    m.pdf ==
                    Approx(v.mixture_pdf(p, m.direction, cosine_pdf(m.direction))).epsilon(1e-4));
            }
            guided += m.technique == rlpg::Technique::guide;
            const glm::vec3 local = c.frame.to_local(m.direction);
            observed[Fine::index(glm::vec3(local.x, local.y, std::max(local.z, 0.0f)))] += 1;
        }
        std::vector<double> expected(Fine::count);
        for (unsigned cell = 0; cell < Fine::count; ++cell) {
            // The cosine density varies inside a cell: integrate it exactly over the cell's
            // z range (uniform in z), the guide's is constant there.
            const glm::vec3 centre = c.frame.to_world(Fine::centre<float>(cell));
            expected[cell] =
                samples * Fine::solid_angle *
                (p * v.pdf(centre) + (1 - p) * float(Fine::mean_positive_cos(cell) / pi));
        }
        const auto result =
            rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 3));
        INFO("guide probability " << p << ": p = " << result.p_value << " " << result.reason);
        CHECK(result.passed);
        CHECK(guided == Approx(p * samples).margin(5 * std::sqrt(samples * 0.25) + 1));
        CHECK(borders <= samples / 10000);
    }
    // A BSDF sampler that draws nothing gives no sample; the guide is never asked then.
    const rlpg::MixtureSample none = v.sample_mixture(
        0.5f, 0.9f, glm::vec2(0.5f),
        [] {
            return rlpg::BsdfDirection{{0, 0, 1}, 0.0f};
        },
        cosine_pdf);
    CHECK(none.pdf == 0.0f);
    CHECK(none.technique == rlpg::Technique::bsdf);
    CHECK_THROWS_AS(
        v.sample_mixture(1.5f, 0.5f, glm::vec2(0.5f), CosineSampler{c.frame, random}, cosine_pdf),
        rlpg_test::AssertionFailure);
}

TEST_CASE("the mixture asks the BSDF once: to sample for its draws, its density for the guide's",
          "[guide][vertex]") {
    LearnedCone c(65, glm::vec3(0.5f, 0.5f, 0.0f));
    const Guide::Vertex v = c.guide.vertex(glm::vec3(0.5f, 0.5f, 0.0f), c.normal);
    int sampled = 0;
    int densities = 0;
    glm::vec3 asked(0.0f);
    const auto sample_bsdf = [&] {
        ++sampled;
        return CosineSampler{c.frame, c.random}();
    };
    const auto bsdf_pdf = [&](const glm::vec3& w) {
        ++densities;
        asked = w;
        return std::max(0.0f, glm::dot(w, c.normal)) / pi;
    };
    for (int i = 0; i < 1000; ++i) {
        sampled = densities = 0;
        const rlpg::MixtureSample m = v.sample_mixture(
            0.5f, c.random.uniform(), glm::vec2(c.random.uniform(), c.random.uniform()),
            sample_bsdf, bsdf_pdf);
        if (m.technique == rlpg::Technique::guide) {
            REQUIRE(sampled == 0);
            REQUIRE(densities == 1);
            REQUIRE(asked == m.direction); // so a renderer may evaluate f_s there as well
        } else {
            REQUIRE(sampled == 1);
            REQUIRE(densities == 0);
        }
    }
}

TEST_CASE("a delta lobe beside a smooth one keeps its probability in the mixture",
          "[guide][vertex]") {
    // A plastic-like BSDF: with probability 0.3 a mirror (a delta lobe), else cosine.
    LearnedCone c(67, glm::vec3(0.5f, 0.5f, 0.0f));
    const Guide::Vertex v = c.guide.vertex(glm::vec3(0.5f, 0.5f, 0.0f), c.normal);
    const glm::vec3 mirror = c.frame.to_world(glm::normalize(glm::vec3(0.3f, 0.1f, 0.9f)));
    const auto coated = [&] {
        if (c.random.uniform() < 0.3f) {
            return rlpg::BsdfDirection{mirror, 0.3f, true};
        }
        rlpg::BsdfDirection d = CosineSampler{c.frame, c.random}();
        d.pdf *= 0.7f; // the BSDF's density: the cosine lobe is drawn 0.7 of the time
        return d;
    };
    const auto smooth_pdf = [&](const glm::vec3& w) { // the cosine lobe's part of the density
        return 0.7f * std::max(0.0f, glm::dot(w, c.normal)) / pi;
    };
    constexpr int samples = 100000;
    constexpr float p = 0.4f;
    int deltas = 0;
    for (int i = 0; i < samples; ++i) {
        const rlpg::MixtureSample m =
            v.sample_mixture(p, c.random.uniform(),
                             glm::vec2(c.random.uniform(), c.random.uniform()), coated, smooth_pdf);
        if (m.delta) {
            ++deltas;
            REQUIRE(m.technique == rlpg::Technique::bsdf);
            REQUIRE(m.direction == mirror);
            REQUIRE(m.pdf == Approx((1 - p) * 0.3f)); // a probability: nothing else draws it
            REQUIRE(m.patch == v.patch(mirror));
        } else if (m.patch == v.patch(m.direction)) {
            REQUIRE(m.pdf ==
                    Approx(v.mixture_pdf(p, m.direction, smooth_pdf(m.direction))).epsilon(1e-4));
        }
    }
    CHECK(deltas == Approx((1 - p) * 0.3 * samples).margin(5 * std::sqrt(samples * 0.25)));
}

TEST_CASE("a vertex refuses a normal that is not unit length", "[guide][vertex]") {
    Guide guide(floor_states(8));
    CHECK_THROWS_AS(guide.vertex(glm::vec3(0.5f), glm::vec3(0, 0, 2)), rlpg_test::AssertionFailure);
    const glm::vec3 bent(0, 0, 1.5f);
    CHECK_THROWS_AS(guide.vertex(glm::vec3(0.5f), bent), rlpg_test::AssertionFailure);
    std::optional<Guide::Vertex> in_place; // built in place: refused alike, and left empty
    CHECK_THROWS_AS(in_place.emplace(guide, guide.locate(glm::vec3(0.5f)), bent),
                    rlpg_test::AssertionFailure);
    CHECK_FALSE(in_place.has_value());
}

TEST_CASE("statistics tell a guide that was never refreshed", "[guide]") {
    Guide guide(floor_states(8));
    const Scene scene;
    rlpg_test::Random random(71);
    for (int i = 0; i < 100; ++i) {
        rlpg::states(guide).update(rlpg::StateId(i % 3), scene.normal,
                                   uniform_direction(scene.frame, random), 1.0f);
    }
    CHECK(guide.statistics().stale_rows == 3);
    CHECK(guide.statistics().refreshed_rows == 0);
    guide.refresh();
    CHECK(guide.statistics().stale_rows == 0);
    CHECK(guide.statistics().refreshed_rows == 3);
}
