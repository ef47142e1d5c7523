// Smoke test: the core headers compile in a plain C++17 translation unit without Python.
#include <aerialswing/config.hpp>
#include <cstdio>

AERIALSWING_INLINE int twice(int x) { return 2 * x; }

int main() {
  if (twice(21) != 42) { std::puts("FAIL"); return 1; }
  std::puts("ok");
  return 0;
}
