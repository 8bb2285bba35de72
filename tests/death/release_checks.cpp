// What a release build does with input asserting builds refuse: RLPG_ASSERT compiled out, as
// NDEBUG leaves it. A normal or direction off unit length is renormalised, no direction at
// all falls in no patch: nothing is mis-binned silently. Exits non-zero, naming the check,
// on a failure.
#define RLPG_ASSERT(condition, message) static_cast<void>(0)
#include <rlpg/guide.hpp>

#include <cstdio>
#include <limits>

namespace {
int failures = 0;
void check(bool ok, const char* what) {
    if (!ok) {
        std::fprintf(stderr, "release_checks: %s\n", what);
        ++failures;
    }
}
} // namespace

int main() {
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    rlpg::Guide<> guide({{glm::vec3(0.0f), up}});
    for (unsigned k = 0; k < rlpg::Guide<>::patch_count; ++k) {
        rlpg::states(guide).update(0, k, 1.0f + float(k)); // a row whose patches differ
    }
    guide.refresh();
    const glm::vec3 w = glm::normalize(glm::vec3(0.3f, -0.4f, 0.5f));
    const unsigned patch = rlpg::states(guide).patch(0, up, w);
    check(patch != rlpg::Guide<>::no_patch, "a unit direction has a patch");
    check(rlpg::states(guide).patch(0, up, 3.0f * w) == patch, "a long direction is renormalised");
    check(rlpg::states(guide).patch(0, up, 0.2f * w) == patch, "a short direction is renormalised");
    check(rlpg::states(guide).patch(0, up, glm::vec3(0.0f)) == rlpg::Guide<>::no_patch,
          "no direction, no patch");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    check(rlpg::states(guide).patch(0, up, glm::vec3(nan, 0.0f, 1.0f)) == rlpg::Guide<>::no_patch,
          "a NaN direction, no patch");
    check(rlpg::states(guide).pdf(0, 2.0f * up, w) == rlpg::states(guide).pdf(0, up, w),
          "a long normal is renormalised");
    const rlpg::Guide<>::Vertex v = guide.vertex(glm::vec3(0.0f), 0.5f * up);
    check(v.frame().n == up, "a vertex's short normal is renormalised");
    check(v.pdf(w) == rlpg::states(guide).pdf(0, up, w), "and samples as the unit normal does");
    return failures == 0 ? 0 : 1;
}
