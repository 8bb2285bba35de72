#pragma once
// Scene files in Mitsuba 3 XML: the subset the shared Cornell box uses. Supported: <default>
// and $name substitution; a perspective sensor (fov, fov_axis, to_world, hdrfilm width and
// height); rectangle and cube shapes with to_world; diffuse BSDFs with rgb reflectance, plain
// or inside twosided, by id and ref or inline; area emitters with rgb radiance. Transforms:
// matrix, translate, scale, rotate, lookat. Everything else is an error naming the element and
// its line, except what a renderer may ignore (integrator, sampler, reconstruction filter,
// output formats), which is a warning on stderr.

#include <stdexcept>
#include <string>

#include "scene.hpp"

namespace pt {

struct SceneFileError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// Throws SceneFileError with "file:line: what" for anything it cannot load faithfully.
[[nodiscard]] Scene load_mitsuba(const std::string& path);

} // namespace pt
