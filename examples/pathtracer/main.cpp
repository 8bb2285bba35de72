// rlpg-render: the reference path tracer's command line.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "image.hpp"
#include "lights.hpp"
#include "mitsuba.hpp"
#include "obj.hpp"
#include "render.hpp"
#include "scene.hpp"

namespace {

constexpr const char* usage = R"(usage: rlpg-render [options]

  --scene NAME|FILE     built-in scene: cornell, door, furnace, window (default door), a
                        Mitsuba 3 XML file, or an OBJ file with its MTL (Kd, map_Kd, Ke)
  --strategy NAME       bsdf, guided, guided-pure, nee, nee-guided, nee-guided-pure
                        (default nee-guided)
  --compare S1,S2,...   render each strategy for the same time or spp, print a table and
                        write a side-by-side PNG
  --spp N               samples per pixel (default 16)
  --time SECONDS        render for this long instead (per strategy when comparing)
  --threads N           worker threads (default: all cores)
  --width W --height H  override the scene's film
  --seed N              random seed (default 1)
  --rule sarsa|max      rlpg's update: expected SARSA (default) or the paper's max rule
  --states N            rlpg state points to start from (default 1024)
  --guide-memory MIB    rlpg's memory budget, within which it adds states where paths
                        arrive (default 16; 0: it keeps the states it starts from)
  --prior-visits X      rlpg's pseudo-visits of a row's mean in each entry (default 4)
  --patches N           direction patches per state: 32, 128 (default) or 512
  --lookup L            which state a point learns in: cell (default; its grid cell's,
                        rlpg::Lookup::by_cell) or exact (the nearest: Voronoi cells)
  --cell-size X         the lookup's grid cell, in state spacings (default 1)
  --placement P         state points: surfaces (default), box, hits (camera paths' hits)
  --learning-rate X     0: 1 / (1 + visits) (default); in (0, 1]: that constant
  --share X             the guide's share of a guided strategy's samples, where each state's
                        learning starts (default 0.75)
  --min-alpha X         roughness from which conductors are guided (default 0.05)
  --max-depth N         path vertices at most, -1 for no limit, as Mitsuba counts them
                        (1: emitters seen directly; default: the scene file's integrator's
                        max_depth, else 32)
  --roulette R          guided strategies' Russian roulette: guided (default; rlpg's weight
                        window on learned radiance, with splitting) or classic (throughput)
  --roulette-depth N    the classic roulette from this bounce on (default: the scene
                        file's rr_depth, else 3)
  --window-width X      the weight window's upper over lower edge (default 5)
  --max-split N         copies one splitting decision makes at most (default 4)
  --max-branches N      paths one camera sample may become by splitting, 1 to 64 (default 16)
  --train-spp N         first N passes learn but stay out of the image (spp counts the rest)
  --train-time S        passes that start within S seconds learn but stay out of the image
                        (the --time budget includes them)
  --freeze              the guide stops learning when training ends
  --light-paths N       after each learning pass, N paths from the area lights teach rlpg the
                        light they carry through glass and mirrors (default 0)
  --combine HOW         how passes add up: equal (default) or inverse-variance (iterations
                        of 2, 4, 8, ... passes weighted by their measured variance)
  --learn WHAT          under light sampling, what Q learns: mis-weighted (default) what
                        directions bring to the image beside the light samples (emission
                        times its MIS weight); unsampled: only what a vertex's light sample
                        cannot find; all: all arriving radiance
  --fixed-share         every state keeps the strategy's share (or --share), where by
                        default each learns its own within [0.1, 0.9] (rlpg::ShareSettings)
  --save-guide FILE     saves the guide after the render (rlpg's format, docs/design.md)
  --load-guide FILE     starts from a saved guide: its states, settings and table (refused
                        if it was learned on another scene)
  --any-guide           uses a --load-guide learned on another scene, with a warning
  --deterministic       the same image for any thread count (updates applied per pass)
  --refresh-every N     passes between refreshes of rlpg's sampling snapshot (default 1)
  --out PREFIX          writes PREFIX.exr and PREFIX.png (default out/SCENE-STRATEGY)
  --reference FILE      EXR or PFM to measure error against after every pass
  --csv FILE            per-pass statistics as CSV
  --strict              refuse a scene that loads with warnings
  --help                this text
)";

/// An option not given: the scene file's value applies, else the renderer's default.
constexpr int unset = std::numeric_limits<int>::min();

struct Options {
    std::string scene = "door";
    std::vector<std::string> strategies{"nee-guided"};
    bool compare = false;
    int spp = 16;
    double seconds = 0.0;
    int threads = 0;
    int width = 0;
    int height = 0;
    std::uint64_t seed = 1;
    std::string rule = "sarsa";
    std::size_t states = 0;
    double guide_memory = double(pt::default_guide_memory) / (1 << 20);
    float prior_visits = rlpg::GuideSettings{}.prior_visits;
    unsigned patches = 128;
    std::string lookup = "cell";
    float cell_size = pt::RenderSettings{}.guide.index.cell_size_factor;
    std::string placement = "surfaces";
    float learning_rate = 0.0f;
    float share = -1.0f; // the strategy's own
    float min_alpha = pt::RenderSettings{}.guide_min_alpha;
    int max_depth = unset;
    std::string roulette = "guided";
    int roulette_depth = unset;
    float window_width = rlpg::WeightWindowSettings{}.width;
    unsigned max_split = rlpg::WeightWindowSettings{}.max_split;
    int max_branches = pt::RenderSettings{}.max_branches;
    int train_spp = 0;
    int light_paths = 0;
    double train_seconds = 0.0;
    bool freeze = false;
    std::string combine = "equal";
    bool fixed_share = false;
    std::string save_guide;
    std::string load_guide;
    std::string learn = "mis-weighted";
    bool deterministic = false;
    bool strict = false;
    bool any_guide = false;
    int refresh_every = 1;
    std::string out;
    std::string reference;
    std::string csv;
};

std::vector<std::string> split(const std::string& list) {
    std::vector<std::string> parts;
    std::stringstream in(list);
    for (std::string part; std::getline(in, part, ',');) {
        if (!part.empty()) {
            parts.push_back(part);
        }
    }
    return parts;
}

template <class T>
T number(const std::string& option, const std::string& text) {
    std::istringstream in(text);
    T value{};
    // An unsigned stream read takes "-1" as its maximum: negative is out of range instead.
    const bool negative = std::is_unsigned_v<T> && text.find('-') != std::string::npos;
    if (negative || !(in >> value) || !in.eof()) {
        std::istringstream wide(text);
        long double any = 0;
        if (wide >> any && wide.eof()) { // a number, but not one of this option's type
            std::ostringstream range;
            range << option << " must be a" << (std::is_integral_v<T> ? "n integer" : " number")
                  << " from " << +std::numeric_limits<T>::lowest() << " to "
                  << +std::numeric_limits<T>::max() << ", not " << text;
            throw std::invalid_argument(range.str());
        }
        throw std::invalid_argument(option + " needs a number, not '" + text + "'");
    }
    return value;
}

/// Refuses a value not among `choices`: "--option must be a, b or c".
void one_of(const std::string& option, const std::string& value,
            const std::vector<std::string>& choices) {
    if (std::find(choices.begin(), choices.end(), value) != choices.end()) {
        return;
    }
    std::string list;
    for (std::size_t i = 0; i < choices.size(); ++i) {
        list += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
    }
    throw std::invalid_argument(option + " must be " + list);
}

/// Each option's range, named with the value given; throws std::invalid_argument.
void check(const Options& o) {
    // Each option's range, named with the value given.
    const auto require = [](bool in_range, const char* rule, auto value) {
        if (!in_range) {
            std::ostringstream message;
            message << rule << ", got " << value;
            throw std::invalid_argument(message.str());
        }
    };
    if (o.strategies.empty()) {
        throw std::invalid_argument("--compare needs at least one strategy");
    }
    for (const std::string& name : o.strategies) {
        (void)pt::parse_strategy(name); // before any renders
    }
    if (!o.out.empty() && std::filesystem::path(o.out).filename().empty()) {
        throw std::invalid_argument(
            "--out " + o.out + " names a folder: give a prefix in it, such as " + o.out + "render");
    }
    require(o.spp >= 1, "--spp must be at least 1", o.spp);
    require(o.seconds >= 0.0, "--time must be at least 0", o.seconds);
    require(o.threads >= 0, "--threads must be at least 0 (0: every core)", o.threads);
    require(o.width >= 0, "--width must not be negative (0: the scene's)", o.width);
    require(o.height >= 0, "--height must not be negative (0: the scene's)", o.height);
    require(o.max_depth == unset || o.max_depth >= 1 || o.max_depth == -1,
            "--max-depth must be -1 (no limit) or at least 1", o.max_depth);
    require(o.prior_visits >= 0.0f, "--prior-visits must be at least 0", o.prior_visits);
    require(o.refresh_every >= 1, "--refresh-every must be at least 1", o.refresh_every);
    require(o.learning_rate >= 0.0f && o.learning_rate <= 1.0f, "--learning-rate must be in [0, 1]",
            o.learning_rate);
    require(o.share == -1.0f || (o.share > 0.0f && o.share <= 1.0f), "--share must be in (0, 1]",
            o.share);
    require(o.min_alpha >= 0.0f, "--min-alpha must be at least 0", o.min_alpha);
    one_of("--rule", o.rule, {"sarsa", "max"});
    one_of("--placement", o.placement, {"surfaces", "box", "hits"});
    one_of("--lookup", o.lookup, {"exact", "cell"});
    one_of("--roulette", o.roulette, {"guided", "classic"});
    one_of("--learn", o.learn, {"all", "unsampled", "mis-weighted"});
    one_of("--combine", o.combine, {"equal", "inverse-variance"});
    require(o.cell_size > 0.0f && std::isfinite(o.cell_size), "--cell-size must be above 0",
            o.cell_size);
    require(o.guide_memory >= 0.0 && o.guide_memory <= 1 << 20,
            "--guide-memory must be in [0, 1048576] MiB", o.guide_memory);
    if (o.lookup == "exact" && o.guide_memory > 0.0) {
        throw std::invalid_argument("--lookup exact needs --guide-memory 0: the guide refines "
                                    "where the lookup by cell says paths arrived");
    }
    require(o.roulette_depth == unset || o.roulette_depth >= 1,
            "--roulette-depth must be at least 1", o.roulette_depth);
    require(o.train_spp >= 0, "--train-spp must be at least 0", o.train_spp);
    require(o.light_paths >= 0, "--light-paths must be at least 0", o.light_paths);
    require(o.train_seconds >= 0.0, "--train-time must be at least 0", o.train_seconds);
}

using Setter = std::function<void(const std::string& option, const std::string& value)>;

/// Each option that takes a value, and what it sets in `o`.
std::map<std::string, Setter> setters_of(Options& o) {
    const auto text = [](std::string& field) {
        return [&field](const std::string&, const std::string& v) { field = v; };
    };
    const auto numeric = [](auto& field) {
        return [&field](const std::string& option, const std::string& v) {
            field = number<std::decay_t<decltype(field)>>(option, v);
        };
    };
    return {
        {"--scene", text(o.scene)},
        {"--strategy", [&](const std::string&, const std::string& v) { o.strategies = {v}; }},
        {"--compare",
         [&](const std::string&, const std::string& v) {
             o.strategies = split(v);
             o.compare = true;
         }},
        {"--spp", numeric(o.spp)},
        {"--time", numeric(o.seconds)},
        {"--threads", numeric(o.threads)},
        {"--width", numeric(o.width)},
        {"--height", numeric(o.height)},
        {"--seed", numeric(o.seed)},
        {"--rule", text(o.rule)},
        {"--states", numeric(o.states)},
        {"--guide-memory", numeric(o.guide_memory)},
        {"--max-depth", numeric(o.max_depth)},
        {"--prior-visits", numeric(o.prior_visits)},
        {"--patches", numeric(o.patches)},
        {"--lookup", text(o.lookup)},
        {"--cell-size", numeric(o.cell_size)},
        {"--placement", text(o.placement)},
        {"--learning-rate", numeric(o.learning_rate)},
        {"--share", numeric(o.share)},
        {"--min-alpha", numeric(o.min_alpha)},
        {"--refresh-every", numeric(o.refresh_every)},
        {"--roulette", text(o.roulette)},
        {"--roulette-depth", numeric(o.roulette_depth)},
        {"--window-width", numeric(o.window_width)},
        {"--max-split", numeric(o.max_split)},
        {"--max-branches", numeric(o.max_branches)},
        {"--train-spp", numeric(o.train_spp)},
        {"--light-paths", numeric(o.light_paths)},
        {"--train-time", numeric(o.train_seconds)},
        {"--learn", text(o.learn)},
        {"--combine", text(o.combine)},
        {"--save-guide", text(o.save_guide)},
        {"--load-guide", text(o.load_guide)},
        {"--out", text(o.out)},
        {"--reference", text(o.reference)},
        {"--csv", text(o.csv)},
    };
}

Options parse(int argc, char** argv) {
    Options o;
    const std::map<std::string, Setter> setters = setters_of(o);
    const std::map<std::string, bool*> flags{{"--deterministic", &o.deterministic},
                                             {"--freeze", &o.freeze},
                                             {"--strict", &o.strict},
                                             {"--any-guide", &o.any_guide},
                                             {"--fixed-share", &o.fixed_share}};
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--help" || arg == "-h") {
            std::fputs(usage, stdout);
            std::exit(0);
        }
        if (const auto flag = flags.find(arg); flag != flags.end()) {
            *flag->second = true;
            continue;
        }
        const auto setter = setters.find(arg);
        if (setter == setters.end()) {
            throw std::invalid_argument("unknown option: " + arg);
        }
        if (i + 1 >= argc) {
            throw std::invalid_argument(arg + " needs a value");
        }
        setter->second(arg, argv[++i]);
    }
    check(o);
    return o;
}

pt::Scene load_scene(const Options& o) {
    pt::Scene scene;
    if (pt::file_exists(o.scene, true)) {
        const std::string extension = std::filesystem::path(o.scene).extension().string();
        if (extension == ".xml") {
            scene = pt::load_mitsuba(o.scene);
        } else if (extension == ".obj") {
            scene = pt::load_obj_scene(o.scene);
        } else {
            throw std::invalid_argument(o.scene +
                                        ": scene files are Mitsuba 3 XML (.xml) or OBJ (.obj)");
        }
    } else if (std::filesystem::path(o.scene).has_extension() ||
               o.scene.find('/') != std::string::npos) {
        throw std::invalid_argument(o.scene + ": no such scene file");
    } else {
        scene = pt::builtin_scene(o.scene);
    }
    scene.width = o.width ? o.width : scene.width;
    scene.height = o.height ? o.height : scene.height;
    // The light sampler keeps the emitters that send light: none means a black image.
    if (pt::LightSampler(scene).empty()) {
        const bool emitters =
            std::any_of(scene.materials.begin(), scene.materials.end(),
                        [](const pt::Material& m) { return m.emission != pt::Colour(0.0f); });
        scene.warnings.push_back(o.scene + " has " +
                                 (emitters ? "emitters of no area" : "no emitter") +
                                 ": the image will be black");
    }
    if (!scene.delta_lights.empty()) {
        for (const std::string& name : o.strategies) {
            if (!pt::parse_strategy(name).light_sampling) {
                scene.warnings.push_back(o.scene +
                                         " has point, spot or directional lights, "
                                         "which only light samples find: " +
                                         name + " renders without them");
            }
        }
    }
    for (const std::string& name : o.strategies) {
        if (!o.load_guide.empty() && !(pt::parse_strategy(name).share > 0.0f)) {
            scene.warnings.push_back("--load-guide " + o.load_guide + ": " + name +
                                     " does not guide, and renders without it");
        }
    }
    if (o.strict && !scene.warnings.empty()) {
        throw std::invalid_argument(scene.warnings.front() + " (--strict: a warning is an error; " +
                                    std::to_string(scene.warnings.size()) + " in all)");
    }
    for (const std::string& warning : scene.warnings) {
        std::fprintf(stderr, "rlpg-render: warning: %s\n", warning.c_str());
    }
    return scene;
}

void write_images(const pt::Image& image, const std::string& prefix) {
    const std::filesystem::path parent = std::filesystem::path(prefix).parent_path();
    if (!parent.empty()) {
        std::filesystem::create_directories(parent);
    }
    pt::save_hdr(image, prefix + ".exr");
    pt::save_png(image, prefix + ".png");
}

/// The reference image (--reference), checked against the film; empty without one.
pt::Image reference_of(const Options& o, const pt::Scene& scene) {
    if (o.reference.empty()) {
        return {};
    }
    pt::Image reference = pt::load_reference(o.reference);
    if (reference.width != scene.width || reference.height != scene.height) {
        throw std::invalid_argument(o.reference + " is " + std::to_string(reference.width) + "x" +
                                    std::to_string(reference.height) + " but the film is " +
                                    std::to_string(scene.width) + "x" +
                                    std::to_string(scene.height));
    }
    return reference;
}

/// The per-pass statistics file (--csv) with its header; not open without one.
std::ofstream csv_of(const Options& o) {
    std::ofstream csv;
    if (!o.csv.empty()) {
        csv.open(o.csv);
        if (!csv) {
            throw std::runtime_error("cannot write " + o.csv);
        }
        csv << "strategy,pass,spp,seconds,relmse,rmse,mape,mean_path_length,zero_fraction,"
               "upkeep_share,guide_bytes,training,branches_per_path,relmse_trimmed,mean_luminance,"
               "standard_error,reference_luminance,vertex_nanoseconds";
        for (int b = 0; b < pt::bounce_buckets; ++b) {
            csv << ",variance_bounces_" << b;
        }
        csv << ",variance_through_delta\n";
    }
    return csv;
}

/// One pass of strategy `name` as a CSV row.
void write_csv_row(std::ostream& csv, const std::string& name, const pt::PassReport& r) {
    csv << name << "," << r.pass << "," << r.spp << "," << r.seconds << "," << r.relmse << ","
        << r.rmse << "," << r.mape << "," << r.mean_path_length << "," << r.zero_fraction << ","
        << r.upkeep_share << "," << r.guide_bytes << "," << r.training << "," << r.branches_per_path
        << "," << r.relmse_trimmed << "," << r.mean_luminance << "," << r.standard_error << ","
        << r.reference_luminance << "," << r.vertex_nanoseconds;
    for (const double share : r.variance.by_bounces) {
        csv << "," << share;
    }
    csv << "," << r.variance.through_delta << "\n";
}

/// The render settings of strategy `name`: the options, else the scene file's, else the
/// renderer's defaults.
pt::RenderSettings settings_of(const Options& o, const pt::Scene& scene, const std::string& name) {
    pt::RenderSettings settings;
    settings.strategy = pt::parse_strategy(name);
    settings.spp = o.spp;
    settings.seconds = o.seconds;
    settings.threads = o.threads;
    settings.seed = o.seed;
    settings.states = o.states;
    const auto depth = [](int option, std::optional<int> file, int fallback) {
        return option == unset ? file.value_or(fallback)
               : option == -1  ? std::numeric_limits<int>::max()
                               : option;
    };
    settings.max_depth = depth(o.max_depth, scene.max_depth, settings.max_depth);
    settings.roulette_depth =
        depth(o.roulette_depth, scene.roulette_depth, settings.roulette_depth);
    settings.deterministic = o.deterministic;
    settings.refresh_every = o.refresh_every;
    settings.roulette = o.roulette == "classic" ? pt::Roulette::classic : pt::Roulette::guided;
    settings.window = {o.window_width, o.max_split};
    settings.max_branches = o.max_branches;
    settings.train_spp = o.train_spp;
    settings.light_paths = o.light_paths;
    settings.train_seconds = o.train_seconds;
    settings.freeze = o.freeze;
    settings.save_guide = o.save_guide;
    settings.load_guide = o.load_guide;
    settings.any_guide = o.any_guide;
    settings.combination =
        o.combine == "equal" ? pt::PassCombination::equal : pt::PassCombination::inverse_variance;
    settings.guide.learns = o.learn == "unsampled"      ? rlpg::LearnedRadiance::unsampled
                            : o.learn == "mis-weighted" ? rlpg::LearnedRadiance::mis_weighted
                                                        : rlpg::LearnedRadiance::all;
    settings.guide.prior_visits = o.prior_visits;
    settings.guide.learning_rate = o.learning_rate > 0.0f
                                       ? rlpg::LearningRate::fixed(o.learning_rate)
                                       : rlpg::LearningRate::harmonic();
    settings.patches = o.patches;
    settings.guide.index.lookup = o.lookup == "cell" ? rlpg::Lookup::by_cell : rlpg::Lookup::exact;
    settings.guide.index.cell_size_factor = o.cell_size;
    settings.guide.refinement.memory_budget = std::size_t(o.guide_memory * (1 << 20));
    settings.placement = o.placement == "box"    ? pt::StatePlacement::box
                         : o.placement == "hits" ? pt::StatePlacement::hit_points
                                                 : pt::StatePlacement::surfaces;
    settings.guide_min_alpha = o.min_alpha;
    if (o.share > 0.0f && settings.strategy.share > 0.0f) {
        settings.strategy.share = o.share;
    }
    settings.learns_share = !o.fixed_share;
    settings.guide.rule =
        o.rule == "max" ? rlpg::UpdateRule::max : rlpg::UpdateRule::expected_sarsa;
    settings.progress = true;
    return settings;
}

/// A render's summary: speed, paths, the guide, the error against the reference.
void print_result(const Options& o, const std::string& name, const pt::RenderResult& result,
                  double relmse, const std::string& prefix) {
    std::printf(
        "%s: %d spp in %.2f s, %.2f Mrays/s, zero-contribution paths %.1f%%, "
        "mean path length %.2f, %.0f ns per path vertex, guide upkeep %.1f%% of thread time",
        name.c_str(), result.spp, result.seconds, double(result.rays) / result.seconds * 1e-6,
        100.0 * result.last.zero_fraction, result.last.mean_path_length,
        result.last.vertex_nanoseconds, 100.0 * result.last.upkeep_share);
    if (result.states) {
        const rlpg::GuideStatistics& g = result.guide_statistics;
        std::printf(", states %zu of %zu visited, %.1f MiB, lookup cache %zu %s, %llu "
                    "lookups by the tree",
                    g.visited_states, result.states, double(result.guide_bytes) / (1 << 20),
                    g.cached_cells, o.lookup == "cell" ? "answers" : "cells",
                    static_cast<unsigned long long>(g.tree_queries));
        if (g.cache_too_small()) {
            std::printf(" (warning: the lookup cache is too small for this scene)");
        }
    }
    if (!o.reference.empty()) {
        std::printf(", relMSE %.5f (without the worst 0.1%% of pixels %.5f), RMSE %.5f, "
                    "MAPE %.4f",
                    relmse, result.last.relmse_trimmed, result.last.rmse, result.last.mape);
    }
    if (result.training_passes) {
        std::printf(", %d training passes", result.training_passes);
    }
    const pt::BounceShares& shares = result.last.variance.by_bounces;
    if (std::all_of(shares.begin(), shares.end(), [](double v) { return std::isfinite(v); })) {
        std::printf("\n  variance by bounces before light: 0: %.1f%%, 1: %.1f%%, 2: %.1f%%, "
                    "3+: %.1f%%; through a delta lobe (no light sample finds it): %.1f%%;",
                    100 * shares[0], 100 * shares[1], 100 * shares[2], 100 * shares[3],
                    100 * result.last.variance.through_delta);
    } else {
        std::printf("\n  variance by bounces before light: none measured (it needs 2 spp "
                    "and light found);");
    }
    std::printf(" %.2f paths per camera sample", result.last.branches_per_path);
    std::printf("\n  wrote %s.exr and %s.png\n", prefix.c_str(), prefix.c_str());
}

struct Row {
    std::string strategy;
    pt::RenderResult result;
    double relmse;
};

/// --compare's table of error, time and efficiency, and its side-by-side image.
void print_comparison(const Options& o, const pt::Scene& scene, const std::vector<Row>& rows) {
    std::printf("\n%-16s %8s %8s %10s %10s %9s\n", "strategy", "time s", "spp", "relMSE",
                "efficiency", "speed-up");
    const Row& base = rows.front();
    for (const Row& row : rows) {
        // Efficiency 1 / (error x time); the speed-up is relative to the first strategy.
        const double efficiency = 1.0 / (row.relmse * row.result.seconds);
        const double base_efficiency = 1.0 / (base.relmse * base.result.seconds);
        std::printf("%-16s %8.2f %8d %10.5f %10.2f %8.2fx\n", row.strategy.c_str(),
                    row.result.seconds, row.result.spp, row.relmse, efficiency,
                    efficiency / base_efficiency);
    }
    std::vector<pt::Image> images;
    for (const Row& row : rows) {
        images.push_back(row.result.image);
    }
    const std::string prefix =
        o.out.empty() ? "out/" + scene.name + "-compare" : o.out + "-compare";
    write_images(pt::side_by_side(images), prefix);
    std::printf("side by side (%s): %s.png\n",
                o.strategies.size() > 1 ? "left to right as listed" : "one", prefix.c_str());
    if (o.reference.empty()) {
        std::printf("(no --reference: relMSE and speed-up need one)\n");
    }
}

int run(int argc, char** argv) {
    const Options o = parse(argc, argv);
    const pt::Scene scene = load_scene(o);
    const pt::Image reference = reference_of(o, scene);
    std::ofstream csv = csv_of(o);
    std::vector<Row> rows;
    for (const std::string& name : o.strategies) {
        pt::RenderSettings settings = settings_of(o, scene, name);
        settings.reference = o.reference.empty() ? nullptr : &reference;
        settings.on_pass = [&](const pt::PassReport& r) {
            if (csv) {
                write_csv_row(csv, name, r);
            }
        };
        pt::RenderResult result = pt::render(scene, settings);
        const std::string prefix = o.out.empty() ? "out/" + scene.name + "-" + name
                                                 : (o.compare ? o.out + "-" + name : o.out);
        write_images(result.image, prefix);
        const double relmse =
            o.reference.empty() ? std::nan("") : pt::compare(result.image, reference).relmse;
        print_result(o, name, result, relmse, prefix);
        rows.push_back({name, std::move(result), relmse});
    }
    if (o.compare) {
        print_comparison(o, scene, rows);
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rlpg-render: %s\n", e.what());
        return 1;
    }
}
