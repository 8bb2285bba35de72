#include "support.hpp"

#include <rlpg/assert.hpp>

TEST_CASE("RLPG_ASSERT can be overridden and fires only on false", "[assert]") {
    CHECK_NOTHROW(RLPG_ASSERT(1 + 1 == 2, "arithmetic"));
    CHECK_THROWS_AS(RLPG_ASSERT(1 + 1 == 3, "arithmetic"), rlpg_test::AssertionFailure);
    CHECK_THROWS_WITH(RLPG_ASSERT(false, "the message"), rlpg_test::contains("the message"));
}
