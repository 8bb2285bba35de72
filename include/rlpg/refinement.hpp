#pragma once
/// @file
/// Spatial refinement: where a guide adds states, so that its size follows the paths that visit
/// the scene rather than a count fixed up front. A state that enough updates reached splits at
/// the median of the cache cells it answers (Lookup::by_cell) along their widest axis; a state
/// without a normal splits by face. Children start from their parent's row, the busiest states
/// split first, as far as the budget goes (docs/design.md, Refinement).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <tuple>
#include <vector>

#include <glm/vec3.hpp>

#include "rlpg/assert.hpp"
#include "rlpg/points.hpp"
#include "rlpg/state_index.hpp"

namespace rlpg {

struct RefinementSettings {
    /// Bytes the guide may hold, Guide::bytes_used() included; refine() splits states while it
    /// stays below. 0: the guide keeps the states it was built with.
    std::size_t memory_budget = 0;
    /// A state splits once its row took split_factor times the square root of all rows'
    /// updates; each child inherits half its parent's. The states then grow as the square
    /// root of the samples, as Practical Path Guiding's spatial tree does: each learns from
    /// more samples as their number grows, and a film of four times the pixels gets twice
    /// the states, not four times.
    float split_factor = 4.0f;
};

/// The states after a refinement: points[i] learns from the row of states `source[i]` had.
struct RefinementPlan {
    std::vector<StatePoint> points;
    std::vector<StateId> source;
    std::vector<std::uint8_t> child; ///< 1: a split state's child (its id or a new one)
    [[nodiscard]] std::size_t added() const { return points.size() - first_new; }
    std::size_t first_new = 0; ///< the first appended state
};

namespace detail {

inline glm::vec3 face_axis(unsigned face) {
    glm::vec3 axis(0.0f);
    axis[int(face / 2)] = face % 2 ? -1.0f : 1.0f;
    return axis;
}

/// The centre of the arrival nearest the mean of [first, last).
inline glm::vec3 central(const Arrival* first, const Arrival* last) {
    glm::vec3 mean(0.0f);
    for (const Arrival* a = first; a != last; ++a) {
        mean += a->centre;
    }
    mean /= float(last - first);
    return std::min_element(first, last,
                            [&](const Arrival& a, const Arrival& b) {
                                return distance2(a.centre, mean) < distance2(b.centre, mean);
                            })
        ->centre;
}

/// The children of one state from its arrivals, or none if they lie in one cell (and, for a
/// state without a normal, one face).
inline std::vector<StatePoint> children(const StatePoint& parent, std::vector<Arrival> arrivals) {
    std::vector<StatePoint> out;
    const auto by_face = [](const Arrival& a, const Arrival& b) { return a.face < b.face; };
    if (is_zero(parent.normal)) {
        std::stable_sort(arrivals.begin(), arrivals.end(), by_face);
        if (arrivals.front().face != arrivals.back().face) {
            for (std::size_t first = 0; first < arrivals.size();) {
                std::size_t last = first;
                while (last < arrivals.size() && arrivals[last].face == arrivals[first].face) {
                    ++last;
                }
                out.push_back({central(&arrivals[first], arrivals.data() + last),
                               face_axis(arrivals[first].face)});
                first = last;
            }
            return out;
        }
    }
    glm::vec3 lo = arrivals.front().centre;
    glm::vec3 hi = lo;
    for (const Arrival& a : arrivals) {
        lo = glm::min(lo, a.centre);
        hi = glm::max(hi, a.centre);
    }
    const glm::vec3 extent = hi - lo;
    const int axis = extent.x >= extent.y && extent.x >= extent.z ? 0
                     : extent.y >= extent.z                       ? 1
                                                                  : 2;
    if (!(extent[axis] > 0.0f)) {
        return out;
    }
    // A cell asked for two faces counts once, so that the halves cannot share a centre.
    const auto key = [axis](const Arrival& a) {
        return std::make_tuple(a.centre[axis], a.centre.x, a.centre.y, a.centre.z);
    };
    std::sort(arrivals.begin(), arrivals.end(),
              [&](const Arrival& a, const Arrival& b) { return key(a) < key(b); });
    arrivals.erase(
        std::unique(arrivals.begin(), arrivals.end(),
                    [](const Arrival& a, const Arrival& b) { return a.centre == b.centre; }),
        arrivals.end());
    const glm::vec3 normal =
        is_zero(parent.normal) ? face_axis(arrivals.front().face) : parent.normal;
    const Arrival* first = arrivals.data();
    const Arrival* middle = first + arrivals.size() / 2;
    const Arrival* last = first + arrivals.size();
    out.push_back({central(first, middle), normal});
    out.push_back({central(middle, last), normal});
    return out;
}

} // namespace detail

/// The updates a state's row takes before it splits, for these updates of all rows.
[[nodiscard]] inline double split_threshold(const RefinementSettings& settings,
                                            std::uint64_t all_updates) {
    return double(settings.split_factor) * std::sqrt(double(all_updates));
}

/// Which states split and where their children go (see the file comment): states whose
/// `updates` reach `split_updates`, busiest first (ties by id), while the plan holds at most
/// `max_states`. `arrivals` in any order; the plan depends on their set alone.
[[nodiscard]] inline RefinementPlan plan_refinement(const std::vector<StatePoint>& points,
                                                    const std::vector<std::uint64_t>& updates,
                                                    std::vector<Arrival> arrivals,
                                                    std::size_t max_states, double split_updates) {
    RLPG_ASSERT(updates.size() == points.size(), "one update count a state");
    RefinementPlan plan;
    plan.points = points;
    plan.source.resize(points.size());
    for (std::size_t s = 0; s < points.size(); ++s) {
        plan.source[s] = StateId(s);
    }
    plan.child.assign(points.size(), 0);
    plan.first_new = points.size();
    std::sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) {
        if (a.state != b.state) {
            return a.state < b.state;
        }
        if (a.face != b.face) {
            return a.face < b.face;
        }
        const auto key = [](const glm::vec3& c) { return std::make_tuple(c.x, c.y, c.z); };
        return key(a.centre) < key(b.centre);
    });
    std::vector<StateId> busy;
    for (std::size_t s = 0; s < points.size(); ++s) {
        if (double(updates[s]) >= split_updates) {
            busy.push_back(StateId(s));
        }
    }
    std::stable_sort(busy.begin(), busy.end(),
                     [&](StateId a, StateId b) { return updates[a] > updates[b]; });
    for (const StateId s : busy) {
        const auto first =
            std::lower_bound(arrivals.begin(), arrivals.end(), s,
                             [](const Arrival& a, StateId state) { return a.state < state; });
        const auto last =
            std::find_if(first, arrivals.end(), [&](const Arrival& a) { return a.state != s; });
        if (last - first < 2) {
            continue;
        }
        const std::vector<StatePoint> kids =
            detail::children(points[s], std::vector<Arrival>(first, last));
        if (kids.empty() || plan.points.size() + kids.size() - 1 > max_states) {
            continue;
        }
        plan.points[s] = kids[0];
        plan.child[s] = 1;
        for (std::size_t k = 1; k < kids.size(); ++k) {
            plan.points.push_back(kids[k]);
            plan.source.push_back(s);
            plan.child.push_back(1);
        }
    }
    return plan;
}

} // namespace rlpg
