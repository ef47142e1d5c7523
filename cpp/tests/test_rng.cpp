// C++ tests of numpy's random stream in C++ (rng.hpp), run by ctest.
// Oracles: unsigned __int128 (the two-halves product), step-by-step stepping (the jump-ahead),
// and numpy 2.4 itself: the states and first outputs below were printed by
//   bg = numpy.random.PCG64(numpy.random.SeedSequence(seed, spawn_key=(k,)))
//   bg.state, bg.random_raw(3), Generator(PCG64(SeedSequence(seed, spawn_key=(k,)))).random(2)
// (the stream and its mixing are numpy's published, stable algorithms).
#include <aerialswing/rng.hpp>

#include <cstdint>
#include <cstdio>
#include <random>

using namespace aerialswing;

#include "expect.hpp"

static bool same(const Pcg64& a, const Pcg64& b) {
  return a.state.hi == b.state.hi && a.state.lo == b.state.lo && a.inc.hi == b.inc.hi &&
         a.inc.lo == b.inc.lo;
}

static void test_products() {
  std::mt19937_64 rng(7);
  const std::uint64_t edge[] = {0u, 1u, 2u, 0xffffffffu, 0x100000000u, ~0ull, ~0ull - 1u,
                                0x8000000000000000ull};
  for (int i = 0; i < 200000 + 64; ++i) {
    const std::uint64_t a = i < 64 ? edge[i % 8] : rng(), b = i < 64 ? edge[i / 8] : rng();
    const unsigned __int128 p = static_cast<unsigned __int128>(a) * b;
    const U128 h = mul_64x64_halves(a, b), m = mul_64x64(a, b);
    EXPECT(h.hi == static_cast<std::uint64_t>(p >> 64) && h.lo == static_cast<std::uint64_t>(p),
           "halves %llx * %llx", static_cast<unsigned long long>(a),
           static_cast<unsigned long long>(b));
    EXPECT(m.hi == h.hi && m.lo == h.lo, "mul_64x64 %llx * %llx",
           static_cast<unsigned long long>(a), static_cast<unsigned long long>(b));
    // 128 × 128 mod 2¹²⁸ and the sum against __int128
    const std::uint64_t c = rng(), d = rng();
    const unsigned __int128 x = (static_cast<unsigned __int128>(a) << 64) | b,
                            y = (static_cast<unsigned __int128>(c) << 64) | d;
    const U128 q = mul_128(U128{a, b}, U128{c, d}), s = add_128(U128{a, b}, U128{c, d});
    EXPECT(q.hi == static_cast<std::uint64_t>((x * y) >> 64) &&
               q.lo == static_cast<std::uint64_t>(x * y),
           "mul_128 %d", i);
    EXPECT(s.hi == static_cast<std::uint64_t>((x + y) >> 64) &&
               s.lo == static_cast<std::uint64_t>(x + y),
           "add_128 %d", i);
  }
}

static void test_advance_is_stepping() {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Pcg64 g{U128{rng(), rng()}, U128{rng(), rng() | 1u}};
    const std::uint64_t deltas[] = {0u, 1u, 2u, 3u, 7u, 64u, 511u, 8192u, 57344u};
    Pcg64 stepped = g;
    std::uint64_t done = 0;
    for (std::uint64_t d : deltas) {
      while (done < d) {
        pcg64_next(stepped);
        ++done;
      }
      Pcg64 jumped = g;
      pcg64_advance(jumped, d);
      EXPECT(same(jumped, stepped), "trial %d: advance(%llu) differs from stepping", trial,
             static_cast<unsigned long long>(d));
    }
    // composition for large strides: advance(a) then advance(b) = advance(a + b)
    const std::uint64_t a = rng() >> 1, b = rng() >> 1;
    Pcg64 x = g, y = g;
    pcg64_advance(x, a);
    pcg64_advance(x, b);
    pcg64_advance(y, a + b);
    EXPECT(same(x, y), "trial %d: advance does not compose", trial);
  }
}

struct NumpyReference {
  std::uint32_t words[8];
  int n_words;
  std::uint32_t spawn;
  std::uint64_t state_hi, state_lo, inc_hi, inc_lo;
  std::uint64_t raw[3];
  double random[2];
};

// seeds 0, 5, 2**40 + 3, 2**200 + 7 with spawn keys 0, 1, 122, 7 (printed by numpy, see top)
static const NumpyReference kNumpy[] = {
    {{0x00000000u}, 1, 0, 0x9dc7e5c5548209efull, 0xe5f1b57e8273db25ull, 0xcd7472b7376a4446ull,
     0xdf3664221fc3c153ull, {0xf1645affcd5f76eeull, 0x50fb78bc01675596ull, 0xb8eb71a2c24c942dull},
     {0x1.e2c8b5ff9abeep-1, 0x1.43ede2f0059d4p-2}},
    {{0x00000005u}, 1, 1, 0x259312b0ff6634dcull, 0xcc4ecd405a34c3ebull, 0x6e3c4dcdc9598787ull,
     0xb548ea62d28c7a0dull, {0x40ceb06289d733feull, 0x12eb0c40e8b478aaull, 0xd1c2bb46ba9c994aull},
     {0x1.033ac18a275ccp-2, 0x1.2eb0c40e8b478p-4}},
    {{0x00000003u, 0x00000100u}, 2, 122, 0x397074577cf67b32ull, 0x63afcf5bee99fd45ull,
     0x6b818f8bd1edb312ull, 0xb431f27677f3fbddull,
     {0x234e2c4f8933dd12ull, 0x7074afc2c456f517ull, 0x7c1bb2d509340c01ull},
     {0x1.1a71627c499ecp-3, 0x1.c1d2bf0b115bcp-2}},
    {{0x00000007u, 0u, 0u, 0u, 0u, 0u, 0x00000100u}, 7, 7, 0x68de6e8cdd0c9208ull,
     0xee8665d2a946477full, 0x166b26f26780b52bull, 0x5c467d693558c347ull,
     {0xcba329a7e23c345eull, 0x88b6b03bc0815b98ull, 0x6d5617a248f756caull},
     {0x1.9746534fc4786p-1, 0x1.116d60778102bp-1}},
};

static void test_numpy_streams() {
  for (const NumpyReference& r : kNumpy) {
    Pcg64 g = numpy_pcg64(r.words, r.n_words, r.spawn);
    EXPECT(g.state.hi == r.state_hi && g.state.lo == r.state_lo && g.inc.hi == r.inc_hi &&
               g.inc.lo == r.inc_lo,
           "seed word 0 = %u, spawn %u: state/inc differ from numpy's", r.words[0], r.spawn);
    Pcg64 d = g;
    for (int i = 0; i < 3; ++i) {
      const std::uint64_t x = pcg64_next(g);
      EXPECT(x == r.raw[i], "spawn %u: output %d = %llx, numpy %llx", r.spawn, i,
             static_cast<unsigned long long>(x), static_cast<unsigned long long>(r.raw[i]));
    }
    for (int i = 0; i < 2; ++i) {
      const double u = pcg64_double(d);
      EXPECT(u == r.random[i], "spawn %u: random %d = %a, numpy %a", r.spawn, i, u, r.random[i]);
    }
  }
}

int main() {
  test_products();
  test_advance_is_stepping();
  test_numpy_streams();
  return test_result("test_rng: all passed");
}
