#pragma once
// The renderer: progressive passes of one sample per pixel over tiles on all threads, with
// rlpg learning from every path of every thread and refreshed between passes.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <rlpg/guide.hpp>
#include <rlpg/path_learner.hpp>
#include <rlpg/roulette.hpp>

#include "image.hpp"
#include "scene.hpp"

namespace pt {

/// How a path picks its next direction and whether it samples lights.
struct Strategy {
    std::string name;
    bool light_sampling = false;
    /// Probability of sampling the guide rather than the BSDF (one-sample MIS of the two);
    /// 0 never uses the guide, 1 is the paper's pure guided sampling.
    float share = 0.0f;
};

/// bsdf, guided, guided-pure, nee, nee-guided, nee-guided-pure. Throws std::invalid_argument.
[[nodiscard]] Strategy parse_strategy(const std::string& name);
[[nodiscard]] const std::vector<std::string>& strategy_names();

/// The roughness rule: the guide samples and learns on diffuse surfaces, on plastics (their
/// diffuse base; the BSDF samples their coat) and on conductors at least as rough as
/// min_alpha. A smoother lobe is narrower than most of the directions the guide proposes (it
/// samples Q, not Q times the BSDF), so its samples would mostly be wasted; such vertices, and
/// glass, pass the learning on to the next guided vertex instead.
[[nodiscard]] inline bool guidable(const Material& m, float min_alpha) {
    return m.kind == BsdfKind::diffuse || plastic(m.kind) ||
           (m.kind == BsdfKind::conductor && m.alpha >= min_alpha);
}

/// Paths are told apart by how many bounces they took before reaching light: 0 (emission
/// seen directly), 1, 2, and 3 or more.
constexpr int bounce_buckets = 4;
using BounceShares = std::array<double, bounce_buckets>;

/// One camera sample's estimate, the luminance of what came in after each bucket's number of
/// bounces, and of what came in along a direction a delta lobe drew (past glass or a mirror,
/// where no light sample finds it).
struct PathRadiance {
    Colour radiance{0.0f};
    std::array<float, bounce_buckets> by_bounces{};
    float through_delta = 0.0f;
};

/// Of the image's variance (per-pixel sample variance weighted as relMSE weighs a pixel,
/// 1 / (R^2 + 0.01), R the reference or else the pixel's mean), the share each number of
/// bounces before light brings (see bounce_buckets), and the share of the light reached along
/// a delta lobe's direction. NaN before two passes.
struct VarianceShares {
    BounceShares by_bounces;
    double through_delta;
};

struct PassReport {
    int pass;
    int spp;
    double seconds;
    double relmse; ///< NaN without a reference, as are rmse, mape and relmse_trimmed
    double rmse;
    double mape;
    double relmse_trimmed; ///< see ErrorMetrics
    /// The image's mean luminance, the standard error of that mean (from per-pixel sample
    /// variance; 0 after one pass), and the reference's mean luminance (NaN without one): an
    /// unbiased image lies within a few standard errors of the reference.
    double mean_luminance;
    double standard_error;
    double reference_luminance;
    double mean_path_length;
    double zero_fraction; ///< of paths that brought no light
    /// Of thread time, what the guide took between passes: refresh, refinement and (when
    /// deterministic) the pass's updates. What guiding adds to a vertex is measured against
    /// `nee` (docs/benchmarks.md): a clock read costs more than most rlpg calls it would time.
    double upkeep_share;
    std::size_t guide_bytes;  ///< the guide's memory, 0 unguided
    bool training;            ///< a training pass: learns, stays out of the image
    double branches_per_path; ///< with the copies splitting made, per camera sample
    VarianceShares variance;
    /// Thread CPU time (tracing, learning and refreshing) per path vertex so far, in
    /// nanoseconds: what a vertex costs, whatever the path lengths and other jobs.
    double vertex_nanoseconds;
};

enum class StatePlacement { surfaces, box, hit_points };

/// Russian roulette: `classic` on the throughput alone (the unguided strategies always play
/// it); `guided` through rlpg::WeightWindow on what Q expects the path to bring against its
/// pixel's estimate, roulette below the window and splitting above it, never killing more
/// often than classic would.
enum class Roulette { classic, guided };

/// How the image's passes add up: `equal`, each the same; `inverse_variance`, in iterations
/// of doubling length weighted by the inverse of their measured variance, so that passes
/// rendered before the guide has learned count less (see IterationCombiner in render.cpp).
enum class PassCombination { equal, inverse_variance };

/// The largest film render() takes, 2^25 pixels (8192 x 4096, four times 4K UHD): its
/// buffers take about 150 bytes a pixel (sums and squares per pixel and per bounce count, the
/// pixel estimate, the image), 5 GB at the limit.
constexpr std::size_t max_film_pixels = std::size_t(1) << 25;

/// Copies of one camera sample at most, the setting's upper limit.
constexpr int max_branches_limit = 64;

/// The renderer's default start and budget for the guide (RenderSettings::states, guide).
constexpr std::size_t default_states = 1024;
constexpr std::size_t default_guide_memory = std::size_t(16) << 20;

struct RenderSettings {
    Strategy strategy = parse_strategy("nee");
    int spp = 16;         ///< passes to render, when seconds is 0
    double seconds = 0.0; ///< if > 0: render passes until this much time has passed
    int threads = 0;      ///< 0: every core
    std::uint64_t seed = 1;
    int max_depth = 32;     ///< vertices after the camera at most
    int roulette_depth = 3; ///< the classic Russian roulette from this bounce on
    Roulette roulette = Roulette::guided;
    rlpg::WeightWindowSettings window{};
    /// Paths one camera sample may become through splitting, itself included: the path
    /// budget, in [1, max_branches_limit].
    int max_branches = 16;
    /// Training: the first train_spp passes, or the passes that start within train_seconds,
    /// learn but stay out of the image (the spp count and time budget include them: spp
    /// counts image passes, seconds all of them). freeze: learning stops when training ends.
    int train_spp = 0;
    double train_seconds = 0.0;
    bool freeze = false;
    /// Paths traced from the area lights after each learning pass, on one thread, that teach
    /// the guide the light they carry through glass and mirrors (rlpg::LightPathLearner).
    int light_paths = 0;
    PassCombination combination = PassCombination::equal;
    /// rlpg state points to start from; 0: default_states. The guide adds states where paths
    /// arrive, within guide.refinement.memory_budget, after passes 1, 2, 4, 8, ...: a film of
    /// any size starts from as many states, which learn fast, and refines where visits are.
    std::size_t states = 0;
    /// The library's defaults but two: under light sampling Q learns what directions bring
    /// to the image beside the light samples (rlpg::LearnedRadiance::mis_weighted), which
    /// the report's notes measured better (git show a43e4e9:docs/results-notes.md) under nee-guided
    /// than `unsampled` and `all`; and a point finds its state by its grid cell
    /// (rlpg::Lookup::by_cell), which learns as well as the exact lookup at equal spp and costs
    /// less (docs/results.md).
    rlpg::GuideSettings guide = [] {
        rlpg::GuideSettings g;
        g.learns = rlpg::LearnedRadiance::mis_weighted;
        g.index.lookup = rlpg::Lookup::by_cell;
        g.refinement.memory_budget = default_guide_memory;
        return g;
    }();
    /// Each state learns its share of a mixture strategy's samples, starting from the
    /// strategy's (rlpg::ShareSettings; guide.share's bounds and rate apply); false
    /// keeps the strategy's everywhere. A strategy that samples the guide alone keeps it.
    bool learns_share = true;
    float guide_min_alpha = 0.05f; ///< see guidable()
    unsigned patches = 128;        ///< direction patches per state: 32, 128 or 512
    StatePlacement placement = StatePlacement::surfaces;
    /// Bitwise-reproducible images whatever the thread count: updates wait until the end of
    /// each pass and are applied in tile order (the table would otherwise depend on the order
    /// in which threads' updates land). With one thread a render is reproducible either way.
    bool deterministic = false;
    /// Passes between refreshes of the guide's sampling snapshot (1: after every pass).
    int refresh_every = 1;
    /// A guide saved by an earlier render (Guide::save) to start from instead of an empty
    /// one: its states, settings and table replace those above. Empty: none.
    std::string load_guide;
    /// Use a loaded guide whose scene fingerprint is another scene's, with a warning, rather
    /// than refuse it.
    bool any_guide = false;
    /// Where to save the guide after the last pass. Empty: nowhere.
    std::string save_guide;
    bool progress = false; ///< a progress line on stderr
    const Image* reference = nullptr;
    std::function<void(const PassReport&)> on_pass;
};

struct RenderResult {
    Image image;
    int spp = 0;
    double seconds = 0.0;
    std::uint64_t rays = 0;
    PassReport last{};
    /// Mean luminance over the image and its standard error, from per-pixel sample variance.
    double mean_luminance = 0.0;
    double mean_standard_error = 0.0;
    int training_passes = 0;
    std::size_t states = 0;
    std::size_t guide_bytes = 0;
    rlpg::GuideStatistics guide_statistics{};
    bool guide_valid = true; ///< Guide::validate() after the last pass
};

/// Throws std::invalid_argument for bad settings, a film above max_film_pixels or a scene
/// without triangles, and std::runtime_error for a guide file that cannot be read or written,
/// a thread that cannot start, or memory that cannot be allocated.
[[nodiscard]] RenderResult render(const Scene& scene, const RenderSettings& settings);

} // namespace pt
