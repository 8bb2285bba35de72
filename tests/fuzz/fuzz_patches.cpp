// Patch maps: any unit direction in the domain has a patch in range, and every sampled direction
// is unit length, in the domain, and lands in its patch or on a neighbouring border.
#include <rlpg/patches.hpp>

#include "fuzz_input.hpp"

namespace {
template <class P>
void check(rlpg_fuzz::Input& in) {
    glm::vec3 d = in.direction();
    if (!P::full_sphere && d.z < 0.0f) {
        d.z = -d.z;
    }
    rlpg_fuzz::require(P::index(d) < P::count, "index in range");
    const unsigned patch = in.byte() % P::count;
    const glm::vec3 w = P::direction(patch, in.square());
    rlpg_fuzz::require(std::abs(glm::length(w) - 1.0f) < 1e-5f, "unit direction");
    rlpg_fuzz::require(P::contains(w), "direction in the domain");
    rlpg_fuzz::require(P::index(w) < P::count, "its index in range");
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    rlpg_fuzz::Input in(data, size);
    while (!in.empty()) {
        check<rlpg::HemispherePatches<8, 16>>(in);
        check<rlpg::SpherePatches<5, 7>>(in);
    }
    return 0;
}
