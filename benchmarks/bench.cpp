// rlpg-bench: throughput of lookup, sampling, the direction map, updates and a whole guided
// vertex, each beside its baseline measured in the same binary and run (for the cold vertex,
// the memory's latency).
//
// Queries come from points on the states' surfaces, in random order (the worst case) or
// sorted along a Morton curve (coherent, as neighbouring pixels' paths are).
#include <rlpg/rlpg.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace {

constexpr float pi = 3.14159265358979f;

/// The inside of a unit box: six walls, twelve triangles, facing inwards.
const std::vector<glm::vec3> box_vertices{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                          {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
const std::vector<std::uint32_t> box_indices{0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1,
                                             2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3};

std::vector<rlpg::StatePoint> box_states(std::size_t count, bool with_normals) {
    auto states = rlpg::points_on_mesh(box_vertices, box_indices, count);
    if (!with_normals) {
        for (auto& s : states) {
            s.normal = glm::vec3(0.0f);
        }
    }
    return states;
}

struct Query {
    glm::vec3 position;
    glm::vec3 normal;
};

/// Points on the box's surfaces (with their normals), in random or Morton order.
std::vector<Query> surface_queries(std::size_t count, bool coherent) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    auto on_surface =
        rlpg::points_on_mesh(box_vertices, box_indices, count, rlpg::Sequence::halton);
    if (coherent) {
        on_surface = rlpg::in_morton_order(std::move(on_surface));
    }
    std::vector<Query> queries;
    for (const auto& p : on_surface) {
        queries.push_back({p.position, p.normal});
    }
    if (!coherent) {
        std::shuffle(queries.begin(), queries.end(), rng);
    }
    return queries;
}

constexpr std::size_t query_count = 1 << 16;

/// Shared per-size fixtures, built once.
template <class T, class Make>
const T& cached(std::size_t key, Make&& make) {
    static std::mutex mutex;
    static std::map<std::size_t, std::unique_ptr<T>> store;
    std::lock_guard<std::mutex> lock(mutex);
    auto& slot = store[key];
    if (!slot) {
        slot = std::make_unique<T>(make());
    }
    return *slot;
}

/// Fills the lookup cache in an order of its own: measuring in the order the cells were built
/// would replay their allocation order and flatter the cache.
void warm_up(const rlpg::StateIndex& index, bool normals) {
    auto queries = surface_queries(query_count, false);
    std::shuffle(queries.begin(), queries.end(), std::mt19937(99));
    for (const Query& q : queries) {
        benchmark::DoNotOptimize(index.nearest(q.position, normals ? q.normal : glm::vec3(0.0f)));
    }
}

rlpg::StateIndexSettings with_lookup(rlpg::Lookup lookup) {
    rlpg::StateIndexSettings settings;
    settings.lookup = lookup;
    return settings;
}

const rlpg::StateIndex& index_for(std::size_t states, bool normals,
                                  rlpg::Lookup lookup = rlpg::Lookup::exact) {
    const std::size_t by_cell = lookup == rlpg::Lookup::by_cell;
    return cached<rlpg::StateIndex>(states * 4 + by_cell * 2 + normals, [&] {
        rlpg::StateIndex index(box_states(states, normals), with_lookup(lookup));
        warm_up(index, normals);
        return index;
    });
}

const std::vector<Query>& queries_for(bool coherent) {
    return cached<std::vector<Query>>(coherent,
                                      [&] { return surface_queries(query_count, coherent); });
}

/// Every benchmark's iteration is one item: report items/s and the time per item (in seconds,
/// which the console shows with an SI prefix: 15.7n is 15.7 ns).
void set_rate(benchmark::State& state) {
    state.SetItemsProcessed(state.iterations());
    state.counters["time_per_item"] = benchmark::Counter(
        double(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// ---- lookup ---------------------------------------------------------------------------------

/// Looks up 4 x `states` random points on the box's surfaces.
void visit_box(const rlpg::Guide<>& guide, std::size_t states) {
    for (const Query& q : surface_queries(4 * states, false)) {
        benchmark::DoNotOptimize(rlpg::states(guide).lookup(q.position, q.normal));
    }
}

/// A guide of `states / 2` states on the box under a budget of `states`, where the lookups of
/// 4 x states surface queries landed and every row took updates enough to split.
rlpg::Guide<> busy_guide(std::size_t states) {
    rlpg::GuideSettings settings;
    settings.index = with_lookup(rlpg::Lookup::by_cell);
    settings.refinement.memory_budget = rlpg::Guide<>::bytes_for(states, settings);
    rlpg::Guide<> guide(rlpg::in_morton_order(box_states(states / 2, true)), settings);
    visit_box(guide, states);
    // Each row's updates well above split_factor x sqrt(all updates).
    const auto visits = std::uint32_t(32.0 * double(states) / 128.0);
    for (std::size_t s = 0; s < rlpg::states(guide).index().size(); ++s) {
        for (unsigned k = 0; k < 128; ++k) {
            rlpg::states(guide).table().store(s, k, 1.0f, visits);
        }
    }
    return guide;
}

enum class LookupPath { cached, tree, by_cell };

template <LookupPath Path>
void Lookup(benchmark::State& state) {
    const auto states = std::size_t(state.range(0));
    const bool normals = state.range(1) != 0;
    const bool coherent = state.range(2) != 0;
    const auto& index = index_for(
        states, normals, Path == LookupPath::by_cell ? rlpg::Lookup::by_cell : rlpg::Lookup::exact);
    const auto& queries = queries_for(coherent);
    std::size_t i = 0;
    for (auto _ : state) {
        const Query& q = queries[i++ & (query_count - 1)];
        const glm::vec3 n = normals ? q.normal : glm::vec3(0.0f);
        benchmark::DoNotOptimize(Path == LookupPath::tree ? index.nearest_uncached(q.position, n)
                                                          : index.nearest(q.position, n));
    }
    set_rate(state);
}

/// Lookup::by_cell in the index of a busy_guide() refined once and visited again: its cells
/// sized by the answers the lookups asked for, not by the states' spacing.
void LookupRefined(benchmark::State& state) {
    const auto states = std::size_t(state.range(0));
    const bool coherent = state.range(1) != 0;
    const auto& guide = cached<rlpg::Guide<>>(states, [&] {
        rlpg::Guide<> refined = busy_guide(states);
        (void)refined.refine();
        visit_box(refined, states);
        return refined;
    });
    const auto& queries = queries_for(coherent);
    std::size_t i = 0;
    for (auto _ : state) {
        const Query& q = queries[i++ & (query_count - 1)];
        benchmark::DoNotOptimize(rlpg::states(guide).lookup(q.position, q.normal));
    }
    state.counters["states"] = double(rlpg::states(guide).index().size());
    state.counters["tree_share"] = double(rlpg::states(guide).index().tree_queries()) /
                                   double(4 * states + state.iterations());
    set_rate(state);
}

/// One Guide::refine() of a busy_guide(), per state it ends with: the plan, the new index,
/// the rows copied, every snapshot rebuilt.
void Refine(benchmark::State& state) {
    const auto states = std::size_t(state.range(0));
    std::size_t ended = 0;
    for (auto _ : state) {
        state.PauseTiming();
        rlpg::Guide<> guide = busy_guide(states);
        state.ResumeTiming();
        benchmark::DoNotOptimize(guide.refine());
        ended = rlpg::states(guide).index().size();
    }
    state.counters["states"] = double(ended);
    state.counters["time_per_state"] =
        benchmark::Counter(double(state.iterations()) * double(ended),
                           benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void LookupBruteForce(benchmark::State& state) {
    const auto states = box_states(std::size_t(state.range(0)), true);
    const auto& queries = queries_for(false);
    std::size_t i = 0;
    for (auto _ : state) {
        const Query& q = queries[i++ & (query_count - 1)];
        float best = 1e30f;
        std::uint32_t id = 0;
        for (std::uint32_t s = 0; s < states.size(); ++s) {
            const glm::vec3 d = states[s].position - q.position;
            const float d2 = glm::dot(d, d);
            if (d2 < best && glm::dot(states[s].normal, q.normal) >= 0.5f) {
                best = d2;
                id = s;
            }
        }
        benchmark::DoNotOptimize(id);
    }
    set_rate(state);
}

/// The lower bound: a hashed uniform grid returning one state per cell, not exact.
void LookupHashGrid(benchmark::State& state) {
    const auto states = box_states(std::size_t(state.range(0)), false);
    const float cell = 1.0f / std::sqrt(float(states.size()) / 6.0f);
    std::unordered_map<std::uint64_t, std::uint32_t> grid;
    const auto key = [&](const glm::vec3& p) {
        const auto x = std::uint64_t(p.x / cell), y = std::uint64_t(p.y / cell),
                   z = std::uint64_t(p.z / cell);
        return x << 42 | y << 21 | z;
    };
    for (std::uint32_t s = 0; s < states.size(); ++s) {
        grid.emplace(key(states[s].position), s);
    }
    const bool coherent = state.range(1) != 0;
    const auto& queries = queries_for(coherent);
    std::size_t i = 0;
    for (auto _ : state) {
        const auto found = grid.find(key(queries[i++ & (query_count - 1)].position));
        benchmark::DoNotOptimize(found == grid.end() ? 0u : found->second);
    }
    set_rate(state);
}

// ---- sampling -------------------------------------------------------------------------------

template <unsigned N>
std::vector<float> random_row(unsigned seed) {
    std::mt19937 rng(seed);
    std::exponential_distribution<float> e(1.0f);
    std::vector<float> row(N);
    for (float& w : row) {
        w = e(rng);
    }
    return row;
}

/// Vose's alias table: the O(1) sampling baseline.
template <unsigned N>
struct AliasTable {
    float threshold[N];
    std::uint32_t alias[N];
    explicit AliasTable(const float* w) {
        double total = 0.0;
        for (unsigned k = 0; k < N; ++k) {
            total += w[k];
        }
        std::vector<double> scaled(N);
        std::vector<unsigned> small, large;
        for (unsigned k = 0; k < N; ++k) {
            scaled[k] = w[k] * N / total;
            (scaled[k] < 1.0 ? small : large).push_back(k);
        }
        while (!small.empty() && !large.empty()) {
            const unsigned s = small.back();
            const unsigned l = large.back();
            small.pop_back();
            threshold[s] = float(scaled[s]);
            alias[s] = l;
            scaled[l] -= 1.0 - scaled[s];
            if (scaled[l] < 1.0) {
                large.pop_back();
                small.push_back(l);
            }
        }
        for (const unsigned k : small) {
            threshold[k] = 1.0f;
            alias[k] = k;
        }
        for (const unsigned k : large) {
            threshold[k] = 1.0f;
            alias[k] = k;
        }
    }
    [[nodiscard]] unsigned sample(float u) const {
        const float scaled = u * N;
        const auto k = std::min(unsigned(scaled), N - 1);
        return scaled - float(k) < threshold[k] ? k : alias[k];
    }
};

/// Many rows, so that a sampled row is cold as in rendering, or one hot row.
constexpr unsigned row_count = 4096;

template <unsigned N>
void CdfBuild(benchmark::State& state) {
    const auto row = random_row<N>(1);
    rlpg::Cdf<N> cdf;
    for (auto _ : state) {
        benchmark::DoNotOptimize(cdf.build(row.data(), 0.1f));
        benchmark::ClobberMemory();
    }
    set_rate(state);
}

template <unsigned N>
void AliasBuild(benchmark::State& state) {
    const auto row = random_row<N>(1);
    for (auto _ : state) {
        AliasTable<N> table(row.data());
        benchmark::DoNotOptimize(table);
    }
    set_rate(state);
}

template <unsigned N>
const std::vector<rlpg::Cdf<N>>& cdf_rows() {
    static const auto rows = [] {
        std::vector<rlpg::Cdf<N>> r(row_count);
        for (unsigned i = 0; i < row_count; ++i) {
            r[i].build(random_row<N>(i).data(), 0.1f);
        }
        return r;
    }();
    return rows;
}

template <unsigned N>
const std::vector<AliasTable<N>>& alias_rows() {
    static const auto rows = [] {
        std::vector<AliasTable<N>> r;
        for (unsigned i = 0; i < row_count; ++i) {
            r.emplace_back(random_row<N>(i).data());
        }
        return r;
    }();
    return rows;
}

/// Applies `query` to one hot row or, cold, to a row drawn at random from `rows`.
template <class Rows, class Query>
void query_rows(benchmark::State& state, const Rows& rows, Query&& query) {
    std::mt19937 rng(3);
    const bool cold = state.range(0) != 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(query(rows[cold ? rng() % row_count : 0], rng));
    }
    set_rate(state);
}

float uniform_of(std::mt19937& rng) {
    return float(rng() >> 8) * 0x1.0p-24f;
}

template <unsigned N>
void CdfSample(benchmark::State& state) {
    query_rows(state, cdf_rows<N>(), [](const rlpg::Cdf<N>& cdf, std::mt19937& rng) {
        return cdf.sample(uniform_of(rng));
    });
}

template <unsigned N>
void AliasSample(benchmark::State& state) {
    query_rows(state, alias_rows<N>(), [](const AliasTable<N>& table, std::mt19937& rng) {
        return table.sample(uniform_of(rng));
    });
}

template <unsigned N>
void CdfPdf(benchmark::State& state) {
    query_rows(state, cdf_rows<N>(), [](const rlpg::Cdf<N>& cdf, std::mt19937& rng) {
        return cdf.probability(rng() % N);
    });
}

// ---- direction map --------------------------------------------------------------------------

void DirectionToPatch(benchmark::State& state) {
    // More directions than a branch predictor learns: over 4096 of them the branches of a
    // half-plane test were predicted, which no renderer's directions are.
    constexpr std::size_t count = std::size_t(1) << 16;
    std::vector<glm::vec3> dirs(count);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (auto& d : dirs) {
        const float z = u(rng), phi = 2 * pi * u(rng), r = std::sqrt(1 - z * z);
        d = {r * std::cos(phi), r * std::sin(phi), z};
    }
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(rlpg::DefaultPatches::index(dirs[i++ & (count - 1)]));
    }
    set_rate(state);
}

void PatchToDirection(benchmark::State& state) {
    std::mt19937 rng(5);
    for (auto _ : state) {
        const unsigned patch = rng() & 127;
        const glm::vec2 u(uniform_of(rng), uniform_of(rng));
        benchmark::DoNotOptimize(rlpg::DefaultPatches::direction(patch, u));
    }
    set_rate(state);
}

// ---- update ---------------------------------------------------------------------------------

constexpr std::size_t table_states = 100000;

rlpg::QTable<128>& shared_table() {
    static rlpg::QTable<128> table(table_states);
    return table;
}

/// range(0): 0 random rows over a 100k-state table, 1 one row per thread, 2 the same row for all.
void Update(benchmark::State& state) {
    auto& table = shared_table();
    std::mt19937 rng(unsigned(11 + state.thread_index()));
    const int mode = int(state.range(0));
    const std::size_t own_row = std::size_t(state.thread_index()) * 64 + 1;
    for (auto _ : state) {
        const std::size_t row = mode == 0 ? rng() % table_states : (mode == 1 ? own_row : 0);
        benchmark::DoNotOptimize(
            table.update(row, rng() & 127, float(rng() & 1023), rlpg::LearningRate::harmonic()));
    }
    set_rate(state);
}

/// The lower bound: the same arithmetic on a plain array, no atomics (single thread only).
void UpdatePlain(benchmark::State& state) {
    struct Entry {
        float q;
        std::uint32_t n;
    };
    static std::vector<Entry> plain(table_states * 128);
    std::mt19937 rng(11);
    const bool random_rows = state.range(0) == 0;
    for (auto _ : state) {
        const std::size_t row = random_rows ? rng() % table_states : 1;
        Entry& e = plain[row * 128 + (rng() & 127)];
        const float target = float(rng() & 1023);
        e.q += (target - e.q) / (1.0f + float(e.n));
        e.n += e.n != ~0u;
        benchmark::DoNotOptimize(e);
    }
    set_rate(state);
}

// ---- the whole guided vertex ----------------------------------------------------------------

/// The machine's floor under a cold vertex: one load that waits on the one before, over a
/// working set of range(0) MiB, one pointer a cache line in a random cycle. At 1e5 states the
/// snapshots take 32 MiB and the table 100 MiB; the shared machine's latency at those sizes
/// moves from day to day, so each run measures its own.
void DependentLoad(benchmark::State& state) {
    const std::size_t lines = std::size_t(state.range(0)) << 20 >> 6;
    std::vector<std::uint32_t> order(lines);
    std::iota(order.begin(), order.end(), 0u);
    std::shuffle(order.begin() + 1, order.end(), std::mt19937(31));
    constexpr std::size_t stride = 64 / sizeof(std::uint32_t);
    std::vector<std::uint32_t> next(lines * stride);
    for (std::size_t i = 0; i < lines; ++i) {
        next[order[i] * stride] = order[(i + 1) % lines] * std::uint32_t(stride);
    }
    std::uint32_t at = 0;
    for (auto _ : state) {
        at = next[at];
        benchmark::DoNotOptimize(at);
    }
    set_rate(state);
}

/// The other floor: loads that wait on nothing, one cache line each at a hashed place in
/// range(0) MiB, as many in flight as the core allows: what the lines a vertex touches would
/// cost if none of their addresses waited on another load.
void IndependentLoads(benchmark::State& state) {
    const std::size_t lines = std::size_t(state.range(0)) << 20 >> 6; // a power of two
    constexpr std::size_t stride = 64 / sizeof(std::uint32_t);
    const std::vector<std::uint32_t> data(lines * stride, 1);
    int shift = 64;
    for (std::size_t n = lines; n > 1; n >>= 1) {
        --shift;
    }
    std::uint64_t i = 0;
    std::uint32_t sum = 0;
    for (auto _ : state) {
        sum += data[((++i * 0x9E3779B97F4A7C15ull) >> shift) * stride];
    }
    benchmark::DoNotOptimize(sum);
    set_rate(state);
}

/// A guide of `states` x 128 patches (1e5: too many for the caches), in Morton order
/// (rlpg::in_morton_order), its lookup cache warm; learn_once() fills its rows.
rlpg::Guide<>& vertex_guide(rlpg::Lookup lookup = rlpg::Lookup::exact,
                            std::size_t states = 100000) {
    static std::mutex mutex;
    static std::map<std::pair<std::size_t, rlpg::Lookup>, std::unique_ptr<rlpg::Guide<>>> guides;
    std::lock_guard<std::mutex> lock(mutex);
    auto& guide = guides[{states, lookup}];
    if (!guide) {
        rlpg::GuideSettings settings;
        settings.index = with_lookup(lookup);
        guide = std::make_unique<rlpg::Guide<>>(rlpg::in_morton_order(box_states(states, true)),
                                                settings);
        warm_up(rlpg::states(*guide).index(), true);
    }
    return *guide;
}

void learn_once(rlpg::Guide<>& guide) {
    static std::mutex mutex;
    static std::set<const rlpg::Guide<>*> learned;
    std::lock_guard<std::mutex> lock(mutex);
    if (learned.insert(&guide).second) {
        std::mt19937 rng(13);
        for (std::size_t s = 0; s < rlpg::states(guide).index().size(); ++s) {
            for (unsigned k = 0; k < 128; k += 3) {
                rlpg::states(guide).table().store(s, k, float(rng() % 100) * 0.01f, 1 + rng() % 8);
            }
        }
        guide.refresh();
    }
}

/// One row's refresh (Guide::refresh_range over a row marked changed): the shrinkage towards
/// the row's mean, the bounce terms and the CDF, which every pass pays for every row it
/// changed; 1000 states, in cache.
void RefreshRow(benchmark::State& state) {
    auto& guide = vertex_guide(rlpg::Lookup::by_cell, 1000);
    learn_once(guide);
    std::size_t s = 0;
    for (auto _ : state) {
        rlpg::states(guide).table().mark_changed(s);
        guide.refresh_range(s, s + 1);
        s = s + 1 == rlpg::states(guide).index().size() ? 0 : s + 1;
    }
    set_rate(state);
}

/// One step of a state's learned share, which PathLearner makes beside each update of a
/// direction drawn by sample_mixture: random states of the 100k-state guide, as cold as the
/// updates above.
void ShareStep(benchmark::State& state) {
    auto& guide = vertex_guide();
    std::mt19937 rng(29);
    for (auto _ : state) {
        const auto s = rlpg::StateId(rng() % rlpg::states(guide).index().size());
        rlpg::states(guide).learn_share(s, uniform_of(rng) - 0.5f);
    }
    set_rate(state);
}

/// What Q says a vertex reflects, the bounce term of an update: the diffuse fast path (the
/// snapshot's cosine integral) against the general path (a BSDF call per patch on the live
/// row), both for a Lambertian surface.
template <bool General>
void Reflected(benchmark::State& state) {
    auto& guide = vertex_guide();
    learn_once(guide);
    const auto frame = rlpg::Frame<float>::from_normal(glm::vec3(0.0f, 0.0f, 1.0f));
    const bool cold = state.range(0) != 0;
    std::mt19937 rng(19);
    for (auto _ : state) {
        const auto s = rlpg::StateId(cold ? rng() % rlpg::states(guide).index().size() : 7);
        benchmark::DoNotOptimize(
            General ? rlpg::states(guide).reflected(s, frame.n, rlpg::Lambertian{0.5f})
                    : rlpg::states(guide).reflected(s, 0.5f));
    }
    set_rate(state);
}

/// lookup + sample + pdf + update, in the order a vertex of a guided path does them: the state
/// is looked up (by `state_of(query)`) and its snapshot prefetched, the previous vertex
/// learns (unless not `learns`), then this vertex samples, evaluates a direction's pdf for MIS
/// (as for a light sample) and prefetches the entry its sample will update; the sample's patch
/// serves the prefetch and the update.
template <class StateOf>
void guided_vertex(benchmark::State& state, rlpg::Guide<>& guide, StateOf&& state_of,
                   bool learns = true) {
    learn_once(guide);
    const auto& queries = queries_for(state.range(0) != 0);
    std::mt19937 rng(unsigned(17 + state.thread_index()));
    std::size_t i = std::size_t(state.thread_index()) * (query_count / 2);
    rlpg::StateId previous = 0;
    unsigned previous_patch = 0;
    for (auto _ : state) {
        const Query& q = queries[i++ & (query_count - 1)];
        const auto frame = rlpg::Frame<float>::from_normal(q.normal);
        const rlpg::StateId s = state_of(q);
        rlpg::states(guide).prefetch(s);
        const float target = 0.5f + rlpg::states(guide).reflected(s, 0.5f);
        if (learns) {
            benchmark::DoNotOptimize(rlpg::states(guide).update(previous, previous_patch, target));
        } else {
            benchmark::DoNotOptimize(target);
        }
        const glm::vec2 u(uniform_of(rng), uniform_of(rng));
        const rlpg::DirectionSample d = rlpg::states(guide).sample(s, frame.n, u);
        benchmark::DoNotOptimize(
            rlpg::states(guide).pdf(s, frame.n, d.direction)); // as a light sample would
        rlpg::states(guide).prefetch_update(s, d.patch);
        previous = s;
        previous_patch = d.patch;
    }
    set_rate(state);
}

void GuidedVertex(benchmark::State& state) {
    auto& guide = vertex_guide(state.range(1) != 0 ? rlpg::Lookup::by_cell : rlpg::Lookup::exact);
    guided_vertex(state, guide,
                  [&](const Query& q) { return rlpg::states(guide).lookup(q.position, q.normal); });
}

/// The same vertex without the update: its lookup's and snapshot's loads, which wait on each
/// other, and its own work; what the update's entry adds is the difference.
void GuidedVertexWithoutUpdate(benchmark::State& state) {
    auto& guide = vertex_guide(rlpg::Lookup::by_cell);
    guided_vertex(
        state, guide,
        [&](const Query& q) { return rlpg::states(guide).lookup(q.position, q.normal); }, false);
}

/// The same vertex at 1000 states, whose data stay in cache: the vertex's own work, the floor
/// under the cold vertices' waits.
void GuidedVertexInCache(benchmark::State& state) {
    auto& guide = vertex_guide(rlpg::Lookup::by_cell, 1000);
    guided_vertex(state, guide,
                  [&](const Query& q) { return rlpg::states(guide).lookup(q.position, q.normal); });
}

/// The same vertex with its state known beforehand (looked up before the timing, kept beside
/// its query): what the lookup adds to a vertex, where a benchmark of the lookup alone, whose
/// queries do not wait on each other, sees only its throughput.
void GuidedVertexKnownState(benchmark::State& state) {
    auto& guide = vertex_guide(state.range(1) != 0 ? rlpg::Lookup::by_cell : rlpg::Lookup::exact);
    const auto& queries = queries_for(state.range(0) != 0);
    std::vector<rlpg::StateId> states;
    for (const Query& q : queries) {
        states.push_back(rlpg::states(guide).lookup(q.position, q.normal));
    }
    guided_vertex(state, guide, [&](const Query& q) { return states[&q - queries.data()]; });
}

/// The same vertex staged as a renderer stages it (Guide::locate), over a stream of
/// queries: each is located three vertices before its work (the cell's slot starts to load),
/// its candidates are prefetched two before (Lookup::exact; nothing by cell), and it is looked
/// up one before (its snapshot starts to load); the entry its sample will update is prefetched
/// two vertices before the update, as a renderer prefetches it before it traces the ray. The
/// other vertices' work stands in for the shading, light sample and rays a renderer puts
/// between the stages: what a vertex costs when its loads have had time to arrive, which the
/// memory's throughput bounds, not its latency.
void GuidedVertexStaged(benchmark::State& state) {
    auto& guide = vertex_guide(state.range(1) != 0 ? rlpg::Lookup::by_cell : rlpg::Lookup::exact);
    learn_once(guide);
    const auto& queries = queries_for(state.range(0) != 0);
    std::mt19937 rng(unsigned(17 + state.thread_index()));
    constexpr std::size_t depth = 4; // a ring of the stages in flight
    std::size_t i = std::size_t(state.thread_index()) * (query_count / 2);
    const auto query = [&](std::size_t k) -> const Query& {
        return queries[k & (query_count - 1)];
    };
    std::array<rlpg::Guide<>::Location, depth> where;
    std::array<rlpg::StateId, depth> looked_up{};
    for (std::size_t k = 0; k < 3; ++k) { // fill the pipeline
        where[(i + k) % depth] = guide.locate(query(i + k).position);
    }
    rlpg::states(guide).index().prefetch_candidates(where[(i + 1) % depth]);
    looked_up[i % depth] = rlpg::states(guide).index().nearest(where[i % depth], query(i).normal);
    std::array<rlpg::StateId, depth> sampled_state{};
    std::array<unsigned, depth> sampled_patch{};
    for (auto _ : state) {
        where[(i + 3) % depth] = guide.locate(query(i + 3).position);
        rlpg::states(guide).index().prefetch_candidates(where[(i + 2) % depth]);
        const rlpg::StateId next =
            rlpg::states(guide).index().nearest(where[(i + 1) % depth], query(i + 1).normal);
        rlpg::states(guide).prefetch(next);
        looked_up[(i + 1) % depth] = next;

        const Query& q = query(i);
        const rlpg::StateId s = looked_up[i % depth];
        const auto frame = rlpg::Frame<float>::from_normal(q.normal);
        const float target = 0.5f + rlpg::states(guide).reflected(s, 0.5f);
        const std::size_t learner = (i + depth - 2) % depth;
        benchmark::DoNotOptimize(
            rlpg::states(guide).update(sampled_state[learner], sampled_patch[learner], target));
        const glm::vec2 u(uniform_of(rng), uniform_of(rng));
        const rlpg::DirectionSample d = rlpg::states(guide).sample(s, frame.n, u);
        benchmark::DoNotOptimize(rlpg::states(guide).pdf(s, frame.n, d.direction));
        rlpg::states(guide).prefetch_update(s, d.patch);
        sampled_state[i % depth] = s;
        sampled_patch[i % depth] = d.patch;
        ++i;
    }
    set_rate(state);
}

} // namespace

// Lookup: args = states, normal-aware, coherent order.
BENCHMARK_TEMPLATE(Lookup, LookupPath::cached)
    ->Name("Lookup/Cached")
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {0, 1}, {0, 1}})
    ->ArgNames({"states", "normals", "coherent"});
BENCHMARK_TEMPLATE(Lookup, LookupPath::tree)
    ->Name("Lookup/Tree")
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {0, 1}, {0, 1}})
    ->ArgNames({"states", "normals", "coherent"});
// rlpg::Lookup::by_cell; without a normal it answers exactly, as Lookup/Cached.
BENCHMARK_TEMPLATE(Lookup, LookupPath::by_cell)
    ->Name("Lookup/ByCell")
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {1}, {0, 1}})
    ->ArgNames({"states", "normals", "coherent"});
// A refined index: args = states it was refined towards, coherent order.
BENCHMARK(LookupRefined)
    ->Name("Lookup/ByCellRefined")
    ->ArgsProduct({{10000, 100000, 1000000}, {0, 1}})
    ->ArgNames({"states", "coherent"});
BENCHMARK(Refine)->Name("Refine")->Arg(10000)->Arg(100000)->ArgName("states")->Iterations(2)->Unit(
    benchmark::kMillisecond);
BENCHMARK(LookupBruteForce)->Name("Lookup/BruteForce")->Arg(1000)->Arg(10000)->ArgName("states");
BENCHMARK(LookupHashGrid)
    ->Name("Lookup/HashGridBound")
    ->ArgsProduct({{1000, 10000, 100000, 1000000}, {0, 1}})
    ->ArgNames({"states", "coherent"});

BENCHMARK_TEMPLATE(CdfBuild, 32)->Name("Sampling/CdfBuild/32");
BENCHMARK_TEMPLATE(CdfBuild, 128)->Name("Sampling/CdfBuild/128");
BENCHMARK_TEMPLATE(CdfBuild, 512)->Name("Sampling/CdfBuild/512");
BENCHMARK_TEMPLATE(AliasBuild, 32)->Name("Sampling/AliasBuild/32");
BENCHMARK_TEMPLATE(AliasBuild, 128)->Name("Sampling/AliasBuild/128");
BENCHMARK_TEMPLATE(AliasBuild, 512)->Name("Sampling/AliasBuild/512");
BENCHMARK_TEMPLATE(CdfSample, 32)->Name("Sampling/CdfSample/32")->Arg(0)->Arg(1)->ArgName("cold");
BENCHMARK_TEMPLATE(CdfSample, 128)->Name("Sampling/CdfSample/128")->Arg(0)->Arg(1)->ArgName("cold");
BENCHMARK_TEMPLATE(CdfSample, 512)->Name("Sampling/CdfSample/512")->Arg(0)->Arg(1)->ArgName("cold");
BENCHMARK_TEMPLATE(AliasSample, 32)
    ->Name("Sampling/AliasSample/32")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("cold");
BENCHMARK_TEMPLATE(AliasSample, 128)
    ->Name("Sampling/AliasSample/128")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("cold");
BENCHMARK_TEMPLATE(AliasSample, 512)
    ->Name("Sampling/AliasSample/512")
    ->Arg(0)
    ->Arg(1)
    ->ArgName("cold");
BENCHMARK_TEMPLATE(CdfPdf, 128)->Name("Sampling/CdfPdf/128")->Arg(0)->Arg(1)->ArgName("cold");

BENCHMARK(DirectionToPatch)->Name("DirectionMap/DirectionToPatch");
BENCHMARK(PatchToDirection)->Name("DirectionMap/PatchToDirection");

BENCHMARK(Update)->Name("Update/Atomic/RandomRows")->Arg(0)->Threads(1)->Threads(2);
BENCHMARK(Update)->Name("Update/Atomic/OwnRow")->Arg(1)->Threads(1)->Threads(2);
BENCHMARK(Update)->Name("Update/Atomic/SameRow")->Arg(2)->Threads(2);
BENCHMARK(UpdatePlain)->Name("Update/Plain/RandomRows")->Arg(0);
BENCHMARK(UpdatePlain)->Name("Update/Plain/OneRow")->Arg(1);
BENCHMARK(ShareStep)->Name("Update/ShareStep/RandomStates");
BENCHMARK(RefreshRow)->Name("Update/RefreshRow");

BENCHMARK(DependentLoad)->Name("Memory/DependentLoad")->Arg(1)->Arg(32)->Arg(128)->ArgName("MiB");
BENCHMARK(IndependentLoads)->Name("Memory/IndependentLoads")->Arg(32)->Arg(128)->ArgName("MiB");

BENCHMARK_TEMPLATE(Reflected, false)->Name("Reflected/Diffuse")->Arg(0)->Arg(1)->ArgName("cold");
BENCHMARK_TEMPLATE(Reflected, true)->Name("Reflected/General")->Arg(0)->Arg(1)->ArgName("cold");

// args = coherent order, rlpg::Lookup::by_cell; named GuidedVertex[/Staged]/Random|Coherent
// [/ByCell]. The staged vertex runs on one thread only: its stream of queries is one path's;
// so do GuidedVertex/KnownState|WithoutUpdate|InCache/Random|Coherent/ByCell, which are
// there to be compared with the one-thread GuidedVertex by cell.
[[maybe_unused]] const bool guided_vertex_registered = [] {
    for (const bool staged : {false, true}) {
        for (const bool by_cell : {false, true}) {
            for (const bool coherent : {false, true}) {
                const std::string name = std::string("GuidedVertex/") + (staged ? "Staged/" : "") +
                                         (coherent ? "Coherent" : "Random") +
                                         (by_cell ? "/ByCell" : "");
                auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                                       staged ? GuidedVertexStaged : GuidedVertex);
                b->Args({coherent, by_cell})->Threads(1)->UseRealTime();
                if (!staged) {
                    b->Threads(2);
                }
            }
        }
    }
    using Variant = std::pair<const char*, void (*)(benchmark::State&)>;
    for (const bool coherent : {false, true}) {
        for (const auto& [variant, run] : {Variant{"KnownState/", GuidedVertexKnownState},
                                           Variant{"WithoutUpdate/", GuidedVertexWithoutUpdate},
                                           Variant{"InCache/", GuidedVertexInCache}}) {
            const std::string name = std::string("GuidedVertex/") + variant +
                                     (coherent ? "Coherent" : "Random") + "/ByCell";
            benchmark::RegisterBenchmark(name.c_str(), run)
                ->Args({coherent, true})
                ->Threads(1)
                ->UseRealTime();
        }
    }
    return true;
}();

BENCHMARK_MAIN();
