#pragma once
// Included first by every test file of the library: rlpg assertions throw here, so tests can
// check that a broken precondition is caught.

#include <stdexcept>
#include <string>

namespace rlpg_test {
struct AssertionFailure : std::logic_error {
    using std::logic_error::logic_error;
};
} // namespace rlpg_test

#define RLPG_ASSERT(condition, message)                                                            \
    ((condition) ? static_cast<void>(0)                                                            \
                 : throw ::rlpg_test::AssertionFailure(std::string(#condition) + ": " + message))

#include "catch.hpp"
#include "statistics.hpp"
