// rlpg-minimal: renders the minimal tracer's room with cosine sampling alone and with the guide
// mixed in, for the same number of samples, and prints each one's mean, time and its distance
// from the other's mean. Usage: rlpg-minimal [spp] [width] [height]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "minimal.hpp"

namespace {
double mean(const minimal::Image& image) {
    double sum = 0;
    for (const minimal::Vec& p : image.pixels) {
        sum += (p.r + p.g + p.b) / 3.0;
    }
    return sum / double(image.pixels.size());
}

/// A binary PPM, gamma 2.2 and clamped: enough to look at.
void write_ppm(const minimal::Image& image, const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    out << "P6\n" << image.width << ' ' << image.height << "\n255\n";
    for (const minimal::Vec& p : image.pixels) {
        for (int c = 0; c < 3; ++c) {
            const float v = std::pow(std::min(std::max(p[c], 0.0f), 1.0f), 1 / 2.2f);
            out.put(char(int(v * 255 + 0.5f)));
        }
    }
}
} // namespace

int main(int argc, char** argv) {
    const int spp = argc > 1 ? std::atoi(argv[1]) : 64;
    const int width = argc > 2 ? std::atoi(argv[2]) : 160;
    const int height = argc > 3 ? std::atoi(argv[3]) : 120;
    if (spp < 1 || width < 1 || height < 1) {
        std::fprintf(stderr, "usage: rlpg-minimal [spp >= 1] [width >= 1] [height >= 1]\n");
        return 1;
    }
    const minimal::Scene scene = minimal::room();
    for (const bool guided : {false, true}) {
        const auto start = std::chrono::steady_clock::now();
        minimal::Guide guide = minimal::make_guide(scene);
        const minimal::Image image =
            minimal::render(scene, width, height, spp, guided ? &guide : nullptr);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const char* name = guided ? "guided" : "cosine";
        std::printf("%-6s %d spp in %.2f s, mean %.5f\n", name, spp, seconds, mean(image));
        write_ppm(image, std::string("minimal-") + name + ".ppm");
    }
    return 0;
}
