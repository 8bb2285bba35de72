#include <rlpg/rlpg.hpp>

#include <cstdio>

// Teaches one state that light comes from above and not from the side, and checks that the
// guide now samples up more often than sideways.
int main() {
    rlpg::Guide<> guide(rlpg::points_in_box(glm::vec3(0.0f), glm::vec3(1.0f), 64));
    const auto by_state = rlpg::states(guide);
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.0f));
    const rlpg::StateId state = by_state.lookup(glm::vec3(0.5f), frame.n);
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    const glm::vec3 side(1.0f, 0.0f, 0.0f);
    for (int i = 0; i < 10; ++i) {
        by_state.update(state, frame.n, up, 1.0f);
        by_state.update(state, frame.n, side, 0.0f);
    }
    guide.refresh();
    const float towards_light = by_state.pdf(state, frame.n, up);
    const float towards_dark = by_state.pdf(state, frame.n, side);
    std::printf("rlpg %d.%d.%d: pdf up %.3f, sideways %.3f\n", rlpg::version_major,
                rlpg::version_minor, rlpg::version_patch, towards_light, towards_dark);
    return towards_light > 2.0f * towards_dark ? 0 : 1;
}
