#include "support.hpp"

#include <rlpg/guide.hpp>

#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace {
constexpr float pi = 3.14159265358979f;
using Patches = rlpg::HemispherePatches<8, 16>;
using Guide = rlpg::Guide<Patches>;
using Fine = Guide::Fine;
/// Bins of exactly one fine patch each: Fine::side times the patches along each coordinate.
using Cells = rlpg::HemispherePatches<8 * Fine::side, 16 * Fine::side>;

glm::vec3 from_angles(float z, float phi) {
    const float r = std::sqrt(1 - z * z);
    return {r * std::cos(phi), r * std::sin(phi), z};
}

/// Radiance 100 from a cone of half-angle 0.02 rad around a local axis: a source of 1/40 of
/// a patch's solid angle, a fine patch or two.
struct SmallLight {
    static constexpr float half_angle = 0.02f;
    glm::vec3 axis;
    float operator()(const glm::vec3& local) const {
        return glm::dot(local, axis) > std::cos(half_angle) ? 100.0f : 0.0f;
    }
};

/// One state on a floor, taught on its own samples (as a renderer teaches it), refined after
/// every few thousand: splitting needs the visits only sampling brings.
struct Taught {
    rlpg_test::Random random;
    Guide guide;
    rlpg::StateId state = 0;
    rlpg::Frame<float> frame;

    Taught(std::uint64_t seed, const rlpg::GuideSettings& settings = {})
        : random(seed), guide({rlpg::StatePoint{glm::vec3(0.0f), glm::vec3(0, 0, 1)}}, settings),
          frame(rlpg::states(guide).frame(0, glm::vec3(0, 0, 1))) {}

    template <class Light>
    void teach(const Light& light, int rounds) {
        for (int round = 0; round < rounds; ++round) {
            for (int i = 0; i < 4000; ++i) {
                const rlpg::DirectionSample s = sample();
                rlpg::states(guide).update(state, s.patch, light(frame.to_local(s.direction)));
            }
            guide.refresh();
            guide.refine();
        }
    }
    [[nodiscard]] rlpg::DirectionSample sample() {
        return rlpg::states(guide).sample(state, frame.n,
                                          glm::vec2(random.uniform(), random.uniform()));
    }
    [[nodiscard]] float pdf(const glm::vec3& local) const {
        return rlpg::states(guide).pdf(state, frame.n, frame.to_world(local));
    }
};

rlpg::GuideSettings fine_everywhere() {
    rlpg::GuideSettings settings;
    settings.fine_patches.per_state = 4.0f;
    return settings;
}
} // namespace

TEST_CASE("fine ids name a patch and a fine patch in it, and map directions both ways", "[fine]") {
    for (unsigned k = 0; k < Patches::count; ++k) {
        for (unsigned j = 0; j < Fine::count; ++j) {
            const unsigned id = Fine::id(k, j);
            REQUIRE(Fine::is_fine(id));
            REQUIRE(Fine::patch_of(id) == k);
            REQUIRE(Fine::fine_of(id) == j);
        }
        CHECK_FALSE(Fine::is_fine(k));
        CHECK(Fine::patch_of(k) == k);
    }
    CHECK(Fine::patch_of(Guide::no_patch) == Guide::no_patch);
    CHECK(Fine::max_id() == Fine::id(Patches::count - 1, Fine::count - 1));
    rlpg_test::Random random(3);
    for (int i = 0; i < 100000; ++i) {
        const unsigned k = unsigned(random.uniform() * Patches::count);
        const unsigned j = unsigned(random.uniform() * Fine::count);
        // Away from the borders, where rounding may pick either side.
        const glm::vec2 u(0.01f + 0.98f * random.uniform(), 0.01f + 0.98f * random.uniform());
        const glm::vec3 local = Fine::direction(k, j, u);
        REQUIRE(std::abs(glm::length(local) - 1.0f) < 1e-5f);
        REQUIRE(Patches::index(local) == k);
        REQUIRE(Fine::locate(local) == j);
    }
}

TEST_CASE("fine patches cover equal solid angles (chi-square of uniform directions)", "[fine]") {
    // Uniform directions binned by patch and fine patch, against a uniform count per bin.
    rlpg_test::Random random(5);
    const int samples = 400000;
    std::vector<double> observed(std::size_t(Patches::count) * Fine::count, 0.0);
    for (int i = 0; i < samples; ++i) {
        const glm::vec3 local = from_angles(random.uniform(), 2 * pi * random.uniform());
        observed[Patches::index(local) * Fine::count + Fine::locate(local)] += 1;
    }
    const std::vector<double> expected(observed.size(), double(samples) / double(observed.size()));
    const auto result = rlpg_test::chi_square(observed, expected, 0.01);
    INFO("p = " << result.p_value << " " << result.reason);
    CHECK(result.passed);
}

TEST_CASE("a patch splits where a light smaller than it shines, and samples what its pdf says "
          "(chi-square on the fine patches)",
          "[fine][guide]") {
    // A light high up, one near the horizon, and two at once.
    const std::vector<std::vector<glm::vec3>> shapes = {
        {from_angles(0.83f, 1.1f)},
        {from_angles(0.07f, 4.0f)},
        {from_angles(0.55f, 0.4f), from_angles(0.3f, 3.3f)},
    };
    for (std::size_t shape = 0; shape < shapes.size(); ++shape) {
        INFO("shape " << shape);
        Taught t(11 + shape, fine_everywhere());
        const auto light = [&](const glm::vec3& local) {
            float sum = 0.0f;
            for (const glm::vec3& axis : shapes[shape]) {
                sum += SmallLight{axis}(local);
            }
            return sum;
        };
        t.teach(light, 8);
        REQUIRE(t.guide.statistics().split_patches >= shapes[shape].size());
        REQUIRE(t.guide.validate());
        const int samples = 1000000;
        std::vector<double> observed(Cells::count, 0.0);
        int borders = 0;
        for (int i = 0; i < samples; ++i) {
            const rlpg::DirectionSample s = t.sample();
            REQUIRE(s.pdf > 0.0f);
            const glm::vec3 local = t.frame.to_local(s.direction);
            REQUIRE(local.z >= -1e-6f);
            observed[Cells::index(glm::vec3(local.x, local.y, std::max(local.z, 0.0f)))] += 1;
            // The id it reports is the direction's, and so is the density, but on borders.
            const unsigned id = rlpg::states(t.guide).patch(t.state, t.frame.n, s.direction);
            if (id != s.patch) {
                ++borders;
            } else {
                REQUIRE(s.pdf == rlpg::states(t.guide).pdf(t.state, id));
            }
        }
        CHECK(borders <= samples / 1000);
        std::vector<double> expected(Cells::count);
        double integral = 0.0;
        for (unsigned cell = 0; cell < Cells::count; ++cell) {
            const float density = t.pdf(Cells::centre<float>(cell));
            expected[cell] = samples * density * Cells::solid_angle;
            integral += density * Cells::solid_angle;
        }
        CHECK(integral == Approx(1.0).epsilon(1e-4));
        const auto result = rlpg_test::chi_square(observed, expected,
                                                  rlpg_test::sidak_alpha(0.01, int(shapes.size())));
        INFO("p = " << result.p_value << " " << result.reason);
        CHECK(result.passed);
        // Aimed: at each light's centre the density is many times what its patch could give
        // if its light were spread over it, and the estimate of its irradiance is unbiased.
        for (const glm::vec3& axis : shapes[shape]) {
            const unsigned k = Patches::index(axis);
            const float patch_pdf = rlpg::states(t.guide).pdf(t.state, k);
            CHECK(t.pdf(axis) > 8.0f * patch_pdf);
        }
    }
}

TEST_CASE("split patches cut the variance of a small light's estimate, without bias",
          "[fine][guide]") {
    const SmallLight light{from_angles(0.6f, 2.0f)};
    // The irradiance of the cone: 100 times the integral of cos over it, about its axis.
    const double exact =
        100.0 * pi * std::pow(std::sin(double(SmallLight::half_angle)), 2) * light.axis.z;
    const auto estimate = [&](Taught& t) {
        double sum = 0.0;
        double sum2 = 0.0;
        const int samples = 200000;
        for (int i = 0; i < samples; ++i) {
            const rlpg::DirectionSample s = t.sample();
            const glm::vec3 local = t.frame.to_local(s.direction);
            const double f = light(local) * std::max(0.0f, local.z) / s.pdf;
            sum += f;
            sum2 += f * f;
        }
        const double mean = sum / samples;
        return std::pair(mean, std::sqrt((sum2 / samples - mean * mean) / samples));
    };
    rlpg::GuideSettings coarse_only;
    coarse_only.fine_patches.per_state = 0.0f;
    Taught coarse(21, coarse_only);
    Taught fine(21, fine_everywhere());
    coarse.teach(light, 8);
    fine.teach(light, 8);
    CHECK(coarse.guide.statistics().split_patches == 0);
    CHECK(fine.guide.statistics().split_patches >= 1);
    const auto [coarse_mean, coarse_error] = estimate(coarse);
    const auto [fine_mean, fine_error] = estimate(fine);
    CHECK(std::abs(coarse_mean - exact) < 3 * coarse_error);
    CHECK(std::abs(fine_mean - exact) < 3 * fine_error);
    CHECK(fine_error < 0.7 * coarse_error);
}

TEST_CASE("a split patch merges again when its light leaves it", "[fine][guide]") {
    rlpg::GuideSettings settings = fine_everywhere();
    settings.learning_rate = rlpg::LearningRate::fixed(0.2f); // forgets the old light fast
    Taught t(31, settings);
    const SmallLight before{from_angles(0.7f, 0.5f)};
    const SmallLight after{from_angles(0.4f, 3.5f)};
    t.teach(before, 6);
    const unsigned first = Patches::index(before.axis);
    const float split_pdf = t.pdf(before.axis);
    REQUIRE(split_pdf > 8.0f * rlpg::states(t.guide).pdf(t.state, first));
    t.teach(after, 6);
    // The old light's patch is back to one density, the new light's split.
    CHECK(t.pdf(before.axis) == rlpg::states(t.guide).pdf(t.state, first));
    CHECK(t.pdf(after.axis) >
          8.0f * rlpg::states(t.guide).pdf(t.state, Patches::index(after.axis)));
    CHECK(t.guide.validate());
}

TEST_CASE("the pool holds per_state split patches a state on average", "[fine][guide]") {
    rlpg::GuideSettings settings;
    settings.fine_patches.per_state = 0.5f;
    // Two states, one row in the pool: one split patch however many lights.
    Guide guide({rlpg::StatePoint{glm::vec3(0.0f), glm::vec3(0, 0, 1)},
                 rlpg::StatePoint{glm::vec3(1.0f, 0.0f, 0.0f), glm::vec3(0, 0, 1)}},
                settings);
    rlpg_test::Random random(41);
    const SmallLight a{from_angles(0.5f, 1.0f)};
    const SmallLight b{from_angles(0.5f, 4.0f)};
    const rlpg::Frame<float> frame = rlpg::states(guide).frame(0, glm::vec3(0, 0, 1));
    for (int round = 0; round < 8; ++round) {
        for (int i = 0; i < 8000; ++i) {
            const rlpg::StateId s = rlpg::StateId(i % 2);
            const auto d = rlpg::states(guide).sample(
                s, frame.n, glm::vec2(random.uniform(), random.uniform()));
            const glm::vec3 local = frame.to_local(d.direction);
            rlpg::states(guide).update(s, d.patch, a(local) + b(local));
        }
        guide.refresh();
        guide.refine();
        REQUIRE(guide.statistics().split_patches <= 1);
    }
    CHECK(guide.statistics().split_patches == 1);
    CHECK(guide.bytes_used() <= Guide::bytes_for(2, settings));
    CHECK_THROWS_AS(Guide({rlpg::StatePoint{}},
                          [] {
                              rlpg::GuideSettings bad;
                              bad.fine_patches.per_state = 5.0f;
                              return bad;
                          }()),
                    std::invalid_argument);
}

TEST_CASE("split patches are saved, loaded and merged", "[fine][guide][io]") {
    Taught t(51, fine_everywhere());
    const SmallLight light{from_angles(0.8f, 5.0f)};
    t.teach(light, 6);
    REQUIRE(t.guide.statistics().split_patches >= 1);
    std::stringstream file;
    t.guide.save(file);
    std::string error;
    std::optional<Guide> copy = Guide::load(file, &error);
    INFO(error);
    REQUIRE(copy);
    CHECK(copy->statistics().split_patches == t.guide.statistics().split_patches);
    const unsigned k = Patches::index(light.axis);
    for (unsigned j = 0; j < Fine::count; ++j) {
        REQUIRE(rlpg::states(*copy).pdf(t.state, Fine::id(k, j)) ==
                rlpg::states(t.guide).pdf(t.state, Fine::id(k, j)));
    }
    // Merged with itself: in the file's split patches, the same values, each visit count
    // doubled.
    CHECK(copy->merge(t.guide) == Guide::MergeStatus::merged);
    std::stringstream merged;
    copy->save(merged);
    const std::size_t rows = t.guide.statistics().split_patches;
    const std::size_t row_bytes = 8 + 8 * Fine::count;
    const std::string bytes = file.str();
    const std::string twice = merged.str();
    const std::size_t first_row = bytes.size() - rows * row_bytes;
    REQUIRE(twice.size() == bytes.size());
    std::uint64_t visits = 0;
    for (std::size_t at = first_row; at < bytes.size(); at += row_bytes) {
        CHECK(twice.compare(at, 8, bytes, at, 8) == 0); // the same state and patch
        for (unsigned j = 0; j < Fine::count; ++j) {
            const std::size_t value_at = at + 8 + 8 * j;
            std::uint32_t n1 = 0;
            std::uint32_t n2 = 0;
            std::memcpy(&n1, &bytes[value_at + 4], 4);
            std::memcpy(&n2, &twice[value_at + 4], 4);
            CHECK(twice.compare(value_at, 4, bytes, value_at, 4) == 0);
            CHECK(n2 == 2 * n1);
            visits += n1;
        }
    }
    CHECK(visits > 0);
    // A damaged file: a split patch of a state the guide does not have.
    std::string damaged_bytes = bytes;
    damaged_bytes[first_row] = 9;
    std::istringstream damaged(damaged_bytes);
    CHECK_FALSE(Guide::load(damaged, &error));
    CHECK_THAT(error, rlpg_test::contains("split patch"));
}
