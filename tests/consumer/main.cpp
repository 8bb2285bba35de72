#include <rlpg/rlpg.hpp>

#include <cstdio>

// Learns one direction of one state and checks that the guide now samples it more often.
int main() {
    rlpg::Guide<> guide(rlpg::points_in_box(glm::vec3(0.0f), glm::vec3(1.0f), 64));
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.0f));
    const rlpg::StateId state = guide.lookup(glm::vec3(0.5f), frame.n);
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    guide.update(state, frame, up, 1.0f);
    guide.refresh();
    const float learned = guide.pdf(state, frame, up);
    std::printf("rlpg %d.%d.%d: pdf towards the learned direction %.2f (uniform 0.16)\n",
                rlpg::version_major, rlpg::version_minor, rlpg::version_patch, learned);
    return learned > 1.0f ? 0 : 1;
}
