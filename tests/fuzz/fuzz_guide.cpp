// The guide under any call order: lookups, samples, pdfs, updates with any float as target,
// refreshes. After every call the table is finite and non-negative, samples lie above the
// surface with a positive pdf that pdf() confirms.
#include <rlpg/guide.hpp>

#include "fuzz_input.hpp"

namespace {
rlpg::Guide<rlpg::HemispherePatches<4, 8>>& guide() {
    // Two walls meeting at a corner, states on both sides.
    static rlpg::Guide<rlpg::HemispherePatches<4, 8>> instance(rlpg::both_sides(
        rlpg::points_on_mesh({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {0, 1, 1}},
                             {0, 1, 2, 0, 2, 3, 0, 3, 5, 0, 5, 4}, 24)));
    return instance;
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    auto& g = guide();
    rlpg_fuzz::Input in(data, size);
    for (int step = 0; step < 64 && !in.empty(); ++step) {
        const glm::vec3 position(2.0f * in.unit() - 0.5f, 2.0f * in.unit() - 0.5f,
                                 2.0f * in.unit() - 0.5f);
        const glm::vec3 normal = in.direction();
        const rlpg::StateId state = rlpg::states(g).lookup(position, normal);
        rlpg_fuzz::require(state < rlpg::states(g).index().size(), "state in range");
        switch (in.byte() % 4) {
        case 0: {
            const rlpg::DirectionSample s = rlpg::states(g).sample(state, normal, in.square());
            rlpg_fuzz::require(std::abs(glm::length(s.direction) - 1.0f) < 1e-4f, "unit sample");
            rlpg_fuzz::require(glm::dot(s.direction, normal) >= -1e-5f, "sample above surface");
            rlpg_fuzz::require(std::isfinite(s.pdf) && s.pdf > 0.0f, "positive finite pdf");
            rlpg_fuzz::require(rlpg::states(g).pdf(state, normal, s.direction) > 0.0f,
                               "pdf() agrees it is possible");
            break;
        }
        case 1: {
            const float p = rlpg::states(g).pdf(state, normal, in.direction());
            rlpg_fuzz::require(std::isfinite(p) && p >= 0.0f, "pdf finite and >= 0");
            break;
        }
        case 2: {
            const glm::vec3 w = in.direction();
            rlpg::states(g).prefetch(state);
            rlpg::states(g).prefetch_update(state, normal, w);
            const unsigned patch = rlpg::states(g).patch(state, normal, w);
            if (in.byte() % 2) {
                rlpg::states(g).update(state, patch, in.raw_float());
            } else { // colour: any channel NaN, infinite or negative must be refused
                const float r = in.raw_float();
                const float gr = in.raw_float();
                rlpg::states(g).update(state, patch, glm::vec3(r, gr, in.raw_float()));
            }
            break;
        }
        default:
            g.refresh();
            rlpg_fuzz::require(std::isfinite(rlpg::states(g).reflected(state, in.unit())),
                               "finite bounce");
            break;
        }
    }
    rlpg_fuzz::require(g.validate(), "table finite and non-negative, snapshots valid");
    return 0;
}
