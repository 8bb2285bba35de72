#pragma once
/// @file
/// RLPG_ASSERT(condition, message) checks programmer errors (a precondition a caller broke);
/// data errors are returned or thrown. Define RLPG_ASSERT before any rlpg header to route
/// failures elsewhere. The default aborts with the message unless NDEBUG is defined, like
/// assert(); RLPG_ENABLE_ASSERTS keeps the checks in release builds.

#ifndef RLPG_ASSERT
#if defined(NDEBUG) && !defined(RLPG_ENABLE_ASSERTS)
#define RLPG_ASSERT(condition, message) static_cast<void>(0)
#else
#include <cstdio>
#include <cstdlib>

namespace rlpg::detail {
[[noreturn]] inline void assertion_failed(const char* condition, const char* message,
                                          const char* file, int line) {
    std::fprintf(stderr, "%s:%d: rlpg assertion '%s' failed: %s\n", file, line, condition, message);
    std::abort();
}
} // namespace rlpg::detail

#define RLPG_ASSERT(condition, message)                                                            \
    ((condition) ? static_cast<void>(0)                                                            \
                 : ::rlpg::detail::assertion_failed(#condition, message, __FILE__, __LINE__))
#endif
#endif
