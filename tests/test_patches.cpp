#include "support.hpp"

#include <rlpg/patches.hpp>

#include <glm/geometric.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {
constexpr double pi = 3.14159265358979323846;

template <class Patches>
glm::vec3 uniform_direction(rlpg_test::Random& random) {
    const float z = float(Patches::z_min + Patches::z_extent * random.uniform_double());
    const float phi = float(2.0 * pi * random.uniform_double());
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    return {r * std::cos(phi), r * std::sin(phi), z};
}

/// Lat-long cells unrelated to the patch grid: 7 bands in theta, 11 sectors in phi, with
/// analytic solid angles.
struct LatLong {
    static constexpr int bands = 7;
    static constexpr int sectors = 11;
    double theta_max;
    int cell(const glm::vec3& d) const {
        const double theta = std::acos(std::clamp(double(d.z), -1.0, 1.0));
        double phi = std::atan2(double(d.y), double(d.x));
        phi += phi < 0 ? 2 * pi : 0;
        const int b = std::min(bands - 1, int(theta / theta_max * bands));
        const int s = std::min(sectors - 1, int(phi / (2 * pi) * sectors));
        return b * sectors + s;
    }
    double solid_angle(int c) const {
        const int b = c / sectors;
        const double t0 = theta_max * b / bands;
        const double t1 = theta_max * (b + 1) / bands;
        return 2 * pi / sectors * (std::cos(t0) - std::cos(t1));
    }
};
} // namespace

TEMPLATE_TEST_CASE("patches tile the domain with equal solid angles", "[patches]",
                   (rlpg::HemispherePatches<8, 16>), (rlpg::HemispherePatches<4, 8>),
                   (rlpg::SpherePatches<8, 16>), (rlpg::HemispherePatches<3, 5>)) {
    using P = TestType;
    // Directions uniform over the domain land uniformly over the patches.
    rlpg_test::Random random(3);
    const int samples = 200000;
    std::vector<double> observed(P::count, 0.0);
    for (int i = 0; i < samples; ++i) {
        observed[P::index(uniform_direction<P>(random))] += 1;
    }
    // Each patch's share of those directions, times the domain's area, measures its solid
    // angle: the first and the last patch, against the layout's constant.
    const double area = P::full_sphere ? 4 * pi : 2 * pi;
    for (const unsigned k : {0u, P::count - 1}) {
        const double p = observed[k] / samples;
        CHECK(std::abs(p * area - P::solid_angle) < 5 * area * std::sqrt(p * (1 - p) / samples));
    }
    const std::vector<double> expected(P::count, double(samples) / P::count);
    const auto result = rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 4));
    INFO("p = " << result.p_value);
    CHECK(result.passed);
}

TEMPLATE_TEST_CASE("direction() is uniform in solid angle over each patch", "[patches]",
                   (rlpg::HemispherePatches<8, 16>), (rlpg::SpherePatches<4, 8>)) {
    using P = TestType;
    const LatLong grid{P::full_sphere ? pi : pi / 2};
    rlpg_test::Random random(5);
    const int samples = 300000;
    std::vector<double> observed(LatLong::bands * LatLong::sectors, 0.0);
    for (int i = 0; i < samples; ++i) {
        const unsigned patch = unsigned(random.next() % P::count);
        const glm::vec3 d = P::direction(patch, glm::vec2(random.uniform(), random.uniform()));
        REQUIRE(std::abs(glm::length(d) - 1.0f) < 1e-5f);
        observed[grid.cell(d)] += 1;
    }
    std::vector<double> expected(observed.size());
    for (std::size_t c = 0; c < expected.size(); ++c) {
        expected[c] = samples * grid.solid_angle(int(c)) / (P::solid_angle * P::count);
    }
    const auto result = rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 2));
    INFO("p = " << result.p_value);
    CHECK(result.passed);
}

TEMPLATE_TEST_CASE("index() inverts direction() inside every patch", "[patches]", float, double) {
    using P = rlpg::HemispherePatches<8, 16>;
    using S = rlpg::SpherePatches<8, 16>;
    using V2 = glm::vec<2, TestType>;
    const TestType margin = TestType(1e-3);
    const TestType us[] = {margin, TestType(0.25), TestType(0.5), TestType(0.75), 1 - margin};
    for (unsigned patch = 0; patch < P::count; ++patch) {
        for (const TestType u : us) {
            for (const TestType v : us) {
                const auto d = P::direction(patch, V2(u, v));
                CHECK(std::abs(glm::length(d) - 1) < 8 * std::numeric_limits<TestType>::epsilon());
                CHECK(P::index(d) == patch);
                CHECK(S::index(S::direction(patch, V2(u, v))) == patch);
            }
        }
    }
    // Seams and poles in this precision too.
    using V3 = glm::vec<3, TestType>;
    CHECK(P::index(V3(0, 0, 1)) == 7 * 16);
    CHECK(P::index(V3(-1, TestType(-0.0), 0)) == 8);
    CHECK(S::index(V3(0, 0, -1)) == 0);
    CHECK(P::contains(V3(1, 0, TestType(-1e-7))));
}

TEMPLATE_TEST_CASE("invert() is direction()'s inverse: the patch and u back, and the direction",
                   "[patches]", float, double) {
    using V2 = glm::vec<2, TestType>;
    using V3 = glm::vec<3, TestType>;
    // Float's angle errors reach a few ulps of 2 pi once divided by the sector's width.
    const TestType tolerance = sizeof(TestType) > 4 ? TestType(1e-9) : TestType(2e-4);
    const auto check = [&](auto grid) {
        using G = decltype(grid);
        std::mt19937 rng(7);
        std::uniform_real_distribution<TestType> unit(TestType(0.001), TestType(0.999));
        for (unsigned patch = 0; patch < G::count; ++patch) {
            for (int i = 0; i < 16; ++i) {
                const V2 u(unit(rng), unit(rng));
                const V3 d = G::direction(patch, u);
                const auto [back, u_back] = G::invert(d);
                INFO("patch " << patch << ", u (" << u.x << ", " << u.y << ")");
                CHECK(back == patch);
                CHECK(std::abs(u_back.x - u.x) < tolerance);
                CHECK(std::abs(u_back.y - u.y) < tolerance);
                CHECK(glm::length(G::direction(back, u_back) - d) < 4 * tolerance);
            }
        }
        // The poles and a seam: in range, and back to the same direction.
        for (const V3 d : {V3(0, 0, 1), V3(1, TestType(-0.0), 0), V3(-1, TestType(-0.0), 0)}) {
            const auto [patch, u] = G::invert(d);
            CHECK(patch == G::index(d));
            CHECK((u.x >= 0 && u.x <= 1 && u.y >= 0 && u.y <= 1));
            CHECK(glm::length(G::direction(patch, u) - d) < 4 * tolerance);
        }
    };
    check(rlpg::HemispherePatches<8, 16>{});
    check(rlpg::HemispherePatches<4, 8>{});
    check(rlpg::SpherePatches<5, 7>{}); // an odd sector count: atan2's sectors
}

TEMPLATE_TEST_CASE("direction() has the azimuth of its (z, phi) to four epsilons", "[patches]",
                   (rlpg::HemispherePatches<2, 8>), (rlpg::HemispherePatches<8, 16>),
                   (rlpg::SpherePatches<4, 32>), (rlpg::HemispherePatches<2, 6>)) {
    // Eight sectors or more turn a tabled centre by a series; fewer call std::cos. The reference
    // is in long double; std::cos of phi rounded to Float is about 4 epsilons off too.
    using P = TestType;
    const auto check = [](auto u) {
        using F = decltype(u);
        const F tolerance = 4 * std::numeric_limits<F>::epsilon();
        for (unsigned patch = 0; patch < P::count; ++patch) {
            for (const F v : {F(0), F(0.1), F(0.5), F(0.9), std::nextafter(F(1), F(0))}) {
                const glm::vec<3, F> d = P::direction(patch, glm::vec<2, F>(u, v));
                const long double phi =
                    (patch % P::phi_count + (long double)v) * 2 * pi / P::phi_count;
                const long double r = std::sqrt(1 - (long double)d.z * d.z);
                INFO("patch " << patch << ", v " << v);
                CHECK(std::abs(d.x - r * std::cos(phi)) <= tolerance);
                CHECK(std::abs(d.y - r * std::sin(phi)) <= tolerance);
            }
        }
    };
    check(0.3f);
    check(0.3);
}

TEST_CASE("samples on a patch's edge land in it or in a neighbour", "[patches]") {
    using P = rlpg::HemispherePatches<8, 16>;
    const float edge = std::nextafter(1.0f, 0.0f);
    for (unsigned patch = 0; patch < P::count; ++patch) {
        for (const float u : {0.0f, edge}) {
            for (const float v : {0.0f, edge}) {
                const glm::vec3 d = P::direction(patch, glm::vec2(u, v));
                const unsigned found = P::index(d);
                if (d.z == 1.0f) { // the pole, where every sector of the top band meets
                    CHECK(found / P::phi_count == P::cos_count - 1);
                    continue;
                }
                const int band_step = int(found / P::phi_count) - int(patch / P::phi_count);
                const int sector_step =
                    (int(found % P::phi_count) - int(patch % P::phi_count) + int(P::phi_count)) %
                    int(P::phi_count);
                CHECK(std::abs(band_step) <= 1);
                CHECK(
                    (sector_step == 0 || sector_step == 1 || sector_step == int(P::phi_count) - 1));
            }
        }
    }
}

TEST_CASE("seams and poles map to defined patches", "[patches]") {
    using H = rlpg::HemispherePatches<8, 16>;
    using S = rlpg::SpherePatches<8, 16>;
    CHECK(H::index(glm::vec3(0, 0, 1)) == 7 * 16);          // pole: top band, sector 0
    CHECK(H::index(glm::vec3(1, 0, 0)) == 0);               // horizon, phi = 0
    CHECK(H::index(glm::vec3(1, -0.0f, 0)) == 0);           // phi = -0 is phi = 0
    CHECK(H::index(glm::vec3(-1, 0, 0)) == 8);              // phi = pi starts sector 8
    CHECK(H::index(glm::vec3(-1, -0.0f, 0)) == 8);          // phi = -pi wraps to pi
    CHECK(H::index(glm::vec3(1, -1e-7f, 0)) == 15);         // just below 2 pi: last sector
    CHECK(H::index(glm::vec3(0, 0, 1.0000001f)) == 7 * 16); // slightly long: clamped
    CHECK(S::index(glm::vec3(0, 0, -1)) == 0);              // south pole
    CHECK(S::index(glm::vec3(1, 0, 0)) == 4 * 16);          // equator starts band 4
    CHECK(H::contains(glm::vec3(1, 0, -1e-7f)));            // rounding below the horizon is on it
    CHECK(H::index(glm::vec3(1, 0, -1e-7f)) == 0);
    CHECK_FALSE(H::contains(glm::vec3(1, 0, -1e-5f)));
    CHECK(S::contains(glm::vec3(0, 0, -1)));
    CHECK_THROWS_AS(H::index(glm::vec3(0, 0, -0.5f)), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(H::index(glm::vec3(NAN, 0, 1)), rlpg_test::AssertionFailure);
    CHECK_THROWS_AS(H::direction(H::count, glm::vec2(0.5f)), rlpg_test::AssertionFailure);
}

TEST_CASE("mean_positive_cos is the patch average of max(0, cos)", "[patches]") {
    using H = rlpg::HemispherePatches<8, 16>;
    using S = rlpg::SpherePatches<3, 4>; // the middle band straddles the horizon
    CHECK(H::mean_positive_cos(0) == Approx(1.0 / 16));
    CHECK(H::mean_positive_cos(127) == Approx(15.0 / 16));
    CHECK(S::mean_positive_cos(0) == 0.0);
    // Band 1 covers z in [-1/3, 1/3]: the mean of max(0, z) is (1/18) / (2/3) = 1/12.
    CHECK(S::mean_positive_cos(4) == Approx(1.0 / 12));
    double integral = 0.0;
    for (unsigned k = 0; k < H::count; ++k) {
        integral += H::solid_angle * H::mean_positive_cos(k);
    }
    CHECK(integral == Approx(pi)); // the integral of cos over the hemisphere
}

TEMPLATE_TEST_CASE("sectors without atan2 agree with atan2 away from the borders", "[patches]",
                   float, double) {
    // Random directions, and the compile-time border table against the library's sin and cos.
    rlpg_test::Random random(5);
    const auto by_atan2 = [](TestType x, TestType y, unsigned count) {
        double v = std::atan2(double(y), double(x)) / (2 * 3.14159265358979323846);
        v += v < 0 ? 1.0 : 0.0;
        return std::min(unsigned(v * count), count - 1);
    };
    for (int i = 0; i < 100000; ++i) {
        const double phi = 2 * 3.14159265358979323846 * random.uniform_double();
        const auto x = TestType(std::cos(phi));
        const auto y = TestType(std::sin(phi));
        const double to_border16 = std::abs(std::remainder(phi, 2 * 3.14159265358979323846 / 16));
        if (to_border16 > 1e-5) {
            REQUIRE(rlpg::HemispherePatches<8, 16>::sector(x, y) == by_atan2(x, y, 16));
            REQUIRE(rlpg::HemispherePatches<4, 32>::sector(x, y) == by_atan2(x, y, 32));
            REQUIRE(rlpg::HemispherePatches<4, 6>::sector(x, y) == by_atan2(x, y, 6));
        }
        REQUIRE(rlpg::HemispherePatches<4, 7>::sector(x, y) == by_atan2(x, y, 7)); // atan2 itself
        REQUIRE(rlpg::HemispherePatches<4, 2>::sector(x, y) == (y < 0 ? 1u : 0u));
    }
    const auto s = rlpg::detail::constexpr_sin_cos(0.7);
    CHECK(s[0] == Approx(std::sin(0.7)).epsilon(1e-15));
    CHECK(s[1] == Approx(std::cos(0.7)).epsilon(1e-15));
}
