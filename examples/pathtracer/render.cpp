#include "render.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "bvh.hpp"
#include "lights.hpp"

namespace pt {

namespace {
// The guided strategies mix guide and BSDF half and half; "-pure" samples the guide only.
const std::vector<Strategy> strategies{
    {"bsdf", false, 0.0f}, {"guided", false, 0.5f},    {"guided-pure", false, 1.0f},
    {"nee", true, 0.0f},   {"nee-guided", true, 0.5f}, {"nee-guided-pure", true, 1.0f}};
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
using Guide = rlpg::Guide<>;
using Frame = rlpg::Frame<float>;

double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// States on every surface of the scene, on both sides: materials are two-sided, and a state
/// only serves points whose normal faces its own way.
std::vector<rlpg::StatePoint> scene_states(const Scene& scene, std::size_t count) {
    return rlpg::both_sides(rlpg::points_on_mesh(scene.vertices, scene.indices, (count + 1) / 2));
}

struct Lens {
    glm::vec3 position, forward, right, up;
    explicit Lens(const Scene& scene) : position(scene.camera.position) {
        const float tan_half = std::tan(0.5f * scene.camera.vertical_fov_degrees * pi / 180.0f);
        forward = glm::normalize(scene.camera.target - position);
        right = glm::normalize(glm::cross(forward, scene.camera.up));
        up = glm::cross(right, forward) * tan_half;
        right *= tan_half * float(scene.width) / float(scene.height);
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
    double guide_seconds = 0.0; // over the timed paths only
    std::uint64_t timed_paths = 0;
    void add(const Tally& o) {
        rays += o.rays;
        paths += o.paths;
        vertices += o.vertices;
        dark_paths += o.dark_paths;
        guide_seconds += o.guide_seconds;
        timed_paths += o.timed_paths;
    }
};

/// An update held back until the end of the pass, in deterministic mode.
struct DeferredUpdate {
    rlpg::StateId state;
    glm::vec3 normal;
    glm::vec3 direction;
    float target;
};

/// Times the rlpg calls of a path when asked to: every 16th path, so that the clock itself
/// costs little and the share is still estimated without bias.
class GuideTimer {
  public:
    GuideTimer(bool active, double& total) : active_(active), total_(total) {}
    template <class F>
    auto operator()(F&& call) {
        if (!active_) {
            return call();
        }
        const auto start = Clock::now();
        auto result = call();
        total_ += seconds_since(start);
        return result;
    }

  private:
    bool active_;
    double& total_;
};
constexpr std::uint64_t timing_stride = 16;

class Tracer {
  public:
    Tracer(const Scene& scene, const RenderSettings& settings, Guide* guide)
        : scene_(scene), settings_(settings), bvh_(scene), lights_(scene), guide_(guide),
          guided_(settings.strategy.guide_fraction > 0.0f) {
        glm::vec3 lo(std::numeric_limits<float>::max());
        glm::vec3 hi(-std::numeric_limits<float>::max());
        for (const glm::vec3& v : scene.vertices) {
            lo = glm::min(lo, v);
            hi = glm::max(hi, v);
        }
        extent_ = glm::length(hi - lo);
    }

    /// One path's radiance estimate; learns along the way when guided, at once or, given
    /// `deferred`, by appending the updates there.
    Colour trace(Ray ray, Rng& rng, Tally& tally, bool timed,
                 std::vector<DeferredUpdate>* deferred) const {
        GuideTimer time(timed, tally.guide_seconds);
        const auto learn = [&](rlpg::StateId state, const Frame& frame, const glm::vec3& w,
                               float target) {
            if (deferred) {
                deferred->push_back({state, frame.n, w, target});
            } else {
                time([&] { return guide_->update(state, frame, w, target); });
            }
        };
        const Strategy& strategy = settings_.strategy;
        const float c = strategy.guide_fraction;
        Colour radiance(0.0f);
        Colour throughput(1.0f);
        float last_pdf = 0.0f; // solid-angle pdf of the direction that led here

        bool learning = false; // an update of the previous vertex is waiting for this hit
        rlpg::StateId last_state = 0;
        Frame last_frame;
        glm::vec3 last_direction(0.0f);

        for (int depth = 0;; ++depth) {
            Hit hit;
            ++tally.rays;
            if (!bvh_.intersect(ray, std::numeric_limits<float>::infinity(), hit)) {
                if (learning) { // the ray left the scene: nothing arrives from there
                    learn(last_state, last_frame, last_direction, 0.0f);
                }
                break;
            }
            ++tally.vertices;
            const glm::vec3 p = ray.origin + hit.t * ray.direction;
            const glm::vec3 a = scene_.vertex(hit.triangle, 0);
            const glm::vec3 geometric = glm::normalize(
                glm::cross(scene_.vertex(hit.triangle, 1) - a, scene_.vertex(hit.triangle, 2) - a));
            const bool front = glm::dot(geometric, ray.direction) < 0.0f;
            const glm::vec3 n = front ? geometric : -geometric; // two-sided: face the ray
            const Material& material = scene_.materials[scene_.material_of[hit.triangle]];
            const Colour emitted = front ? material.emission : Colour(0.0f);

            if (emitted != Colour(0.0f)) {
                float weight = 1.0f;
                if (strategy.light_sampling && depth > 0) {
                    const float cos_light = -glm::dot(geometric, ray.direction);
                    const float light_pdf =
                        lights_.pdf_area(scene_, hit.triangle) * hit.t * hit.t / cos_light;
                    weight = power_heuristic(last_pdf, light_pdf);
                }
                radiance += throughput * emitted * weight;
            }

            // Q(x, w) learns all the radiance arriving along w: what y emits and what it
            // reflects. Light sampling's contributions never enter it, so nothing counts twice.
            const float albedo = luminance(material.albedo);
            const Frame frame = Frame::from_normal(n);
            rlpg::StateId state = 0;
            if (guided_) {
                state = time([&] { return guide_->lookup(p, n); });
                guide_->prefetch(state);
                if (learning) {
                    learn(last_state, last_frame, last_direction,
                          luminance(emitted) + guide_->bounce_value(state, albedo));
                }
            }
            if (depth + 1 >= settings_.max_depth) {
                break;
            }

            // The one-sample MIS density of guide and BSDF; the guide's share is passed in when
            // the guide drew w and already knows it.
            const auto mixture_pdf = [&](const glm::vec3& w, float guide_pdf) {
                return c * guide_pdf + (1.0f - c) * (std::max(0.0f, glm::dot(n, w)) / pi);
            };
            const auto direction_pdf = [&](const glm::vec3& w) {
                return mixture_pdf(
                    w, c == 0.0f ? 0.0f : time([&] { return guide_->pdf(state, frame, w); }));
            };
            const Colour f = material.albedo / pi;

            if (strategy.light_sampling && !lights_.empty()) {
                const LightSample light = lights_.sample(scene_, rng.uniform(), rng.uniform2());
                const glm::vec3 to_light = light.position - p;
                const float distance2 = glm::dot(to_light, to_light);
                const float distance = std::sqrt(distance2);
                const glm::vec3 wi = to_light / distance;
                const float cos_surface = glm::dot(n, wi);
                const float cos_light = -glm::dot(light.normal, wi);
                if (cos_surface > 0.0f && cos_light > 0.0f) {
                    ++tally.rays;
                    if (visible(p, n, light.position, light.normal)) {
                        const float light_pdf = light.pdf_area * distance2 / cos_light;
                        const float weight = power_heuristic(light_pdf, direction_pdf(wi));
                        radiance +=
                            throughput * f * light.emission * (cos_surface * weight / light_pdf);
                    }
                }
            }

            glm::vec3 wi;
            float pdf;
            if (rng.uniform() < c) {
                const glm::vec2 u = rng.uniform2();
                const rlpg::DirectionSample s =
                    time([&] { return guide_->sample(state, frame, u); });
                wi = s.direction;
                pdf = mixture_pdf(wi, s.pdf);
            } else {
                wi = frame.to_world(cosine_hemisphere(rng.uniform2()));
                pdf = direction_pdf(wi);
            }
            const float cos_theta = glm::dot(n, wi);
            if (!(pdf > 0.0f) || !(cos_theta > 0.0f)) {
                break;
            }
            // Russian roulette looks at the throughput BSDF sampling would have: a guided
            // sample heads where light is, and its smaller weight must not get it killed.
            const float roulette_weight = max_component(throughput * material.albedo);
            throughput *= f * (cos_theta / pdf);
            last_pdf = pdf;
            if (guided_) {
                learning = true;
                last_state = state;
                last_frame = frame;
                last_direction = wi;
                guide_->prefetch_update(state, frame, wi); // the ray below hides the miss
            }
            if (depth + 1 >= settings_.roulette_depth) {
                const float survive = std::min(0.95f, roulette_weight);
                if (rng.uniform() >= survive) {
                    break;
                }
                throughput /= survive;
            }
            ray = spawn(p, n, wi);
        }
        ++tally.paths;
        tally.dark_paths += radiance == Colour(0.0f);
        return radiance;
    }

  private:
    /// How far a ray's end is lifted off a surface: relative to the coordinates' size and the
    /// scene's, so that no unit is assumed.
    [[nodiscard]] float margin(const glm::vec3& p) const {
        const float magnitude = std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z)));
        return 2e-5f * (magnitude + extent_);
    }
    [[nodiscard]] Ray spawn(const glm::vec3& p, const glm::vec3& n, const glm::vec3& w) const {
        return {p + margin(p) * n, w};
    }
    /// Whether surface point p (normal n) sees light point q (normal m, facing p): both ends
    /// are lifted off their surfaces, so the shadow ray hits neither.
    [[nodiscard]] bool visible(const glm::vec3& p, const glm::vec3& n, const glm::vec3& q,
                               const glm::vec3& m) const {
        const glm::vec3 from = p + margin(p) * n;
        const glm::vec3 to = q + margin(q) * m;
        const glm::vec3 d = to - from;
        const float length = glm::length(d);
        return !bvh_.occluded({from, d / length}, length);
    }

    const Scene& scene_;
    const RenderSettings& settings_;
    Bvh bvh_;
    LightSampler lights_;
    Guide* guide_;
    bool guided_;
    float extent_ = 1.0f;
};

} // namespace

RenderResult render(const Scene& scene, const RenderSettings& settings) {
    if (scene.triangle_count() == 0) {
        throw std::invalid_argument("the scene has no triangles");
    }
    if (scene.width <= 0 || scene.height <= 0 || (settings.spp <= 0 && settings.seconds <= 0.0) ||
        settings.max_depth < 1 || settings.refresh_every < 1) {
        throw std::invalid_argument("render settings out of range");
    }
    const bool guided = settings.strategy.guide_fraction > 0.0f;
    const auto start = Clock::now();
    std::unique_ptr<Guide> guide;
    if (guided) {
        const std::size_t states =
            settings.states ? settings.states
                            : std::max<std::size_t>(256, std::size_t(scene.width) *
                                                             std::size_t(scene.height) / 16);
        guide = std::make_unique<Guide>(scene_states(scene, states), settings.guide);
    }
    const Tracer tracer(scene, settings, guide.get());
    const Lens camera(scene);
    const int threads = settings.threads > 0
                            ? settings.threads
                            : int(std::max(1u, std::thread::hardware_concurrency()));
    const std::size_t pixel_count = std::size_t(scene.width) * std::size_t(scene.height);
    std::vector<glm::dvec3> sum(pixel_count, glm::dvec3(0.0));
    std::vector<double> sum_luminance2(pixel_count, 0.0);
    constexpr int tile = 16;
    const int tiles_x = (scene.width + tile - 1) / tile;
    const int tiles = tiles_x * ((scene.height + tile - 1) / tile);
    const bool tty = isatty(2) != 0;

    RenderResult result;
    Tally total;
    double thread_seconds = 0.0;
    double total_refresh_seconds = 0.0;
    std::vector<std::vector<DeferredUpdate>> deferred(settings.deterministic ? tiles : 0);
    for (int pass = 0;; ++pass) {
        std::atomic<int> next_tile{0};
        std::vector<Tally> tallies(std::size_t(threads), Tally{});
        std::vector<double> busy(std::size_t(threads), 0.0);
        std::vector<double> refresh_seconds(std::size_t(threads), 0.0);
        std::vector<std::thread> workers;
        for (int t = 0; t < threads; ++t) {
            workers.emplace_back([&, t] {
                const auto thread_start = Clock::now();
                Tally& tally = tallies[std::size_t(t)];
                for (int k; (k = next_tile.fetch_add(1)) < tiles;) {
                    const int x0 = (k % tiles_x) * tile;
                    const int y0 = (k / tiles_x) * tile;
                    for (int y = y0; y < std::min(y0 + tile, scene.height); ++y) {
                        for (int x = x0; x < std::min(x0 + tile, scene.width); ++x) {
                            const std::size_t i =
                                std::size_t(y) * std::size_t(scene.width) + std::size_t(x);
                            Rng rng(
                                mix(settings.seed * 0x9E3779B97F4A7C15ull + std::uint64_t(pass)),
                                i);
                            const glm::vec2 jitter = rng.uniform2();
                            const Ray ray =
                                camera.ray(float(x) + jitter.x, float(y) + jitter.y, scene);
                            const bool timed = (i + std::size_t(pass)) % timing_stride == 0;
                            const Colour l = tracer.trace(
                                ray, rng, tally, timed,
                                settings.deterministic ? &deferred[std::size_t(k)] : nullptr);
                            tally.timed_paths += timed;
                            sum[i] += glm::dvec3(l);
                            sum_luminance2[i] += double(luminance(l)) * double(luminance(l));
                        }
                    }
                }
                busy[std::size_t(t)] = seconds_since(thread_start);
            });
        }
        for (std::thread& w : workers) {
            w.join();
        }
        workers.clear();
        if (guide && settings.deterministic) { // in tile order, whichever thread traced them
            const auto apply_start = Clock::now();
            for (std::vector<DeferredUpdate>& updates : deferred) {
                for (const DeferredUpdate& u : updates) {
                    guide->update(u.state, Frame::from_normal(u.normal), u.direction, u.target);
                }
                updates.clear();
            }
            const double spent = seconds_since(apply_start);
            busy[0] += spent;
            refresh_seconds[0] += spent;
        }
        if (guide && (pass + 1) % settings.refresh_every == 0) {
            // The snapshot takes in what the passes since the last refresh learned.
            const std::size_t states = guide->index().size();
            for (int t = 0; t < threads; ++t) {
                workers.emplace_back([&, t] {
                    const auto refresh_start = Clock::now();
                    guide->refresh_range(states * std::size_t(t) / std::size_t(threads),
                                         states * std::size_t(t + 1) / std::size_t(threads));
                    const double spent = seconds_since(refresh_start);
                    busy[std::size_t(t)] += spent;
                    refresh_seconds[std::size_t(t)] += spent;
                });
            }
            for (std::thread& w : workers) {
                w.join();
            }
        }
        for (int t = 0; t < threads; ++t) {
            total.add(tallies[std::size_t(t)]);
            thread_seconds += busy[std::size_t(t)];
            total_refresh_seconds += refresh_seconds[std::size_t(t)];
        }
        result.spp = pass + 1;
        result.seconds = seconds_since(start);

        const double nan = std::nan("");
        PassReport report{pass,
                          result.spp,
                          result.seconds,
                          nan,
                          nan,
                          nan,
                          double(total.vertices) / double(total.paths),
                          double(total.dark_paths) / double(total.paths),
                          0.0};
        if (total.timed_paths) { // the timed paths' share scaled up, plus every refresh
            const double guide_seconds =
                total.guide_seconds * double(total.paths) / double(total.timed_paths);
            report.guiding_share = (guide_seconds + total_refresh_seconds) / thread_seconds;
        }
        const bool done = settings.seconds > 0.0 ? result.seconds >= settings.seconds
                                                 : result.spp >= settings.spp;
        if (settings.reference || done) {
            result.image = Image(scene.width, scene.height);
            for (std::size_t i = 0; i < pixel_count; ++i) {
                result.image.pixels[i] = Colour(sum[i] / double(result.spp));
            }
            if (settings.reference) {
                const ErrorMetrics error = compare(result.image, *settings.reference);
                report.relmse = error.relmse;
                report.rmse = error.rmse;
                report.mape = error.mape;
            }
        }
        if (settings.on_pass) {
            settings.on_pass(report);
        }
        if (settings.progress && (tty || done)) {
            const double fraction = settings.seconds > 0.0 ? result.seconds / settings.seconds
                                                           : double(result.spp) / settings.spp;
            std::fprintf(stderr, "%s%-16s pass %4d  spp %5d  %6.1f s  ETA %5.1f s  %6.2f Mrays/s%s",
                         tty ? "\r" : "", settings.strategy.name.c_str(), pass + 1, result.spp,
                         result.seconds, std::max(0.0, result.seconds / fraction - result.seconds),
                         double(total.rays) / result.seconds * 1e-6, done ? "\n" : "");
        }
        result.last = report;
        if (done) {
            break;
        }
    }

    result.rays = total.rays;
    double mean = 0.0;
    double variance_of_mean = 0.0;
    const double n = result.spp;
    for (std::size_t i = 0; i < pixel_count; ++i) {
        const double m = luminance(Colour(sum[i] / n));
        mean += m;
        if (n > 1) {
            variance_of_mean += std::max(0.0, (sum_luminance2[i] / n - m * m) * n / (n - 1)) / n;
        }
    }
    result.mean_luminance = mean / double(pixel_count);
    result.mean_standard_error = std::sqrt(variance_of_mean) / double(pixel_count);
    if (guide) {
        result.states = guide->index().size();
        result.guide_bytes = guide->bytes_used();
        result.guide_statistics = guide->statistics();
        result.guide_valid = guide->validate();
    }
    return result;
}

} // namespace pt
