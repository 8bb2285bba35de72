#include "support.hpp"

#include <rlpg/fwd.hpp>
#include <rlpg/rlpg.hpp>

#include <type_traits>

TEST_CASE("the umbrella header exposes every component", "[umbrella]") {
    STATIC_REQUIRE(rlpg::is_patch_layout_v<rlpg::DefaultPatches>);
    STATIC_REQUIRE(rlpg::Guide<>::patch_count == 128);
    STATIC_REQUIRE(std::is_same_v<rlpg::Guide<>::PatchLayout, rlpg::HemispherePatches<8, 16>>);
    STATIC_REQUIRE(!std::is_copy_constructible_v<rlpg::StateIndex>);
    STATIC_REQUIRE(std::is_move_constructible_v<rlpg::StateIndex>);
    STATIC_REQUIRE(!std::is_copy_constructible_v<rlpg::QTable<8>>);
    STATIC_REQUIRE(std::is_trivially_copyable_v<rlpg::PathLearner<rlpg::Guide<>>>);
    STATIC_REQUIRE(std::is_trivially_copyable_v<rlpg::Guide<>::Vertex>);
}
