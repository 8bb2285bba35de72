#include "obj.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>
#include <tiny_obj_loader.h>

namespace pt {
namespace {

tinyobj::ObjReader read(const std::string& path, bool with_materials) {
    if (!std::filesystem::is_regular_file(path)) {
        throw SceneFileError(path + ": not a readable file");
    }
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.mtl_search_path = std::filesystem::path(path).parent_path().string();
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config)) {
        throw SceneFileError(path + ": " + reader.Error());
    }
    if (with_materials && !reader.Warning().empty()) {
        std::fprintf(stderr, "rlpg-render: warning: %s: %s", path.c_str(),
                     reader.Warning().c_str());
    }
    return reader;
}

/// Appends one shape's faces; material_of(face) gives each face's material.
template <class MaterialOf>
std::size_t append_faces(Scene& scene, const std::string& path, const tinyobj::ObjReader& reader,
                         const glm::mat4& to_world, bool face_normals, MaterialOf material_of) {
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(to_world)));
    const bool mirrored = glm::determinant(glm::mat3(to_world)) < 0.0f;
    const bool has_uv = !attrib.texcoords.empty();
    const bool has_normals = !face_normals && !attrib.normals.empty();
    scene.pad_vertex_attributes(has_uv, has_normals);
    const bool with_uvs = has_uv || !scene.uvs.empty();
    const bool with_normals = has_normals || !scene.normals.empty();
    const auto vertex_count = attrib.vertices.size() / 3;
    std::size_t added = 0;
    for (const tinyobj::shape_t& shape : reader.GetShapes()) {
        const auto& indices = shape.mesh.indices;
        for (std::size_t face = 0; face < shape.mesh.num_face_vertices.size(); ++face) {
            if (shape.mesh.num_face_vertices[face] != 3) {
                throw SceneFileError(path + ": a face of shape '" + shape.name +
                                     "' could not be triangulated");
            }
            const auto first = std::uint32_t(scene.vertices.size());
            for (int corner = 0; corner < 3; ++corner) {
                const tinyobj::index_t& index = indices[3 * face + std::size_t(corner)];
                if (index.vertex_index < 0 || std::size_t(index.vertex_index) >= vertex_count) {
                    throw SceneFileError(path + ": a face refers to a missing vertex");
                }
                const float* v = &attrib.vertices[3 * std::size_t(index.vertex_index)];
                const glm::vec3 p(to_world * glm::vec4(v[0], v[1], v[2], 1.0f));
                if (!std::isfinite(p.x + p.y + p.z)) {
                    throw SceneFileError(path + ": a vertex is not finite");
                }
                scene.vertices.push_back(p);
                if (with_uvs) {
                    glm::vec2 uv(0.0f);
                    if (index.texcoord_index >= 0 &&
                        2 * std::size_t(index.texcoord_index) + 1 < attrib.texcoords.size()) {
                        const float* t = &attrib.texcoords[2 * std::size_t(index.texcoord_index)];
                        uv = {t[0], t[1]};
                    }
                    scene.uvs.push_back(uv);
                }
                if (with_normals) {
                    glm::vec3 n(0.0f);
                    if (has_normals && index.normal_index >= 0 &&
                        3 * std::size_t(index.normal_index) + 2 < attrib.normals.size()) {
                        const float* m = &attrib.normals[3 * std::size_t(index.normal_index)];
                        n = normal_matrix * glm::vec3(m[0], m[1], m[2]);
                        const float length = glm::length(n);
                        n = length > 0.0f && std::isfinite(length) ? n / length : glm::vec3(0.0f);
                    }
                    scene.normals.push_back(n);
                }
            }
            // A mirroring transform reverses the winding; normals must keep their side.
            scene.indices.insert(scene.indices.end(), {first, first + (mirrored ? 2u : 1u),
                                                       first + (mirrored ? 1u : 2u)});
            scene.material_of.push_back(material_of(shape, face));
            ++added;
        }
    }
    return added;
}

} // namespace

std::size_t append_obj(Scene& scene, const std::string& path, const glm::mat4& to_world,
                       bool face_normals, std::uint32_t material) {
    const tinyobj::ObjReader reader = read(path, false);
    const std::size_t added =
        append_faces(scene, path, reader, to_world, face_normals,
                     [&](const tinyobj::shape_t&, std::size_t) { return material; });
    if (added == 0) {
        throw SceneFileError(path + ": the mesh has no faces");
    }
    return added;
}

Scene load_obj_scene(const std::string& path) {
    const tinyobj::ObjReader reader = read(path, true);
    Scene scene;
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
    const std::size_t added = append_faces(scene, path, reader, glm::mat4(1.0f), false,
                                           [&](const tinyobj::shape_t& shape, std::size_t face) {
                                               const int id = shape.mesh.material_ids[face];
                                               return id >= 0 && std::size_t(id) < fallback
                                                          ? std::uint32_t(id)
                                                          : fallback;
                                           });
    if (added == 0) {
        throw SceneFileError(path + ": the mesh has no faces");
    }
    scene.add_material(Material{}); // faces without a material: grey diffuse
    Bounds bounds;
    for (const glm::vec3& v : scene.vertices) {
        bounds.grow(v);
    }
    const glm::vec3 centre = 0.5f * (bounds.lo + bounds.hi);
    const float radius = std::max(0.5f * bounds.diagonal(), 1e-30f);
    scene.camera.vertical_fov_degrees = 40.0f;
    scene.camera.target = centre;
    scene.camera.position = centre + glm::vec3(0.0f, 0.0f, radius / std::sin(20.0f * pi / 180.0f));
    scene.width = 512;
    scene.height = 384;
    return scene;
}

} // namespace pt
