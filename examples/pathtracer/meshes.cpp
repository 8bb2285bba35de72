#include "meshes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include <glm/geometric.hpp>
#include <zlib.h>

namespace pt {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw SceneFileError(path + ": " + what);
}

/// Vertex indices: within the mesh, else the file is refused.
void check_faces(const Mesh& mesh, const std::string& path) {
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        for (const std::uint32_t i : mesh.faces[f]) {
            if (i >= mesh.positions.size()) {
                fail(path, "face " + std::to_string(f) + " refers to vertex " + std::to_string(i) +
                               " of " + std::to_string(mesh.positions.size()));
            }
        }
    }
    for (const glm::vec3& p : mesh.positions) {
        if (!std::isfinite(double(p.x) + p.y + p.z)) { // in double: large ones do not overflow
            fail(path, "a vertex position is not finite");
        }
    }
}

// ---- PLY ---------------------------------------------------------------------------------

enum class PlyType { i8, u8, i16, u16, i32, u32, f32, f64 };

std::optional<PlyType> ply_type(const std::string& name) {
    static const std::array<std::pair<const char*, PlyType>, 16> names{{
        {"char", PlyType::i8},
        {"int8", PlyType::i8},
        {"uchar", PlyType::u8},
        {"uint8", PlyType::u8},
        {"short", PlyType::i16},
        {"int16", PlyType::i16},
        {"ushort", PlyType::u16},
        {"uint16", PlyType::u16},
        {"int", PlyType::i32},
        {"int32", PlyType::i32},
        {"uint", PlyType::u32},
        {"uint32", PlyType::u32},
        {"float", PlyType::f32},
        {"float32", PlyType::f32},
        {"double", PlyType::f64},
        {"float64", PlyType::f64},
    }};
    for (const auto& [n, t] : names) {
        if (name == n) {
            return t;
        }
    }
    return std::nullopt;
}

struct PlyProperty {
    std::string name;
    PlyType type;
    std::optional<PlyType> list_count; ///< set for a list: the type of its length
};

struct PlyElement {
    std::string name;
    std::uint64_t count;
    std::vector<PlyProperty> properties;
};

enum class PlyFormat { ascii, little_endian, big_endian };

/// The body's values, one at a time, as doubles (every PLY type fits one exactly).
class PlyValues {
  public:
    PlyValues(std::istream& in, PlyFormat format, const std::string& path)
        : in_(in), format_(format), path_(path) {}

    double next(PlyType type) {
        if (format_ == PlyFormat::ascii) {
            std::string token;
            if (!(in_ >> token)) {
                fail(path_, "the file ends before its elements do");
            }
            char* end = nullptr;
            const double v = std::strtod(token.c_str(), &end);
            if (end != token.c_str() + token.size() || !std::isfinite(v) ||
                (type != PlyType::f32 && type != PlyType::f64 && v != std::floor(v))) {
                fail(path_, "'" + token + "' is not a value of its property");
            }
            return v;
        }
        switch (type) {
        case PlyType::i8:
            return binary<std::int8_t>();
        case PlyType::u8:
            return binary<std::uint8_t>();
        case PlyType::i16:
            return binary<std::int16_t>();
        case PlyType::u16:
            return binary<std::uint16_t>();
        case PlyType::i32:
            return binary<std::int32_t>();
        case PlyType::u32:
            return binary<std::uint32_t>();
        case PlyType::f32:
            return binary<float>();
        default:
            return binary<double>();
        }
    }

  private:
    template <class T>
    double binary() {
        std::array<char, sizeof(T)> bytes;
        if (!in_.read(bytes.data(), std::streamsize(bytes.size()))) {
            fail(path_, "the file ends before its elements do");
        }
        const std::uint16_t probe = 1;
        const bool little_host = *reinterpret_cast<const unsigned char*>(&probe) == 1;
        if (little_host != (format_ == PlyFormat::little_endian)) {
            std::reverse(bytes.begin(), bytes.end());
        }
        T value;
        std::memcpy(&value, bytes.data(), sizeof(T));
        return double(value);
    }

    std::istream& in_;
    PlyFormat format_;
    const std::string& path_;
};

/// The header, up to and including end_header.
std::vector<PlyElement> ply_header(std::istream& in, PlyFormat& format, const std::string& path) {
    std::string line;
    const auto next_line = [&] {
        if (!std::getline(in, line)) {
            fail(path, "the header has no end_header");
        }
        if (!line.empty() && line.back() == '\r') {
            line.pop_back();
        }
    };
    next_line();
    if (line != "ply") {
        fail(path, "not a PLY file (its first line is not 'ply')");
    }
    std::vector<PlyElement> elements;
    bool has_format = false;
    for (next_line(); line != "end_header"; next_line()) {
        std::istringstream words(line);
        std::string keyword;
        words >> keyword;
        if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) {
            continue;
        }
        if (keyword == "format") {
            std::string name;
            std::string version;
            words >> name >> version;
            if (version != "1.0") {
                fail(path, "PLY version '" + version + "' (1.0 is supported)");
            }
            if (name == "ascii") {
                format = PlyFormat::ascii;
            } else if (name == "binary_little_endian") {
                format = PlyFormat::little_endian;
            } else if (name == "binary_big_endian") {
                format = PlyFormat::big_endian;
            } else {
                fail(path, "unknown PLY format '" + name + "'");
            }
            has_format = true;
        } else if (keyword == "element") {
            PlyElement e;
            if (!(words >> e.name >> e.count)) {
                fail(path, "'" + line + "' is not 'element NAME COUNT'");
            }
            elements.push_back(e);
        } else if (keyword == "property") {
            if (elements.empty()) {
                fail(path, "a property before any element");
            }
            PlyProperty p;
            std::string type;
            words >> type;
            if (type == "list") {
                std::string count_type;
                words >> count_type >> type;
                p.list_count = ply_type(count_type);
                if (!p.list_count || *p.list_count == PlyType::f32 ||
                    *p.list_count == PlyType::f64) {
                    fail(path, "a list's length must be an integer type, not '" + count_type + "'");
                }
            }
            const std::optional<PlyType> t = ply_type(type);
            if (!t || !(words >> p.name)) {
                fail(path, "'" + line + "' is not a property of a known type");
            }
            p.type = *t;
            elements.back().properties.push_back(p);
        } else {
            fail(path, "unknown header line '" + line + "'");
        }
    }
    if (!has_format) {
        fail(path, "the header has no format line");
    }
    return elements;
}

/// The property's index among the element's, if it has one of `names` that is not a list.
std::optional<std::size_t> scalar_property(const PlyElement& e,
                                           std::initializer_list<const char*> names) {
    for (const char* name : names) {
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
            if (e.properties[i].name == name && !e.properties[i].list_count) {
                return i;
            }
        }
    }
    return std::nullopt;
}

// ---- serialized --------------------------------------------------------------------------

/// Reads a zlib stream from `compressed` on demand.
class Inflater {
  public:
    Inflater(const unsigned char* compressed, std::size_t size, const std::string& path)
        : path_(path), remaining_(size) {
        stream_.next_in = const_cast<unsigned char*>(compressed);
        stream_.avail_in = uInt(std::min<std::size_t>(size, std::numeric_limits<uInt>::max()));
        remaining_ -= stream_.avail_in;
        if (inflateInit(&stream_) != Z_OK) {
            fail(path_, "zlib cannot start");
        }
    }
    ~Inflater() { inflateEnd(&stream_); }
    Inflater(const Inflater&) = delete;
    Inflater& operator=(const Inflater&) = delete;

    void read(void* out, std::size_t bytes) {
        stream_.next_out = static_cast<unsigned char*>(out);
        while (bytes > 0) {
            const auto chunk = uInt(std::min<std::size_t>(bytes, std::numeric_limits<uInt>::max()));
            stream_.avail_out = chunk;
            const int status = inflate(&stream_, Z_NO_FLUSH);
            bytes -= chunk - stream_.avail_out;
            if (bytes > 0 && stream_.avail_in == 0 && remaining_ > 0) {
                stream_.avail_in =
                    uInt(std::min<std::size_t>(remaining_, std::numeric_limits<uInt>::max()));
                remaining_ -= stream_.avail_in;
                continue;
            }
            if (bytes > 0 && status != Z_OK) {
                fail(path_, "the compressed mesh is truncated or corrupt");
            }
        }
    }
    template <class T>
    T value() {
        T v;
        read(&v, sizeof(v));
        return v;
    }
    /// The stream ends here and its checksum holds: a flipped bit is refused, not rendered.
    void finish() {
        unsigned char extra = 0;
        for (;;) {
            stream_.next_out = &extra;
            stream_.avail_out = 1;
            const int status = inflate(&stream_, Z_NO_FLUSH);
            if (status == Z_STREAM_END && stream_.avail_out == 1) {
                return;
            }
            if (status == Z_OK && stream_.avail_out == 1 && stream_.avail_in == 0 &&
                remaining_ > 0) {
                stream_.avail_in =
                    uInt(std::min<std::size_t>(remaining_, std::numeric_limits<uInt>::max()));
                remaining_ -= stream_.avail_in;
                continue;
            }
            fail(path_, stream_.avail_out == 0
                            ? "the compressed mesh holds more than its header says: it is corrupt"
                            : "the compressed mesh fails its checksum or is truncated: it is "
                              "corrupt");
        }
    }
    /// Decompressed bytes still to come cannot exceed this: deflate expands at most 1032:1.
    [[nodiscard]] double bound() const {
        return 1032.0 * (double(stream_.avail_in) + double(remaining_)) + 1024.0;
    }

  private:
    const std::string& path_;
    z_stream stream_{};
    std::size_t remaining_;
};

template <class T>
T little_endian_at(const std::vector<unsigned char>& bytes, std::size_t at) {
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        v = T(v | T(T(bytes[at + i]) << (8 * i)));
    }
    return v;
}

/// `count` values of type T from the stream, as Out, a chunk at a time: the memory follows
/// what the stream holds, not what a corrupt header claims.
template <class T, class Out = T>
std::vector<Out> read_values(Inflater& z, std::uint64_t count) {
    constexpr std::uint64_t chunk = 1 << 20;
    std::vector<Out> out;
    std::vector<T> buffer;
    for (std::uint64_t done = 0; done < count; done += chunk) {
        buffer.resize(std::size_t(std::min(chunk, count - done)));
        z.read(buffer.data(), buffer.size() * sizeof(T));
        out.insert(out.end(), buffer.begin(), buffer.end());
    }
    return out;
}

/// count floats or doubles, as floats.
std::vector<float> read_reals(Inflater& z, std::uint64_t count, bool doubles) {
    return doubles ? read_values<double, float>(z, count) : read_values<float>(z, count);
}

} // namespace

namespace {

/// The records of one PLY element: vertices (positions, normals, uvs) or faces (fanned into
/// triangles) into the mesh; other elements are read past.
void read_ply_element(PlyValues& values, const PlyElement& e, std::uint64_t vertex_count,
                      Mesh& mesh, const std::string& path) {
    std::array<std::optional<std::size_t>, 3> xyz{};
    std::array<std::optional<std::size_t>, 3> normal{};
    std::array<std::optional<std::size_t>, 2> uv{};
    std::optional<std::size_t> indices;
    if (e.name == "vertex") {
        xyz = {scalar_property(e, {"x"}), scalar_property(e, {"y"}), scalar_property(e, {"z"})};
        if (!xyz[0] || !xyz[1] || !xyz[2]) {
            fail(path, "the vertex element needs properties x, y and z");
        }
        normal = {scalar_property(e, {"nx"}), scalar_property(e, {"ny"}),
                  scalar_property(e, {"nz"})};
        uv = {scalar_property(e, {"u", "s", "texture_u", "texture_s"}),
              scalar_property(e, {"v", "t", "texture_v", "texture_t"})};
    } else if (e.name == "face") {
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
            const PlyProperty& p = e.properties[i];
            if ((p.name == "vertex_indices" || p.name == "vertex_index") && p.list_count) {
                indices = i;
            }
        }
        if (!indices) {
            fail(path, "the face element needs a list property vertex_indices");
        }
    }
    const bool with_normals = normal[0] && normal[1] && normal[2];
    const bool with_uvs = uv[0] && uv[1];
    std::vector<double> record(e.properties.size());
    std::vector<std::uint32_t> corners;
    for (std::uint64_t r = 0; r < e.count; ++r) {
        for (std::size_t i = 0; i < e.properties.size(); ++i) {
            const PlyProperty& p = e.properties[i];
            if (!p.list_count) {
                record[i] = values.next(p.type);
                continue;
            }
            const double n = values.next(*p.list_count);
            if (n < 0) {
                fail(path, "a list of negative length");
            }
            corners.clear();
            for (double k = 0; k < n; ++k) {
                const double v = values.next(p.type);
                if (indices == i && (v < 0 || v >= double(vertex_count))) {
                    fail(path, "face " + std::to_string(r) + " refers to vertex " +
                                   std::to_string(std::int64_t(v)) + " of " +
                                   std::to_string(vertex_count));
                }
                corners.push_back(std::uint32_t(v));
            }
            if (indices == i) {
                if (corners.size() < 3) {
                    fail(path, "face " + std::to_string(r) + " has fewer than 3 corners");
                }
                for (std::size_t k = 1; k + 1 < corners.size(); ++k) {
                    mesh.faces.push_back({corners[0], corners[k], corners[k + 1]});
                }
            }
        }
        if (e.name == "vertex") {
            const auto at = [&](const std::optional<std::size_t>& i) { return float(record[*i]); };
            mesh.positions.emplace_back(at(xyz[0]), at(xyz[1]), at(xyz[2]));
            if (with_normals) {
                mesh.normals.emplace_back(at(normal[0]), at(normal[1]), at(normal[2]));
            }
            if (with_uvs) {
                mesh.uvs.emplace_back(at(uv[0]), at(uv[1]));
            }
        }
    }
}

} // namespace

Mesh read_ply(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        fail(path, "cannot open it");
    }
    PlyFormat format = PlyFormat::ascii;
    const std::vector<PlyElement> elements = ply_header(in, format, path);
    const auto vertex_element = std::find_if(
        elements.begin(), elements.end(), [](const PlyElement& e) { return e.name == "vertex"; });
    if (vertex_element == elements.end()) {
        fail(path, "no vertex element");
    }
    for (const PlyElement& e : elements) {
        if ((e.name == "vertex" || e.name == "face") && e.count > max_mesh_size) {
            fail(path, std::to_string(e.count) + " " + e.name + " records: more than the " +
                           std::to_string(max_mesh_size) + " a mesh may have here");
        }
    }
    Mesh mesh;
    PlyValues values(in, format, path);
    for (const PlyElement& e : elements) {
        read_ply_element(values, e, vertex_element->count, mesh, path);
    }
    check_faces(mesh, path);
    return mesh;
}

namespace {

/// Where mesh `shape_index` of a serialized file starts, and the file's version.
std::pair<std::size_t, std::uint16_t> serialized_mesh_at(const std::vector<unsigned char>& bytes,
                                                         std::uint32_t shape_index,
                                                         const std::string& path) {
    const auto header_at = [&](std::size_t at) {
        if (at + 4 > bytes.size() || little_endian_at<std::uint16_t>(bytes, at) != 0x041C) {
            fail(path, "not a Mitsuba serialized mesh (no format id 0x041C)");
        }
        const auto version = little_endian_at<std::uint16_t>(bytes, at + 2);
        if (version != 3 && version != 4) {
            fail(path, "serialized version " + std::to_string(version) + " (3 and 4 are read)");
        }
        return version;
    };
    const std::uint16_t version = header_at(0);
    if (shape_index == 0) {
        return {0, version};
    }
    // The dictionary at the end: an offset per mesh (64 bits from version 4), then the number
    // of meshes.
    const std::size_t entry = version == 4 ? 8 : 4;
    const std::uint32_t count =
        bytes.size() >= 8 ? little_endian_at<std::uint32_t>(bytes, bytes.size() - 4) : 0;
    if (std::uint64_t(count) * entry + 4 > bytes.size()) {
        fail(path, "its dictionary of meshes at the end is corrupt or cut off (it claims " +
                       std::to_string(count) + " meshes in " + std::to_string(bytes.size()) +
                       " bytes): is the file truncated?");
    }
    if (shape_index >= count) {
        fail(path, "shape_index " + std::to_string(shape_index) + " but the file holds " +
                       std::to_string(count) + " meshes");
    }
    const std::size_t at = bytes.size() - 4 - entry * (count - shape_index);
    const std::uint64_t found = version == 4 ? little_endian_at<std::uint64_t>(bytes, at)
                                             : little_endian_at<std::uint32_t>(bytes, at);
    if (found > bytes.size() || header_at(std::size_t(found)) != version) {
        fail(path, "the dictionary's offset of mesh " + std::to_string(shape_index) +
                       " points to no mesh of this version");
    }
    return {std::size_t(found), version};
}

} // namespace

Mesh read_serialized(const std::string& path, std::uint32_t shape_index) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        fail(path, "cannot open it");
    }
    const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                           std::istreambuf_iterator<char>());
    const auto [offset, version] = serialized_mesh_at(bytes, shape_index, path);
    Inflater z(bytes.data() + offset + 4, bytes.size() - offset - 4, path);
    const auto flags = z.value<std::uint32_t>();
    if (version == 4) {
        for (int length = 0; z.value<char>() != 0; ++length) { // the mesh's name
            if (length > 4096) {
                fail(path, "a mesh name longer than 4096 bytes: the data is corrupt");
            }
        }
    }
    const auto vertex_count = z.value<std::uint64_t>();
    const auto face_count = z.value<std::uint64_t>();
    const bool doubles = (flags & 0x2000u) != 0;
    const bool normals = (flags & 0x0001u) != 0;
    const bool uvs = (flags & 0x0002u) != 0;
    const bool colours = (flags & 0x0008u) != 0;
    const double real = doubles ? 8.0 : 4.0;
    const double expected =
        double(vertex_count) * real * (3 + 3 * normals + 2 * uvs + 3 * colours) +
        double(face_count) * 12.0;
    if (expected > z.bound()) {
        fail(path, std::to_string(vertex_count) + " vertices and " + std::to_string(face_count) +
                       " triangles cannot be in this file: it is corrupt");
    }
    if (vertex_count > max_mesh_size || face_count > max_mesh_size) {
        fail(path, std::to_string(vertex_count) + " vertices and " + std::to_string(face_count) +
                       " triangles: more than the " + std::to_string(max_mesh_size) +
                       " of each a mesh may have here");
    }
    Mesh mesh;
    const std::vector<float> p = read_reals(z, 3 * vertex_count, doubles);
    for (std::size_t i = 0; i < vertex_count; ++i) {
        mesh.positions.emplace_back(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    }
    if (normals) {
        const std::vector<float> n = read_reals(z, 3 * vertex_count, doubles);
        if ((flags & 0x0010u) == 0) { // else flagged for face normals
            for (std::size_t i = 0; i < vertex_count; ++i) {
                mesh.normals.emplace_back(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
            }
        }
    }
    if (uvs) {
        const std::vector<float> t = read_reals(z, 2 * vertex_count, doubles);
        for (std::size_t i = 0; i < vertex_count; ++i) {
            mesh.uvs.emplace_back(t[2 * i], t[2 * i + 1]);
        }
    }
    if (colours) {
        (void)read_reals(z, 3 * vertex_count, doubles);
    }
    const std::vector<std::uint32_t> corners = read_values<std::uint32_t>(z, 3 * face_count);
    z.finish();
    for (std::size_t f = 0; f < face_count; ++f) {
        mesh.faces.push_back({corners[3 * f], corners[3 * f + 1], corners[3 * f + 2]});
    }
    check_faces(mesh, path);
    return mesh;
}

void add_vertex_normals(Mesh& mesh) {
    mesh.normals.assign(mesh.positions.size(), glm::vec3(0.0f));
    for (const auto& f : mesh.faces) {
        const glm::vec3 n = glm::cross(mesh.positions[f[1]] - mesh.positions[f[0]],
                                       mesh.positions[f[2]] - mesh.positions[f[0]]);
        const float length = glm::length(n);
        if (!(length > 0.0f)) {
            continue;
        }
        for (int k = 0; k < 3; ++k) {
            const glm::vec3 a =
                mesh.positions[f[std::size_t(k + 1) % 3]] - mesh.positions[f[std::size_t(k)]];
            const glm::vec3 b =
                mesh.positions[f[std::size_t(k + 2) % 3]] - mesh.positions[f[std::size_t(k)]];
            const float la = glm::length(a);
            const float lb = glm::length(b);
            if (la > 0.0f && lb > 0.0f) {
                const float angle = std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0f, 1.0f));
                mesh.normals[f[std::size_t(k)]] += angle * (n / length);
            }
        }
    }
    // A vertex of no face, or whose faces cancel, keeps a zero normal: its faces' own.
}

} // namespace pt
