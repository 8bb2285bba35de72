// The reference path tracer: analytic answers, unbiased guiding, every scene in every strategy.
#include "catch.hpp"
#include "statistics.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bvh.hpp"
#include "film.hpp"
#include "image.hpp"
#include "lights.hpp"
#include "materials.hpp"
#include "render.hpp"
#include "render_support.hpp"
#include "scene.hpp"

namespace {

constexpr double pi_d = 3.14159265358979323846;
using rlpg_test::tiny_render;

/// The mean over pixels of one image's luminance minus another's, with its standard error
/// from the pixels' spread: the pixels are independent samples of the difference, and
/// what both renders share (the camera's rays, the light they see directly) cancels.
struct Difference {
    double mean;
    double standard_error;
};
Difference pixel_difference(const pt::Image& a, const pt::Image& b) {
    REQUIRE(a.pixels.size() == b.pixels.size());
    double sum = 0.0;
    double sum2 = 0.0;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) {
        const double d = double(pt::luminance(a.pixels[i])) - double(pt::luminance(b.pixels[i]));
        sum += d;
        sum2 += d * d;
    }
    const double n = double(a.pixels.size());
    const double mean = sum / n;
    return {mean, std::sqrt(std::max(0.0, sum2 / n - mean * mean) / (n - 1.0))};
}

/// Each strategy renders finite, its mean agrees with light sampling's within 3 standard
/// errors of the pixels' difference, an error small enough that a 5% bias would show, and its
/// guide stays valid and saw no bad target.
void check_agrees_with_nee(const pt::Scene& scene, const std::vector<std::string>& strategies,
                           int spp, int size) {
    const pt::RenderResult nee = tiny_render(scene, "nee", spp, size, size);
    for (const std::string& strategy : strategies) {
        const pt::RenderResult r = tiny_render(scene, strategy, spp, size, size);
        const Difference d = pixel_difference(r.image, nee.image);
        INFO(strategy << ": " << r.mean_luminance << ", nee " << nee.mean_luminance
                      << ", difference " << d.mean << " +- " << d.standard_error);
        for (const pt::Colour& c : r.image.pixels) {
            REQUIRE(std::isfinite(c.r + c.g + c.b));
        }
        CHECK(3.0 * d.standard_error < 0.05 * nee.mean_luminance);
        CHECK(std::abs(d.mean) < 3.0 * d.standard_error);
        CHECK(r.guide_valid);
        CHECK(r.guide_statistics.rejected_targets == 0);
        CHECK(r.guide_statistics.outside_domain == 0);
    }
}

/// A rough metal of albedo 0.9 (eta 0.2, k 3).
pt::Material metal(float alpha, pt::Microfacet distribution = pt::Microfacet::ggx) {
    pt::Material m;
    m.kind = pt::BsdfKind::conductor;
    m.albedo = pt::Colour(0.9f);
    m.alpha = alpha;
    m.distribution = distribution;
    m.eta = pt::Colour(0.2f);
    m.k = pt::Colour(3.0f);
    return m;
}

/// Smooth glass, a delta lobe.
pt::Material glass() {
    pt::Material m;
    m.kind = pt::BsdfKind::dielectric;
    m.albedo = pt::Colour(1.0f);
    return m;
}

/// A smooth conductor, a delta lobe, of one of the named metals.
pt::Material mirror(const char* name) {
    pt::Material m;
    m.kind = pt::BsdfKind::smooth_conductor;
    m.albedo = pt::Colour(1.0f);
    m.eta = pt::named_conductor(name)->eta;
    m.k = pt::named_conductor(name)->k;
    return m;
}

} // namespace

TEST_CASE("the furnace: every strategy and rule sees Le / (1 - albedo) within 3 standard errors",
          "[pathtracer]") {
    const double expected = pt::furnace_emission / (1.0 - pt::furnace_albedo);
    for (const auto rule : {rlpg::UpdateRule::expected_sarsa, rlpg::UpdateRule::max}) {
        for (const std::string& strategy : pt::strategy_names()) {
            const pt::RenderResult r =
                tiny_render(pt::builtin_scene("furnace"), strategy, 24, 32, 32, rule);
            INFO(strategy << (rule == rlpg::UpdateRule::max ? " (max rule)" : "") << ": "
                          << r.mean_luminance << " +- " << r.mean_standard_error);
            CHECK(r.mean_standard_error > 0.0);
            CHECK(r.mean_standard_error < 0.01);
            CHECK(std::abs(r.mean_luminance - expected) < 3.0 * r.mean_standard_error);
        }
    }
}

TEST_CASE("guiding adds no bias: nee-guided and nee agree on the door and window scenes",
          "[pathtracer]") {
    // The window's renders cost more a sample: a smaller film keeps the test's time.
    for (const auto& [name, size] : {std::pair{"door", 64}, std::pair{"window", 40}}) {
        const pt::RenderResult nee =
            tiny_render(pt::builtin_scene(name), "nee", 96, size, size * 3 / 4);
        const pt::RenderResult guided =
            tiny_render(pt::builtin_scene(name), "nee-guided", 96, size, size * 3 / 4);
        const double combined = std::hypot(nee.mean_standard_error, guided.mean_standard_error);
        INFO(name << ": nee " << nee.mean_luminance << " +- " << nee.mean_standard_error
                  << ", nee-guided " << guided.mean_luminance << " +- "
                  << guided.mean_standard_error);
        CHECK(3.0 * combined < 0.05 * nee.mean_luminance); // a 5% bias would show
        CHECK(std::abs(nee.mean_luminance - guided.mean_luminance) < 3.0 * combined);
        CHECK(guided.guide_statistics.updates > 0);
        CHECK(guided.guide_statistics.rejected_targets == 0);
        CHECK(guided.guide_valid);
    }
}

TEST_CASE("max_depth counts as Mitsuba's: the furnace sees Le (1 + r + ... + r^(d-1))",
          "[pathtracer]") {
    for (const int depth : {1, 2, 3, 5}) {
        for (const std::string strategy : {"bsdf", "nee", "nee-guided"}) {
            pt::RenderSettings settings = rlpg_test::tiny_settings(strategy, 8);
            settings.max_depth = depth;
            const pt::RenderResult r = tiny_render(pt::builtin_scene("furnace"), settings, 16, 16);
            const double expected = pt::furnace_emission *
                                    (1.0 - std::pow(pt::furnace_albedo, depth)) /
                                    (1.0 - pt::furnace_albedo);
            INFO(strategy << ", max_depth " << depth << ": " << r.mean_luminance << " +- "
                          << r.mean_standard_error << ", expected " << expected);
            CHECK(std::abs(r.mean_luminance - expected) <=
                  std::max(3.0 * r.mean_standard_error, 1e-5 * expected));
        }
    }
}

TEST_CASE("every built-in scene renders finite and lit in every strategy", "[pathtracer]") {
    for (const std::string& name : pt::builtin_scene_names()) {
        for (const std::string& strategy : pt::strategy_names()) {
            // Enough paths that even BSDF sampling finds the door scene's light.
            const pt::RenderResult r = tiny_render(pt::builtin_scene(name), strategy, 16, 32, 24);
            INFO(name << " / " << strategy);
            REQUIRE(r.image.width == 32);
            REQUIRE(r.image.height == 24);
            for (const pt::Colour& c : r.image.pixels) {
                REQUIRE(std::isfinite(c.r + c.g + c.b));
                REQUIRE(c.r >= 0.0f);
            }
            CHECK(pt::luminance(r.image.mean()) > 0.0f);
            CHECK(r.rays > 0);
        }
    }
}

TEST_CASE("the BVH finds the same closest hits as testing every triangle", "[pathtracer]") {
    const pt::Scene scene = pt::builtin_scene("door");
    const pt::Bvh bvh(scene);
    pt::Rng rng(5);
    int hits = 0;
    for (int i = 0; i < 2000; ++i) {
        const pt::Ray ray{{8 * rng.uniform(), 2.5f * rng.uniform(), 4 * rng.uniform()},
                          glm::normalize(glm::vec3(rng.uniform() - 0.5f, rng.uniform() - 0.5f,
                                                   rng.uniform() - 0.5f))};
        float best = std::numeric_limits<float>::infinity();
        for (std::uint32_t t = 0; t < scene.triangle_count(); ++t) {
            const glm::vec3 v0 = scene.vertex(t, 0);
            const glm::vec3 e1 = scene.vertex(t, 1) - v0;
            const glm::vec3 e2 = scene.vertex(t, 2) - v0;
            const glm::vec3 p = glm::cross(ray.direction, e2);
            const float det = glm::dot(e1, p);
            const glm::vec3 s = ray.origin - v0;
            const float u = glm::dot(s, p) / det;
            const glm::vec3 q = glm::cross(s, e1);
            const float v = glm::dot(ray.direction, q) / det;
            const float d = glm::dot(e2, q) / det;
            if (det != 0.0f && u >= 0 && v >= 0 && u + v <= 1 && d > 0 && d < best) {
                best = d;
            }
        }
        pt::Hit hit{};
        const bool found = bvh.intersect(ray, std::numeric_limits<float>::infinity(), hit);
        REQUIRE(found == std::isfinite(best));
        if (found) {
            ++hits;
            CHECK(hit.t == Approx(best).epsilon(1e-5));
            CHECK(bvh.occluded(ray, best * 1.001f));
            CHECK_FALSE(bvh.occluded(ray, best * 0.999f));
        }
    }
    CHECK(hits > 1000);
}

TEST_CASE("HDR images survive a round trip - sizes are checked", "[pathtracer]") {
    pt::Image image(5, 3);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        image.pixels[i] = pt::Colour(float(i), 0.5f, 1e-3f * float(i));
    }
    const auto dir = std::filesystem::temp_directory_path();
    for (const std::string ext : {".pfm", ".exr"}) {
        const std::string path = (dir / ("rlpg-roundtrip" + ext)).string();
        pt::save_hdr(image, path);
        const pt::Image back = pt::load_hdr(path);
        REQUIRE(back.width == 5);
        REQUIRE(back.height == 3);
        CHECK(pt::compare(back, image).relmse < 1e-6); // half floats: ~1e-3 relative
        std::filesystem::remove(path);
    }
    CHECK_THROWS_AS(pt::compare(image, pt::Image(3, 5)), std::invalid_argument);
    CHECK_THROWS_WITH(pt::load_hdr((dir / "rlpg-missing.exr").string()),
                      rlpg_test::contains("rlpg-missing.exr"));
    CHECK_THROWS_AS(pt::save_hdr(image, (dir / "x.bmp").string()), std::runtime_error);

    // A reference must be radiance: one NaN, infinity or negative channel is refused by name.
    const std::string reference = (dir / "rlpg-reference.pfm").string();
    pt::save_hdr(image, reference);
    CHECK(pt::load_reference(reference).pixels == pt::load_hdr(reference).pixels);
    for (const float bad : {std::nanf(""), -1e-3f, std::numeric_limits<float>::infinity()}) {
        pt::Image broken = image;
        broken.pixels[7].g = bad;
        pt::save_hdr(broken, reference);
        INFO(bad);
        CHECK_THROWS_WITH(pt::load_reference(reference),
                          rlpg_test::contains("rlpg-reference.pfm: 1 of 15 pixels are negative or "
                                              "not finite"));
    }
    // Large finite radiance is radiance, though its float sum is not finite.
    pt::Image bright = image;
    bright.pixels[7] = pt::Colour(3e38f);
    pt::save_hdr(bright, reference);
    CHECK(pt::load_reference(reference).pixels[7] == pt::Colour(3e38f));
    // A PFM whose header claims more than the file holds is named, not allocated.
    std::ofstream(reference, std::ios::binary) << "PF\n100000 100000\n-1\n0123";
    CHECK_THROWS_WITH(pt::load_hdr(reference),
                      rlpg_test::contains("rlpg-reference.pfm: truncated PFM file: its header "
                                          "says 100000x100000 pixels, 120000000000 bytes, but 4"));
    std::filesystem::remove(reference);
}

TEST_CASE("bad names and settings are refused", "[pathtracer]") {
    CHECK_THROWS_WITH(pt::parse_strategy("magic"), rlpg_test::contains("unknown strategy"));
    CHECK_THROWS_WITH(pt::builtin_scene("moon"), rlpg_test::contains("unknown scene"));
    pt::RenderSettings settings;
    settings.spp = 0;
    CHECK_THROWS_AS(pt::render(pt::builtin_scene("furnace"), settings), std::invalid_argument);
    CHECK_THROWS_AS(pt::render(pt::Scene{}, pt::RenderSettings{}), std::invalid_argument);
}

namespace {
/// A closed unit room whose wall x = 1 has a 0.1 x 0.1 opening (1% of it), with the only light
/// outside, facing the opening; the camera looks at the wall with the opening from inside.
pt::Scene room_with_opening() {
    pt::Scene s;
    s.name = "opening";
    const auto white = s.add_material({pt::Colour(0.7f), {}});
    const auto light = s.add_material({pt::Colour(0.0f), pt::Colour(500.0f)});
    s.add_quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, white); // floor
    s.add_quad({0, 1, 0}, {1, 0, 0}, {0, 0, 1}, white); // ceiling
    s.add_quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, white); // z = 0
    s.add_quad({0, 0, 1}, {0, 1, 0}, {1, 0, 0}, white); // z = 1
    s.add_quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, white); // x = 0
    // x = 1 in four pieces around the opening y, z in [0.45, 0.55].
    s.add_quad({1, 0, 0}, {0, 0, 1}, {0, 0.45f, 0}, white);
    s.add_quad({1, 0.55f, 0}, {0, 0, 1}, {0, 0.45f, 0}, white);
    s.add_quad({1, 0.45f, 0}, {0, 0, 0.45f}, {0, 0.1f, 0}, white);
    s.add_quad({1, 0.45f, 0.55f}, {0, 0, 0.45f}, {0, 0.1f, 0}, white);
    s.add_quad({1.5f, -1, -1}, {0, 0, 3}, {0, 3, 0}, light); // outside, facing -x
    s.camera = {{0.05f, 0.5f, 0.5f}, {1.0f, 0.5f, 0.5f}, {0, 1, 0}, 80.0f};
    return s;
}
} // namespace

TEST_CASE("a scene without light renders exactly black", "[pathtracer][hard]") {
    pt::Scene scene = pt::builtin_scene("door");
    for (pt::Material& m : scene.materials) {
        m.emission = pt::Colour(0.0f);
    }
    for (const std::string& strategy : pt::strategy_names()) {
        const pt::RenderResult r = tiny_render(scene, strategy, 4, 24, 18);
        INFO(strategy);
        for (const pt::Colour& c : r.image.pixels) {
            REQUIRE(c == pt::Colour(0.0f));
        }
        CHECK(r.guide_statistics.rejected_targets == 0);
    }
}

TEST_CASE("a room lit through a 1% opening: finite, lit and unbiased", "[pathtracer][hard]") {
    const pt::RenderResult nee = tiny_render(room_with_opening(), "nee", 128, 32, 24);
    for (const std::string& strategy : pt::strategy_names()) {
        const pt::RenderResult r = tiny_render(room_with_opening(), strategy, 128, 32, 24);
        INFO(strategy << ": " << r.mean_luminance << " +- " << r.mean_standard_error << ", nee "
                      << nee.mean_luminance << " +- " << nee.mean_standard_error);
        for (const pt::Colour& c : r.image.pixels) {
            REQUIRE(std::isfinite(c.r + c.g + c.b));
        }
        CHECK(r.mean_luminance > 0.0);
        const double combined = std::hypot(r.mean_standard_error, nee.mean_standard_error);
        CHECK(std::abs(r.mean_luminance - nee.mean_luminance) < 3.0 * combined);
    }
}

TEST_CASE("renders are bitwise reproducible", "[pathtracer][determinism]") {
    const auto render = [](int threads, bool deterministic) {
        pt::Scene scene = pt::builtin_scene("cornell");
        scene.width = 32;
        scene.height = 32;
        pt::RenderSettings settings;
        settings.strategy = pt::parse_strategy("nee-guided");
        settings.spp = 6;
        settings.threads = threads;
        settings.deterministic = deterministic;
        return pt::render(scene, settings).image.pixels;
    };
    // One thread, fixed seed: the same image every time.
    CHECK(render(1, false) == render(1, false));
    // Deterministic mode: the same image for any number of threads.
    const auto single = render(1, true);
    CHECK(render(2, true) == single);
    CHECK(render(3, true) == single);
}

TEST_CASE("deterministic renders refine to the same states for any thread count",
          "[pathtracer][determinism]") {
    const auto render = [](int threads) {
        pt::Scene scene = pt::builtin_scene("cornell");
        scene.width = 32;
        scene.height = 32;
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 8);
        settings.threads = threads;
        settings.states = 64; // few enough to split after the first passes
        settings.save_guide = (std::filesystem::temp_directory_path() /
                               ("rlpg-test-refined-" + std::to_string(threads) + ".guide"))
                                  .string();
        pt::RenderResult result = pt::render(scene, settings);
        std::ifstream in(settings.save_guide, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::filesystem::remove(settings.save_guide);
        return std::make_pair(std::move(result), bytes);
    };
    const auto [one, one_guide] = render(1);
    const auto [two, two_guide] = render(2);
    CHECK(one.states > 64);
    CHECK(two.states == one.states);
    CHECK(two_guide == one_guide); // the same states, cells, rows and shares
    CHECK(two.image.pixels == one.image.pixels);
}

TEST_CASE("a tiny, very bright light: finite, and guided renders stay unbiased",
          "[pathtracer][hard]") {
    // The Cornell box lit by a 1e-4 area light of radiance 1e6 instead of its own.
    pt::Scene scene = pt::builtin_scene("cornell");
    for (pt::Material& m : scene.materials) {
        m.emission = pt::Colour(0.0f);
    }
    const auto bulb = scene.add_material({pt::Colour(0.0f), pt::Colour(1e6f)});
    scene.add_quad({0.495f, 0.997f, 0.495f}, {0.01f, 0, 0}, {0, 0, 0.01f}, bulb);
    check_agrees_with_nee(scene, {"nee-guided", "nee-guided-pure"}, 64, 32);
    // Without light samples the bulb is a lottery no test budget can bound to 5%: finite,
    // a valid guide, and within the difference's 3 standard errors.
    const pt::RenderResult nee = tiny_render(scene, "nee", 64, 32, 32);
    const pt::RenderResult guided = tiny_render(scene, "guided", 64, 32, 32);
    const Difference d = pixel_difference(guided.image, nee.image);
    INFO("guided - nee: " << d.mean << " +- " << d.standard_error);
    for (const pt::Colour& c : guided.image.pixels) {
        REQUIRE(std::isfinite(c.r + c.g + c.b));
    }
    CHECK(std::abs(d.mean) < 3.0 * d.standard_error);
    CHECK(guided.guide_valid);
}

TEST_CASE("cosine-weighted directions follow cos / pi (chi-square)", "[pathtracer][sampling]") {
    // Cells in theta and phi unrelated to the warp; expected mass from the closed form
    // (sin^2 theta1 - sin^2 theta0) / 2 * dphi / pi.
    constexpr int bands = 9;
    constexpr int sectors = 13;
    pt::Rng rng(21);
    const int samples = 200000;
    std::vector<double> observed(bands * sectors, 0.0);
    for (int i = 0; i < samples; ++i) {
        const glm::vec3 d = pt::cosine_hemisphere(rng.uniform2());
        REQUIRE(std::abs(glm::length(d) - 1.0f) < 1e-5f);
        const double theta = std::acos(std::clamp(double(d.z), 0.0, 1.0));
        double phi = std::atan2(double(d.y), double(d.x));
        phi += phi < 0 ? 2 * pi_d : 0;
        const int b = std::min(bands - 1, int(theta / (pi_d / 2) * bands));
        const int c = std::min(sectors - 1, int(phi / (2 * pi_d) * sectors));
        observed[std::size_t(b * sectors + c)] += 1;
    }
    std::vector<double> expected(observed.size());
    for (int b = 0; b < bands; ++b) {
        const double s0 = std::sin(pi_d / 2 * b / bands);
        const double s1 = std::sin(pi_d / 2 * (b + 1) / bands);
        for (int c = 0; c < sectors; ++c) {
            expected[std::size_t(b * sectors + c)] =
                samples * (s1 * s1 - s0 * s0) / 2 * (2 * pi_d / sectors) / pi_d;
        }
    }
    const auto result = rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 2));
    INFO("p = " << result.p_value);
    CHECK(result.passed);
}

TEST_CASE("light samples follow power over triangles and area within them (chi-square)",
          "[pathtracer][sampling]") {
    // Two lights of different power and size, one of them split into two triangles.
    pt::Scene scene;
    const auto dim = scene.add_material({pt::Colour(0.0f), pt::Colour(1.0f)});
    const auto bright = scene.add_material({pt::Colour(0.0f), pt::Colour(3.0f)});
    scene.add_quad({0, 0, 0}, {1, 0, 0}, {0, 0, 2}, dim);
    scene.add_quad({3, 0, 0}, {0.5f, 0, 0}, {0, 0, 0.5f}, bright);
    scene.add_quad({5, 0, 0}, {1, 0, 0}, {0, 1, 0}, scene.add_material({pt::Colour(0.5f), {}}));
    const pt::LightSampler lights(scene);
    REQUIRE(lights.count() == 4);
    // Power: 2 x 1 for the dim light, 0.25 x 3 for the bright one, split evenly by area.
    const double total = 2.0 + 0.75;
    const double triangle_p[4] = {1.0 / total, 1.0 / total, 0.375 / total, 0.375 / total};
    for (std::uint32_t t = 0; t < 4; ++t) {
        const double area = pt::LightSampler::area(scene, t);
        CHECK(lights.pdf_area(scene, t) == Approx(triangle_p[t] / area));
    }
    CHECK(lights.pdf_area(scene, 4) == 0.0f);

    // Cells: each triangle's point by barycentric region (4 x 4 cells of the unit square
    // folded onto it: equal areas), 16 cells per triangle.
    pt::Rng rng(23);
    const int samples = 160000;
    std::vector<double> observed(4 * 16, 0.0);
    for (int i = 0; i < samples; ++i) {
        const pt::LightPoint ls = lights.sample_point(scene, rng.uniform(), rng.uniform2());
        int t = -1;
        glm::vec2 uv(0.0f);
        for (int k = 0; k < 4 && t < 0; ++k) {
            const glm::vec3 a = scene.vertex(std::size_t(k), 0);
            const glm::vec3 e1 = scene.vertex(std::size_t(k), 1) - a;
            const glm::vec3 e2 = scene.vertex(std::size_t(k), 2) - a;
            // Solve p = a + u e1 + v e2 in the plane y = 0.
            const glm::vec3 d = ls.position - a;
            const float det = e1.x * e2.z - e1.z * e2.x;
            const float u = (d.x * e2.z - d.z * e2.x) / det;
            const float v = (e1.x * d.z - e1.z * d.x) / det;
            if (u >= -1e-5f && v >= -1e-5f && u + v <= 1.0f + 1e-5f) {
                t = k;
                uv = {u, v};
            }
        }
        REQUIRE(t >= 0);
        // Area-uniform in the triangle <=> (u + v)^2 and v / (u + v) uniform.
        const float s = std::clamp(uv.x + uv.y, 0.0f, 1.0f);
        const int i0 = std::min(3, int(s * s * 4));
        const int i1 = std::min(3, int((s > 0 ? uv.y / s : 0.0f) * 4));
        observed[std::size_t(t * 16 + i0 * 4 + i1)] += 1;
    }
    std::vector<double> expected(observed.size());
    for (std::size_t c = 0; c < expected.size(); ++c) {
        expected[c] = samples * triangle_p[c / 16] / 16;
    }
    const auto result = rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 2));
    INFO("p = " << result.p_value << " " << result.reason);
    CHECK(result.passed);
}

TEST_CASE("every patch count and state placement keeps the furnace unbiased", "[pathtracer]") {
    const double expected = pt::furnace_emission / (1.0 - pt::furnace_albedo);
    pt::Scene scene = pt::builtin_scene("furnace");
    scene.width = 24;
    scene.height = 24;
    for (const unsigned patches : {32u, 128u, 512u}) {
        for (const auto placement : {pt::StatePlacement::surfaces, pt::StatePlacement::box,
                                     pt::StatePlacement::hit_points}) {
            pt::RenderSettings settings;
            settings.strategy = pt::parse_strategy("nee-guided");
            settings.spp = 16;
            settings.threads = 2;
            settings.deterministic = true;
            settings.patches = patches;
            settings.placement = placement;
            const pt::RenderResult r = pt::render(scene, settings);
            INFO(patches << " patches, placement " << int(placement) << ": " << r.mean_luminance
                         << " +- " << r.mean_standard_error);
            CHECK(std::abs(r.mean_luminance - expected) < 3.0 * r.mean_standard_error + 1e-4);
            CHECK(r.guide_valid);
            CHECK(r.guide_statistics.updates > 0);
        }
    }
    pt::RenderSettings bad;
    bad.strategy = pt::parse_strategy("nee-guided");
    bad.patches = 100;
    CHECK_THROWS_WITH(pt::render(scene, bad),
                      rlpg_test::contains("patches must be 32, 128 or 512"));
}

TEST_CASE("glass and rough metal: guided renders agree with light sampling and keep learning",
          "[pathtracer][hard]") {
    // The Cornell box with a glass block in front of the light's reflection and a rough and a
    // smooth metal block: delta and unguided vertices in many paths.
    pt::Scene scene = pt::builtin_scene("cornell");
    const pt::Material rough = metal(0.5f);
    const pt::Material smooth = metal(0.05f, pt::Microfacet::beckmann);
    scene.add_box({0.1f, 0.0f, 0.6f}, {0.35f, 0.3f, 0.85f}, scene.add_material(glass()));
    scene.add_box({0.6f, 0.0f, 0.6f}, {0.85f, 0.2f, 0.85f}, scene.add_material(rough), 0.3f);
    scene.add_box({0.4f, 0.0f, 0.1f}, {0.6f, 0.4f, 0.3f}, scene.add_material(smooth), -0.2f);
    check_agrees_with_nee(scene, {"nee-guided", "guided", "nee-guided-pure"}, 96, 32);
}

TEST_CASE("glossy metal guided below the roughness rule stays unbiased", "[pathtracer][hard]") {
    // --min-alpha 0.05 guides conductors of alpha 0.1, whose lobes are narrower than a few
    // patches: the bounce term takes them as mirrors (albedo times Q's entry for the mirror
    // direction), which changes what the guide learns, never the image's expectation.
    pt::Scene scene = pt::builtin_scene("cornell");
    const pt::Material glossy = metal(0.1f);
    scene.add_quad({0.0f, 0.001f, 0.0f}, {0, 0, 1}, {1, 0, 0}, scene.add_material(glossy));
    scene.add_box({0.6f, 0.0f, 0.6f}, {0.85f, 0.2f, 0.85f}, scene.add_material(glossy), 0.3f);
    scene.width = 32;
    scene.height = 32;
    const pt::RenderResult nee = pt::render(scene, rlpg_test::tiny_settings("nee", 96));
    for (const std::string strategy : {"nee-guided", "guided"}) {
        pt::RenderSettings settings = rlpg_test::tiny_settings(strategy, 96);
        settings.guide_min_alpha = 0.05f;
        const pt::RenderResult r = pt::render(scene, settings);
        INFO(strategy << ": " << r.mean_luminance << " +- " << r.mean_standard_error << ", nee "
                      << nee.mean_luminance << " +- " << nee.mean_standard_error);
        const double combined = std::hypot(r.mean_standard_error, nee.mean_standard_error);
        CHECK(std::abs(r.mean_luminance - nee.mean_luminance) < 3.0 * combined);
        CHECK(r.guide_valid);
        CHECK(r.guide_statistics.rejected_targets == 0);
    }
}

TEST_CASE("rough glass, a thin pane and a gold mirror: every strategy agrees with light sampling",
          "[pathtracer][hard]") {
    // Light samples through rough glass (transmission weighed by MIS against BSDF sampling)
    // and delta lobes of every kind; bsdf, without light samples, checks MIS's other half.
    pt::Scene scene = pt::builtin_scene("cornell");
    pt::Material frosted;
    frosted.kind = pt::BsdfKind::rough_dielectric;
    frosted.albedo = pt::Colour(1.0f);
    frosted.alpha = 0.3f;
    frosted.distribution = pt::Microfacet::ggx;
    pt::Material pane = frosted;
    pane.kind = pt::BsdfKind::thin_dielectric;
    const pt::Material gold = mirror("Au");
    scene.add_box({0.25f, 0.0f, 0.3f}, {0.75f, 0.45f, 0.8f}, scene.add_material(frosted), 0.2f);
    scene.add_quad({0.2f, 0.75f, 0.2f}, {0.6f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.6f},
                   scene.add_material(pane)); // under the light, which shines through it
    scene.add_box({0.78f, 0.0f, 0.1f}, {0.95f, 0.2f, 0.3f}, scene.add_material(gold), 0.3f);
    check_agrees_with_nee(scene, {"bsdf", "nee-guided", "guided"}, 256, 32);
}

TEST_CASE(
    "light through a frosted pane: light samples through rough glass agree with BSDF sampling",
    "[pathtracer][hard]") {
    // A floor lit only through a rough glass slab under the light: the floor's own light
    // samples are blocked, so light arrives by paths whose last vertex inside the slab takes
    // a light sample through its top face, weighed by MIS against BSDF sampling's.
    pt::Scene scene;
    scene.name = "frosted-pane";
    scene.add_quad({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, scene.add_material({pt::Colour(0.8f), {}}));
    pt::Material frosted;
    frosted.kind = pt::BsdfKind::rough_dielectric;
    frosted.albedo = pt::Colour(1.0f);
    frosted.alpha = 0.3f;
    frosted.distribution = pt::Microfacet::ggx;
    scene.add_box({-2, 0.5f, -2}, {2, 0.6f, 2}, scene.add_material(frosted));
    scene.add_quad({-0.5f, 1.0f, -0.5f}, {1, 0, 0}, {0, 0, 1},
                   scene.add_material({pt::Colour(0.0f), pt::Colour(5.0f)})); // faces down
    scene.camera = {{0, 0.3f, 0}, {0, 0, 0}, {0, 0, -1}, 60.0f};
    check_agrees_with_nee(scene, {"bsdf", "nee-guided", "guided"}, 256, 24);
}

TEST_CASE("plastic: the coat's mirror image of the light is weighed as a delta lobe",
          "[pathtracer][hard]") {
    // A light's mirror image in a smooth plastic floor: a coat sample that meets the light has
    // MIS weight 1 (no light sample finds its direction), a base sample the power heuristic's;
    // under guiding, the coat's draw keeps its probability beside the guide's share of the
    // base (a large share at this angle, where the coat reflects 6%). A rough plastic block
    // too.
    pt::Scene scene;
    scene.name = "plastic-floor";
    const auto coated = [&](pt::BsdfKind kind, float alpha) {
        pt::Material m;
        m.kind = kind;
        m.albedo = pt::Colour(0.1f, 0.2f, 0.3f);
        m.alpha = alpha;
        m.distribution = pt::Microfacet::ggx;
        m.ior = 1.49f;
        m.coat = std::make_shared<const pt::CoatTable>(
            pt::CoatTable::make(m.ior, {m.distribution, m.alpha}, kind == pt::BsdfKind::plastic));
        return scene.add_material(m);
    };
    scene.add_quad({-3, 0, -6}, {0, 0, 8}, {6, 0, 0}, coated(pt::BsdfKind::plastic, 0.0f));
    scene.add_box({0.3f, 0.0f, -1.5f}, {0.7f, 0.3f, -1.1f},
                  coated(pt::BsdfKind::rough_plastic, 0.2f));
    // A light mirrored into the middle of the picture: the coat samples' weights decide how
    // bright its image is.
    scene.add_quad({-1, 0.6f, -6}, {2, 0, 0}, {0, 0, 2},
                   scene.add_material({pt::Colour(0.0f), pt::Colour(8.0f)})); // faces down
    scene.camera = {{0, 1.5f, 1}, {0, 0, -3.3f}, {0, 1, 0}, 40.0f};
    check_agrees_with_nee(scene, {"bsdf", "nee-guided", "guided"}, 256, 24);
}

TEST_CASE("scene units do not matter: millimetres to kilometres render the same",
          "[pathtracer][hard]") {
    const pt::RenderResult metres =
        tiny_render(pt::builtin_scene("cornell"), "nee-guided", 32, 24, 24);
    for (const float unit : {1e-3f, 1e3f}) {
        pt::Scene scene = pt::builtin_scene("cornell");
        for (glm::vec3& v : scene.vertices) {
            v *= unit;
        }
        scene.camera.position *= unit;
        scene.camera.target *= unit;
        const pt::RenderResult r = tiny_render(scene, "nee-guided", 32, 24, 24);
        INFO("unit " << unit << ": " << r.mean_luminance << " +- " << r.mean_standard_error
                     << ", metres " << metres.mean_luminance << " +- "
                     << metres.mean_standard_error);
        const double combined = std::hypot(r.mean_standard_error, metres.mean_standard_error);
        CHECK(std::abs(r.mean_luminance - metres.mean_luminance) < 3.0 * combined);
        CHECK(r.guide_statistics.visited_states > metres.guide_statistics.visited_states / 2);
    }
}

namespace {
/// A render's mean agrees with `expected` (with its own standard error) within 3 combined
/// standard errors.
void check_mean(const pt::RenderResult& r, double expected, double expected_error = 0.0) {
    const double combined = std::hypot(r.mean_standard_error, expected_error);
    INFO(r.mean_luminance << " +- " << r.mean_standard_error << " against " << expected << " +- "
                          << expected_error);
    CHECK(r.mean_standard_error > 0.0);
    CHECK(std::abs(r.mean_luminance - expected) < 3.0 * combined);
}

/// Settings under which the weight window splits and kills often: a narrow window, many copies.
pt::RenderSettings eager_window(const std::string& strategy, int spp) {
    pt::RenderSettings settings = rlpg_test::tiny_settings(strategy, spp);
    settings.roulette = pt::Roulette::guided;
    settings.window = {1.5f, 8};
    settings.max_branches = 32;
    return settings;
}
} // namespace

TEST_CASE("guided roulette and splitting keep the furnace and the door unbiased",
          "[pathtracer][roulette]") {
    const double furnace = pt::furnace_emission / (1.0 - pt::furnace_albedo);
    const pt::RenderResult nee = tiny_render(pt::builtin_scene("door"), "nee", 96, 64, 48);
    const rlpg::WeightWindowSettings standard{};
    const rlpg::WeightWindowSettings eager{1.5f, 8};
    for (const auto& [strategy, window] :
         std::vector<std::pair<std::string, rlpg::WeightWindowSettings>>{
             {"nee-guided", standard},
             {"nee-guided", eager},
             {"guided", eager},
             {"nee-guided-pure", standard}}) {
        INFO(strategy << ", window " << window.width << " x" << window.max_split);
        pt::RenderSettings settings = eager_window(strategy, 24);
        settings.window = window;
        const pt::RenderResult hot = tiny_render(pt::builtin_scene("furnace"), settings, 32, 32);
        check_mean(hot, furnace); // throughput only falls here: roulette, no splitting
        settings.spp = 64;
        const pt::RenderResult door = tiny_render(pt::builtin_scene("door"), settings, 64, 48);
        check_mean(door, nee.mean_luminance, nee.mean_standard_error);
        CHECK(door.last.branches_per_path > 1.0);
        CHECK(door.guide_valid);
        CHECK(door.guide_statistics.rejected_targets == 0);
    }
}

TEST_CASE("the path budget bounds splitting, and one branch means no splitting",
          "[pathtracer][roulette]") {
    for (const int budget : {1, 2, 4}) {
        pt::RenderSettings settings = eager_window("nee-guided", 16);
        settings.max_branches = budget;
        const pt::RenderResult r = tiny_render(pt::builtin_scene("door"), settings, 32, 24);
        INFO("max_branches " << budget);
        CHECK(r.last.branches_per_path <= double(budget));
        CHECK((budget == 1) == (r.last.branches_per_path == 1.0));
    }
    pt::RenderSettings bad = eager_window("nee-guided", 4);
    for (const int budget : {0, pt::max_branches_limit + 1}) {
        bad.max_branches = budget;
        CHECK_THROWS_WITH(pt::render(pt::builtin_scene("furnace"), bad),
                          rlpg_test::contains("max_branches"));
    }
    bad.max_branches = 4;
    bad.window.width = 1.0f;
    CHECK_THROWS_WITH(pt::render(pt::builtin_scene("furnace"), bad), rlpg_test::contains("width"));
}

TEST_CASE("past a mirror the guided roulette keeps the paths Q sent there",
          "[pathtracer][roulette]") {
    // A floor that sees a light only in a mirror above it: the light faces up, so the floor
    // sees its unlit back. The guide learns to send the floor's paths to the mirror, with
    // small weights; the classic roulette, from the mirror on, kills most of them, while what
    // the floor's Q expected of them is still their pixel's share.
    pt::Scene scene;
    scene.name = "mirror-lit floor";
    const std::uint32_t white = scene.add_material({pt::Colour(0.8f), {}});
    pt::Material mirror;
    mirror.kind = pt::BsdfKind::smooth_conductor;
    mirror.albedo = pt::Colour(0.9f);
    mirror.eta = pt::Colour(0.2f);
    mirror.k = pt::Colour(3.0f);
    pt::Material lamp{pt::Colour(0.0f), pt::Colour(40.0f)};
    scene.add_quad({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, white);
    scene.add_quad({-2, 2, -2}, {4, 0, 0}, {0, 0, 4}, scene.add_material(mirror));
    scene.add_quad({-0.2f, 1, -0.2f}, {0, 0, 0.4f}, {0.4f, 0, 0}, scene.add_material(lamp));
    scene.camera = {{0, 1.2f, 3}, {0, 0, 0}, {0, 1, 0}, 50.0f};
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 64);
    settings.roulette_depth = 2; // the mirror's vertex is the first the roulette may end
    settings.states = 64;
    const auto render_with = [&](pt::Roulette roulette) {
        settings.roulette = roulette;
        return tiny_render(scene, settings, 32, 32);
    };
    const pt::RenderResult classic = render_with(pt::Roulette::classic);
    const pt::RenderResult guided = render_with(pt::Roulette::guided);
    INFO("path length " << classic.last.mean_path_length << " classic, "
                        << guided.last.mean_path_length << " guided; standard error "
                        << classic.mean_standard_error << " classic, " << guided.mean_standard_error
                        << " guided; means " << classic.mean_luminance << ", "
                        << guided.mean_luminance);
    CHECK(guided.last.mean_path_length > 1.1 * classic.last.mean_path_length);
    CHECK(guided.mean_standard_error < 0.8 * classic.mean_standard_error);
    CHECK(std::abs(guided.mean_luminance - classic.mean_luminance) <
          3.0 * std::hypot(guided.mean_standard_error, classic.mean_standard_error));
}

TEST_CASE("the classic roulette is the unguided strategies' whatever is asked",
          "[pathtracer][roulette]") {
    for (const auto roulette : {pt::Roulette::classic, pt::Roulette::guided}) {
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee", 8);
        settings.roulette = roulette;
        const pt::RenderResult r = tiny_render(pt::builtin_scene("door"), settings, 32, 24);
        CHECK(r.last.branches_per_path == 1.0);
        CHECK(r.image.pixels ==
              tiny_render(pt::builtin_scene("door"), "nee", 8, 32, 24).image.pixels);
    }
}

TEST_CASE("training passes learn but stay out of the image - a frozen guide learns no more",
          "[pathtracer][training]") {
    const double furnace = pt::furnace_emission / (1.0 - pt::furnace_albedo);
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 12);
    settings.train_spp = 6;
    const pt::RenderResult trained = tiny_render(pt::builtin_scene("furnace"), settings, 24, 24);
    CHECK(trained.spp == 12);
    CHECK(trained.training_passes == 6);
    CHECK_FALSE(trained.last.training);
    check_mean(trained, furnace);

    // Frozen after 6 passes: the table holds exactly what 6 training passes taught it.
    settings.freeze = true;
    const pt::RenderResult frozen = tiny_render(pt::builtin_scene("furnace"), settings, 24, 24);
    settings.spp = 1;
    const pt::RenderResult just_trained =
        tiny_render(pt::builtin_scene("furnace"), settings, 24, 24);
    CHECK(frozen.guide_statistics.updates == just_trained.guide_statistics.updates);
    CHECK(frozen.guide_statistics.updates < trained.guide_statistics.updates);
    check_mean(frozen, furnace);

    // The passes of the image are the ones after training: with no training, the same seed
    // gives another image.
    pt::RenderSettings plain = rlpg_test::tiny_settings("nee-guided", 12);
    CHECK(tiny_render(pt::builtin_scene("furnace"), plain, 24, 24).image.pixels !=
          trained.image.pixels);

    pt::RenderSettings bad = plain;
    bad.train_spp = -1;
    CHECK_THROWS_WITH(pt::render(pt::builtin_scene("furnace"), bad),
                      rlpg_test::contains("training"));
}

TEST_CASE("a time budget includes training", "[pathtracer][training]") {
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 1);
    settings.seconds = 0.3;
    settings.train_seconds = 0.1;
    const pt::RenderResult r = tiny_render(pt::builtin_scene("cornell"), settings, 16, 16);
    CHECK(r.training_passes >= 1);
    CHECK(r.spp >= 1);
    CHECK(r.seconds >= 0.3);
    // Training that takes the whole time (or a first pass slower than it) still leaves the
    // image one pass.
    settings.seconds = 0.05;
    settings.train_seconds = 0.2;
    const pt::RenderResult all = tiny_render(pt::builtin_scene("cornell"), settings, 16, 16);
    CHECK(all.training_passes >= 1);
    CHECK(all.spp == 1);
    CHECK(pt::luminance(all.image.mean()) > 0.0f);
}

TEST_CASE("learning all radiance, what light sampling misses or its MIS share: all unbiased",
          "[pathtracer][learning]") {
    const pt::RenderResult nee = tiny_render(pt::builtin_scene("door"), "nee", 96, 64, 48);
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 48);
    std::vector<pt::Colour> previous;
    for (const auto learns : {rlpg::LearnedRadiance::all, rlpg::LearnedRadiance::unsampled,
                              rlpg::LearnedRadiance::mis_weighted}) {
        INFO("learns " << int(learns));
        settings.guide.learns = learns;
        const pt::RenderResult r = tiny_render(pt::builtin_scene("door"), settings, 64, 48);
        check_mean(r, nee.mean_luminance, nee.mean_standard_error);
        CHECK(r.guide_valid);
        CHECK(r.guide_statistics.rejected_targets == 0);
        CHECK(r.image.pixels != previous); // each setting teaches something else
        previous = r.image.pixels;
    }
    // The furnace has no light to sample: what Q learns is the same under every setting.
    pt::RenderSettings hot = rlpg_test::tiny_settings("guided", 8);
    hot.guide.learns = rlpg::LearnedRadiance::all;
    const auto plain = tiny_render(pt::builtin_scene("furnace"), hot, 16, 16).image.pixels;
    for (const auto learns :
         {rlpg::LearnedRadiance::unsampled, rlpg::LearnedRadiance::mis_weighted}) {
        hot.guide.learns = learns;
        CHECK(tiny_render(pt::builtin_scene("furnace"), hot, 16, 16).image.pixels == plain);
    }
}

TEST_CASE("the variance breakdown puts each path's light under its number of bounces",
          "[pathtracer][variance]") {
    // max_depth 1: only emission seen directly, all variance at 0 bounces (the light's edge);
    // 2: light sampling at the first vertex adds the 1-bounce share, and nothing comes later.
    for (const int depth : {1, 2, 32}) {
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee", 16);
        settings.max_depth = depth;
        const pt::RenderResult r = tiny_render(pt::builtin_scene("cornell"), settings, 32, 32);
        const pt::BounceShares& shares = r.last.variance.by_bounces;
        INFO("max_depth " << depth << ": " << shares[0] << " " << shares[1] << " " << shares[2]
                          << " " << shares[3]);
        CHECK(shares[0] + shares[1] + shares[2] + shares[3] == Approx(1.0));
        for (const double s : shares) {
            CHECK(s >= 0.0);
        }
        CHECK((depth == 1) == (shares[0] == Approx(1.0)));
        CHECK((depth <= 2) == (shares[2] + shares[3] == 0.0));
        CHECK((depth == 32) == (shares[3] > 0.0));
        CHECK(r.last.variance.through_delta == 0.0); // no delta lobe in the box
    }
    const pt::RenderResult one = tiny_render(pt::builtin_scene("cornell"), "nee", 1, 8, 8);
    CHECK(std::isnan(one.last.variance.by_bounces[0])); // one pass has no sample variance
    CHECK(std::isnan(one.last.variance.through_delta));
}

TEST_CASE("the variance breakdown finds the light that only delta lobes reach",
          "[pathtracer][variance]") {
    // A mirror box on the floor of the box: under nee, light reflected by it reaches the walls
    // and the camera only along its delta lobe, which no light sample finds.
    pt::Scene scene = pt::builtin_scene("cornell");
    scene.add_box({0.3f, 0.0f, 0.3f}, {0.7f, 0.4f, 0.7f}, scene.add_material(mirror("Ag")), 0.3f);
    for (const int depth : {1, 32}) {
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee", 16);
        settings.max_depth = depth;
        const pt::RenderResult r = tiny_render(scene, settings, 32, 32);
        const double through = r.last.variance.through_delta;
        INFO("max_depth " << depth << ": " << through);
        CHECK(through >= 0.0);
        CHECK(through <= 1.0);
        // One vertex: only the light seen directly; more: the light's image in the mirror,
        // seen from the walls.
        CHECK((depth == 1) == (through == 0.0));
    }
}

TEST_CASE("the trimmed relMSE leaves out the worst 0.1% of pixels, and only them", "[pathtracer]") {
    pt::Image reference(50, 40);
    for (pt::Colour& c : reference.pixels) {
        c = pt::Colour(0.5f);
    }
    pt::Image image = reference;
    image.pixels[7] = pt::Colour(500.0f); // one firefly among 2000 pixels: 2 may go
    image.pixels[8] = pt::Colour(0.6f);
    const pt::ErrorMetrics e = pt::compare(image, reference);
    const double small = 0.01 / (0.25 + 0.01);
    CHECK(e.relmse > 100.0);
    CHECK(e.relmse_trimmed == Approx(0.0).margin(1e-12)); // the 0.6 pixel is trimmed too
    image.pixels[9] = pt::Colour(0.6f);
    image.pixels[10] = pt::Colour(0.6f);
    CHECK(pt::compare(image, reference).relmse_trimmed == Approx(2 * small / 1998).epsilon(1e-3));
}

namespace {
/// A path that brings luminance-`y` grey light straight from a light.
pt::PathRadiance grey(float y) {
    pt::PathRadiance l;
    l.radiance = pt::Colour(y);
    l.by_bounces[0] = y;
    return l;
}
} // namespace

TEST_CASE("iterations weigh by their inverse variance, never more per sample than the longest",
          "[pathtracer][combination]") {
    // Two pixels; iteration 1 (passes 1-2) is noisy, iteration 2 (passes 3-6) quieter.
    pt::IterationCombiner iterations(2);
    const std::vector<std::array<float, 2>> passes{{0.0f, 4.0f}, {4.0f, 0.0f}, // variance 8
                                                   {1.0f, 3.0f}, {3.0f, 1.0f}, // variance 4/3
                                                   {1.0f, 3.0f}, {3.0f, 1.0f}};
    for (const auto& pass : passes) {
        iterations.add(0, grey(pass[0]));
        iterations.add(1, grey(pass[1]));
        iterations.end_pass();
    }
    double mean = 0.0;
    double error = 0.0;
    pt::Image image = iterations.image(2, 1, mean, error);
    // The variance of an iteration's image mean: its pixels' sample variances over its passes,
    // summed, over the pixel count squared.
    const double v1 = 2.0 * (8.0 / 2.0) / 4.0;
    const double v2 = 2.0 * (4.0 / 3.0 / 4.0) / 4.0;
    const double w1 = 1.0 / v1;
    const double w2 = 1.0 / v2;
    CHECK(image.pixels[0].r == Approx((w1 * 2.0 + w2 * 2.0) / (w1 + w2)));
    CHECK(mean == Approx(2.0));
    CHECK(error == Approx(std::sqrt(1.0 / (w1 + w2))));

    // An iteration that found no light (no variance) weighs per sample as the longest one
    // does, not infinitely: light found later is not thrown away.
    pt::IterationCombiner dark_start(1);
    for (int pass = 0; pass < 6; ++pass) {
        dark_start.add(0, grey(pass < 2 ? 0.0f : (pass % 2 ? 3.0f : 1.0f)));
        dark_start.end_pass();
    }
    image = dark_start.image(1, 1, mean, error);
    CHECK(image.pixels[0].r == Approx((2.0 * 0.0 + 4.0 * 2.0) / 6.0));

    // One pass: that pass. The partial iteration counts with its passes.
    pt::IterationCombiner one(1);
    one.add(0, grey(5.0f));
    one.end_pass();
    CHECK(one.image(1, 1, mean, error).pixels[0].r == 5.0f);
    CHECK(error == 0.0);
    one.add(0, grey(1.0f));
    one.end_pass();
    one.add(0, grey(2.0f)); // a third pass, alone in the second iteration so far
    one.end_pass();
    CHECK(one.image(1, 1, mean, error).pixels[0].r == Approx((5.0 + 1.0 + 2.0) / 3.0));
}

TEST_CASE("an inverse-variance combination keeps the furnace and the door unbiased",
          "[pathtracer][combination]") {
    const double furnace = pt::furnace_emission / (1.0 - pt::furnace_albedo);
    pt::RenderSettings settings = rlpg_test::tiny_settings("guided", 30);
    settings.combination = pt::PassCombination::inverse_variance;
    check_mean(tiny_render(pt::builtin_scene("furnace"), settings, 24, 24), furnace);
    // Iterations of 2, 4, 8, 16 and 30 of 32 passes.
    const pt::RenderResult nee = tiny_render(pt::builtin_scene("door"), "nee", 96, 48, 36);
    settings = rlpg_test::tiny_settings("nee-guided", 60);
    settings.combination = pt::PassCombination::inverse_variance;
    check_mean(tiny_render(pt::builtin_scene("door"), settings, 48, 36), nee.mean_luminance,
               nee.mean_standard_error);
}

TEST_CASE("the guide's share starts at the strategy's, learned unless fixed (--share, "
          "--fixed-share)",
          "[pathtracer][io]") {
    const auto saved_share = [](float share, bool learns) {
        const std::string file =
            (std::filesystem::temp_directory_path() / "rlpg-test-share.guide").string();
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 2);
        settings.strategy.share = share;
        settings.learns_share = learns;
        settings.save_guide = file;
        (void)tiny_render(pt::builtin_scene("cornell"), settings, 16, 16);
        std::ifstream in(file, std::ios::binary);
        std::optional<rlpg::Guide<>> guide = rlpg::Guide<>::load(in);
        std::filesystem::remove(file);
        REQUIRE(guide);
        return guide->settings().share;
    };
    const rlpg::ShareSettings learned = saved_share(0.5f, true);
    CHECK(learned.learned);
    CHECK(learned.initial == 0.5f);
    const rlpg::ShareSettings fixed = saved_share(0.6f, false);
    CHECK_FALSE(fixed.learned);
    CHECK(fixed.initial == 0.6f);
    // A learned share starts within its bounds; a fixed one is the strategy's as it is.
    CHECK(saved_share(0.95f, true).initial == rlpg::ShareSettings{}.max);
    CHECK(saved_share(0.95f, false).initial == 0.95f);
}

TEST_CASE("a saved guide starts the next render where the last one stopped", "[pathtracer][io]") {
    const std::string file =
        (std::filesystem::temp_directory_path() / "rlpg-test-door.guide").string();
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 16);
    settings.save_guide = file;
    const pt::RenderResult first = tiny_render(pt::builtin_scene("door"), settings, 64, 48);
    settings.save_guide.clear();
    settings.load_guide = file;
    settings.seed = 2;
    const pt::RenderResult warm = tiny_render(pt::builtin_scene("door"), settings, 64, 48);
    // The warm render's table holds the first one's updates and its own.
    CHECK(warm.guide_statistics.updates > first.guide_statistics.updates);
    CHECK(warm.states >= first.states); // it goes on refining the states it loaded
    const pt::RenderResult nee = tiny_render(pt::builtin_scene("door"), "nee", 96, 64, 48);
    check_mean(warm, nee.mean_luminance, nee.mean_standard_error);
    // A guide learned on another scene is refused, by name, unless asked for.
    CHECK_THROWS_WITH(tiny_render(pt::builtin_scene("cornell"), settings, 32, 32),
                      rlpg_test::contains("learned on another scene"));
    settings.any_guide = true;
    CHECK(tiny_render(pt::builtin_scene("cornell"), settings, 32, 32).states >= first.states);
    CHECK(pt::fingerprint(pt::builtin_scene("door")) == pt::fingerprint(pt::builtin_scene("door")));
    CHECK(pt::fingerprint(pt::builtin_scene("door")) !=
          pt::fingerprint(pt::builtin_scene("window")));
    std::filesystem::remove(file);
    settings.load_guide = file;
    CHECK_THROWS_WITH(tiny_render(pt::builtin_scene("door"), settings, 64, 48),
                      rlpg_test::contains("--load-guide"));
}

namespace {
/// An environment image of w x h texels: a gradient, one black texel and one 40 times the
/// brightest of the rest, turned by 30 degrees about x.
pt::Environment uneven_sky(int w, int h) {
    pt::Environment env;
    env.radiance = pt::Colour(0.7f);
    env.image = pt::Image(w, h);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            env.image.at(x, y) =
                pt::Colour(0.2f + float(x) / float(w), 0.5f, float(y + 1) / float(h));
        }
    }
    env.image.at(1, 1) = pt::Colour(0.0f);
    env.image.at(w / 2, h / 4) = pt::Colour(40.0f);
    const auto c = float(std::cos(pi_d / 6));
    const auto s = float(std::sin(pi_d / 6));
    env.to_world = glm::mat3(glm::vec3(1, 0, 0), glm::vec3(0, c, s), glm::vec3(0, -s, c));
    return env;
}

/// A diffuse plane of albedo 0.6 at y = 0, seen from above under the scene's environment
/// alone: every pixel sees the albedo times the irradiance over pi.
pt::Scene open_plane(const pt::Environment& sky) {
    pt::Scene s;
    s.name = "open-plane";
    s.add_quad({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, s.add_material({pt::Colour(0.6f), {}}));
    s.environment = sky;
    s.camera = {{0, 2, 0}, {0, 0, 0}, {0, 0, -1}, 30.0f};
    return s;
}
} // namespace

TEST_CASE("environment samples follow their pdf over the sphere (chi-square)",
          "[pathtracer][sampling]") {
    pt::Environment constant;
    constant.radiance = pt::Colour(2.0f);
    for (const pt::Environment& env : {constant, uneven_sky(8, 4), uneven_sky(32, 16)}) {
        const pt::EnvironmentSampler sampler(env);
        INFO("image " << env.image.width << " x " << env.image.height);
        // Equal-area cells of the world sphere: bands of z, sectors of phi.
        constexpr int bands = 16;
        constexpr int sectors = 32;
        const auto cell = [&](const glm::vec3& d) {
            const int band = std::min(bands - 1, int((d.z + 1.0f) / 2.0f * bands));
            double phi = std::atan2(d.y, d.x);
            phi = phi < 0 ? phi + 2 * pi_d : phi;
            return band * sectors + std::min(sectors - 1, int(phi / (2 * pi_d) * sectors));
        };
        pt::Rng rng(41);
        const int samples = 200000;
        std::vector<double> observed(bands * sectors, 0.0);
        int disagreeing = 0; // a direction rounded onto a texel's edge finds its neighbour
        for (int i = 0; i < samples; ++i) {
            const pt::LightSample ls = sampler.sample(rng.uniform2());
            REQUIRE(std::isinf(ls.distance));
            disagreeing += !(ls.pdf > 0.0f) ||
                           std::abs(ls.pdf - sampler.pdf(ls.direction)) > 1e-3f * ls.pdf ||
                           ls.emission != env.eval(ls.direction);
            observed[std::size_t(cell(ls.direction))] += 1;
        }
        CHECK(disagreeing < samples / 1000);
        // Expected counts: the pdf integrated over each cell (z and phi are area coordinates).
        constexpr int steps = 64;
        std::vector<double> expected(observed.size(), 0.0);
        double total = 0.0;
        for (int b = 0; b < bands * steps; ++b) {
            const double z = -1.0 + 2.0 * (b + 0.5) / (bands * steps);
            for (int k = 0; k < sectors * steps; ++k) {
                const double phi = 2 * pi_d * (k + 0.5) / (sectors * steps);
                const double r = std::sqrt(1 - z * z);
                const glm::vec3 d(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z));
                const double p =
                    sampler.pdf(d) * (2.0 / (bands * steps)) * (2 * pi_d / (sectors * steps));
                expected[std::size_t(cell(d))] += samples * p;
                total += p;
            }
        }
        CHECK(total == Approx(1.0).epsilon(0.01));
        const auto result =
            rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, 3));
        INFO("p = " << result.p_value << " " << result.reason);
        CHECK(result.passed);
    }
}

TEST_CASE("under the sky alone a plane shows albedo x irradiance / pi in every strategy",
          "[pathtracer]") {
    pt::Environment constant;
    constant.radiance = pt::Colour(1.5f);
    for (const pt::Environment& sky : {constant, uneven_sky(16, 8)}) {
        // The answer, integrated from the environment's radiance over the upper hemisphere.
        double irradiance = 0.0;
        constexpr int n = 512;
        for (int i = 0; i < n; ++i) {
            const double cos_theta = (i + 0.5) / n; // y, uniform: area coordinates
            for (int k = 0; k < 4 * n; ++k) {
                const double phi = 2 * pi_d * (k + 0.5) / (4 * n);
                const double r = std::sqrt(1 - cos_theta * cos_theta);
                const glm::vec3 d(float(r * std::cos(phi)), float(cos_theta),
                                  float(r * std::sin(phi)));
                irradiance +=
                    pt::luminance(sky.eval(d)) * cos_theta * (1.0 / n) * (2 * pi_d / (4 * n));
            }
        }
        const double expected = 0.6 * irradiance / pi_d;
        for (const std::string& strategy : pt::strategy_names()) {
            const pt::RenderResult r = tiny_render(open_plane(sky), strategy, 32, 16, 16);
            INFO((sky.image.pixels.empty() ? "constant, " : "image, ")
                 << strategy << ": " << r.mean_luminance << " +- " << r.mean_standard_error
                 << ", expected " << expected);
            CHECK(std::abs(r.mean_luminance - expected) <=
                  std::max(3.0 * r.mean_standard_error, 2e-3 * expected));
            CHECK(r.guide_valid);
        }
    }
}

TEST_CASE("with an area light and an environment, each light sample's pdf is the one MIS uses",
          "[pathtracer][sampling]") {
    pt::Scene scene = open_plane(uneven_sky(16, 8));
    scene.add_quad({-0.5f, 3, -0.5f}, {1, 0, 0}, {0, 0, 1},
                   scene.add_material({pt::Colour(0.0f), pt::Colour(4.0f)})); // faces down
    const pt::LightSampler lights(scene);
    const glm::vec3 p(0.1f, 0.0f, 0.2f);
    pt::Rng rng(53);
    int to_sky = 0;
    int disagreeing = 0; // a sky direction rounded onto a texel's edge finds its neighbour
    for (int i = 0; i < 20000; ++i) {
        const pt::LightSample s = lights.sample(scene, p, rng.uniform(), rng.uniform2());
        if (!(s.pdf > 0.0f)) {
            continue;
        }
        if (std::isinf(s.distance)) {
            ++to_sky;
            disagreeing += std::abs(s.pdf - lights.pdf_environment(s.direction)) > 1e-3f * s.pdf;
        } else {
            const std::uint32_t light = 2; // either triangle of the quad: the same density
            const float cos_light = -glm::dot(s.normal, s.direction);
            const float pdf = lights.pdf_hit(scene, light, s.distance, cos_light);
            REQUIRE(s.pdf == Approx(pdf).epsilon(1e-4));
        }
    }
    CHECK(disagreeing < 20);
    // Each kind of light is chosen half the time.
    CHECK(std::abs(to_sky - 10000) < 400);
}

namespace {
/// A diffuse plane of albedo 0.6 at y = 0 seen straight down from height 1 with a 40-degree
/// field of view, lit by one delta light: the square film maps linearly onto the square
/// |x|, |z| <= tan 20 degrees of the plane.
pt::Scene lit_plane(const pt::DeltaLight& light) {
    pt::Scene s;
    s.name = "lit-plane";
    s.add_quad({-2, 0, -2}, {0, 0, 4}, {4, 0, 0}, s.add_material({pt::Colour(0.6f), {}}));
    s.delta_lights.push_back(light);
    s.camera = {{0, 1, 0}, {0, 0, 0}, {0, 0, -1}, 40.0f};
    return s;
}

/// What that film shows on average: albedo / pi times the irradiance at each point of the
/// square, integrated by the midpoint rule.
template <class Irradiance>
double mean_seen(Irradiance&& irradiance) {
    const double half = std::tan(20.0 * pi_d / 180.0);
    constexpr int n = 400;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
        for (int k = 0; k < n; ++k) {
            sum +=
                irradiance(half * (2.0 * (i + 0.5) / n - 1.0), half * (2.0 * (k + 0.5) / n - 1.0));
        }
    }
    return 0.6 / pi_d * sum / (double(n) * n);
}
} // namespace

TEST_CASE("point, spot and directional lights: a plane shows albedo x irradiance / pi",
          "[pathtracer]") {
    using Kind = pt::DeltaLight::Kind;
    pt::DeltaLight point;
    point.kind = Kind::point;
    point.position = {0.3f, 0.8f, 0.1f};
    point.intensity = pt::Colour(3.0f);
    pt::DeltaLight spot = point;
    spot.kind = Kind::spot;
    spot.position = {0.1f, 1.5f, 0.0f};
    spot.direction = {0.0f, -1.0f, 0.0f};
    spot.cutoff = float(20.0 * pi_d / 180.0);
    spot.beam = float(10.0 * pi_d / 180.0);
    pt::DeltaLight sun;
    sun.kind = Kind::directional;
    sun.direction = glm::normalize(glm::vec3(0.3f, -1.0f, 0.2f));
    sun.intensity = pt::Colour(2.0f);
    // Irradiance I cos / r^2 of a light at height h above the plane, times a spot's falloff:
    // full within the beam, linear in the angle down to zero at the cutoff (Mitsuba's).
    const auto from = [](const pt::DeltaLight& light, bool falloff) {
        return [=](double x, double z) {
            const double dx = light.position.x - x;
            const double dz = light.position.z - z;
            const double h = light.position.y;
            const double r = std::sqrt(dx * dx + dz * dz + h * h);
            const double angle = std::acos(h / r);
            double f = 1.0;
            if (falloff) {
                f = angle <= light.beam     ? 1.0
                    : angle >= light.cutoff ? 0.0
                                            : (light.cutoff - angle) / (light.cutoff - light.beam);
            }
            return 3.0 * f * h / (r * r * r);
        };
    };
    const double cos_sun = -double(sun.direction.y);
    const std::vector<std::pair<pt::DeltaLight, double>> cases{
        {point, mean_seen(from(point, false))},
        {spot, mean_seen(from(spot, true))},
        {sun, mean_seen([&](double, double) { return 2.0 * cos_sun; })}};
    for (const auto& [light, expected] : cases) {
        for (const std::string& strategy : pt::strategy_names()) {
            const pt::RenderResult r = tiny_render(lit_plane(light), strategy, 32, 16, 16);
            INFO("light " << int(light.kind) << ", " << strategy << ": " << r.mean_luminance
                          << " +- " << r.mean_standard_error << ", expected " << expected);
            if (pt::parse_strategy(strategy).light_sampling) {
                CHECK(std::abs(r.mean_luminance - expected) <=
                      std::max(3.0 * r.mean_standard_error, 2e-3 * expected));
            } else {
                CHECK(r.mean_luminance == 0.0); // no ray finds a delta light
            }
            CHECK(r.guide_valid);
        }
    }
}

TEST_CASE("light samples of delta lights: each kind of light a third of the time, weight 1",
          "[pathtracer][sampling]") {
    pt::Scene scene = lit_plane({});
    scene.environment.radiance = pt::Colour(0.5f);
    scene.add_quad({-0.5f, 3, -0.5f}, {1, 0, 0}, {0, 0, 1},
                   scene.add_material({pt::Colour(0.0f), pt::Colour(4.0f)})); // faces down
    pt::DeltaLight spot;
    spot.kind = pt::DeltaLight::Kind::spot;
    spot.position = {0, 2, 0};
    spot.direction = {0, -1, 0};
    spot.intensity = pt::Colour(8.0f);
    spot.cutoff = 0.5f;
    spot.beam = 0.25f;
    scene.delta_lights.push_back(spot);
    const pt::LightSampler lights(scene);
    pt::Rng rng(7);
    std::array<int, 3> kinds{}; // environment, delta, area
    for (int i = 0; i < 30000; ++i) {
        const pt::LightSample s =
            lights.sample(scene, {0.2f, 0.1f, 0.3f}, rng.uniform(), rng.uniform2());
        const int kind = s.delta ? 1 : std::isinf(s.distance) ? 0 : 2;
        ++kinds[std::size_t(kind)];
        if (s.delta) {
            // Two delta lights, each half of the delta share: probability 1/6.
            REQUIRE(s.pdf == Approx(1.0 / 6.0));
        }
    }
    for (const int count : kinds) {
        CHECK(std::abs(count - 10000) < 400);
    }
    // The spot's falloff: full within the beam, half way down its ramp at 0.375, none beyond.
    const auto arriving = [&](float angle) {
        const glm::vec3 p(2.0f * std::tan(angle), 0.0f, 0.0f);
        const pt::LightSample s = pt::LightSampler::delta_sample(spot, p, 1.0f);
        return pt::luminance(s.emission) * glm::dot(p - spot.position, p - spot.position) / 8.0f;
    };
    CHECK(arriving(0.2f) == Approx(1.0f));
    CHECK(arriving(0.375f) == Approx(0.5f).epsilon(1e-4));
    CHECK(pt::LightSampler::delta_sample(spot, {2.0f * std::tan(0.6f), 0, 0}, 1.0f).pdf == 0.0f);
}

TEST_CASE("a wall lit only by a sunlit floor learns where the floor is, under both settings",
          "[pathtracer][learning]") {
    // A floor at y = 0 in the sun (straight down) and a wall at z = -1 facing +z, which the sun
    // grazes: all the wall receives comes up from the floor, and only the floor's light
    // samples see the sun.
    pt::Scene scene;
    scene.name = "sunlit-floor";
    const std::uint32_t white = scene.add_material({pt::Colour(0.8f), {}});
    scene.add_quad({-2, 0, -1}, {0, 0, 4}, {4, 0, 0}, white);
    scene.add_quad({-2, 0, -1}, {4, 0, 0}, {0, 2, 0}, white);
    pt::DeltaLight sun;
    sun.kind = pt::DeltaLight::Kind::directional;
    sun.direction = {0, -1, 0};
    sun.intensity = pt::Colour(3.0f);
    scene.delta_lights.push_back(sun);
    scene.camera = {{0, 1, 2.5f}, {0, 1, -1}, {0, 1, 0}, 50.0f};
    const std::string file =
        (std::filesystem::temp_directory_path() / "rlpg-test-sunlit.guide").string();
    for (const auto learns : {rlpg::LearnedRadiance::all, rlpg::LearnedRadiance::unsampled,
                              rlpg::LearnedRadiance::mis_weighted}) {
        pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 32);
        settings.guide.learns = learns;
        settings.states = 32; // a few thousand updates a state, kept as they are
        settings.guide.refinement.memory_budget = 0;
        settings.save_guide = file;
        (void)tiny_render(scene, settings, 32, 32);
        std::ifstream in(file, std::ios::binary);
        using Guide = rlpg::Guide<rlpg::DefaultPatches>;
        const std::optional<Guide> guide = Guide::load(in);
        REQUIRE(guide);
        for (const glm::vec3& p : {glm::vec3(0.3f, 1.0f, -1.0f), glm::vec3(-0.8f, 0.6f, -1.0f)}) {
            const Guide::Vertex v = guide->vertex(p, {0, 0, 1});
            double downwards = 0.0; // the row's mass in directions towards the floor
            for (unsigned k = 0; k < rlpg::DefaultPatches::count; ++k) {
                if (v.frame().to_world(rlpg::DefaultPatches::centre<float>(k)).y < 0.0f) {
                    downwards += double(v.pdf(k)) * rlpg::DefaultPatches::solid_angle;
                }
            }
            INFO(int(learns) << ", wall point " << p.x << ", " << p.y << ": " << downwards);
            CHECK(downwards > 0.75); // 0.5 if nothing was learned
        }
    }
    std::filesystem::remove(file);
}

TEST_CASE("light paths teach the guide what arrives through glass, and it stays unbiased",
          "[pathtracer][light]") {
    // A glass slab under the box's light: most of the room is lit through it, which no light
    // sample finds.
    pt::Scene scene = pt::builtin_scene("cornell");
    scene.add_box({0.15f, 0.7f, 0.15f}, {0.85f, 0.75f, 0.85f}, scene.add_material(glass()));
    const pt::RenderResult nee = tiny_render(scene, rlpg_test::tiny_settings("nee", 256), 24, 24);
    pt::RenderSettings settings = rlpg_test::tiny_settings("nee-guided", 256);
    const pt::RenderResult camera_only = tiny_render(scene, settings, 24, 24);
    settings.light_paths = 256;
    const pt::RenderResult taught = tiny_render(scene, settings, 24, 24);
    const Difference d = pixel_difference(taught.image, nee.image);
    INFO(taught.mean_luminance << ", nee " << nee.mean_luminance << ", difference " << d.mean
                               << " +- " << d.standard_error);
    CHECK(3.0 * d.standard_error < 0.1 * nee.mean_luminance);
    CHECK(std::abs(d.mean) < 3.0 * d.standard_error);
    CHECK(taught.guide_valid);
    CHECK(taught.guide_statistics.rejected_targets == 0);
    // They taught: more updates than the camera's paths alone made.
    CHECK(taught.guide_statistics.updates > camera_only.guide_statistics.updates);
}
