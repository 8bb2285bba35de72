#pragma once
/// @file
/// Orthonormal frames about a unit normal. from_normal() is Duff et al.'s branchless basis
/// (2017, "Building an Orthonormal Basis, Revisited"): a pure function of the normal, whose
/// tangents flip across the plane n.z = 0. about() turns a fixed reference tangent about the
/// normal instead: what the guide uses, so that one state's rows mean the same directions for
/// every normal its queries bring (Guide, "Frames").

#include <cmath>
#include <type_traits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"

namespace rlpg {

/// How far from 1 the squared length of a unit vector the library takes (a normal, a
/// direction) may be: anything within is renormalised where it matters, anything beyond is a
/// caller's bug and asserts.
inline constexpr float unit_tolerance = 1e-3f;

namespace detail {
template <class Vec>
[[nodiscard]] bool near_unit(const Vec& v) {
    using Float = typename Vec::value_type;
    return std::abs(glm::dot(v, v) - Float(1)) <= Float(unit_tolerance);
}
} // namespace detail

/// @tparam Float float or double.
template <class Float>
struct Frame {
    static_assert(std::is_floating_point_v<Float>, "Frame<Float> needs a floating-point type");
    using Vec3 = glm::vec<3, Float>;

    Vec3 s{1, 0, 0};
    Vec3 t{0, 1, 0};
    Vec3 n{0, 0, 1};

    /// Duff's basis; the normal must be unit length within unit_tolerance (asserted) and is
    /// renormalised, so that the frame is orthonormal to rounding.
    static Frame from_normal(Vec3 normal) {
        RLPG_ASSERT(detail::near_unit(normal), "Frame::from_normal needs a unit normal");
        normal /= std::sqrt(glm::dot(normal, normal));
        const Float sign = std::copysign(Float(1), normal.z);
        const Float a = Float(-1) / (sign + normal.z);
        const Float b = normal.x * normal.y * a;
        Frame frame;
        frame.s = Vec3(1 + sign * normal.x * normal.x * a, sign * b, -sign * normal.x);
        frame.t = Vec3(b, sign + normal.y * normal.y * a, -normal.y);
        frame.n = normal;
        return frame;
    }

    /// The frame about a unit normal (not renormalised) whose s is `tangent` made orthogonal
    /// to it. Where the tangent is zero or within about 6 degrees of the normal, the world axis
    /// after the normal's largest component (x -> y -> z -> x) stands in for it (axis_tangent).
    /// The result is continuous in the normal away from those places, and the same for either
    /// sign of a zero component.
    static Frame about(const Vec3& normal, const Vec3& tangent) {
        Vec3 s = tangent - glm::dot(tangent, normal) * normal;
        Float length2 = glm::dot(s, s);
        if (!(length2 >= Float(1e-2))) {
            const Vec3 axis = axis_tangent(normal);
            s = axis - glm::dot(axis, normal) * normal;
            length2 = glm::dot(s, s); // >= 1/2
        }
        s *= Float(1) / std::sqrt(length2);
        if (length2 < Float(0.25)) {
            // Where the tangent leans towards the normal the projection cancels digits, and a
            // direction on the horizon would come back below it: once more.
            s = glm::normalize(s - glm::dot(s, normal) * normal);
        }
        Frame frame;
        frame.s = s;
        frame.t = glm::cross(normal, s);
        frame.n = normal;
        return frame;
    }

    /// The world axis after v's largest component, by size (x -> y -> z -> x; ties go to the
    /// first): never within 45 degrees of v.
    static Vec3 axis_tangent(const Vec3& v) {
        const Float x = std::abs(v.x);
        const Float y = std::abs(v.y);
        const Float z = std::abs(v.z);
        if (x >= y && x >= z) {
            return Vec3(0, 1, 0);
        }
        return y >= z ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
    }

    [[nodiscard]] Vec3 to_local(const Vec3& world) const {
        return Vec3(glm::dot(world, s), glm::dot(world, t), glm::dot(world, n));
    }
    [[nodiscard]] Vec3 to_world(const Vec3& local) const {
        return s * local.x + t * local.y + n * local.z;
    }
};

} // namespace rlpg
