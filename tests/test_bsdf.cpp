// The tracer's materials: sampling matches pdf (chi-square), weights match eval and pdf,
// energy is conserved, Fresnel terms have their closed forms; textures look up as documented.
#include "catch.hpp"
#include "statistics.hpp"

#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <stb/stb_image_write.h>

#include "bsdf.hpp"
#include "materials.hpp"
#include "texture.hpp"

namespace {

constexpr double pi_d = 3.14159265358979323846;

struct Config {
    pt::Microfacet type;
    float alpha;
    float cos_o;
};

std::vector<Config> configs() {
    std::vector<Config> all;
    for (const pt::Microfacet type : {pt::Microfacet::ggx, pt::Microfacet::beckmann}) {
        for (const float alpha : {0.1f, 0.3f, 0.8f}) {
            for (const float cos_o : {0.95f, 0.5f, 0.1f}) {
                all.push_back({type, alpha, cos_o});
            }
        }
    }
    return all;
}

pt::Bsdf conductor(const Config& c, pt::Colour eta = pt::Colour(0.2f, 0.9f, 1.1f),
                   pt::Colour k = pt::Colour(3.9f, 2.4f, 2.1f)) {
    pt::Bsdf b;
    b.kind = pt::BsdfKind::conductor;
    b.reflectance = pt::Colour(1.0f);
    b.microfacet = {c.type, c.alpha};
    b.eta = eta;
    b.k = k;
    return b;
}

glm::vec3 outgoing(float cos_o) {
    return {std::sqrt(1.0f - cos_o * cos_o), 0.0f, cos_o};
}

/// Chi-square of a BSDF's samples for wo against its pdf integrated over cells of the
/// hemisphere above (or, given the whole sphere, both sides): bands of theta, sectors of phi,
/// and one cell more for the samples the sampler gives up on or draws from a delta lobe,
/// expected to be the pdf's missing mass. Sidak-corrected for `tests` such tests. Sets `mass` to
/// the pdf's integral.
rlpg_test::ChiSquareResult sampling_chi_square(const pt::Bsdf& bsdf, const glm::vec3& wo,
                                               bool whole_sphere, int tests, double& mass) {
    const int bands = whole_sphere ? 32 : 16;
    constexpr int sectors = 24;
    const int cells = bands * sectors;
    constexpr int samples = 100000;
    const double theta_max = whole_sphere ? pi_d : pi_d / 2;
    std::vector<double> observed(std::size_t(cells + 1), 0.0);
    rlpg_test::Random rng(7);
    for (int i = 0; i < samples; ++i) {
        pt::BsdfSample s{};
        const float u_lobe = rng.uniform();
        const float u1 = rng.uniform();
        if (!bsdf.sample(wo, u_lobe, {u1, rng.uniform()}, s) || s.delta) {
            observed[std::size_t(cells)] += 1;
            continue;
        }
        const double theta = std::acos(std::clamp(double(s.wi.z), -1.0, 1.0));
        double phi = std::atan2(double(s.wi.y), double(s.wi.x));
        phi += phi < 0 ? 2 * pi_d : 0;
        const int b = std::min(bands - 1, int(theta / theta_max * bands));
        const int c = std::min(sectors - 1, int(phi / (2 * pi_d) * sectors));
        observed[std::size_t(b * sectors + c)] += 1;
    }
    // Expected mass per cell by the midpoint rule on a 24 x 24 grid inside each cell.
    std::vector<double> expected(std::size_t(cells + 1), 0.0);
    constexpr int sub = 24;
    mass = 0.0;
    for (int b = 0; b < bands; ++b) {
        for (int c = 0; c < sectors; ++c) {
            double cell = 0.0;
            for (int i = 0; i < sub; ++i) {
                const double theta = theta_max * (b + (i + 0.5) / sub) / bands;
                for (int j = 0; j < sub; ++j) {
                    const double phi = 2 * pi_d * (c + (j + 0.5) / sub) / sectors;
                    const glm::vec3 wi(float(std::sin(theta) * std::cos(phi)),
                                       float(std::sin(theta) * std::sin(phi)),
                                       float(std::cos(theta)));
                    cell += double(bsdf.pdf(wo, wi)) * std::sin(theta);
                }
            }
            cell *= (theta_max / bands / sub) * (2 * pi_d / sectors / sub);
            expected[std::size_t(b * sectors + c)] = samples * cell;
            mass += cell;
        }
    }
    expected[std::size_t(cells)] = samples * std::max(0.0, 1.0 - mass);
    return rlpg_test::chi_square(observed, expected, rlpg_test::sidak_alpha(0.01, tests));
}

/// The mean of energy(sample) over a BSDF's samples for wo, and its standard error; each
/// sample of a smooth lobe is checked on the way: its pdf is pdf(), its weight eval |cos| /
/// pdf, within `tolerance`.
template <class Energy>
std::pair<double, double> albedo_of(const pt::Bsdf& bsdf, const glm::vec3& wo, Energy&& energy,
                                    double tolerance = 1e-4) {
    rlpg_test::Random rng(29);
    constexpr int samples = 100000;
    double sum = 0.0;
    double sum2 = 0.0;
    for (int i = 0; i < samples; ++i) {
        pt::BsdfSample s{};
        const float u_lobe = rng.uniform();
        const float u1 = rng.uniform();
        if (!bsdf.sample(wo, u_lobe, {u1, rng.uniform()}, s)) {
            continue;
        }
        if (!s.delta) {
            REQUIRE(s.pdf == Approx(bsdf.pdf(wo, s.wi)).epsilon(tolerance));
            REQUIRE(s.weight.x ==
                    Approx(bsdf.eval(wo, s.wi).x * std::abs(s.wi.z) / s.pdf).epsilon(tolerance));
        }
        const double e = energy(s);
        sum += e;
        sum2 += e * e;
    }
    const double mean = sum / samples;
    return {mean, std::sqrt(std::max(0.0, sum2 / samples - mean * mean) / samples)};
}
std::pair<double, double> albedo_of(const pt::Bsdf& bsdf, const glm::vec3& wo) {
    return albedo_of(bsdf, wo, [](const pt::BsdfSample& s) { return pt::max_component(s.weight); });
}

} // namespace

TEST_CASE("rough conductor sampling follows its pdf (chi-square, GGX and Beckmann)",
          "[bsdf][sampling]") {
    const std::vector<Config> all = configs();
    for (const Config& config : all) {
        double mass = 0.0;
        const auto result = sampling_chi_square(conductor(config), outgoing(config.cos_o), false,
                                                int(all.size()), mass);
        INFO("distribution " << (config.type == pt::Microfacet::ggx ? "ggx" : "beckmann")
                             << ", alpha " << config.alpha << ", cos_o " << config.cos_o
                             << ", pdf mass " << mass << ", p = " << result.p_value << " "
                             << result.reason);
        CHECK(mass <= 1.0 + 1e-3);
        CHECK(result.passed);
    }
}

TEST_CASE("a sample's weight is eval * cos / pdf, and pdf is what sample reports",
          "[bsdf][sampling]") {
    rlpg_test::Random rng(11);
    for (const Config& config : configs()) {
        const pt::Bsdf bsdf = conductor(config);
        const glm::vec3 wo = outgoing(config.cos_o);
        for (int i = 0; i < 200; ++i) {
            pt::BsdfSample s{};
            const float u_lobe = rng.uniform();
            const float u1 = rng.uniform();
            if (!bsdf.sample(wo, u_lobe, {u1, rng.uniform()}, s)) {
                continue;
            }
            REQUIRE(s.pdf == Approx(bsdf.pdf(wo, s.wi)).epsilon(1e-4));
            const pt::Colour expected = bsdf.eval(wo, s.wi) * (s.wi.z / s.pdf);
            for (int ch = 0; ch < 3; ++ch) {
                REQUIRE(s.weight[ch] == Approx(expected[ch]).epsilon(1e-4));
            }
        }
    }
}

TEST_CASE("white furnace: a conductor reflects at most what arrives", "[bsdf][energy]") {
    // Fresnel 1 (eta 0, k 1): what is lost is the single-scattering model's masking only,
    // little for smooth surfaces and much for rough ones (GGX at alpha 0.8 tilts 39% of its
    // microfacets past 45 degrees, sending light into the surface at normal incidence);
    // never more than 1.
    for (const Config& config : configs()) {
        const pt::Bsdf mirror = conductor(config, pt::Colour(0.0f), pt::Colour(1.0f));
        const pt::Bsdf metal = conductor(config);
        const glm::vec3 wo = outgoing(config.cos_o);
        const auto [albedo, se] = albedo_of(mirror, wo);
        // The same random numbers for both: sample by sample, a Fresnel term below 1.
        const double metal_albedo = albedo_of(metal, wo).first;
        INFO("alpha " << config.alpha << ", cos_o " << config.cos_o << ": albedo " << albedo
                      << " +- " << se);
        CHECK(albedo <= 1.0 + 3 * se);
        CHECK(metal_albedo <= albedo + 1e-6);
        // Smooth, near normal incidence: almost nothing is lost.
        if (config.alpha <= 0.1f && config.cos_o > 0.9f) {
            CHECK(albedo > 0.97);
        }
        CHECK(albedo > 0.4);
    }
}

TEST_CASE("diffuse sampling weighs exactly its reflectance", "[bsdf][energy]") {
    pt::Bsdf diffuse;
    diffuse.reflectance = pt::Colour(0.25f, 0.5f, 0.75f);
    rlpg_test::Random rng(17);
    for (int i = 0; i < 1000; ++i) {
        pt::BsdfSample s{};
        const glm::vec3 wo = glm::normalize(glm::vec3(rng.uniform() - 0.5f, 0.3f, 0.2f));
        const float u_lobe = rng.uniform();
        const float u1 = rng.uniform();
        if (diffuse.sample(wo, u_lobe, {u1, rng.uniform()}, s)) {
            REQUIRE(s.weight == diffuse.reflectance);
            REQUIRE(s.pdf == Approx(s.wi.z / float(pi_d)));
        }
    }
    CHECK(diffuse.eval(outgoing(0.5f), {0, 0, -1}) == pt::Colour(0.0f));
    CHECK(diffuse.pdf(outgoing(0.5f), {0, 0, -1}) == 0.0f);
}

TEST_CASE("Fresnel terms have their closed forms", "[bsdf]") {
    // Conductor at normal incidence: ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2).
    const pt::Colour eta(1.65746f, 0.880369f, 0.521229f);
    const pt::Colour k(9.22387f, 6.26952f, 4.837f);
    const pt::Colour f = pt::fresnel_conductor(1.0f, eta, k);
    for (int c = 0; c < 3; ++c) {
        const float n = eta[c];
        const float expected =
            ((n - 1) * (n - 1) + k[c] * k[c]) / ((n + 1) * (n + 1) + k[c] * k[c]);
        CHECK(f[c] == Approx(expected).epsilon(1e-5));
    }
    CHECK(pt::fresnel_conductor(0.0f, eta, k).x == Approx(1.0f)); // grazing
    CHECK(pt::fresnel_conductor(0.3f, pt::Colour(0.0f), pt::Colour(1.0f)).y == Approx(1.0f));
    float cos_t = 0.0f;
    CHECK(pt::fresnel_dielectric(1.0f, 1.5f, cos_t) == Approx(0.04f)); // (0.5 / 2.5)^2
    CHECK(cos_t == Approx(1.0f));
    // Inside glass beyond the critical angle (asin(1 / 1.5) = 41.8 degrees): total reflection.
    CHECK(pt::fresnel_dielectric(std::cos(0.8f), 1.0f / 1.5f, cos_t) == 1.0f);
    // Brewster's angle, atan(1.5): the p-polarised half vanishes.
    const float brewster = std::cos(std::atan(1.5f));
    const float rs = (brewster - 1.5f * std::sqrt(1 - (1 - brewster * brewster) / 2.25f)) /
                     (brewster + 1.5f * std::sqrt(1 - (1 - brewster * brewster) / 2.25f));
    CHECK(pt::fresnel_dielectric(brewster, 1.5f, cos_t) == Approx(0.5f * rs * rs).epsilon(1e-4));
}

TEST_CASE("smooth glass: reflection with probability F, refraction by Snell's law",
          "[bsdf][sampling]") {
    pt::Bsdf glass;
    glass.kind = pt::BsdfKind::dielectric;
    glass.eta = pt::Colour(1.5f);
    const glm::vec3 wo = outgoing(0.6f);
    float cos_t = 0.0f;
    const float f = pt::fresnel_dielectric(0.6f, 1.5f, cos_t);
    rlpg_test::Random rng(19);
    int reflected = 0;
    constexpr int samples = 100000;
    for (int i = 0; i < samples; ++i) {
        pt::BsdfSample s{};
        REQUIRE(glass.sample(wo, rng.uniform(), {0.5f, 0.5f}, s));
        REQUIRE(std::abs(glm::length(s.wi) - 1.0f) < 1e-5f);
        if (s.wi.z > 0.0f) {
            ++reflected;
            REQUIRE(s.wi == glm::vec3(-wo.x, -wo.y, wo.z));
            REQUIRE(s.pdf == Approx(f));
        } else {
            // sin theta_t = sin theta_o / 1.5, on the far side; radiance scaled by 1 / 1.5^2.
            REQUIRE(std::sqrt(1 - s.wi.z * s.wi.z) == Approx(wo.x / 1.5f).epsilon(1e-4));
            REQUIRE(s.wi.x < 0.0f);
            REQUIRE(s.weight.x == Approx(1.0f / 2.25f));
            REQUIRE(s.pdf == Approx(1.0f - f));
        }
    }
    const double se = std::sqrt(f * (1 - f) / samples);
    CHECK(std::abs(double(reflected) / samples - f) < 4 * se);
    CHECK(glass.delta());
    CHECK(glass.pdf(wo, {0, 0, 1}) == 0.0f);
    CHECK(glass.eval(wo, {0, 0, 1}) == pt::Colour(0.0f));
}

TEST_CASE("a checkerboard alternates in the transformed texture space", "[texture]") {
    pt::Texture t;
    t.colour0 = pt::Colour(1.0f);
    t.colour1 = pt::Colour(0.0f);
    t.to_uv = glm::mat3(glm::vec3(2, 0, 0), glm::vec3(0, 2, 0), glm::vec3(0, 0, 1));
    CHECK(t.eval({0.1f, 0.1f}) == pt::Colour(1.0f)); // (0.2, 0.2): both halves low
    CHECK(t.eval({0.3f, 0.1f}) == pt::Colour(0.0f)); // (0.6, 0.2)
    CHECK(t.eval({0.3f, 0.3f}) == pt::Colour(1.0f)); // (0.6, 0.6)
    CHECK(t.eval({0.6f, 0.1f}) == pt::Colour(1.0f)); // (1.2, 0.2): repeats
}

TEST_CASE("bitmaps decode sRGB to linear and filter bilinearly", "[texture]") {
    // Two by one: black left, sRGB 188 (linear 0.5) right; the top row is v = 1.
    const unsigned char pixels[] = {0, 0, 0, 188, 188, 188};
    const auto path = (std::filesystem::temp_directory_path() / "rlpg-texture.png").string();
    REQUIRE(stbi_write_png(path.c_str(), 2, 1, 3, pixels, 6));
    const pt::Texture t = pt::load_bitmap(path);
    REQUIRE(t.width == 2);
    REQUIRE(t.height == 1);
    const float linear = std::pow((188.0f / 255.0f + 0.055f) / 1.055f, 2.4f);
    CHECK(t.texels[1].g == Approx(linear));
    CHECK(t.eval({0.75f, 0.5f}).r == Approx(linear));       // a texel's centre
    CHECK(t.eval({0.5f, 0.5f}).r == Approx(0.5f * linear)); // between the two
    CHECK(t.eval({0.25f, 0.5f}).r == Approx(0.0f).margin(1e-6));
    std::filesystem::remove(path);
    CHECK_THROWS_WITH(pt::load_bitmap(path), rlpg_test::contains("rlpg-texture.png"));
}

namespace {
pt::Bsdf rough_glass(pt::Microfacet type, float alpha, float eta) {
    pt::Bsdf b;
    b.kind = pt::BsdfKind::rough_dielectric;
    b.reflectance = pt::Colour(1.0f);
    b.microfacet = {type, alpha};
    b.eta = pt::Colour(eta);
    return b;
}

struct GlassConfig {
    pt::Microfacet type;
    float alpha;
    float cos_o;
    float eta; ///< 1.5 entering glass, 1 / 1.5 leaving it
};

std::vector<GlassConfig> glass_configs() {
    std::vector<GlassConfig> all;
    for (const pt::Microfacet type : {pt::Microfacet::ggx, pt::Microfacet::beckmann}) {
        for (const float alpha : {0.1f, 0.5f}) {
            for (const float cos_o : {0.9f, 0.3f}) {
                for (const float eta : {1.5f, 1.0f / 1.5f}) {
                    all.push_back({type, alpha, cos_o, eta});
                }
            }
        }
    }
    return all;
}
} // namespace

TEST_CASE("rough dielectric sampling follows its pdf over the sphere (chi-square)",
          "[bsdf][sampling]") {
    const std::vector<GlassConfig> all = glass_configs();
    for (const GlassConfig& config : all) {
        double mass = 0.0;
        const auto result =
            sampling_chi_square(rough_glass(config.type, config.alpha, config.eta),
                                outgoing(config.cos_o), true, int(all.size()), mass);
        INFO("distribution " << (config.type == pt::Microfacet::ggx ? "ggx" : "beckmann")
                             << ", alpha " << config.alpha << ", cos_o " << config.cos_o << ", eta "
                             << config.eta << ", pdf mass " << mass << ", p = " << result.p_value
                             << " " << result.reason);
        CHECK(mass <= 1.0 + 2e-3);
        CHECK(result.passed);
    }
}

TEST_CASE("rough dielectric: weights are eval |cos| / pdf, energy is kept but for masking",
          "[bsdf][energy]") {
    for (const GlassConfig& config : glass_configs()) {
        const pt::Bsdf bsdf = rough_glass(config.type, config.alpha, config.eta);
        const glm::vec3 wo = outgoing(config.cos_o);
        // Radiance entering a denser medium is (1 / eta)^2 of what energy says.
        const auto [albedo, se] = albedo_of(
            bsdf, wo,
            [&](const pt::BsdfSample& s) {
                return s.weight.x * (s.wi.z < 0 ? config.eta * config.eta : 1.0f);
            },
            1e-3);
        INFO("alpha " << config.alpha << ", cos_o " << config.cos_o << ", eta " << config.eta
                      << ": albedo " << albedo << " +- " << se);
        CHECK(albedo <= 1.0 + 3 * se);
        if (config.alpha <= 0.1f && config.cos_o > 0.5f) {
            CHECK(albedo > 0.97); // smooth, near normal incidence: almost nothing lost
        }
        CHECK(albedo > 0.5);
    }
    // Snell's direction through the macro surface has density; the mirror image of wo below
    // the surface none, since no microfacet refracts wo there.
    const pt::Bsdf glass = rough_glass(pt::Microfacet::ggx, 0.3f, 1.5f);
    const glm::vec3 wo = outgoing(0.5f);
    const float sin_t = wo.x / 1.5f;
    const glm::vec3 snell(-sin_t, 0.0f, -std::sqrt(1.0f - sin_t * sin_t));
    CHECK(glass.pdf(wo, snell) > 0.0f);
    CHECK(glass.eval(wo, snell).x > 0.0f);
    CHECK(glass.pdf(wo, glm::vec3(wo.x, wo.y, -wo.z)) == 0.0f);
    CHECK(glass.transmits());
    CHECK_FALSE(glass.delta());
}

TEST_CASE("a smooth conductor mirrors with its Fresnel term; a thin pane reflects 2R / (1 + R)",
          "[bsdf]") {
    pt::Bsdf mirror;
    mirror.kind = pt::BsdfKind::smooth_conductor;
    mirror.reflectance = pt::Colour(0.5f, 1.0f, 1.0f);
    const std::optional<pt::NamedConductor> gold = pt::named_conductor("Au");
    REQUIRE(gold);
    mirror.eta = gold->eta;
    mirror.k = gold->k;
    const glm::vec3 wo = outgoing(0.6f);
    pt::BsdfSample s{};
    REQUIRE(mirror.sample(wo, 0.3f, {0.2f, 0.7f}, s));
    CHECK(s.wi == glm::vec3(-wo.x, -wo.y, wo.z));
    const pt::Colour f = pt::fresnel_conductor(0.6f, gold->eta, gold->k);
    CHECK(s.weight == mirror.reflectance * f);
    CHECK(mirror.delta());
    CHECK(mirror.eval(wo, s.wi) == pt::Colour(0.0f));
    // Gold is gold: red and green reflect, blue much less.
    const pt::Colour f0 = pt::fresnel_conductor(1.0f, gold->eta, gold->k);
    CHECK(f0.r > 0.9f);
    CHECK(f0.g > 0.7f);
    CHECK(f0.b < 0.45f);
    CHECK(pt::fresnel_conductor(0.3f, pt::named_conductor("none")->eta,
                                pt::named_conductor("none")->k) == pt::Colour(1.0f));
    CHECK_FALSE(pt::named_conductor("Unobtainium"));
    CHECK(*pt::named_ior("bk7") == 1.5046f);
    CHECK(*pt::named_ior("acrylic glass") == 1.49f);
    CHECK_FALSE(pt::named_ior("glass"));

    pt::Bsdf pane;
    pane.kind = pt::BsdfKind::thin_dielectric;
    pane.eta = pt::Colour(1.5f);
    float cos_t = 0.0f;
    const float r = pt::fresnel_dielectric(0.6f, 1.5f, cos_t);
    const float reflected = 2 * r / (1 + r);
    REQUIRE(pane.sample(wo, reflected * 0.99f, {0.5f, 0.5f}, s));
    CHECK(s.wi == glm::vec3(-wo.x, -wo.y, wo.z));
    CHECK(s.pdf == Approx(reflected));
    REQUIRE(pane.sample(wo, reflected * 1.01f, {0.5f, 0.5f}, s));
    CHECK(s.wi == -wo); // straight through: both faces are parallel
    CHECK(s.pdf == Approx(1 - reflected));
    CHECK(s.weight == pt::Colour(1.0f));
}

namespace {
/// Mitsuba's plastic defaults but the base: polypropylene (1.49) in air.
pt::Bsdf plastic(bool rough, pt::Colour base, float alpha = 0.3f, bool nonlinear = false,
                 pt::Microfacet type = pt::Microfacet::beckmann) {
    static std::vector<std::unique_ptr<pt::CoatTable>> tables; // outlive the Bsdfs
    pt::Bsdf b;
    b.kind = rough ? pt::BsdfKind::rough_plastic : pt::BsdfKind::plastic;
    b.reflectance = base;
    b.microfacet = {type, alpha};
    b.eta = pt::Colour(1.49f / 1.000277f);
    b.nonlinear = nonlinear;
    tables.push_back(
        std::make_unique<pt::CoatTable>(pt::CoatTable::make(b.eta.x, b.microfacet, !rough)));
    b.coat = tables.back().get();
    return b;
}

} // namespace

TEST_CASE("plastic sampling follows its pdf, the coat's delta lobe beside it (chi-square)",
          "[bsdf][sampling]") {
    struct Case {
        std::string name;
        pt::Bsdf bsdf;
        float cos_o;
    };
    std::vector<Case> all;
    for (const float cos_o : {0.9f, 0.4f}) {
        all.push_back({"smooth", plastic(false, pt::Colour(0.6f)), cos_o});
        for (const pt::Microfacet type : {pt::Microfacet::ggx, pt::Microfacet::beckmann}) {
            for (const float alpha : {0.1f, 0.5f}) {
                all.push_back({"rough " + std::to_string(alpha),
                               plastic(true, pt::Colour(0.6f), alpha, false, type), cos_o});
            }
        }
    }
    for (const Case& c : all) {
        double mass = 0.0;
        const auto result =
            sampling_chi_square(c.bsdf, outgoing(c.cos_o), false, int(all.size()), mass);
        INFO(c.name << ", cos_o " << c.cos_o << ", pdf mass " << mass << ", p = " << result.p_value
                    << " " << result.reason);
        CHECK(mass <= 1.0 + 1e-3);
        CHECK(result.passed);
    }
}

TEST_CASE("white furnace: a white plastic under a smooth coat reflects all, a rough one at most",
          "[bsdf][energy]") {
    for (const float cos_o : {0.95f, 0.6f, 0.2f}) {
        const glm::vec3 wo = outgoing(cos_o);
        // Smooth: the coat's reflectance and transmittance add to 1 both ways, and a white
        // base returns all it receives, so everything comes back out.
        for (const bool nonlinear : {false, true}) {
            const auto [white, se] =
                albedo_of(plastic(false, pt::Colour(1.0f), 0.0f, nonlinear), wo);
            INFO("smooth, cos_o " << cos_o << ": " << white << " +- " << se);
            CHECK(std::abs(white - 1.0) < std::max(3 * se, 5e-3));
        }
        const pt::Bsdf grey_plastic = plastic(false, pt::Colour(0.5f));
        const auto [grey, grey_se] = albedo_of(grey_plastic, wo);
        CHECK(grey < 0.75);
        // The coat's and the base's albedos, as the guide's bounce term takes them, add up to
        // what sampling finds.
        CHECK(pt::max_component(grey_plastic.base_albedo(wo) + grey_plastic.coat_reflectance(wo)) ==
              Approx(grey).margin(3 * grey_se + 2e-3));
        // Nonlinear: the base's colour takes part in every internal bounce, so a grey base
        // returns more than linearly, and never more than white.
        const auto [saturated, saturated_se] =
            albedo_of(plastic(false, pt::Colour(0.5f), 0.0f, true), wo);
        CHECK(saturated < grey);
        for (const float alpha : {0.1f, 0.5f}) {
            const auto [rough, rough_se] = albedo_of(plastic(true, pt::Colour(1.0f), alpha), wo);
            INFO("rough " << alpha << ", cos_o " << cos_o << ": " << rough << " +- " << rough_se);
            CHECK(rough <= 1.0 + 3 * rough_se + 5e-3);
            // What the rough coat's single-scattering model loses to masking, on the way in
            // and out: 1% at alpha 0.1, a fifth at 0.5.
            CHECK(rough > (alpha < 0.2f ? 0.98 : 0.75));
        }
    }
}
