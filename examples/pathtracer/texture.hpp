#pragma once
// Textures for reflectances: a bitmap (decoded from sRGB to linear at load) or a
// checkerboard, both looked up at texture coordinates mapped by a to_uv transform.

#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>

#include "image.hpp"
#include "math.hpp"

namespace pt {

struct Texture {
    enum class Kind { bitmap, checkerboard };
    Kind kind = Kind::checkerboard;
    glm::mat3 to_uv{1.0f}; ///< affine map of (u, v, 1)
    Colour colour0{0.4f};  ///< checkerboard
    Colour colour1{0.2f};
    int width = 0; ///< bitmap, rows from the image's top, which is v = 1
    int height = 0;
    std::vector<Colour> texels;

    /// Bilinear and repeating for a bitmap.
    [[nodiscard]] Colour eval(const glm::vec2& uv) const;
};

/// An 8-bit image file (PNG, JPEG, ...) as a linear texture; throws std::runtime_error naming
/// the file when it cannot be read.
[[nodiscard]] Texture load_bitmap(const std::string& path);

/// A radiance image for an environment, linear: OpenEXR or PFM (load_hdr), Radiance HDR, or
/// an 8-bit image decoded from sRGB. Throws std::runtime_error naming the file when it cannot
/// be read or holds a negative or non-finite texel.
[[nodiscard]] Image load_radiance_map(const std::string& path);

} // namespace pt
