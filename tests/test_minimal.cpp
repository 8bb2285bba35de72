// The minimal example tracer (examples/minimal): unbiased with and without the guide.
#include "catch.hpp"
#include "statistics.hpp"

#include "minimal.hpp"

#include <cmath>
#include <vector>

namespace {
struct Mean {
    double value;
    double standard_error;
};

/// The image mean over `seeds` independent renders (a guide of their own each), with the
/// standard error from their spread.
Mean mean_over_seeds(const minimal::Scene& scene, bool guided, int seeds, int spp) {
    std::vector<double> means;
    for (int seed = 1; seed <= seeds; ++seed) {
        rlpg::Guide<> guide = minimal::make_guide(scene);
        const minimal::Image image =
            minimal::render(scene, 24, 18, spp, guided ? &guide : nullptr, std::uint64_t(seed));
        double sum = 0;
        for (const minimal::Vec& p : image.pixels) {
            REQUIRE(std::isfinite(p.r + p.g + p.b));
            sum += (p.r + p.g + p.b) / 3.0;
        }
        means.push_back(sum / double(image.pixels.size()));
        if (guided) {
            REQUIRE(guide.validate());
            REQUIRE(guide.statistics().updates > 0);
        }
    }
    double mean = 0;
    for (const double m : means) {
        mean += m / seeds;
    }
    double variance = 0;
    for (const double m : means) {
        variance += (m - mean) * (m - mean) / (seeds - 1);
    }
    return {mean, std::sqrt(variance / seeds)};
}
} // namespace

TEST_CASE("minimal: a furnace gives Le / (1 - albedo), guided or not", "[minimal]") {
    // Every wall emits 1 and reflects half: the radiance is 2 everywhere, through the glass too.
    minimal::Scene furnace = minimal::room();
    furnace.quads.pop_back(); // the light, whose back would not glow
    for (minimal::Quad& q : furnace.quads) {
        q.material = {minimal::Surface::diffuse, minimal::Vec(0.5f), minimal::Vec(1.0f)};
    }
    furnace.spheres.pop_back(); // the glass ball: lossless, it would not change the answer
    furnace.spheres[0].material = {minimal::Surface::diffuse, minimal::Vec(0.5f),
                                   minimal::Vec(1.0f)};
    for (const bool guided : {false, true}) {
        const Mean m = mean_over_seeds(furnace, guided, 6, 4);
        INFO("guided " << guided << ": " << m.value << " +- " << m.standard_error);
        CHECK(std::abs(m.value - 2.0) < 4 * m.standard_error + 1e-3);
    }
}

TEST_CASE("minimal: guided and plain renders of the room agree", "[minimal]") {
    // A larger, dimmer light than the example's: the small one's fireflies make a spread of a
    // few seeds understate the standard error.
    minimal::Scene room = minimal::room();
    minimal::Quad& light = room.quads.back();
    light.corner = {-0.5f, 0.98f, -0.5f};
    light.u = {1, 0, 0};
    light.v = {0, 0, 1};
    light.material.emission = minimal::Vec(4.0f);
    const Mean plain = mean_over_seeds(room, false, 12, 8);
    const Mean guided = mean_over_seeds(room, true, 12, 8);
    INFO("plain " << plain.value << " +- " << plain.standard_error << ", guided " << guided.value
                  << " +- " << guided.standard_error);
    CHECK(plain.value > 0.05);
    CHECK(std::abs(plain.value - guided.value) <
          4 * std::hypot(plain.standard_error, guided.standard_error));
}
