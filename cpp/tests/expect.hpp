// The C++ tests' one assertion macro: EXPECT(cond, printf-format, ...) counts and prints a
// failure and goes on (each test binary reports all its failures, then exits non-zero).
#pragma once

#include <cstdio>

inline int failures = 0;

#define EXPECT(cond, ...)                                          \
  do {                                                             \
    if (!(cond)) {                                                 \
      ++failures;                                                  \
      std::printf("FAIL %s:%d: %s | ", __FILE__, __LINE__, #cond); \
      std::printf(__VA_ARGS__);                                    \
      std::printf("\n");                                           \
    }                                                              \
  } while (0)
