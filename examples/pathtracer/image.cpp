#include "image.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <stb/stb_image_write.h>
#include <tinyexr.h>

namespace pt {
namespace {

bool ends_with(const std::string& s, const std::string& tail) {
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

void save_pfm(const Image& image, const std::string& path) {
    std::ofstream out(path, std::ios::binary);
    out << "PF\n" << image.width << " " << image.height << "\n-1\n"; // -1: little endian
    for (int y = image.height - 1; y >= 0; --y) { // PFM stores the bottom row first
        out.write(reinterpret_cast<const char*>(&image.at(0, y)),
                  std::streamsize(sizeof(Colour)) * image.width);
    }
    if (!out) {
        throw std::runtime_error("cannot write " + path);
    }
}

Image load_pfm(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string magic;
    int width = 0;
    int height = 0;
    float scale = 0.0f;
    if (!(in >> magic >> width >> height >> scale) || magic != "PF" || width <= 0 || height <= 0 ||
        scale >= 0.0f) {
        throw std::runtime_error(path + ": not a little-endian RGB PFM file");
    }
    in.get();
    const auto header = std::uint64_t(in.tellg());
    in.seekg(0, std::ios::end);
    const auto size = std::uint64_t(in.tellg());
    in.seekg(std::streamoff(header));
    const std::uint64_t needed = std::uint64_t(width) * std::uint64_t(height) * sizeof(Colour);
    if (size - header < needed) {
        throw std::runtime_error(path + ": truncated PFM file: its header says " +
                                 std::to_string(width) + "x" + std::to_string(height) +
                                 " pixels, " + std::to_string(needed) + " bytes, but " +
                                 std::to_string(size - header) + " follow it");
    }
    Image image(width, height);
    for (int y = height - 1; y >= 0; --y) {
        in.read(reinterpret_cast<char*>(&image.at(0, y)), std::streamsize(sizeof(Colour)) * width);
    }
    if (!in) {
        throw std::runtime_error(path + ": truncated PFM file");
    }
    return image;
}

float to_srgb(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

} // namespace

Colour Image::mean() const {
    glm::dvec3 sum(0.0);
    for (const Colour& c : pixels) {
        sum += glm::dvec3(c);
    }
    return Colour(sum / double(std::max<std::size_t>(1, pixels.size())));
}

void save_hdr(const Image& image, const std::string& path) {
    if (ends_with(path, ".pfm")) {
        save_pfm(image, path);
        return;
    }
    if (!ends_with(path, ".exr")) {
        throw std::runtime_error(path + ": HDR output must end in .exr or .pfm");
    }
    const char* error = nullptr;
    if (SaveEXR(&image.pixels[0].x, image.width, image.height, 3, 1, path.c_str(), &error) !=
        TINYEXR_SUCCESS) {
        const std::string message = error ? error : "unknown error";
        FreeEXRErrorMessage(error);
        throw std::runtime_error("cannot write " + path + ": " + message);
    }
}

Image load_hdr(const std::string& path) {
    if (ends_with(path, ".pfm")) {
        return load_pfm(path);
    }
    float* rgba = nullptr;
    int width = 0;
    int height = 0;
    const char* error = nullptr;
    if (LoadEXR(&rgba, &width, &height, path.c_str(), &error) != TINYEXR_SUCCESS) {
        const std::string message = error ? error : "unknown error";
        FreeEXRErrorMessage(error);
        throw std::runtime_error("cannot read " + path + ": " + message);
    }
    const std::unique_ptr<float, decltype(&std::free)> owner(rgba, &std::free);
    Image image(width, height);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        image.pixels[i] = Colour(rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2]);
    }
    return image;
}

Image load_reference(const std::string& path) {
    Image reference = load_hdr(path);
    const auto unusable = std::count_if(reference.pixels.begin(), reference.pixels.end(),
                                        [](const Colour& c) { return !finite_non_negative(c); });
    if (unusable > 0) {
        throw std::runtime_error(path + ": " + std::to_string(unusable) + " of " +
                                 std::to_string(reference.pixels.size()) +
                                 " pixels are negative or not finite: a reference is radiance, "
                                 "finite and at least 0");
    }
    return reference;
}

void save_png(const Image& image, const std::string& path, float exposure) {
    std::vector<std::uint8_t> bytes(image.pixels.size() * 3);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            bytes[3 * i + std::size_t(c)] =
                std::uint8_t(std::lround(255.0f * to_srgb(exposure * image.pixels[i][c])));
        }
    }
    if (!stbi_write_png(path.c_str(), image.width, image.height, 3, bytes.data(),
                        image.width * 3)) {
        throw std::runtime_error("cannot write " + path);
    }
}

Image side_by_side(const std::vector<Image>& images) {
    int width = 0;
    int height = 0;
    for (const Image& image : images) {
        width += image.width;
        height = std::max(height, image.height);
    }
    Image out(width, height);
    int x0 = 0;
    for (const Image& image : images) {
        for (int y = 0; y < image.height; ++y) {
            for (int x = 0; x < image.width; ++x) {
                out.at(x0 + x, y) = image.at(x, y);
            }
        }
        x0 += image.width;
    }
    return out;
}

ErrorMetrics compare(const Image& image, const Image& reference) {
    if (image.width != reference.width || image.height != reference.height) {
        std::ostringstream message;
        message << "image is " << image.width << "x" << image.height << " but the reference is "
                << reference.width << "x" << reference.height;
        throw std::invalid_argument(message.str());
    }
    double relmse = 0.0;
    double squared = 0.0;
    double mape = 0.0;
    std::vector<double> per_pixel(image.pixels.size());
    for (std::size_t i = 0; i < image.pixels.size(); ++i) {
        double pixel = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double x = image.pixels[i][c];
            const double r = reference.pixels[i][c];
            pixel += (x - r) * (x - r) / (r * r + 0.01);
            squared += (x - r) * (x - r);
            mape += std::abs(x - r) / (r + 0.01);
        }
        relmse += pixel;
        per_pixel[i] = pixel;
    }
    const std::size_t kept = per_pixel.size() - per_pixel.size() / 1000;
    if (kept == 0) {
        return {0.0, 0.0, 0.0, 0.0};
    }
    std::nth_element(per_pixel.begin(), per_pixel.begin() + std::ptrdiff_t(kept - 1),
                     per_pixel.end());
    double trimmed = 0.0;
    for (std::size_t i = 0; i < kept; ++i) {
        trimmed += per_pixel[i];
    }
    const double n = 3.0 * double(image.pixels.size());
    return {relmse / n, std::sqrt(squared / n), mape / n, trimmed / (3.0 * double(kept))};
}

} // namespace pt
