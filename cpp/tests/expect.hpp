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

/// main()'s return value: prints the failure count (exit 1) or `passed` (exit 0).
inline int test_result(const char* passed) {
  if (failures) {
    std::printf("%d failure(s)\n", failures);
    return 1;
  }
  std::printf("%s\n", passed);
  return 0;
}
