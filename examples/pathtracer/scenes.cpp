// The built-in scenes, defined here in code so that a fresh clone renders without files.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <rlpg/detail/hash.hpp>

#include "scene.hpp"

namespace pt {

void Scene::add_mesh(const Mesh& mesh, const glm::mat4& to_world) {
    pad_vertex_attributes(!mesh.uvs.empty(), !mesh.normals.empty());
    // Padding leaves the lists empty while the scene has no vertex yet.
    const bool with_uvs = !mesh.uvs.empty() || !uvs.empty();
    const bool with_normals = !mesh.normals.empty() || !normals.empty();
    const auto first = std::uint32_t(vertices.size());
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(to_world)));
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
        vertices.emplace_back(to_world * glm::vec4(mesh.positions[i], 1.0f));
        if (with_uvs) {
            uvs.push_back(mesh.uvs.empty() ? glm::vec2(0.0f) : mesh.uvs[i]);
        }
        if (with_normals) {
            const glm::vec3 n =
                mesh.normals.empty() ? glm::vec3(0.0f) : normal_matrix * mesh.normals[i];
            const float length = glm::length(n);
            normals.push_back(length > 0.0f && std::isfinite(length) ? n / length
                                                                     : glm::vec3(0.0f));
        }
    }
    const bool mirrored = glm::determinant(glm::mat3(to_world)) < 0.0f;
    for (const auto& f : mesh.faces) {
        indices.insert(indices.end(), {first + f[0], first + (mirrored ? f[2] : f[1]),
                                       first + (mirrored ? f[1] : f[2])});
    }
    material_of.insert(material_of.end(), mesh.materials.begin(), mesh.materials.end());
}

void Scene::add_quad(const glm::vec3& corner, const glm::vec3& a, const glm::vec3& b,
                     std::uint32_t material) {
    add_mesh({{corner, corner + a, corner + a + b, corner + b},
              {},
              {},
              {{{0, 1, 2}}, {{0, 2, 3}}},
              {material, material}},
             glm::mat4(1.0f));
}

void Scene::add_block(const glm::vec3& corner, const glm::vec3& a, const glm::vec3& b,
                      const glm::vec3& c, std::uint32_t material) {
    const glm::vec3 far = corner + a + b + c;
    add_quad(corner, b, a, material); // faces -c
    add_quad(corner, a, c, material); // faces -b
    add_quad(corner, c, b, material); // faces -a
    add_quad(far, -a, -b, material);  // faces +c
    add_quad(far, -c, -a, material);  // faces +b
    add_quad(far, -b, -c, material);  // faces +a
}

void Scene::add_box(const glm::vec3& lo, const glm::vec3& hi, std::uint32_t material, float angle) {
    const glm::vec3 size = hi - lo;
    const glm::vec3 x(std::cos(angle), 0.0f, -std::sin(angle));
    const glm::vec3 z(std::sin(angle), 0.0f, std::cos(angle));
    const glm::vec3 centre = 0.5f * (lo + hi);
    const glm::vec3 corner =
        centre - 0.5f * (size.x * x + size.y * glm::vec3(0, 1, 0) + size.z * z);
    add_block(corner, size.x * x, glm::vec3(0.0f, size.y, 0.0f), size.z * z, material);
}

namespace {

enum Side : unsigned { x_lo = 1, x_hi = 2 };

/// The inside of an axis-aligned room, faces looking inwards, less the walls in `open`.
void add_room(Scene& s, const glm::vec3& lo, const glm::vec3& hi, std::uint32_t floor,
              std::uint32_t walls, std::uint32_t ceiling, unsigned open) {
    const glm::vec3 d = hi - lo;
    s.add_quad(lo, {0, 0, d.z}, {d.x, 0, 0}, floor);
    s.add_quad({lo.x, hi.y, lo.z}, {d.x, 0, 0}, {0, 0, d.z}, ceiling);
    s.add_quad(lo, {d.x, 0, 0}, {0, d.y, 0}, walls);
    s.add_quad({lo.x, lo.y, hi.z}, {0, d.y, 0}, {d.x, 0, 0}, walls);
    if (!(open & x_lo)) {
        s.add_quad(lo, {0, d.y, 0}, {0, 0, d.z}, walls);
    }
    if (!(open & x_hi)) {
        s.add_quad({hi.x, lo.y, lo.z}, {0, 0, d.z}, {0, d.y, 0}, walls);
    }
}

Scene cornell() {
    Scene s;
    s.name = "cornell";
    const auto white = s.add_material({{0.73f, 0.73f, 0.73f}, {}});
    const auto red = s.add_material({{0.63f, 0.065f, 0.05f}, {}});
    const auto green = s.add_material({{0.14f, 0.45f, 0.091f}, {}});
    const auto light = s.add_material({{0.78f, 0.78f, 0.78f}, {17.0f, 12.0f, 4.0f}});
    s.add_quad({0, 0, 0}, {0, 0, 1}, {1, 0, 0}, white); // floor
    s.add_quad({0, 1, 0}, {1, 0, 0}, {0, 0, 1}, white); // ceiling
    s.add_quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, white); // back
    s.add_quad({0, 0, 0}, {0, 1, 0}, {0, 0, 1}, red);   // left
    s.add_quad({1, 0, 0}, {0, 0, 1}, {0, 1, 0}, green); // right
    s.add_quad({0.39f, 0.998f, 0.39f}, {0.22f, 0, 0}, {0, 0, 0.22f}, light);
    s.add_box({0.13f, 0.0f, 0.55f}, {0.43f, 0.3f, 0.85f}, white, -0.29f);
    s.add_box({0.53f, 0.0f, 0.2f}, {0.83f, 0.6f, 0.5f}, white, 0.29f);
    s.camera = {{0.5f, 0.5f, 2.6f}, {0.5f, 0.5f, 0.0f}, {0, 1, 0}, 30.0f};
    s.width = 128;
    s.height = 128;
    return s;
}

/// The painted walls, wooden floor, white ceiling and wooden furniture of the built-in rooms.
struct Interior {
    std::uint32_t wall, floor, ceiling, wood;
    explicit Interior(Scene& s)
        : wall(s.add_material({{0.7f, 0.7f, 0.68f}, {}})),
          floor(s.add_material({{0.45f, 0.35f, 0.25f}, {}})),
          ceiling(s.add_material({{0.8f, 0.8f, 0.8f}, {}})),
          wood(s.add_material({{0.5f, 0.32f, 0.2f}, {}})) {}
};

/// Two rooms joined by a door left ajar; the only light hangs in the far room, so the camera's
/// room is lit through the gap beside the door.
Scene door() {
    Scene s;
    s.name = "door";
    const Interior m(s);
    const auto light = s.add_material({{0.8f, 0.8f, 0.8f}, {400.0f, 370.0f, 300.0f}});
    const float height = 2.5f;
    add_room(s, {0, 0, 0}, {4, height, 4}, m.floor, m.wall, m.ceiling, x_hi); // the camera's room
    add_room(s, {4.2f, 0, 0}, {8, height, 4}, m.floor, m.wall, m.ceiling, x_lo); // the lit room
    // The wall between them, x in [4, 4.2], with a doorway z in [1.6, 2.4], y in [0, 2].
    const float t = 0.2f;
    s.add_block({4, 0, 0}, {t, 0, 0}, {0, height, 0}, {0, 0, 1.6f}, m.wall);
    s.add_block({4, 0, 2.4f}, {t, 0, 0}, {0, height, 0}, {0, 0, 1.6f}, m.wall);
    s.add_block({4, 2.0f, 1.6f}, {t, 0, 0}, {0, height - 2.0f, 0}, {0, 0, 0.8f}, m.wall);
    // The door, hinged at (4, z = 1.6) and opened 9 degrees into the camera's room.
    const float ajar = 9.0f * pi / 180.0f;
    const glm::vec3 along(-std::sin(ajar), 0, std::cos(ajar));
    const glm::vec3 across(std::cos(ajar), 0, std::sin(ajar));
    s.add_block(glm::vec3(4.0f, 0.0f, 1.6f) - 0.05f * across, 0.05f * across, {0, 1.98f, 0},
                0.78f * along, m.wood);
    s.add_quad({5.6f, height - 0.01f, 1.4f}, {1.0f, 0, 0}, {0, 0, 1.2f}, light);
    s.add_box({0.8f, 0.0f, 0.6f}, {1.6f, 0.8f, 1.4f}, m.wood, 0.4f); // a crate in the dark room
    s.camera = {{0.5f, 1.4f, 3.7f}, {4.0f, 1.0f, 1.4f}, {0, 1, 0}, 55.0f};
    s.width = 160;
    s.height = 120;
    return s;
}

/// The sky of `window`: blue above, brighter towards the horizon, a dim ground below it, and
/// a sun of 2 x 2 texels 35 degrees above the horizon, low in the +x sky.
Environment window_sky() {
    Environment sky;
    sky.radiance = Colour(1.0f);
    sky.image = Image(128, 64);
    for (int y = 0; y < sky.image.height; ++y) {
        const float elevation = 0.5f - (float(y) + 0.5f) / float(sky.image.height); // of pi
        for (int x = 0; x < sky.image.width; ++x) {
            const float up = std::max(0.0f, std::sin(pi * elevation));
            sky.image.at(x, y) = elevation > 0.0f ? glm::mix(Colour(1.1f, 1.05f, 1.0f),
                                                             Colour(0.45f, 0.6f, 1.0f), up)
                                                  : Colour(0.25f, 0.22f, 0.18f);
        }
    }
    // Texel rows 19-20 are 53-59 degrees from the zenith; columns 35-36, 98-104 degrees
    // round from -z, face the window at x = 5 from a little towards +z.
    for (int y = 19; y <= 20; ++y) {
        for (int x = 35; x <= 36; ++x) {
            sky.image.at(x, y) = Colour(1600.0f, 1500.0f, 1300.0f);
        }
    }
    return sky;
}

/// A closed room lit only through one small window by the sky and a sun, whose patch on the
/// floor lights the rest of the room: light that paths must bounce to find.
Scene window() {
    Scene s;
    s.name = "window";
    const Interior m(s);
    const float height = 2.6f;
    add_room(s, {0, 0, 0}, {5, height, 4}, m.floor, m.wall, m.ceiling, x_hi);
    // The wall with the window, x in [5, 5.2]; the window z in [1.7, 2.5], y in [1.0, 1.8].
    const float t = 0.2f;
    s.add_block({5, 0, 0}, {t, 0, 0}, {0, height, 0}, {0, 0, 1.7f}, m.wall);
    s.add_block({5, 0, 2.5f}, {t, 0, 0}, {0, height, 0}, {0, 0, 1.5f}, m.wall);
    s.add_block({5, 0, 1.7f}, {t, 0, 0}, {0, 1.0f, 0}, {0, 0, 0.8f}, m.wall);
    s.add_block({5, 1.8f, 1.7f}, {t, 0, 0}, {0, height - 1.8f, 0}, {0, 0, 0.8f}, m.wall);
    s.add_box({1.6f, 0.0f, 2.4f}, {2.5f, 0.75f, 3.3f}, m.wood, 0.3f); // a crate beside the patch
    s.environment = window_sky();
    s.camera = {{0.3f, 1.5f, 0.3f}, {5.0f, 0.8f, 2.6f}, {0, 1, 0}, 60.0f};
    s.width = 160;
    s.height = 120;
    return s;
}

/// A closed sphere, inward-facing, of albedo r emitting Le: radiance Le / (1 - r) everywhere.
Scene furnace() {
    Scene s;
    s.name = "furnace";
    const auto inside = s.add_material({Colour(furnace_albedo), Colour(furnace_emission)});
    // An icosahedron subdivided twice, projected onto the unit sphere.
    const float g = (1.0f + std::sqrt(5.0f)) / 2.0f;
    std::vector<glm::vec3> v{{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                             {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                             {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
    std::vector<std::array<std::uint32_t, 3>> faces{
        {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
        {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int level = 0; level < 2; ++level) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoints;
        const auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            const auto found = midpoints.find(key);
            if (found != midpoints.end()) {
                return found->second;
            }
            v.push_back(0.5f * (v[a] + v[b]));
            return midpoints[key] = std::uint32_t(v.size() - 1);
        };
        std::vector<std::array<std::uint32_t, 3>> finer;
        for (const auto& f : faces) {
            const std::uint32_t ab = midpoint(f[0], f[1]);
            const std::uint32_t bc = midpoint(f[1], f[2]);
            const std::uint32_t ca = midpoint(f[2], f[0]);
            finer.insert(finer.end(),
                         {{f[0], ab, ca}, {f[1], bc, ab}, {f[2], ca, bc}, {ab, bc, ca}});
        }
        faces = std::move(finer);
    }
    for (glm::vec3& p : v) {
        p = glm::normalize(p);
    }
    s.vertices = v;
    for (const auto& f : faces) { // reversed winding: the faces look inwards
        s.indices.insert(s.indices.end(), {f[0], f[2], f[1]});
        s.material_of.push_back(inside);
    }
    s.camera = {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}, 60.0f};
    s.width = 48;
    s.height = 48;
    return s;
}

} // namespace

std::uint64_t fingerprint(const Scene& scene) {
    rlpg::detail::Fnv1a hash;
    for (const glm::vec3& v : scene.vertices) {
        hash.add(v);
    }
    for (const std::uint32_t i : scene.indices) {
        hash.add(i);
    }
    for (const std::uint32_t m : scene.material_of) {
        hash.add(m);
    }
    return hash.value();
}

std::size_t triangles_without_area(const Scene& scene, std::size_t first) {
    std::size_t count = 0;
    for (std::size_t t = first; t < scene.triangle_count(); ++t) {
        const glm::vec3 v0 = scene.vertex(t, 0);
        count += glm::cross(scene.vertex(t, 1) - v0, scene.vertex(t, 2) - v0) == glm::vec3(0.0f);
    }
    return count;
}

std::optional<std::string> geometry_problem(const Scene& scene) {
    const std::size_t flat = triangles_without_area(scene);
    if (flat == scene.triangle_count()) {
        return "the scene's " + std::to_string(flat) +
               " triangles all have no area (degenerate, or too small for floats)";
    }
    Bounds bounds;
    for (const glm::vec3& v : scene.vertices) {
        bounds.grow(v);
    }
    if (!std::isfinite(bounds.diagonal())) {
        return "the scene is too large for float arithmetic (the square of its diagonal "
               "overflows): scale it down";
    }
    return std::nullopt;
}

const std::vector<std::string>& builtin_scene_names() {
    static const std::vector<std::string> names{"cornell", "door", "furnace", "window"};
    return names;
}

Scene builtin_scene(const std::string& name) {
    if (name == "cornell") {
        return cornell();
    }
    if (name == "door") {
        return door();
    }
    if (name == "furnace") {
        return furnace();
    }
    if (name == "window") {
        return window();
    }
    throw std::invalid_argument("unknown scene '" + name +
                                "' (built-in: cornell, door, furnace, window)");
}

} // namespace pt
