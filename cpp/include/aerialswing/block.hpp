// aerialswing core: block fast path of check_batch (host only, not AERIALSWING_HD).
//
// check() spends most of its instructions on root-level set-up (u = a - g, f^2 and its Bernstein
// form, position polynomials, jerk ranges) done one primitive at a time in scalar code. Here the
// same set-up (the shared templates of feasibility.hpp) runs for W primitives at once in
// structure-of-arrays form (simd::Lanes<W>), and each lane is PROVEN feasible, or left alone, by
// certified branch-free tests:
//
//   thrust        Bernstein bounds of f^2, and one uniform de Casteljau halving of f^2 (all
//                 lanes at once, only when some lane still needs it);
//   body rate     the cheap test w_max^2 f_low^2 > max |j|^2 (docs/primitives.md section 2), then
//                 the Bernstein bound of E = w_max^2 f^2 - |j|^2 (halved once when needed);
//   half-spaces   Bernstein bound of n . p - d, halved once when needed;
//   vel./accel.   Bernstein bounds per axis and side, subdivided up to kBoxLevels;
//   spheres       bounding box of the position Bernstein coefficients, then (4-lane versions)
//                 the degree-10 slack |p - c|^2 - r^2 piece by piece (halved depth first where
//                 needed, to 1/16 of T), last, for the lanes every other test proved;
//   boxes         the root test of check_box.
//
// A lane is reported FEASIBLE only if every enabled test proves it; every other lane (violated,
// undecided, non-finite, or simply not proven here) is checked by the scalar check(), so
// violations, witnesses and INDETERMINATE are exactly the scalar path's. It gets the block's
// root-level set-up (u = a - g, f^2 and its Bernstein form, the position quintics: the same
// templates, so the same values bit for bit) through detail::SetupLanes and check_given instead of
// computing it again, and whether the block proved the thrust check (then its certificates,
// which would find it satisfied, are skipped). Soundness: the same
// rounding rules as the certificate (docs/primitives.md section 3): every coefficient is within
// k eps A of the exact one (A the absolute-value size, k < 100), subdivision halvings are convex
// combinations, and a bound must clear margin = 1e-12 A. To agree with check() on status, the
// block also requires each exact slack to exceed the scalar certificate's indeterminate band
// (so check() could not have stopped undecided there): bound > margin + band.
//
// Non-finite input: every lane's 19 numbers are summed (NaN or inf makes the sum non-finite) and
// the absolute-value sizes of the polynomials used must stay below 1e300 (no overflow anywhere),
// else the lane goes to check(), which reports NOT_FINITE/INDETERMINATE. Limits or gravity that
// are not finite disable the block path for the whole batch.
//
// Instruction set: no intrinsics. Lanes<W> is a vector-extension type; the block driver is
// compiled for AVX2 (W = 4) and for baseline x86-64 / SSE2 (W = 2), and the AVX2 one is chosen
// at run time where the CPU has it (GCC/Clang on x86-64; elsewhere the baseline one). An AVX-512
// version (W = 8) was measured slower on the development machine and is not built (see
// docs/primitives.md section 6). Which lanes the block proves may depend on W (some bounds are
// tightened only when another lane of the same vector needs it), never the results: a lane not
// proven gets check()'s answer, which is FEASIBLE too. -ffp-contract=off: no fused multiply-add.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "feasibility.hpp"
#include "lanes.hpp"
#include "primitive.hpp"

// Runtime instruction-set dispatch (GCC / Clang on x86-64): the block driver is compiled twice, for
// AVX2 (4 lanes a vector) and baseline x86-64 / SSE2 (2), chosen once per batch. Elsewhere: the
// baseline version only.
#if defined(__x86_64__) && !defined(__CUDACC__) && !defined(AERIALSWING_NO_ISA_DISPATCH) && \
    (defined(__GNUC__) || defined(__clang__))
#define AERIALSWING_ISA_DISPATCH 1
#endif

namespace aerialswing {
namespace block {

/// Primitives per block (the gather and the result bits); the lanes of one vector are W <= kBlock
/// of them (4 for AVX2, 2 for SSE2), several vectors per block.
constexpr int kBlock = 8;

/// Levels of uniform subdivision of the velocity and acceleration boxes (f^2, the half-space
/// slacks and the body rate's E = w^2 f^2 - |j|^2 are halved once, halving_bounds; measured:
/// deeper levels there prove more lanes but cost more than they save, docs/primitives.md
/// section 6).
constexpr int kBoxLevels = 2;

/// Per-batch constants of the block path.
struct Plan {
  bool usable = false;  // false: every primitive goes to check()
  const Limits* lim = nullptr;
  double g[3] = {0, 0, 0};
  bool need_f = false;
  bool need_axis[3] = {false, false, false};
  // decide certain ACCELERATION and BODY_RATE statuses too (check_batch's exact_witness = false)
  bool decide = false;
};

inline bool finite(double x) { return x - x == 0.0; }

/// Constants of the block path; usable only when every limit the scalar check reads is finite
/// (otherwise check() reports NOT_FINITE, which the block must not pre-empt).
inline Plan make_plan(const double (&g)[3], const Limits& lim) {
  Plan p;
  p.lim = &lim;
  for (int k = 0; k < 3; ++k) p.g[k] = g[k];
  bool ok = finite(g[0]) && finite(g[1]) && finite(g[2]);
  if (lim.check_thrust) ok = ok && finite(lim.thrust_min) && finite(lim.thrust_max);
  if (lim.check_body_rate) ok = ok && finite(lim.body_rate_max);
  for (int k = 0; k < 3; ++k) {
    if (lim.check_velocity)
      ok = ok && !std::isnan(lim.velocity_min[k]) && !std::isnan(lim.velocity_max[k]);
    if (lim.check_acceleration)
      ok = ok && !std::isnan(lim.acceleration_min[k]) && !std::isnan(lim.acceleration_max[k]);
  }
  for (int h = 0; h < lim.n_halfspaces; ++h) {
    const HalfSpace& hs = lim.halfspaces[h];
    ok = ok && finite(hs.normal[0]) && finite(hs.normal[1]) && finite(hs.normal[2]) &&
         finite(hs.offset);
    for (int k = 0; k < 3; ++k) p.need_axis[k] = p.need_axis[k] || hs.normal[k] != 0.0;
  }
  for (int h = 0; h < lim.n_spheres; ++h) {
    const Sphere& s = lim.spheres[h];
    ok = ok && finite(s.center[0]) && finite(s.center[1]) && finite(s.center[2]) &&
         finite(s.radius);
  }
  for (int h = 0; h < lim.n_boxes; ++h)
    for (int k = 0; k < 3; ++k) ok = ok && finite(lim.boxes[h].lo[k]) && finite(lim.boxes[h].hi[k]);
  if (lim.n_spheres > 0 || lim.n_boxes > 0) p.need_axis[0] = p.need_axis[1] = p.need_axis[2] = true;
  p.need_f = lim.check_thrust || lim.check_body_rate;
  p.usable = ok;
  return p;
}

template <int N, int W>
AERIALSWING_LANE void lanes_minmax(const simd::Lanes<W> (&b)[N + 1], simd::Lanes<W>& lo,
                                   simd::Lanes<W>& hi) {
  lo = hi = b[0];
  for (int i = 1; i <= N; ++i) {
    lo = vmin(b[i], lo);
    hi = vmax(b[i], hi);
  }
}

/// de Casteljau halving of every lane at once: 0.5 (a + b) is a convex combination (one rounding;
/// finite input below 1e300 cannot overflow).
template <int N, int W>
AERIALSWING_LANE void lanes_split(const simd::Lanes<W> (&b)[N + 1], simd::Lanes<W> (&left)[N + 1],
                                  simd::Lanes<W> (&right)[N + 1]) {
  simd::Lanes<W> w[N + 1];
  for (int i = 0; i <= N; ++i) w[i] = b[i];
  left[0] = w[0];
  right[N] = w[N];
  for (int r = 1; r <= N; ++r) {
    for (int k = 0; k <= N - r; ++k) w[k] = 0.5 * (w[k] + w[k + 1]);
    left[r] = w[0];
    right[N - r] = w[N - r];
  }
}

/// One uniform de Casteljau halving of every lane at once (the one level of subdivision of f^2,
/// of the half-spaces and of E: deeper levels were measured to cost more than they save,
/// docs/primitives.md section 6): lo/hi the minimum and maximum coefficient over both halves
/// (tighter bounds of the polynomial), mid the halves' common end coefficient (the value at
/// s = 1/2 up to rounding, for recognising certain violations). The halves are local arrays,
/// nothing is kept (see interval_subdivided).
template <int N, int W>
AERIALSWING_LANE void halving_bounds(const simd::Lanes<W> (&b)[N + 1], simd::Lanes<W>& lo,
                                     simd::Lanes<W>& hi, simd::Lanes<W>& mid) {
  simd::Lanes<W> left[N + 1], right[N + 1];
  lanes_split<N, W>(b, left, right);
  lanes_minmax<N, W>(left, lo, hi);
  for (int i = 0; i <= N; ++i) {
    lo = vmin(right[i], lo);
    hi = vmax(right[i], hi);
  }
  mid = left[N];
}

/// One side of a box limit (lo <= x or x <= hi; an infinite side is no limit): Bernstein bounds
/// bmin/bmax of x with abs-size A, proven with room above the band.
template <int W>
AERIALSWING_LANE simd::Mask<W> interval_proven(simd::Lanes<W> bmin, simd::Lanes<W> bmax,
                                               simd::Lanes<W> A, double lo, double hi);

/// Band of the scalar certificate: max(kBandRelative * scale, 2 margin); the block's threshold
/// for a proven slack is margin + band.
template <int W>
AERIALSWING_LANE simd::Lanes<W> proof_threshold(simd::Lanes<W> band_scale, simd::Lanes<W> margin) {
  const simd::Lanes<W> band = vmax(kBandRelative * band_scale, 2.0 * margin);
  return margin + band;
}

template <int W>
AERIALSWING_LANE simd::Mask<W> interval_proven(simd::Lanes<W> bmin, simd::Lanes<W> bmax,
                                               simd::Lanes<W> A, double lo, double hi) {
  simd::Mask<W> r = simd::mask_all<W>(true);
  if (!(std::isinf(lo) && lo < 0)) {
    const simd::Lanes<W> scale = A + std::fabs(lo);
    r &= (bmin - lo) > proof_threshold(scale, kMarginRelative * scale);
  }
  if (!(std::isinf(hi) && hi > 0)) {
    const simd::Lanes<W> scale = A + std::fabs(hi);
    r &= (hi - bmax) > proof_threshold(scale, kMarginRelative * scale);
  }
  return r;
}

/// Lanes whose value x (a value of the polynomial at s, up to rounding of a few eps A) lies below
/// lo_by or above hi_by (the limits moved out by 2 margin + band, see interval_subdivided): the
/// exact polynomial is beyond the limit by more than margin + band there, so check()'s
/// check_interval reports a violation (docs/primitives.md section 2: a slack below -band at a
/// point is a violation its search finds). Newly violated lanes get s as their witness abscissa.
template <int W>
AERIALSWING_LANE void note_beyond(simd::Lanes<W> x, double s, simd::Lanes<W> lo_by,
                                  simd::Lanes<W> hi_by, simd::Mask<W>& violated,
                                  simd::Lanes<W>& at) {
  const simd::Mask<W> v = ((x < lo_by) | (x > hi_by)) & ~violated;
  at = select(v, simd::Lanes<W>::splat(s), at);
  violated |= v;
}

/// De Casteljau halving of b into left and right, folded into lo/hi (the minimum and maximum so
/// far).
template <int N, int W>
AERIALSWING_LANE void halves_minmax(const simd::Lanes<W> (&b)[N + 1], simd::Lanes<W> (&left)[N + 1],
                                    simd::Lanes<W> (&right)[N + 1], simd::Lanes<W>& lo,
                                    simd::Lanes<W>& hi) {
  lanes_split<N, W>(b, left, right);
  for (int i = 0; i <= N; ++i) {
    lo = vmin(left[i], lo);
    hi = vmax(left[i], hi);
  }
  for (int i = 0; i <= N; ++i) {
    lo = vmin(right[i], lo);
    hi = vmax(right[i], hi);
  }
}

/// interval_proven for the Bernstein coefficients b of x, subdivided (up to Levels <= 2) while
/// some lane of `active` is neither proven nor `violated` (without `detect`: while some lane of
/// `active` is not proven; the velocity box). With `detect`, `violated` (or-ed into): lanes with
/// a value of x certainly beyond a side (note_beyond) at a piece end of the subdivision (s = 1/2,
/// then 1/4 and 3/4: where the planner's interior overshoots are; its ends lie inside the box,
/// and testing them cost more than it found); `at`: the abscissa of the first such value found
/// for each of them.
/// The pieces are local arrays, level 2 one half at a time, folded into the bounds at once: an
/// earlier version kept every level's pieces in a struct, which went through memory with AVX2's
/// 16 vector registers (the acceleration box was then ~30 % of the block's time on the planner's
/// batch; the same values, bounds and control flow).
template <int N, int Levels, bool detect, int W>
AERIALSWING_LANE simd::Mask<W> interval_subdivided(const simd::Lanes<W> (&b)[N + 1], simd::Lanes<W> A,
                                                   double lo, double hi, simd::Mask<W> active,
                                                   simd::Mask<W>& violated, simd::Lanes<W>& at) {
  static_assert(Levels >= 0 && Levels <= 2, "piece ends are read for levels 1 and 2 only");
  using Lanes = simd::Lanes<W>;
  Lanes bmin, bmax;
  lanes_minmax<N, W>(b, bmin, bmax);
  simd::Mask<W> r = interval_proven<W>(bmin, bmax, A, lo, hi);
  if (Levels == 0 || !any(active & ~r)) return r;
  // the limits moved out by 2 margin + band (an infinite side stays infinite: no test)
  Lanes lo_by = Lanes::splat(lo), hi_by = Lanes::splat(hi);
  if (detect && !(std::isinf(lo) && lo < 0)) {  // (detect: compiled out when false)
    const Lanes scale = A + std::fabs(lo), margin = kMarginRelative * scale;
    lo_by = lo - (proof_threshold(scale, margin) + margin);
  }
  if (detect && !(std::isinf(hi) && hi > 0)) {
    const Lanes scale = A + std::fabs(hi), margin = kMarginRelative * scale;
    hi_by = hi + (proof_threshold(scale, margin) + margin);
  }
  // level 1: [0, 1/2], [1/2, 1]
  Lanes L[N + 1], R[N + 1];
  lanes_split<N, W>(b, L, R);
  Lanes l, h;
  lanes_minmax<N, W>(L, l, h);
  for (int i = 0; i <= N; ++i) {
    l = vmin(R[i], l);
    h = vmax(R[i], h);
  }
  r |= interval_proven<W>(l, h, A, lo, hi);
  if constexpr (detect) {
    note_beyond<W>(L[N], 0.5, lo_by, hi_by, violated, at);
    if (Levels == 1 || !any(active & ~r & ~violated)) return r;
  } else {
    if (Levels == 1 || !any(active & ~r)) return r;
  }
  // level 2: the quarters, each half halved in turn (its pieces folded into the bounds at once)
  Lanes P[N + 1], Q[N + 1];
  lanes_split<N, W>(L, P, Q);
  lanes_minmax<N, W>(P, l, h);
  const Lanes quarter = P[N];
  for (int i = 0; i <= N; ++i) {
    l = vmin(Q[i], l);
    h = vmax(Q[i], h);
  }
  halves_minmax<N, W>(R, P, Q, l, h);
  r |= interval_proven<W>(l, h, A, lo, hi);
  if constexpr (detect) {
    note_beyond<W>(quarter, 0.25, lo_by, hi_by, violated, at);
    note_beyond<W>(P[N], 0.75, lo_by, hi_by, violated, at);
  }
  return r;
}


/// Deepest halving level of the position quintics for the sphere test (pieces 1/16 of [0, T];
/// on the planner's batch deeper levels prove nothing more).
constexpr int kSphereLevels = 4;

/// (at namespace scope: a constexpr local of an inlined function is built at run time on each call)
constexpr detail::SquareWeights5 kSquareWeights5{};

/// The sphere slack |p - c|^2 - r^2 on one piece, from the piece's D (Bernstein coefficients of
/// p - c on it, degree 5 per axis) by detail::sphere_slack_bernstein's formula (degree 10 in the
/// piece's own s): proven when min QB > `need` = margin + threshold. Rounding: every |D_k,i| <= M_k
/// = sum_i |p_k,i| + |c_k| and each is within (k + levels) eps M_k of the exact piece of p - c, so
/// each QB_m is within ~250 eps A of the exact piece's (A = sum_k M_k^2 + r^2), far inside
/// margin = 1e-12 A: the exact slack exceeds the threshold on the piece.
template <int W>
AERIALSWING_LANE simd::Mask<W> sphere_slack_piece(const simd::Lanes<W> (&D)[3][6], double r2,
                                                  simd::Lanes<W> need) {
  using Lanes = simd::Lanes<W>;
  Lanes QB[11];
  for (int m = 0; m <= 10; ++m) QB[m] = Lanes::splat(-r2);
  for (int i = 0; i <= 5; ++i)
    for (int j = i; j <= 5; ++j)
      QB[i + j] += kSquareWeights5.w[i][j] * ((D[0][i] * D[0][j] + D[1][i] * D[1][j]) + D[2][i] * D[2][j]);
  Lanes lo = QB[0];
  for (int m = 1; m <= 10; ++m) lo = vmin(QB[m], lo);
  return lo > need;
}

/// The sphere slack piece by piece (sphere_slack_piece): the whole trajectory first, then halvings
/// of D = PB - c (convex combinations: each level adds one rounding of size eps M), depth first,
/// of the pieces that some lane of `active` still needs (not proven on the piece or an enclosing
/// one), down to kSphereLevels; a lane is proven when every piece it needed was proven.
template <int W>
AERIALSWING_LANE simd::Mask<W> sphere_pieces(const simd::Lanes<W> (&PB)[3][6],
                                             const double (&center)[3], double r2,
                                             simd::Lanes<W> need, simd::Mask<W> active) {
  using Lanes = simd::Lanes<W>;
  using Mask = simd::Mask<W>;
  struct Piece {
    Lanes D[3][6];
    Mask need;  // lanes for which this piece is not proven by an enclosing piece
    int depth;
  };
  Piece stack[kSphereLevels + 2];
  int top = 1;
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 6; ++i) stack[0].D[k][i] = PB[k][i] - center[k];
  stack[0].need = active;
  stack[0].depth = 0;
  Mask failed = simd::mask_all<W>(false);
  while (top > 0) {
    Piece& p = stack[--top];
    const Mask left_over = p.need & ~failed & ~sphere_slack_piece<W>(p.D, r2, need);
    if (!any(left_over)) continue;
    if (p.depth == kSphereLevels) {
      failed |= left_over;
      if (!any(active & ~failed)) break;
      continue;
    }
    // halve p: its right half stays in its slot, the left half (examined first) goes above it
    // (lanes_split copies its input first: output and input may alias)
    Piece& left = stack[top + 1];
    for (int k = 0; k < 3; ++k) lanes_split<5, W>(p.D[k], left.D[k], p.D[k]);
    p.need = left.need = left_over;
    p.depth = left.depth = p.depth + 1;
    top += 2;
  }
  return active & ~failed;
}

/// Body rate proven from a lower bound `lo` of the computed E = w^2 f^2 - |j|^2 (rounding margin
/// `margin`) and a proven lower bound f2_low of f^2: q = f^2 E + (u . j)^2 >= f2_low (lo - margin),
/// required beyond b4 = 4 x the degree-12 certificate's band (as the cheap test).
template <int W>
AERIALSWING_LANE simd::Mask<W> rate_proven_by(simd::Lanes<W> lo, simd::Lanes<W> margin,
                                              simd::Lanes<W> f2_low, simd::Lanes<W> b4) {
  const simd::Lanes<W> e_low = lo - margin;
  return (f2_low > 0.0) & (e_low > 0.0) & (f2_low * e_low > b4);
}

/// Proof for W primitives given field by field (f[3 q + k] for p0, v0, a0, alpha, beta, gamma,
/// q = 0..5, and f[18] = duration). Returns bit l set when lane l is proven FEASIBLE. The root-level
/// set-up of check() (u, f^2, positions) is stored into lanes [off, off + W) of `setup`; `stored`
/// says whether all of it was computed (not when the cheap box tests already decided every lane).
/// kDecide (= plan.decide, a template parameter so that the exact mode carries none of its code):
/// also store which lanes are certainly ACCELERATION or BODY_RATE, with a violation time
/// (detail::SetupLanes::decided, decided_witness).
template <int W, bool kDecide>
AERIALSWING_LANE unsigned prove_lanes(const simd::Lanes<W> (&f)[19], const Plan& plan,
                                      detail::SetupLanes& __restrict setup, int off, bool& stored) {
  using Lanes = simd::Lanes<W>;
  using Mask = simd::Mask<W>;
  const Limits& lim = *plan.lim;
  Lanes p0[3], v0[3], a0[3], al[3], be[3], ga[3];
  for (int k = 0; k < 3; ++k) {
    p0[k] = f[k];
    v0[k] = f[3 + k];
    a0[k] = f[6 + k];
    al[k] = f[9 + k];
    be[k] = f[12 + k];
    ga[k] = f[15 + k];
  }
  const Lanes T = f[18];
  // nothing proven yet for check_given (set below where proven; an early return keeps these)
  for (double* flag : {setup.thrust_high_proven, setup.thrust_low_proven, setup.halfspaces_proven,
                       setup.acceleration_proven, setup.velocity_proven,
                       setup.decided})
    Lanes::splat(0.0).store(flag + off);
  // finiteness of the 19 inputs and of the trajectory on [0, T] (check()'s test: a position,
  // velocity, acceleration or jerk beyond the double range is NOT_FINITE): the trajectory's size
  // is finite only if all 19 numbers are (and T > 0 rules out T = -0 and below)
  const Lanes size = detail::trajectory_size(p0, v0, a0, al, be, ga, T);
  Mask ok = ((size - size) == 0.0) & (T > 0.0);
  // check()'s finiteness test of the primitive, for check_given (gravity is finite: else the
  // block is not used)
  select(ok, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.inputs_finite + off);
  const Lanes T2 = T * T, T3 = T2 * T;

  // ---- position polynomials (axes used by half-spaces, spheres, boxes) ----
  Lanes pos[3][6], PB[3][6], pabs[3];
  for (int k = 0; k < 3; ++k) {
    if (!plan.need_axis[k]) continue;  // pos[k], PB[k], pabs[k] unused (never read)
    detail::position_setup(p0[k], v0[k], a0[k], ga[k], be[k], al[k], T, T2, T3, pos[k], pabs[k]);
    poly::power_to_bernstein<5>(pos[k], PB[k]);
    ok &= pabs[k] < 1e300;
    for (int i = 0; i < 6; ++i) {
      pos[k][i].store(setup.pos[k][i] + off);
      PB[k][i].store(setup.PB[k][i] + off);
    }
    pabs[k].store(setup.pabs[k] + off);
  }

  // The lanes still finite here: the thrust and half-space tests below also run (with their
  // subdivision) for those of them that a box test rejects, because check() certifies the thrust
  // and the half-spaces before the boxes (its order decides the status): the flags handed over
  // then let check_given skip those certificates (performance only; see `live` below).
  const Mask live0 = ok;
  // ---- boxes: the root test of check_box (upper bound of the depth below -(margin + band)) ----
  for (int h = 0; h < lim.n_boxes && any(ok); ++h) {
    const Box& bx = lim.boxes[h];
    Lanes scale = Lanes::splat(0.0), ub = Lanes::splat(1e308);
    for (int k = 0; k < 3; ++k) {
      const Lanes m = pabs[k] + (std::fabs(bx.lo[k]) + std::fabs(bx.hi[k]));
      scale = vmax(m, scale);
      Lanes lo, hi;
      lanes_minmax<5, W>(PB[k], lo, hi);
      const Lanes e = vmin(hi - bx.lo[k], bx.hi[k] - lo);
      ub = vmin(e, ub);
    }
    const Lanes margin = kMarginRelative * scale;
    ok &= ub < -proof_threshold(scale, margin);
  }
  // ---- acceleration and velocity boxes: Bernstein bounds per axis and side, subdivided ----
  // every axis and side proven, with room above the band (flags for check_given, stored below)
  Mask acc_ok = simd::mask_all<W>(true), vel_ok = simd::mask_all<W>(true);
  // lanes whose acceleration box is certainly violated, and where (abscissa s)
  Mask acc_violated = simd::mask_all<W>(false);
  Lanes acc_at = Lanes::splat(0.0);
  if (lim.check_acceleration) {
    for (int k = 0; k < 3; ++k) {
      Lanes c[4], b[4];
      detail::acceleration_coefs(a0[k], ga[k], be[k], al[k], T, T2, T3, c);
      poly::power_to_bernstein<3>(c, b);
      const Lanes A = ((vabs(c[0]) + vabs(c[1])) + vabs(c[2])) + vabs(c[3]);
      const Mask finite_A = A < 1e300;
      Mask violated = acc_violated;
      const Mask r = finite_A & interval_subdivided<3, kBoxLevels, kDecide, W>(
                                    b, A, lim.acceleration_min[k], lim.acceleration_max[k], ok,
                                    violated, acc_at);
      acc_violated = acc_violated | (violated & finite_A);
      ok &= r;
      acc_ok &= r;
    }
  }
  if (lim.check_velocity) {
    for (int k = 0; k < 3; ++k) {
      Lanes c[5], b[5];
      detail::velocity_coefs(v0[k], a0[k], ga[k], be[k], al[k], T, T2, T3, c);
      poly::power_to_bernstein<4>(c, b);
      const Lanes A = (((vabs(c[0]) + vabs(c[1])) + vabs(c[2])) + vabs(c[3])) + vabs(c[4]);
      Mask unused_violated = simd::mask_all<W>(false);  // (no violation test: detect = false)
      Lanes unused_at = Lanes::splat(0.0);
      const Mask r = (A < 1e300) & interval_subdivided<4, kBoxLevels, false, W>(
                                       b, A, lim.velocity_min[k], lim.velocity_max[k], ok,
                                       unused_violated, unused_at);
      ok &= r;
      vel_ok &= r;
    }
  }
  select(acc_ok & live0, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.acceleration_proven + off);
  select(vel_ok & live0, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.velocity_proven + off);

  // the cheap tests above decide most failures of planner-like limits: stop if nothing is left
  // (kDecide: unless some lane's acceleration box is certainly violated; the thrust and
  // half-space tests below then decide its status here, which costs less than check() from
  // scratch for each of the vector's lanes)
  stored = !plan.need_f;
  if (!any(ok) && !(kDecide && any(acc_violated & live0))) return 0u;

  Lanes u[3][4], uab[3], uabs2 = Lanes::splat(0.0), F[7], FB[7];
  Mask live = live0;
  Lanes fb_min = Lanes::splat(0.0), fb_max = Lanes::splat(0.0), f2_low = Lanes::splat(0.0);
  if (plan.need_f) {
    detail::thrust_setup(a0, ga, be, al, plan.g, T, T2, T3, u, uab, uabs2, F);
    poly::power_to_bernstein<6>(F, FB);
    lanes_minmax<6, W>(FB, fb_min, fb_max);
    ok &= uabs2 < 1e300;
    live &= uabs2 < 1e300;
    f2_low = fb_min - kMarginRelative * uabs2;  // proven lower bound of f^2 (may be < 0)
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 4; ++i) u[k][i].store(setup.u[k][i] + off);
      uab[k].store(setup.uab[k] + off);
    }
    uabs2.store(setup.uabs2 + off);
    for (int i = 0; i < 7; ++i) {
      F[i].store(setup.F[i] + off);
      FB[i].store(setup.FB[i] + off);
    }
    fb_min.store(setup.fb_min + off);
    fb_max.store(setup.fb_max + off);
    stored = true;
  } else {  // unused; zeros keep the compiler's data-flow analysis simple
    for (int k = 0; k < 3; ++k) {
      uab[k] = Lanes::splat(0.0);
      for (int i = 0; i < 4; ++i) u[k][i] = Lanes::splat(0.0);
    }
    for (int i = 0; i < 7; ++i) F[i] = FB[i] = Lanes::splat(0.0);
  }

  // ---- thrust ----
  Mask thrust_both = simd::mask_all<W>(false);  // both sides proven (check_thrust only)
  if (lim.check_thrust) {
    const double fmin = lim.thrust_min, fmax = lim.thrust_max;
    const double fmin2 = fmin * fmin, fmax2 = fmax * fmax;
    const Lanes margin = kMarginRelative * (uabs2 + fmax2);
    const Lanes thr_hi = proof_threshold(Lanes::splat(2.0 * fmax2), margin);
    const Lanes thr_lo = proof_threshold(Lanes::splat(2.0 * fmin2), margin);
    Mask hi_ok = (fmax2 - fb_max) > thr_hi;
    Mask lo_ok = fmin > 0.0 ? (fb_min - fmin2) > thr_lo : simd::mask_all<W>(true);
    Mask dead = simd::mask_all<W>(false);
    if (any(live & ~(hi_ok & lo_ok))) {
      Lanes lo, hi, mid;
      halving_bounds<6, W>(FB, lo, hi, mid);
      hi_ok |= (fmax2 - hi) > thr_hi;
      if (fmin > 0.0) lo_ok |= (lo - fmin2) > thr_lo;
      f2_low = vmax(lo - kMarginRelative * uabs2, f2_low);
      // the value at s = 1/2 above f_max^2 (or below f_min^2) by more than the margin: violated
      // for sure
      dead |= (mid - fmax2 > margin) | ((fmin2 - mid > margin) & simd::mask_all<W>(fmin > 0.0));
    }
    ok &= hi_ok & lo_ok;
    thrust_both = hi_ok & lo_ok;
    // proven with room above check()'s band: its certificates would find both sides satisfied
    select(hi_ok, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.thrust_high_proven + off);
    select(lo_ok, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.thrust_low_proven + off);
    // f >= f_min proven (with room above the band): f_min^2 is a lower bound of f^2
    if (fmin > 0.0) f2_low = select(lo_ok & (f2_low < fmin2), Lanes::splat(fmin2), f2_low);
  }

  // ---- half-spaces n . p > d ----
  Mask hs_all = simd::mask_all<W>(true);  // every half-space proven (for check_given)
  int h_done = 0;
  for (int h = 0; h < lim.n_halfspaces && any(live); ++h, ++h_done) {
    const HalfSpace& hs = lim.halfspaces[h];
    const double n[3] = {hs.normal[0], hs.normal[1], hs.normal[2]}, d = hs.offset;
    Lanes b[6];
    Lanes A = Lanes::splat(std::fabs(d));
    for (int i = 0; i < 6; ++i) b[i] = Lanes::splat(0.0);
    for (int k = 0; k < 3; ++k) {
      if (n[k] == 0.0) continue;  // only the axes with a nonzero normal (the others not computed)
      for (int i = 0; i < 6; ++i) b[i] = b[i] + n[k] * PB[k][i];
      A = A + std::fabs(n[k]) * pabs[k];
    }
    for (int i = 0; i < 6; ++i) b[i] = b[i] - d;
    const Lanes margin = kMarginRelative * A;
    const Lanes thr = proof_threshold(A, margin);
    Lanes bmin, bmax;
    lanes_minmax<5, W>(b, bmin, bmax);
    Mask hs_ok = bmin > thr;
    // an end value at or below -margin: violated for sure (strict half-space)
    Mask dead = (b[0] < -margin) | (b[5] < -margin);
    if (any(live & ~hs_ok & ~dead)) {
      Lanes lo, hi, mid;
      halving_bounds<5, W>(b, lo, hi, mid);
      hs_ok |= lo > thr;
      dead |= mid < -margin;
    }
    ok &= hs_ok;
    hs_all &= hs_ok;
  }
  if (h_done < lim.n_halfspaces) hs_all = simd::mask_all<W>(false);
  select(hs_all, Lanes::splat(1.0), Lanes::splat(0.0)).store(setup.halfspaces_proven + off);
  // status ACCELERATION for sure: check() certifies the thrust and the half-spaces first (proven
  // here with room above the band: satisfied there), then finds the acceleration box violated
  // (checks before the body rate all proven: for its decision below)
  Mask before_rate = live & hs_all & acc_ok & vel_ok;
  if (lim.check_thrust) before_rate &= thrust_both;
  if (kDecide && lim.check_acceleration) {
    Mask decided = acc_violated & live & hs_all;
    if (lim.check_thrust) decided &= thrust_both;
    select(decided, Lanes::splat(static_cast<double>(Status::kAcceleration)), Lanes::splat(0.0))
        .store(setup.decided + off);
    (acc_at * T).store(setup.decided_witness + off);
  }

  // ---- body rate: the cheap test w_max^2 f_low^2 > max_s |j|^2, then E = w^2 f^2 - |j|^2 > 0 ----
  if (lim.check_body_rate && any(ok)) {
    const double w = lim.body_rate_max, w2 = w * w;
    Lanes jabs2 = Lanes::splat(0.0), jmax2 = Lanes::splat(0.0), dabs = Lanes::splat(0.0);
    Lanes jr[3][3];
    for (int k = 0; k < 3; ++k) {
      Lanes jab, m;
      detail::jerk_range(ga[k], be[k], al[k], T, T2, jr[k], jab, m);
      jabs2 = jabs2 + jab * jab;
      jmax2 = jmax2 + m * m;
      dabs = dabs + uab[k] * jab;
    }
    ok &= jabs2 < 1e300;
    const Lanes margin = kMarginRelative * (w2 * uabs2 + jabs2);
    const Lanes gap = w2 * f2_low - jmax2;
    // check()'s degree-12 slack q >= f^2 (w^2 f^2 - |j|^2) >= f_low^2 gap: require it beyond the
    // band of that certificate (2e-9 w^2 fl^2, at least 2e-12 A12), with a factor 2 to spare
    const Lanes fl = vmax(fb_min, Lanes::splat(0.0));
    const Lanes A12 = uabs2 * (w2 * uabs2 + jabs2) + dabs * dabs;
    const Lanes band12 = 2.0 * kBandRelative * w2 * fl * fl + 3.0 * kMarginRelative * A12;
    Mask rate_ok = (f2_low > 0.0) & (gap > margin) & (f2_low * (gap - margin) > 4.0 * band12);
    if (any(ok & ~rate_ok & (f2_low > 0.0))) {
      // E = w^2 f^2 - |j|^2 >= E_low pointwise (Bernstein bound of its degree-6 form, the
      // scalar check's sufficient test, halved once where needed): then likewise
      // q >= f^2 E >= f_low^2 E_low, required beyond the same band
      Lanes J2[5];
      for (int i = 0; i < 5; ++i) J2[i] = Lanes::splat(0.0);
      for (int k = 0; k < 3; ++k) {
        const Lanes c0 = jr[k][0], c1 = jr[k][1], c2 = jr[k][2];
        J2[0] += c0 * c0;
        J2[1] += 2.0 * (c0 * c1);
        J2[2] += c1 * c1 + 2.0 * (c0 * c2);
        J2[3] += 2.0 * (c1 * c2);
        J2[4] += c2 * c2;
      }
      Lanes E[7], EB[7];
      for (int i = 0; i < 7; ++i) E[i] = i < 5 ? w2 * F[i] - J2[i] : w2 * F[i];
      poly::power_to_bernstein<6>(E, EB);
      Lanes elo, ehi;
      lanes_minmax<6, W>(EB, elo, ehi);
      // (no lambda: it would not inherit the ISA target of the enclosing function)
      const Lanes b4 = 4.0 * band12;
      rate_ok |= rate_proven_by<W>(elo, margin, f2_low, b4);
      if (any(ok & ~rate_ok & (f2_low > 0.0))) {
        Lanes lo, hi, mid;
        halving_bounds<6, W>(EB, lo, hi, mid);
        rate_ok |= rate_proven_by<W>(lo, margin, f2_low, b4);
      }
    }
    if constexpr (kDecide) {
      // status BODY_RATE for sure: check() reaches its body-rate check (everything before it
      // proven here, with room above the band) and, not proving it, tries the direct slack at
      // s = 0 and s = 1 (feasibility.hpp); it is computed here by the same operations on the
      // same numbers (the same bits, -ffp-contract=off), and negative: check() reports the body
      // rate there, or at the failure point of its sufficient test if that comes first
      const Mask open = ok & ~rate_ok & before_rate & (A12 < 1e300);
      if (any(open)) {
        Lanes q[2];
        for (int e = 0; e < 2; ++e) {
          Lanes uu[3], jj[3];
          for (int k = 0; k < 3; ++k) {
            if (e == 0) {  // t = 0: acc_at = a0, jerk_at = gamma exactly
              uu[k] = a0[k] - plan.g[k];
              jj[k] = ga[k];
            } else {  // t = T: the templates of detail::acc_at / jerk_at
              uu[k] = detail::acceleration_value(a0[k], ga[k], be[k], al[k], T) - plan.g[k];
              jj[k] = detail::jerk_value(ga[k], be[k], al[k], T);
            }
          }
          q[e] = detail::body_rate_slack_value<Lanes>(uu, jj, w2);
        }
        const Mask at0 = open & (q[0] < 0.0), at1 = open & ~at0 & (q[1] < 0.0);
        const Mask rate = at0 | at1;
        Lanes code = Lanes::load(setup.decided + off);
        code = select(rate, Lanes::splat(static_cast<double>(Status::kBodyRate)), code);
        code.store(setup.decided + off);
        Lanes wt = Lanes::load(setup.decided_witness + off);
        wt = select(at0, Lanes::splat(0.0), select(at1, T, wt));
        wt.store(setup.decided_witness + off);
      }
    }
    ok &= rate_ok;
  }

  // ---- spheres: bounding box of the position Bernstein coefficients, then the slack piecewise ----
  for (int h = 0; h < lim.n_spheres && any(ok); ++h) {  // last: the costliest proof
    const Sphere& sp = lim.spheres[h];
    const double r = sp.radius;
    Lanes A = Lanes::splat(r * r), dist2 = Lanes::splat(0.0);
    for (int k = 0; k < 3; ++k) {
      const Lanes m = pabs[k] + std::fabs(sp.center[k]);
      A = A + m * m;
      Lanes lo, hi;
      lanes_minmax<5, W>(PB[k], lo, hi);
      const Lanes below = lo - sp.center[k], above = sp.center[k] - hi;
      const Lanes e = select(below > 0.0, below, select(above > 0.0, above, Lanes::splat(0.0)));
      dist2 = dist2 + e * e;
    }
    const Lanes margin = kMarginRelative * A;
    const Lanes thr = proof_threshold(A, margin);
    Mask sp_ok = (dist2 - r * r) > thr;
    // the slack piece by piece: 4-lane versions only (with 2 lanes, measured on the planner's
    // batch, the block then costs more than the scalar checks it saves: 3253 instead of 2940
    // instructions per candidate; without it the block proves nothing there and switches off)
    if constexpr (W >= 4)
      if (any(ok & ~sp_ok))
        sp_ok |= (A < 1e300) & sphere_pieces<W>(PB, sp.center, r * r, margin + thr, ok & ~sp_ok);
    ok &= sp_ok;
  }

  return simd::bits(ok);
}

/// Fields of primitives [i0, i0 + W) (all present) as lanes: (N, 3) arrays with row stride 3 and
/// a duration stride 1 are read with vector loads and shuffles.
template <int W, class Arrays>
AERIALSWING_LANE void load_contiguous(const Arrays& P, std::size_t i0, simd::Lanes<W> (&f)[19]) {
  const double* src[6] = {P.p0.data, P.v0.data, P.a0.data, P.alpha.data, P.beta.data, P.gamma.data};
  for (int q = 0; q < 6; ++q) simd::deinterleave3<W>(src[q] + 3 * i0, f[3 * q], f[3 * q + 1], f[3 * q + 2]);
  f[18] = simd::Lanes<W>::load(P.duration.data + i0);
}

/// One start state for all (p0, v0, a0 broadcast: the planner's batches), coefficients (N, 3) with
/// row stride 3 and a duration stride 1: the start fields splatted, the others as in
/// load_contiguous.
template <int W, class Arrays>
AERIALSWING_LANE void load_one_start(const Arrays& P, std::size_t i0, simd::Lanes<W> (&f)[19]) {
  const double* start[3] = {P.p0.data, P.v0.data, P.a0.data};
  for (int q = 0; q < 3; ++q)
    for (int k = 0; k < 3; ++k) f[3 * q + k] = simd::Lanes<W>::splat(start[q][k]);
  const double* src[3] = {P.alpha.data, P.beta.data, P.gamma.data};
  for (int q = 0; q < 3; ++q)
    simd::deinterleave3<W>(src[q] + 3 * i0, f[9 + 3 * q], f[9 + 3 * q + 1], f[9 + 3 * q + 2]);
  f[18] = simd::Lanes<W>::load(P.duration.data + i0);
}

/// Any views (broadcast rows, a short last block): primitives [i0, i0 + count) copied one by one
/// into structure-of-arrays form (count <= kBlock; missing lanes repeat the last one).
template <class Arrays>
AERIALSWING_LANE void gather(const Arrays& P, std::size_t i0, int count,
                             double (&in)[19][kBlock]) {
  for (int l = 0; l < kBlock; ++l) {
    const std::size_t i = i0 + static_cast<std::size_t>(l < count ? l : count - 1);
    const double* rows[6] = {P.p0.row(i),    P.v0.row(i),   P.a0.row(i),
                             P.alpha.row(i), P.beta.row(i), P.gamma.row(i)};
    for (int q = 0; q < 6; ++q)
      for (int k = 0; k < 3; ++k) in[3 * q + k][l] = rows[q][k];
    in[18][l] = P.duration.at(i);
  }
}

/// Prove primitives [i0, i0 + count) FEASIBLE (count <= kBlock), W lanes at a time; bit l set
/// when i0 + l is proven.
/// `setup` receives check()'s root-level set-up of the W-lane groups whose bits are set in
/// `stored` (bit l for primitive i0 + l).
template <int W, bool kDecide, class Arrays>
AERIALSWING_LANE unsigned prove_block(const Arrays& P, std::size_t i0, int count,
                                      const Plan& plan, detail::SetupLanes& setup,
                                      unsigned& stored) {
  static_assert(kBlock <= detail::kSetupLanes, "set-up lanes for a whole block");
  constexpr unsigned kGroup = (1u << W) - 1u;
  stored = 0u;
  const bool contiguous = count == kBlock && P.p0.stride == 3 && P.v0.stride == 3 &&
                          P.a0.stride == 3 && P.alpha.stride == 3 && P.beta.stride == 3 &&
                          P.gamma.stride == 3 && P.duration.stride == 1;
  const bool one_start = count == kBlock && P.p0.stride == 0 && P.v0.stride == 0 &&
                         P.a0.stride == 0 && P.alpha.stride == 3 && P.beta.stride == 3 &&
                         P.gamma.stride == 3 && P.duration.stride == 1;
  unsigned proven = 0;
  if (contiguous || one_start) {
    for (int off = 0; off < kBlock; off += W) {
      simd::Lanes<W> f[19];
      if (contiguous) load_contiguous<W>(P, i0 + static_cast<std::size_t>(off), f);
      else load_one_start<W>(P, i0 + static_cast<std::size_t>(off), f);
      bool st = false;
      proven |= prove_lanes<W, kDecide>(f, plan, setup, off, st) << off;
      stored |= st ? kGroup << off : 0u;
    }
  } else {
    alignas(64) double in[19][kBlock];
    gather(P, i0, count, in);
    for (int off = 0; off < kBlock; off += W) {
      simd::Lanes<W> f[19];
      for (int q = 0; q < 19; ++q) f[q] = simd::Lanes<W>::load(in[q] + off);
      bool st = false;
      proven |= prove_lanes<W, kDecide>(f, plan, setup, off, st) << off;
      stored |= st ? kGroup << off : 0u;
    }
  }
  return proven;
}

}  // namespace block
}  // namespace aerialswing
