// Runs the integration snippet of docs/integration.md against a tiny analytic "renderer": a
// floor under a sky that is bright only in a small cone. The snippet must compile as written
// and learn: afterwards the guide samples the bright cone several times more often than
// uniformly.
#include <rlpg/rlpg.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace renderer {
struct Hit {
    glm::vec3 position;
    glm::vec3 normal;
    float albedo;
};
const glm::vec3 sun = glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f));
/// A ray from the floor either escapes to the sky (radiance 20 inside the sun's cone, else 0)
/// or, if it goes below the horizon, hits nothing.
inline float sky(const glm::vec3& direction) {
    return glm::dot(direction, sun) > 0.95f ? 20.0f : 0.0f;
}
} // namespace renderer

#include "integration_snippet.inc"

int main() {
    std::vector<rlpg::StatePoint> states =
        rlpg::points_on_mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {0, 1, 2, 0, 2, 3}, 16);
    rlpg::Guide<> guide(states);
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    for (int pass = 0; pass < 8; ++pass) {
        for (int i = 0; i < 20000; ++i) {
            const renderer::Hit hit{{uniform(rng), uniform(rng), 0.0f}, {0, 0, 1}, 0.5f};
            shade(guide, hit, glm::vec2(uniform(rng), uniform(rng)));
        }
        guide.refresh();
    }
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0, 0, 1));
    const float towards_sun =
        guide.pdf(guide.lookup({0.5f, 0.5f, 0.0f}, frame.n), frame, renderer::sun);
    std::printf("pdf towards the sun %.2f (uniform %.2f)\n", towards_sun, 1.0 / (2 * 3.14159));
    return guide.validate() && towards_sun > 1.0f ? 0 : 1;
}
