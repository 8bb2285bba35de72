#pragma once
// Included first by every test file of the library: rlpg assertions throw here, so tests can
// check that a broken precondition is caught.

#include <stdexcept>
#include <string>

namespace rlpg_test {
struct AssertionFailure : std::logic_error {
    using std::logic_error::logic_error;
};

/// Whether this build runs under ThreadSanitizer: a test whose point is a race (that an
/// assertion catches a caller's) skips there.
#if defined(__SANITIZE_THREAD__)
inline constexpr bool thread_sanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
inline constexpr bool thread_sanitizer = true;
#else
inline constexpr bool thread_sanitizer = false;
#endif
#else
inline constexpr bool thread_sanitizer = false;
#endif
} // namespace rlpg_test

#define RLPG_ASSERT(condition, message)                                                            \
    ((condition) ? static_cast<void>(0)                                                            \
                 : throw ::rlpg_test::AssertionFailure(std::string(#condition) + ": " + message))

#include "catch.hpp"
#include "statistics.hpp"
