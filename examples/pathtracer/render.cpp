#include "render.hpp"

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <tuple>
#include <type_traits>
#include <utility>

#include <time.h>
#include <unistd.h>

#include "bvh.hpp"
#include "film.hpp"
#include "lights.hpp"

namespace pt {

namespace {
// The guided strategies draw three directions in four from the guide, the rest from the BSDF,
// which bounds a sample's weight where Q missed light (docs/defaults.md); "-pure"
// samples the guide only.
const std::vector<Strategy> strategies{
    {"bsdf", false, 0.0f}, {"guided", false, 0.75f},    {"guided-pure", false, 1.0f},
    {"nee", true, 0.0f},   {"nee-guided", true, 0.75f}, {"nee-guided-pure", true, 1.0f}};
} // namespace

const std::vector<std::string>& strategy_names() {
    static const std::vector<std::string> names = [] {
        std::vector<std::string> n;
        for (const Strategy& s : strategies) {
            n.push_back(s.name);
        }
        return n;
    }();
    return names;
}

Strategy parse_strategy(const std::string& name) {
    for (const Strategy& s : strategies) {
        if (s.name == name) {
            return s;
        }
    }
    std::string known;
    for (const std::string& n : strategy_names()) {
        known += (known.empty() ? "" : ", ") + n;
    }
    throw std::invalid_argument("unknown strategy '" + name + "' (" + known + ")");
}

namespace {

using Clock = std::chrono::steady_clock;
using Frame = rlpg::Frame<float>;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// The calling thread's CPU time: what a render thread spent, without the time other jobs held
/// its core, which the wall clock would count.
double thread_cpu_seconds() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return double(now.tv_sec) + 1e-9 * double(now.tv_nsec);
}

/// The triangles the guide works on, as an index list.
std::vector<std::uint32_t> guided_triangles(const Scene& scene, const RenderSettings& settings) {
    std::vector<std::uint32_t> indices;
    for (std::size_t t = 0; t < scene.triangle_count(); ++t) {
        if (guidable(scene.materials[scene.material_of[t]], settings.guide_min_alpha)) {
            indices.insert(indices.end(), scene.indices.begin() + std::ptrdiff_t(3 * t),
                           scene.indices.begin() + std::ptrdiff_t(3 * t + 3));
        }
    }
    if (indices.empty()) {
        throw std::invalid_argument("the scene has no surface to guide on (diffuse or rough)");
    }
    return indices;
}

struct Lens {
    glm::vec3 position, forward, right, up;
    explicit Lens(const Scene& scene) : position(scene.camera.position) {
        const glm::vec2 tan_half = scene.camera.tan_half(scene.width, scene.height);
        forward = glm::normalize(scene.camera.target - position);
        right = glm::normalize(glm::cross(forward, scene.camera.up));
        up = glm::cross(right, forward) * tan_half.y;
        right *= tan_half.x;
    }
    [[nodiscard]] Ray ray(float x, float y, const Scene& scene) const {
        const float sx = 2.0f * x / float(scene.width) - 1.0f;
        const float sy = 1.0f - 2.0f * y / float(scene.height);
        return {position, glm::normalize(forward + sx * right + sy * up)};
    }
};

/// What one thread counts during a pass.
struct Tally {
    std::uint64_t rays = 0;
    std::uint64_t paths = 0;
    std::uint64_t vertices = 0;
    std::uint64_t dark_paths = 0;
    std::uint64_t branches = 0; ///< paths and the copies splitting made of them

    void add(const Tally& o) {
        rays += o.rays;
        paths += o.paths;
        branches += o.branches;
        vertices += o.vertices;
        dark_paths += o.dark_paths;
    }
};

/// A path on its way: where it goes next, what it carries, and what it will teach the guide.
template <class Guide>
struct Branch {
    Ray ray;
    Colour throughput;
    float last_pdf;  ///< solid-angle pdf of the direction that led here
    bool last_delta; ///< a delta lobe (or the camera) chose it: no MIS weight
    int depth;
    rlpg::PathLearner<Guide> learner;
    /// What the path is expected to bring (luminance), for the guided roulette: its throughput
    /// times Q of the direction its last guided vertex took; NaN before any. A vertex the
    /// guide does not handle keeps it, since the chain beyond passes on, in expectation, what
    /// Q said arrives; roulette weights scale it with the throughput.
    float expected;
};

/// The copies of a camera sample's path that wait to be traced: storage for max_branches_limit
/// of them that constructs none until pushed, so that a path that never splits costs nothing.
template <class Guide>
class BranchStack {
  public:
    void push(const Branch<Guide>& b) {
        new (storage_ + sizeof(Branch<Guide>) * size_++) Branch<Guide>(b);
    }
    [[nodiscard]] Branch<Guide> pop() {
        return *std::launder(
            reinterpret_cast<Branch<Guide>*>(storage_ + sizeof(Branch<Guide>) * --size_));
    }
    [[nodiscard]] bool empty() const { return size_ == 0; }

  private:
    static_assert(std::is_trivially_destructible_v<Branch<Guide>>, "branches are never destroyed");
    alignas(Branch<Guide>) unsigned char storage_[sizeof(Branch<Guide>) * max_branches_limit];
    std::size_t size_ = 0;
};

/// A guided conductor smoother than this has a lobe narrower than a few patches: the bounce
/// term takes it as a mirror.
constexpr float mirror_below_alpha = 0.3f;

/// Where state points go. Surfaces: low-discrepancy points on the guided triangles, with one
/// more on each face they leave without a state, on both sides (a state serves only points
/// whose normal faces its way). Box: Halton points in the scene's bounds without normals, as a
/// baseline. Hit points: where camera paths (cosine bounces) meet guided surfaces, facing the
/// rays, so the states follow what the camera sees.
std::vector<rlpg::StatePoint> state_points(const Scene& scene, const RenderSettings& settings,
                                           std::size_t count, const Bvh& bvh, const Lens& camera) {
    const std::vector<std::uint32_t> triangles = guided_triangles(scene, settings);
    if (settings.placement == StatePlacement::surfaces) {
        return rlpg::both_sides(
            rlpg::cover_triangles(rlpg::points_on_mesh(scene.vertices, triangles, (count + 1) / 2),
                                  scene.vertices, triangles));
    }
    Bounds bounds;
    for (const std::uint32_t i : triangles) {
        bounds.grow(scene.vertices[i]);
    }
    if (settings.placement == StatePlacement::box) {
        return rlpg::points_in_box(bounds.lo, bounds.hi, count);
    }
    Rng rng(mix(settings.seed ^ 0x5DEECE66Dull));
    const auto camera_path = [&](std::size_t, auto&& emit) {
        const glm::vec2 pixel = rng.uniform2() * glm::vec2(scene.width, scene.height);
        Ray ray = camera.ray(pixel.x, pixel.y, scene);
        for (int depth = 0; depth < 4; ++depth) { // four cosine bounces
            Hit hit;
            if (!bvh.intersect(ray, std::numeric_limits<float>::infinity(), hit)) {
                return;
            }
            const glm::vec3 a = scene.vertex(hit.triangle, 0);
            glm::vec3 n = glm::normalize(
                glm::cross(scene.vertex(hit.triangle, 1) - a, scene.vertex(hit.triangle, 2) - a));
            n = glm::dot(n, ray.direction) < 0.0f ? n : -n;
            const glm::vec3 p = ray.origin + hit.t * ray.direction;
            if (guidable(scene.materials[scene.material_of[hit.triangle]],
                         settings.guide_min_alpha) &&
                !emit(rlpg::StatePoint{p, n})) {
                return;
            }
            const float lift = 1e-4f * bounds.diagonal();
            ray = {p + lift * n, Frame::from_normal(n).to_world(cosine_hemisphere(rng.uniform2()))};
        }
    };
    const std::vector<rlpg::StatePoint> points =
        rlpg::points_from_paths(count, 64 * count, camera_path);
    if (points.empty()) {
        throw std::invalid_argument("no camera path met a guided surface: no hit-point states");
    }
    return points;
}

template <class Guide>
class Tracer {
    using Vertex = typename Guide::Vertex;
    using Learner = rlpg::PathLearner<Guide>;

  public:
    Tracer(const Scene& scene, const RenderSettings& settings, const Bvh& bvh, Guide* guide)
        : scene_(scene), settings_(settings), bvh_(bvh), lights_(scene), guide_(guide),
          guided_(settings.strategy.share > 0.0f),
          guided_roulette_(guided_ && settings.roulette == Roulette::guided),
          learns_share_(guided_ && settings.strategy.share < 1.0f && settings.learns_share &&
                        guide->settings().share.learned),
          window_(settings.window) {
        Bounds bounds;
        for (const glm::vec3& v : scene.vertices) {
            bounds.grow(v);
        }
        extent_ = bounds.diagonal();
    }

    /// One camera sample's radiance estimate, split by bounces before light; learns along the
    /// way when guided (unless frozen), at once or, given `deferred`, into that buffer.
    /// `pixel_estimate` is what a path of this pixel brings on average (luminance; NaN when
    /// unknown), for the guided roulette.
    PathRadiance trace(const Ray& camera_ray, float pixel_estimate, Rng& rng, Tally& tally,
                       rlpg::UpdateBuffer* deferred) const {
        Path path{pixel_estimate, rng, tally};
        // Splitting makes copies of a path; a camera sample makes at most max_branches of
        // them, the first included.
        path.budget = settings_.max_branches - 1;
        path.pending.push({camera_ray, Colour(1.0f), 0.0f, true, 0,
                           guided_ && !frozen_ ? Learner(*guide_, deferred) : Learner(),
                           std::numeric_limits<float>::quiet_NaN()});
        ++tally.branches;
        while (!path.pending.empty()) {
            Branch<Guide> b = path.pending.pop();
            Hit hit;
            ++tally.rays;
            if (!bvh_.intersect(b.ray, std::numeric_limits<float>::infinity(), hit)) {
                escape(b, path);
                continue;
            }
            ++tally.vertices;
            At at = arrive(b, hit, path);
            if (b.depth + 1 >= settings_.max_depth) {
                if (at.guided) {
                    at.v.emplace(*guide_, at.where, at.x.shading);
                    b.learner.arrive(at.emitted, reflected(at, b), Colour(0.0f), Colour(0.0f),
                                     at.mis);
                }
                continue; // elsewhere the truncated path teaches nothing: the limit is not Q's
            }
            sample_light(at, b, path);
            // The previous vertex learns once the light sample has hidden the load of this
            // state's snapshot.
            const Colour reflected_light = reflected(at, b);
            if (at.guided) {
                b.learner.arrive(at.emitted, reflected_light, at.direct, at.direct_delta, at.mis);
            }
            const int copies = split(at, b, reflected_light, path);
            // The renderer's own roulette looks at the throughput BSDF sampling would have: a
            // guided sample heads where light is, and its smaller weight must not get it killed.
            const float survival = b.depth + 1 >= settings_.roulette_depth
                                       ? std::min(0.95f, max_component(b.throughput * albedo(at)))
                                       : 1.0f;
            for (int copy = 0; copy < copies; ++copy) {
                scatter(at, b, copies, survival, path);
            }
        }
        ++tally.paths;
        tally.dark_paths += path.result.radiance == Colour(0.0f);
        return path.result;
    }

    /// From now on the guide only samples: nothing learns, nothing needs a refresh.
    void freeze() { frozen_ = true; }

    /// A path from a point of an area light, cosine-distributed, through delta vertices to the
    /// first other one: a guided vertex learns what it carried (rlpg::LightPathLearner).
    void teach_from_light(Rng& rng, Guide& guide) const {
        if (lights_.count() == 0) {
            return;
        }
        const LightPoint light = lights_.sample_point(scene_, rng.uniform(), rng.uniform2());
        rlpg::LightPathLearner<Guide> learner(guide, light.emission);
        const glm::vec3 start =
            Frame::from_normal(light.normal).to_world(cosine_hemisphere(rng.uniform2()));
        Ray ray = spawn(light.position, light.normal, start);
        for (int depth = 0; depth < settings_.max_depth; ++depth) {
            Hit hit;
            if (!bvh_.intersect(ray, std::numeric_limits<float>::infinity(), hit)) {
                return;
            }
            const Surface x = surface(ray, hit, ray.origin + hit.t * ray.direction);
            if (!x.bsdf.delta()) {
                if (x.guidable) {
                    learner.arrive(x.p, x.shading, -ray.direction);
                }
                return;
            }
            const Frame frame = Frame::from_normal(x.shading);
            BsdfSample s;
            if (!x.bsdf.sample(frame.to_local(-ray.direction), rng.uniform(), rng.uniform2(), s)) {
                return;
            }
            learner.pass_through(s.weight);
            const bool transmitted = s.wi.z <= 0.0f;
            ray = spawn(x.p, transmitted ? -x.geometric : x.geometric, frame.to_world(s.wi));
        }
    }

  private:
    /// A hit point as shading sees it; both normals face the incoming ray's side.
    struct Surface {
        glm::vec3 p;
        glm::vec3 geometric;
        glm::vec3 shading;
        bool front; ///< the ray hit the side the winding's normal points to
        bool guidable;
        Bsdf bsdf;
    };

    /// One camera sample's state: its estimate so far, the copies waiting, the budget of
    /// copies left, and what it draws from and counts into.
    struct Path {
        // Not an aggregate: its stack's storage, kilobytes, is not zeroed for every sample.
        Path(float estimate, Rng& r, Tally& t) : pixel_estimate(estimate), rng(r), tally(t) {}

        float pixel_estimate;
        Rng& rng;
        Tally& tally;
        PathRadiance result{};
        BranchStack<Guide> pending;
        int budget = 0;

        /// `through_delta`: the light came along a direction a delta lobe drew.
        void add(int bounces, const Colour& c, bool through_delta = false) {
            result.radiance += c;
            const float y = luminance(c);
            result.by_bounces[std::size_t(std::min(bounces, bounce_buckets - 1))] += y;
            result.through_delta += through_delta ? y : 0.0f;
        }
    };

    /// What one vertex knows once a branch arrives: the surface, its frame, the guide's vertex
    /// there (emplaced when it is needed: a returned one copied in would stall), and what the
    /// light sample found.
    struct At {
        // Built in place, the surface too: a copy of it costs a vertex dozens of instructions.
        At(const Tracer& t, const Ray& ray, const Hit& hit, const glm::vec3& hit_point,
           typename Guide::Location at)
            : where(at), x(t.surface(ray, hit, hit_point)),
              emitted(x.front ? t.scene_.materials[t.scene_.material_of[hit.triangle]].emission
                              : Colour(0.0f)),
              frame(Frame::from_normal(x.shading)), wo(frame.to_local(-ray.direction)),
              guided(t.guided_ && x.guidable) {}

        typename Guide::Location where;
        Surface x;
        Colour emitted;
        Frame frame;
        glm::vec3 wo;
        bool guided;
        std::optional<Vertex> v{};
        rlpg::MisWeights mis{};    ///< what the learner weighs what this vertex found by
        float guide_share = 0.0f;  ///< of the directions drawn here (of a plastic's base's)
        Colour direct{0.0f};       ///< the light sample, unweighted, from an area light
        Colour direct_delta{0.0f}; ///< from a delta light
        std::optional<Colour> albedo{};
    };

    /// A branch that leaves the scene: the environment's light, weighed against light
    /// sampling's.
    void escape(Branch<Guide>& b, Path& path) const {
        const Colour arriving = scene_.environment.eval(b.ray.direction);
        float weight = 1.0f;
        if (arriving != Colour(0.0f)) {
            weight = settings_.strategy.light_sampling && !b.last_delta
                         ? power_heuristic(b.last_pdf, lights_.pdf_environment(b.ray.direction))
                         : 1.0f;
            path.add(b.depth, b.throughput * arriving * weight, b.last_delta && b.depth > 0);
        }
        b.learner.escape(arriving, weight);
    }

    /// A branch meets a surface: the lookup's first load starts before shading, and what the
    /// surface emits counts, weighed against light sampling's.
    At arrive(const Branch<Guide>& b, const Hit& hit, Path& path) const {
        const glm::vec3 hit_point = b.ray.origin + hit.t * b.ray.direction;
        At at(*this, b.ray, hit, hit_point,
              guided_ ? guide_->locate(hit_point) : typename Guide::Location());
        const Surface& x = at.x;
        if (at.emitted != Colour(0.0f)) {
            if (settings_.strategy.light_sampling && !b.last_delta) {
                const float cos_light = -glm::dot(x.geometric, b.ray.direction);
                const float light_pdf =
                    lights_.pdf_hit(scene_, std::uint32_t(hit.triangle), hit.t, cos_light);
                at.mis.emitted = power_heuristic(b.last_pdf, light_pdf);
            }
            path.add(b.depth, b.throughput * at.emitted * at.mis.emitted,
                     b.last_delta && b.depth > 0);
        }
        return at;
    }

    /// For the roulette and the bounce term, computed once: a conductor's is a Fresnel term
    /// per channel.
    Colour albedo(At& at) const {
        if (!at.albedo) {
            at.albedo = at.x.bsdf.albedo(at.wo);
        }
        return *at.albedo;
    }

    /// What Q expects this vertex to reflect towards wo: the previous vertex's bounce term, and
    /// what the splitting decision weighs; computed only for them (on a rough conductor it
    /// integrates the BSDF over the row).
    Colour reflected(At& at, const Branch<Guide>& b) const {
        return at.guided && (b.learner.pending() || guided_roulette_)
                   ? reflected(*at.v, at.x.bsdf, at.frame, at.wo, [&] { return albedo(at); })
                   : Colour(0.0f);
    }

    /// The light sample, unweighted for the learner, weighted by MIS into the image: from a
    /// light a ray can reach, or from a delta light, which only light samples find. The
    /// lookup's loads depend on each other: the slot started at the hit, its candidates start
    /// here, the light sample is drawn while they arrive, and its shadow ray hides the
    /// snapshot's, which vertex() starts.
    void sample_light(At& at, const Branch<Guide>& b, Path& path) const {
        const Surface& x = at.x;
        if (at.guided) {
            rlpg::states(*guide_).index().prefetch_candidates(at.where);
        }
        const bool light_sampled =
            settings_.strategy.light_sampling && !lights_.empty() && !x.bsdf.delta();
        const LightSample light =
            light_sampled ? lights_.sample(scene_, x.p, path.rng.uniform(), path.rng.uniform2())
                          : LightSample{};
        if (at.guided) {
            at.v.emplace(*guide_, at.where, x.shading);
        }
        glm::vec3 light_local(0.0f);
        bool light_visible = false;
        if (light_sampled) {
            light_local = at.frame.to_local(light.direction);
            // Through the surface only where it transmits, and never against the side the
            // surface itself puts the light's direction on.
            const bool above = glm::dot(x.geometric, light.direction) > 0.0f;
            if ((light_local.z > 0.0f || x.bsdf.transmits()) && (light_local.z > 0.0f) == above &&
                light_local.z != 0.0f && light.pdf > 0.0f) {
                ++path.tally.rays;
                light_visible = visible(x.p, above ? x.geometric : -x.geometric, light);
            }
        }
        // At guided vertices; on a plastic the guide takes its share of the base's directions
        // only, the BSDF sampling the coat.
        const float share = at.guided && learns_share_ ? at.v->share() : settings_.strategy.share;
        at.guide_share =
            plastic(x.bsdf.kind) ? share * (1.0f - x.bsdf.coat_probability(at.wo)) : share;
        if (light_visible) {
            const Colour unweighted = x.bsdf.eval(at.wo, light_local) * light.emission *
                                      (std::abs(light_local.z) / light.pdf);
            float weight = 1.0f; // a delta light: no other technique finds it
            if (!light.delta) {
                const float bsdf_pdf = x.bsdf.pdf(at.wo, light_local);
                const float pdf = at.guided
                                      ? at.v->mixture_pdf(at.guide_share, light.direction, bsdf_pdf)
                                      : bsdf_pdf;
                weight = power_heuristic(light.pdf, pdf);
                at.mis.light_sample = weight;
            }
            path.add(b.depth + 1, b.throughput * unweighted * weight);
            (light.delta ? at.direct_delta : at.direct) = unweighted;
        }
    }

    /// How many copies the branch goes on as: the weight window's splitting, before directions
    /// are drawn so that every copy draws its own, within the camera sample's budget.
    int split(const At& at, const Branch<Guide>& b, const Colour& reflected_light,
              Path& path) const {
        if (!guided_roulette_ || !at.guided) {
            return 1;
        }
        const rlpg::RouletteDecision decision = window_.split(
            luminance(b.throughput * reflected_light), path.pixel_estimate, path.rng.uniform());
        const int copies = std::min(int(decision.copies), 1 + path.budget);
        path.budget -= copies - 1;
        path.tally.branches += std::uint64_t(copies - 1);
        return copies;
    }

    /// A direction drawn by the guide's mixture (at a guided vertex) or the BSDF, with its
    /// sample's weight f cos / pdf and pdf in solid angle; m says how it was drawn.
    BsdfSample draw(At& at, Rng& rng, glm::vec3& wi, rlpg::MixtureSample& m) const {
        const Surface& x = at.x;
        BsdfSample s{};
        if (!at.guided) {
            const float u_lobe = rng.uniform();
            if (x.bsdf.sample(at.wo, u_lobe, rng.uniform2(), s)) {
                wi = at.frame.to_world(s.wi);
            }
            return s;
        }
        const float u_select = rng.uniform();
        const glm::vec2 u = rng.uniform2();
        const auto sample_bsdf = [&] {
            const float u_lobe = rng.uniform();
            return x.bsdf.sample(at.wo, u_lobe, rng.uniform2(), s)
                       ? rlpg::BsdfDirection{at.frame.to_world(s.wi), s.pdf, s.delta}
                       : rlpg::BsdfDirection{{}, 0.0f};
        };
        // Asked for the guide's direction only, once: its f_s is kept for the weight.
        Colour f(0.0f);
        const auto bsdf_pdf = [&](const glm::vec3& w) {
            s.wi = at.frame.to_local(w);
            f = x.bsdf.eval(at.wo, s.wi);
            return x.bsdf.pdf(at.wo, s.wi);
        };
        m = at.v->sample_mixture(at.guide_share, u_select, u, sample_bsdf, bsdf_pdf);
        wi = m.direction;
        // A BSDF draw's weight is over its own pdf (a delta lobe's over its chance), so the
        // mixture's pdf only rescales it.
        if (m.pdf > 0.0f) {
            s.weight = m.technique == rlpg::Technique::guide ? f * (s.wi.z / m.pdf)
                                                             : s.weight * (s.pdf / m.pdf);
        }
        s.pdf = m.pdf;
        return s;
    }

    /// One copy of the branch goes on: its direction, what its learner carries, the roulette,
    /// and its ray onto the stack.
    void scatter(At& at, const Branch<Guide>& b, int copies, float survival, Path& path) const {
        const Surface& x = at.x;
        // Its ray, pdf and whether a delta lobe drew it are set once it is drawn.
        Branch<Guide> next{{},        b.throughput / float(copies), 0.0f, false, b.depth + 1,
                           b.learner, b.expected / float(copies)};
        glm::vec3 wi(0.0f);
        rlpg::MixtureSample m{{}, 0.0f, rlpg::Technique::bsdf, Guide::no_patch};
        const BsdfSample s = draw(at, path.rng, wi, m);
        // The shading normal may disagree with the surface itself: no light leaks.
        const bool transmitted = s.wi.z <= 0.0f;
        if (!(s.pdf > 0.0f) || (glm::dot(x.geometric, wi) > 0.0f) == transmitted ||
            s.weight == Colour(0.0f)) {
            // It reflects nothing more (a guided vertex has taught already).
            next.learner.arrive(at.emitted, Colour(0.0f), Colour(0.0f), at.direct_delta, at.mis);
            return;
        }
        next.throughput *= s.weight;
        next.last_pdf = s.pdf;
        next.last_delta = s.delta;
        if (at.guided) {
            // No light sample finds a direction a delta lobe drew.
            next.learner.scatter(*at.v, m, s.weight, settings_.strategy.light_sampling && !s.delta);
        } else {
            next.learner.pass_through(at.emitted, s.weight, at.direct_delta, at.mis);
        }
        const rlpg::RouletteDecision fate = roulette(next, at.v ? &*at.v : nullptr, m.patch,
                                                     survival, path.pixel_estimate, path.rng);
        if (fate.copies == 0) {
            return; // the kill knows nothing of w's light: it teaches nothing, no bias
        }
        next.throughput *= fate.weight;
        next.expected *= fate.weight;
        next.ray = spawn(x.p, transmitted ? -x.geometric : x.geometric, wi);
        path.pending.push(next);
    }

    /// Whether a path goes on after its vertex. The guided roulette weighs what the path is
    /// expected to bring against its pixel's estimate, with the renderer's own survival as the
    /// floor: at a guided vertex its throughput (after the vertex) times the radiance Q learned
    /// for the direction taken, elsewhere what the path's last guided vertex expected. Without
    /// either, it is the renderer's own roulette. Sets b.expected.
    rlpg::RouletteDecision roulette(Branch<Guide>& b, const Vertex* v, unsigned patch,
                                    float survival, float pixel_estimate, Rng& rng) const {
        if (guided_roulette_ && v) {
            b.expected = luminance(b.throughput * v->tint()) * v->radiance(patch);
        }
        if (std::isnan(b.expected) && survival >= 1.0f) {
            return {1, 1.0f}; // the renderer's own roulette draws nothing where it cannot kill
        }
        // Without information (NaN) the window plays the renderer's roulette alone.
        return window_.roulette(b.expected, pixel_estimate, survival, rng.uniform());
    }

    [[nodiscard]] Surface surface(const Ray& ray, const Hit& hit, const glm::vec3& p) const {
        Surface x;
        x.p = p;
        const std::size_t t = hit.triangle;
        const glm::vec3 a = scene_.vertex(t, 0);
        const glm::vec3 normal =
            glm::normalize(glm::cross(scene_.vertex(t, 1) - a, scene_.vertex(t, 2) - a));
        x.front = glm::dot(normal, ray.direction) < 0.0f;
        x.geometric = x.front ? normal : -normal;
        x.shading = x.geometric;
        const float w = 1.0f - hit.u - hit.v;
        const auto corner = [&](int k) { return scene_.indices[3 * t + std::size_t(k)]; };
        if (!scene_.normals.empty()) {
            const glm::vec3& n0 = scene_.normals[corner(0)];
            const glm::vec3& n1 = scene_.normals[corner(1)];
            const glm::vec3& n2 = scene_.normals[corner(2)];
            const glm::vec3 n = w * n0 + hit.u * n1 + hit.v * n2;
            const float length = glm::length(n);
            // Shading normals only where all three corners have one and wo lies above it.
            if (n0 != glm::vec3(0.0f) && n1 != glm::vec3(0.0f) && n2 != glm::vec3(0.0f) &&
                length > 0.0f) {
                const glm::vec3 oriented =
                    glm::dot(n, x.geometric) < 0.0f ? -n / length : n / length;
                if (glm::dot(oriented, ray.direction) < 0.0f) {
                    x.shading = oriented;
                }
            }
        }
        const Material& m = scene_.materials[scene_.material_of[t]];
        x.bsdf.kind = m.kind;
        x.bsdf.reflectance = m.albedo;
        if (m.texture >= 0 && !scene_.uvs.empty()) {
            const glm::vec2 uv = w * scene_.uvs[corner(0)] + hit.u * scene_.uvs[corner(1)] +
                                 hit.v * scene_.uvs[corner(2)];
            x.bsdf.reflectance = scene_.textures[std::size_t(m.texture)].eval(uv);
        }
        if (!m.two_sided && !x.front && !dielectric(m.kind)) {
            x.bsdf.reflectance = Colour(0.0f); // the back of a one-sided surface is black
        }
        x.bsdf.microfacet = {m.distribution, m.alpha};
        // A pane has air on both sides, a plastic's coat is seen from outside only; other
        // dielectrics are seen from inside from their back.
        const bool outside_only = m.kind == BsdfKind::thin_dielectric || plastic(m.kind);
        x.bsdf.eta = outside_only         ? Colour(m.ior)
                     : dielectric(m.kind) ? Colour(x.front ? m.ior : 1.0f / m.ior)
                                          : m.eta;
        x.bsdf.k = m.k;
        x.bsdf.specular = m.specular;
        x.bsdf.coat = m.coat.get();
        x.bsdf.nonlinear = m.nonlinear;
        x.guidable = guidable(m, settings_.guide_min_alpha);
        return x;
    }

    /// What Q says guided vertex y reflects towards wo: on a rough conductor from its BSDF over
    /// the row, or for a lobe narrower than a few patches (mirror_below_alpha) as a mirror, its
    /// albedo times Q's entry for the mirror direction; on a plastic, its base as a diffuse
    /// surface of the base's albedo and its coat as a mirror; elsewhere from the diffuse
    /// albedo and the snapshot. A row of BSDF evaluations costs as much as the rest of a
    /// vertex several times over: it is kept where the lobe spans the row. albedo() is
    /// bsdf.albedo(wo), which the vertex computes once; `frame` is the renderer's, wo in it.
    template <class Albedo>
    [[nodiscard]] static Colour reflected(const Vertex& y, const Bsdf& bsdf, const Frame& frame,
                                          const glm::vec3& wo, Albedo&& albedo) {
        const auto mirrored = [&] {
            return y.tint() * y.radiance(y.patch(frame.to_world(glm::vec3(-wo.x, -wo.y, wo.z))));
        };
        if (bsdf.kind == BsdfKind::conductor) {
            if (bsdf.microfacet.alpha < mirror_below_alpha) {
                return albedo() * mirrored();
            }
            return y.reflected(
                [&](const glm::vec3& w) { return bsdf.eval(wo, frame.to_local(w)); });
        }
        if (plastic(bsdf.kind)) {
            return y.reflected(bsdf.base_albedo(wo)) + bsdf.coat_reflectance(wo) * mirrored();
        }
        return y.reflected(albedo());
    }

    /// How far a ray's end is lifted off a surface: relative to the coordinates' size and the
    /// scene's, so that no unit is assumed.
    [[nodiscard]] float margin(const glm::vec3& p) const {
        const float magnitude = std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z)));
        return 2e-5f * (magnitude + extent_);
    }
    [[nodiscard]] Ray spawn(const glm::vec3& p, const glm::vec3& n, const glm::vec3& w) const {
        return {p + margin(p) * n, w};
    }
    /// Whether surface point p (normal n) sees the light sample: both ends are lifted off
    /// their surfaces, so the shadow ray hits neither.
    [[nodiscard]] bool visible(const glm::vec3& p, const glm::vec3& n,
                               const LightSample& light) const {
        const glm::vec3 from = p + margin(p) * n;
        if (std::isinf(light.distance)) {
            return !bvh_.occluded({from, light.direction}, light.distance);
        }
        const glm::vec3 to = light.position + margin(light.position) * light.normal;
        const glm::vec3 d = to - from;
        const float length = glm::length(d);
        return !bvh_.occluded({from, d / length}, length);
    }

    const Scene& scene_;
    const RenderSettings& settings_;
    const Bvh& bvh_;
    LightSampler lights_;
    Guide* guide_;
    bool guided_;
    bool guided_roulette_;
    bool learns_share_; ///< the guide learns each state's share (rlpg::ShareSettings)
    rlpg::WeightWindow window_;
    bool frozen_ = false;
    float extent_ = 1.0f;
};

/// Runs work(t) for t in [0, threads) on threads of their own and waits for them. A thread
/// that cannot start (a memory or process limit) is an error, thrown once the threads that did
/// start have finished their work: a running thread must not be abandoned.
template <class Work>
void on_threads(int threads, Work&& work) {
    std::vector<std::thread> workers;
    workers.reserve(std::size_t(threads));
    std::string failure;
    for (int t = 0; t < threads && failure.empty(); ++t) {
        try {
            workers.emplace_back([&work, t] { work(t); });
        } catch (const std::system_error& e) {
            failure = "cannot start thread " + std::to_string(t + 1) + " of " +
                      std::to_string(threads) + " (" + e.what() + "); try fewer --threads";
        }
    }
    for (std::thread& w : workers) {
        w.join();
    }
    if (!failure.empty()) {
        throw std::runtime_error(failure);
    }
}

/// What a path of each pixel brings on average, for the guided roulette: the luminance of
/// every pass so far (training included), box-filtered over 5 x 5 pixels so that one pass
/// already gives most pixels an estimate. NaN before the first pass and where the
/// neighbourhood found nothing: there Q has nothing to be measured against.
class PixelEstimate {
  public:
    PixelEstimate(int width, int height)
        : width_(width), height_(height), sum_(std::size_t(width) * std::size_t(height), 0.0),
          rows_(sum_.size()), estimate_(sum_.size(), std::nanf("")) {}

    void add(std::size_t i, const Colour& l) { sum_[i] += luminance(l); }

    /// After a pass, before the next one reads the estimate: a box filter in two 1D passes.
    void update(int passes) {
        constexpr int radius = 2;
        for (int y = 0; y < height_; ++y) { // rows into rows_, as sums with their counts
            for (int x = 0; x < width_; ++x) {
                double total = 0.0;
                for (int xx = std::max(0, x - radius); xx <= std::min(width_ - 1, x + radius);
                     ++xx) {
                    total += sum_[index(xx, y)];
                }
                rows_[index(x, y)] = total;
            }
        }
        for (int y = 0; y < height_; ++y) {
            const int y0 = std::max(0, y - radius);
            const int y1 = std::min(height_ - 1, y + radius);
            for (int x = 0; x < width_; ++x) {
                double total = 0.0;
                for (int yy = y0; yy <= y1; ++yy) {
                    total += rows_[index(x, yy)];
                }
                const int columns = std::min(width_ - 1, x + radius) - std::max(0, x - radius) + 1;
                const double mean = total / (double(columns * (y1 - y0 + 1)) * passes);
                estimate_[index(x, y)] = mean > 0.0 ? float(mean) : std::nanf("");
            }
        }
    }
    [[nodiscard]] float operator[](std::size_t i) const { return estimate_[i]; }

  private:
    [[nodiscard]] std::size_t index(int x, int y) const {
        return std::size_t(y) * std::size_t(width_) + std::size_t(x);
    }
    int width_;
    int height_;
    std::vector<double> sum_;
    std::vector<double> rows_;
    std::vector<float> estimate_;
};

/// The guide's settings for a render: the strategy's share is where each state's starts.
rlpg::GuideSettings guide_settings(const Scene& scene, const RenderSettings& settings) {
    rlpg::GuideSettings g = settings.guide;
    g.scene_fingerprint = fingerprint(scene);
    const float share = settings.strategy.share;
    g.share.learned = settings.learns_share && share < 1.0f;
    g.share.initial = g.share.learned ? std::clamp(share, g.share.min, g.share.max) : share;
    return g;
}

/// The guide a render starts from: the one --load-guide saved (refused if it was learned on
/// another scene, unless any_guide), else new states placed on the scene; none unguided.
template <class Guide>
std::unique_ptr<Guide> starting_guide(const Scene& scene, const RenderSettings& settings,
                                      const Bvh& bvh, const Lens& camera) {
    if (!(settings.strategy.share > 0.0f)) {
        return nullptr;
    }
    if (settings.load_guide.empty()) {
        const std::size_t states = settings.states ? settings.states : default_states;
        return std::make_unique<Guide>(state_points(scene, settings, states, bvh, camera),
                                       guide_settings(scene, settings));
    }
    std::ifstream in(settings.load_guide, std::ios::binary);
    std::string error = "cannot open it";
    std::optional<Guide> loaded = in ? Guide::load(in, &error) : std::nullopt;
    if (!loaded) {
        throw std::runtime_error("--load-guide " + settings.load_guide + ": " + error);
    }
    const std::uint64_t saved_on = loaded->settings().scene_fingerprint;
    if (saved_on != 0 && saved_on != fingerprint(scene)) {
        const std::string other = "--load-guide " + settings.load_guide +
                                  ": the guide was learned on another scene (its geometry's "
                                  "fingerprint differs)";
        if (!settings.any_guide) {
            throw std::runtime_error(other + "; --any-guide uses it all the same");
        }
        std::fprintf(stderr, "rlpg-render: warning: %s\n", other.c_str());
    }
    return std::make_unique<Guide>(std::move(*loaded));
}

/// One render: passes over the film's tiles on every thread, the guide learning during each
/// and refreshed after it, until the spp or the time is reached.
template <class Patches>
class Render {
    using Guide = rlpg::Guide<Patches>;
    static constexpr int tile = 16;

  public:
    Render(const Scene& scene, const RenderSettings& settings)
        : scene_(scene), settings_(settings), start_(Clock::now()), bvh_(scene), camera_(scene),
          guide_(starting_guide<Guide>(scene, settings, bvh_, camera_)),
          tracer_(scene, settings, bvh_, guide_.get()),
          threads_(settings.threads > 0 ? settings.threads
                                        : int(std::max(1u, std::thread::hardware_concurrency()))),
          pixels_(std::size_t(scene.width) * std::size_t(scene.height)), film_(pixels_),
          combined_(settings.combination == PassCombination::inverse_variance),
          iterations_(combined_ ? pixels_ : 0), estimate_(scene.width, scene.height),
          tiles_x_((scene.width + tile - 1) / tile),
          tiles_(tiles_x_ * ((scene.height + tile - 1) / tile)),
          deferred_(settings.deterministic ? std::size_t(tiles_) : 0),
          training_(settings.train_spp > 0 || settings.train_seconds > 0.0),
          learning_(guide_ != nullptr) {}

    RenderResult run() {
        for (int pass = 0;; ++pass) {
            if (learning_ && pass > 0 && (pass & (pass - 1)) == 0) { // after 1, 2, 4, 8, ...
                upkeep(0, [&] { (void)guide_->refine(); });
            }
            trace_pass(pass);
            teach_from_lights(pass);
            learn_from_pass(pass);
            const bool was_training = end_pass(pass);
            // One image pass at least, even where training took the whole time.
            const bool done = !training_ && result_.spp >= 1 &&
                              (settings_.seconds > 0.0 ? result_.seconds >= settings_.seconds
                                                       : result_.spp >= settings_.spp);
            result_.last = report(pass, was_training, done);
            if (done) {
                return finish();
            }
            if (was_training && !training_) { // what the image holds starts now
                film_.clear();
                iterations_.clear();
                if (guide_ && settings_.freeze) {
                    learning_ = false;
                    tracer_.freeze();
                }
            }
        }
    }

  private:
    /// Every pixel once, a tile at a time on every thread.
    void trace_pass(int pass) {
        std::atomic<int> next_tile{0};
        std::vector<Tally> tallies(std::size_t(threads_), Tally{});
        on_threads(threads_, [&](int t) {
            const double thread_start = thread_cpu_seconds();
            // Counted in a local: neighbouring threads' tallies share cache lines.
            Tally tally;
            for (int k; (k = next_tile.fetch_add(1)) < tiles_;) {
                trace_tile(pass, k, tally);
            }
            tallies[std::size_t(t)] = tally;
            busy_[std::size_t(t)] = thread_cpu_seconds() - thread_start;
        });
        for (const Tally& tally : tallies) {
            total_.add(tally);
        }
    }

    void trace_tile(int pass, int k, Tally& tally) {
        const int x0 = (k % tiles_x_) * tile;
        const int y0 = (k / tiles_x_) * tile;
        for (int y = y0; y < std::min(y0 + tile, scene_.height); ++y) {
            for (int x = x0; x < std::min(x0 + tile, scene_.width); ++x) {
                const std::size_t i = std::size_t(y) * std::size_t(scene_.width) + std::size_t(x);
                Rng rng(mix(settings_.seed * 0x9E3779B97F4A7C15ull + std::uint64_t(pass)), i);
                const glm::vec2 jitter = rng.uniform2();
                const Ray ray = camera_.ray(float(x) + jitter.x, float(y) + jitter.y, scene_);
                const PathRadiance l =
                    tracer_.trace(ray, estimate_[i], rng, tally,
                                  settings_.deterministic ? &deferred_[std::size_t(k)] : nullptr);
                film_.add(i, l);
                if (combined_) {
                    iterations_.add(i, l);
                }
                estimate_.add(i, l.radiance);
            }
        }
    }

    /// RenderSettings::light_paths paths from the lights, each pass's own random numbers.
    void teach_from_lights(int pass) {
        if (!learning_ || settings_.light_paths == 0) {
            return;
        }
        upkeep(0, [&] {
            Rng rng(mix(~settings_.seed * 0x9E3779B97F4A7C15ull + std::uint64_t(pass)), 0);
            for (int i = 0; i < settings_.light_paths; ++i) {
                tracer_.teach_from_light(rng, *guide_);
            }
        });
    }

    /// The deterministic mode's updates, in tile order whichever thread traced them, and the
    /// snapshot's refresh, which takes in what the passes since the last one learned.
    void learn_from_pass(int pass) {
        if (learning_ && settings_.deterministic) {
            upkeep(0, [&] {
                for (rlpg::UpdateBuffer& updates : deferred_) {
                    updates.apply(*guide_);
                }
            });
        }
        if (learning_ && (pass + 1) % settings_.refresh_every == 0) {
            const std::size_t states = guide_->state_count();
            const auto share = [&](int t) {
                return states * std::size_t(t) / std::size_t(threads_);
            };
            on_threads(threads_, [&](int t) {
                upkeep(t, [&] { guide_->refresh_range(share(t), share(t + 1)); });
            });
        }
    }

    /// The guide's upkeep on thread t, counted as busy time and as upkeep.
    template <class Work>
    void upkeep(int t, Work&& work) {
        const double work_start = thread_cpu_seconds();
        work();
        const double spent = thread_cpu_seconds() - work_start;
        busy_[std::size_t(t)] += spent;
        refresh_seconds_[std::size_t(t)] += spent;
    }

    /// Adds up the pass's time and counts; whether it was a training pass.
    bool end_pass(int pass) {
        for (int t = 0; t < threads_; ++t) {
            thread_seconds_ += busy_[std::size_t(t)];
            refresh_total_ += refresh_seconds_[std::size_t(t)];
        }
        std::fill(busy_.begin(), busy_.end(), 0.0);
        std::fill(refresh_seconds_.begin(), refresh_seconds_.end(), 0.0);
        if (guide_ && settings_.roulette == Roulette::guided) {
            estimate_.update(pass + 1);
        }
        if (combined_) {
            iterations_.end_pass();
        }
        result_.seconds = seconds_since(start_);
        const bool was_training = training_;
        if (training_) {
            ++result_.training_passes;
            training_ = pass + 1 < settings_.train_spp || result_.seconds < settings_.train_seconds;
        } else {
            ++result_.spp;
        }
        return was_training;
    }

    /// The pass's report, with the image's statistics where a reference asks for them or the
    /// render is done (they cost a pass over the image); prints the progress line.
    PassReport report(int pass, bool was_training, bool done) {
        const double nan = std::nan("");
        const auto paths = double(total_.paths);
        PassReport r{pass,
                     std::max(result_.spp, 1),
                     result_.seconds,
                     nan,
                     nan,
                     nan,
                     nan,
                     0.0,
                     0.0,
                     nan,
                     double(total_.vertices) / paths,
                     double(total_.dark_paths) / paths,
                     0.0,
                     guide_ ? guide_->bytes_used() : 0,
                     was_training,
                     double(total_.branches) / paths,
                     {{nan, nan, nan, nan}, nan},
                     thread_seconds_ * 1e9 / double(std::max<std::uint64_t>(1, total_.vertices))};
        r.upkeep_share = thread_seconds_ > 0.0 ? refresh_total_ / thread_seconds_ : 0.0;
        if (settings_.reference || done) {
            measure_image(r, was_training);
        }
        if (settings_.on_pass) {
            settings_.on_pass(r);
        }
        if (settings_.progress && (tty_ || done)) {
            const double fraction = settings_.seconds > 0.0 ? result_.seconds / settings_.seconds
                                                            : double(result_.spp) / settings_.spp;
            std::fprintf(
                stderr, "%s%-16s pass %4d  spp %5d  %6.1f s  ETA %5.1f s  %6.2f Mrays/s%s",
                tty_ ? "\r" : "", settings_.strategy.name.c_str(), pass + 1, result_.spp,
                result_.seconds,
                fraction > 0.0 ? std::max(0.0, result_.seconds / fraction - result_.seconds) : nan,
                double(total_.rays) / result_.seconds * 1e-6, done ? "\n" : "");
        }
        return r;
    }

    /// The image so far into the result, and its statistics into r; during training, those of
    /// the training passes' image.
    void measure_image(PassReport& r, bool was_training) {
        const int image_passes = was_training ? result_.training_passes : result_.spp;
        if (combined_ && !was_training) {
            result_.image =
                iterations_.image(scene_.width, scene_.height, r.mean_luminance, r.standard_error);
        } else {
            result_.image = film_.image(scene_.width, scene_.height, image_passes);
            std::tie(r.mean_luminance, r.standard_error) = film_.mean_and_error(image_passes);
        }
        r.variance = film_.variance_shares(image_passes, settings_.reference);
        if (settings_.reference) {
            const ErrorMetrics error = compare(result_.image, *settings_.reference);
            r.relmse = error.relmse;
            r.rmse = error.rmse;
            r.mape = error.mape;
            r.relmse_trimmed = error.relmse_trimmed;
            r.reference_luminance = luminance(settings_.reference->mean());
        }
    }

    /// The result's totals and the guide's state; saves the guide if asked.
    RenderResult finish() {
        result_.rays = total_.rays;
        result_.mean_luminance = result_.last.mean_luminance;
        result_.mean_standard_error = result_.last.standard_error;
        if (!guide_) {
            return result_;
        }
        if (!settings_.save_guide.empty()) {
            std::ofstream out(settings_.save_guide, std::ios::binary);
            guide_->save(out);
            if (!out.flush()) {
                throw std::runtime_error("--save-guide " + settings_.save_guide +
                                         ": cannot write it");
            }
        }
        result_.states = guide_->state_count();
        result_.guide_bytes = guide_->bytes_used();
        result_.guide_statistics = guide_->statistics();
        result_.guide_valid = guide_->validate();
        return result_;
    }

    const Scene& scene_;
    const RenderSettings& settings_;
    const Clock::time_point start_;
    const Bvh bvh_;
    const Lens camera_;
    const std::unique_ptr<Guide> guide_;
    Tracer<Guide> tracer_;
    const int threads_;
    const std::size_t pixels_;
    Film film_;
    const bool combined_;
    IterationCombiner iterations_;
    PixelEstimate estimate_;
    const int tiles_x_;
    const int tiles_;
    std::vector<rlpg::UpdateBuffer> deferred_;
    const bool tty_ = isatty(2) != 0;
    bool training_;
    bool learning_;
    std::vector<double> busy_ = std::vector<double>(std::size_t(threads_), 0.0);
    std::vector<double> refresh_seconds_ = std::vector<double>(std::size_t(threads_), 0.0);
    Tally total_;
    double thread_seconds_ = 0.0;
    double refresh_total_ = 0.0;
    RenderResult result_;
};

template <class Patches>
RenderResult render_with(const Scene& scene, const RenderSettings& settings) {
    return Render<Patches>(scene, settings).run();
}

} // namespace

RenderResult render(const Scene& scene, const RenderSettings& settings) {
    if (scene.triangle_count() == 0) {
        throw std::invalid_argument("the scene has no triangles");
    }
    if ((!scene.uvs.empty() && scene.uvs.size() != scene.vertices.size()) ||
        (!scene.normals.empty() && scene.normals.size() != scene.vertices.size())) {
        throw std::invalid_argument("per-vertex uvs and normals must match the vertices");
    }
    if (scene.width <= 0 || scene.height <= 0 || (settings.spp <= 0 && settings.seconds <= 0.0) ||
        settings.max_depth < 1 || settings.refresh_every < 1 ||
        !(settings.strategy.share >= 0.0f && settings.strategy.share <= 1.0f)) {
        throw std::invalid_argument("render settings out of range");
    }
    if (settings.max_branches < 1 || settings.max_branches > max_branches_limit) {
        throw std::invalid_argument("max_branches must be in [1, " +
                                    std::to_string(max_branches_limit) + "]");
    }
    if (settings.train_spp < 0 || !(settings.train_seconds >= 0.0)) {
        throw std::invalid_argument("training passes and seconds must not be negative");
    }
    rlpg::WeightWindow{settings.window}; // throws, naming the setting, for a bad window
    const std::string film = std::to_string(scene.width) + " x " + std::to_string(scene.height);
    if (std::size_t(scene.width) * std::size_t(scene.height) > max_film_pixels) {
        throw std::invalid_argument("the film of " + film + " pixels is larger than " +
                                    std::to_string(max_film_pixels) + " pixels (8192 x 4096)");
    }
    try {
        switch (settings.patches) {
        case 32:
            return render_with<rlpg::HemispherePatches<4, 8>>(scene, settings);
        case 128:
            return render_with<rlpg::HemispherePatches<8, 16>>(scene, settings);
        case 512:
            return render_with<rlpg::HemispherePatches<16, 32>>(scene, settings);
        default:
            throw std::invalid_argument("patches must be 32, 128 or 512");
        }
    } catch (const std::bad_alloc&) {
        throw std::runtime_error("out of memory for the render of a " + film +
                                 " film (its buffers, the scene's BVH and the guide)");
    }
}

} // namespace pt
