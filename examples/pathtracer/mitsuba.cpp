#include "mitsuba.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <tinyxml2.h>

namespace pt {
namespace {

using Element = tinyxml2::XMLElement;

class Loader {
  public:
    explicit Loader(std::string path) : path_(std::move(path)) {}

    Scene load() {
        if (!std::filesystem::is_regular_file(path_)) {
            throw SceneFileError(path_ + ": not a readable file");
        }
        tinyxml2::XMLDocument doc;
        if (doc.LoadFile(path_.c_str()) != tinyxml2::XML_SUCCESS) {
            throw SceneFileError(path_ + ":" + std::to_string(doc.ErrorLineNum()) + ": " +
                                 doc.ErrorStr());
        }
        const Element* root = doc.RootElement();
        if (!root || std::string(root->Name()) != "scene") {
            fail(root, "the root element must be <scene>");
        }
        scene_.name = std::filesystem::path(path_).parent_path().filename().string();
        if (scene_.name.empty()) {
            scene_.name = std::filesystem::path(path_).stem().string();
        }
        bool has_sensor = false;
        for (const Element* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
            const std::string tag = e->Name();
            if (tag == "default") {
                defaults_[attribute(e, "name")] = attribute(e, "value");
            } else if (tag == "integrator") {
                warn(e, "the integrator is the renderer's choice; ignored");
            } else if (tag == "sensor") {
                sensor(e);
                has_sensor = true;
            } else if (tag == "bsdf") {
                const std::string id = attribute(e, "id");
                named_[id] = bsdf(e);
            } else if (tag == "shape") {
                shape(e);
            } else {
                fail(e, "unsupported element <" + tag + ">");
            }
        }
        if (!has_sensor) {
            fail(root, "the scene has no <sensor>");
        }
        if (scene_.triangle_count() == 0) {
            fail(root, "the scene has no shapes");
        }
        return scene_;
    }

  private:
    [[noreturn]] void fail(const Element* e, const std::string& what) const {
        throw SceneFileError(path_ + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
    }
    void warn(const Element* e, const std::string& what) const {
        std::fprintf(stderr, "rlpg-render: warning: %s:%d: %s\n", path_.c_str(), e->GetLineNum(),
                     what.c_str());
    }

    /// An attribute with $name replaced by its <default>; missing is an error.
    std::string attribute(const Element* e, const char* name) const {
        const char* raw = e->Attribute(name);
        if (!raw) {
            fail(e, std::string("<") + e->Name() + "> needs the attribute '" + name + "'");
        }
        std::string value = raw;
        for (std::size_t at; (at = value.find('$')) != std::string::npos;) {
            std::size_t end = at + 1;
            while (end < value.size() &&
                   (std::isalnum(static_cast<unsigned char>(value[end])) || value[end] == '_')) {
                ++end;
            }
            const auto found = defaults_.find(value.substr(at + 1, end - at - 1));
            if (found == defaults_.end()) {
                fail(e, "no <default> for '" + value.substr(at, end - at) + "'");
            }
            value.replace(at, end - at, found->second);
        }
        return value;
    }

    std::vector<float> numbers(const Element* e, const char* name, std::size_t count) const {
        std::string text = attribute(e, name);
        for (char& c : text) {
            c = c == ',' ? ' ' : c;
        }
        std::istringstream in(text);
        std::vector<float> values;
        for (std::string token; in >> token;) {
            std::size_t used = 0;
            float v = 0.0f;
            try {
                v = std::stof(token, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != token.size() || !std::isfinite(v)) {
                fail(e, "'" + token + "' in '" + name + "' is not a number");
            }
            values.push_back(v);
        }
        if (values.size() == 1 && count == 3) { // an rgb of one value is grey
            values.assign(3, values[0]);
        }
        if (values.size() != count) {
            fail(e, std::string("'") + name + "' needs " + std::to_string(count) +
                        " numbers, not " + std::to_string(values.size()));
        }
        return values;
    }

    glm::vec3 vec3_of(const Element* e, const char* name) const {
        const auto v = numbers(e, name, 3);
        return {v[0], v[1], v[2]};
    }

    /// A child <tag name="..."> of e, or null.
    static const Element* property(const Element* e, const char* tag, const char* name) {
        for (const Element* c = e->FirstChildElement(tag); c; c = c->NextSiblingElement(tag)) {
            if (c->Attribute("name") && std::string(c->Attribute("name")) == name) {
                return c;
            }
        }
        return nullptr;
    }

    glm::mat4 transform(const Element* e) const {
        glm::mat4 m(1.0f);
        for (const Element* t = e->FirstChildElement(); t; t = t->NextSiblingElement()) {
            const std::string tag = t->Name();
            glm::mat4 step(1.0f);
            if (tag == "matrix") {
                const auto v = numbers(t, "value", 16);
                for (int row = 0; row < 4; ++row) {
                    for (int col = 0; col < 4; ++col) {
                        step[col][row] = v[std::size_t(row * 4 + col)]; // glm is column-major
                    }
                }
            } else if (tag == "translate" || tag == "scale") {
                glm::vec3 v(tag == "scale" ? 1.0f : 0.0f);
                if (t->Attribute("value")) {
                    v = vec3_of(t, "value");
                }
                for (int axis = 0; axis < 3; ++axis) {
                    const char* name = axis == 0 ? "x" : axis == 1 ? "y" : "z";
                    if (t->Attribute(name)) {
                        v[axis] = numbers(t, name, 1)[0];
                    }
                }
                for (int axis = 0; axis < 3; ++axis) {
                    if (tag == "scale") {
                        step[axis][axis] = v[axis];
                    } else {
                        step[3][axis] = v[axis];
                    }
                }
            } else if (tag == "rotate") {
                glm::vec3 axis(0.0f);
                for (int a = 0; a < 3; ++a) {
                    const char* name = a == 0 ? "x" : a == 1 ? "y" : "z";
                    if (t->Attribute(name)) {
                        axis[a] = numbers(t, name, 1)[0];
                    }
                }
                if (glm::length(axis) == 0.0f) {
                    fail(t, "<rotate> needs a non-zero axis");
                }
                step = rotation(glm::normalize(axis), numbers(t, "angle", 1)[0]);
            } else if (tag == "lookat") {
                const glm::vec3 origin = vec3_of(t, "origin");
                const glm::vec3 dir = glm::normalize(vec3_of(t, "target") - origin);
                const glm::vec3 left = glm::normalize(glm::cross(vec3_of(t, "up"), dir));
                const glm::vec3 up = glm::cross(dir, left);
                step = glm::mat4(glm::vec4(left, 0), glm::vec4(up, 0), glm::vec4(dir, 0),
                                 glm::vec4(origin, 1));
            } else {
                fail(t, "unsupported transform <" + tag + ">");
            }
            m = step * m; // later elements apply after earlier ones
        }
        return m;
    }

    static glm::mat4 rotation(const glm::vec3& a, float degrees) {
        const float r = degrees * pi / 180.0f;
        const float c = std::cos(r);
        const float s = std::sin(r);
        glm::mat4 m(1.0f);
        // Rodrigues: column j is the image of basis vector j.
        for (int j = 0; j < 3; ++j) {
            glm::vec3 e(0.0f);
            e[j] = 1.0f;
            const glm::vec3 v = e * c + glm::cross(a, e) * s + a * glm::dot(a, e) * (1.0f - c);
            m[j] = glm::vec4(v, 0.0f);
        }
        return m;
    }

    void sensor(const Element* e) {
        if (attribute(e, "type") != "perspective") {
            fail(e, "unsupported sensor type '" + attribute(e, "type") + "'");
        }
        glm::mat4 to_world(1.0f);
        float fov = 39.3077f; // Mitsuba's default
        std::string fov_axis = "x";
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            if (tag == "transform" && attribute(c, "name") == "to_world") {
                to_world = transform(c);
            } else if (tag == "float" && attribute(c, "name") == "fov") {
                fov = numbers(c, "value", 1)[0];
            } else if (tag == "string" && attribute(c, "name") == "fov_axis") {
                fov_axis = attribute(c, "value");
            } else if (tag == "film") {
                film(c);
            } else if (tag == "sampler") {
                warn(c, "the sampler is the renderer's choice; ignored");
            } else {
                fail(c, "unsupported sensor property <" + tag + ">");
            }
        }
        if (!(fov > 0.0f && fov < 180.0f) || (fov_axis != "x" && fov_axis != "y")) {
            fail(e, "fov must be in (0, 180) and fov_axis x or y");
        }
        const float aspect = float(scene_.width) / float(scene_.height);
        const float half = std::tan(0.5f * fov * pi / 180.0f);
        const float vertical =
            fov_axis == "y" ? fov : 2.0f * std::atan(half / aspect) * 180.0f / pi;
        const glm::vec3 position(to_world * glm::vec4(0, 0, 0, 1));
        const glm::vec3 forward(to_world * glm::vec4(0, 0, 1, 0));
        const glm::vec3 up(to_world * glm::vec4(0, 1, 0, 0));
        scene_.camera = {position, position + glm::normalize(forward), glm::normalize(up),
                         vertical};
    }

    void film(const Element* e) {
        if (attribute(e, "type") != "hdrfilm") {
            fail(e, "unsupported film type '" + attribute(e, "type") + "'");
        }
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            const std::string name = c->Attribute("name") ? attribute(c, "name") : "";
            if (tag == "integer" && (name == "width" || name == "height")) {
                const float v = numbers(c, "value", 1)[0];
                if (!(v >= 1.0f && v <= 65536.0f) || v != std::floor(v)) {
                    fail(c, "film " + name + " must be a whole number from 1 to 65536");
                }
                (name == "width" ? scene_.width : scene_.height) = int(v);
            } else if (tag == "string" || tag == "rfilter") {
                warn(c, "film <" + tag + "> " + name + " ignored: output is EXR and PNG");
            } else {
                fail(c, "unsupported film property <" + tag + ">");
            }
        }
    }

    /// A BSDF element as a material (albedo only; emission is the shape's).
    Material bsdf(const Element* e) const {
        const std::string type = attribute(e, "type");
        if (type == "twosided") {
            const Element* inner = e->FirstChildElement("bsdf");
            if (!inner || inner->NextSiblingElement("bsdf")) {
                fail(e, "twosided needs exactly one nested <bsdf>");
            }
            return bsdf(inner);
        }
        if (type != "diffuse") {
            fail(e, "unsupported bsdf type '" + type + "'");
        }
        Material m;
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            if (tag == "rgb" && attribute(c, "name") == "reflectance") {
                m.albedo = vec3_of(c, "value");
                if (!(m.albedo.r >= 0.0f && m.albedo.g >= 0.0f && m.albedo.b >= 0.0f) ||
                    std::max(m.albedo.r, std::max(m.albedo.g, m.albedo.b)) > 1.0f) {
                    fail(c, "reflectance must lie in [0, 1]");
                }
            } else {
                fail(c, "unsupported diffuse property <" + tag + ">");
            }
        }
        return m;
    }

    void shape(const Element* e) {
        const std::string type = attribute(e, "type");
        if (type != "rectangle" && type != "cube") {
            fail(e, "unsupported shape type '" + type + "'");
        }
        glm::mat4 to_world(1.0f);
        Material material;
        bool has_bsdf = false;
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            if (tag == "transform" && attribute(c, "name") == "to_world") {
                to_world = transform(c);
            } else if (tag == "ref") {
                const auto found = named_.find(attribute(c, "id"));
                if (found == named_.end()) {
                    fail(c, "no bsdf with id '" + attribute(c, "id") + "'");
                }
                material.albedo = found->second.albedo;
                has_bsdf = true;
            } else if (tag == "bsdf") {
                material.albedo = bsdf(c).albedo;
                has_bsdf = true;
            } else if (tag == "emitter") {
                if (attribute(c, "type") != "area") {
                    fail(c, "unsupported emitter type '" + attribute(c, "type") + "'");
                }
                const Element* radiance = property(c, "rgb", "radiance");
                if (!radiance) {
                    fail(c, "an area emitter needs <rgb name=\"radiance\">");
                }
                material.emission = vec3_of(radiance, "value");
            } else if (tag == "boolean" && attribute(c, "name") == "face_normals") {
                // Every shape here has face normals anyway.
            } else {
                fail(c, "unsupported shape property <" + tag + ">");
            }
        }
        if (!has_bsdf) {
            fail(e, "the shape has no bsdf (a <ref> or an inline <bsdf>)");
        }
        if (glm::determinant(to_world) == 0.0f) {
            fail(e, "the shape's to_world is singular");
        }
        const std::uint32_t id = scene_.add_material(material);
        const auto first = std::uint32_t(scene_.vertices.size());
        const auto place = [&](float x, float y, float z) {
            scene_.vertices.push_back(glm::vec3(to_world * glm::vec4(x, y, z, 1.0f)));
        };
        std::vector<std::array<std::uint32_t, 3>> faces;
        if (type == "rectangle") { // [-1, 1]^2 at z = 0, facing +z
            place(-1, -1, 0);
            place(1, -1, 0);
            place(1, 1, 0);
            place(-1, 1, 0);
            faces = {{0, 1, 2}, {0, 2, 3}};
        } else { // a cube: [-1, 1]^3, faces outwards
            for (int i = 0; i < 8; ++i) {
                place(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f);
            }
            faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                     {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
        }
        // A mirroring transform reverses the winding; normals must keep their side.
        const bool mirrored = glm::determinant(glm::mat3(to_world)) < 0.0f;
        for (const auto& f : faces) {
            scene_.indices.insert(
                scene_.indices.end(),
                {first + f[0], first + (mirrored ? f[2] : f[1]), first + (mirrored ? f[1] : f[2])});
            scene_.material_of.push_back(id);
        }
    }

    std::string path_;
    std::map<std::string, std::string> defaults_;
    std::map<std::string, Material> named_;
    Scene scene_;
};

} // namespace

Scene load_mitsuba(const std::string& path) {
    return Loader(path).load();
}

} // namespace pt
