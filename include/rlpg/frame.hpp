#pragma once
/// @file
/// An orthonormal frame around a unit normal (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited"): branchless, exact at n = -z, continuous everywhere except across the plane
/// n.z = 0, where the tangents flip. The frame is a pure function of the normal, so every call
/// with the same normal maps a world direction to the same local direction.

#include <cmath>
#include <type_traits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"

namespace rlpg {

/// @tparam Float float or double.
template <class Float>
struct Frame {
    static_assert(std::is_floating_point_v<Float>, "Frame<Float> needs a floating-point type");
    using Vec3 = glm::vec<3, Float>;

    Vec3 s{1, 0, 0};
    Vec3 t{0, 1, 0};
    Vec3 n{0, 0, 1};

    /// The normal must be unit length within 1% (a larger error is a caller's bug and asserts);
    /// it is renormalized so that the frame is orthonormal to rounding.
    static Frame from_normal(Vec3 normal) {
        const Float length2 = glm::dot(normal, normal);
        RLPG_ASSERT(length2 > Float(0.98) && length2 < Float(1.02),
                    "Frame::from_normal needs a unit normal");
        normal /= std::sqrt(length2);
        const Float sign = std::copysign(Float(1), normal.z);
        const Float a = Float(-1) / (sign + normal.z);
        const Float b = normal.x * normal.y * a;
        Frame frame;
        frame.s = Vec3(1 + sign * normal.x * normal.x * a, sign * b, -sign * normal.x);
        frame.t = Vec3(b, sign + normal.y * normal.y * a, -normal.y);
        frame.n = normal;
        return frame;
    }

    [[nodiscard]] Vec3 to_local(const Vec3& world) const {
        return Vec3(glm::dot(world, s), glm::dot(world, t), glm::dot(world, n));
    }
    [[nodiscard]] Vec3 to_world(const Vec3& local) const {
        return s * local.x + t * local.y + n * local.z;
    }
};

} // namespace rlpg
