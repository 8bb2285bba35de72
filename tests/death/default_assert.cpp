// RLPG_ASSERT as a user gets it, without a test's override: a failed check prints its place,
// condition and message, and aborts (tests/death/check_abort.cmake). Kept in release builds.
#define RLPG_ENABLE_ASSERTS
#include <rlpg/assert.hpp>

int main(int argc, char**) {
    RLPG_ASSERT(argc > 1, "the default assertion aborts");
    return 0;
}
