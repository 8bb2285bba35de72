#include "obj.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tiny_obj_loader.h>

namespace pt {
namespace {

/// tinyobjloader reads a coordinate written `nan` or `inf` (or too large for a float) as 0,
/// and a face index past 2^31 - 1 as another (it wraps): refuse them first, with their line.
void check_numbers(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    long long vertices = 0;
    for (int number = 1; std::getline(in, line); ++number) {
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        const auto refuse = [&](const std::string& token, const std::string& what) {
            throw SceneFileError(path + ":" + std::to_string(number) + ": '" + token + "' in a '" +
                                 keyword + "' line " + what);
        };
        if (keyword == "f") {
            for (std::string token; words >> token;) {
                // vertex/uv/normal, the latter two optional; the vertex must exist by now.
                std::istringstream parts(token);
                std::string part;
                for (int k = 0; std::getline(parts, part, '/'); ++k) {
                    if (part.empty() && k > 0) {
                        continue;
                    }
                    char* end = nullptr;
                    errno = 0;
                    const long long index = std::strtoll(part.c_str(), &end, 10);
                    if (*end != '\0' || part.empty() || errno == ERANGE ||
                        index > std::numeric_limits<int>::max() ||
                        index < -std::numeric_limits<int>::max()) {
                        refuse(token, "is not an index an OBJ file can hold (1 to 2^31 - 1, or "
                                      "negative for one counted back)");
                    }
                    if (k == 0 && (index == 0 || index > vertices || index < -vertices)) {
                        refuse(token, "refers to no vertex (" + std::to_string(vertices) +
                                          " given so far)");
                    }
                }
            }
            continue;
        }
        if (keyword != "v" && keyword != "vn" && keyword != "vt") {
            continue;
        }
        vertices += keyword == "v";
        for (std::string token; words >> token;) {
            char* end = nullptr;
            const float value = std::strtof(token.c_str(), &end);
            if (*end != '\0' || !std::isfinite(value)) {
                refuse(token, "is not a finite number");
            }
        }
    }
}

tinyobj::ObjReader read(const std::string& path, bool with_materials,
                        std::vector<std::string>& warnings) {
    if (!file_exists(path)) {
        throw SceneFileError(path + ": not a readable file");
    }
    check_numbers(path);
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.mtl_search_path = std::filesystem::path(path).parent_path().string();
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config)) {
        throw SceneFileError(path + ": " + reader.Error());
    }
    if (with_materials) { // tinyobjloader's warnings, a missing mtllib among them, one a line
        std::istringstream lines(reader.Warning());
        for (std::string line; std::getline(lines, line);) {
            if (!line.empty()) {
                warnings.push_back(path + ": " + line);
            }
        }
    }
    return reader;
}

/// The file's faces as a mesh in its own space, one corner per face corner (OBJ indexes
/// positions, uvs and normals apart); material_of(shape, face) gives each face's material.
template <class MaterialOf>
Mesh mesh_of(const std::string& path, const tinyobj::ObjReader& reader, bool face_normals,
             MaterialOf material_of, std::vector<std::string>& warnings) {
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    const bool has_uvs = !attrib.texcoords.empty();
    const bool has_normals = !face_normals && !attrib.normals.empty();
    const auto vertex_count = attrib.vertices.size() / 3;
    // An out-of-range attribute index reads as none: uv (0, 0), the face's own normal.
    const auto attribute = [](const std::vector<float>& values, int index, std::size_t size) {
        return index >= 0 && size * std::size_t(index) + size <= values.size()
                   ? &values[size * std::size_t(index)]
                   : nullptr;
    };
    Mesh mesh;
    std::size_t degenerate = 0;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        for (std::size_t face = 0; face < shape.mesh.num_face_vertices.size(); ++face) {
            if (shape.mesh.num_face_vertices[face] != 3) {
                throw SceneFileError(path + ": a face of shape '" + shape.name +
                                     "' could not be triangulated");
            }
            const auto first = std::uint32_t(mesh.positions.size());
            for (std::size_t corner = 0; corner < 3; ++corner) {
                const tinyobj::index_t& index = shape.mesh.indices[3 * face + corner];
                if (index.vertex_index < 0 || std::size_t(index.vertex_index) >= vertex_count) {
                    throw SceneFileError(path + ": a face refers to a missing vertex");
                }
                const float* v = &attrib.vertices[3 * std::size_t(index.vertex_index)];
                if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
                    throw SceneFileError(path + ": a vertex is not finite");
                }
                mesh.positions.emplace_back(v[0], v[1], v[2]);
                if (has_uvs) {
                    const float* t = attribute(attrib.texcoords, index.texcoord_index, 2);
                    mesh.uvs.push_back(t ? glm::vec2(t[0], t[1]) : glm::vec2(0.0f));
                }
                if (has_normals) {
                    const float* n = attribute(attrib.normals, index.normal_index, 3);
                    mesh.normals.push_back(n ? glm::vec3(n[0], n[1], n[2]) : glm::vec3(0.0f));
                }
            }
            const glm::vec3* corners = &mesh.positions[first];
            degenerate +=
                glm::cross(corners[1] - corners[0], corners[2] - corners[0]) == glm::vec3(0.0f);
            mesh.faces.push_back({first, first + 1, first + 2});
            mesh.materials.push_back(material_of(shape, face));
        }
    }
    if (mesh.faces.empty()) {
        throw SceneFileError(path + ": the mesh has no faces");
    }
    if (degenerate > 0) { // kept, but no ray ever hits them
        warnings.push_back(path + ": " + std::to_string(degenerate) + " of " +
                           std::to_string(mesh.faces.size()) + " faces have no area");
    }
    return mesh;
}

} // namespace

std::size_t append_obj(Scene& scene, const std::string& path, const glm::mat4& to_world,
                       bool face_normals, std::uint32_t material) {
    const Mesh mesh = mesh_of(
        path, read(path, false, scene.warnings), face_normals,
        [&](const tinyobj::shape_t&, std::size_t) { return material; }, scene.warnings);
    scene.add_mesh(mesh, to_world);
    return mesh.faces.size();
}

Scene load_obj_scene(const std::string& path) {
    Scene scene;
    const tinyobj::ObjReader reader = read(path, true, scene.warnings);
    scene.name = std::filesystem::path(path).stem().string();
    const std::string folder = std::filesystem::path(path).parent_path().string();
    std::map<std::string, int> textures;
    for (const tinyobj::material_t& m : reader.GetMaterials()) {
        Material material;
        material.albedo = glm::clamp(Colour(m.diffuse[0], m.diffuse[1], m.diffuse[2]), 0.0f, 1.0f);
        material.emission = glm::max(Colour(m.emission[0], m.emission[1], m.emission[2]), 0.0f);
        if (!m.diffuse_texname.empty()) {
            const auto [at, inserted] = textures.emplace(m.diffuse_texname, 0);
            if (inserted) {
                const std::string file =
                    (std::filesystem::path(folder) / m.diffuse_texname).string();
                try {
                    scene.textures.push_back(load_bitmap(file));
                } catch (const std::runtime_error& e) {
                    throw SceneFileError(path + ": material '" + m.name + "': " + e.what());
                }
                at->second = int(scene.textures.size() - 1);
            }
            material.texture = at->second;
        }
        scene.add_material(material);
    }
    const auto fallback = std::uint32_t(scene.materials.size());
    scene.add_mesh(mesh_of(
                       path, reader, false,
                       [&](const tinyobj::shape_t& shape, std::size_t face) {
                           const int id = shape.mesh.material_ids[face];
                           return id >= 0 && std::size_t(id) < fallback ? std::uint32_t(id)
                                                                        : fallback;
                       },
                       scene.warnings),
                   glm::mat4(1.0f));
    scene.add_material(Material{}); // faces without a material: grey diffuse
    if (const std::optional<std::string> problem = geometry_problem(scene)) {
        throw SceneFileError(path + ": " + *problem);
    }
    Bounds bounds;
    for (const glm::vec3& v : scene.vertices) {
        bounds.grow(v);
    }
    const glm::vec3 centre = 0.5f * (bounds.lo + bounds.hi);
    const float radius = std::max(0.5f * bounds.diagonal(), 1e-30f);
    scene.camera.fov_degrees = 40.0f;
    scene.camera.fov_axis = FovAxis::y;
    scene.camera.target = centre;
    scene.camera.position = centre + glm::vec3(0.0f, 0.0f, radius / std::sin(20.0f * pi / 180.0f));
    scene.width = 512;
    scene.height = 384;
    return scene;
}

} // namespace pt
