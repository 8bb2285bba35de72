// rlpg-minimal: renders the minimal tracer's room with cosine sampling alone and with the guide
// mixed in, twice each for the same time, and prints the relative mean squared error of one
// render of each, measured without a reference: both are unbiased, so two independent renders
// differ by twice the variance. Usage: rlpg-minimal [seconds per render] [width] [height]
#include <cstdio>
#include <cstdlib>

#include "minimal.hpp"

namespace {
double grey(const minimal::Image& image, std::size_t i) {
    const minimal::Vec& p = image.pixels[i];
    return (p.r + p.g + p.b) / 3.0;
}
} // namespace

int main(int argc, char** argv) {
    const double seconds = argc > 1 ? std::atof(argv[1]) : 5;
    const int width = argc > 2 ? std::atoi(argv[2]) : 160;
    const int height = argc > 3 ? std::atoi(argv[3]) : 120;
    if (!(seconds > 0) || width < 1 || height < 1) {
        std::fprintf(stderr, "usage: rlpg-minimal [seconds > 0] [width >= 1] [height >= 1]\n");
        return 1;
    }
    const minimal::Scene scene = minimal::room();
    minimal::Image renders[2][2]; // [guided][seed], in turns: a machine that slows slows both
    for (int seed = 0; seed < 2; ++seed) {
        for (const bool guided : {false, true}) {
            rlpg::Guide<> guide = minimal::make_guide(scene);
            renders[guided][seed] = minimal::render(scene, width, height, 0,
                                                    guided ? &guide : nullptr, seed + 1, seconds);
        }
    }
    const std::size_t pixels = renders[0][0].pixels.size();
    double error[2] = {0, 0};
    for (std::size_t i = 0; i < pixels; ++i) {
        double value = 0; // from all four renders, so that neither technique's noise favours it
        for (const minimal::Image(&pair)[2] : renders) {
            value += (grey(pair[0], i) + grey(pair[1], i)) / 4;
        }
        for (int guided = 0; guided < 2; ++guided) {
            const double d = grey(renders[guided][0], i) - grey(renders[guided][1], i);
            error[guided] += d * d / 2 / (value * value + 0.01) / double(pixels);
        }
    }
    for (int guided = 0; guided < 2; ++guided) {
        std::printf("%s: %.1f s a render, %d and %d spp, relMSE %.4f\n",
                    guided ? "guided" : "cosine", seconds, renders[guided][0].spp,
                    renders[guided][1].spp, error[guided]);
    }
    std::printf("guided / cosine at equal time: relMSE %.2fx\n", error[1] / error[0]);
    return 0;
}
