#include "texture.hpp"

#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <utility>

#include <stb/stb_image.h>

namespace pt {

Colour Texture::eval(const glm::vec2& uv) const {
    const glm::vec3 mapped = to_uv * glm::vec3(uv, 1.0f);
    const float u = mapped.x - std::floor(mapped.x);
    const float v = mapped.y - std::floor(mapped.y);
    if (kind == Kind::checkerboard) {
        return (u > 0.5f) == (v > 0.5f) ? colour0 : colour1;
    }
    const float x = u * float(width) - 0.5f;
    const float y = (1.0f - v) * float(height) - 0.5f;
    const float fx = std::floor(x);
    const float fy = std::floor(y);
    const auto texel = [&](float tx, float ty) {
        const int ix = ((int(tx) % width) + width) % width;
        const int iy = ((int(ty) % height) + height) % height;
        return texels[std::size_t(iy) * std::size_t(width) + std::size_t(ix)];
    };
    const float wx = x - fx;
    const float wy = y - fy;
    return (1.0f - wy) * ((1.0f - wx) * texel(fx, fy) + wx * texel(fx + 1, fy)) +
           wy * ((1.0f - wx) * texel(fx, fy + 1) + wx * texel(fx + 1, fy + 1));
}

Texture load_bitmap(const std::string& path) {
    int width = 0;
    int height = 0;
    int channels = 0;
    const std::unique_ptr<unsigned char, void (*)(void*)> data(
        stbi_load(path.c_str(), &width, &height, &channels, 3), stbi_image_free);
    if (!data) {
        throw std::runtime_error(path + ": cannot read the image (" + stbi_failure_reason() + ")");
    }
    std::array<float, 256> linear{};
    for (int i = 0; i < 256; ++i) {
        const float c = float(i) / 255.0f;
        linear[std::size_t(i)] = c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
    }
    Texture t;
    t.kind = Texture::Kind::bitmap;
    t.width = width;
    t.height = height;
    t.texels.resize(std::size_t(width) * std::size_t(height));
    for (std::size_t i = 0; i < t.texels.size(); ++i) {
        const unsigned char* p = data.get() + 3 * i;
        t.texels[i] = {linear[p[0]], linear[p[1]], linear[p[2]]};
    }
    return t;
}

Image load_radiance_map(const std::string& path) {
    Image image;
    const std::string extension = std::filesystem::path(path).extension().string();
    if (extension == ".exr" || extension == ".pfm") {
        image = load_hdr(path);
    } else if (extension == ".hdr") {
        int width = 0;
        int height = 0;
        int channels = 0;
        const std::unique_ptr<float, void (*)(void*)> data(
            stbi_loadf(path.c_str(), &width, &height, &channels, 3), stbi_image_free);
        if (!data) {
            throw std::runtime_error(path + ": cannot read the image (" + stbi_failure_reason() +
                                     ")");
        }
        image = Image(width, height);
        for (std::size_t i = 0; i < image.pixels.size(); ++i) {
            image.pixels[i] = {data.get()[3 * i], data.get()[3 * i + 1], data.get()[3 * i + 2]};
        }
    } else {
        Texture t = load_bitmap(path);
        image.width = t.width;
        image.height = t.height;
        image.pixels = std::move(t.texels);
    }
    for (const Colour& c : image.pixels) {
        if (!finite_non_negative(c)) {
            throw std::runtime_error(path + ": a texel is negative or not finite");
        }
    }
    return image;
}

} // namespace pt
