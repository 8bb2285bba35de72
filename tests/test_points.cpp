#include "support.hpp"

#include <rlpg/points.hpp>

#include <glm/vector_relational.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

TEST_CASE("radical inverse mirrors the digits", "[points]") {
    CHECK(rlpg::radical_inverse(2, 0) == 0.0);
    CHECK(rlpg::radical_inverse(2, 1) == 0.5);
    CHECK(rlpg::radical_inverse(2, 6) == 0.375);           // 110 -> 0.011
    CHECK(rlpg::radical_inverse(3, 5) == Approx(7.0 / 9)); // 12 -> 0.21
    CHECK(rlpg::radical_inverse(2, ~0ull) < 1.0);
    CHECK(rlpg::halton(1, 1) == Approx(1.0 / 3));
    CHECK(rlpg::hammersley(0, 3, 8) == 3.5 / 8);
    CHECK(rlpg::hammersley(1, 3, 8) == 0.75);
    CHECK_THROWS_AS(rlpg::radical_inverse(1, 3), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(rlpg::hammersley(0, 8, 8), rlpg_test::AssertionFailure);
}

TEST_CASE("box points fill the box evenly", "[points]") {
    for (const auto sequence : {rlpg::Sequence::halton, rlpg::Sequence::hammersley}) {
        const glm::vec3 lo(-1, 2, 3);
        const glm::vec3 hi(1, 3, 7);
        const auto points = rlpg::points_in_box(lo, hi, 4096, sequence);
        REQUIRE(points.size() == 4096);
        int octant[8] = {};
        for (const auto& p : points) {
            REQUIRE(glm::all(glm::greaterThanEqual(p.position, lo)));
            REQUIRE(glm::all(glm::lessThanEqual(p.position, hi)));
            CHECK(p.normal == glm::vec3(0.0f));
            const glm::vec3 t = (p.position - lo) / (hi - lo);
            octant[int(t.x >= 0.5f) + 2 * int(t.y >= 0.5f) + 4 * int(t.z >= 0.5f)]++;
        }
        // Low discrepancy: each octant within a few points of 512, far tighter than random.
        for (const int count : octant) {
            CHECK(std::abs(count - 512) <= 8);
        }
    }
}

TEST_CASE("mesh points lie on the triangles in proportion to area", "[points]") {
    // A unit floor square (two triangles, area 1) and a wall of area 3 facing -x.
    const std::vector<glm::vec3> vertices{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                          {2, 0, 0}, {2, 0, 3}, {2, 1, 3}, {2, 1, 0}};
    const std::vector<std::uint32_t> indices{
        0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7, 0, 0, 1}; // the last triangle is degenerate
    const auto points = rlpg::points_on_mesh(vertices, indices, 4000);
    int floor = 0;
    for (const auto& p : points) {
        if (p.position.z == 0.0f && p.position.x <= 1.0f) {
            ++floor;
            CHECK(p.normal == glm::vec3(0, 0, 1));
            CHECK(p.position.y >= 0.0f);
            CHECK(p.position.y <= 1.0f);
        } else {
            CHECK(p.position.x == Approx(2.0f));
            CHECK(p.normal.x == Approx(-1.0f));
        }
    }
    CHECK(std::abs(floor - 1000) <= 2);
}

TEST_CASE("bad meshes are refused with a clear error", "[points]") {
    const std::vector<glm::vec3> vertices{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    CHECK_THROWS_WITH(rlpg::points_on_mesh(vertices, {0, 1}, 10),
                      rlpg_test::contains("multiple of 3"));
    CHECK_THROWS_WITH(rlpg::points_on_mesh(vertices, {0, 1, 3}, 10),
                      rlpg_test::contains("out of range"));
    CHECK_THROWS_WITH(rlpg::points_on_mesh(vertices, {0, 0, 0}, 10),
                      rlpg_test::contains("no area"));
    CHECK_THROWS_WITH(rlpg::points_on_mesh({{0, 0, 0}, {1, 0, 0}, {0, NAN, 0}}, {0, 1, 2}, 10),
                      rlpg_test::contains("non-finite"));
    CHECK(rlpg::points_on_mesh(vertices, {0, 1, 2}, 0).empty());
}

TEST_CASE("normals_compatible is the lookup's rule: within the cosine, or no normal", "[points]") {
    const glm::vec3 up(0, 0, 1);
    CHECK(rlpg::normals_compatible(up, glm::normalize(glm::vec3(1, 0, 1)), 0.5f)); // 45 degrees
    CHECK_FALSE(rlpg::normals_compatible(up, glm::vec3(1, 0, 0), 0.5f));
    CHECK_FALSE(rlpg::normals_compatible(up, -up, 0.5f));
    CHECK(rlpg::normals_compatible(up, -up, -1.0f));
    CHECK(rlpg::normals_compatible(glm::vec3(0.0f), -up, 0.5f));
    CHECK(rlpg::normals_compatible(up, glm::vec3(0.0f), 0.5f));
}

TEST_CASE("cover_triangles gives a state to each face that placement by area missed", "[points]") {
    // A unit floor facing +z, a 1 cm square 4 m off facing +x, and the floor's underside, one
    // triangle facing -z.
    const std::vector<glm::vec3> v{{0, 0, 0}, {1, 0, 0},     {1, 1, 0},         {0, 1, 0},
                                   {5, 0, 0}, {5, 0.01f, 0}, {5, 0.01f, 0.01f}, {5, 0, 0.01f}};
    const std::vector<std::uint32_t> floor_and_square{0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
    const auto placed = rlpg::points_on_mesh(v, floor_and_square, 100);
    for (const rlpg::StatePoint& p : placed) {
        REQUIRE(p.position.x <= 1.0f); // the square, 1e-4 of the area, got none
    }
    const float spacing = 0.1f; // sqrt(area / count), the default
    const auto covered = rlpg::cover_triangles(placed, v, floor_and_square);
    REQUIRE(covered.size() == placed.size() + 1); // one for the square's two triangles
    CHECK(covered.back().position.x == Approx(5.0f));
    CHECK(covered.back().position.y == Approx(0.01f * 2 / 3).margin(1e-6));
    CHECK(covered.back().normal.x == Approx(1.0f));
    CHECK(std::equal(placed.begin(), placed.end(), covered.begin(),
                     [](const rlpg::StatePoint& a, const rlpg::StatePoint& b) {
                         return a.position == b.position && a.normal == b.normal;
                     }));

    // The floor's states face up: the underside needs its own, the normal rule decides.
    std::vector<std::uint32_t> with_underside = floor_and_square;
    with_underside.insert(with_underside.end(), {0, 2, 1});
    const auto both = rlpg::cover_triangles(placed, v, with_underside, spacing);
    REQUIRE(both.size() == placed.size() + 2);
    CHECK(std::count_if(both.begin() + std::ptrdiff_t(placed.size()), both.end(),
                        [](const rlpg::StatePoint& p) { return p.normal.z < -0.99f; }) == 1);
    CHECK(rlpg::cover_triangles(placed, v, with_underside, spacing, -1.0f).size() ==
          placed.size() + 1);

    // Nothing to add to a set that covers everything, and no face from an empty mesh.
    CHECK(rlpg::cover_triangles(covered, v, floor_and_square, spacing).size() == covered.size());
    CHECK(rlpg::cover_triangles({}, v, {}, spacing).empty());
    CHECK(rlpg::cover_triangles(placed, v, {0, 0, 0}).size() == placed.size()); // no area
    CHECK(rlpg::cover_triangles(placed, v, floor_and_square, spacing).size() == covered.size());
    CHECK_THROWS_WITH(rlpg::cover_triangles(placed, v, floor_and_square, -1.0f),
                      rlpg_test::contains("radius"));
    CHECK_THROWS_WITH(rlpg::cover_triangles({}, v, floor_and_square),
                      rlpg_test::contains("radius"));
    CHECK_THROWS_WITH(rlpg::cover_triangles(placed, v, floor_and_square, spacing, NAN),
                      rlpg_test::contains("min_normal_cos"));
    CHECK_THROWS_WITH(rlpg::cover_triangles(placed, v, {0, 1, 9}, spacing),
                      rlpg_test::contains("out of range"));
    CHECK_THROWS_WITH(rlpg::cover_triangles({{{0, NAN, 0}, {0, 0, 1}}}, v, floor_and_square),
                      rlpg_test::contains("not finite"));
    // Large finite coordinates are finite, though their float sum is not.
    CHECK_NOTHROW(rlpg::cover_triangles({{{3e38f, 3e38f, 0}, {0, 0, 1}}}, v, floor_and_square));
}

TEST_CASE("both_sides doubles every point with the opposite normal", "[points]") {
    const auto points = rlpg::both_sides({{{1, 2, 3}, {0, 0, 1}}, {{4, 5, 6}, {0.0f, 0.0f, 0.0f}}});
    REQUIRE(points.size() == 4);
    CHECK(points[2].position == glm::vec3(1, 2, 3));
    CHECK(points[2].normal == glm::vec3(0, 0, -1));
    CHECK(points[3].normal == glm::vec3(0.0f)); // -0 == 0: a volume point stays normal-free
    CHECK(rlpg::both_sides({}).empty());
}

TEST_CASE("in_morton_order sorts points along the Morton curve of their bounds", "[points]") {
    // The code by its definition: bit b of axis a at bit 3 b + 2 - a.
    const auto naive_code = [](const glm::uvec3& cell) {
        std::uint64_t code = 0;
        for (int bit = 0; bit < 21; ++bit) {
            for (int axis = 0; axis < 3; ++axis) {
                code |= std::uint64_t((cell[axis] >> bit) & 1u) << (3 * bit + 2 - axis);
            }
        }
        return code;
    };
    rlpg_test::Random random(41);
    for (int i = 0; i < 1000; ++i) {
        const std::uint64_t v = random.next() & 0x1fffff;
        REQUIRE(rlpg::detail::spread_bits(v) == naive_code(glm::uvec3(v, 0, 0)) >> 2);
    }
    // Halton points in a box, facing up, then each facing down too, and one not finite.
    auto points =
        rlpg::points_in_box(glm::vec3(-1.0f, 0.0f, 2.0f), glm::vec3(3.0f, 1.0f, 2.5f), 2000);
    for (auto& p : points) {
        p.normal = glm::vec3(0, 0, 1);
    }
    points = rlpg::both_sides(points);
    points.push_back({glm::vec3(std::nanf(""), 0.0f, 0.0f), glm::vec3(0.0f)});
    const auto ordered = rlpg::in_morton_order(points);
    REQUIRE(ordered.size() == points.size());
    glm::dvec3 lo(1e30), hi(-1e30);
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
        lo = glm::min(lo, glm::dvec3(points[i].position));
        hi = glm::max(hi, glm::dvec3(points[i].position));
    }
    const auto code = [&](const glm::vec3& p) {
        return naive_code(glm::uvec3((glm::dvec3(p) - lo) / (hi - lo) * double((1u << 21) - 1)));
    };
    double travelled = 0.0;
    double travelled_before = 0.0;
    for (std::size_t i = 0; i + 2 < ordered.size(); ++i) {
        REQUIRE(code(ordered[i].position) <= code(ordered[i + 1].position));
        travelled += glm::distance(ordered[i].position, ordered[i + 1].position);
        travelled_before += glm::distance(points[i].position, points[i + 1].position);
    }
    CHECK(travelled < travelled_before / 10);     // neighbours in space, neighbours in order
    CHECK(std::isnan(ordered.back().position.x)); // non-finite last
    // Every point once, the two sides of one side by side, in the order they came.
    std::vector<bool> seen(points.size() / 2, false);
    for (std::size_t i = 0; i + 1 < points.size(); i += 2) {
        REQUIRE(ordered[i].position == ordered[i + 1].position);
        REQUIRE(ordered[i].normal == glm::vec3(0, 0, 1));
        REQUIRE(ordered[i + 1].normal == glm::vec3(0, 0, -1));
        const auto found = std::find_if(points.begin(), points.end(), [&](const auto& p) {
            return p.position == ordered[i].position;
        });
        const auto k = std::size_t(found - points.begin());
        REQUIRE(k < seen.size());
        REQUIRE_FALSE(seen[k]);
        seen[k] = true;
    }
    CHECK(rlpg::in_morton_order({}).empty());
    const std::vector<rlpg::StatePoint> one{{glm::vec3(1.0f), glm::vec3(0, 0, 1)}};
    CHECK(rlpg::in_morton_order(one)[0].position == glm::vec3(1.0f));
}

TEST_CASE("surface points come from the map, fed a low-discrepancy set", "[points]") {
    // The unit sphere by z = 1 - 2 u, phi = 2 pi v, which preserves area: each octant gets an
    // eighth of the points, to within a few.
    const auto sphere = [](const glm::vec2& u) {
        const float z = 1 - 2 * u.x;
        const float r = std::sqrt(std::max(0.0f, 1 - z * z));
        const float phi = 2 * 3.14159265f * u.y;
        const glm::vec3 n(r * std::cos(phi), r * std::sin(phi), z);
        return rlpg::StatePoint{n, n};
    };
    const std::size_t count = 800;
    const std::vector<rlpg::StatePoint> points = rlpg::points_on_surface(count, sphere);
    REQUIRE(points.size() == count);
    int octants[8] = {};
    for (const rlpg::StatePoint& p : points) {
        REQUIRE(glm::length(p.position) == Approx(1.0f).epsilon(1e-5));
        ++octants[(p.position.x > 0) + 2 * (p.position.y > 0) + 4 * (p.position.z > 0)];
    }
    for (const int n : octants) {
        CHECK(std::abs(n - int(count / 8)) <= 4);
    }
    // The Hammersley set's first coordinate is stratified: (i + 0.5) / count.
    std::vector<float> first;
    const auto stratified = rlpg::points_on_surface(4, [&](const glm::vec2& u) {
        first.push_back(u.x);
        return rlpg::StatePoint{};
    });
    CHECK(stratified.size() == 4);
    CHECK(first == std::vector<float>{0.125f, 0.375f, 0.625f, 0.875f});
    CHECK(rlpg::points_on_surface(0, sphere).empty());
}

TEST_CASE("path points take what the paths emit, up to the count or the attempts", "[points]") {
    std::size_t traced = 0;
    const auto three_hits = [&](std::size_t attempt, auto&& emit) {
        ++traced;
        for (int hit = 0; hit < 3; ++hit) {
            if (!emit(rlpg::StatePoint{glm::vec3(float(attempt), float(hit), 0.0f), {0, 0, 1}})) {
                return;
            }
        }
    };
    const std::vector<rlpg::StatePoint> ten = rlpg::points_from_paths(10, 100, three_hits);
    CHECK(ten.size() == 10);
    CHECK(traced == 4); // 3 + 3 + 3 + 1
    CHECK(ten.back().position == glm::vec3(3, 0, 0));
    traced = 0;
    CHECK(rlpg::points_from_paths(10, 2, three_hits).size() == 6);              // out of attempts
    CHECK(rlpg::points_from_paths(5, 100, [](std::size_t, auto&&) {}).empty()); // no hits
}
