// Each public prefetch hint in a function of its own, compiled to assembly by
// check_prefetch.cmake, which fails unless every function still issues a prefetch. GCC 12 took
// a function that only reads and prefetches for `const` and deleted the calls whose result went
// unused: the lookup's first hint, that of Guide::locate, was never issued
// (detail/prefetch.hpp, docs/benchmarks.md).
#include <rlpg/rlpg.hpp>

extern "C" {

void rlpg_hint_index_locate(const rlpg::StateIndex& index, const glm::vec3& position,
                            rlpg::StateIndex::Location& where) {
    where = index.locate(position);
}

void rlpg_hint_guide_locate(const rlpg::Guide<>& guide, const glm::vec3& position,
                            rlpg::Guide<>::Location& where) {
    where = guide.locate(position);
}

void rlpg_hint_candidates(const rlpg::Guide<>& guide, const rlpg::Guide<>::Location& where) {
    rlpg::states(guide).index().prefetch_candidates(where);
}

void rlpg_hint_snapshot(const rlpg::Guide<>& guide, rlpg::StateId state) {
    rlpg::states(guide).prefetch(state);
}

void rlpg_hint_update(const rlpg::Guide<>& guide, rlpg::StateId state, unsigned patch) {
    rlpg::states(guide).prefetch_update(state, patch);
}

} // extern "C"
