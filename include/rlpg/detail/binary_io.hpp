#pragma once
/// @file
/// Little-endian binary fields on standard streams, whatever the host's byte order: the
/// building blocks of the saved guide's format (docs/design.md, Saved guides).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <istream>
#include <ostream>

#include <glm/vec3.hpp>

namespace rlpg::detail {

class BinaryWriter {
  public:
    explicit BinaryWriter(std::ostream& out) : out_(out) {}

    void u8(std::uint8_t v) { bytes(v, 1); }
    void u32(std::uint32_t v) { bytes(v, 4); }
    void u64(std::uint64_t v) { bytes(v, 8); }
    void f32(float v) {
        std::uint32_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        u32(bits);
    }
    void vec3(const glm::vec3& v) {
        for (int axis = 0; axis < 3; ++axis) {
            f32(v[axis]);
        }
    }
    void raw(const char* data, std::size_t size) { out_.write(data, std::streamsize(size)); }

  private:
    void bytes(std::uint64_t v, int count) {
        char buffer[8];
        for (int i = 0; i < count; ++i) {
            buffer[i] = char(std::uint8_t(v >> (8 * i)));
        }
        out_.write(buffer, count);
    }
    std::ostream& out_;
};

/// Reads fields until the stream runs out; from then on every field reads as 0 and ok() is
/// false, so that a caller checks once per record instead of once per field.
class BinaryReader {
  public:
    explicit BinaryReader(std::istream& in) : in_(in) {}

    [[nodiscard]] bool ok() const { return ok_; }
    std::uint8_t u8() { return std::uint8_t(bytes(1)); }
    std::uint32_t u32() { return std::uint32_t(bytes(4)); }
    std::uint64_t u64() { return bytes(8); }
    float f32() {
        const std::uint32_t bits = u32();
        float v;
        std::memcpy(&v, &bits, sizeof v);
        return v;
    }
    /// Three floats, read in order (a constructor's arguments would have none).
    glm::vec3 vec3() {
        glm::vec3 v;
        for (int axis = 0; axis < 3; ++axis) {
            v[axis] = f32();
        }
        return v;
    }
    /// True if the next `size` bytes are exactly `expected`.
    bool matches(const char* expected, std::size_t size) {
        for (std::size_t i = 0; i < size; ++i) {
            if (char(u8()) != expected[i]) {
                return false;
            }
        }
        return ok_;
    }

  private:
    std::uint64_t bytes(int count) {
        char buffer[8] = {};
        if (ok_ && !in_.read(buffer, count)) {
            ok_ = false;
        }
        if (!ok_) {
            return 0;
        }
        std::uint64_t v = 0;
        for (int i = 0; i < count; ++i) {
            v |= std::uint64_t(std::uint8_t(buffer[i])) << (8 * i);
        }
        return v;
    }
    std::istream& in_;
    bool ok_ = true;
};

} // namespace rlpg::detail
