#include "bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <glm/common.hpp>

namespace pt {
namespace {

struct Primitive {
    Bounds box;
    glm::vec3 centre;
    std::uint32_t id;
};

constexpr int bin_count = 16;
constexpr std::uint32_t max_leaf = 4;
constexpr std::uint32_t inner_flag = 0x80000000u;
/// Below this depth the tree splits by SAH; deeper, at the median, so that even a scene whose
/// SAH splits peel one triangle at a time keeps traversal's stack of 64 deep enough.
constexpr std::uint32_t sah_depth = 24;

/// The bin of a centre along an axis whose centres span [lo, lo + extent], extent > 0: the
/// division first, so that a tiny (even subnormal) extent gives no infinite scale.
int bin_of(float centre, float lo, float extent) {
    const float t = (centre - lo) / extent;
    return t > 0.0f ? std::min(bin_count - 1, int(t * float(bin_count))) : 0;
}

/// Where a node's primitives split: an axis and the first bin of the upper side, with the
/// split's surface-area cost; no axis when no plane separates their centres.
struct Split {
    int axis = -1;
    int plane = 0;
    float cost = std::numeric_limits<float>::infinity();
};

/// Binned SAH: the best of bin_count - 1 planes on each axis.
Split best_split(const Primitive* begin, const Primitive* end, const Bounds& centres) {
    Split best;
    for (int axis = 0; axis < 3; ++axis) {
        const float extent = centres.hi[axis] - centres.lo[axis];
        if (!(extent > 0.0f)) {
            continue;
        }
        std::array<Bounds, bin_count> bins;
        std::array<std::uint32_t, bin_count> counts{};
        for (const Primitive* p = begin; p != end; ++p) {
            const auto b = std::size_t(bin_of(p->centre[axis], centres.lo[axis], extent));
            bins[b].grow(p->box);
            counts[b]++;
        }
        std::array<float, bin_count> left_cost{};
        Bounds left;
        std::uint32_t left_count = 0;
        for (std::size_t b = 0; b + 1 < bin_count; ++b) {
            left.grow(bins[b]);
            left_count += counts[b];
            left_cost[b] = left.area() * float(left_count);
        }
        Bounds right;
        std::uint32_t right_count = 0;
        for (std::size_t b = bin_count - 1; b > 0; --b) {
            right.grow(bins[b]);
            right_count += counts[b];
            const float cost = left_cost[b - 1] + right.area() * float(right_count);
            if (cost < best.cost) {
                best = {axis, int(b), cost};
            }
        }
    }
    return best;
}

/// Orders [begin, end) into the two sides of a split and returns where the upper one starts:
/// by SAH's plane, or (no plane, or too deep for SAH) at the median along the widest axis.
/// Sets split.axis to the axis the children are ordered along.
Primitive* partition(Primitive* begin, Primitive* end, const Bounds& centres, Split& split) {
    if (split.axis >= 0) {
        const int axis = split.axis;
        const float extent = centres.hi[axis] - centres.lo[axis];
        return std::partition(begin, end, [&](const Primitive& p) {
            return bin_of(p.centre[axis], centres.lo[axis], extent) < split.plane;
        });
    }
    const glm::vec3 extent = centres.hi - centres.lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                     : extent.y >= extent.z                       ? 1
                                                                  : 2;
    split.axis = axis;
    Primitive* middle = begin + (end - begin) / 2;
    std::nth_element(begin, middle, end, [axis](const Primitive& a, const Primitive& b) {
        return a.centre[axis] < b.centre[axis];
    });
    return middle;
}

} // namespace

Bvh::Bvh(const Scene& scene) {
    std::vector<Primitive> prims(scene.triangle_count());
    for (std::uint32_t i = 0; i < prims.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            prims[i].box.grow(scene.vertex(i, c));
        }
        prims[i].centre = 0.5f * (prims[i].box.lo + prims[i].box.hi);
        prims[i].id = i;
    }
    nodes_.reserve(2 * prims.size() + 1);

    struct Task {
        std::uint32_t node, begin, end, depth;
    };
    std::vector<Task> stack;
    nodes_.push_back({});
    stack.push_back({0, 0, std::uint32_t(prims.size()), 0});
    while (!stack.empty()) {
        const Task task = stack.back();
        stack.pop_back();
        Bounds bounds;
        Bounds centres;
        for (std::uint32_t i = task.begin; i < task.end; ++i) {
            bounds.grow(prims[i].box);
            centres.grow(prims[i].centre);
        }
        Node& node = nodes_[task.node];
        node.lo = bounds.lo;
        node.hi = bounds.hi;
        const std::uint32_t count = task.end - task.begin;
        Primitive* const begin = prims.data() + task.begin;
        Split split = task.depth < sah_depth ? best_split(begin, begin + count, centres) : Split{};
        // Leaf when small, and no split beats intersecting everything here.
        const bool leaf =
            count <= max_leaf && (split.axis < 0 || split.cost >= bounds.area() * float(count));
        const auto middle =
            leaf ? task.begin
                 : std::uint32_t(partition(begin, begin + count, centres, split) - prims.data());
        if (middle == task.begin || middle == task.end) {
            node.offset = task.begin;
            node.count = count;
            continue;
        }
        const auto left = std::uint32_t(nodes_.size());
        nodes_.push_back({});
        nodes_.push_back({});
        nodes_[task.node].offset = left;
        nodes_[task.node].count = inner_flag | std::uint32_t(split.axis);
        stack.push_back({left, task.begin, middle, task.depth + 1});
        stack.push_back({left + 1, middle, task.end, task.depth + 1});
    }

    triangles_.resize(prims.size());
    for (std::size_t i = 0; i < prims.size(); ++i) {
        const std::uint32_t id = prims[i].id;
        const glm::vec3 v0 = scene.vertex(id, 0);
        triangles_[i] = {v0, scene.vertex(id, 1) - v0, scene.vertex(id, 2) - v0, id};
    }
}

template <bool AnyHit>
bool Bvh::traverse(const Ray& ray, float t_max, Hit* hit) const {
    if (nodes_.empty() || triangles_.empty()) {
        return false;
    }
    // A zero component would give 0 * inf = NaN in the slab test; a huge finite reciprocal
    // gives the same intervals without it.
    glm::vec3 inverse;
    for (int axis = 0; axis < 3; ++axis) {
        const float d = ray.direction[axis];
        inverse[axis] = 1.0f / (d != 0.0f ? d : std::copysign(1e-30f, d));
    }
    bool found = false;
    std::uint32_t stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& node = nodes_[stack[--top]];
        const glm::vec3 t0 = (node.lo - ray.origin) * inverse;
        const glm::vec3 t1 = (node.hi - ray.origin) * inverse;
        const glm::vec3 near = glm::min(t0, t1);
        const glm::vec3 far = glm::max(t0, t1);
        const float enter = std::max(std::max(near.x, near.y), std::max(near.z, 0.0f));
        const float exit = std::min(std::min(far.x, far.y), std::min(far.z, t_max));
        // Exit scaled up slightly so that rounding never culls a box the ray grazes.
        if (!(enter <= exit * 1.00000024f)) {
            continue;
        }
        if (node.count & inner_flag) {
            // The children are adjacent, the first below the split; visit the nearer first.
            const std::uint32_t first = node.offset;
            const bool backwards = ray.direction[int(node.count & ~inner_flag)] < 0.0f;
            stack[top++] = backwards ? first : first + 1;
            stack[top++] = backwards ? first + 1 : first;
            continue;
        }
        for (std::uint32_t i = node.offset; i < node.offset + node.count; ++i) {
            const Triangle& tri = triangles_[i];
            const glm::vec3 p = glm::cross(ray.direction, tri.e2);
            const float det = glm::dot(tri.e1, p);
            if (det == 0.0f) {
                continue;
            }
            const float inv_det = 1.0f / det;
            const glm::vec3 s = ray.origin - tri.v0;
            const float u = glm::dot(s, p) * inv_det;
            if (u < 0.0f || u > 1.0f) {
                continue;
            }
            const glm::vec3 q = glm::cross(s, tri.e1);
            const float v = glm::dot(ray.direction, q) * inv_det;
            if (v < 0.0f || u + v > 1.0f) {
                continue;
            }
            const float t = glm::dot(tri.e2, q) * inv_det;
            if (t > 0.0f && t < t_max) {
                if constexpr (AnyHit) {
                    return true;
                }
                t_max = t;
                hit->t = t;
                hit->triangle = tri.id;
                hit->u = u;
                hit->v = v;
                found = true;
            }
        }
    }
    return found;
}

bool Bvh::intersect(const Ray& ray, float t_max, Hit& hit) const {
    return traverse<false>(ray, t_max, &hit);
}

bool Bvh::occluded(const Ray& ray, float t_max) const {
    return traverse<true>(ray, t_max, nullptr);
}

} // namespace pt
