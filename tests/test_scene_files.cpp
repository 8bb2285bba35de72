// Scene files: the Mitsuba 3 XML subset and OBJ/MTL, the shared scenes, and broken files.
#include "catch.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "image.hpp"
#include "materials.hpp"
#include "meshes.hpp"
#include "mitsuba.hpp"
#include "obj.hpp"
#include "render_support.hpp"
#include "scene.hpp"
#include "spectrum.hpp"

#include <zlib.h>

namespace {
/// Writes `text` to a file of its own in the temporary directory and returns its path.
std::string scene_file(const std::string& name, const std::string& text) {
    const auto path = std::filesystem::temp_directory_path() / ("rlpg-" + name + ".xml");
    std::ofstream(path) << text;
    return path.string();
}

const std::string sensor = R"(<sensor type="perspective"><float name="fov" value="40"/>
  <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
</sensor>)";

/// A scene file of the 8 x 8 sensor and `body`, written under `name` and loaded.
pt::Scene scene_of(const std::string& name, const std::string& body) {
    return pt::load_mitsuba(scene_file(name, "<scene>" + sensor + body + "</scene>"));
}
/// The same with `emitters` beside a rectangle.
pt::Scene with_emitters(const std::string& name, const std::string& emitters) {
    return scene_of(name, emitters + "<shape type=\"rectangle\"/>");
}
/// Whether the scene's first warning says `what`.
bool first_warning_says(const pt::Scene& scene, const std::string& what) {
    return !scene.warnings.empty() && scene.warnings.front().find(what) != std::string::npos;
}

/// A shared scene, loaded; none (with a warning saying so) when ../shared is absent.
std::optional<pt::Scene> shared_scene(const std::string& name) {
    const auto path = std::filesystem::path(RLPG_SHARED_SCENES) / name / "scene.xml";
    if (!std::filesystem::exists(path)) {
        WARN("skipped: " << path.string() << " is absent (../shared/scenes beside the repo)");
        return std::nullopt;
    }
    return pt::load_mitsuba(path.string());
}

/// The scene's triangles whose material passes `test`.
template <class Test>
std::size_t triangles_where(const pt::Scene& scene, Test test) {
    std::size_t count = 0;
    for (std::size_t t = 0; t < scene.triangle_count(); ++t) {
        count += test(scene.materials[scene.material_of[t]]);
    }
    return count;
}

std::size_t emissive_triangles(const pt::Scene& scene) {
    return triangles_where(scene,
                           [](const pt::Material& m) { return m.emission != pt::Colour(0.0f); });
}

std::size_t triangles_of_kind(const pt::Scene& scene, pt::BsdfKind kind) {
    return triangles_where(scene, [kind](const pt::Material& m) { return m.kind == kind; });
}

/// A few spp of nee and nee-guided: a finite image with light in it.
void check_renders(const pt::Scene& scene, int width, int height) {
    for (const std::string strategy : {"nee", "nee-guided"}) {
        const pt::RenderResult r = rlpg_test::tiny_render(scene, strategy, 2, width, height);
        INFO(strategy);
        for (const pt::Colour& c : r.image.pixels) {
            REQUIRE(std::isfinite(c.r + c.g + c.b));
        }
        CHECK(pt::luminance(r.image.mean()) > 0.0f);
        CHECK(r.guide_valid);
    }
}
} // namespace

TEST_CASE("the shared Cornell box loads and renders", "[pathtracer][scenes]") {
    const std::optional<pt::Scene> loaded = shared_scene("cornell-box");
    if (!loaded) {
        return;
    }
    const pt::Scene& scene = *loaded;
    CHECK(scene.triangle_count() == 6 * 2 + 2 * 12); // six rectangles, two cubes
    CHECK(emissive_triangles(scene) == 2);
    CHECK(scene.width == 1024);
    CHECK(scene.height == 1024);
    CHECK(glm::length(scene.camera.position - glm::vec3(0.0f, 1.0f, 6.8f)) < 1e-5f);
    check_renders(scene, 16, 16);
}

TEST_CASE("the shared veach-ajar loads: meshes, textures, rough metal", "[pathtracer][scenes]") {
    const std::optional<pt::Scene> loaded = shared_scene("veach-ajar");
    if (!loaded) {
        return;
    }
    const pt::Scene& scene = *loaded;
    CHECK(scene.triangle_count() == 4544 + 2); // fifteen OBJ meshes and the light rectangle
    CHECK(emissive_triangles(scene) == 2);
    CHECK(scene.textures.size() == 4); // three bitmaps and the floor's checkerboard
    CHECK(scene.width == 1280);
    CHECK(scene.height == 720);
    CHECK(scene.uvs.size() == scene.vertices.size());
    // The floor, the handle and three hinges.
    CHECK(triangles_of_kind(scene, pt::BsdfKind::conductor) == 2 + 2944 + 372 + 620 + 372);
    check_renders(scene, 32, 18);
}

TEST_CASE("the shared veach-bidir loads: glass, metal, two lights", "[pathtracer][scenes]") {
    const std::optional<pt::Scene> loaded = shared_scene("veach-bidir");
    if (!loaded) {
        return;
    }
    const pt::Scene& scene = *loaded;
    CHECK(scene.triangle_count() == 11540 + 4);
    CHECK(emissive_triangles(scene) == 4);
    CHECK(triangles_of_kind(scene, pt::BsdfKind::dielectric) == 7936);
    CHECK(scene.normals.size() == scene.vertices.size()); // the lamp and egg shade smoothly
    check_renders(scene, 24, 24);
}

TEST_CASE("a scene file in the supported subset loads as written", "[pathtracer][scenes]") {
    const std::string path = scene_file("good", R"(<scene version="3.0.0">
  <default name="side" value="2"/>
  )" + sensor + R"(
  <bsdf type="twosided" id="grey"><bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></bsdf>
  <shape type="rectangle">
    <transform name="to_world"><scale value="$side"/><rotate x="1" angle="90"/><translate y="-1"/></transform>
    <ref id="grey"/>
  </shape>
  <shape type="cube">
    <transform name="to_world"><scale x="-1" y="1" z="1"/></transform>
    <bsdf type="diffuse"/>
    <emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter>
  </shape>
</scene>)");
    const pt::Scene scene = pt::load_mitsuba(path);
    REQUIRE(scene.triangle_count() == 2 + 12);
    CHECK(scene.materials[scene.material_of[0]].albedo == pt::Colour(0.5f));
    CHECK(scene.materials[scene.material_of[2]].emission == pt::Colour(1, 2, 3));
    // Scaled by 2, turned to face -y... rotate(x, 90) takes +z to -y; then moved down by 1.
    const glm::vec3 a = scene.vertex(0, 0);
    const glm::vec3 normal =
        glm::normalize(glm::cross(scene.vertex(0, 1) - a, scene.vertex(0, 2) - a));
    CHECK(normal.y == Approx(-1.0f));
    CHECK(a.y == Approx(-1.0f));
    CHECK(std::abs(a.x) == Approx(2.0f));
    // The mirrored cube keeps its faces pointing outwards.
    for (std::size_t t = 2; t < 14; ++t) {
        const glm::vec3 v0 = scene.vertex(t, 0);
        const glm::vec3 n = glm::cross(scene.vertex(t, 1) - v0, scene.vertex(t, 2) - v0);
        const glm::vec3 centre = (v0 + scene.vertex(t, 1) + scene.vertex(t, 2)) / 3.0f;
        CHECK(glm::dot(n, centre) > 0.0f);
    }
    std::filesystem::remove(path);
}

TEST_CASE("broken scene files fail with a message that names the problem", "[pathtracer][scenes]") {
    const std::string shape = R"(<shape type="rectangle"><bsdf type="diffuse"/></shape>)";
    const std::vector<std::pair<std::string, std::string>> cases{
        {"", "not a readable file"},   // the file is missing: see below
        {"<scene>" + sensor, "Error"}, // unclosed tag: tinyxml2's message, with the line
        {"<scene>" + sensor + R"(<bsdf type="magic" id="m"/>)" + shape + "</scene>",
         "unsupported bsdf type 'magic'"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><transform name="to_world">
           <matrix value="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0"/></transform><bsdf type="diffuse"/>
           </shape></scene>)",
         "needs 16 numbers (or 9), not 15"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="diffuse">
           <rgb name="reflectance" value="0.5x"/></bsdf></shape></scene>)",
         "'0.5x' in 'value' is not a number"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="diffuse">
           <rgb name="reflectance" value="1e40"/></bsdf></shape></scene>)",
         "'1e40' in 'value' is out of a float's range"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><ref id="nowhere"/></shape></scene>)",
         "no bsdf or area emitter with id 'nowhere' in the scene"},
        {"<scene>" + sensor + R"(<emitter type="area"><rgb name="radiance" value="1"/></emitter>)" +
             shape + "</scene>",
         "an area emitter belongs to a shape"},
        {"<scene>" + sensor + R"(<include filename="rlpg-nowhere.xml"/>)" + shape + "</scene>",
         "cannot include"},
        {"<scene>" + sensor + R"(<shape type="obj"><string name="filename" value="m.obj"/>
           <bsdf type="diffuse"/></shape></scene>)",
         "m.obj: not a readable file"}, // a missing mesh
        {"<scene>" + sensor + R"(<shape type="cylinder"><bsdf type="diffuse"/></shape></scene>)",
         "unsupported shape type 'cylinder'"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="roughconductor">
           <string name="distribution" value="phong"/></bsdf></shape></scene>)",
         "unsupported microfacet distribution 'phong'"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="roughconductor">
           <float name="alpha_u" value="0.1"/></bsdf></shape></scene>)",
         "unsupported roughconductor property <float name=\"alpha_u\">"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="diffuse">
           <texture name="reflectance" type="bitmap"><string name="filename" value="none.png"/>
           </texture></bsdf></shape></scene>)",
         "none.png: cannot read the image"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="dielectric">
           <float name="int_ior" value="-1"/></bsdf></shape></scene>)",
         "'int_ior' must be positive"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="twosided">
           <bsdf type="dielectric"/></bsdf></shape></scene>)",
         "a dielectric is two-sided already"},
        {"<scene>" + shape + "</scene>", "no <sensor>"},
        {"<scene>" + sensor + R"(<shape type="$what"/></scene>)", "no <default> for '$what'"},
        // Misspelt attributes, which would otherwise be ignored, as Mitsuba refuses them.
        {"<scene>" + sensor + R"(<shape type="rectangle"><transform name="to_world">
           <translate yy="-0.5"/></transform></shape></scene>)",
         ":4: <translate> has no attribute 'yy' (it takes value, x, y, z)"},
        {"<scene>" + sensor + R"(<shape type="rectangle"><bsdf type="diffuse">
           <rgb name="reflectance" valeu="0.5"/></bsdf></shape></scene>)",
         "<rgb> has no attribute 'valeu' (it takes name, value)"},
        {"<scene>" + sensor + R"(<shape typ="rectangle"/></scene>)",
         "<shape> has no attribute 'typ' (it takes type, id, name)"},
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const std::string path =
            i == 0 ? (std::filesystem::temp_directory_path() / "rlpg-missing.xml").string()
                   : scene_file("broken-" + std::to_string(i), cases[i].first);
        INFO(cases[i].first);
        CHECK_THROWS_WITH(pt::load_mitsuba(path), rlpg_test::contains(cases[i].second));
        CHECK_THROWS_WITH(pt::load_mitsuba(path), rlpg_test::contains(path));
    }
    CHECK_THROWS_WITH(pt::load_mitsuba(scene_file("empty", "")), rlpg_test::contains("rlpg-empty"));
    CHECK_THROWS_WITH(pt::load_mitsuba(std::filesystem::temp_directory_path().string()),
                      rlpg_test::contains("not a readable file")); // a directory
}

namespace {
/// Writes `text` to `name` in a fresh folder of the temporary directory; returns its path.
std::string file_in(const std::string& folder, const std::string& name, const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / folder;
    std::filesystem::create_directories((dir / name).parent_path());
    std::ofstream(dir / name) << text;
    return (dir / name).string();
}

const std::string quad_obj = R"(v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
f 1/1/1 2/2/1 3/3/1 4/4/1
)";
} // namespace

TEST_CASE("an OBJ shape is placed by to_world, keeps uvs, and shades smoothly unless told",
          "[pathtracer][scenes]") {
    file_in("rlpg-obj", "quad.obj", quad_obj);
    const std::string path =
        file_in("rlpg-obj", "scene.xml", R"(<scene version="3.0.0">)" + sensor + R"(
  <shape type="obj"><string name="filename" value="quad.obj"/>
    <transform name="to_world"><scale x="-2"/><translate z="3"/></transform>
    <bsdf type="diffuse"/></shape>
  <shape type="obj"><string name="filename" value="quad.obj"/>
    <boolean name="face_normals" value="true"/><bsdf type="diffuse"/></shape>
  <shape type="rectangle"><bsdf type="diffuse"/></shape>
</scene>)");
    const pt::Scene scene = pt::load_mitsuba(path);
    REQUIRE(scene.triangle_count() == 2 + 2 + 2); // the quads triangulated
    REQUIRE(scene.uvs.size() == scene.vertices.size());
    REQUIRE(scene.normals.size() == scene.vertices.size());
    // Mirrored by x -> -2x, moved to z = 3: the winding turns so the face still faces +z.
    const glm::vec3 a = scene.vertex(0, 0);
    const glm::vec3 n = glm::cross(scene.vertex(0, 1) - a, scene.vertex(0, 2) - a);
    CHECK(n.z > 0.0f);
    CHECK(a.z == Approx(3.0f));
    float min_x = 0.0f;
    for (int corner = 0; corner < 3; ++corner) {
        min_x = std::min(min_x, scene.vertex(0, corner).x);
    }
    CHECK(min_x == Approx(-2.0f));
    CHECK(scene.normals[scene.indices[0]] == glm::vec3(0, 0, 1));
    // The unmirrored copy's second triangle is 1 3 4, corner 3 at uv (1, 1).
    CHECK(scene.uvs[scene.indices[10]] == glm::vec2(1, 1));
    // face_normals: no shading normals for the second quad; the rectangle is padded too.
    CHECK(scene.normals[scene.indices[6]] == glm::vec3(0.0f));
    CHECK(scene.normals.back() == glm::vec3(0.0f));
}

TEST_CASE("a sphere is tessellated at its centre and radius, normals outwards",
          "[pathtracer][scenes]") {
    const std::string path = file_in("rlpg-sphere", "scene.xml", R"(<scene>)" + sensor + R"(
  <shape type="sphere"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.5"/>
    <bsdf type="diffuse"/></shape></scene>)");
    const pt::Scene scene = pt::load_mitsuba(path);
    REQUIRE(scene.triangle_count() > 1000);
    const glm::vec3 centre(1, 2, 3);
    for (std::size_t t = 0; t < scene.triangle_count(); ++t) {
        const glm::vec3 v0 = scene.vertex(t, 0);
        REQUIRE(glm::length(v0 - centre) == Approx(0.5f).epsilon(1e-4));
        const glm::vec3 n = glm::cross(scene.vertex(t, 1) - v0, scene.vertex(t, 2) - v0);
        REQUIRE(glm::dot(n, v0 - centre) > 0.0f);
        REQUIRE(glm::length(scene.normals[scene.indices[3 * t]]) == Approx(1.0f));
    }
}

TEST_CASE("shapes too small for floats: warned of, refused when nothing else is there, "
          "rendered beside others",
          "[pathtracer][scenes]") {
    const std::string speck = R"(<shape type="sphere"><float name="radius" value="1e-28"/>
        </shape>)";
    CHECK_THROWS_WITH(scene_of("speck-alone", speck + R"(<emitter type="constant"/>)"),
                      rlpg_test::contains("the scene's 3968 triangles all have no area"));
    // Beside a lit rectangle it loads with a warning, and renders: its subnormal extents once
    // gave the BVH's binning an infinite scale and a write far outside its bins.
    const pt::Scene scene = scene_of("speck-beside", speck + R"(<shape type="rectangle">
        <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        <shape type="cube"><transform name="to_world"><translate z="3"/></transform></shape>)");
    CHECK(first_warning_says(scene, "the sphere's 3968 of 3968 triangles have no area"));
    check_renders(scene, 8, 8);
}

TEST_CASE("a plain OBJ with its MTL is a scene: Kd, Ke, a camera framing it",
          "[pathtracer][scenes]") {
    file_in("rlpg-objscene", "room.mtl",
            "newmtl lamp\nKd 0 0 0\nKe 5 5 5\n"
            "newmtl wall\nKd 0.5 0.4 0.3\n");
    const std::string path = file_in("rlpg-objscene", "room.obj", R"(mtllib room.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
v -0.2 -0.2 1
v 0.2 -0.2 1
v 0.2 0.2 1
usemtl wall
f 1 2 3 4
usemtl lamp
f 7 6 5
)");
    const pt::Scene scene = pt::load_obj_scene(path);
    REQUIRE(scene.triangle_count() == 3);
    CHECK(scene.materials[scene.material_of[0]].albedo == pt::Colour(0.5f, 0.4f, 0.3f));
    CHECK(scene.materials[scene.material_of[2]].emission == pt::Colour(5.0f));
    CHECK(emissive_triangles(scene) == 1);
    // The camera sees the bounds' centre from +z.
    CHECK(scene.camera.target.z == Approx(0.5f));
    CHECK(scene.camera.position.z > 1.0f);
    // The lamp faces down (winding 7 6 5), onto the wall.
    const pt::RenderResult r = rlpg_test::tiny_render(scene, "nee", 4, 16, 12);
    CHECK(pt::luminance(r.image.mean()) > 0.0f);
}

TEST_CASE("broken OBJ files fail with a message naming the file", "[pathtracer][scenes]") {
    const std::vector<std::pair<std::string, std::string>> cases{
        {"v 0 0 0\nv 1 0 0\n", "the mesh has no faces"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "rlpg-badobj"},
        // tinyobjloader would read these as 0; the line is named.
        {"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
         ":2: 'nan' in a 'v' line is not a finite number"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 inf\nf 1 2 3\n", ":4: 'inf'"},
        {"v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n", ":2: '1e39'"},
        // tinyobjloader would wrap this index to vertex 2.
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967298\n",
         ":4: '4294967298' in a 'f' line is not an index an OBJ file can hold"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1 2 4\n",
         ":4: '4' in a 'f' line refers to no vertex (3 given so far)"},
        {"f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", ":1: '1' in a 'f' line refers to no vertex (0"},
        {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "'-4' in a 'f' line refers to no vertex"},
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        const std::string path =
            file_in("rlpg-badobj", "mesh" + std::to_string(i) + ".obj", cases[i].first);
        INFO(cases[i].first);
        CHECK_THROWS_AS(pt::load_obj_scene(path), pt::SceneFileError);
        CHECK_THROWS_WITH(pt::load_obj_scene(path), rlpg_test::contains(cases[i].second));
        CHECK_THROWS_WITH(
            pt::append_obj(*std::make_unique<pt::Scene>(), path, glm::mat4(1.0f), false, 0),
            rlpg_test::contains(path));
    }
    // Files that parse, as scenes that cannot be rendered: named by the loader, not later.
    const std::string flat =
        file_in("rlpg-badobj", "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 3 2\n");
    CHECK_THROWS_WITH(pt::load_obj_scene(flat),
                      rlpg_test::contains("flat.obj: the scene's 2 triangles all have no area"));
    // Triangles inside a 1e-35 box: their areas underflow (they once crashed the BVH).
    const std::string speck = file_in("rlpg-badobj", "speck.obj",
                                      "v 0 0 0\nv 1e-35 0 0\nv 0 1e-35 0\nv 1e-35 1e-35 0\n"
                                      "f 1 2 3\nf 2 4 3\n");
    CHECK_THROWS_WITH(pt::load_obj_scene(speck),
                      rlpg_test::contains("speck.obj: the scene's 2 triangles all have no area"));
    // 2e38 is a finite float, but the square of the scene's diagonal is not.
    const std::string huge =
        file_in("rlpg-badobj", "huge.obj", "v 2e38 2e38 0\nv 0 0 0\nv 1 0 0\nf 1 2 3\n");
    CHECK_THROWS_WITH(pt::load_obj_scene(huge),
                      rlpg_test::contains("huge.obj: the scene is too large for float arithmetic"));
    CHECK_NOTHROW(pt::append_obj(*std::make_unique<pt::Scene>(), huge, glm::mat4(1.0f), false, 0));
    const std::string textured =
        file_in("rlpg-badobj", "textured.obj", "mtllib textured.mtl\nusemtl t\n" + quad_obj);
    file_in("rlpg-badobj", "textured.mtl", "newmtl t\nmap_Kd missing.png\n");
    CHECK_THROWS_WITH(pt::load_obj_scene(textured), rlpg_test::contains("missing.png"));
}

TEST_CASE("the field of view keeps its axis when the film changes shape", "[pathtracer][scenes]") {
    pt::Camera camera;
    camera.fov_degrees = 90.0f; // tan of the half angle: 1
    camera.fov_axis = pt::FovAxis::x;
    CHECK(camera.tan_half(200, 100).x == Approx(1.0f));
    CHECK(camera.tan_half(200, 100).y == Approx(0.5f));
    camera.fov_axis = pt::FovAxis::y;
    CHECK(camera.tan_half(200, 100).x == Approx(2.0f));
    CHECK(camera.tan_half(200, 100).y == Approx(1.0f));
    camera.fov_axis = pt::FovAxis::diagonal;
    CHECK(glm::length(camera.tan_half(300, 400)) == Approx(1.0f));
    CHECK(camera.tan_half(300, 400).x == Approx(0.6f));
    camera.fov_axis = pt::FovAxis::smaller; // y of a wide film, x of a tall one
    CHECK(camera.tan_half(200, 100).y == Approx(1.0f));
    CHECK(camera.tan_half(100, 200).x == Approx(1.0f));
    camera.fov_axis = pt::FovAxis::larger;
    CHECK(camera.tan_half(200, 100).x == Approx(1.0f));

    // A square-film Mitsuba scene (fov along x, the default) rendered twice as wide as tall
    // keeps its horizontal extent: its sides stay inside the box instead of going black.
    const std::optional<pt::Scene> loaded = shared_scene("cornell-box");
    if (!loaded) {
        return;
    }
    const pt::RenderResult wide = rlpg_test::tiny_render(*loaded, "nee", 4, 32, 16);
    for (const int x : {0, 31}) {
        double column = 0.0;
        for (int y = 0; y < 16; ++y) {
            column += pt::luminance(wide.image.pixels[std::size_t(y * 32 + x)]);
        }
        INFO("column " << x);
        CHECK(column > 0.0);
    }
    const std::string file = scene_file(
        "fov-axis", "<scene version=\"3.0.0\">" +
                        std::string(R"(<sensor type="perspective"><float name="fov" value="40"/>
  <string name="fov_axis" value="sideways"/></sensor>)") +
                        "</scene>");
    CHECK_THROWS_WITH(pt::load_mitsuba(file), rlpg_test::contains("fov_axis x, y, diagonal"));
}

TEST_CASE("includes are read in place, relative to their file; cycles and missing files named",
          "[pathtracer][scenes]") {
    const std::string dir = "rlpg-include";
    file_in(dir, "parts/camera.xml", "<scene>" + sensor + "</scene>");
    file_in(dir, "parts/light.xml", R"(<scene><include filename="materials.xml"/>
        <shape type="rectangle"><ref id="white"/><emitter type="area">
        <rgb name="radiance" value="5"/></emitter></shape></scene>)");
    file_in(dir, "parts/materials.xml",
            R"(<scene><bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8"/>
        </bsdf></scene>)");
    const std::string path = file_in(dir, "scene.xml", R"(<scene version="3.0.0">
        <include filename="parts/camera.xml"/>
        <include filename="parts/light.xml"/>
        <shape type="cube"><ref id="white"/></shape></scene>)");
    const pt::Scene scene = pt::load_mitsuba(path);
    CHECK(scene.width == 8);
    CHECK(emissive_triangles(scene) == 2);
    CHECK(scene.triangle_count() == 14);

    // A name an included file gives relative to the scene file's folder, which Mitsuba's
    // file resolver searches too.
    file_in(dir, "meshes/quad.obj", quad_obj);
    file_in(dir, "parts/mesh.xml", R"(<scene><shape type="obj">
        <string name="filename" value="meshes/quad.obj"/></shape></scene>)");
    const pt::Scene resolved = pt::load_mitsuba(file_in(dir, "resolved.xml",
                                                        "<scene>" + sensor +
                                                            R"(<include filename="parts/mesh.xml"/>
        </scene>)"));
    CHECK(resolved.triangle_count() == 2);

    // A cycle names the chain of includes that led to it.
    file_in(dir, "a.xml", R"(<scene><include filename="b.xml"/></scene>)");
    file_in(dir, "b.xml", "<scene>\n<include filename=\"a.xml\"/></scene>");
    const std::string cyclic =
        file_in(dir, "cycle.xml", R"(<scene><include filename="a.xml"/></scene>)");
    CHECK_THROWS_WITH(pt::load_mitsuba(cyclic), rlpg_test::contains("include cycle"));
    CHECK_THROWS_WITH(pt::load_mitsuba(cyclic), rlpg_test::contains("b.xml:2: "));
    CHECK_THROWS_WITH(pt::load_mitsuba(cyclic), rlpg_test::contains("included from"));
    const std::string itself =
        file_in(dir, "itself.xml", R"(<scene><include filename="itself.xml"/></scene>)");
    CHECK_THROWS_WITH(pt::load_mitsuba(itself), rlpg_test::contains("include cycle"));
    // An error inside an included file names that file and where it was included from.
    file_in(dir, "broken.xml", R"(<scene><bsdf type="magic" id="m"/></scene>)");
    const std::string outer = file_in(dir, "outer.xml", R"(<scene>
        <include filename="broken.xml"/></scene>)");
    CHECK_THROWS_WITH(pt::load_mitsuba(outer),
                      rlpg_test::contains("broken.xml:1: unsupported bsdf type 'magic'"));
    CHECK_THROWS_WITH(pt::load_mitsuba(outer), rlpg_test::contains("(included from "));
    CHECK_THROWS_WITH(pt::load_mitsuba(outer), rlpg_test::contains("outer.xml:2)"));
}

TEST_CASE("files of version 0.6 read as Mitsuba 3 upgrades them; camelCase elsewhere is named",
          "[pathtracer][scenes]") {
    const std::string old = R"(<scene version="0.6.0">
        <default name="myWidth" value="8"/>
        <sensor type="perspective"><string name="fovAxis" value="y"/>
          <transform name="toWorld"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
          </transform>
          <film type="hdrfilm"><integer name="width" value="$myWidth"/>
            <integer name="height" value="4"/></film></sensor>
        <integrator type="path"><integer name="maxDepth" value="5"/>
          <integer name="rrDepth" value="2"/></integrator>
        <shape type="rectangle"><bsdf type="diffuse">
          <rgb name="diffuseReflectance" value="0.25"/></bsdf></shape>
        <shape type="cube"><boolean name="faceNormals" value="true"/>
          <bsdf type="dielectric"><float name="intIOR" value="1.3"/>
            <float name="extIOR" value="1.1"/></bsdf></shape>
        <shape type="rectangle"><bsdf type="diffuse"><texture name="reflectance"
          type="checkerboard"><float name="uoffset" value="0.5"/><float name="uscale" value="4"/>
          </texture></bsdf></shape></scene>)";
    const pt::Scene scene = pt::load_mitsuba(scene_file("version-0.6", old));
    CHECK(scene.width == 8);
    CHECK(scene.camera.fov_axis == pt::FovAxis::y);
    CHECK(scene.max_depth == 5);
    CHECK(scene.roulette_depth == 2);
    CHECK(scene.materials[scene.material_of[0]].albedo == pt::Colour(0.25f));
    const pt::Material& glass = scene.materials[scene.material_of[2]];
    CHECK(glass.ior == Approx(1.3f / 1.1f));
    // uoffset then uscale, as Mitsuba's to_uv = scale x translate: u' = 4 (u + 0.5).
    const glm::mat3& to_uv = scene.textures.front().to_uv;
    CHECK((to_uv * glm::vec3(0.25f, 0.0f, 1.0f)).x == Approx(3.0f));

    // The same names in a file of version 3 (or of none) are refused, saying why.
    std::string current = old;
    current.replace(current.find("0.6.0"), 5, "3.0.0");
    CHECK_THROWS_WITH(pt::load_mitsuba(scene_file("version-3-camel", current)),
                      rlpg_test::contains("'fovAxis' is a Mitsuba 0.6 name"));
    CHECK_THROWS_WITH(pt::load_mitsuba(scene_file("version-bad", R"(<scene version="three">
        </scene>)")),
                      rlpg_test::contains("version 'three' is not major.minor.patch"));

    // A shared scene written as 0.6 (every snake_case name in camelCase, <default>s kept)
    // renders the image of its 3.0 form.
    const auto path = std::filesystem::path(RLPG_SHARED_SCENES) / "cornell-box" / "scene.xml";
    if (!std::filesystem::exists(path)) {
        WARN("skipped: " << path.string() << " is absent (../shared/scenes beside the repo)");
        return;
    }
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string rewritten;
    std::size_t renamed = 0;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
        if (line.find("<default") == std::string::npos) {
            for (std::size_t at = 0; (at = line.find("name=\"", at)) != std::string::npos;) {
                at += 6;
                for (std::size_t i = at; i < line.size() && line[i] != '"'; ++i) {
                    if (line[i] == '_' && i + 1 < line.size() && std::islower(line[i + 1])) {
                        line.erase(i, 1);
                        line[i] = char(std::toupper(line[i]));
                        ++renamed;
                    }
                }
            }
        }
        rewritten += line + "\n";
    }
    const std::size_t version = rewritten.find("version=\"3.0.0\"");
    REQUIRE(version != std::string::npos);
    rewritten.replace(version, 15, "version=\"0.6.0\"");
    CHECK(renamed >= 10); // to_world, max_depth, ...
    const pt::Scene upgraded = pt::load_mitsuba(scene_file("cornell-box-0.6", rewritten));
    const pt::Scene original = pt::load_mitsuba(path.string());
    CHECK(pt::fingerprint(upgraded) == pt::fingerprint(original));
    const pt::Image a = rlpg_test::tiny_render(upgraded, "nee-guided", 2, 32, 32).image;
    const pt::Image b = rlpg_test::tiny_render(original, "nee-guided", 2, 32, 32).image;
    CHECK(a.pixels == b.pixels);
}

TEST_CASE("emitters by reference, in either order, and Mitsuba's default bsdf",
          "[pathtracer][scenes]") {
    const std::string path = scene_file("refs", "<scene>" + sensor + R"(
        <emitter type="area" id="lamp"><rgb name="radiance" value="2 3 4"/></emitter>
        <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.3"/></bsdf>
        <shape type="rectangle"><ref id="lamp"/><ref id="grey"/></shape>
        <shape type="rectangle"><ref id="grey"/><ref id="lamp"/></shape>
        <shape type="cube"/></scene>)");
    const pt::Scene scene = pt::load_mitsuba(path);
    CHECK(emissive_triangles(scene) == 4);
    for (std::size_t t = 0; t < 4; ++t) {
        const pt::Material& m = scene.materials[scene.material_of[t]];
        CHECK(m.emission == pt::Colour(2, 3, 4));
        CHECK(m.albedo == pt::Colour(0.3f));
    }
    // The cube has no bsdf: diffuse, reflectance 0.5, one-sided, as in Mitsuba.
    const pt::Material& cube = scene.materials[scene.material_of[4]];
    CHECK(cube.kind == pt::BsdfKind::diffuse);
    CHECK(cube.albedo == pt::Colour(0.5f));
    CHECK_FALSE(cube.two_sided);
}

TEST_CASE("references resolve after parsing, ids are unique, a shape has one bsdf and emitter",
          "[pathtracer][scenes]") {
    // Refs to what the file declares later, as Mitsuba's own example scenes write them.
    const pt::Scene later = scene_of("forward", R"(
        <shape type="rectangle"><ref id="lamp"/><ref id="grey"/></shape>
        <emitter type="area" id="lamp"><rgb name="radiance" value="2 3 4"/></emitter>
        <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.3"/></bsdf>)");
    CHECK(later.materials[later.material_of[0]].emission == pt::Colour(2, 3, 4));
    CHECK(later.materials[later.material_of[0]].albedo == pt::Colour(0.3f));

    const std::vector<std::pair<std::string, std::string>> refused{
        {R"(<bsdf type="diffuse" id="a"/><shape type="cube"><bsdf type="diffuse" id="a"/>
           </shape>)",
         ":3: a second object with id 'a' (the first is at "},
        {R"(<emitter type="area" id="x"><rgb name="radiance" value="1"/></emitter>
           <bsdf type="diffuse" id="x"/><shape type="cube"/>)",
         "a second object with id 'x'"},
        {R"(<shape type="cube"><emitter type="area"><rgb name="radiance" value="1"/></emitter>
           <emitter type="area"><rgb name="radiance" value="2"/></emitter></shape>)",
         ":4: a second emitter for one shape"},
        {R"(<emitter type="area" id="l"><rgb name="radiance" value="1"/></emitter>
           <shape type="cube"><ref id="l"/><ref id="l"/></shape>)",
         "a second emitter for one shape"},
        {R"(<shape type="cube"><bsdf type="diffuse"/><bsdf type="conductor"/></shape>)",
         "a second bsdf for one shape"},
    };
    for (std::size_t i = 0; i < refused.size(); ++i) {
        INFO(refused[i].first);
        CHECK_THROWS_WITH(scene_of("refused-" + std::to_string(i), refused[i].first),
                          rlpg_test::contains(refused[i].second));
    }
}

TEST_CASE("transforms in Mitsuba 3's forms: rotate by value, 3 x 3 matrices, lookat's checks",
          "[pathtracer][scenes]") {
    const auto corner = [](const std::string& name, const std::string& transform) {
        const pt::Scene scene = scene_of(name, R"(<shape type="rectangle">
            <transform name="to_world">)" + transform +
                                                   R"(</transform></shape>)");
        return scene.vertex(0, 0);
    };
    // The rectangle's first corner is (-1, -1, 0).
    const glm::vec3 by_value = corner("rotate-value", R"(<rotate value="1, 0, 0" angle="90"/>)");
    const glm::vec3 by_axes = corner("rotate-axes", R"(<rotate x="1" angle="90"/>)");
    CHECK(glm::length(by_value - by_axes) < 1e-6f);
    CHECK(glm::length(by_value - glm::vec3(-1, 0, -1)) < 1e-6f);
    const glm::vec3 nine = corner("matrix-9", R"(<matrix value="0 -1 0  1 0 0  0 0 1"/>)");
    const glm::vec3 sixteen =
        corner("matrix-16", R"(<matrix value="0 -1 0 0  1 0 0 0  0 0 1 0  0 0 0 1"/>)");
    CHECK(nine == sixteen);
    CHECK(nine == glm::vec3(1, -1, 0));

    const auto camera = [](const std::string& name, const std::string& lookat) {
        return pt::load_mitsuba(scene_file(name, R"(<scene><sensor type="perspective">
            <transform name="to_world">)" + lookat + R"(</transform></sensor>
            <shape type="rectangle"/></scene>)"));
    };
    // No up: any across the view, as Mitsuba makes one.
    const pt::Scene no_up =
        camera("lookat-no-up", R"(<lookat origin="0, 0, 5" target="0, 0, 0"/>)");
    CHECK(std::abs(glm::dot(no_up.camera.up, glm::vec3(0, 0, 1))) < 1e-6f);
    CHECK_THROWS_WITH(camera("lookat-nowhere", R"(<lookat origin="1, 2, 3" target="1, 2, 3"
                                  up="0, 1, 0"/>)"),
                      rlpg_test::contains("<lookat> looks nowhere: its target is its origin"));
    CHECK_THROWS_WITH(camera("lookat-parallel", R"(<lookat origin="0, 0, 0" target="0, 3, 0"
                                  up="0, 1, 0"/>)"),
                      rlpg_test::contains("up is parallel to its view"));
    CHECK_THROWS_WITH(corner("rotate-zero", R"(<rotate value="0, 0, 0" angle="90"/>)"),
                      rlpg_test::contains("<rotate> needs a non-zero axis"));
    CHECK_THROWS_WITH(corner("matrix-12", R"(<matrix value="1 0 0 0 1 0 0 0 1 0 0 0"/>)"),
                      rlpg_test::contains("a <matrix> needs 16 numbers (or 9), not 12"));
}

TEST_CASE("a pinhole sensor accepts clip and focus distances, and warns of an aperture",
          "[pathtracer][scenes]") {
    const std::string path = scene_file("sensor", R"(<scene><sensor type="perspective">
        <float name="fov" value="40"/><float name="near_clip" value="0.01"/>
        <float name="far_clip" value="1000"/><float name="focus_distance" value="3"/>
        <float name="aperture_radius" value="0"/>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/>
        </film></sensor><shape type="rectangle"/></scene>)");
    const pt::Scene pinhole = pt::load_mitsuba(path);
    CHECK(pinhole.width == 8);
    CHECK(pinhole.warnings.empty());
    const std::string lens = scene_file("sensor-lens", R"(<scene><sensor type="perspective">
        <float name="aperture_radius" value="0.1"/></sensor><shape type="rectangle"/></scene>)");
    const std::vector<std::string> warnings = pt::load_mitsuba(lens).warnings;
    REQUIRE(warnings.size() == 1);
    CHECK(warnings[0].find(":2: aperture_radius ignored: the camera is a pinhole") !=
          std::string::npos);
    const std::string negative = scene_file("sensor-negative", R"(<scene><sensor type="perspective">
        <float name="near_clip" value="-1"/></sensor><shape type="rectangle"/></scene>)");
    CHECK_THROWS_WITH(pt::load_mitsuba(negative),
                      rlpg_test::contains("'near_clip' must be positive"));
}

TEST_CASE("spectra become linear sRGB as Mitsuba 3 converts them: reflectances under D65, "
          "emitters as they are",
          "[pathtracer][scenes]") {
    // The colour-matching fit against the CIE 1931 table (published values) within 1%, and
    // D65 at published points of its table, 5 nm ones interpolated.
    CHECK(pt::cie_1931(555.0).y == Approx(1.0).epsilon(0.01));
    CHECK(pt::cie_1931(600.0).x == Approx(1.0622).epsilon(0.01));
    CHECK(pt::cie_1931(450.0).z == Approx(1.7721).epsilon(0.01));
    CHECK(pt::cie_1931(700.0).y == Approx(0.0041).margin(0.002));
    CHECK(pt::cie_d65(560.0) == 100.0);
    CHECK(pt::cie_d65(460.0) == Approx(117.812));
    CHECK(pt::cie_d65(555.0) == Approx(102.023).epsilon(1e-5));

    const auto load = [](const std::string& name, const std::string& tag,
                         const std::string& value) {
        const pt::Scene scene = pt::load_mitsuba(
            scene_file("spectrum-" + name, "<scene>" + sensor +
                                               R"(<shape type="rectangle"><bsdf type="diffuse">
            <)" + tag + R"( name="reflectance" value=")" +
                                               value + R"("/></bsdf><emitter type="area"><)" + tag +
                                               R"( name="radiance" value=")" + value +
                                               R"("/></emitter></shape></scene>)"));
        const pt::Material& m = scene.materials[scene.material_of[0]];
        return std::pair(m.albedo, m.emission);
    };
    // Constants: a reflectance's in every channel, an emitter's times the sRGB of equal energy,
    // XYZ (1, 1, 1) through the sRGB matrix.
    const glm::vec3 equal_energy(3.2406f - 1.5372f - 0.4986f, -0.9689f + 1.8758f + 0.0415f,
                                 0.0557f - 0.2040f + 1.0570f);
    const auto [constant_albedo, constant_emission] = load("constant", "spectrum", "0.78");
    CHECK(constant_albedo == pt::Colour(0.78f));
    for (int c = 0; c < 3; ++c) {
        CHECK(constant_emission[c] == Approx(0.78f * equal_energy[c]).epsilon(1e-5));
    }
    CHECK(load("rgb", "rgb", "0.78") == std::pair(pt::Colour(0.78f), pt::Colour(0.78f)));
    // A flat list over the visible range: a reflectance white (D65 is sRGB's white), an
    // emitter as the constant.
    const auto [flat_albedo, flat_emission] = load("flat", "spectrum", "360:0.78, 830:0.78");
    for (int c = 0; c < 3; ++c) {
        CHECK(flat_albedo[c] == Approx(0.78f).epsilon(0.01));
        CHECK(flat_emission[c] == Approx(constant_emission[c]).epsilon(0.01));
    }
    // A spectrum is zero outside its pairs: 550-830 nm of 1 has no blue.
    CHECK(load("half", "spectrum", "550:1, 830:1").second.b < 0.05f * equal_energy.b);

    // A red-ish spectrum against the same integral done here by the trapezoid rule on a
    // 0.05 nm grid, the sRGB matrix written out.
    const std::string red_list = "400:0.05, 550:0.05, 600:0.8, 700:0.8";
    const auto [red_albedo, red_emission] = load("red", "spectrum", red_list);
    const auto red = [](double nm) {
        return nm < 400 || nm > 700 ? 0.0
               : nm <= 550          ? 0.05
               : nm >= 600          ? 0.8
                                    : 0.05 + 0.75 * (nm - 550) / 50;
    };
    const auto srgb = [](const glm::dvec3& v) {
        return glm::dvec3(3.2406 * v.x - 1.5372 * v.y - 0.4986 * v.z,
                          -0.9689 * v.x + 1.8758 * v.y + 0.0415 * v.z,
                          0.0557 * v.x - 0.2040 * v.y + 1.0570 * v.z);
    };
    for (const bool under_d65 : {true, false}) {
        glm::dvec3 xyz(0.0);
        double y = 0.0;
        for (double nm = 360; nm < 830; nm += 0.05) {
            for (const double l : {nm, nm + 0.05}) {
                const double w = 0.5 * (under_d65 ? pt::cie_d65(l) : 1.0);
                xyz += red(l) * w * pt::cie_1931(l);
                y += w * pt::cie_1931(l).y;
            }
        }
        const glm::dvec3 expected = srgb(xyz / y);
        const pt::Colour got = under_d65 ? red_albedo : red_emission;
        for (int c = 0; c < 3; ++c) {
            INFO((under_d65 ? "reflectance" : "emission")
                 << ", channel " << c << ": " << got[c] << " against " << expected[c]);
            CHECK(got[c] == Approx(expected[c]).epsilon(0.01));
        }
    }
    CHECK(red_albedo.r > 3 * red_albedo.b);
    // A reflectance out of gamut is clamped to [0, 1]; an emitter only at 0.
    const auto [saturated_albedo, saturated_emission] =
        load("saturated", "spectrum", "600:0.99, 640:0.99");
    CHECK(saturated_albedo.r <= 1.0f);
    CHECK(saturated_albedo.g == 0.0f);
    CHECK(saturated_emission.g == 0.0f);

    CHECK_THROWS_WITH(load("decreasing", "spectrum", "500:0.5, 400:0.5"),
                      rlpg_test::contains("not a wavelength:value pair in increasing wavelength"));
    CHECK_THROWS_WITH(load("broken", "spectrum", "400:0.5, 500:x"), rlpg_test::contains("'500:x'"));
    CHECK_THROWS_WITH(load("half-pair", "spectrum", "400:"), rlpg_test::contains("'400:'"));
    CHECK_THROWS_WITH(pt::load_mitsuba(scene_file("spectrum-file", "<scene>" + sensor + R"(
        <shape type="rectangle"><bsdf type="diffuse"><spectrum name="reflectance"
        filename="paint.spd"/></bsdf></shape></scene>)")),
                      rlpg_test::contains("spectrum files are not supported"));
}

TEST_CASE("constant and envmap emitters light the scene from outside", "[pathtracer][scenes]") {
    const pt::Scene constant = pt::load_mitsuba(scene_file("constant", "<scene>" + sensor + R"(
        <emitter type="constant"><rgb name="radiance" value="0.5 1 2"/></emitter>
        <shape type="rectangle"/></scene>)"));
    CHECK(constant.environment.present());
    CHECK(constant.environment.image.pixels.empty());
    CHECK(constant.environment.eval({0, 0, 1}) == pt::Colour(0.5f, 1.0f, 2.0f));
    CHECK(constant.warnings.empty());

    // A 4 x 2 image, each texel its own colour, turned 90 degrees about +y and scaled by 3.
    pt::Image texels(4, 2);
    for (std::size_t i = 0; i < texels.pixels.size(); ++i) {
        texels.pixels[i] = pt::Colour(float(i + 1));
    }
    const auto exr = std::filesystem::temp_directory_path() / "rlpg-sky.exr";
    pt::save_hdr(texels, exr.string());
    const pt::Scene envmap = pt::load_mitsuba(scene_file("envmap", "<scene>" + sensor +
                                                                       R"(<emitter type="envmap">
        <string name="filename" value=")" + exr.string() + R"("/>
        <float name="scale" value="3"/>
        <transform name="to_world"><rotate y="1" angle="90"/></transform></emitter>
        <shape type="rectangle"/></scene>)"));
    REQUIRE(envmap.environment.image.width == 4);
    // Mitsuba's layout: the top row looks up; u = 0 along the map's -z, 1/4 along +x, 1/2
    // along +z, 3/4 along -x; the rotation turns the map's +x to world -z, its +z to world +x.
    const auto seen = [&](float x, float y, float z) {
        return envmap.environment.eval(glm::normalize(glm::vec3(x, y, z))).r / 3.0f;
    };
    CHECK(seen(-1.0f, -0.3f, 0.0f) == Approx(5.0f).epsilon(1e-3));
    CHECK(seen(0.0f, 0.3f, -1.0f) == Approx(2.0f).epsilon(1e-3));
    CHECK(seen(1.0f, -0.3f, 0.0f) == Approx(7.0f).epsilon(1e-3));
    CHECK(seen(0.0f, 0.3f, 1.0f) == Approx(4.0f).epsilon(1e-3));

    CHECK_THROWS_WITH(
        with_emitters("two-skies", R"(<emitter type="constant"/><emitter type="constant"/>)"),
        rlpg_test::contains("a second environment emitter"));
    CHECK_THROWS_WITH(with_emitters("no-map", R"(<emitter type="envmap"/>)"),
                      rlpg_test::contains("an envmap needs <string name=\"filename\">"));
    CHECK_THROWS_WITH(with_emitters("missing-map", R"(<emitter type="envmap">
        <string name="filename" value="no-such-sky.exr"/></emitter>)"),
                      rlpg_test::contains("no-such-sky.exr"));
    CHECK_THROWS_WITH(with_emitters("stretched-sky", R"(<emitter type="envmap">
        <string name="filename" value=")" + exr.string() +
                                                         R"("/>
        <transform name="to_world"><scale x="2"/></transform></emitter>)"),
                      rlpg_test::contains("must be a rotation"));
    CHECK_THROWS_WITH(with_emitters("negative-sky", R"(<emitter type="constant">
        <rgb name="radiance" value="-1"/></emitter>)"),
                      rlpg_test::contains("radiance must not be negative"));
    CHECK(first_warning_says(with_emitters("black-sky", R"(<emitter type="constant">
        <rgb name="radiance" value="0"/></emitter>)"),
                             "sends no light"));
    const auto black = std::filesystem::temp_directory_path() / "rlpg-black-sky.exr";
    pt::save_hdr(pt::Image(4, 2), black.string());
    CHECK(first_warning_says(with_emitters("black-map", R"(<emitter type="envmap">
        <string name="filename" value=")" + black.string() + R"("/></emitter>)"),
                             "the envmap emitter sends no light"));
}

TEST_CASE("point, spot and directional emitters: placed, aimed, and checked",
          "[pathtracer][scenes]") {
    const pt::Scene scene = with_emitters("delta-lights", R"(
        <emitter type="point"><point name="position" x="1" y="2" z="3"/>
            <rgb name="intensity" value="4 5 6"/></emitter>
        <emitter type="point"><transform name="to_world"><translate x="-1"/></transform>
            <float name="intensity" value="2"/></emitter>
        <emitter type="spot"><rgb name="intensity" value="7"/>
            <float name="cutoff_angle" value="30"/>
            <transform name="to_world"><lookat origin="0, 5, 0" target="0, 0, 0" up="0, 0, 1"/>
            </transform></emitter>
        <emitter type="directional"><vector name="direction" value="0, -2, 0"/>
            <spectrum name="irradiance" value="3"/></emitter>
        <emitter type="directional"><transform name="to_world"><rotate x="1" angle="90"/>
            </transform></emitter>)");
    REQUIRE(scene.delta_lights.size() == 5);
    CHECK(scene.warnings.empty());
    using Kind = pt::DeltaLight::Kind;
    const pt::DeltaLight& point = scene.delta_lights[0];
    CHECK(point.kind == Kind::point);
    CHECK(point.position == glm::vec3(1, 2, 3));
    CHECK(point.intensity == pt::Colour(4, 5, 6));
    CHECK(scene.delta_lights[1].position == glm::vec3(-1, 0, 0));
    CHECK(scene.delta_lights[1].intensity == pt::Colour(2.0f));
    const pt::DeltaLight& spot = scene.delta_lights[2];
    CHECK(spot.kind == Kind::spot);
    CHECK(spot.position == glm::vec3(0, 5, 0));
    CHECK(glm::length(spot.direction - glm::vec3(0, -1, 0)) < 1e-6f);
    CHECK(spot.cutoff == Approx(30.0 * 3.14159265358979 / 180.0));
    CHECK(spot.beam == Approx(0.75 * spot.cutoff)); // Mitsuba's default beam_width
    CHECK(scene.delta_lights[3].kind == Kind::directional);
    CHECK(scene.delta_lights[3].direction == glm::vec3(0, -1, 0));
    // A constant spectrum of an emitter is Mitsuba 3's equal-energy colour times its value.
    CHECK(scene.delta_lights[3].intensity.r == Approx(3.0f * 1.2048f).epsilon(1e-4));
    CHECK(scene.delta_lights[3].intensity.b == Approx(3.0f * 0.9087f).epsilon(1e-4));
    // The default, +z, turned 90 degrees about +x: along -y; and Mitsuba's default irradiance.
    CHECK(glm::length(scene.delta_lights[4].direction - glm::vec3(0, -1, 0)) < 1e-6f);
    CHECK(scene.delta_lights[4].intensity == pt::Colour(1.0f));

    CHECK_THROWS_WITH(with_emitters("point-twice", R"(<emitter type="point">
        <point name="position" value="0, 1, 0"/>
        <transform name="to_world"><translate y="1"/></transform></emitter>)"),
                      rlpg_test::contains("to_world or its position, not both"));
    CHECK_THROWS_WITH(with_emitters("no-direction", R"(<emitter type="directional">
        <vector name="direction" x="0" y="0" z="0"/></emitter>)"),
                      rlpg_test::contains("a direction that is not zero"));
    CHECK_THROWS_WITH(with_emitters("wide-spot", R"(<emitter type="spot">
        <float name="cutoff_angle" value="200"/></emitter>)"),
                      rlpg_test::contains("cutoff_angle must be in (0, 180]"));
    CHECK_THROWS_WITH(with_emitters("wide-beam", R"(<emitter type="spot">
        <float name="cutoff_angle" value="10"/><float name="beam_width" value="15"/></emitter>)"),
                      rlpg_test::contains("beam_width must be in [0, cutoff_angle]"));
    CHECK_THROWS_WITH(with_emitters("negative-point", R"(<emitter type="point">
        <rgb name="intensity" value="-1"/></emitter>)"),
                      rlpg_test::contains("intensity must not be negative"));
    CHECK_THROWS_WITH(with_emitters("spot-texture", R"(<emitter type="spot">
        <texture name="texture" type="bitmap"/></emitter>)"),
                      rlpg_test::contains("unsupported spot property <texture name=\"texture\">"));
    CHECK(first_warning_says(with_emitters("dark-point", R"(<emitter type="point">
        <rgb name="intensity" value="0"/></emitter>)"),
                             "sends no light"));
}

TEST_CASE("the integrator's max_depth and rr_depth count as in Mitsuba; the rest warns",
          "[pathtracer][scenes]") {
    const auto load = [&](const std::string& name, const std::string& integrator) {
        return pt::load_mitsuba(scene_file(name, "<scene>" + integrator + sensor +
                                                     "<shape type=\"rectangle\"/></scene>"));
    };
    const pt::Scene both = load("depths", R"(<integrator type="path">
        <integer name="max_depth" value="7"/><integer name="rr_depth" value="4"/></integrator>)");
    CHECK(both.max_depth == 7);
    CHECK(both.roulette_depth == 4);
    CHECK(both.warnings.empty());
    CHECK(load("unlimited", R"(<integrator type="path"><integer name="max_depth" value="-1"/>
        </integrator>)")
              .max_depth == std::numeric_limits<int>::max());
    const pt::Scene none = load("no-integrator", "");
    CHECK_FALSE(none.max_depth.has_value());
    CHECK_FALSE(none.roulette_depth.has_value());
    const pt::Scene other = load("volpath", R"(<integrator type="volpath">
        <boolean name="hide_emitters" value="true"/></integrator>)");
    REQUIRE(other.warnings.size() == 2);
    CHECK(other.warnings[0].find("integrator 'volpath' ignored") != std::string::npos);
    CHECK(other.warnings[1].find("hide_emitters") != std::string::npos);
    CHECK_THROWS_WITH(load("zero-depth", R"(<integrator type="path">
        <integer name="max_depth" value="0"/></integrator>)"),
                      rlpg_test::contains("max_depth must be -1 (unlimited) or at least 1"));
    CHECK_THROWS_WITH(load("half-depth", R"(<integrator type="path">
        <integer name="rr_depth" value="2.5"/></integrator>)"),
                      rlpg_test::contains("'rr_depth' must be an integer"));
}

namespace {
/// Writes `bytes` to a file of its own in the temporary directory and returns its path.
std::string binary_file(const std::string& name, const std::string& bytes) {
    const auto path = std::filesystem::temp_directory_path() / ("rlpg-" + name);
    std::ofstream(path, std::ios::binary) << bytes;
    return path.string();
}

/// Appends v's bytes, little-endian or big-endian.
template <class T>
void put(std::string& out, T v, bool big_endian = false) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    const std::uint16_t probe = 1;
    if ((*reinterpret_cast<const char*>(&probe) == 1) == big_endian) {
        std::reverse(bytes, bytes + sizeof(T));
    }
    out.append(bytes, sizeof(T));
}

/// A unit square as a quad and a triangle above it, with normals, uvs as s and t, a colour
/// the loader skips, a property after the face list and an element it does not know.
const std::string ply_header_rest = R"(comment a square and a tent
element vertex 5
property float x
property float y
property float z
property float nx
property float ny
property float nz
property uchar red
property float s
property float t
element face 2
property list uchar int vertex_indices
property int flags
element edge 1
property int vertex1
property int vertex2
end_header
)";
constexpr float ply_vertices[5][8] = {{0, 0, 0, 0, 0, 1, 0, 0},
                                      {1, 0, 0, 0, 0, 1, 1, 0},
                                      {1, 1, 0, 0, 0, 1, 1, 1},
                                      {0, 1, 0, 0, 0, 1, 0, 1},
                                      {0.5f, 0.5f, 1, 0, 0, 1, 0.5f, 0.5f}};

std::string ply_file(const std::string& format) {
    std::string text = "ply\nformat " + format + " 1.0\n" + ply_header_rest;
    const bool big = format == "binary_big_endian";
    if (format == "ascii") {
        std::ostringstream body;
        for (const auto& v : ply_vertices) {
            body << v[0] << " " << v[1] << " " << v[2] << " " << v[3] << " " << v[4] << " " << v[5]
                 << " 255 " << v[6] << " " << v[7] << "\n";
        }
        body << "4 0 1 2 3 7\n3 0 1 4 7\n0 1\n";
        return text + body.str();
    }
    for (const auto& v : ply_vertices) {
        for (int k = 0; k < 6; ++k) {
            put(text, v[k], big);
        }
        put(text, std::uint8_t(255), big);
        put(text, v[6], big);
        put(text, v[7], big);
    }
    for (const std::vector<std::int32_t>& face :
         {std::vector<std::int32_t>{0, 1, 2, 3}, {0, 1, 4}}) {
        put(text, std::uint8_t(face.size()), big);
        for (const std::int32_t i : face) {
            put(text, i, big);
        }
        put(text, std::int32_t(7), big);
    }
    put(text, std::int32_t(0), big);
    put(text, std::int32_t(1), big);
    return text;
}

/// A serialized file's part for one mesh: its header, then `payload` compressed.
std::string serialized_part(std::uint16_t version, const std::string& payload) {
    std::vector<unsigned char> compressed(compressBound(uLong(payload.size())));
    uLongf size = uLongf(compressed.size());
    REQUIRE(compress2(compressed.data(), &size,
                      reinterpret_cast<const unsigned char*>(payload.data()), uLong(payload.size()),
                      9) == Z_OK);
    std::string out;
    put(out, std::uint16_t(0x041C));
    put(out, version);
    out.append(reinterpret_cast<const char*>(compressed.data()), size);
    return out;
}

/// One mesh's part of a serialized file.
std::string serialized_mesh(std::uint16_t version, std::uint32_t flags,
                            const std::vector<double>& positions,
                            const std::vector<double>& extra, // normals, uvs, colours in order
                            const std::vector<std::uint32_t>& indices) {
    std::string payload;
    put(payload, flags);
    if (version == 4) {
        payload += std::string("a mesh") + '\0';
    }
    put(payload, std::uint64_t(positions.size() / 3));
    put(payload, std::uint64_t(indices.size() / 3));
    for (const std::vector<double>* list : {&positions, &extra}) {
        for (const double v : *list) {
            if (flags & 0x2000u) {
                put(payload, v);
            } else {
                put(payload, float(v));
            }
        }
    }
    for (const std::uint32_t i : indices) {
        put(payload, i);
    }
    return serialized_part(version, payload);
}
} // namespace

TEST_CASE("PLY meshes: ASCII and binary of either byte order read alike", "[pathtracer][scenes]") {
    const pt::Mesh ascii = pt::read_ply(binary_file("ascii.ply", ply_file("ascii")));
    REQUIRE(ascii.positions.size() == 5);
    CHECK(ascii.positions[4] == glm::vec3(0.5f, 0.5f, 1.0f));
    REQUIRE(ascii.normals.size() == 5);
    CHECK(ascii.normals[2] == glm::vec3(0, 0, 1));
    REQUIRE(ascii.uvs.size() == 5);
    CHECK(ascii.uvs[1] == glm::vec2(1, 0));
    // The quad fanned from its first corner, then the triangle.
    REQUIRE(ascii.faces.size() == 3);
    CHECK(ascii.faces[0] == std::array<std::uint32_t, 3>{0, 1, 2});
    CHECK(ascii.faces[1] == std::array<std::uint32_t, 3>{0, 2, 3});
    CHECK(ascii.faces[2] == std::array<std::uint32_t, 3>{0, 1, 4});
    for (const std::string format : {"binary_little_endian", "binary_big_endian"}) {
        INFO(format);
        const pt::Mesh binary = pt::read_ply(binary_file(format + ".ply", ply_file(format)));
        CHECK(binary.positions == ascii.positions);
        CHECK(binary.normals == ascii.normals);
        CHECK(binary.uvs == ascii.uvs);
        CHECK(binary.faces == ascii.faces);
    }

    const auto refused = [](const std::string& name, const std::string& text) {
        return pt::read_ply(binary_file(name + ".ply", text));
    };
    const std::string ascii_text = ply_file("ascii");
    CHECK_THROWS_WITH(refused("short", ascii_text.substr(0, ascii_text.size() - 12)),
                      rlpg_test::contains("ends before its elements do"));
    const std::string binary_text = ply_file("binary_little_endian");
    CHECK_THROWS_WITH(refused("short-binary", binary_text.substr(0, binary_text.size() - 3)),
                      rlpg_test::contains("ends before its elements do"));
    std::string far = ascii_text;
    far.replace(far.find("3 0 1 4"), 7, "3 0 1 9");
    CHECK_THROWS_WITH(refused("far", far), rlpg_test::contains("face 1 refers to vertex 9 of 5"));
    std::string flat = ascii_text;
    flat.replace(flat.find("property float z"), 16, "property float w");
    CHECK_THROWS_WITH(refused("flat", flat), rlpg_test::contains("needs properties x, y and z"));
    CHECK_THROWS_WITH(refused("not-ply", "plx\n" + ascii_text.substr(4)),
                      rlpg_test::contains("not a PLY file"));
    // A header claiming more vertices than a mesh may have is refused before any is read.
    std::string huge = ascii_text;
    huge.replace(huge.find("element vertex 5"), 16, "element vertex 200000000");
    CHECK_THROWS_WITH(refused("huge", huge),
                      rlpg_test::contains("200000000 vertex records: more than the 134217728"));
    std::string float_list = ascii_text;
    float_list.replace(float_list.find("list uchar"), 10, "list float");
    CHECK_THROWS_WITH(refused("float-list", float_list),
                      rlpg_test::contains("a list's length must be an integer type"));
    CHECK_THROWS_WITH(refused("no-end", "ply\nformat ascii 1.0\nelement vertex 0\n"),
                      rlpg_test::contains("no end_header"));
    CHECK_THROWS_WITH(pt::read_ply("/no/such/mesh.ply"), rlpg_test::contains("cannot open it"));
}

TEST_CASE("Mitsuba serialized meshes: versions 3 and 4, either precision, any shape_index",
          "[pathtracer][scenes]") {
    const std::vector<double> square{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const std::vector<double> normals_and_uvs{0, 0, 1, 0, 0, 1, 0, 0, 1, 0,
                                              0, 1, 0, 0, 1, 0, 1, 1, 0, 1};
    const std::vector<std::uint32_t> two{0, 1, 2, 0, 2, 3};
    // Mesh 0: single precision with normals and uvs. Mesh 1: double precision, normals that
    // the face-normals flag discards, and colours, which are skipped.
    const std::string first = serialized_mesh(4, 0x1000 | 0x1 | 0x2, square, normals_and_uvs, two);
    std::vector<double> extra(9, 0.0);
    extra.insert(extra.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1}); // colours
    const std::string second = serialized_mesh(4, 0x2000 | 0x1 | 0x8 | 0x10,
                                               {0, 0, 0, 2, 0, 0, 0, 2, 0.5}, extra, {0, 1, 2});
    std::string file = first + second;
    put(file, std::uint64_t(0));
    put(file, std::uint64_t(first.size()));
    put(file, std::uint32_t(2));
    const std::string path = binary_file("two.serialized", file);

    const pt::Mesh m0 = pt::read_serialized(path, 0);
    REQUIRE(m0.positions.size() == 4);
    CHECK(m0.positions[2] == glm::vec3(1, 1, 0));
    REQUIRE(m0.normals.size() == 4);
    CHECK(m0.normals[3] == glm::vec3(0, 0, 1));
    REQUIRE(m0.uvs.size() == 4);
    CHECK(m0.uvs[1] == glm::vec2(1, 0));
    CHECK(m0.faces == std::vector<std::array<std::uint32_t, 3>>{{0, 1, 2}, {0, 2, 3}});
    const pt::Mesh m1 = pt::read_serialized(path, 1);
    REQUIRE(m1.positions.size() == 3);
    CHECK(m1.positions[2] == glm::vec3(0, 2, 0.5f));
    CHECK(m1.normals.empty());
    CHECK(m1.uvs.empty());
    CHECK(m1.faces.size() == 1);

    // Version 3: no name, 32-bit offsets.
    std::string old = serialized_mesh(3, 0x1000, square, {}, two);
    put(old, std::uint32_t(0));
    put(old, std::uint32_t(1));
    const std::string old_path = binary_file("v3.serialized", old);
    CHECK(pt::read_serialized(old_path, 0).faces.size() == 2);
    CHECK_THROWS_WITH(pt::read_serialized(old_path, 1),
                      rlpg_test::contains("shape_index 1 but the file holds 1 meshes"));

    const auto refused = [](const std::string& name, const std::string& bytes) {
        return pt::read_serialized(binary_file(name + ".serialized", bytes), 0);
    };
    CHECK_THROWS_WITH(refused("cut", first.substr(0, first.size() / 2)),
                      rlpg_test::contains("truncated or corrupt"));
    std::string magic = first;
    magic[0] = 'x';
    CHECK_THROWS_WITH(refused("magic", magic), rlpg_test::contains("format id 0x041C"));
    std::string later = first;
    later[2] = 5;
    CHECK_THROWS_WITH(refused("later", later), rlpg_test::contains("serialized version 5"));
    CHECK_THROWS_WITH(refused("far", serialized_mesh(4, 0x1000, square, {}, {0, 1, 7})),
                      rlpg_test::contains("face 0 refers to vertex 7 of 4"));
    // Large finite coordinates are finite, though their float sum is not.
    CHECK(refused("large",
                  serialized_mesh(4, 0x1000, {3e38, 3e38, 0, 0, 0, 0, 1, 0, 0}, {}, {0, 1, 2}))
              .positions[0]
              .x == 3e38f);
    // A header claiming far more data than its stream can hold.
    std::string huge;
    put(huge, std::uint32_t(0x1000));
    huge += '\0';
    put(huge, std::uint64_t(1) << 31);
    put(huge, std::uint64_t(1));
    const std::string claim = serialized_part(4, huge);
    CHECK_THROWS_WITH(refused("claim", claim), rlpg_test::contains("cannot be in this file"));
    // A claim the stream could hold (incompressible bytes behind it), past the mesh limit.
    std::string big;
    put(big, std::uint32_t(0x1000));
    big += '\0';
    put(big, pt::max_mesh_size + 1);
    put(big, std::uint64_t(1));
    pt::Rng noise(7);
    while (big.size() < 12 * (pt::max_mesh_size + 1) / 1000) {
        put(big, noise.next());
    }
    CHECK_THROWS_WITH(refused("past-limit", serialized_part(4, big)),
                      rlpg_test::contains("more than the 134217728 of each a mesh may have here"));

    // A flipped bit in the stream's checksum, or data after the faces, is refused: before,
    // the mesh loaded as if whole.
    for (int bit = 0; bit < 32; ++bit) {
        std::string flipped = first;
        flipped[flipped.size() - 1 - std::size_t(bit / 8)] ^= char(1 << (bit % 8));
        INFO("bit " << bit);
        CHECK_THROWS_WITH(refused("flipped", flipped), rlpg_test::contains("fails its checksum"));
    }
    std::string longer;
    put(longer, std::uint32_t(0x1000));
    longer += '\0';
    put(longer, std::uint64_t(3));
    put(longer, std::uint64_t(1));
    for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) {
        put(longer, v);
    }
    for (const std::uint32_t i : {0u, 1u, 2u, 7u}) { // one index too many
        put(longer, i);
    }
    CHECK_THROWS_WITH(refused("longer", serialized_part(4, longer)),
                      rlpg_test::contains("holds more than its header says"));
    // The dictionary of a cut file, read for shape_index 1.
    std::string cut = first + second;
    put(cut, std::uint32_t(0xDB76A4BC)); // what a cut file's last bytes may read as
    CHECK_THROWS_WITH(pt::read_serialized(binary_file("cut-dictionary.serialized", cut), 1),
                      rlpg_test::contains("dictionary of meshes at the end is corrupt or cut off "
                                          "(it claims 3681985724 meshes in"));
}

TEST_CASE("ply, serialized and disk shapes load from a scene file and render lit",
          "[pathtracer][scenes]") {
    // The PLY without its normals and uvs: smooth normals are made, as Mitsuba makes them.
    std::string bare = ply_file("ascii");
    for (const char* line : {"property float nx\n", "property float ny\n", "property float nz\n",
                             "property uchar red\n", "property float s\n", "property float t\n"}) {
        bare.erase(bare.find(line), std::strlen(line));
    }
    std::ostringstream body;
    for (const auto& v : ply_vertices) {
        body << v[0] << " " << v[1] << " " << v[2] << "\n";
    }
    bare = bare.substr(0, bare.find("end_header\n") + 11) + body.str() +
           "4 0 1 2 3 7\n3 0 1 4 7\n0 1\n";
    const std::string ply = binary_file("bare.ply", bare);
    std::string file = serialized_mesh(4, 0x1000, {0, 0, 0, 1, 0, 0, 0, 1, 0}, {}, {0, 1, 2});
    const std::size_t second = file.size();
    file +=
        serialized_mesh(4, 0x1000, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}, {}, {0, 1, 2, 0, 2, 3});
    put(file, std::uint64_t(0));
    put(file, std::uint64_t(second));
    put(file, std::uint32_t(2));
    const std::string serialized = binary_file("scene.serialized", file);
    const pt::Scene scene = pt::load_mitsuba(scene_file("meshes", R"(<scene>
        <sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><lookat origin="0.5, -2.5, 3" target="0.5, 0.5, 0"
                up="0, 0, 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="16"/>
                <integer name="height" value="16"/></film></sensor>
        <shape type="ply"><string name="filename" value=")" + ply + R"("/></shape>
        <shape type="serialized"><string name="filename" value=")" + serialized +
                                                                      R"("/>
            <integer name="shape_index" value="1"/>
            <transform name="to_world"><translate z="-0.5"/></transform></shape>
        <shape type="disk"><emitter type="area"><rgb name="radiance" value="2"/></emitter>
            <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="180"/>
                <translate x="0.5" y="0.5" z="3"/></transform></shape>
        </scene>)"));
    REQUIRE(scene.triangle_count() == 3 + 2 + 64);
    CHECK(scene.warnings.empty());
    // A corner of the square under the tent: the sum of its faces' normals, each weighted
    // by the face's angle there (a right angle of the square's, 65.9 degrees of the tent's).
    REQUIRE(scene.normals.size() == scene.vertices.size());
    const glm::vec3 smooth =
        glm::normalize(1.5707963f * glm::vec3(0, 0, 1) +
                       std::acos(0.5f / std::sqrt(1.5f)) * glm::normalize(glm::vec3(0, -1, 0.5f)));
    CHECK(glm::length(scene.normals[0] - smooth) < 1e-5f);
    // The disk's fan has the area of its circle, and faces down, towards the meshes.
    double area = 0.0;
    for (std::size_t t = 5; t < scene.triangle_count(); ++t) {
        const glm::vec3 n = glm::cross(scene.vertex(t, 1) - scene.vertex(t, 0),
                                       scene.vertex(t, 2) - scene.vertex(t, 0));
        area += 0.5 * glm::length(n);
        CHECK(n.z < 0.0f);
    }
    CHECK(area == Approx(3.14159265358979 * 0.25).epsilon(1e-5));
    check_renders(scene, 16, 16);

    CHECK_THROWS_WITH(scene_of("ply-nameless", R"(<shape type="ply"/>)"),
                      rlpg_test::contains("a ply shape needs <string name=\"filename\">"));
    CHECK_THROWS_WITH(scene_of("ply-missing", R"(<shape type="ply">
        <string name="filename" value="no-such.ply"/></shape>)"),
                      rlpg_test::contains("no-such.ply: cannot open it"));
    CHECK_THROWS_WITH(scene_of("serialized-index", R"(<shape type="serialized">
        <string name="filename" value=")" + serialized +
                                                       R"("/>
        <integer name="shape_index" value="-1"/></shape>)"),
                      rlpg_test::contains("shape_index must not be negative"));
}

TEST_CASE("conductors by name, rough and thin dielectrics, named indices of refraction",
          "[pathtracer][scenes]") {
    // Seven squares side by side, each of its own material, the last a light; the camera
    // looks at them from +z.
    std::string squares;
    int place = -3;
    for (const std::string id : {"gold", "aluminium", "mirror", "frosted", "pane", "bk7", ""}) {
        squares += "<shape type=\"rectangle\"><transform name=\"to_world\"><scale value=\"0.4\"/>"
                   "<translate x=\"" +
                   std::to_string(0.9 * place++) + "\"/></transform>" +
                   (id.empty() ? "<emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/>"
                                 "</emitter>"
                               : "<ref id=\"" + id + "\"/>") +
                   "</shape>";
    }
    const pt::Scene scene = pt::load_mitsuba(scene_file("materials", R"(<scene>
        <sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
            </transform>
            <film type="hdrfilm"><integer name="width" value="8"/>
                <integer name="height" value="8"/></film></sensor>
        <bsdf type="conductor" id="gold"><string name="material" value="Au"/></bsdf>
        <bsdf type="roughconductor" id="aluminium"><string name="material" value="Al"/>
            <float name="alpha" value="0.4"/><string name="distribution" value="ggx"/></bsdf>
        <bsdf type="conductor" id="mirror"/>
        <bsdf type="roughdielectric" id="frosted"><float name="alpha" value="0.2"/>
            <string name="int_ior" value="acrylic glass"/><string name="ext_ior" value="water"/>
        </bsdf>
        <bsdf type="thindielectric" id="pane"><float name="int_ior" value="1.6"/></bsdf>
        <bsdf type="dielectric" id="bk7"><string name="int_ior" value="bk7"/></bsdf>)" +
                                                                         squares + "</scene>"));
    REQUIRE(scene.materials.size() == 7);
    const auto& m = scene.materials;
    CHECK(m[0].kind == pt::BsdfKind::smooth_conductor);
    CHECK(m[0].eta == pt::named_conductor("Au")->eta);
    CHECK(m[0].k == pt::named_conductor("Au")->k);
    CHECK(m[1].kind == pt::BsdfKind::conductor);
    CHECK(m[1].eta == pt::named_conductor("Al")->eta);
    CHECK(m[1].alpha == 0.4f);
    CHECK(m[2].eta == pt::Colour(0.0f)); // Mitsuba's default, "none": a perfect mirror
    CHECK(m[2].k == pt::Colour(1.0f));
    CHECK(m[3].kind == pt::BsdfKind::rough_dielectric);
    CHECK(m[3].alpha == 0.2f);
    CHECK(m[3].distribution == pt::Microfacet::beckmann); // Mitsuba's default
    CHECK(m[3].ior == Approx(1.49 / 1.3330));
    CHECK(m[4].kind == pt::BsdfKind::thin_dielectric);
    CHECK(m[4].ior == Approx(1.6 / 1.000277));
    CHECK(m[5].ior == Approx(1.5046 / 1.000277));
    CHECK(scene.warnings.empty());

    const auto refused = [](const std::string& name, const std::string& bsdf) {
        return scene_of(name, "<shape type=\"rectangle\">" + bsdf + "</shape>");
    };
    CHECK_THROWS_WITH(refused("both", R"(<bsdf type="conductor">
        <string name="material" value="Cu"/><rgb name="eta" value="1"/></bsdf>)"),
                      rlpg_test::contains("its material or its eta and k, not both"));
    CHECK_THROWS_WITH(
        refused("unknown-metal", R"(<bsdf type="conductor">
        <string name="material" value="Unobtainium"/></bsdf>)"),
        rlpg_test::contains("unknown conductor material 'Unobtainium' (Mitsuba's: Ag, Al"));
    CHECK_THROWS_WITH(refused("unknown-ior", R"(<bsdf type="roughdielectric">
        <string name="int_ior" value="glass"/></bsdf>)"),
                      rlpg_test::contains("unknown index of refraction 'glass'"));
    CHECK_THROWS_WITH(refused("two-sided-glass", R"(<bsdf type="twosided">
        <bsdf type="thindielectric"/></bsdf>)"),
                      rlpg_test::contains("a dielectric is two-sided already"));
    CHECK_THROWS_WITH(refused("smooth-alpha", R"(<bsdf type="conductor">
        <float name="alpha" value="0.2"/></bsdf>)"),
                      rlpg_test::contains("unsupported conductor property <float name=\"alpha\">"));
    CHECK_THROWS_WITH(
        refused("anisotropic", R"(<bsdf type="roughdielectric">
        <float name="alpha_u" value="0.2"/></bsdf>)"),
        rlpg_test::contains("unsupported roughdielectric property <float name=\"alpha_u\">"));
    // Mitsuba 3's eta, the relative index, in place of int_ior and ext_ior; sample_visible on
    // any rough BSDF (how it is sampled, not what it looks like).
    const auto material = [](const std::string& name, const std::string& bsdf) {
        const pt::Scene one = scene_of(name, "<shape type=\"rectangle\">" + bsdf + "</shape>");
        return one.materials[one.material_of[0]];
    };
    CHECK(
        material("eta", R"(<bsdf type="dielectric"><float name="eta" value="1.33"/></bsdf>)").ior ==
        1.33f);
    CHECK(material("visible", R"(<bsdf type="roughconductor">
        <boolean name="sample_visible" value="false"/></bsdf>)")
              .kind == pt::BsdfKind::conductor);
    check_renders(scene, 8, 8);
}

TEST_CASE("plastic and roughplastic: Mitsuba's defaults, a coat table, nonlinear",
          "[pathtracer][scenes]") {
    const pt::Scene scene = scene_of("plastics", R"(
        <shape type="rectangle"><bsdf type="plastic"/></shape>
        <shape type="rectangle"><bsdf type="roughplastic">
            <rgb name="diffuse_reflectance" value="0.2 0.4 0.6"/>
            <rgb name="specular_reflectance" value="0.9"/>
            <float name="alpha" value="0.3"/><string name="distribution" value="ggx"/>
            <string name="int_ior" value="bk7"/><boolean name="nonlinear" value="true"/>
            <boolean name="sample_visible" value="false"/></bsdf></shape>)");
    REQUIRE(scene.materials.size() == 2);
    const pt::Material& smooth = scene.materials[0];
    CHECK(smooth.kind == pt::BsdfKind::plastic);
    CHECK(smooth.albedo == pt::Colour(0.5f));
    CHECK(smooth.ior == Approx(1.49 / 1.000277)); // polypropylene in air
    CHECK_FALSE(smooth.nonlinear);
    REQUIRE(smooth.coat);
    // A smooth coat lets 1 - F through: 4% of normal light is reflected at 1.49.
    CHECK(smooth.coat->transmittance_at(1.0f) == Approx(1.0 - 0.0387).epsilon(1e-3));
    const pt::Material& rough = scene.materials[1];
    CHECK(rough.kind == pt::BsdfKind::rough_plastic);
    CHECK(rough.albedo == pt::Colour(0.2f, 0.4f, 0.6f));
    CHECK(rough.specular == pt::Colour(0.9f));
    CHECK(rough.alpha == 0.3f);
    CHECK(rough.distribution == pt::Microfacet::ggx);
    CHECK(rough.nonlinear);
    REQUIRE(rough.coat);
    // From inside, a smooth coat reflects 1 - (1 - r) / eta^2 of diffuse light, r what it
    // reflects of diffuse light from outside (integrated here on its own, finely); most of it
    // by total internal reflection. A rough coat reflects less: its model loses some.
    const float eta = 1.5046f / 1.000277f;
    double outside = 0.0;
    constexpr int n = 20000;
    for (int i = 0; i < n; ++i) {
        const double mu = (i + 0.5) / n;
        float cos_t = 0.0f;
        outside += 2.0 * double(pt::fresnel_dielectric(float(mu), eta, cos_t)) * mu / n;
    }
    const pt::CoatTable bk7 = pt::CoatTable::make(eta, {}, true);
    CHECK(bk7.internal_reflectance ==
          Approx(1.0 - (1.0 - outside) / (double(eta) * eta)).epsilon(2e-3));
    CHECK(rough.coat->internal_reflectance < bk7.internal_reflectance);
    CHECK(rough.coat->internal_reflectance > 0.3f);
    CHECK_THROWS_WITH(scene_of("plastic-k", R"(<shape type="rectangle"><bsdf type="plastic">
        <rgb name="k" value="1"/></bsdf></shape>)"),
                      rlpg_test::contains("unsupported plastic property <rgb name=\"k\">"));
    CHECK_THROWS_WITH(scene_of("plastic-negative", R"(<shape type="rectangle">
        <bsdf type="roughplastic"><rgb name="specular_reflectance" value="-0.5"/></bsdf>
        </shape>)"),
                      rlpg_test::contains("specular_reflectance must not be negative"));
}
