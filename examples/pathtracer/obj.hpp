#pragma once
// Wavefront OBJ meshes (tinyobjloader): as a shape inside a Mitsuba scene, and as a scene of
// their own with MTL materials (Kd, map_Kd, Ke) and a camera framing them.

#include <string>

#include <glm/mat4x4.hpp>

#include "scene.hpp"

namespace pt {

/// Appends the file's triangles placed by to_world, all with `material`, keeping texture
/// coordinates and, unless face_normals, the file's vertex normals. Returns the number of
/// triangles added; throws SceneFileError naming the file.
std::size_t append_obj(Scene& scene, const std::string& path, const glm::mat4& to_world,
                       bool face_normals, std::uint32_t material);

/// A plain .obj with its .mtl as a scene: diffuse Kd (or map_Kd), emission Ke; the camera looks
/// at the bounds' centre from +z far enough to see them whole, with a 40 degree field of view.
[[nodiscard]] Scene load_obj_scene(const std::string& path);

} // namespace pt
