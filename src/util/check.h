// HRAD_CHECK: an invariant of the program itself (not of user input) that
// stays on in release builds. A failure is a bug: it prints where and aborts,
// which the CLI reports as an internal error (exit code 2).
#pragma once

#include <cstdio>
#include <cstdlib>

#define HRAD_CHECK(cond)                                                          \
  do {                                                                            \
    if (!(cond)) {                                                                \
      std::fprintf(stderr, "hrad: internal error: check failed at %s:%d: %s\n", \
                   __FILE__, __LINE__, #cond);                                    \
      std::abort();                                                               \
    }                                                                             \
  } while (0)
