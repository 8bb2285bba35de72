// State indices over arbitrary small point sets: the cached lookup always finds a state as near
// as the k-d tree's, and both respect the normal rule; Lookup::by_cell answers what the tree
// finds for the cell's centre and the normal's major axis (the unit tests check it with a
// full cache).
#include <rlpg/state_index.hpp>

#include <limits>
#include <stdexcept>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    rlpg_fuzz::Input in(data, size);
    const float scale = std::ldexp(1.0f, int(in.byte() % 40) - 20); // 1e-6 .. 5e5 units
    const glm::vec3 offset = 1e5f * glm::vec3(in.unit() - 0.5f, in.unit() - 0.5f, 0.0f);
    std::vector<rlpg::StatePoint> points(1 + in.byte() % 64);
    for (rlpg::StatePoint& p : points) {
        p.position = offset + scale * glm::vec3(in.unit(), in.unit(), in.unit());
        p.normal = in.byte() % 4 ? in.direction() : glm::vec3(0.0f);
    }
    rlpg::StateIndexSettings nearest;
    nearest.lookup = rlpg::Lookup::exact;
    const rlpg::StateIndex index(points, nearest);
    const rlpg::StateIndex cells(points); // by cell, the default
    for (int q = 0; q < 16 && !in.empty(); ++q) {
        const glm::vec3 p =
            offset + scale * glm::vec3(2.0f * in.unit() - 0.5f, 2.0f * in.unit() - 0.5f,
                                       2.0f * in.unit() - 0.5f);
        const glm::vec3 n = in.byte() % 4 ? in.direction() : glm::vec3(0.0f);
        const auto distance2 = [&](rlpg::StateId id) {
            const glm::vec3 d = index.point(id).position - p;
            return glm::dot(d, d);
        };
        const float cached = distance2(q % 2 ? index.nearest(index.locate(p), n) // staged
                                             : index.nearest(p, n));
        const float tree = distance2(index.nearest_uncached(p, n));
        rlpg_fuzz::require(cached <= tree * (1.0f + 1e-5f) + 1e-30f, "cache as near as the tree");
        rlpg_fuzz::require(tree <= cached * (1.0f + 1e-5f) + 1e-30f, "tree as near as the cache");

        const rlpg::StateIndex::Location where = cells.locate(p);
        const rlpg::StateId by_cell_id = cells.nearest(where, n);
        rlpg_fuzz::require(by_cell_id == cells.nearest(p, n), "by_cell staged as direct");
        const glm::vec3 a = glm::abs(n);
        const int major = a.x >= a.y && a.x >= a.z ? 0 : a.y >= a.z ? 1 : 2;
        glm::vec3 axis(0.0f);
        axis[major] = n[major] < 0.0f ? -1.0f : 1.0f;
        const bool exact = n == glm::vec3(0.0f) || !where.in_grid();
        rlpg_fuzz::require(by_cell_id ==
                               (exact ? cells.nearest_uncached(p, n)
                                      : cells.nearest_uncached(cells.cell_centre(where), axis)),
                           "by_cell as defined");
    }
    return 0;
}
