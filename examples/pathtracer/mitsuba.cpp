#include "mitsuba.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <list>
#include <map>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <tinyxml2.h>

#include "materials.hpp"
#include "meshes.hpp"
#include "obj.hpp"
#include "spectrum.hpp"
#include "texture.hpp"

namespace pt {
namespace {

using Element = tinyxml2::XMLElement;

class Loader {
  public:
    explicit Loader(const std::string& path) : main_path_(path), path_(path) {}

    Scene load() {
        includes_.push_back({canonical(path_), ""});
        const Element* root = read(path_, nullptr);
        scene_.name = std::filesystem::path(path_).parent_path().filename().string();
        if (scene_.name.empty()) {
            scene_.name = std::filesystem::path(path_).stem().string();
        }
        gather(root);
        // Mitsuba resolves references after parsing: what shapes refer to comes first.
        const auto referable = [this](const Element* e) {
            const std::string tag = e->Name();
            return tag == "bsdf" || (tag == "emitter" && !outside_emitter(attribute(e, "type")));
        };
        for (const bool referred : {true, false}) {
            for (const Item& item : items_) {
                if (referable(item.element) == referred) {
                    path_ = item.file;
                    includes_ = item.includes;
                    element(item.element);
                }
            }
        }
        path_ = main_path_;
        includes_.resize(1);
        if (!has_sensor_) {
            fail(root, "the scene has no <sensor>");
        }
        if (scene_.triangle_count() == 0) {
            fail(root, "the scene has no shapes");
        }
        if (const std::optional<std::string> problem = geometry_problem(scene_)) {
            fail(root, *problem);
        }
        scene_.pad_vertex_attributes();
        return scene_;
    }

  private:
    /// Reads `file`, whose root must be <scene>, into a document kept for the whole load, and
    /// upgrades it from its version; `by` is the <include> naming it.
    Element* read(const std::string& file, const Element* by) {
        if (!file_exists(file)) {
            const std::string what = file + ": not a readable file";
            by ? fail(by, "cannot include " + what) : throw SceneFileError(what);
        }
        tinyxml2::XMLDocument& doc = documents_.emplace_back();
        if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) {
            throw SceneFileError(file + ":" + std::to_string(doc.ErrorLineNum()) + ": " +
                                 doc.ErrorStr() + included_from());
        }
        Element* root = doc.RootElement();
        if (!root || std::string(root->Name()) != "scene") {
            throw SceneFileError(file + ":" + std::to_string(root ? root->GetLineNum() : 0) +
                                 ": the root element must be <scene>" + included_from());
        }
        const std::string outer = path_;
        path_ = file;
        if (major_version(root) < 2) {
            upgrade(root);
        }
        path_ = outer;
        return root;
    }

    /// The major version of a file: its root's version="major.minor.patch", or 3 without one.
    int major_version(const Element* root) const {
        if (!root->Attribute("version")) {
            return 3;
        }
        const std::string version = attribute(root, "version");
        int major = 0;
        int minor = 0;
        int patch = 0;
        char end = 0;
        if (std::sscanf(version.c_str(), "%d.%d.%d%c", &major, &minor, &patch, &end) != 3 ||
            major < 0 || minor < 0 || patch < 0) {
            fail(root, "version '" + version + "' is not major.minor.patch (such as 3.0.0)");
        }
        return major;
    }

    /// Mitsuba 3's reading of files before version 2.0, in place: names in camelCase
    /// (toWorld, maxDepth, intIOR) in snake_case (to_world, max_depth, int_ior), a diffuse
    /// bsdf's diffuse_reflectance as its reflectance, a texture's uoffset, voffset, uscale and
    /// vscale as its to_uv.
    static void upgrade(Element* e) {
        for (Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            if (std::string(c->Name()) != "default" && c->Attribute("name")) {
                c->SetAttribute("name", snake_case(c->Attribute("name")).c_str());
            }
            upgrade(c);
        }
        const std::string tag = e->Name();
        const char* type = e->Attribute("type");
        if (tag == "bsdf" && type && std::string(type) == "diffuse") {
            if (Element* c = property(e, nullptr, "diffuse_reflectance")) {
                c->SetAttribute("name", "reflectance");
            }
        }
        if (tag == "texture") {
            std::array<const char*, 4> values{"0", "0", "1", "1"}; // offsets, then scales
            const std::array<const char*, 4> names{"uoffset", "voffset", "uscale", "vscale"};
            bool any = false;
            for (std::size_t i = 0; i < names.size(); ++i) {
                if (Element* c = property(e, nullptr, names[i]); c && c->Attribute("value")) {
                    values[i] = c->Attribute("value");
                    any = true;
                }
            }
            if (any) {
                Element* to_uv = e->InsertNewChildElement("transform");
                to_uv->SetAttribute("name", "to_uv");
                for (const char* step : {"translate", "scale"}) {
                    Element* s = to_uv->InsertNewChildElement(step);
                    const std::size_t at = std::string(step) == "scale" ? 2 : 0;
                    s->SetAttribute("x", values[at]);
                    s->SetAttribute("y", values[at + 1]);
                }
                for (const char* name : names) {
                    if (Element* c = property(e, nullptr, name)) {
                        e->DeleteChild(c);
                    }
                }
            }
        }
    }

    /// Mitsuba 3's camelCase to snake_case: an underscore where a lower-case letter meets an
    /// upper-case one, and the upper-case run after it in lower case.
    static std::string snake_case(const std::string& name) {
        std::string out;
        for (std::size_t i = 0; i < name.size(); ++i) {
            const auto lower = [&](std::size_t j) {
                return std::islower(static_cast<unsigned char>(name[j])) != 0;
            };
            const auto upper = [&](std::size_t j) {
                return std::isupper(static_cast<unsigned char>(name[j])) != 0;
            };
            if (i > 0 && lower(i - 1) && upper(i)) {
                out += '_';
                for (; i < name.size() && upper(i); ++i) {
                    out += char(std::tolower(static_cast<unsigned char>(name[i])));
                }
                --i;
            } else {
                out += name[i];
            }
        }
        return out;
    }

    /// Every attribute of every element Mitsuba knows is one that element takes, as Mitsuba's
    /// own parser insists: a misspelt one (<translate yy="1"/>) would otherwise be ignored.
    /// Elements Mitsuba does not know are left to the interpretation, which names them.
    void check_attributes(const Element* e) const {
        static const std::map<std::string, std::vector<std::string>> takes{
            {"scene", {"version"}},
            {"default", {"name", "value"}},
            {"include", {"filename"}},
            {"ref", {"id", "name"}},
            {"transform", {"name"}},
            {"matrix", {"value"}},
            {"lookat", {"origin", "target", "up"}},
            {"translate", {"value", "x", "y", "z"}},
            {"scale", {"value", "x", "y", "z"}},
            {"rotate", {"value", "x", "y", "z", "angle"}},
            {"point", {"name", "value", "x", "y", "z"}},
            {"vector", {"name", "value", "x", "y", "z"}},
            {"spectrum", {"name", "value", "filename"}}};
        static const std::vector<std::string> object{"type", "id", "name"};
        static const std::vector<std::string> property{"name", "value"};
        static const std::vector<std::string> objects{"integrator", "sensor", "film",  "sampler",
                                                      "rfilter",    "bsdf",   "shape", "emitter",
                                                      "texture",    "medium", "phase", "volume"};
        static const std::vector<std::string> properties{"float", "integer", "boolean", "string",
                                                         "rgb"};
        const std::string tag = e->Name();
        const auto is = [&](const std::vector<std::string>& tags) {
            return std::find(tags.begin(), tags.end(), tag) != tags.end();
        };
        const auto known = takes.find(tag);
        const std::vector<std::string>* allowed = known != takes.end() ? &known->second
                                                  : is(objects)        ? &object
                                                  : is(properties)     ? &property
                                                                       : nullptr;
        if (allowed) {
            for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next()) {
                if (std::find(allowed->begin(), allowed->end(), a->Name()) == allowed->end()) {
                    std::string list;
                    for (const std::string& name : *allowed) {
                        list += (list.empty() ? "" : ", ") + name;
                    }
                    fail(e, "<" + tag + "> has no attribute '" + a->Name() + "' (it takes " + list +
                                ")");
                }
            }
        }
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            check_attributes(c);
        }
    }

    /// The top-level elements of a <scene>, its own or an included file's, in the order read:
    /// <default>s and <include>s taken now, the rest kept with the file they came from.
    void gather(const Element* root) {
        check_attributes(root);
        for (const Element* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
            const std::string tag = e->Name();
            if (tag == "default") {
                defaults_[attribute(e, "name")] = attribute(e, "value");
            } else if (tag == "include") {
                include(e);
            } else {
                note_ids(e);
                items_.push_back({e, path_, includes_});
            }
        }
    }

    /// Every id that e and its children give (a <ref> names one) is new, as Mitsuba insists.
    void note_ids(const Element* e) {
        if (e->Attribute("id") && std::string(e->Name()) != "ref") {
            const std::string id = attribute(e, "id");
            const std::string here = path_ + ":" + std::to_string(e->GetLineNum());
            if (const auto [first, added] = ids_.emplace(id, here); !added) {
                fail(e, "a second object with id '" + id + "' (the first is at " + first->second +
                            ")");
            }
        }
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            note_ids(c);
        }
    }

    static bool outside_emitter(const std::string& type) {
        return type == "constant" || type == "envmap" || type == "point" || type == "spot" ||
               type == "directional";
    }

    /// A top-level element other than <default> and <include>.
    void element(const Element* e) {
        const std::string tag = e->Name();
        const std::string type = e->Attribute("type") ? attribute(e, "type") : "";
        if (tag == "integrator") {
            integrator(e);
        } else if (tag == "sensor") {
            sensor(e);
            has_sensor_ = true;
        } else if (tag == "bsdf") {
            named_[attribute(e, "id")] = bsdf(e);
        } else if (tag == "emitter" && (type == "constant" || type == "envmap")) {
            environment(e);
        } else if (tag == "emitter" && outside_emitter(type)) {
            delta_light(e);
        } else if (tag == "emitter") {
            if (!e->Attribute("id")) {
                fail(e, "an area emitter belongs to a shape: nest it in one, or give it an id "
                        "and <ref> it from one");
            }
            emitters_[attribute(e, "id")] = area_emission(e);
        } else if (tag == "shape") {
            shape(e);
        } else {
            fail(e, "unsupported element <" + tag + ">");
        }
    }

    /// <include filename="..."/>: the named file's <scene> children, read in place, its names
    /// relative to itself (or else to the scene file), as Mitsuba reads them.
    void include(const Element* e) {
        const std::string file = relative(attribute(e, "filename"));
        const std::string key = canonical(file);
        for (const Include& i : includes_) {
            if (i.key == key) {
                fail(e, "include cycle: " + file + " is being read already" + included_from());
            }
        }
        includes_.push_back({key, path_ + ":" + std::to_string(e->GetLineNum())});
        const Element* root = read(file, e);
        const std::string outer = path_;
        path_ = file;
        gather(root);
        path_ = outer;
        includes_.pop_back();
    }

    static std::string canonical(const std::string& file) {
        std::error_code ignored;
        return std::filesystem::weakly_canonical(file, ignored).string();
    }

    /// " (included from a.xml:3, included from scene.xml:5)", or nothing outside includes.
    [[nodiscard]] std::string included_from() const {
        std::string chain;
        for (auto i = includes_.rbegin(); i != includes_.rend(); ++i) {
            if (!i->at.empty()) { // the scene file itself is included from nowhere
                chain += (chain.empty() ? " (included from " : ", included from ") + i->at;
            }
        }
        return chain.empty() ? chain : chain + ")";
    }

  private:
    [[noreturn]] void fail(const Element* e, const std::string& what) const {
        // A camelCase name is Mitsuba 0.6's, read so only in a file that says its version.
        const char* name = e ? e->Attribute("name") : nullptr;
        const std::string hint =
            name && snake_case(name) != name
                ? " ('" + std::string(name) + "' is a Mitsuba 0.6 name: a file of version " +
                      "0.6.0 or older, <scene version=\"0.6.0\">, reads it as '" +
                      snake_case(name) + "')"
                : "";
        throw SceneFileError(
            path_ + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what + hint +
            (what.find("(included from") == std::string::npos ? included_from() : ""));
    }
    void warn(const Element* e, const std::string& what) {
        scene_.warnings.push_back(path_ + ":" + std::to_string(e->GetLineNum()) + ": " + what);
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

    /// The numbers of an attribute, separated by spaces or commas.
    std::vector<float> numbers(const Element* e, const char* name) const {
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
            } catch (const std::out_of_range&) {
                fail(e, "'" + token + "' in '" + name + "' is out of a float's range");
            } catch (const std::exception&) {
                used = 0;
            }
            if (used != token.size() || !std::isfinite(v)) {
                fail(e, "'" + token + "' in '" + name + "' is not a number");
            }
            values.push_back(v);
        }
        return values;
    }

    std::vector<float> numbers(const Element* e, const char* name, std::size_t count) const {
        std::vector<float> values = numbers(e, name);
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

    /// A <point> or <vector>: value="x, y, z", or x, y and z each.
    glm::vec3 xyz_of(const Element* e) const {
        if (e->Attribute("value")) {
            return vec3_of(e, "value");
        }
        return {numbers(e, "x", 1)[0], numbers(e, "y", 1)[0], numbers(e, "z", 1)[0]};
    }

    /// A child <tag name="..."> of e (of any tag for a null tag), or null.
    template <class E> // Element, or a const one
    static E* property(E* e, const char* tag, const char* name) {
        for (E* c = e->FirstChildElement(tag); c; c = c->NextSiblingElement(tag)) {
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
            if (tag == "matrix") { // 4 x 4, or the 3 x 3 of a linear map, row by row
                const auto v = numbers(t, "value");
                if (v.size() != 16 && v.size() != 9) {
                    fail(t, "a <matrix> needs 16 numbers (or 9), not " + std::to_string(v.size()));
                }
                const int n = v.size() == 16 ? 4 : 3;
                for (int row = 0; row < n; ++row) {
                    for (int col = 0; col < n; ++col) {
                        step[col][row] = v[std::size_t(row * n + col)]; // glm is column-major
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
                glm::vec3 axis = t->Attribute("value") ? vec3_of(t, "value") : glm::vec3(0.0f);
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
                const glm::vec3 view = vec3_of(t, "target") - origin;
                if (!(glm::length(view) > 0.0f)) {
                    fail(t, "<lookat> looks nowhere: its target is its origin");
                }
                const glm::vec3 dir = glm::normalize(view);
                // Without an up, any perpendicular one, as Mitsuba makes.
                const glm::vec3 given = t->Attribute("up")       ? vec3_of(t, "up")
                                        : std::abs(dir.y) < 0.9f ? glm::vec3(0, 1, 0)
                                                                 : glm::vec3(1, 0, 0);
                const glm::vec3 side = glm::cross(given, dir);
                if (!(glm::length(side) > 1e-6f * glm::length(given))) {
                    fail(t, "<lookat>'s up is parallel to its view (or zero): give an up across "
                            "the view");
                }
                const glm::vec3 left = glm::normalize(side);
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
            } else if (tag == "float" &&
                       (attribute(c, "name") == "near_clip" || attribute(c, "name") == "far_clip" ||
                        attribute(c, "name") == "focus_distance")) {
                positive(c); // a pinhole sees everything in focus, from any distance
            } else if (tag == "float" && attribute(c, "name") == "aperture_radius") {
                if (numbers(c, "value", 1)[0] > 0.0f) {
                    warn(c, "aperture_radius ignored: the camera is a pinhole");
                }
            } else if (tag == "film") {
                film(c);
            } else if (tag == "sampler") {
                warn(c, "the sampler is the renderer's choice; ignored");
            } else {
                fail(c, "unsupported sensor property <" + tag + ">");
            }
        }
        const std::map<std::string, FovAxis> axes{{"x", FovAxis::x},
                                                  {"y", FovAxis::y},
                                                  {"diagonal", FovAxis::diagonal},
                                                  {"smaller", FovAxis::smaller},
                                                  {"larger", FovAxis::larger}};
        const auto axis = axes.find(fov_axis);
        if (!(fov > 0.0f && fov < 180.0f) || axis == axes.end()) {
            fail(e, "fov must be in (0, 180) and fov_axis x, y, diagonal, smaller or larger");
        }
        const glm::vec3 position(to_world * glm::vec4(0, 0, 0, 1));
        const glm::vec3 forward(to_world * glm::vec4(0, 0, 1, 0));
        const glm::vec3 up(to_world * glm::vec4(0, 1, 0, 0));
        scene_.camera = {position, position + glm::normalize(forward), glm::normalize(up), fov,
                         axis->second};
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
                fail(c, "unsupported film property <" + tag + " name=\"" + name + "\">");
            }
        }
    }

    /// A file name relative to the folder of the file naming it or, failing that, of the scene
    /// file, as Mitsuba's file resolver finds them.
    [[nodiscard]] std::string relative(const std::string& name) const {
        const std::string here = (std::filesystem::path(path_).parent_path() / name).string();
        const std::string main = (std::filesystem::path(main_path_).parent_path() / name).string();
        return file_exists(here, true) || !file_exists(main, true) ? here : main;
    }

    /// An <rgb>, or a <spectrum>: a constant (value="0.5") or wavelength:value pairs
    /// ("400:0.3, 500:0.6"), in linear sRGB as Mitsuba 3 converts `of` (spectrum.hpp).
    Colour colour_value(const Element* e, SpectrumOf of) const {
        if (std::string(e->Name()) != "spectrum") {
            return vec3_of(e, "value");
        }
        if (e->Attribute("filename")) {
            fail(e, "spectrum files are not supported: give the values inline");
        }
        const std::string text = attribute(e, "value");
        if (text.find(':') == std::string::npos) {
            return constant_spectrum_to_rgb(numbers(e, "value", 1)[0], of);
        }
        std::vector<std::pair<float, float>> samples;
        std::istringstream pairs(text);
        for (std::string pair; std::getline(pairs, pair, ',');) {
            pair.erase(0, pair.find_first_not_of(" \t\r\n"));
            pair.erase(pair.find_last_not_of(" \t\r\n") + 1);
            const std::size_t colon = pair.find(':');
            float nm = 0.0f;
            float v = 0.0f;
            std::istringstream a(pair.substr(0, colon));
            std::istringstream b(colon == std::string::npos ? "" : pair.substr(colon + 1));
            if (!(a >> nm) || !(b >> v) || !(a >> std::ws).eof() || !(b >> std::ws).eof() ||
                !std::isfinite(nm) || !std::isfinite(v) || !(nm > 0.0f) ||
                (!samples.empty() && !(nm > samples.back().first))) {
                fail(e, "'" + pair + "' is not a wavelength:value pair in increasing wavelength");
            }
            samples.emplace_back(nm, v);
        }
        return spectrum_to_rgb(samples, of);
    }

    Colour reflectance_of(const Element* e) const {
        const Colour c = colour_value(e, SpectrumOf::reflectance);
        if (!(c.r >= 0.0f && c.g >= 0.0f && c.b >= 0.0f) || max_component(c) > 1.0f) {
            fail(e, "a reflectance must lie in [0, 1]");
        }
        return c;
    }

    /// A <texture> as an index into the scene's textures.
    int texture(const Element* e) {
        const std::string type = attribute(e, "type");
        Texture t;
        if (type == "bitmap") {
            std::string filename;
            for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
                const std::string tag = c->Name();
                const std::string name = attribute(c, "name");
                if (tag == "string" && name == "filename") {
                    filename = attribute(c, "value");
                } else if (tag == "string" && name == "filter_type") {
                    warn(c, "filter_type ignored: bitmaps are filtered bilinearly");
                } else if (tag != "transform" || name != "to_uv") {
                    fail(c, "unsupported bitmap property <" + tag + " name=\"" + name + "\">");
                }
            }
            if (filename.empty()) {
                fail(e, "a bitmap needs <string name=\"filename\">");
            }
            try {
                t = load_bitmap(relative(filename));
            } catch (const std::runtime_error& error) {
                fail(e, error.what());
            }
        } else if (type == "checkerboard") {
            for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
                const std::string tag = c->Name();
                const std::string name = attribute(c, "name");
                if ((tag == "rgb" || tag == "spectrum") && (name == "color0" || name == "color1")) {
                    (name == "color0" ? t.colour0 : t.colour1) = reflectance_of(c);
                } else if (tag != "transform" || name != "to_uv") {
                    fail(c,
                         "unsupported checkerboard property <" + tag + " name=\"" + name + "\">");
                }
            }
        } else {
            fail(e, "unsupported texture type '" + type + "'");
        }
        if (const Element* to_uv = property(e, "transform", "to_uv")) {
            const glm::mat4 m = transform(to_uv); // acts on (u, v, 0, 1)
            t.to_uv = glm::mat3(glm::vec3(m[0].x, m[0].y, 0.0f), glm::vec3(m[1].x, m[1].y, 0.0f),
                                glm::vec3(m[3].x, m[3].y, 1.0f));
        }
        scene_.textures.push_back(std::move(t));
        return int(scene_.textures.size() - 1);
    }

    /// An rgb or a texture for the reflectance of m.
    void reflectance(const Element* c, Material& m) {
        if (std::string(c->Name()) == "texture") {
            m.texture = texture(c);
        } else {
            m.albedo = reflectance_of(c);
        }
    }

    bool boolean(const Element* e) const {
        const std::string v = attribute(e, "value");
        if (v != "true" && v != "false") {
            fail(e, "a boolean is true or false, not '" + v + "'");
        }
        return v == "true";
    }

    float positive(const Element* e) const {
        const float v = numbers(e, "value", 1)[0];
        if (!(v > 0.0f)) {
            fail(e, "'" + attribute(e, "name") + "' must be positive");
        }
        return v;
    }

    /// A BSDF being read: its material so far, its indices of refraction, and how a
    /// conductor's was given.
    struct BsdfReading {
        Material m;
        float int_ior = 1.5046f; // Mitsuba's defaults: BK7 glass in air
        float ext_ior = 1.000277f;
        bool named = false;    ///< by `material`
        bool measured = false; ///< by `eta` and `k`
    };

    /// A BSDF element as a material (emission is the shape's).
    Material bsdf(const Element* e) {
        const std::string type = attribute(e, "type");
        if (type == "twosided") {
            const Element* inner = e->FirstChildElement("bsdf");
            if (!inner || inner->NextSiblingElement("bsdf")) {
                fail(e, "twosided needs exactly one nested <bsdf>");
            }
            Material m = bsdf(inner);
            if (dielectric(m.kind)) {
                fail(inner, "a dielectric is two-sided already");
            }
            m.two_sided = true;
            return m;
        }
        BsdfReading r{bsdf_defaults(e, type)};
        if (plastic(r.m.kind)) {
            r.int_ior = 1.49f; // polypropylene
        }
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            bsdf_property(c, type, r);
        }
        if (r.named && r.measured) {
            fail(e, "give a conductor its material or its eta and k, not both");
        }
        r.m.ior = r.int_ior / r.ext_ior;
        if (plastic(r.m.kind)) {
            r.m.coat = std::make_shared<const CoatTable>(CoatTable::make(
                r.m.ior, {r.m.distribution, r.m.alpha}, r.m.kind == BsdfKind::plastic));
        }
        return r.m;
    }

    /// A one-sided BSDF of `type` with Mitsuba's defaults.
    Material bsdf_defaults(const Element* e, const std::string& type) const {
        Material m;
        m.two_sided = false;
        if (type == "diffuse") {
            m.kind = BsdfKind::diffuse;
        } else if (type == "roughconductor" || type == "conductor") {
            m.kind = type == "conductor" ? BsdfKind::smooth_conductor : BsdfKind::conductor;
            m.albedo = Colour(1.0f);
            m.eta = Colour(0.0f); // Mitsuba's default, material "none": a perfect mirror
            m.k = Colour(1.0f);
        } else if (type == "plastic" || type == "roughplastic") {
            m.kind = type == "plastic" ? BsdfKind::plastic : BsdfKind::rough_plastic;
            m.albedo = Colour(0.5f); // a grey base
        } else if (type == "dielectric" || type == "roughdielectric" || type == "thindielectric") {
            m.kind = type == "dielectric"        ? BsdfKind::dielectric
                     : type == "roughdielectric" ? BsdfKind::rough_dielectric
                                                 : BsdfKind::thin_dielectric;
            m.albedo = Colour(1.0f);
        } else {
            fail(e, "unsupported bsdf type '" + type + "'");
        }
        if (m.kind != BsdfKind::diffuse) {
            m.alpha = 0.1f;
            m.distribution = Microfacet::beckmann;
        }
        return m;
    }

    /// One property of a BSDF of `type`, into r; one the type does not take is an error.
    void bsdf_property(const Element* c, const std::string& type, BsdfReading& r) {
        Material& m = r.m;
        const bool metal = m.kind == BsdfKind::conductor || m.kind == BsdfKind::smooth_conductor;
        const bool rough = m.kind == BsdfKind::conductor || m.kind == BsdfKind::rough_dielectric ||
                           m.kind == BsdfKind::rough_plastic;
        const bool coated = plastic(m.kind);
        const bool refracts = dielectric(m.kind) || coated;
        const std::string tag = c->Name();
        const std::string name = attribute(c, "name");
        const bool colour = tag == "rgb" || tag == "spectrum";
        const bool textured = colour || tag == "texture";
        if ((m.kind == BsdfKind::diffuse && textured && name == "reflectance") ||
            (metal && textured && name == "specular_reflectance") ||
            (coated && textured && name == "diffuse_reflectance")) {
            reflectance(c, m);
        } else if (metal && colour && (name == "eta" || name == "k")) {
            (name == "eta" ? m.eta : m.k) = non_negative(c, colour_value(c, SpectrumOf::index));
            r.measured = true;
        } else if (metal && tag == "string" && name == "material") {
            const NamedConductor known = conductor(c);
            m.eta = known.eta;
            m.k = known.k;
            r.named = true;
        } else if (rough && tag == "float" && name == "alpha") {
            m.alpha = positive(c);
        } else if (rough && tag == "string" && name == "distribution") {
            const std::string d = attribute(c, "value");
            if (d != "ggx" && d != "beckmann") {
                fail(c, "unsupported microfacet distribution '" + d + "' (ggx, beckmann)");
            }
            m.distribution = d == "ggx" ? Microfacet::ggx : Microfacet::beckmann;
        } else if (refracts && (tag == "float" || tag == "string") &&
                   (name == "int_ior" || name == "ext_ior")) {
            (name == "int_ior" ? r.int_ior : r.ext_ior) = ior(c);
        } else if (refracts && tag == "float" && name == "eta") {
            r.int_ior = positive(c); // the relative index, in place of int_ior / ext_ior
            r.ext_ior = 1.0f;
        } else if (coated && colour && name == "specular_reflectance") {
            m.specular = non_negative(c, colour_value(c, SpectrumOf::reflectance));
        } else if (coated && tag == "boolean" && name == "nonlinear") {
            m.nonlinear = boolean(c);
        } else if (rough && tag == "boolean" && name == "sample_visible") {
            (void)boolean(c); // how microfacets are sampled, not what they look like
        } else {
            fail(c, "unsupported " + type + " property <" + tag + " name=\"" + name + "\">");
        }
    }

    /// The colour of property c, which must not be negative.
    Colour non_negative(const Element* c, const Colour& v) const {
        if (!(v.r >= 0.0f && v.g >= 0.0f && v.b >= 0.0f)) {
            fail(c, attribute(c, "name") + " must not be negative");
        }
        return v;
    }

    /// A conductor by one of Mitsuba's names.
    NamedConductor conductor(const Element* c) const {
        const std::string value = attribute(c, "value");
        const std::optional<NamedConductor> known = named_conductor(value);
        if (!known) {
            std::string names;
            for (const NamedConductor& n : named_conductors) {
                names += (names.empty() ? "" : ", ") + std::string(n.name);
            }
            fail(c, "unknown conductor material '" + value + "' (Mitsuba's: " + names + ")");
        }
        return *known;
    }

    /// An index of refraction: a number, or one of the names Mitsuba knows ("bk7", "water").
    float ior(const Element* e) const {
        if (std::string(e->Name()) == "float") {
            return positive(e);
        }
        const std::string value = attribute(e, "value");
        const std::optional<float> known = named_ior(value);
        if (!known) {
            fail(e, "unknown index of refraction '" + value +
                        "' (a number, or a name such as bk7, acrylic glass, water, air)");
        }
        return *known;
    }

    /// What a <shape> says about itself.
    struct ShapeProperties {
        glm::mat4 to_world{1.0f};
        Material material;
        bool has_bsdf = false;
        bool has_emitter = false;
        bool face_normals = false;
        std::string filename;
        glm::vec3 centre{0.0f};
        float radius = 1.0f;
        std::uint32_t shape_index = 0;
    };

    ShapeProperties shape_properties(const Element* e, const std::string& type) {
        const bool from_file = type == "obj" || type == "ply" || type == "serialized";
        ShapeProperties p;
        // One bsdf and one emitter at most, as Mitsuba insists.
        const auto one = [&](const Element* c, bool& has, const char* what) {
            if (has) {
                fail(c, std::string("a second ") + what + " for one shape");
            }
            has = true;
        };
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            const std::string name = c->Attribute("name") ? attribute(c, "name") : "";
            if (tag == "transform" && name == "to_world") {
                p.to_world = transform(c);
            } else if (tag == "ref") {
                const std::string id = attribute(c, "id");
                if (const auto b = named_.find(id); b != named_.end()) {
                    one(c, p.has_bsdf, "bsdf");
                    p.material = with_emission(b->second, p.material.emission);
                } else if (const auto l = emitters_.find(id); l != emitters_.end()) {
                    one(c, p.has_emitter, "emitter");
                    p.material.emission = l->second;
                } else {
                    fail(c, "no bsdf or area emitter with id '" + id + "' in the scene");
                }
            } else if (tag == "bsdf") {
                one(c, p.has_bsdf, "bsdf");
                p.material = with_emission(bsdf(c), p.material.emission);
            } else if (tag == "emitter") {
                one(c, p.has_emitter, "emitter");
                p.material.emission = area_emission(c);
            } else if (tag == "boolean" && name == "face_normals") {
                p.face_normals = boolean(c);
            } else if (from_file && tag == "string" && name == "filename") {
                p.filename = attribute(c, "value");
            } else if (type == "serialized" && tag == "integer" && name == "shape_index") {
                const int index = integer(c);
                if (index < 0) {
                    fail(c, "shape_index must not be negative");
                }
                p.shape_index = std::uint32_t(index);
            } else if (type == "sphere" && tag == "point" && name == "center") {
                p.centre = xyz_of(c);
            } else if (type == "sphere" && tag == "float" && name == "radius") {
                p.radius = positive(c);
            } else {
                fail(c, "unsupported " + type + " property <" + tag +
                            (name.empty() ? "" : " name=\"" + name + "\"") + ">");
            }
        }
        if (from_file && p.filename.empty()) {
            fail(e, "a" + std::string(type == "obj" ? "n " : " ") + type +
                        " shape needs <string name=\"filename\">");
        }
        return p;
    }

    /// A shape's mesh in its own space: a PLY or serialized file's, or a built-in one's.
    Mesh shape_mesh(const Element* e, const std::string& type, const ShapeProperties& p) {
        if (type == "ply" || type == "serialized") {
            Mesh mesh;
            try {
                mesh = type == "ply" ? read_ply(relative(p.filename))
                                     : read_serialized(relative(p.filename), p.shape_index);
            } catch (const SceneFileError& error) {
                fail(e, error.what());
            }
            // Mitsuba's: smooth normals where the file has none, unless face_normals.
            if (p.face_normals) {
                mesh.normals.clear();
            } else if (mesh.normals.empty()) {
                add_vertex_normals(mesh);
            }
            return mesh;
        }
        return type == "rectangle" ? rectangle()
               : type == "cube"    ? cube()
               : type == "disk"    ? disk()
                                   : sphere(p.face_normals);
    }

    void shape(const Element* e) {
        const std::string type = attribute(e, "type");
        static const std::vector<std::string> types{"rectangle", "cube", "disk",      "sphere",
                                                    "obj",       "ply",  "serialized"};
        if (std::find(types.begin(), types.end(), type) == types.end()) {
            fail(e, "unsupported shape type '" + type + "'");
        }
        ShapeProperties p = shape_properties(e, type);
        if (!p.has_bsdf) { // Mitsuba's default: diffuse, reflectance 0.5, one-sided
            p.material.kind = BsdfKind::diffuse;
            p.material.albedo = Colour(0.5f);
            p.material.two_sided = false;
        }
        if (glm::determinant(p.to_world) == 0.0f) {
            fail(e, "the shape's to_world is singular");
        }
        if (p.material.emission != Colour(0.0f) && p.material.kind != BsdfKind::diffuse) {
            fail(e, "emitters must be diffuse here");
        }
        const std::uint32_t id = scene_.add_material(p.material);
        if (type == "obj") {
            try {
                append_obj(scene_, relative(p.filename), p.to_world, p.face_normals, id);
            } catch (const SceneFileError& error) {
                fail(e, error.what());
            }
            return;
        }
        Mesh mesh = shape_mesh(e, type, p);
        mesh.materials.assign(mesh.faces.size(), id);
        if (type == "sphere") {
            const float r = p.radius;
            p.to_world = p.to_world * glm::mat4(glm::vec4(r, 0, 0, 0), glm::vec4(0, r, 0, 0),
                                                glm::vec4(0, 0, r, 0), glm::vec4(p.centre, 1));
        }
        const std::size_t first = scene_.triangle_count();
        scene_.add_mesh(mesh, p.to_world);
        if (const std::size_t flat = triangles_without_area(scene_, first)) {
            warn(e, "the " + type + "'s " + std::to_string(flat) + " of " +
                        std::to_string(scene_.triangle_count() - first) +
                        " triangles have no area (degenerate, or too small for floats)");
        }
    }

    /// <integrator>: its type is the renderer's choice (--strategy), its depths count.
    void integrator(const Element* e) {
        if (attribute(e, "type") != "path") {
            warn(e, "integrator '" + attribute(e, "type") +
                        "' ignored: rlpg-render traces paths (--strategy)");
        }
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            const std::string name = c->Attribute("name") ? attribute(c, "name") : "";
            if (tag == "integer" && name == "max_depth") {
                const int depth = integer(c);
                if (depth != -1 && depth < 1) {
                    fail(c, "max_depth must be -1 (unlimited) or at least 1, not " +
                                std::to_string(depth));
                }
                scene_.max_depth = depth == -1 ? std::numeric_limits<int>::max() : depth;
            } else if (tag == "integer" && name == "rr_depth") {
                const int depth = integer(c);
                if (depth < 1) {
                    fail(c, "rr_depth must be at least 1, not " + std::to_string(depth));
                }
                scene_.roulette_depth = depth;
            } else {
                warn(c, "integrator property <" + tag + " name=\"" + name + "\"> ignored");
            }
        }
    }

    int integer(const Element* e) const {
        const float v = numbers(e, "value", 1)[0];
        if (v != std::floor(v) || std::abs(v) > 1e9f) {
            fail(e, "'" + attribute(e, "name") + "' must be an integer");
        }
        return int(v);
    }

    /// <emitter type="constant"> or "envmap": the light from outside the scene, one of them.
    void environment(const Element* e) {
        if (has_environment_) {
            fail(e, "a second environment emitter: a scene has one at most here");
        }
        has_environment_ = true;
        const std::string type = attribute(e, "type");
        Environment& env = scene_.environment;
        env.radiance = Colour(1.0f);
        std::string filename;
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            const std::string name = c->Attribute("name") ? attribute(c, "name") : "";
            if (type == "constant" && (tag == "rgb" || tag == "spectrum") && name == "radiance") {
                env.radiance = non_negative(c, colour_value(c, SpectrumOf::emission));
            } else if (type == "envmap" && tag == "string" && name == "filename") {
                filename = attribute(c, "value");
            } else if (type == "envmap" && tag == "float" && name == "scale") {
                env.radiance = Colour(numbers(c, "value", 1)[0]);
                if (!(env.radiance.r >= 0.0f)) {
                    fail(c, "scale must not be negative");
                }
            } else if (type == "envmap" && tag == "transform" && name == "to_world") {
                const glm::mat3 m(transform(c));
                const glm::mat3 gram = glm::transpose(m) * m;
                for (int i = 0; i < 9; ++i) {
                    if (std::abs(gram[i / 3][i % 3] - (i / 3 == i % 3 ? 1.0f : 0.0f)) > 1e-4f) {
                        fail(c, "an envmap's to_world must be a rotation (or a mirror): it "
                                "must not scale or shear directions");
                    }
                }
                env.to_world = m;
            } else if (type == "envmap" && (name == "filter_type" || name == "mis_compensation")) {
                warn(c, name + " ignored: the envmap is piecewise constant over its texels");
            } else {
                fail(c, "unsupported " + type + " property <" + tag + " name=\"" + name + "\">");
            }
        }
        if (type == "envmap") {
            if (filename.empty()) {
                fail(e, "an envmap needs <string name=\"filename\">");
            }
            try {
                env.image = load_radiance_map(relative(filename));
            } catch (const std::runtime_error& error) {
                fail(e, error.what());
            }
        }
        const bool black = std::all_of(env.image.pixels.begin(), env.image.pixels.end(),
                                       [](const Colour& c) { return max_component(c) <= 0.0f; });
        if (!env.present() || (type == "envmap" && black)) {
            warn(e, "the " + type + " emitter sends no light");
        }
    }

    /// <emitter type="point">, "spot" or "directional": lights no ray can hit. A point light
    /// sits at `position` or to_world's origin; a spot at to_world's origin, pointing along
    /// its +z; a directional light sends its light along `direction` or to_world's +z.
    void delta_light(const Element* e) {
        const std::string type = attribute(e, "type");
        DeltaLight light;
        light.kind = type == "point"  ? DeltaLight::Kind::point
                     : type == "spot" ? DeltaLight::Kind::spot
                                      : DeltaLight::Kind::directional;
        const char* power = type == "directional" ? "irradiance" : "intensity";
        std::optional<glm::mat4> to_world;
        std::optional<glm::vec3> place; // position or direction
        float cutoff_degrees = 20.0f;
        std::optional<float> beam_degrees;
        for (const Element* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
            const std::string tag = c->Name();
            const std::string name = c->Attribute("name") ? attribute(c, "name") : "";
            if ((tag == "rgb" || tag == "spectrum" || tag == "float") && name == power) {
                light.intensity =
                    non_negative(c, tag == "float" ? Colour(numbers(c, "value", 1)[0])
                                                   : colour_value(c, SpectrumOf::emission));
            } else if (tag == "transform" && name == "to_world") {
                to_world = transform(c);
            } else if ((type == "point" && tag == "point" && name == "position") ||
                       (type == "directional" && tag == "vector" && name == "direction")) {
                place = xyz_of(c);
            } else if (type == "spot" && tag == "float" && name == "cutoff_angle") {
                cutoff_degrees = numbers(c, "value", 1)[0];
                if (!(cutoff_degrees > 0.0f && cutoff_degrees <= 180.0f)) {
                    fail(c, "cutoff_angle must be in (0, 180] degrees");
                }
            } else if (type == "spot" && tag == "float" && name == "beam_width") {
                beam_degrees = numbers(c, "value", 1)[0];
            } else {
                fail(c, "unsupported " + type + " property <" + tag + " name=\"" + name + "\">");
            }
        }
        if (to_world && place) {
            fail(e, std::string("give a ") + type + " light to_world or its " +
                        (type == "point" ? "position" : "direction") + ", not both");
        }
        const glm::mat4 m = to_world.value_or(glm::mat4(1.0f));
        if (light.kind == DeltaLight::Kind::directional) {
            const glm::vec3 d = place.value_or(glm::vec3(m * glm::vec4(0.0f, 0.0f, 1.0f, 0.0f)));
            if (!(glm::length(d) > 0.0f)) {
                fail(e, "a directional light needs a direction that is not zero");
            }
            light.direction = glm::normalize(d);
        } else {
            light.position = place.value_or(glm::vec3(m[3]));
            const glm::vec3 axis(m * glm::vec4(0.0f, 0.0f, 1.0f, 0.0f));
            if (light.kind == DeltaLight::Kind::spot && !(glm::length(axis) > 0.0f)) {
                fail(e, "a spot's to_world must not flatten its axis");
            }
            light.direction = light.kind == DeltaLight::Kind::spot ? glm::normalize(axis)
                                                                   : glm::vec3(0.0f, 0.0f, 1.0f);
        }
        if (light.kind == DeltaLight::Kind::spot) {
            const float beam = beam_degrees.value_or(0.75f * cutoff_degrees);
            if (!(beam >= 0.0f && beam <= cutoff_degrees)) {
                fail(e, "a spot's beam_width must be in [0, cutoff_angle]");
            }
            light.cutoff = cutoff_degrees * pi / 180.0f;
            light.beam = beam * pi / 180.0f;
        }
        if (light.intensity == Colour(0.0f)) {
            warn(e, "the " + type + " emitter sends no light");
        }
        scene_.delta_lights.push_back(light);
    }

    /// The radiance of an <emitter type="area">.
    Colour area_emission(const Element* e) const {
        if (attribute(e, "type") != "area") {
            fail(e, "unsupported emitter type '" + attribute(e, "type") + "'");
        }
        const Element* radiance = property(e, "rgb", "radiance");
        radiance = radiance ? radiance : property(e, "spectrum", "radiance");
        if (!radiance) {
            fail(e, "an area emitter needs <rgb name=\"radiance\"> or a <spectrum>");
        }
        return non_negative(radiance, colour_value(radiance, SpectrumOf::emission));
    }

    /// A material from the library with the shape's own emission.
    static Material with_emission(Material m, const Colour& emission) {
        m.emission = emission;
        return m;
    }

    static Mesh rectangle() { // [-1, 1]^2 at z = 0, facing +z
        return {{{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}},
                {{0, 0}, {1, 0}, {1, 1}, {0, 1}},
                {},
                {{0, 1, 2}, {0, 2, 3}},
                {}};
    }
    /// The unit disk at z = 0, facing +z, as a fan of 64 triangles whose area is pi (the rim
    /// a little outside the circle), uvs polar (r, phi / 2 pi).
    static Mesh disk() {
        constexpr int segments = 64;
        const float rim = std::sqrt(pi / (0.5f * segments * std::sin(2.0f * pi / segments)));
        Mesh m;
        m.positions.emplace_back(0.0f);
        m.uvs.emplace_back(0.0f);
        for (int i = 0; i < segments; ++i) {
            const float phi = 2.0f * pi * float(i) / segments;
            m.positions.emplace_back(rim * std::cos(phi), rim * std::sin(phi), 0.0f);
            m.uvs.emplace_back(1.0f, float(i) / segments);
            m.faces.push_back({0, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % segments)});
        }
        return m;
    }
    static Mesh cube() { // [-1, 1]^3, faces outwards
        Mesh m;
        for (int i = 0; i < 8; ++i) {
            m.positions.emplace_back(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f,
                                     i & 4 ? 1.0f : -1.0f);
        }
        m.faces = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                   {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
        return m;
    }
    /// The unit sphere as 64 x 32 latitude-longitude quads, with smooth normals unless
    /// face_normals: the tracer intersects triangles only.
    static Mesh sphere(bool face_normals) {
        constexpr std::uint32_t sectors = 64;
        constexpr std::uint32_t rings = 32;
        Mesh m;
        for (std::uint32_t r = 0; r <= rings; ++r) {
            const float theta = pi * float(r) / float(rings);
            for (std::uint32_t s = 0; s <= sectors; ++s) {
                const float phi = 2.0f * pi * float(s) / float(sectors);
                const glm::vec3 p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                  std::cos(theta));
                m.positions.push_back(p);
                m.uvs.emplace_back(float(s) / float(sectors), float(r) / float(rings));
                if (!face_normals) {
                    m.normals.push_back(p);
                }
            }
        }
        for (std::uint32_t r = 0; r < rings; ++r) {
            for (std::uint32_t s = 0; s < sectors; ++s) {
                const std::uint32_t a = r * (sectors + 1) + s;
                const std::uint32_t b = a + sectors + 1;
                if (r > 0) { // not a sliver at the north pole
                    m.faces.push_back({a, b, a + 1});
                }
                if (r + 1 < rings) { // nor at the south pole
                    m.faces.push_back({a + 1, b, b + 1});
                }
            }
        }
        return m;
    }

    struct Include {
        std::string key; ///< the file, canonical, to find cycles
        std::string at;  ///< file:line of the <include>; empty for the scene file
    };
    /// A top-level element, and the file and includes it was read from.
    struct Item {
        const Element* element;
        std::string file;
        std::vector<Include> includes;
    };

    std::string main_path_; ///< the scene file
    std::string path_;      ///< the file being read
    std::vector<Include> includes_;
    std::list<tinyxml2::XMLDocument> documents_; ///< every file read, while items point in them
    std::vector<Item> items_;
    std::map<std::string, std::string> ids_; ///< each id, and the file:line that gave it
    std::map<std::string, std::string> defaults_;
    std::map<std::string, Material> named_;
    std::map<std::string, Colour> emitters_;
    Scene scene_;
    bool has_sensor_ = false;
    bool has_environment_ = false;
};

} // namespace

Scene load_mitsuba(const std::string& path) {
    return Loader(path).load();
}

} // namespace pt
