#pragma once
// The scene as the tracer sees it: triangles with a material each, emitters, a camera and a
// film. Built-in scenes fill it in code; a file loader only has to fill the same struct.

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "bsdf.hpp"
#include "environment.hpp"
#include "math.hpp"
#include "texture.hpp"

namespace pt {

struct Material {
    /// Diffuse reflectance, or a conductor's specular_reflectance; multiplied by the texture.
    Colour albedo{0.8f};
    Colour emission{0.0f}; ///< radiance leaving the front face (the winding's normal side)
    BsdfKind kind = BsdfKind::diffuse;
    int texture = -1; ///< index into Scene::textures, replacing albedo; -1 for none
    Microfacet distribution = Microfacet::ggx;
    float alpha = 0.1f;     ///< conductor roughness
    Colour eta{1.0f};       ///< conductor: real part of the index of refraction
    Colour k{0.0f};         ///< conductor: imaginary part
    float ior = 1.5f;       ///< dielectric, plastic coat: interior over exterior index
    bool two_sided = true;  ///< reflecting materials: black from behind when false
    Colour specular{1.0f};  ///< plastic: the coat's specular reflectance
    bool nonlinear = false; ///< plastic: Mitsuba's nonlinear base colour
    std::shared_ptr<const CoatTable> coat{}; ///< plastic: what its coat lets through
};

/// A light no ray can hit, found by light sampling alone: Mitsuba's point, spot and
/// directional emitters. So MIS gives its samples weight 1, and no Q learns it from what a ray
/// finds (PathLearner::arrive's delta_light carries it).
struct DeltaLight {
    enum class Kind { point, spot, directional };
    Kind kind = Kind::point;
    glm::vec3 position{0.0f};              ///< point and spot
    glm::vec3 direction{0.0f, 0.0f, 1.0f}; ///< unit: where a spot points, or the light travels
    /// Point and spot: radiant intensity (W/sr; a spot's on its axis). Directional: the
    /// irradiance on a surface facing the light.
    Colour intensity{1.0f};
    float cutoff = 0.0f; ///< spot: radians off the axis where the light ends
    float beam = 0.0f;   ///< spot: radians off the axis up to which it is full; linear between
};

/// A shape in its own space, for Scene::add_mesh: uvs and normals each empty or one per
/// position (a zero normal: the face's own), and a material per face.
struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec2> uvs;
    std::vector<glm::vec3> normals;
    std::vector<std::array<std::uint32_t, 3>> faces;
    std::vector<std::uint32_t> materials;
};

/// The film axis a field of view spans, as Mitsuba's fov_axis: the other axis follows the
/// film's aspect, so that a film of another shape (--width, --height) keeps the extent along
/// this one instead of showing what lies beside the scene.
enum class FovAxis { x, y, diagonal, smaller, larger };

struct Camera {
    glm::vec3 position{0.0f, 0.0f, 5.0f};
    glm::vec3 target{0.0f};
    glm::vec3 up{0.0f, 1.0f, 0.0f};
    float fov_degrees = 40.0f;
    FovAxis fov_axis = FovAxis::y;

    /// tan(half the field of view) along the film's x and y, for a film of that size.
    [[nodiscard]] glm::vec2 tan_half(int width, int height) const {
        const float t = std::tan(0.5f * fov_degrees * 3.14159265358979f / 180.0f);
        const float w = float(width);
        const float h = float(height);
        FovAxis axis = fov_axis;
        if (axis == FovAxis::smaller || axis == FovAxis::larger) {
            axis = (w <= h) == (axis == FovAxis::smaller) ? FovAxis::x : FovAxis::y;
        }
        switch (axis) {
        case FovAxis::x:
            return {t, t * h / w};
        case FovAxis::y:
            return {t * w / h, t};
        default: // the diagonal
            return glm::vec2(t * w, t * h) / std::sqrt(w * w + h * h);
        }
    }
};

struct Scene {
    std::string name;
    std::vector<glm::vec3> vertices;
    std::vector<std::uint32_t> indices;     ///< three per triangle
    std::vector<std::uint32_t> material_of; ///< one per triangle
    std::vector<Material> materials;
    /// Per-vertex texture coordinates and shading normals: each empty, or one per vertex; a
    /// zero normal means the face's own.
    std::vector<glm::vec2> uvs;
    std::vector<glm::vec3> normals;
    std::vector<Texture> textures;
    Environment environment; ///< light from outside the triangles; none unless present()
    std::vector<DeltaLight> delta_lights;
    Camera camera;
    int width = 256;
    int height = 256;
    /// The file's <integrator> max_depth and rr_depth in RenderSettings' terms (max_depth and
    /// roulette_depth, which count as Mitsuba counts); unset: the renderer's own defaults.
    std::optional<int> max_depth;
    std::optional<int> roulette_depth;
    /// What the loader accepted with a caveat, "file:line: what"; rlpg-render prints them, or
    /// under --strict refuses the scene.
    std::vector<std::string> warnings;

    [[nodiscard]] std::size_t triangle_count() const { return material_of.size(); }
    [[nodiscard]] glm::vec3 vertex(std::size_t triangle, int corner) const {
        return vertices[indices[3 * triangle + std::size_t(corner)]];
    }

    /// Gives every vertex so far a neutral uv (0, 0) and normal (0, 0, 0) where the scene has,
    /// or is about to have (the flags), per-vertex attributes, so that their lengths match.
    void pad_vertex_attributes(bool need_uvs = false, bool need_normals = false) {
        if (need_uvs || !uvs.empty()) {
            uvs.resize(vertices.size(), glm::vec2(0.0f));
        }
        if (need_normals || !normals.empty()) {
            normals.resize(vertices.size(), glm::vec3(0.0f));
        }
    }

    std::uint32_t add_material(const Material& m) {
        materials.push_back(m);
        return std::uint32_t(materials.size() - 1);
    }
    /// Appends the mesh placed by to_world: normals by its inverse transpose, and the winding
    /// reversed by a mirroring map, so that every face keeps its side.
    void add_mesh(const Mesh& mesh, const glm::mat4& to_world);
    /// A parallelogram from `corner` spanned by a and b; its front faces along cross(a, b).
    void add_quad(const glm::vec3& corner, const glm::vec3& a, const glm::vec3& b,
                  std::uint32_t material);
    /// A parallelepiped from `corner` spanned by three edges (a right-handed triple), faces
    /// pointing outwards.
    void add_block(const glm::vec3& corner, const glm::vec3& a, const glm::vec3& b,
                   const glm::vec3& c, std::uint32_t material);
    /// An axis-aligned box [lo, hi] turned by `angle` radians about the vertical through its
    /// centre, faces pointing outwards.
    void add_box(const glm::vec3& lo, const glm::vec3& hi, std::uint32_t material,
                 float angle = 0.0f);
};

/// A scene file that cannot be loaded faithfully: "file:line: what".
struct SceneFileError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Whether `path` names a regular file (or, with `any`, anything): false, not an exception,
/// for a name the file system refuses (too long, a bad character).
inline bool file_exists(const std::string& path, bool any = false) {
    std::error_code error;
    const std::filesystem::file_status status = std::filesystem::status(path, error);
    return !error &&
           (any ? std::filesystem::exists(status) : std::filesystem::is_regular_file(status));
}

/// FNV-1a of the scene's geometry (vertex positions, triangles, their materials), bit for
/// bit: what a saved guide carries (GuideSettings::scene_fingerprint) so that a render can
/// tell a guide learned on another scene.
[[nodiscard]] std::uint64_t fingerprint(const Scene& scene);

/// The triangles from `first` on that have no area in world space (degenerate, or too small
/// for floats): no ray hits them.
[[nodiscard]] std::size_t triangles_without_area(const Scene& scene, std::size_t first = 0);

/// Why the scene's geometry cannot be rendered, or nothing: it has no triangle of any area,
/// or it spans more than a float holds. Loaders throw it as a SceneFileError.
[[nodiscard]] std::optional<std::string> geometry_problem(const Scene& scene);

/// The built-in scenes: "cornell", "door", "furnace", "window". Throws std::invalid_argument
/// otherwise.
[[nodiscard]] Scene builtin_scene(const std::string& name);
[[nodiscard]] const std::vector<std::string>& builtin_scene_names();

/// The furnace's analytic answer: every pixel sees Le / (1 - albedo).
inline constexpr float furnace_albedo = 0.5f;
inline constexpr float furnace_emission = 0.5f;

} // namespace pt
