#pragma once
/// @file
/// Cache-line prefetch hints, where the compiler offers them; elsewhere they do nothing.

#include <cstddef>

namespace rlpg::detail {

/// Starts loading every cache line of [begin, begin + bytes); `for_write` when it will be
/// modified.
inline void prefetch(const void* begin, std::size_t bytes, bool for_write = false) {
#if defined(__GNUC__) || defined(__clang__)
    const char* p = static_cast<const char*>(begin);
    for (std::size_t offset = 0; offset < bytes; offset += 64) {
        if (for_write) {
            __builtin_prefetch(p + offset, 1);
        } else {
            __builtin_prefetch(p + offset, 0);
        }
    }
    // GCC counts __builtin_prefetch as free of side effects: a function that only reads and
    // prefetches is then taken for `const`, and a call whose result is unused is deleted,
    // prefetch and all (the lookup's first hint was lost so; tests/prefetch_hints.cpp).
    // An empty volatile asm is a side effect that costs no instruction.
    __asm__ __volatile__("" : : "r"(p));
#else
    (void)begin;
    (void)bytes;
    (void)for_write;
#endif
}

} // namespace rlpg::detail
