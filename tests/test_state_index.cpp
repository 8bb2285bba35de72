#include "support.hpp"

#include <rlpg/points.hpp>
#include <rlpg/state_index.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <thread>
#include <vector>

namespace {
constexpr rlpg::Lookup exact_lookup = rlpg::Lookup::exact;

/// The settings of the nearest-state lookup (the default is by cell).
rlpg::StateIndexSettings exact() {
    rlpg::StateIndexSettings settings;
    settings.lookup = exact_lookup;
    return settings;
}

/// The definition, by brute force: the squared distance of the nearest compatible state, or of
/// the nearest state when none is compatible.
float brute_force_distance2(const std::vector<rlpg::StatePoint>& points, const glm::vec3& p,
                            const glm::vec3& n, float min_cos) {
    float best = std::numeric_limits<float>::infinity();
    float best_any = best;
    for (const auto& s : points) {
        const glm::vec3 d = s.position - p;
        const float d2 = glm::dot(d, d);
        best_any = std::min(best_any, d2);
        if (glm::dot(s.normal, n) >= min_cos || s.normal == glm::vec3(0.0f) ||
            n == glm::vec3(0.0f)) {
            best = std::min(best, d2);
        }
    }
    return std::isfinite(best) ? best : best_any;
}

float distance2(const rlpg::StateIndex& index, rlpg::StateId id, const glm::vec3& p) {
    const glm::vec3 d = index.point(id).position - p;
    return glm::dot(d, d);
}

/// The inside of a box, as six walls of two triangles each, facing inwards.
std::vector<rlpg::StatePoint> box_walls(std::size_t count, glm::vec3 offset) {
    std::vector<glm::vec3> v;
    for (int i = 0; i < 8; ++i) {
        v.push_back(offset + glm::vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    }
    const std::vector<std::uint32_t> indices{0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1,
                                             2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3};
    return rlpg::points_on_mesh(v, indices, count);
}

void check_against_brute_force(const std::vector<rlpg::StatePoint>& points, const glm::vec3& centre,
                               float extent, bool with_normals) {
    const rlpg::StateIndex index(points, exact());
    rlpg_test::Random random(17);
    for (int i = 0; i < 3000; ++i) {
        const glm::vec3 p =
            centre + extent * glm::vec3(random.uniform() - 0.5f, random.uniform() - 0.5f,
                                        random.uniform() - 0.5f);
        const glm::vec3 n =
            with_normals ? points[random.next() % points.size()].normal : glm::vec3(0.0f);
        const float expected = brute_force_distance2(points, p, n, index.settings().min_normal_cos);
        rlpg::StateId cached;
        if (i % 2) { // the lookup in stages, which must give the same answer
            const rlpg::StateIndex::Location where = index.locate(p);
            index.prefetch_candidates(where);
            cached = index.nearest(where, n);
        } else {
            cached = index.nearest(p, n);
        }
        const rlpg::StateId uncached = index.nearest_uncached(p, n);
        REQUIRE(distance2(index, uncached, p) == Approx(expected).epsilon(1e-5));
        REQUIRE(distance2(index, cached, p) == Approx(expected).epsilon(1e-5));
    }
    CHECK(index.cached_cells() > 0);
}
} // namespace

TEST_CASE("lookups match brute force", "[state_index]") {
    SECTION("points in a box, position only") {
        check_against_brute_force(rlpg::points_in_box(glm::vec3(0), glm::vec3(1), 2000),
                                  glm::vec3(0.5f), 1.2f, false);
    }
    SECTION("states on the walls of a box, normal-aware") {
        check_against_brute_force(box_walls(3000, glm::vec3(0)), glm::vec3(0.5f), 1.0f, true);
    }
    SECTION("states with and without normals, normal-aware") {
        // A state without a normal is compatible with every query, wherever it sits in a
        // cell's list.
        std::vector<rlpg::StatePoint> points = box_walls(3000, glm::vec3(0));
        for (std::size_t i = 0; i < points.size(); i += 7) {
            points[i].normal = glm::vec3(0.0f);
        }
        check_against_brute_force(points, glm::vec3(0.5f), 1.0f, true);
    }
    SECTION("1e5 units from the origin") {
        check_against_brute_force(box_walls(3000, glm::vec3(1e5f, -1e5f, 1e5f)),
                                  glm::vec3(1e5f + 0.5f, -1e5f + 0.5f, 1e5f + 0.5f), 1.0f, true);
    }
}

TEST_CASE("any position can be located, and its staged lookup answers as nearest does",
          "[state_index]") {
    const rlpg::StateIndex index(box_walls(500, glm::vec3(0)), exact());
    const float inf = std::numeric_limits<float>::infinity();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const glm::vec3 inside(0.5f, 0.5f, 0.01f);
    for (const glm::vec3& p : {inside, glm::vec3(1e30f), glm::vec3(-1e30f, 0.0f, 0.0f),
                               glm::vec3(inf, 0.0f, 0.0f), glm::vec3(nan)}) {
        index.prefetch_candidates(index.locate(p));
    }
    CHECK(index.cached_cells() == 0); // locating never fills the cache
    const rlpg::StateIndex::Location where = index.locate(inside);
    const rlpg::StateId id = index.nearest(where, glm::vec3(0, 0, 1));
    index.prefetch_candidates(where); // a cached cell
    CHECK(index.nearest(where, glm::vec3(0, 0, 1)) == id);
    CHECK(id == index.nearest(inside, glm::vec3(0, 0, 1)));
    CHECK(id == index.nearest_uncached(inside, glm::vec3(0, 0, 1)));
    // Another index's Location names a cell of this one's grid by coordinates: exact still.
    const rlpg::StateIndex other(box_walls(4000, glm::vec3(-3.0f, 2.0f, 0.5f)), exact());
    rlpg_test::Random random(5);
    for (int i = 0; i < 500; ++i) {
        const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
        const glm::vec3 n = index.point(rlpg::StateId(random.next() % index.size())).normal;
        REQUIRE(distance2(index, index.nearest(other.locate(p), n), p) ==
                distance2(index, index.nearest_uncached(p, n), p));
    }
    // Beyond the grid the tree answers a located position too.
    const glm::vec3 far(1e30f, 0.0f, 0.0f);
    CHECK(index.nearest(index.locate(far), glm::vec3(0, 0, 1)) ==
          index.nearest_uncached(far, glm::vec3(0, 0, 1)));
}

TEST_CASE("the normal decides between states on either side of a corner", "[state_index]") {
    // A floor state and a wall state; the query on the floor is nearer the wall's state.
    const rlpg::StateIndex index(
        {{{0.0f, 0.0f, 0.0f}, {0, 0, 1}}, {{1.0f, 0.0f, 0.2f}, {-1, 0, 0}}});
    const glm::vec3 near_wall(0.9f, 0.0f, 0.0f);
    CHECK(index.nearest(near_wall, glm::vec3(0, 0, 1)) == 0);
    CHECK(index.nearest(near_wall, glm::vec3(-1, 0, 0)) == 1);
    CHECK(index.nearest(near_wall, glm::vec3(0.0f)) == 1); // no normal: nearest
    // A ceiling normal matches neither: the nearest state answers.
    CHECK(index.nearest(near_wall, glm::vec3(0, 0, -1)) == 1);
}

TEST_CASE("degenerate point sets", "[state_index]") {
    CHECK_THROWS_WITH(rlpg::StateIndex({}), rlpg_test::contains("empty"));
    CHECK_THROWS_WITH(rlpg::StateIndex({{{NAN, 0, 0}, {0, 0, 1}}}),
                      rlpg_test::contains("not finite"));
    CHECK_THROWS_WITH(rlpg::StateIndex({{{0, 0, 0}, {0, INFINITY, 1}}}),
                      rlpg_test::contains("not finite"));
    rlpg::StateIndexSettings bad;
    bad.cell_size_factor = 0.0f;
    CHECK_THROWS_WITH(rlpg::StateIndex({{{0, 0, 0}, {0, 0, 1}}}, bad),
                      rlpg_test::contains("cell_size_factor"));
    bad = {};
    bad.lookup = rlpg::Lookup(2);
    CHECK_THROWS_WITH(rlpg::StateIndex({{{0, 0, 0}, {0, 0, 1}}}, bad),
                      rlpg_test::contains("lookup"));
    bad = {};
    bad.min_normal_cos = NAN;
    CHECK_THROWS_WITH(rlpg::StateIndex({{{0, 0, 0}, {0, 0, 1}}}, bad),
                      rlpg_test::contains("min_normal_cos"));

    // Finite coordinates near the float maximum are finite, whatever their sum.
    const float huge = 3e38f;
    const rlpg::StateIndex far({{{huge, huge, 0}, {0, 0, 1}}, {{-huge, -huge, 0}, {0, 0, 1}}},
                               exact());
    CHECK(far.nearest(glm::vec3(huge, huge, 0), glm::vec3(0, 0, 1)) == 0);
    CHECK(far.nearest(glm::vec3(-huge, -huge, 0), glm::vec3(0, 0, 1)) == 1);

    const rlpg::StateIndex one({{{1, 2, 3}, {0, 0, 1}}}, exact());
    CHECK(one.nearest(glm::vec3(100, -5, 7), glm::vec3(0, 0, -1)) == 0);
    CHECK(one.nearest(glm::vec3(1e30f, 0, 0), glm::vec3(0, 0, 1)) == 0); // beyond the grid

    const std::vector<rlpg::StatePoint> same(50, {{4, 4, 4}, {0, 1, 0}});
    const rlpg::StateIndex duplicates(same, exact());
    CHECK(duplicates.nearest(glm::vec3(0.0f), glm::vec3(0, 1, 0)) < 50);
    CHECK(duplicates.cell_size() > 0.0f);

    auto pairs = rlpg::points_in_box(glm::vec3(0), glm::vec3(1), 300);
    pairs.insert(pairs.end(), pairs.begin(), pairs.end());
    check_against_brute_force(pairs, glm::vec3(0.5f), 1.0f, false);
}

TEST_CASE("concurrent lookups fill the cache and agree with the tree", "[state_index][threads]") {
    const auto points = box_walls(5000, glm::vec3(0));
    const rlpg::StateIndex index(points, exact());
    std::vector<int> mismatches(4, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([&, t] {
            rlpg_test::Random random(100); // same queries on every thread: they race per cell
            for (int i = 0; i < 4000; ++i) {
                const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
                const glm::vec3 n = points[random.next() % points.size()].normal;
                mismatches[t] += distance2(index, index.nearest(p, n), p) !=
                                 distance2(index, index.nearest_uncached(p, n), p);
            }
        });
    }
    for (auto& thread : threads) {
        thread.join();
    }
    for (const int m : mismatches) {
        CHECK(m == 0);
    }
    CHECK(index.bytes_used() > points.size() * sizeof(rlpg::StatePoint));
}

TEST_CASE("a million states: exact answers, cached or not", "[state_index][hard]") {
    const auto points = box_walls(1000000, glm::vec3(-3.0f, 7.0f, 2.0f));
    const rlpg::StateIndex index(points, exact());
    rlpg_test::Random random(71);
    for (int i = 0; i < 40; ++i) {
        const glm::vec3 p = glm::vec3(-3.0f, 7.0f, 2.0f) +
                            glm::vec3(random.uniform(), random.uniform(), random.uniform());
        const glm::vec3 n = points[random.next() % points.size()].normal;
        const float expected = brute_force_distance2(points, p, n, index.settings().min_normal_cos);
        CHECK(distance2(index, index.nearest(p, n), p) == Approx(expected).epsilon(1e-5));
        CHECK(distance2(index, index.nearest_uncached(p, n), p) == Approx(expected).epsilon(1e-5));
    }
}

TEST_CASE("the cache holds four cells a state up to 16384 cells (by cell 65536), one a state "
          "beyond",
          "[state_index]") {
    CHECK(rlpg::default_max_cells(1000, exact_lookup) == 4000);
    CHECK(rlpg::default_max_cells(10000, exact_lookup) == 16384);
    CHECK(rlpg::default_max_cells(57600, exact_lookup) == 57600);
    constexpr rlpg::Lookup by_cell = rlpg::Lookup::by_cell;
    CHECK(rlpg::default_max_cells(1000, by_cell) == 4000);
    CHECK(rlpg::default_max_cells(10000, by_cell) == 40000);
    CHECK(rlpg::default_max_cells(57600, by_cell) == 65536);
    CHECK(rlpg::default_max_cells(100000, by_cell) == 100000);
    // 64 states in a box, queried all over it: past the bound the tree answers, still exactly.
    const std::vector<rlpg::StatePoint> points =
        rlpg::points_in_box(glm::vec3(0), glm::vec3(1), 64);
    for (const std::size_t bound : {std::size_t(0), std::size_t(32)}) {
        rlpg::StateIndexSettings settings = exact();
        settings.max_cached_cells = bound;
        const rlpg::StateIndex index(points, settings);
        rlpg_test::Random random(29);
        for (int i = 0; i < 20000; ++i) {
            const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
            const glm::vec3 none(0.0f);
            REQUIRE(distance2(index, index.nearest(p, none), p) ==
                    distance2(index, index.nearest_uncached(p, none), p));
        }
        INFO("bound " << bound << ", cells " << index.cached_cells());
        if (bound) {
            CHECK(index.cached_cells() == bound);
        } else { // queries in more cells than there are states: four a state are cached
            CHECK(index.cached_cells() == 4 * points.size());
        }
    }
    // By cell the same bound holds, and what the tree answers past it is counted.
    rlpg::StateIndexSettings settings;
    settings.lookup = by_cell;
    const rlpg::StateIndex index(points, settings);
    rlpg_test::Random random(31);
    std::uint64_t queries = 0;
    for (; index.cached_cells() < 4 * points.size() && queries < 100000; ++queries) {
        const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
        (void)index.nearest(p, glm::vec3(0, 0, 1));
    }
    REQUIRE(index.cached_cells() == 4 * points.size());
    const std::uint64_t filled = index.tree_queries();
    CHECK(filled == index.cached_cells()); // one axis asked: one tree query a cell
    for (int i = 0; i < 1000; ++i) {
        (void)index.nearest(glm::vec3(random.uniform(), random.uniform(), random.uniform()),
                            glm::vec3(0, 0, 1));
    }
    CHECK(index.cached_cells() == 4 * points.size());
    CHECK(index.tree_queries() > filled); // the full cache sends new cells to the tree
}

namespace {
/// Lookup::by_cell's definition, by brute force: the squared distance from the cell's centre
/// to the nearest state compatible with the signed major axis of the query normal.
float by_cell_distance2(const rlpg::StateIndex& index, const std::vector<rlpg::StatePoint>& points,
                        const rlpg::StateIndex::Location& where, const glm::vec3& n) {
    const glm::vec3 a = glm::abs(n);
    const int major = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
    glm::vec3 axis(0.0f);
    axis[major] = n[major] < 0.0f ? -1.0f : 1.0f;
    return brute_force_distance2(points, index.cell_centre(where), axis,
                                 index.settings().min_normal_cos);
}

glm::vec3 random_unit(rlpg_test::Random& random) {
    const float z = 2.0f * random.uniform() - 1.0f;
    const float phi = 6.2831853f * random.uniform();
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
}

rlpg::StateIndexSettings by_cell(std::size_t max_cells = 0) {
    rlpg::StateIndexSettings settings;
    settings.lookup = rlpg::Lookup::by_cell;
    settings.max_cached_cells = max_cells;
    return settings;
}
} // namespace

TEST_CASE("by_cell answers with its cell's state for the normal's major axis", "[state_index]") {
    const auto points = box_walls(3000, glm::vec3(0));
    const rlpg::StateIndex index(points, by_cell());
    const rlpg::StateIndex full(points, by_cell(16)); // most cells answered by the tree
    rlpg_test::Random random(23);
    for (int i = 0; i < 3000; ++i) {
        const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
        const glm::vec3 n =
            i % 2 ? random_unit(random) : points[random.next() % points.size()].normal;
        const rlpg::StateIndex::Location where = index.locate(p);
        const rlpg::StateId id = index.nearest(where, n);
        REQUIRE(distance2(index, id, index.cell_centre(where)) ==
                Approx(by_cell_distance2(index, points, where, n)).epsilon(1e-5));
        REQUIRE(index.nearest(p, n) == id);
        REQUIRE(full.nearest(p, n) == id); // the same answer whether cached or not
    }
    // Ties between axes go to the first, and a zero's sign never decides a face.
    const float h = std::sqrt(0.5f);
    const float t = std::sqrt(1.0f / 3.0f);
    for (const glm::vec3& n :
         {glm::vec3(h, -h, 0.0f), glm::vec3(-h, 0.0f, h), glm::vec3(0.0f, -h, -h),
          glm::vec3(-t, t, -t), glm::vec3(-0.0f, -0.0f, 1.0f), glm::vec3(-0.0f, -1.0f, 0.0f)}) {
        for (int i = 0; i < 50; ++i) {
            const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
            const rlpg::StateIndex::Location where = index.locate(p);
            REQUIRE(distance2(index, index.nearest(where, n), index.cell_centre(where)) ==
                    Approx(by_cell_distance2(index, points, where, n)).epsilon(1e-5));
        }
    }
    CHECK(full.cached_cells() == 16);
    CHECK(index.cached_cells() > 16);
    // Another index's Location: the answer of this grid's cell of the same coordinates.
    const rlpg::StateIndex other(box_walls(4000, glm::vec3(-3.0f, 2.0f, 0.5f)));
    for (int i = 0; i < 500; ++i) {
        const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
        const glm::vec3 n = random_unit(random);
        const rlpg::StateIndex::Location foreign = other.locate(p);
        REQUIRE(distance2(index, index.nearest(foreign, n), index.cell_centre(foreign)) ==
                Approx(by_cell_distance2(index, points, foreign, n)).epsilon(1e-5));
    }
    // No normal, or beyond the grid: the exact answer.
    const glm::vec3 inside(0.3f, 0.6f, 0.02f);
    CHECK(index.nearest(inside, glm::vec3(0.0f)) ==
          index.nearest_uncached(inside, glm::vec3(0.0f)));
    CHECK(index.nearest(inside, glm::vec3(-0.0f, 0.0f, -0.0f)) ==
          index.nearest_uncached(inside, glm::vec3(0.0f)));
    const glm::vec3 far(1e30f, 0.0f, 0.0f);
    CHECK_FALSE(index.locate(far).in_grid());
    CHECK(index.locate(inside).in_grid());
    CHECK(index.cell_centre(index.locate(far)) == far);
    CHECK(index.nearest(far, glm::vec3(0, 0, 1)) ==
          index.nearest_uncached(far, glm::vec3(0, 0, 1)));
}

TEST_CASE("by_cell keeps the two sides of a wall apart", "[state_index]") {
    // A two-sided wall at z = 0.5: each state twice, one per side.
    std::vector<rlpg::StatePoint> points;
    for (const auto& p : rlpg::points_in_box(glm::vec3(0, 0, 0.5f), glm::vec3(1, 1, 0.5f), 400)) {
        points.push_back({p.position, glm::vec3(0, 0, 1)});
        points.push_back({p.position, glm::vec3(0, 0, -1)});
    }
    const rlpg::StateIndex index(points, by_cell());
    rlpg_test::Random random(3);
    for (int i = 0; i < 2000; ++i) {
        const glm::vec3 p(random.uniform(), random.uniform(), 0.5f);
        const float side = i % 2 ? 1.0f : -1.0f;
        const glm::vec3 n = glm::normalize(glm::vec3(0.3f * random.uniform(), 0.0f, side));
        REQUIRE(index.point(index.nearest(p, n)).normal.z == side);
    }
}

TEST_CASE("by_cell keeps an answer per cell and axis beyond a full bucket", "[state_index]") {
    // Every cell asked for all six axes: six answers a cell, where a bucket holds five, so
    // that each cell's answers overflow its home bucket into the next.
    const auto points = box_walls(2000, glm::vec3(0));
    const rlpg::StateIndex index(points, by_cell());
    const glm::vec3 axes[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    rlpg_test::Random random(41);
    std::vector<glm::vec3> positions;
    std::set<std::array<float, 3>> cells;
    for (int i = 0; i < 300; ++i) {
        const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
        const glm::vec3 c = index.cell_centre(index.locate(p));
        positions.push_back(p);
        cells.insert({c.x, c.y, c.z});
    }
    std::vector<rlpg::StateId> first;
    for (const glm::vec3& p : positions) {
        for (const glm::vec3& n : axes) {
            const rlpg::StateIndex::Location where = index.locate(p);
            first.push_back(index.nearest(where, n));
            REQUIRE(distance2(index, first.back(), index.cell_centre(where)) ==
                    Approx(by_cell_distance2(index, points, where, n)).epsilon(1e-5));
        }
    }
    CHECK(index.cached_cells() == 6 * cells.size());
    CHECK(index.tree_queries() == index.cached_cells()); // one tree query an answer
    // Asked again, every answer comes from the cache, the same.
    std::size_t k = 0;
    for (const glm::vec3& p : positions) {
        for (const glm::vec3& n : axes) {
            REQUIRE(index.nearest(p, n) == first[k++]);
        }
    }
    CHECK(index.cached_cells() == 6 * cells.size());
    CHECK(index.tree_queries() == index.cached_cells());
}

TEST_CASE("concurrent by_cell lookups agree with one thread's", "[state_index][threads]") {
    const auto points = box_walls(5000, glm::vec3(0));
    const rlpg::StateIndex reference(points, by_cell());
    const rlpg::StateIndex index(points, by_cell());
    constexpr int queries = 4000;
    std::vector<rlpg::StateId> expected;
    rlpg_test::Random queried(100);
    for (int i = 0; i < queries; ++i) {
        const glm::vec3 p(queried.uniform(), queried.uniform(), queried.uniform());
        expected.push_back(reference.nearest(p, random_unit(queried)));
    }
    std::vector<int> mismatches(4, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
        threads.emplace_back([&, t] {
            rlpg_test::Random random(100); // same queries on every thread: they race per cell
            for (int i = 0; i < queries; ++i) {
                const glm::vec3 p(random.uniform(), random.uniform(), random.uniform());
                mismatches[t] += index.nearest(p, random_unit(random)) != expected[i];
            }
        });
    }
    for (auto& thread : threads) {
        thread.join();
    }
    for (const int m : mismatches) {
        CHECK(m == 0);
    }
    CHECK(index.cached_cells() == reference.cached_cells());
}
