#pragma once
// A minimal recursive path tracer, guided by rlpg: spheres, diffuse and glass, one small
// spherical light in a closed room. It shows what the library needs from a renderer and
// nothing else: no light sampling, no textures, one thread. The rlpg-specific lines are the
// ones that mention rlpg.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <rlpg/rlpg.hpp>

namespace minimal {

using Vec = glm::vec3;
constexpr float pi = 3.14159265358979f;

struct Ray {
    Vec origin;
    Vec direction; // unit length
};

enum class Surface { diffuse, glass };

struct Material {
    Surface surface;
    Vec albedo;   // diffuse reflectance, or glass tint
    Vec emission; // radiance sent out from the front (a quad's normal side, a sphere's outside)
};

struct Sphere {
    Vec centre;
    float radius;
    Material material;
};

/// The parallelogram corner + a u + b v, a and b in [0, 1]; its front faces cross(u, v).
struct Quad {
    Vec corner, u, v;
    Material material;
};

struct Scene {
    std::vector<Sphere> spheres;
    std::vector<Quad> quads;
    Vec eye;
    Vec look_at;
    float fov_degrees;
};

/// A closed box with a red and a green wall, a diffuse and a glass ball, and a small light
/// under the ceiling: most of what the light gives arrives after a few bounces.
inline Scene room() {
    const Material grey{Surface::diffuse, Vec(0.7f), Vec(0)};
    const Material red{Surface::diffuse, {0.7f, 0.2f, 0.2f}, Vec(0)};
    const Material green{Surface::diffuse, {0.2f, 0.7f, 0.2f}, Vec(0)};
    Scene s;
    s.quads = {
        {{-1, -1, -1}, {0, 0, 4}, {2, 0, 0}, grey}, // floor
        {{-1, 1, -1}, {2, 0, 0}, {0, 0, 4}, grey},  // ceiling
        {{-1, -1, -1}, {2, 0, 0}, {0, 2, 0}, grey}, // back
        {{-1, -1, 3}, {0, 2, 0}, {2, 0, 0}, grey},  // behind the eye
        {{-1, -1, -1}, {0, 2, 0}, {0, 0, 4}, red},  // left
        {{1, -1, -1}, {0, 0, 4}, {0, 2, 0}, green}, // right
        {{-0.15f, 0.98f, -0.15f},
         {0.3f, 0, 0},
         {0, 0, 0.3f},
         {Surface::diffuse, Vec(0), Vec(40.0f)}}, // the light, facing down
    };
    s.spheres = {{{-0.45f, -0.6f, -0.3f}, 0.4f, grey},
                 {{0.45f, -0.6f, 0.2f}, 0.4f, {Surface::glass, Vec(1), Vec(0)}}};
    s.eye = {0, 0, 2.8f};
    s.look_at = {0, 0, 0};
    s.fov_degrees = 45;
    return s;
}

/// The box around the scene's quads and spheres.
inline std::pair<Vec, Vec> bounds(const Scene& scene) {
    Vec lo(std::numeric_limits<float>::max());
    Vec hi(std::numeric_limits<float>::lowest());
    for (const Quad& q : scene.quads) {
        for (const Vec& corner : {q.corner, q.corner + q.u, q.corner + q.v, q.corner + q.u + q.v}) {
            lo = glm::min(lo, corner);
            hi = glm::max(hi, corner);
        }
    }
    for (const Sphere& sphere : scene.spheres) {
        lo = glm::min(lo, sphere.centre - sphere.radius);
        hi = glm::max(hi, sphere.centre + sphere.radius);
    }
    return {lo, hi};
}

struct Hit {
    float t = 1e30f;
    Vec normal; // unit, not yet facing the ray
    const Material* material = nullptr;
};

inline bool intersect(const Scene& scene, const Ray& ray, Hit& hit) {
    const float eps = 1e-4f;
    for (const Sphere& s : scene.spheres) {
        const Vec oc = ray.origin - s.centre;
        const float b = glm::dot(oc, ray.direction);
        const float disc = b * b - glm::dot(oc, oc) + s.radius * s.radius;
        if (disc < 0) {
            continue;
        }
        const float root = std::sqrt(disc);
        const float t = -b - root > eps ? -b - root : -b + root;
        if (t > eps && t < hit.t) {
            hit = {t, (oc + t * ray.direction) / s.radius, &s.material};
        }
    }
    for (const Quad& q : scene.quads) {
        const Vec n = glm::cross(q.u, q.v);
        const float denom = glm::dot(n, ray.direction);
        if (denom == 0) {
            continue;
        }
        const float t = glm::dot(q.corner - ray.origin, n) / denom;
        const Vec d = ray.origin + t * ray.direction - q.corner;
        const float a = glm::dot(d, q.u) / glm::dot(q.u, q.u); // u and v are orthogonal here
        const float b = glm::dot(d, q.v) / glm::dot(q.v, q.v);
        if (t > eps && t < hit.t && a >= 0 && a <= 1 && b >= 0 && b <= 1) {
            hit = {t, glm::normalize(n), &q.material};
        }
    }
    return hit.material != nullptr;
}

class Random {
  public:
    explicit Random(std::uint64_t seed) : engine_(seed) {}
    float uniform() { return std::generate_canonical<float, 24>(engine_) * 0.99999994f; }
    glm::vec2 uniform2() {
        const float u = uniform();
        return {u, uniform()};
    }

  private:
    std::mt19937_64 engine_;
};

/// Cosine-weighted direction about n.
inline rlpg::BsdfDirection cosine_sample(const Vec& n, Random& random) {
    const glm::vec2 u = random.uniform2();
    const float r = std::sqrt(u.x);
    const Vec local(r * std::cos(2 * pi * u.y), r * std::sin(2 * pi * u.y), std::sqrt(1 - u.x));
    return {rlpg::Frame<float>::from_normal(n).to_world(local), local.z / pi};
}

/// Fresnel reflectance of a dielectric, exact for unpolarised light.
inline float fresnel(float cos_i, float eta) {
    const float sin2_t = (1 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1) {
        return 1;
    }
    const float cos_t = std::sqrt(1 - sin2_t);
    const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

using Learner = rlpg::PathLearner<rlpg::Guide<>>;

struct Tracer {
    const Scene& scene;
    rlpg::Guide<>* guide; // null: plain cosine sampling
    int max_depth = 64;

    /// Radiance arriving along the ray; `learner` carries what the path teaches the guide.
    Vec radiance(const Ray& ray, int depth, Learner& learner, Random& random) const {
        Hit hit;
        if (!intersect(scene, ray, hit)) {
            learner.escape(0.0f); // a closed room: only if a ray slips through an edge
            return Vec(0);
        }
        const Material& m = *hit.material;
        const Vec p = ray.origin + hit.t * ray.direction;
        const bool front = glm::dot(hit.normal, ray.direction) < 0;
        const Vec n = front ? hit.normal : -hit.normal; // faces the ray
        const Vec emitted = front ? m.emission : Vec(0);

        if (m.surface == Surface::glass) {
            if (depth + 1 >= max_depth) {
                return emitted; // what the learner holds is dropped with it: a truncated path
            }
            const float eta = front ? 1.5f : 1 / 1.5f;
            const float reflect = fresnel(-glm::dot(n, ray.direction), eta);
            const bool reflected = random.uniform() < reflect;
            const Vec d = reflected ? glm::reflect(ray.direction, n)
                                    : glm::refract(ray.direction, n, 1 / eta);
            // Either way the probability equals the Fresnel weight: only the tint remains.
            learner.pass_through(emitted, m.albedo);
            const Ray next{p + 1e-4f * (reflected ? n : -n), glm::normalize(d)};
            return emitted + m.albedo * radiance(next, depth + 1, learner, random);
        }

        // Without a guide an empty vertex: the BSDF's sampling alone, nothing learned.
        const rlpg::Guide<>::Vertex v = guide ? guide->vertex(p, n) : rlpg::Guide<>::Vertex();
        learner.arrive(emitted, v.reflected(m.albedo)); // the previous vertex learns
        // Russian roulette on the albedo beyond a few bounces, and a hard depth limit.
        const float survive =
            depth < 3 ? 1.0f : std::max(m.albedo.r, std::max(m.albedo.g, m.albedo.b));
        if (depth + 1 >= max_depth || random.uniform() >= survive) {
            return emitted; // nothing pending: the learner made its update above
        }
        // One-sample MIS of the guide, at the state's learned share, and cosine sampling.
        const auto cosine_pdf = [&](const Vec& w) { return std::max(0.0f, glm::dot(w, n)) / pi; };
        const rlpg::MixtureSample next = v.sample_mixture(
            v.share(), random.uniform(), random.uniform2(),
            [&] { return cosine_sample(n, random); }, cosine_pdf);
        const float cos_theta = glm::dot(next.direction, n);
        if (!(next.pdf > 0) || cos_theta <= 0) {
            return emitted;
        }
        const Vec sampled = m.albedo / pi * cos_theta / next.pdf; // f cos / pdf
        learner.scatter(v, next, sampled); // where the path arrives, x learns Q and its share
        const Vec weight = sampled / survive;
        const Ray bounce{p + 1e-4f * n, next.direction};
        return emitted + weight * radiance(bounce, depth + 1, learner, random);
    }
};

/// Pinhole camera: the ray through pixel (x, y) + jitter.
inline Ray camera_ray(const Scene& scene, int width, int height, float x, float y) {
    const Vec forward = glm::normalize(scene.look_at - scene.eye);
    const Vec right = glm::normalize(glm::cross(forward, Vec(0, 1, 0)));
    const Vec up = glm::cross(right, forward);
    const float tan_half = std::tan(scene.fov_degrees * pi / 360);
    const float w = float(width);
    const float h = float(height);
    const float sx = (2 * x / w - 1) * tan_half * w / h;
    const float sy = (1 - 2 * y / h) * tan_half;
    return {scene.eye, glm::normalize(forward + sx * right + sy * up)};
}

/// A guide that knows only the scene's bounds: rlpg puts its states where the paths arrive,
/// as render() refines it, within 4 MiB.
inline rlpg::Guide<> make_guide(const Scene& scene) {
    rlpg::GuideSettings settings;
    settings.refinement.memory_budget = std::size_t(4) << 20;
    const auto [lo, hi] = bounds(scene);
    return rlpg::Guide<>(lo, hi, 64, settings);
}

struct Image {
    int width;
    int height;
    std::vector<Vec> pixels;
    int spp = 0; // passes rendered
};

/// Passes of one sample per pixel: `spp` of them, or, for seconds > 0, as many as start within
/// that time. A guided render learns throughout and ends each pass with the guide's end_pass().
inline Image render(const Scene& scene, int width, int height, int spp, rlpg::Guide<>* guide,
                    std::uint64_t seed = 1, double seconds = 0) {
    Image image{width, height, std::vector<Vec>(std::size_t(width) * std::size_t(height), Vec(0))};
    const Tracer tracer{scene, guide};
    Random random(seed);
    const auto start = std::chrono::steady_clock::now();
    const auto elapsed = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    for (; seconds > 0 ? elapsed() < seconds : image.spp < spp; ++image.spp) {
        for (int y = 0; y < height; ++y) {
            for (int x = 0; x < width; ++x) {
                const glm::vec2 jitter = random.uniform2();
                const Ray ray =
                    camera_ray(scene, width, height, float(x) + jitter.x, float(y) + jitter.y);
                Learner learner(guide); // without a guide, one that learns nothing
                image.pixels[std::size_t(y) * std::size_t(width) + std::size_t(x)] +=
                    tracer.radiance(ray, 0, learner, random);
            }
        }
        if (guide) {
            guide->end_pass(); // sampling takes in what the pass taught; states refined
        }
    }
    for (Vec& p : image.pixels) {
        p /= float(std::max(image.spp, 1));
    }
    return image;
}

} // namespace minimal
