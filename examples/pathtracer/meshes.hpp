#pragma once
// The mesh files Mitsuba scenes name besides OBJ: PLY (ASCII and binary, either byte order)
// and Mitsuba's own serialized format (zlib streams).

#include <cstdint>
#include <string>

#include "scene.hpp"

namespace pt {

/// The vertices, and the triangles, one PLY or serialized mesh may have here (2^27, 6 GiB of
/// scene at most): a larger count, which a corrupt header can claim, is refused by name.
inline constexpr std::uint64_t max_mesh_size = std::uint64_t(1) << 27;

/// A PLY file's positions, and its vertex normals (nx, ny, nz) and uvs (u and v, s and t, or
/// texture_u and texture_v) where it has them; polygons are fanned from their first corner
/// into triangles. Other properties and elements are skipped. Mesh::materials stays empty.
/// Throws SceneFileError "path: what" for a file that cannot be read whole and faithfully.
[[nodiscard]] Mesh read_ply(const std::string& path);

/// Mesh number `shape_index` of a Mitsuba .serialized file (format 0x041C, versions 3 and 4,
/// single or double precision; vertex colours are skipped; a mesh flagged for face normals
/// loses its vertex normals). Throws SceneFileError "path: what".
[[nodiscard]] Mesh read_serialized(const std::string& path, std::uint32_t shape_index);

/// Vertex normals for a mesh without them, as Mitsuba computes them for PLY and serialized
/// meshes: the sum of the faces' normals weighted by the angle at the vertex.
void add_vertex_normals(Mesh& mesh);

} // namespace pt
