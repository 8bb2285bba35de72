#pragma once
// Scene files in Mitsuba 3 XML: the subset the shared scenes use, and a little more. Supported:
// <default> and $name substitution; a perspective sensor (fov, fov_axis, to_world, hdrfilm
// width and height); obj, rectangle, cube and sphere shapes (tessellated) with to_world and
// face_normals; BSDFs diffuse (rgb or texture reflectance), roughconductor (alpha, ggx or
// beckmann, eta, k, specular_reflectance), dielectric (int_ior, ext_ior), twosided, by id and
// ref or inline; bitmap and checkerboard textures with to_uv; area emitters, and one constant
// or envmap environment; the integrator's max_depth and rr_depth. Transforms: matrix,
// translate, scale, rotate, lookat. Everything else is an error naming the element and its
// line, except what a renderer may ignore (an integrator's type and other properties, sampler,
// reconstruction filter, output formats, texture filter), which is a warning in
// Scene::warnings.

#include <string>

#include "scene.hpp"

namespace pt {

/// Throws SceneFileError with "file:line: what" for anything it cannot load faithfully.
[[nodiscard]] Scene load_mitsuba(const std::string& path);

} // namespace pt
