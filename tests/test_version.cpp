#include "support.hpp"

#include <rlpg/version.hpp>

TEST_CASE("the version is the one the consumer project asks for, macros and constants alike",
          "[version]") {
    // tests/consumer asks find_package for 0.1 and the consumer-refuses-0.2 test for 0.2
    // (SameMinorVersion): a version bump updates them and this test together.
    CHECK(rlpg::version_major == 0);
    CHECK(rlpg::version_minor == 1);
    CHECK(rlpg::version_major == RLPG_VERSION_MAJOR);
    CHECK(rlpg::version_minor == RLPG_VERSION_MINOR);
    CHECK(rlpg::version_patch == RLPG_VERSION_PATCH);
    CHECK(rlpg::version_patch >= 0);
}
