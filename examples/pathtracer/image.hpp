#pragma once
// Images: HDR output (EXR through tinyexr, or PFM), tone-mapped sRGB PNG, loading a reference,
// and the error metrics the reports use.

#include <string>
#include <vector>

#include "math.hpp"

namespace pt {

struct Image {
    int width = 0;
    int height = 0;
    std::vector<Colour> pixels;

    Image() = default;
    Image(int w, int h) : width(w), height(h), pixels(std::size_t(w) * std::size_t(h)) {}
    Colour& at(int x, int y) {
        return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)];
    }
    [[nodiscard]] const Colour& at(int x, int y) const {
        return pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)];
    }
    [[nodiscard]] Colour mean() const;
};

/// Writes HDR by the file's extension: .exr (half floats) or .pfm. Throws std::runtime_error.
void save_hdr(const Image& image, const std::string& path);
/// sRGB PNG after exposure scaling and clamping. Throws std::runtime_error.
void save_png(const Image& image, const std::string& path, float exposure = 1.0f);
/// Reads .exr or .pfm. Throws std::runtime_error naming the file.
[[nodiscard]] Image load_hdr(const std::string& path);

/// A reference image, read by load_hdr and checked: radiance, every channel finite and at least
/// 0 (else relMSE would be NaN or meaningless). Throws std::runtime_error naming the file.
[[nodiscard]] Image load_reference(const std::string& path);

/// Images side by side, left to right, for comparisons.
[[nodiscard]] Image side_by_side(const std::vector<Image>& images);

struct ErrorMetrics {
    double relmse; ///< mean of (x - r)^2 / (r^2 + 0.01), over pixels and channels
    double rmse;
    double mape; ///< mean of |x - r| / (r + 0.01)
    /// relMSE over all but the 0.1% of pixels with the largest error: where a handful of
    /// fireflies own the relMSE, this tells how the rest of the image converges.
    double relmse_trimmed;
};
/// Throws std::invalid_argument when the sizes differ.
[[nodiscard]] ErrorMetrics compare(const Image& image, const Image& reference);

} // namespace pt
