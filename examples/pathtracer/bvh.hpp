#pragma once
// A bounding volume hierarchy over the scene's triangles, built with binned SAH, and the two
// ray queries the tracer needs: closest hit and any hit (shadow rays).

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "math.hpp"
#include "scene.hpp"

namespace pt {

struct Hit {
    float t;
    std::uint32_t triangle;
    float u, v; ///< barycentric weights of the triangle's second and third corners
};

class Bvh {
  public:
    explicit Bvh(const Scene& scene);

    /// The closest hit with t in (0, t_max); false if none.
    bool intersect(const Ray& ray, float t_max, Hit& hit) const;
    /// True if anything lies on the ray with t in (0, t_max).
    [[nodiscard]] bool occluded(const Ray& ray, float t_max) const;

    [[nodiscard]] std::size_t node_count() const { return nodes_.size(); }

  private:
    struct Node {
        glm::vec3 lo;
        std::uint32_t offset; ///< first triangle (leaf) or second child (inner)
        glm::vec3 hi;
        std::uint32_t count; ///< triangles in a leaf; the high bit and split axis if inner
    };
    /// Triangle in the form the Moeller-Trumbore test wants.
    struct Triangle {
        glm::vec3 v0, e1, e2;
        std::uint32_t id;
    };

    template <bool AnyHit>
    bool traverse(const Ray& ray, float t_max, Hit* hit) const;

    std::vector<Node> nodes_;
    std::vector<Triangle> triangles_;
};

} // namespace pt
