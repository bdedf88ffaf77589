// What a fuzz target does when an invariant of the code it feeds does not
// hold: say which, and abort, which libFuzzer reports as a crash with the
// input that caused it (docs/fuzzing.md).
#pragma once

#include <cstdio>
#include <cstdlib>

#define RIGIDLIFT_FUZZ_CHECK(condition, what)                                                     \
    do {                                                                                          \
        if (!(condition)) {                                                                       \
            std::fprintf(stderr, "fuzz invariant violated (%s:%d): %s: %s\n", __FILE__, __LINE__, \
                         #condition, what);                                                       \
            std::abort();                                                                         \
        }                                                                                         \
    } while (0)
