// aerialswing core: a small fixed-width SIMD value type (host only) for the block fast path of
// check_batch (block.hpp).
//
// Lanes holds kLanes doubles with elementwise arithmetic, comparisons giving a Mask, min/max with
// the same semantics as the scalar kernels (`a < b ? a : b`), abs and select. With GCC or Clang it
// is a vector extension type, so the compiler emits whatever vector instructions the enclosing
// function's target allows (SSE2 by default, AVX2 or AVX-512 inside functions compiled for them,
// see block.hpp); other compilers get the same operations as plain loops over an array. No
// intrinsics: the maths is written once, in terms of these operators.
//
// Every function is always-inline: the operators must be compiled inside the (possibly
// ISA-specific) caller, never called across an ABI boundary.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace aerialswing {
namespace simd {


#if (defined(__GNUC__) || defined(__clang__)) && !defined(AERIALSWING_NO_VECTOR_EXT)
#define AERIALSWING_LANES_EXT 1
#define AERIALSWING_LANE inline __attribute__((always_inline))
#else
#define AERIALSWING_LANE inline
#endif

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // all of it is inlined; no vector crosses a call
#endif

#ifdef AERIALSWING_LANES_EXT
/// Per-lane truth values, held as 1.0 / 0.0 in a double vector: every operation on them is then a
/// double comparison feeding a blend or a multiply, which every x86 vector ISA has (an integer
/// mask vector from a comparison is lowered lane by lane to scalar code by GCC 12 for AVX-512).
template <int W>
struct Mask {
  typedef double Vec __attribute__((vector_size(8 * W)));
  typedef std::int64_t Idx __attribute__((vector_size(8 * W)));  // shuffle indices
  Vec m;
};

template <int W>
struct Lanes {
  typedef double Vec __attribute__((vector_size(8 * W)));
  Vec v;
  static AERIALSWING_LANE Lanes splat(double x) {
    Lanes r;
    r.v = Vec{} + x;
    return r;
  }
  static AERIALSWING_LANE Lanes load(const double* p) {
    Lanes r;
    std::memcpy(&r.v, p, sizeof(r.v));
    return r;
  }
  AERIALSWING_LANE void store(double* p) const { std::memcpy(p, &v, sizeof(v)); }
};

template <int W>
AERIALSWING_LANE Lanes<W> mk(typename Lanes<W>::Vec v) {
  Lanes<W> r;
  r.v = v;
  return r;
}
template <int W>
AERIALSWING_LANE Mask<W> mkm(typename Mask<W>::Vec m) {
  Mask<W> r;
  r.m = m;
  return r;
}

#define AERIALSWING_LANES_BINOP(OP)                                                           \
  template <int W>                                                                            \
  AERIALSWING_LANE Lanes<W> operator OP(Lanes<W> a, Lanes<W> b) { return mk<W>(a.v OP b.v); } \
  template <int W>                                                                            \
  AERIALSWING_LANE Lanes<W> operator OP(Lanes<W> a, double b) { return mk<W>(a.v OP b); }     \
  template <int W>                                                                            \
  AERIALSWING_LANE Lanes<W> operator OP(double a, Lanes<W> b) { return mk<W>(a OP b.v); }
AERIALSWING_LANES_BINOP(+)
AERIALSWING_LANES_BINOP(-)
AERIALSWING_LANES_BINOP(*)
AERIALSWING_LANES_BINOP(/)
#undef AERIALSWING_LANES_BINOP
template <int W>
AERIALSWING_LANE Lanes<W> operator-(Lanes<W> a) { return mk<W>(-a.v); }
template <int W>
AERIALSWING_LANE Lanes<W>& operator+=(Lanes<W>& a, Lanes<W> b) { a.v += b.v; return a; }

// `cmp ? one : one - one` with `one` made opaque to the optimiser (an empty asm) stays a
// compare-and-blend; with literal constants GCC 12 turns it into a conversion that it then
// lowers lane by lane to scalar code.
#if defined(__x86_64__) || defined(__i386__)
#define AERIALSWING_OPAQUE(x) __asm__("" : "+x"(x))
#else
#define AERIALSWING_OPAQUE(x) (void)0
#endif
#define AERIALSWING_LANES_CMP(OP)                                                         \
  template <int W>                                                                        \
  AERIALSWING_LANE Mask<W> operator OP(Lanes<W> a, Lanes<W> b) {                          \
    typedef typename Lanes<W>::Vec V;                                                     \
    V one = V{} + 1.0;                                                                    \
    AERIALSWING_OPAQUE(one);                                                              \
    return mkm<W>(a.v OP b.v ? one : one - one);                                          \
  }                                                                                       \
  template <int W>                                                                        \
  AERIALSWING_LANE Mask<W> operator OP(Lanes<W> a, double b) {                            \
    typedef typename Lanes<W>::Vec V;                                                     \
    V one = V{} + 1.0;                                                                    \
    AERIALSWING_OPAQUE(one);                                                              \
    return mkm<W>(a.v OP b ? one : one - one);                                            \
  }
AERIALSWING_LANES_CMP(<)
AERIALSWING_LANES_CMP(<=)
AERIALSWING_LANES_CMP(>)
AERIALSWING_LANES_CMP(>=)
AERIALSWING_LANES_CMP(==)
#undef AERIALSWING_LANES_CMP

template <int W>
AERIALSWING_LANE Mask<W> operator&(Mask<W> a, Mask<W> b) { return mkm<W>(a.m * b.m); }
template <int W>
AERIALSWING_LANE Mask<W> operator|(Mask<W> a, Mask<W> b) {
  return mkm<W>(a.m > b.m ? a.m : b.m);
}
template <int W>
AERIALSWING_LANE Mask<W> operator~(Mask<W> a) { return mkm<W>(1.0 - a.m); }
template <int W>
AERIALSWING_LANE Mask<W>& operator&=(Mask<W>& a, Mask<W> b) { return a = a & b; }
template <int W>
AERIALSWING_LANE Mask<W>& operator|=(Mask<W>& a, Mask<W> b) { return a = a | b; }
template <int W>
AERIALSWING_LANE Mask<W> mask_all(bool x) {
  return mkm<W>(typename Mask<W>::Vec{} + (x ? 1.0 : 0.0));
}

/// m ? a : b per lane.
template <int W>
AERIALSWING_LANE Lanes<W> select(Mask<W> m, Lanes<W> a, Lanes<W> b) {
  return mk<W>(m.m > 0.5 ? a.v : b.v);
}
/// |a| as max(a, -a) (a NaN stays NaN; -0.0 may stay -0.0: only sums and comparisons use it).
template <int W>
AERIALSWING_LANE Lanes<W> vabs(Lanes<W> a) {
  const typename Lanes<W>::Vec n = -a.v;
  return mk<W>(a.v > n ? a.v : n);
}
/// The scalar kernels' min/max: `a < b ? a : b` (x86 minpd/maxpd have exactly this semantics).
template <int W>
AERIALSWING_LANE Lanes<W> vmin(Lanes<W> a, Lanes<W> b) { return mk<W>(a.v < b.v ? a.v : b.v); }
template <int W>
AERIALSWING_LANE Lanes<W> vmax(Lanes<W> a, Lanes<W> b) { return mk<W>(a.v > b.v ? a.v : b.v); }
/// x, y, z lanes of W consecutive rows of a row-major (., 3) array: p[3 l + c] for lane l.
/// Three vector loads and two two-source shuffles per component (vpermt2pd on AVX-512).
template <int W>
AERIALSWING_LANE void deinterleave3(const double* p, Lanes<W>& x, Lanes<W>& y, Lanes<W>& z) {
  typedef typename Lanes<W>::Vec V;
  V v0, v1, v2;
  std::memcpy(&v0, p, sizeof(V));
  std::memcpy(&v1, p + W, sizeof(V));
  std::memcpy(&v2, p + 2 * W, sizeof(V));
#if defined(__clang__)
#define AERIALSWING_SHUF(a, b, ...) __builtin_shufflevector(a, b, __VA_ARGS__)
#else
#define AERIALSWING_SHUF(a, b, ...) __builtin_shuffle(a, b, typename Mask<W>::Idx{__VA_ARGS__})
#endif
  if constexpr (W == 8) {
    x.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 0, 3, 6, 9, 12, 15, 0, 0), v2, 0, 1, 2, 3, 4, 5, 10, 13);
    y.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 1, 4, 7, 10, 13, 0, 0, 0), v2, 0, 1, 2, 3, 4, 8, 11, 14);
    z.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 2, 5, 8, 11, 14, 0, 0, 0), v2, 0, 1, 2, 3, 4, 9, 12, 15);
  } else if constexpr (W == 4) {
    x.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 0, 3, 6, 0), v2, 0, 1, 2, 5);
    y.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 1, 4, 7, 0), v2, 0, 1, 2, 6);
    z.v = AERIALSWING_SHUF(AERIALSWING_SHUF(v0, v1, 2, 5, 0, 0), v2, 0, 1, 4, 7);
  } else if constexpr (W == 2) {
    x.v = AERIALSWING_SHUF(v0, v1, 0, 3);
    y.v = AERIALSWING_SHUF(v0, v2, 1, 2);
    z.v = AERIALSWING_SHUF(v1, v2, 0, 3);
  } else {
    for (int l = 0; l < W; ++l) {
      x.v[l] = p[3 * l];
      y.v[l] = p[3 * l + 1];
      z.v[l] = p[3 * l + 2];
    }
  }
#undef AERIALSWING_SHUF
}

/// Bit l set when lane l is true.
template <int W>
AERIALSWING_LANE unsigned bits(Mask<W> a) {
  if constexpr (W == 4) {  // masks hold 1.0 / 0.0: sum of lane l times 2^l, exact
    typedef typename Mask<W>::Vec V;
    V v = a.m * V{1.0, 2.0, 4.0, 8.0};
#if defined(__clang__)
    V h = __builtin_shufflevector(v, v, 2, 3, 0, 1);
#else
    V h = __builtin_shuffle(v, typename Mask<W>::Idx{2, 3, 0, 1});
#endif
    v = v + h;
    return static_cast<unsigned>(v[0] + v[1]);
  } else {
    unsigned r = 0;
    for (int l = 0; l < W; ++l) r |= (a.m[l] > 0.5 ? 1u : 0u) << l;
    return r;
  }
}
template <int W>
AERIALSWING_LANE bool any(Mask<W> a) {
  if constexpr (W == 4) {
    // horizontal maximum (masks hold 1.0 / 0.0) by one shuffle of the halves: a shorter chain
    // than lane by lane before the branch that usually depends on it (measured ~2 ns per
    // primitive of check_batch, docs/primitives.md section 6)
    typedef typename Mask<W>::Vec V;
#if defined(__clang__)
    V h = __builtin_shufflevector(a.m, a.m, 2, 3, 0, 1);
#else
    V h = __builtin_shuffle(a.m, typename Mask<W>::Idx{2, 3, 0, 1});
#endif
    h = h > a.m ? h : a.m;
    return (h[0] > h[1] ? h[0] : h[1]) > 0.5;
  } else {
    double r = 0.0;
    for (int l = 0; l < W; ++l) r = a.m[l] > r ? a.m[l] : r;
    return r > 0.5;
  }
}

#else  // portable fallback: the same operations as loops over an array

template <int W>
struct Mask {
  bool m[W];
};
template <int W>
struct Lanes {
  double v[W];
  static Lanes splat(double x) {
    Lanes r;
    for (int l = 0; l < W; ++l) r.v[l] = x;
    return r;
  }
  static Lanes load(const double* p) {
    Lanes r;
    std::memcpy(r.v, p, sizeof(r.v));
    return r;
  }
  void store(double* p) const { std::memcpy(p, v, sizeof(v)); }
};
#define AERIALSWING_LANES_BINOP(OP)                                                        \
  template <int W>                                                                         \
  inline Lanes<W> operator OP(Lanes<W> a, Lanes<W> b) {                                    \
    for (int l = 0; l < W; ++l) a.v[l] = a.v[l] OP b.v[l];                                 \
    return a;                                                                              \
  }                                                                                        \
  template <int W>                                                                         \
  inline Lanes<W> operator OP(Lanes<W> a, double b) { return a OP Lanes<W>::splat(b); }    \
  template <int W>                                                                         \
  inline Lanes<W> operator OP(double a, Lanes<W> b) { return Lanes<W>::splat(a) OP b; }
AERIALSWING_LANES_BINOP(+)
AERIALSWING_LANES_BINOP(-)
AERIALSWING_LANES_BINOP(*)
AERIALSWING_LANES_BINOP(/)
#undef AERIALSWING_LANES_BINOP
template <int W>
inline Lanes<W> operator-(Lanes<W> a) {
  for (int l = 0; l < W; ++l) a.v[l] = -a.v[l];
  return a;
}
template <int W>
inline Lanes<W>& operator+=(Lanes<W>& a, Lanes<W> b) { return a = a + b; }
#define AERIALSWING_LANES_CMP(OP)                                                          \
  template <int W>                                                                         \
  inline Mask<W> operator OP(Lanes<W> a, Lanes<W> b) {                                     \
    Mask<W> r;                                                                             \
    for (int l = 0; l < W; ++l) r.m[l] = a.v[l] OP b.v[l];                                 \
    return r;                                                                              \
  }                                                                                        \
  template <int W>                                                                         \
  inline Mask<W> operator OP(Lanes<W> a, double b) { return a OP Lanes<W>::splat(b); }
AERIALSWING_LANES_CMP(<)
AERIALSWING_LANES_CMP(<=)
AERIALSWING_LANES_CMP(>)
AERIALSWING_LANES_CMP(>=)
AERIALSWING_LANES_CMP(==)
#undef AERIALSWING_LANES_CMP
template <int W>
inline Mask<W> operator&(Mask<W> a, Mask<W> b) {
  for (int l = 0; l < W; ++l) a.m[l] = a.m[l] && b.m[l];
  return a;
}
template <int W>
inline Mask<W> operator|(Mask<W> a, Mask<W> b) {
  for (int l = 0; l < W; ++l) a.m[l] = a.m[l] || b.m[l];
  return a;
}
template <int W>
inline Mask<W> operator~(Mask<W> a) {
  for (int l = 0; l < W; ++l) a.m[l] = !a.m[l];
  return a;
}
template <int W>
inline Mask<W>& operator&=(Mask<W>& a, Mask<W> b) { return a = a & b; }
template <int W>
inline Mask<W>& operator|=(Mask<W>& a, Mask<W> b) { return a = a | b; }
template <int W>
inline Mask<W> mask_all(bool x) {
  Mask<W> r;
  for (int l = 0; l < W; ++l) r.m[l] = x;
  return r;
}
template <int W>
inline Lanes<W> select(Mask<W> m, Lanes<W> a, Lanes<W> b) {
  for (int l = 0; l < W; ++l) a.v[l] = m.m[l] ? a.v[l] : b.v[l];
  return a;
}
template <int W>
inline Lanes<W> vabs(Lanes<W> a) {
  for (int l = 0; l < W; ++l) a.v[l] = std::fabs(a.v[l]);
  return a;
}
template <int W>
inline Lanes<W> vmin(Lanes<W> a, Lanes<W> b) {
  for (int l = 0; l < W; ++l) a.v[l] = a.v[l] < b.v[l] ? a.v[l] : b.v[l];
  return a;
}
template <int W>
inline Lanes<W> vmax(Lanes<W> a, Lanes<W> b) {
  for (int l = 0; l < W; ++l) a.v[l] = a.v[l] > b.v[l] ? a.v[l] : b.v[l];
  return a;
}
template <int W>
inline unsigned bits(Mask<W> a) {
  unsigned r = 0;
  for (int l = 0; l < W; ++l) r |= (a.m[l] ? 1u : 0u) << l;
  return r;
}
template <int W>
inline bool any(Mask<W> a) { return bits(a) != 0; }
template <int W>
inline void deinterleave3(const double* p, Lanes<W>& x, Lanes<W>& y, Lanes<W>& z) {
  for (int l = 0; l < W; ++l) {
    x.v[l] = p[3 * l];
    y.v[l] = p[3 * l + 1];
    z.v[l] = p[3 * l + 2];
  }
}

#endif

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace simd
}  // namespace aerialswing
