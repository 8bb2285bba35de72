#pragma once
/// @file
/// Low-discrepancy state points: radical inverse, Hammersley and Halton sequences, points in a
/// box, points on triangle meshes placed in proportion to area, on surfaces the renderer maps
/// from the unit square and where its paths hit, so that states lie only on the surfaces.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"

namespace rlpg {

/// A state's position and the normal of the surface it lies on; a zero normal means "any
/// orientation" (points in a volume), and such a state matches every query normal.
struct StatePoint {
    glm::vec3 position{0.0f};
    glm::vec3 normal{0.0f};
};

namespace detail {
[[nodiscard]] inline std::uint32_t float_bits(float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
}
[[nodiscard]] inline float bits_float(std::uint32_t u) {
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
}
[[nodiscard]] inline bool finite(const glm::vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
/// Whether n is the zero normal (either sign of zero), from its bits: which components of a
/// normal are zero changes from surface to surface, and a branch on each mispredicted.
[[nodiscard]] inline bool is_zero(const glm::vec3& n) {
    return ((float_bits(n.x) | float_bits(n.y) | float_bits(n.z)) << 1) == 0;
}
} // namespace detail

/// The radical inverse of `index` in a prime `base`: its digits mirrored about the point.
[[nodiscard]] inline double radical_inverse(unsigned base, std::uint64_t index) {
    RLPG_ASSERT(base >= 2, "radical inverse needs a base of at least 2");
    const double inverse_base = 1.0 / base;
    double factor = inverse_base;
    double result = 0.0;
    for (; index > 0; index /= base, factor *= inverse_base) {
        result += double(index % base) * factor;
    }
    return result < 1.0 ? result : std::nextafter(1.0, 0.0);
}

/// The lookup's normal rule (StateIndexSettings::min_normal_cos): a state serves a query whose
/// normal is within that cosine of its own; a state or a query without a normal matches any.
[[nodiscard]] inline bool normals_compatible(const glm::vec3& state_normal,
                                             const glm::vec3& query_normal, float min_normal_cos) {
    return glm::dot(state_normal, query_normal) >= min_normal_cos ||
           detail::is_zero(state_normal) || detail::is_zero(query_normal);
}

/// Component `dimension` (0-based, up to 15) of the Halton point `index`.
[[nodiscard]] inline double halton(unsigned dimension, std::uint64_t index) {
    static constexpr std::array<unsigned, 16> primes{2,  3,  5,  7,  11, 13, 17, 19,
                                                     23, 29, 31, 37, 41, 43, 47, 53};
    RLPG_ASSERT(dimension < primes.size(), "Halton dimension out of range");
    return radical_inverse(primes[dimension], index);
}

/// Component `dimension` of point `index` of the `count`-point Hammersley set: (i + 0.5) / count
/// first, then the Halton radical inverses in bases 2, 3, ...
[[nodiscard]] inline double hammersley(unsigned dimension, std::uint64_t index,
                                       std::uint64_t count) {
    RLPG_ASSERT(index < count, "Hammersley index out of range");
    return dimension == 0 ? (double(index) + 0.5) / double(count) : halton(dimension - 1, index);
}

enum class Sequence { hammersley, halton };

namespace detail {
inline double sequence_value(Sequence sequence, unsigned dimension, std::uint64_t index,
                             std::uint64_t count) {
    return sequence == Sequence::hammersley ? hammersley(dimension, index, count)
                                            : halton(dimension, index + 1);
}
} // namespace detail

/// `count` points filling the box [lo, hi] (the paper's original placement); their normals are
/// zero. Prefer points_on_mesh: a box puts most states in empty space.
[[nodiscard]] inline std::vector<StatePoint> points_in_box(const glm::vec3& lo, const glm::vec3& hi,
                                                           std::size_t count,
                                                           Sequence sequence = Sequence::halton) {
    std::vector<StatePoint> points(count);
    for (std::size_t i = 0; i < count; ++i) {
        glm::vec3 t;
        for (int axis = 0; axis < 3; ++axis) {
            t[axis] = float(detail::sequence_value(sequence, unsigned(axis), i, count));
        }
        points[i].position = lo + (hi - lo) * t;
    }
    return points;
}

namespace detail {
inline void check_index_count(const std::vector<std::uint32_t>& indices) {
    if (indices.size() % 3 != 0) {
        throw std::invalid_argument("rlpg: a mesh's index count is not a multiple of 3");
    }
}

/// Triangle t's corners; throws on an index out of range or a non-finite vertex.
inline std::array<glm::dvec3, 3> checked_triangle(const std::vector<glm::vec3>& vertices,
                                                  const std::vector<std::uint32_t>& indices,
                                                  std::size_t t) {
    std::array<glm::dvec3, 3> v;
    for (unsigned c = 0; c < 3; ++c) {
        const std::uint32_t i = indices[3 * t + c];
        if (i >= vertices.size()) {
            throw std::invalid_argument("rlpg: a mesh's vertex index is out of range");
        }
        v[c] = glm::dvec3(vertices[i]);
        if (!std::isfinite(v[c].x + v[c].y + v[c].z)) {
            throw std::invalid_argument("rlpg: a mesh has a non-finite vertex");
        }
    }
    return v;
}
} // namespace detail

/// `count` points on a triangle mesh, each triangle receiving points in proportion to its area,
/// with the triangle's geometric normal (winding order: counter-clockwise faces the normal).
/// Throws std::invalid_argument on an index out of range, a non-finite vertex or a mesh of zero
/// area; degenerate triangles simply receive no points.
[[nodiscard]] inline std::vector<StatePoint>
points_on_mesh(const std::vector<glm::vec3>& vertices, const std::vector<std::uint32_t>& indices,
               std::size_t count, Sequence sequence = Sequence::hammersley) {
    detail::check_index_count(indices);
    const std::size_t triangles = indices.size() / 3;
    std::vector<double> area_cdf(triangles + 1, 0.0);
    for (std::size_t t = 0; t < triangles; ++t) {
        const std::array<glm::dvec3, 3> v = detail::checked_triangle(vertices, indices, t);
        area_cdf[t + 1] = area_cdf[t] + 0.5 * glm::length(glm::cross(v[1] - v[0], v[2] - v[0]));
    }
    const double total = area_cdf.back();
    if (!(total > 0.0) || !std::isfinite(total)) {
        throw std::invalid_argument("rlpg::points_on_mesh: the mesh has no area");
    }

    std::vector<StatePoint> points(count);
    for (std::size_t i = 0; i < count; ++i) {
        // The first coordinate picks the triangle and, remapped, is reused inside it, so
        // the strata of the sequence carry over onto the surface.
        const double target = std::min(detail::sequence_value(sequence, 0, i, count) * total,
                                       std::nextafter(total, 0.0));
        const auto above = std::upper_bound(area_cdf.begin() + 1, area_cdf.end(), target);
        const std::size_t t = std::size_t(above - area_cdf.begin()) - 1;
        const double u0 =
            std::clamp((target - area_cdf[t]) / (area_cdf[t + 1] - area_cdf[t]), 0.0, 1.0);
        const double u1 = detail::sequence_value(sequence, 1, i, count);
        // Uniform on the triangle: fold the unit square along its diagonal.
        const double root = std::sqrt(u0);
        const double b0 = 1.0 - root;
        const double b1 = u1 * root;
        const glm::dvec3 a(vertices[indices[3 * t]]);
        const glm::dvec3 b(vertices[indices[3 * t + 1]]);
        const glm::dvec3 c(vertices[indices[3 * t + 2]]);
        points[i].position = glm::vec3(b0 * a + b1 * b + (1.0 - b0 - b1) * c);
        points[i].normal = glm::vec3(glm::normalize(glm::cross(b - a, c - a)));
    }
    return points;
}

namespace detail {

/// A triangle with area, as cover_triangles orders and serves them.
struct Face {
    double area;
    glm::dvec3 centroid;
    glm::dvec3 normal;
};

/// The triangles of the mesh that have area, in order.
inline std::vector<Face> faces_with_area(const std::vector<glm::vec3>& vertices,
                                         const std::vector<std::uint32_t>& indices) {
    std::vector<Face> faces;
    for (std::size_t t = 0; t < indices.size() / 3; ++t) {
        const std::array<glm::dvec3, 3> v = checked_triangle(vertices, indices, t);
        const glm::dvec3 cross = glm::cross(v[1] - v[0], v[2] - v[0]);
        const double length = glm::length(cross);
        if (length > 0.0) {
            faces.push_back({0.5 * length, (v[0] + v[1] + v[2]) / 3.0, cross / length});
        }
    }
    return faces;
}

} // namespace detail

/// `points` with a state added at the centroid of every triangle that has no compatible one
/// within `radius` (0: the spacing of a placement by area), larger triangles first: the small
/// faces placement by area misses (docs/design.md, States). Degenerate triangles get none.
/// Throws std::invalid_argument on a negative or non-finite radius, radius 0 with no points, a
/// min_normal_cos outside [-1, 1], a non-finite point, or a mesh points_on_mesh refuses.
[[nodiscard]] inline std::vector<StatePoint>
cover_triangles(std::vector<StatePoint> points, const std::vector<glm::vec3>& vertices,
                const std::vector<std::uint32_t>& indices, float radius = 0.0f,
                float min_normal_cos = 0.5f) {
    if (!(radius >= 0.0f) || !std::isfinite(radius) || (radius == 0.0f && points.empty())) {
        throw std::invalid_argument(
            "rlpg::cover_triangles: radius must be finite and >= 0, and > 0 without points");
    }
    if (!(min_normal_cos >= -1.0f && min_normal_cos <= 1.0f)) {
        throw std::invalid_argument("rlpg::cover_triangles: min_normal_cos must be in [-1, 1]");
    }
    for (const StatePoint& p : points) {
        if (!std::isfinite(double(p.position.x) + p.position.y + p.position.z)) { // no overflow
            throw std::invalid_argument("rlpg::cover_triangles: a point is not finite");
        }
    }
    detail::check_index_count(indices);
    std::vector<detail::Face> faces = detail::faces_with_area(vertices, indices);
    double area = 0.0;
    for (const detail::Face& face : faces) {
        area += face.area;
    }
    if (radius == 0.0f) {
        radius = float(std::sqrt(area / double(points.size())));
    }
    if (!(radius > 0.0f)) {
        return points; // no area: no face to cover
    }
    std::stable_sort(faces.begin(), faces.end(),
                     [](const detail::Face& a, const detail::Face& b) { return a.area > b.area; });

    // A hash grid of cells one radius wide: a point's neighbours within the radius lie in
    // the 27 cells around its own.
    const auto cell_of = [radius](const glm::vec3& p) {
        return glm::floor(glm::dvec3(p) / double(radius));
    };
    const auto key = [](const glm::dvec3& c) {
        // Collisions only add candidates, which the distance test then rejects.
        const auto part = [](double x, std::uint64_t prime) {
            return std::uint64_t(std::int64_t(std::clamp(x, -4e18, 4e18))) * prime;
        };
        return part(c.x, 73856093u) ^ part(c.y, 19349663u) ^ part(c.z, 83492791u);
    };
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
    const auto insert = [&](std::size_t i) { grid[key(cell_of(points[i].position))].push_back(i); };
    for (std::size_t i = 0; i < points.size(); ++i) {
        insert(i);
    }
    const float radius2 = radius * radius;
    const auto served = [&](const glm::vec3& centroid, const glm::vec3& normal) {
        const glm::dvec3 home = cell_of(centroid);
        for (int n = 0; n < 27; ++n) {
            const glm::dvec3 neighbour = home + glm::dvec3(n % 3 - 1, n / 3 % 3 - 1, n / 9 - 1);
            const auto cell = grid.find(key(neighbour));
            for (std::size_t k = 0; cell != grid.end() && k < cell->second.size(); ++k) {
                const StatePoint& p = points[cell->second[k]];
                const glm::vec3 d = p.position - centroid;
                if (glm::dot(d, d) <= radius2 &&
                    normals_compatible(p.normal, normal, min_normal_cos)) {
                    return true;
                }
            }
        }
        return false;
    };
    for (const detail::Face& face : faces) {
        const glm::vec3 centroid(face.centroid);
        const glm::vec3 normal(face.normal);
        if (!served(centroid, normal)) {
            points.push_back({centroid, normal});
            insert(points.size() - 1);
        }
    }
    return points;
}

/// `count` points on a surface the renderer describes by a map from the unit square:
/// map(glm::vec2 u) -> StatePoint, called with the 2D points of `sequence`. For shapes that are
/// not triangles (spheres, disks, patches): a map that preserves area (uniform u gives points
/// uniform on the surface) spreads the states evenly; the normal it returns is the side the
/// state serves (unit, or zero for any). The map may throw; nothing else does.
template <class Map>
[[nodiscard]] std::vector<StatePoint> points_on_surface(std::size_t count, Map&& map,
                                                        Sequence sequence = Sequence::hammersley) {
    static_assert(std::is_convertible_v<std::invoke_result_t<Map&, const glm::vec2&>, StatePoint>,
                  "map(glm::vec2) must return an rlpg::StatePoint");
    std::vector<StatePoint> points;
    points.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
        points.push_back(map(glm::vec2(float(detail::sequence_value(sequence, 0, i, count)),
                                       float(detail::sequence_value(sequence, 1, i, count)))));
    }
    return points;
}

/// Up to `count` points where a renderer's paths meet its surfaces, so that the states follow
/// what the camera sees: trace(attempt, emit) traces path number `attempt` (from the camera,
/// say, bouncing a few times) and calls emit(StatePoint) for each hit it wants a state at,
/// with the normal facing the incoming ray; emit returns whether more points are wanted. Stops
/// at `count` points or after `max_attempts` paths, whichever comes first (a scene the paths
/// never hit gives fewer points, possibly none).
template <class Trace>
[[nodiscard]] std::vector<StatePoint> points_from_paths(std::size_t count, std::size_t max_attempts,
                                                        Trace&& trace) {
    std::vector<StatePoint> points;
    points.reserve(count);
    const auto emit = [&](const StatePoint& p) {
        if (points.size() < count) {
            points.push_back(p);
        }
        return points.size() < count;
    };
    for (std::size_t attempt = 0; attempt < max_attempts && points.size() < count; ++attempt) {
        trace(attempt, emit);
    }
    return points;
}

/// Every point twice, once with its normal and once with the opposite one: states for
/// two-sided surfaces, which are shaded from either side.
[[nodiscard]] inline std::vector<StatePoint> both_sides(std::vector<StatePoint> points) {
    const std::size_t one_side = points.size();
    points.reserve(2 * one_side);
    for (std::size_t i = 0; i < one_side; ++i) {
        points.push_back({points[i].position, -points[i].normal});
    }
    return points;
}

namespace detail {
/// The low 21 bits of v, spread to every third bit.
[[nodiscard]] inline std::uint64_t spread_bits(std::uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffull;
    v = (v | v << 16) & 0x1f0000ff0000ffull;
    v = (v | v << 8) & 0x100f00f00f00f00full;
    v = (v | v << 4) & 0x10c30c30c30c30c3ull;
    v = (v | v << 2) & 0x1249249249249249ull;
    return v;
}
} // namespace detail

/// The same points along a Morton curve over their bounding box (21 bits an axis; equal codes
/// keep their order, non-finite positions go last): states near each other in space then lie
/// near each other in the guide's arrays, so that neighbouring paths, which meet neighbouring
/// states, find their data in the same pages and cache lines. Order the points before building
/// the guide from them: a StateId is a point's place in the vector given.
[[nodiscard]] inline std::vector<StatePoint> in_morton_order(std::vector<StatePoint> points) {
    glm::vec3 lo(std::numeric_limits<float>::max());
    glm::vec3 hi(std::numeric_limits<float>::lowest());
    for (const StatePoint& p : points) {
        if (detail::finite(p.position)) {
            lo = glm::min(lo, p.position);
            hi = glm::max(hi, p.position);
        }
    }
    constexpr double cells = double((1u << 21) - 1);
    std::vector<std::pair<std::uint64_t, std::size_t>> keys(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const glm::vec3& p = points[i].position;
        std::uint64_t code = ~std::uint64_t(0);
        if (detail::finite(p)) {
            code = 0;
            for (int axis = 0; axis < 3; ++axis) {
                const double extent = double(hi[axis]) - double(lo[axis]);
                const double unit =
                    extent > 0.0 ? (double(p[axis]) - double(lo[axis])) / extent : 0.0;
                code |= detail::spread_bits(std::uint64_t(unit * cells)) << (2 - axis);
            }
        }
        keys[i] = {code, i};
    }
    std::sort(keys.begin(), keys.end());
    std::vector<StatePoint> ordered;
    ordered.reserve(points.size());
    for (const auto& key : keys) {
        ordered.push_back(points[key.second]);
    }
    return ordered;
}

} // namespace rlpg
