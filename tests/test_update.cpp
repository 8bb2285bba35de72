#include "support.hpp"

#include <rlpg/frame.hpp>
#include <rlpg/patches.hpp>
#include <rlpg/update.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace {
constexpr float pi = 3.14159265358979f;
using Patches = rlpg::HemispherePatches<8, 16>;
} // namespace

TEST_CASE("targets are screened", "[update]") {
    const float inf = std::numeric_limits<float>::infinity();
    using rlpg::TargetStatus;
    CHECK(rlpg::screen_target(2.0f, 10.0f).status == TargetStatus::accepted);
    CHECK(rlpg::screen_target(0.0f, 10.0f).status == TargetStatus::accepted);
    CHECK(rlpg::screen_target(1e30f, 10.0f).status == TargetStatus::clamped);
    CHECK(rlpg::screen_target(1e30f, 10.0f).value == 10.0f);
    CHECK(rlpg::screen_target(NAN, 10.0f).status == TargetStatus::rejected);
    CHECK(rlpg::screen_target(inf, 10.0f).status == TargetStatus::rejected);
    CHECK(rlpg::screen_target(-inf, 10.0f).status == TargetStatus::rejected);
    CHECK(rlpg::screen_target(-1e-30f, 10.0f).status == TargetStatus::rejected);
}

TEST_CASE("the cosine integral of a constant row is pi times the constant", "[update]") {
    std::vector<float> q(Patches::count, 2.0f);
    CHECK(rlpg::cosine_integral<Patches>(q.data()) == Approx(2.0f * pi));
    // Light only from the top band (z in [7/8, 1]): 2 pi / 8 * mean z (15/16) per unit Q.
    std::fill(q.begin(), q.end(), 0.0f);
    std::fill(q.end() - 16, q.end(), 1.0f);
    CHECK(rlpg::cosine_integral<Patches>(q.data()) == Approx(2 * pi / 8 * 15.0f / 16));
    // The sphere's lower half does not reflect.
    using Sphere = rlpg::SpherePatches<8, 16>;
    std::vector<float> s(Sphere::count, 1.0f);
    CHECK(rlpg::cosine_integral<Sphere>(s.data()) == Approx(pi));
}

TEST_CASE("the BSDF integral of a Lambertian BSDF is albedo / pi times the cosine integral",
          "[update]") {
    rlpg_test::Random random(37);
    std::vector<float> q(Patches::count);
    for (float& x : q) {
        x = random.uniform();
    }
    const auto frame = rlpg::Frame<float>::from_normal(glm::normalize(glm::vec3(1, 2, 3)));
    const float albedo = 0.6f;
    int calls = 0;
    const float general = rlpg::bsdf_integral<Patches>(q.data(), frame, [&](const glm::vec3& w) {
        ++calls;
        CHECK(glm::dot(w, frame.n) > 0.0f); // patch centres lie above the surface
        return albedo / pi;
    });
    CHECK(calls == int(Patches::count));
    CHECK(general == Approx(albedo / pi * rlpg::cosine_integral<Patches>(q.data())));
    CHECK(rlpg::bsdf_integral<Patches>(q.data(), frame, rlpg::Lambertian{albedo}) ==
          Approx(general));
}

TEST_CASE("integrals of rows near the float maximum saturate instead of overflowing",
          "[update][hard]") {
    const float biggest = std::numeric_limits<float>::max();
    std::vector<float> q(Patches::count, biggest);
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
    CHECK(rlpg::cosine_integral<Patches>(q.data()) == biggest);
    CHECK(rlpg::bsdf_integral<Patches>(q.data(), frame, rlpg::Lambertian{1.0f}) == biggest);
    // A BSDF returning NaN is the caller's bug: it shows as NaN, which screen_target rejects.
    const float nan = rlpg::bsdf_integral<Patches>(
        q.data(), frame, [](const glm::vec3&) { return std::numeric_limits<float>::quiet_NaN(); });
    CHECK(rlpg::screen_target(nan, biggest).status == rlpg::TargetStatus::rejected);
}

TEST_CASE("sums in lanes take every term once, tails included", "[update]") {
    for (unsigned n = 0; n <= 40; ++n) {
        unsigned calls = 0;
        const auto term = [&](unsigned k) {
            ++calls;
            return double(k + 1);
        };
        const double whole = n * (n + 1) / 2.0; // small integers: every sum is exact
        CHECK(rlpg::detail::sum_in_lanes<double>(n, term) == whole);
        CHECK(rlpg::detail::sum_in_lanes<double, 4>(n, term) == whole);
        CHECK(rlpg::detail::sum_in_lanes<double, 1>(n, term) == whole);
        CHECK(calls == 3 * n);
    }
}

TEST_CASE("mean cosines are the cosine weights over the patch solid angle", "[update]") {
    for (unsigned k = 0; k < Patches::count; ++k) {
        CHECK(rlpg::mean_cosines<Patches>[k] >= 0.0f);
        CHECK(rlpg::mean_cosines<Patches>[k] <= 1.0f);
        CHECK(rlpg::mean_cosines<Patches>[k] * Patches::solid_angle ==
              Approx(rlpg::cosine_weights<Patches>[k]));
    }
}

TEST_CASE("row_max", "[update]") {
    const float row[4] = {0.5f, 3.0f, 1.0f, 0.0f};
    CHECK(rlpg::row_max(row, 4) == 3.0f);
    CHECK(rlpg::row_max(row, 1) == 0.5f);
}
