// Cdf over arbitrary weights (any float bits) and any u: indices in range, probabilities that
// match, sum to exactly one, keep every entry with weight (and no other, without a floor) and
// are positive for every drawn index.
#include <rlpg/sampler.hpp>

#include "fuzz_input.hpp"

namespace {
template <unsigned N>
void check(rlpg_fuzz::Input& in) {
    float weights[N];
    for (float& w : weights) {
        w = in.raw_float();
    }
    const float floor = in.unit();
    rlpg::Cdf<N> cdf;
    const bool learned = cdf.build(weights, floor);
    rlpg_fuzz::require(cdf.valid(), "the counts describe a distribution");
    double total = 0.0;
    for (unsigned k = 0; k < N; ++k) {
        const float p = cdf.probability(k);
        rlpg_fuzz::require(p >= 0.0f && p <= 1.0f, "probability in [0, 1]");
        if (floor > 0.0f || !learned) {
            rlpg_fuzz::require(p > 0.0f, "the floor keeps every entry positive");
        } else {
            rlpg_fuzz::require((p > 0.0f) == (weights[k] > 0.0f), "mass where the weight is");
        }
        total += p;
    }
    rlpg_fuzz::require(total == 1.0, "probabilities sum to exactly one");
    for (int i = 0; i < 8; ++i) {
        const rlpg::DiscreteSample s = cdf.sample(in.raw_float());
        rlpg_fuzz::require(s.index < N, "index in range");
        rlpg_fuzz::require(s.probability > 0.0f, "a drawn entry has positive probability");
        rlpg_fuzz::require(s.probability == cdf.probability(s.index), "probability matches");
        rlpg_fuzz::require(s.remapped >= 0.0f && s.remapped < 1.0f, "remapped u in [0, 1)");
    }
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    rlpg_fuzz::Input in(data, size);
    if (in.byte() % 2) {
        check<128>(in);
    } else {
        check<13>(in);
    }
    return 0;
}
