// Runs the integration snippet of docs/integration.md against a tiny analytic "renderer": a
// floor under a sky that is bright only in a small cone (the sun), half of it roofed over by a
// ceiling, so that paths bounce between floor and ceiling before they escape. The snippet must
// compile as written and learn: afterwards the guide samples the sun from the open floor
// several times more often than uniformly, and the ceiling's underside has learned too.
#include <rlpg/rlpg.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <vector>

namespace renderer {
constexpr float pi = 3.14159265f;
constexpr int max_depth = 8;

struct Ray {
    glm::vec3 origin;
    glm::vec3 direction;
};
struct Hit {
    glm::vec3 position;
    glm::vec3 normal; ///< facing the ray's side
    float albedo;
    float emitted;
};

class Random {
  public:
    explicit Random(unsigned seed) : engine_(seed) {}
    float uniform() { return std::uniform_real_distribution<float>(0.0f, 0.999999f)(engine_); }
    glm::vec2 uniform2() {
        const float u = uniform();
        return {u, uniform()};
    }

  private:
    std::mt19937 engine_;
};

const glm::vec3 sun = glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f));
/// Radiance 20 inside the sun's cone, else 0.
inline float sky(const glm::vec3& direction) {
    return glm::dot(direction, sun) > 0.95f ? 20.0f : 0.0f;
}

/// The floor z = 0 over [0, 1]^2, and a ceiling z = 1 over x in [0, 0.5]; both diffuse, both
/// seen from either side.
inline std::optional<Hit> intersect(const Ray& ray) {
    std::optional<Hit> nearest;
    float best = 1e30f;
    for (const float height : {0.0f, 1.0f}) {
        if (ray.direction.z == 0.0f) {
            continue;
        }
        const float t = (height - ray.origin.z) / ray.direction.z;
        const glm::vec3 p = ray.origin + t * ray.direction;
        const float x_end = height == 0.0f ? 1.0f : 0.5f;
        if (t > 1e-5f && t < best && p.x >= 0.0f && p.x <= x_end && p.y >= 0.0f && p.y <= 1.0f) {
            best = t;
            const glm::vec3 up(0, 0, 1);
            nearest = Hit{p, ray.direction.z < 0.0f ? up : -up, 0.5f, 0.0f};
        }
    }
    return nearest;
}

/// Cosine-weighted direction about the normal, as a renderer's diffuse BSDF samples.
inline rlpg::BsdfDirection cosine_sample(const glm::vec3& normal, Random& random) {
    const glm::vec2 u = random.uniform2();
    const float r = std::sqrt(u.x);
    const glm::vec3 local(r * std::cos(2 * pi * u.y), r * std::sin(2 * pi * u.y),
                          std::sqrt(1 - u.x));
    return {rlpg::Frame<float>::from_normal(normal).to_world(local), local.z / pi};
}
} // namespace renderer

#include "integration_snippet.inc"

int main() {
    const std::vector<glm::vec3> corners{{0, 0, 0}, {1, 0, 0},    {1, 1, 0},    {0, 1, 0},
                                         {0, 0, 1}, {0.5f, 0, 1}, {0.5f, 1, 1}, {0, 1, 1}};
    rlpg::Guide<> guide(
        rlpg::both_sides(rlpg::points_on_mesh(corners, {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7}, 64)));
    renderer::Random random(1);
    for (int pass = 0; pass < 8; ++pass) {
        for (int i = 0; i < 20000; ++i) { // camera rays from above, down onto the floor
            const glm::vec3 target(random.uniform(), random.uniform(), 0.0f);
            const glm::vec3 eye(0.5f, 0.5f, 0.9f);
            trace_path(guide, {eye, glm::normalize(target - eye)}, random);
        }
        guide.refresh();
    }
    const glm::vec3 up(0, 0, 1);
    const float towards_sun = guide.vertex({0.75f, 0.5f, 0.0f}, up).pdf(renderer::sun);
    const rlpg::StateId ceiling = rlpg::states(guide).lookup({0.25f, 0.5f, 1.0f}, -up);
    std::uint64_t ceiling_visits = 0;
    for (unsigned k = 0; k < rlpg::Guide<>::patch_count; ++k) {
        ceiling_visits += rlpg::states(guide).table().visits(ceiling, k);
    }
    std::printf("pdf towards the sun %.2f (uniform %.2f), ceiling updates %llu\n", towards_sun,
                1.0 / (2 * renderer::pi), static_cast<unsigned long long>(ceiling_visits));
    return guide.validate() && towards_sun > 1.0f && ceiling_visits > 0 ? 0 : 1;
}
