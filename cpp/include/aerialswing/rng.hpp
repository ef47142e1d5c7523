// aerialswing core: numpy's default random stream, reproduced bit for bit, for the candidate
// sampler (candidates.hpp) — so that a seeded plan draws exactly what
// ``numpy.random.Generator(PCG64(SeedSequence(seed, spawn_key=(k,)))).random(...)`` draws, without
// a Python call per chunk.
//
// PCG64 is O'Neill's PCG XSL-RR 128/64 ("PCG: A Family of Simple Fast Space-Efficient
// Statistically Good Algorithms for Random Number Generation", 2014): a 128-bit LCG
//   s ← s·M + inc (mod 2¹²⁸),  M = 0x2360ed051fc65da44385df649fccf645, inc odd,
// whose output is rotr64(hi(s) ⊕ lo(s), hi(s) >> 58) of the *new* state. numpy's double is
// (next >> 11)·2⁻⁵³ (53 random bits, in [0, 1)).
// Seeding (numpy's PCG64(seed_sequence)): four 64-bit words w = SeedSequence.generate_state(4,
// uint64); initstate = w₀·2⁶⁴ + w₁, initseq = w₂·2⁶⁴ + w₃; then O'Neill's srandom: s = 0,
// inc = 2·initseq + 1, step, s += initstate, step.
// SeedSequence (numpy ≥ 1.17, after O'Neill's randutils ``seed_seq_fe``): the entropy (the seed
// as little-endian 32-bit words, padded with zeros to the pool size 4 when a spawn key follows,
// then the spawn key's words) is hashed into a pool of four 32-bit words (hashmix/mix below, with
// the published constants), and generate_state draws words from the pool cyclically through a
// second hash. Pairs of 32-bit words form the 64-bit words little-endian (low word first).
// Jump-ahead (``pcg64_advance``): Brown's "Random number generation with arbitrary strides"
// (1994), s_{n} = Mⁿ s + inc·(Mⁿ − 1)/(M − 1) in O(log n) steps — it lets the sampler start the
// seven rows of a chunk's (7, m) draw (row r = draws r·m … r·m + m − 1) at once.
//
// Everything is AERIALSWING_HD: 64×64 → 128-bit products use GCC/Clang's unsigned __int128 on
// the host and a two-halves product (``mul_64x64_halves``, the same bits) in CUDA device code.
#pragma once

#include <cstdint>

#include "config.hpp"

namespace aerialswing {

/// A 128-bit unsigned integer as two 64-bit halves.
struct U128 {
  std::uint64_t hi, lo;
};

/// a·b as 128 bits from four 32 × 32 → 64 products (portable: no 128-bit type).
AERIALSWING_INLINE U128 mul_64x64_halves(std::uint64_t a, std::uint64_t b) {
  const std::uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
  const std::uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
  // the middle column: cannot overflow (three values < 2³² each)
  const std::uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
  return U128{p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32), (mid << 32) | (p00 & 0xffffffffu)};
}

/// a·b as 128 bits.
AERIALSWING_INLINE U128 mul_64x64(std::uint64_t a, std::uint64_t b) {
#if defined(__SIZEOF_INT128__) && !defined(__CUDA_ARCH__)
  const unsigned __int128 p = static_cast<unsigned __int128>(a) * b;
  return U128{static_cast<std::uint64_t>(p >> 64), static_cast<std::uint64_t>(p)};
#else
  return mul_64x64_halves(a, b);
#endif
}

/// a·b mod 2¹²⁸.
AERIALSWING_INLINE U128 mul_128(U128 a, U128 b) {
  U128 p = mul_64x64(a.lo, b.lo);
  p.hi += a.lo * b.hi + a.hi * b.lo;
  return p;
}

/// a + b mod 2¹²⁸.
AERIALSWING_INLINE U128 add_128(U128 a, U128 b) {
  const std::uint64_t lo = a.lo + b.lo;
  return U128{a.hi + b.hi + (lo < a.lo ? 1u : 0u), lo};
}

/// PCG64's LCG multiplier.
constexpr U128 kPcg64Multiplier{0x2360ed051fc65da4ull, 0x4385df649fccf645ull};

/// One PCG XSL-RR 128/64 stream: the state and the (odd) increment.
struct Pcg64 {
  U128 state, inc;
};

/// The next 64-bit output (numpy's ``next_uint64``).
AERIALSWING_INLINE std::uint64_t pcg64_next(Pcg64& g) {
  g.state = add_128(mul_128(g.state, kPcg64Multiplier), g.inc);
  const std::uint64_t x = g.state.hi ^ g.state.lo;
  const unsigned r = static_cast<unsigned>(g.state.hi >> 58);
  return (x >> r) | (x << ((64u - r) & 63u));
}

/// The next double in [0, 1) (numpy's ``random()``: the top 53 bits times 2⁻⁵³).
AERIALSWING_INLINE double pcg64_double(Pcg64& g) {
  return static_cast<double>(pcg64_next(g) >> 11) * 0x1p-53;
}

/// The stream `delta` outputs further on (Brown's jump-ahead: Mᵈ and inc·(Mᵈ − 1)/(M − 1) by
/// squaring).
AERIALSWING_INLINE void pcg64_advance(Pcg64& g, std::uint64_t delta) {
  U128 acc_mult{0u, 1u}, acc_plus{0u, 0u};
  U128 cur_mult = kPcg64Multiplier, cur_plus = g.inc;
  while (delta > 0) {
    if (delta & 1u) {
      acc_mult = mul_128(acc_mult, cur_mult);
      acc_plus = add_128(mul_128(acc_plus, cur_mult), cur_plus);
    }
    cur_plus = mul_128(add_128(cur_mult, U128{0u, 1u}), cur_plus);
    cur_mult = mul_128(cur_mult, cur_mult);
    delta >>= 1;
  }
  g.state = add_128(mul_128(acc_mult, g.state), acc_plus);
}

/// O'Neill's srandom for (initstate, initseq) (numpy's ``pcg64_set_seed``).
AERIALSWING_INLINE Pcg64 pcg64_seeded(U128 initstate, U128 initseq) {
  Pcg64 g;
  g.state = U128{0u, 0u};
  g.inc = U128{(initseq.hi << 1) | (initseq.lo >> 63), (initseq.lo << 1) | 1u};
  pcg64_next(g);
  g.state = add_128(g.state, initstate);
  pcg64_next(g);
  return g;
}

// ---- numpy's SeedSequence -----------------------------------------------------------------------
namespace seed_sequence {
constexpr std::uint32_t kInitA = 0x43b0d7e5u, kMultA = 0x931e8875u;
constexpr std::uint32_t kInitB = 0x8b51f9ddu, kMultB = 0x58f38dedu;
constexpr std::uint32_t kMixMultL = 0xca01f9ddu, kMixMultR = 0x4973f715u;
constexpr int kXShift = 16;
constexpr int kPoolSize = 4;

AERIALSWING_INLINE std::uint32_t hashmix(std::uint32_t value, std::uint32_t& hash_const) {
  value ^= hash_const;
  hash_const *= kMultA;
  value *= hash_const;
  return value ^ (value >> kXShift);
}

AERIALSWING_INLINE std::uint32_t mix(std::uint32_t x, std::uint32_t y) {
  const std::uint32_t r = kMixMultL * x - kMixMultR * y;
  return r ^ (r >> kXShift);
}
}  // namespace seed_sequence

/// The PCG64 stream numpy builds from ``SeedSequence(entropy, spawn_key=(spawn,))``:
/// `entropy` is the seed as n little-endian 32-bit words (numpy's coercion of an int: [0] for 0),
/// `spawn` the child index (below 2³²: one word).
AERIALSWING_INLINE Pcg64 numpy_pcg64(const std::uint32_t* entropy, int n, std::uint32_t spawn) {
  using namespace seed_sequence;
  // assembled entropy: the seed's words, zeros up to the pool size (a spawn key follows), the key
  auto word = [entropy, n, spawn](int i) -> std::uint32_t {
    const int padded = n < kPoolSize ? kPoolSize : n;
    return i < n ? entropy[i] : (i < padded ? 0u : spawn);
  };
  const int total = (n < kPoolSize ? kPoolSize : n) + 1;
  std::uint32_t pool[kPoolSize];
  std::uint32_t hash_const = kInitA;
  for (int i = 0; i < kPoolSize; ++i) pool[i] = hashmix(word(i), hash_const);  // total > 4
  for (int s = 0; s < kPoolSize; ++s)
    for (int d = 0; d < kPoolSize; ++d)
      if (s != d) pool[d] = mix(pool[d], hashmix(pool[s], hash_const));
  for (int s = kPoolSize; s < total; ++s)
    for (int d = 0; d < kPoolSize; ++d) pool[d] = mix(pool[d], hashmix(word(s), hash_const));
  // generate_state(4, uint64): eight 32-bit words, paired low word first
  std::uint64_t w[4];
  std::uint32_t hb = kInitB;
  for (int i = 0; i < 8; ++i) {
    std::uint32_t v = pool[i % kPoolSize];
    v ^= hb;
    hb *= kMultB;
    v *= hb;
    v ^= v >> kXShift;
    if (i % 2 == 0)
      w[i / 2] = v;
    else
      w[i / 2] |= static_cast<std::uint64_t>(v) << 32;
  }
  return pcg64_seeded(U128{w[0], w[1]}, U128{w[2], w[3]});
}

}  // namespace aerialswing
