#include "support.hpp"

#include <rlpg/guide.hpp>
#include <rlpg/refinement.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {
using Patches = rlpg::HemispherePatches<8, 16>;
using Guide = rlpg::Guide<Patches>;
const glm::vec3 up(0.0f, 0.0f, 1.0f);

rlpg::GuideSettings refined(std::size_t budget, float split_factor = 0.25f) {
    rlpg::GuideSettings s;
    s.index.lookup = rlpg::Lookup::by_cell;
    s.refinement.memory_budget = budget;
    s.refinement.split_factor = split_factor;
    return s;
}

std::vector<rlpg::StatePoint> floor_states(std::size_t count) {
    const std::vector<glm::vec3> v{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    return rlpg::points_on_mesh(v, {0, 1, 2, 0, 2, 3}, count);
}

/// Paths landing on the unit floor at z = 0 from above, each teaching its patch towards a
/// light overhead, in the order `order` gives.
void land_on_floor(Guide& guide, const std::vector<std::size_t>& order) {
    for (const std::size_t i : order) {
        const glm::vec3 p(float(i % 64) / 64.0f + 1e-3f, float(i / 64 % 64) / 64.0f + 1e-3f, 0.0f);
        const Guide::Vertex v = guide.vertex(p, up);
        const glm::vec3 w = glm::normalize(glm::vec3(0.2f - p.x, 0.3f - p.y, 1.0f));
        rlpg::states(guide).update(v.state(), up, w, 1.0f + p.x);
    }
}

std::vector<std::size_t> in_order(std::size_t count) {
    std::vector<std::size_t> order(count);
    for (std::size_t i = 0; i < count; ++i) {
        order[i] = i % 4096;
    }
    return order;
}

std::string saved(const Guide& guide) {
    std::ostringstream out;
    guide.save(out);
    return out.str();
}

bool same_states(const Guide& a, const Guide& b) {
    if (rlpg::states(a).index().size() != rlpg::states(b).index().size()) {
        return false;
    }
    for (rlpg::StateId s = 0; s < rlpg::states(a).index().size(); ++s) {
        if (rlpg::states(a).index().point(s).position !=
                rlpg::states(b).index().point(s).position ||
            rlpg::states(a).index().point(s).normal != rlpg::states(b).index().point(s).normal) {
            return false;
        }
    }
    return true;
}
} // namespace

TEST_CASE("a busy state splits at the median of its arrivals, its first child in its place",
          "[refinement]") {
    const std::vector<rlpg::StatePoint> points{{{0, 0, 0}, up}, {{5, 0, 0}, up}};
    std::vector<rlpg::Arrival> arrivals;
    for (int x = 0; x < 4; ++x) { // four cells along x answered by state 0, one by state 1
        arrivals.push_back({glm::vec3(float(x) + 0.5f, 0.5f, 0.5f), 5, 0});
    }
    arrivals.push_back({glm::vec3(5.5f, 0.5f, 0.5f), 5, 1});
    const rlpg::RefinementPlan plan = rlpg::plan_refinement(points, {100, 100}, arrivals, 10, 50);
    REQUIRE(plan.points.size() == 3); // state 1 has one cell: nothing to split it by
    CHECK(plan.added() == 1);
    // The halves {0.5, 1.5} and {2.5, 3.5}: the cell nearest each half's mean (the first of
    // two as near).
    CHECK(plan.points[0].position == glm::vec3(0.5f, 0.5f, 0.5f));
    CHECK(plan.points[2].position == glm::vec3(2.5f, 0.5f, 0.5f));
    CHECK(plan.points[0].normal == up);
    CHECK(plan.points[2].normal == up);
    CHECK(plan.points[1].position == points[1].position);
    CHECK(plan.source == std::vector<rlpg::StateId>{0, 1, 0});
    CHECK(plan.child == std::vector<std::uint8_t>{1, 0, 1});

    SECTION("below the threshold, or beyond the budget, nothing splits") {
        CHECK(rlpg::plan_refinement(points, {49, 100}, arrivals, 10, 50).added() == 0);
        CHECK(rlpg::plan_refinement(points, {100, 100}, arrivals, 2, 50).added() == 0);
    }
    SECTION("the plan depends on the arrivals' set, not their order") {
        std::vector<rlpg::Arrival> shuffled = arrivals;
        std::reverse(shuffled.begin(), shuffled.end());
        std::swap(shuffled[1], shuffled[3]);
        const rlpg::RefinementPlan again =
            rlpg::plan_refinement(points, {100, 100}, shuffled, 10, 50);
        REQUIRE(again.points.size() == plan.points.size());
        for (std::size_t i = 0; i < plan.points.size(); ++i) {
            CHECK(again.points[i].position == plan.points[i].position);
        }
    }
    SECTION("the busiest states split first") {
        std::vector<rlpg::Arrival> both = arrivals;
        both.push_back({glm::vec3(6.5f, 0.5f, 0.5f), 5, 1});
        const rlpg::RefinementPlan busiest = rlpg::plan_refinement(points, {100, 200}, both, 3, 50);
        REQUIRE(busiest.added() == 1);
        CHECK(busiest.source[2] == 1);
    }
}

TEST_CASE("a state without a normal splits by face, each child facing its axis", "[refinement]") {
    const std::vector<rlpg::StatePoint> points{{{0, 0, 0}, glm::vec3(0.0f)}};
    const std::vector<rlpg::Arrival> arrivals{{glm::vec3(0.5f), 4, 0}, // +z: a floor
                                              {glm::vec3(1.5f), 4, 0},
                                              {glm::vec3(0.5f, 2.5f, 0.5f), 3, 0}}; // -y: a wall
    const rlpg::RefinementPlan plan = rlpg::plan_refinement(points, {1000}, arrivals, 8, 1);
    REQUIRE(plan.points.size() == 2);
    CHECK(plan.points[0].normal == glm::vec3(0, -1, 0));
    CHECK(plan.points[0].position == glm::vec3(0.5f, 2.5f, 0.5f));
    CHECK(plan.points[1].normal == up);
}

TEST_CASE("refinement adds states where paths land, within the budget, each child starting "
          "from its parent's row",
          "[refinement][guide]") {
    const std::size_t budget = 2u << 20;
    Guide guide(floor_states(16), refined(budget));
    land_on_floor(guide, in_order(40000));
    guide.refresh();
    std::istringstream copy(saved(guide));
    const std::optional<Guide> before = Guide::load(copy);
    REQUIRE(before);
    const std::size_t added = guide.refine();
    REQUIRE(added > 0);
    CHECK(rlpg::states(guide).index().size() == 16 + added);
    CHECK(guide.bytes_used() <= budget);
    CHECK(guide.validate());
    // A child's row is its parent's with half the visits; one of them takes the parent's id
    // and samples as it did, but for the prior, which weighs more against fewer visits.
    const auto child_of = [&](rlpg::StateId s, rlpg::StateId parent) {
        for (unsigned k = 0; k < Patches::count; ++k) {
            if (rlpg::states(guide).table().value(s, k) !=
                    rlpg::states(*before).table().value(parent, k) ||
                rlpg::states(guide).table().visits(s, k) !=
                    rlpg::states(*before).table().visits(parent, k) / 2) {
                return false;
            }
        }
        return true;
    };
    std::size_t split = 0;
    for (rlpg::StateId s = 0; s < 16; ++s) {
        if (rlpg::states(guide).index().point(s).position ==
            rlpg::states(*before).index().point(s).position) {
            CHECK(rlpg::states(guide).table().visits(s, 0) ==
                  rlpg::states(*before).table().visits(s, 0));
            continue;
        }
        ++split;
        CHECK(child_of(s, s));
        for (unsigned k = 0; k < Patches::count; ++k) {
            CHECK(rlpg::states(guide).pdf(s, k) ==
                  Approx(rlpg::states(*before).pdf(s, k)).epsilon(0.02).margin(1e-4));
        }
    }
    CHECK(split == added);
    for (rlpg::StateId s = 16; s < rlpg::states(guide).index().size(); ++s) {
        bool found = false;
        for (rlpg::StateId parent = 0; parent < 16 && !found; ++parent) {
            found = child_of(s, parent);
        }
        CHECK(found);
    }

    SECTION("refinement goes on while visits come, and stops at the budget") {
        const std::size_t small_budget = Guide::bytes_for(100, refined(0));
        Guide g(floor_states(16), refined(small_budget));
        for (int round = 0; round < 12; ++round) {
            land_on_floor(g, in_order(20000));
            g.refresh();
            (void)g.refine();
            CHECK(g.bytes_used() <= small_budget);
        }
        CHECK(rlpg::states(g).index().size() > 80);
        CHECK(rlpg::states(g).index().size() <= 100);
    }
}

TEST_CASE("end_pass refreshes after every pass and refines after passes 1, 2, 4, 8, ...",
          "[refinement][guide]") {
    Guide guide(floor_states(16), refined(4u << 20));
    // A twin that refreshes every pass and refines when end_pass should: the same states.
    Guide twin(floor_states(16), refined(4u << 20));
    for (int pass = 1; pass <= 9; ++pass) {
        land_on_floor(guide, in_order(20000));
        land_on_floor(twin, in_order(20000));
        const std::size_t added = guide.end_pass();
        twin.refresh();
        const bool refines = pass == 1 || pass == 2 || pass == 4 || pass == 8;
        INFO("pass " << pass);
        CHECK(added == (refines ? twin.refine() : 0));
        CHECK(guide.statistics().stale_rows == 0);
        CHECK(same_states(guide, twin));
        if (pass == 1) {
            CHECK(added > 0); // the floor's paths split the first states
        }
    }
    // Without a budget it is refresh() alone.
    Guide fixed(floor_states(16));
    land_on_floor(fixed, in_order(20000));
    CHECK(fixed.end_pass() == 0);
    CHECK(fixed.statistics().stale_rows == 0);
    CHECK(rlpg::states(fixed).index().size() == 16);
}

TEST_CASE("a refined guide samples the density it reports (chi-square)", "[refinement][guide]") {
    Guide guide(floor_states(8), refined(4u << 20));
    for (int round = 0; round < 3; ++round) {
        land_on_floor(guide, in_order(30000));
        guide.refresh();
        REQUIRE(guide.refine() > 0);
    }
    guide.refresh();
    const rlpg::StateId state = rlpg::states(guide).lookup(glm::vec3(0.7f, 0.6f, 0.0f), up);
    const rlpg::Frame<float> frame = rlpg::Frame<float>::from_normal(up);
    using Fine = rlpg::HemispherePatches<16, 32>;
    std::mt19937 random(5);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    const int samples = 200000;
    std::vector<double> observed(Fine::count, 0.0);
    for (int i = 0; i < samples; ++i) {
        const auto s =
            rlpg::states(guide).sample(state, frame.n, glm::vec2(uniform(random), uniform(random)));
        const glm::vec3 local = frame.to_local(s.direction);
        REQUIRE(s.pdf == rlpg::states(guide).pdf(state, s.patch));
        observed[Fine::index(glm::vec3(local.x, local.y, std::max(local.z, 0.0f)))] += 1;
    }
    std::vector<double> expected(Fine::count);
    for (unsigned cell = 0; cell < Fine::count; ++cell) {
        expected[cell] =
            samples *
            rlpg::states(guide).pdf(state, frame.n, frame.to_world(Fine::centre<float>(cell))) *
            Fine::solid_angle;
    }
    const auto result = rlpg_test::chi_square(observed, expected, 0.01);
    INFO("p = " << result.p_value << " " << result.reason);
    CHECK(result.passed);
    // It learned: where its paths went the pdf is well above the uniform 1 / (2 pi).
    CHECK(rlpg::states(guide).pdf(state, frame.n, glm::normalize(glm::vec3(-0.5f, -0.3f, 1.0f))) >
          0.22f);
}

TEST_CASE("threads learn into a refined guide, and the budget holds throughout",
          "[refinement][guide][threads]") {
    const std::size_t budget = 1u << 20;
    Guide guide(floor_states(8), refined(budget));
    for (int round = 0; round < 4; ++round) {
        std::vector<std::thread> threads;
        for (int t = 0; t < 2; ++t) {
            threads.emplace_back([&guide, t] {
                std::vector<std::size_t> order = in_order(20000);
                std::rotate(order.begin(), order.begin() + 977 * t, order.end());
                land_on_floor(guide, order);
            });
        }
        for (std::thread& t : threads) {
            t.join();
        }
        CHECK(guide.bytes_used() <= budget);
        guide.refresh();
        (void)guide.refine();
        CHECK(guide.bytes_used() <= budget);
        CHECK(guide.validate());
    }
    CHECK(rlpg::states(guide).index().size() > 8);
}

TEST_CASE("the refined states depend on where paths land, not on the order they land in",
          "[refinement][guide]") {
    Guide a(floor_states(8), refined(1u << 20));
    Guide b(floor_states(8), refined(1u << 20));
    for (int round = 0; round < 3; ++round) {
        std::vector<std::size_t> order = in_order(20000);
        land_on_floor(a, order);
        std::reverse(order.begin(), order.end());
        land_on_floor(b, order);
        a.refresh();
        b.refresh();
        CHECK(a.refine() == b.refine());
        CHECK(same_states(a, b));
    }
}

TEST_CASE("a guide from the scene's bounds places its states where paths land",
          "[refinement][guide]") {
    Guide guide(glm::vec3(-1.0f), glm::vec3(2.0f), 8, refined(1u << 20));
    for (int round = 0; round < 4; ++round) {
        land_on_floor(guide, in_order(20000));
        guide.refresh();
        (void)guide.refine();
    }
    // States now face the floor, on it to within a cell: the box's corners are gone from
    // where the floor's paths look.
    const rlpg::StateId s = rlpg::states(guide).lookup(glm::vec3(0.5f, 0.5f, 0.0f), up);
    CHECK(rlpg::states(guide).index().point(s).normal == up);
    CHECK(std::abs(rlpg::states(guide).index().point(s).position.z) <=
          rlpg::states(guide).index().cell_size());
    CHECK(rlpg::states(guide).index().size() > 16);
    CHECK_THROWS_WITH(Guide(glm::vec3(0.0f), glm::vec3(1.0f), 8, rlpg::GuideSettings{}),
                      Catch::Contains("memory_budget"));
}

TEST_CASE("a refined guide saves and loads with its states, cells and budget",
          "[refinement][guide][io]") {
    Guide guide(floor_states(8), refined(1u << 20));
    for (int round = 0; round < 2; ++round) {
        land_on_floor(guide, in_order(20000));
        guide.refresh();
        (void)guide.refine();
    }
    land_on_floor(guide, in_order(5000));
    guide.refresh();
    const std::string bytes = saved(guide);
    std::istringstream in(bytes);
    std::string error;
    std::optional<Guide> copy = Guide::load(in, &error);
    INFO(error);
    REQUIRE(copy);
    CHECK(saved(*copy) == bytes);
    CHECK(same_states(*copy, guide));
    CHECK(rlpg::states(*copy).index().cell_size() == rlpg::states(guide).index().cell_size());
    CHECK(copy->settings().refinement.memory_budget == (1u << 20));
    CHECK(copy->settings().refinement.split_factor == 0.25f);
    for (rlpg::StateId s = 0; s < rlpg::states(guide).index().size(); ++s) {
        for (unsigned k = 0; k < Patches::count; k += 7) {
            CHECK(rlpg::states(*copy).pdf(s, k) == rlpg::states(guide).pdf(s, k));
        }
    }
    // It refines on as the original would.
    land_on_floor(guide, in_order(20000));
    land_on_floor(*copy, in_order(20000));
    guide.refresh();
    copy->refresh();
    CHECK(guide.refine() == copy->refine());
    CHECK(same_states(*copy, guide));
}

TEST_CASE("refinement's settings are refused where they cannot hold", "[refinement][guide]") {
    rlpg::GuideSettings exact = refined(1u << 20);
    exact.index.lookup = rlpg::Lookup::exact;
    CHECK_THROWS_WITH(Guide(floor_states(8), exact), Catch::Contains("Lookup::by_cell"));
    CHECK_THROWS_WITH(Guide(floor_states(8), refined(1u << 20, 0.0f)),
                      Catch::Contains("split_factor"));
    const std::size_t budget = Guide::bytes_for(50, refined(0));
    CHECK_THROWS_WITH(Guide(floor_states(51), refined(budget)),
                      Catch::Contains("more than the memory budget"));
    CHECK(Guide(floor_states(50), refined(budget)).bytes_used() <= budget);
    // Without a budget refine() does nothing.
    Guide fixed(floor_states(8), rlpg::GuideSettings{});
    land_on_floor(fixed, in_order(20000));
    CHECK(fixed.refine() == 0);
    CHECK(rlpg::states(fixed).index().size() == 8);
}
