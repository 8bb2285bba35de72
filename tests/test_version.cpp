#include "support.hpp"

#include <rlpg/version.hpp>

#include <string>

TEST_CASE("the header's version is the one CMake reports", "[version]") {
    const std::string version = std::to_string(rlpg::version_major) + "." +
                                std::to_string(rlpg::version_minor) + "." +
                                std::to_string(rlpg::version_patch);
    CHECK(version == RLPG_EXPECTED_VERSION);
}
