// The path tracer's scene loaders on any bytes: the first byte picks the reader (Mitsuba XML,
// an OBJ scene, PLY, serialized), the rest is the file. Each refuses with a SceneFileError or
// yields geometry whose indices, vertices and materials hold together and whose BVH builds;
// never a crash, a hang or an allocation that the file's size does not pay for. XML inputs
// may name mesh.obj, mesh.ply and mesh.serialized, valid files written beside them.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>
#include <zlib.h>

#include "bvh.hpp"
#include "fuzz_input.hpp"
#include "meshes.hpp"
#include "mitsuba.hpp"
#include "obj.hpp"
#include "scene.hpp"

namespace {

const std::filesystem::path& folder() {
    static const std::filesystem::path dir = [] {
        const auto d = std::filesystem::temp_directory_path() /
                       ("rlpg-fuzz-scene-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

std::string write(const std::string& name, const std::string& bytes) {
    const std::string path = (folder() / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

template <class T>
void put(std::string& out, T value) {
    out.append(reinterpret_cast<const char*>(&value), sizeof(value));
}

/// The meshes an XML input may name: a quad each, in every format.
void write_meshes() {
    write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1 2 3 4\n");
    write("mesh.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                      "property float y\nproperty float z\nelement face 1\n"
                      "property list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n");
    std::string payload;
    put(payload, std::uint32_t(0x1000));
    payload += std::string("quad") + '\0';
    put(payload, std::uint64_t(4));
    put(payload, std::uint64_t(2));
    for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) {
        put(payload, v);
    }
    for (const std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) {
        put(payload, i);
    }
    std::vector<unsigned char> packed(compressBound(uLong(payload.size())));
    uLongf size = uLongf(packed.size());
    compress2(packed.data(), &size, reinterpret_cast<const unsigned char*>(payload.data()),
              uLong(payload.size()), 9);
    std::string file;
    put(file, std::uint16_t(0x041C));
    put(file, std::uint16_t(4));
    file.append(reinterpret_cast<const char*>(packed.data()), size);
    write("mesh.serialized", file);
}

void check_mesh(const pt::Mesh& mesh) {
    for (const auto& face : mesh.faces) {
        for (const std::uint32_t i : face) {
            rlpg_fuzz::require(i < mesh.positions.size(), "a face's corners are vertices");
        }
    }
    for (const glm::vec3& p : mesh.positions) {
        rlpg_fuzz::require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z),
                           "a vertex is finite");
    }
}

void check_scene(const pt::Scene& scene) {
    rlpg_fuzz::require(scene.indices.size() == 3 * scene.triangle_count(), "three per triangle");
    for (const std::uint32_t i : scene.indices) {
        rlpg_fuzz::require(i < scene.vertices.size(), "a corner is a vertex");
    }
    for (const std::uint32_t m : scene.material_of) {
        rlpg_fuzz::require(m < scene.materials.size(), "a triangle's material exists");
    }
    for (const glm::vec3& v : scene.vertices) {
        rlpg_fuzz::require(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z),
                           "a vertex is finite");
    }
    rlpg_fuzz::require(!pt::geometry_problem(scene), "a loaded scene can be rendered");
    const pt::Bvh bvh(scene);
    pt::Hit hit;
    const pt::Ray ray{scene.camera.position,
                      glm::normalize(scene.camera.target - scene.camera.position)};
    if (std::isfinite(ray.direction.x + ray.direction.y + ray.direction.z)) {
        (void)bvh.intersect(ray, std::numeric_limits<float>::infinity(), hit);
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool ready = (write_meshes(), true);
    (void)ready;
    if (size == 0) {
        return 0;
    }
    const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        switch (data[0] % 4) {
        case 0:
            check_scene(pt::load_mitsuba(write("scene.xml", bytes)));
            break;
        case 1:
            check_scene(pt::load_obj_scene(write("fuzz.obj", bytes)));
            break;
        case 2:
            check_mesh(pt::read_ply(write("fuzz.ply", bytes)));
            break;
        default:
            check_mesh(pt::read_serialized(write("fuzz.serialized", bytes), data[0] / 4 % 4));
            break;
        }
    } catch (const pt::SceneFileError&) {
        // refused by name: the outcome the loaders document
    }
    return 0;
}
