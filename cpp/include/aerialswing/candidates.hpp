// aerialswing core: the planner's per-candidate arithmetic (paper §2.2): hit states from uniform
// random numbers, the hit pose they imply, and each candidate's predicted sweet-spot speed.
//
// Sampling (``hit_candidate``), from 7 uniforms u ∈ [0, 1) per candidate:
//   - end velocity: speed lo + (hi − lo)·u₀, direction uniform on the spherical cap of half-angle
//     `cone` about the desired direction d (uniform in cos θ: cos θ = 1 − (1 − cos cone)·u₁,
//     azimuth 2π·u₂ in the basis (d, e₁, e₂) of ``orthonormal_basis``);
//   - end acceleration uniform in the ball of radius R (direction uniform on the sphere:
//     cos θ = 2u₃ − 1, azimuth 2π·u₅; radius R·∛u₄);
//   - average speed lo + (hi − lo)·u₆;
//   - the hit attitude R from the acceleration at fixed yaw ψ (flatness: R·e₃ = n = (a − g)/‖a − g‖,
//     b₁ = (y_c × n)/‖y_c × n‖ with y_c = (−sin ψ, cos ψ, 0), b₂ = n × b₁ — the ZYX attitude with
//     yaw exactly ψ, as planning/flatness.py's ``attitude_columns``), the CoG position that puts
//     the sweet spot on the ball (ball − R·offset), the face-normal test (R·normal)·d ≥ cos tol,
//     and the duration clip(stretch·‖p_hit − p_start‖ / average speed, lo, hi).
// cos/sin of 2πu and ∛u are evaluated here (``sincos_turns``, ``cbrt_unit``) with +, ×, ÷, √ and
// selects only: within about 1 ulp of the correctly rounded values, the same bits on every
// instruction set (no fused multiply-add: the build uses -ffp-contract=off) and vectorisable,
// where a libm call would be neither.
//
// The planner's draw (``draw_and_solve_range``, host): the uniforms of every candidate from the
// seed — numpy's stream, reproduced in rng.hpp so that plans stay what numpy drew —, the hit
// states, and the approach primitives to them (batch.hpp's solve_fixed_range), fused block by
// block so that each block's uniforms and hit states stay in cache (see planning/sampling.py and
// docs/planning.md §3).
//
// Prediction (``predict_hit_speed``, see planning/hit_speed.py for the derivation): the
// sweet-spot speed along d at the hit of a solved primitive,
//   d·v_spot = d·v + ω·(o × Rᵀd) + ω_r(T)·(Rᵀd)·k,
// with ω the body rate from the end acceleration and jerk and the hit's yaw rate, o = sweet spot − CoG and
// k the racket-rate lever (base frame), ω_r(T) the racket's hit speed for hit time T from a
// non-decreasing table (``racket_speed``: the largest grid speed whose needed time is ≤ T).
//
// Kernels are AERIALSWING_HD: no allocation, no exceptions; the caller owns every buffer.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <vector>

#include "batch.hpp"
#include "config.hpp"
#include "rng.hpp"
#include "verify.hpp"  // status_census, for its parallel pass

namespace aerialswing {

/// max(0, x) that keeps NaN (std::fmax would turn it into 0 and hide a degenerate input).
AERIALSWING_INLINE double nonnegative(double x) { return x < 0.0 ? 0.0 : x; }

/// cos(2πu) and sin(2πu) for u ∈ [0, 1): quadrant q = round(4u), x = u − q/4 ∈ [−1/8, 1/8]
/// (exact: Sterbenz), Taylor series of cos(2πx) and sin(2πx) (|2πx| ≤ π/4: truncation < 1e-18).
AERIALSWING_INLINE void sincos_turns(double u, double& c, double& s) {
  const int q = static_cast<int>(4.0 * u + 0.5);  // u ≥ 0: truncation is the floor
  const double x = u - 0.25 * static_cast<double>(q);
  const double x2 = x * x;
  // coefficients (−1)^k (2π)^n / n!, rounded to double
  const double C =
      1.0 +
      x2 * (-19.739208802178716 +
            x2 * (64.9393940226683 +
                  x2 * (-85.45681720669373 +
                        x2 * (60.24464137187666 +
                              x2 * (-26.4262567833744 +
                                    x2 * (7.903536371318469 +
                                          x2 * (-1.714390711088672 +
                                                x2 * 0.28200596845579123)))))));
  const double S =
      x * (6.283185307179586 +
           x2 * (-41.34170224039976 +
                 x2 * (81.60524927607506 +
                       x2 * (-76.70585975306139 +
                             x2 * (42.058693944897655 +
                                   x2 * (-15.09464257682299 +
                                         x2 * (3.819952584848282 +
                                               x2 * (-0.7181223017785006 +
                                                     x2 * 0.10422916220813984))))))));
  // angle = 2πx + q·π/2: q mod 4 = 0 (C, S), 1 (−S, C), 2 (−C, −S), 3 (S, −C)
  const bool swap = (q & 1) != 0;
  const double cc = swap ? S : C;
  const double ss = swap ? C : S;
  c = ((q + 1) & 2) != 0 ? -cc : cc;
  s = (q & 2) != 0 ? -ss : ss;
}

/// ∛x for x ∈ [0, 1]: scale x into [1/8, 1] by powers 8^k (selects, no exponent bit tricks), a
/// cubic first guess (relative error < 0.6 %), two Halley steps t ← t − t(t³ − x)/(2t³ + x)
/// (cubic convergence: < 1e-20 before rounding).
AERIALSWING_INLINE double cbrt_unit(double x) {
  double scale = 1.0;
  bool c;
  c = x < 0x1p-48; x = c ? x * 0x1p48 : x; scale = c ? scale * 0x1p-16 : scale;
  c = x < 0x1p-24; x = c ? x * 0x1p24 : x; scale = c ? scale * 0x1p-8 : scale;
  c = x < 0x1p-12; x = c ? x * 0x1p12 : x; scale = c ? scale * 0x1p-4 : scale;
  c = x < 0x1p-6; x = c ? x * 0x1p6 : x; scale = c ? scale * 0x1p-2 : scale;
  c = x < 0x1p-3; x = c ? x * 0x1p3 : x; scale = c ? scale * 0x1p-1 : scale;
  double t = 0.34084212176377277 +
             x * (1.458107501261507 + x * (-1.3859067945634969 + x * 0.5921712650386184));
  for (int k = 0; k < 2; ++k) {
    const double t3 = t * t * t;
    t = t - t * (t3 - x) / (2.0 * t3 + x);
  }
  return x == 0.0 ? 0.0 : t * scale;  // 0 stays 0 (the steps only halve a guess for 0)
}

/// Two unit vectors e₁, e₂ completing the unit vector `axis` to a right-handed orthonormal basis
/// (axis, e₁, e₂): e₁ = (h × axis)/‖h × axis‖ with h = e_z, or e_x when axis is within ≈ 26° of
/// ±e_z; e₂ = axis × e₁.
AERIALSWING_INLINE void orthonormal_basis(const double (&axis)[3], double (&e1)[3],
                                          double (&e2)[3]) {
  const bool near_z = !(std::fabs(axis[2]) < 0.9);
  // h × axis for h = e_z: (−a_y, a_x, 0); for h = e_x: (0, −a_z, a_y)
  double u[3] = {near_z ? 0.0 : -axis[1], near_z ? -axis[2] : axis[0], near_z ? axis[1] : 0.0};
  const double inv = 1.0 / std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (double& x : u) x *= inv;
  e1[0] = u[0];
  e1[1] = u[1];
  e1[2] = u[2];
  e2[0] = axis[1] * u[2] - axis[2] * u[1];
  e2[1] = axis[2] * u[0] - axis[0] * u[2];
  e2[2] = axis[0] * u[1] - axis[1] * u[0];
}

/// Everything the sampling transform needs besides the uniforms (see the file comment).
struct SamplingParams {
  double axis[3], e1[3], e2[3];      // desired direction d and its orthonormal complement
  double speed_lo, speed_span;       // hit speed lo + span·u₀
  double cone_span;                  // 1 − cos(cone)
  double acceleration_max;           // R
  double average_lo, average_span;   // average speed lo + span·u₆
  double cos_yaw, sin_yaw;
  double gravity[3];
  double offset[3], normal[3];       // sweet spot − CoG and face normal, base frame
  double ball[3], start[3];          // ball centre, start CoG position
  double path_stretch, duration_lo, duration_hi, cos_tolerance;
};

/// One candidate's hit state and pose.
struct HitCandidate {
  double position[3], velocity[3], acceleration[3];
  double duration;
  bool normal_ok;
};

/// The attitude columns b₁, b₂, n of the hit attitude for end acceleration `a` at yaw (cos, sin),
/// and 1/‖a − g‖.
AERIALSWING_INLINE void hit_attitude(const double (&a)[3], const double (&g)[3], double cy,
                                     double sy, double (&b1)[3], double (&b2)[3], double (&n)[3],
                                     double& inv_thrust) {
  const double nx = a[0] - g[0], ny = a[1] - g[1], nz = a[2] - g[2];
  // y_c × (a − g) has the direction of b₁ without normalising a − g first; one division for
  // both norms: 1/‖a − g‖ = ‖B‖/(‖a − g‖‖B‖), 1/‖B‖ = ‖a − g‖/(‖a − g‖‖B‖)
  const double Bx = cy * nz, By = sy * nz, Bz = -sy * ny - cy * nx;
  const double thrust = std::sqrt(nx * nx + ny * ny + nz * nz);
  const double normB = std::sqrt(Bx * Bx + By * By + Bz * Bz);
  const double both = 1.0 / (thrust * normB);
  const double inv = normB * both, inv1 = thrust * both;
  inv_thrust = inv;
  const double ux = nx * inv, uy = ny * inv, uz = nz * inv;
  const double bx = Bx * inv1, by = By * inv1, bz = Bz * inv1;
  b1[0] = bx;
  b1[1] = by;
  b1[2] = bz;
  b2[0] = uy * bz - uz * by;
  b2[1] = uz * bx - ux * bz;
  b2[2] = ux * by - uy * bx;
  n[0] = ux;
  n[1] = uy;
  n[2] = uz;
}

/// The candidate of uniforms u₀…u₆ (each in [0, 1)).
AERIALSWING_INLINE HitCandidate hit_candidate(const SamplingParams& p, double u0, double u1,
                                              double u2, double u3, double u4, double u5,
                                              double u6) {
  HitCandidate h;
  // velocity: cap of the cone about d, uniform in cos θ
  const double speed = u0 * p.speed_span + p.speed_lo;
  const double cos_cone = 1.0 - u1 * p.cone_span;
  const double sin_cone = std::sqrt(nonnegative(1.0 - cos_cone * cos_cone));
  double cos_phi, sin_phi;
  sincos_turns(u2, cos_phi, sin_phi);
  const double va = speed * cos_cone, vs = speed * sin_cone;
  const double vb = vs * cos_phi, vc = vs * sin_phi;
  for (int k = 0; k < 3; ++k) h.velocity[k] = va * p.axis[k] + vb * p.e1[k] + vc * p.e2[k];
  // acceleration: uniform in the ball
  const double cos_t = u3 * 2.0 - 1.0;
  const double radius = cbrt_unit(u4) * p.acceleration_max;
  const double rho = std::sqrt(nonnegative(1.0 - cos_t * cos_t)) * radius;
  double cos_psi, sin_psi;
  sincos_turns(u5, cos_psi, sin_psi);
  h.acceleration[0] = rho * cos_psi;
  h.acceleration[1] = rho * sin_psi;
  h.acceleration[2] = radius * cos_t;
  // hit pose: attitude from the acceleration, CoG = ball − R·offset, face normal R·normal
  double b1[3], b2[3], n[3], inv_thrust;
  hit_attitude(h.acceleration, p.gravity, p.cos_yaw, p.sin_yaw, b1, b2, n, inv_thrust);
  double along = 0.0, dist2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double o = b1[k] * p.offset[0] + b2[k] * p.offset[1] + n[k] * p.offset[2];
    const double m = b1[k] * p.normal[0] + b2[k] * p.normal[1] + n[k] * p.normal[2];
    h.position[k] = p.ball[k] - o;
    along += m * p.axis[k];
    const double d = h.position[k] - p.start[k];
    dist2 += d * d;
  }
  h.normal_ok = along >= p.cos_tolerance;  // NaN (degenerate attitude): not ok
  // duration: stretched distance / average speed, clipped (NaN stays NaN)
  const double average = u6 * p.average_span + p.average_lo;
  const double T = p.path_stretch * std::sqrt(dist2) / average;
  h.duration = T < p.duration_lo ? p.duration_lo : (T > p.duration_hi ? p.duration_hi : T);
  return h;
}

/// The racket's hit speed for hit time T from the table (needed[j], speeds[j]), j < m, needed
/// non-decreasing: speeds[k] for the largest k with needed[k] ≤ T, 0 if there is none (even the
/// slowest swing does not fit). Branch-free binary search: the same steps for every T.
AERIALSWING_INLINE double racket_speed(const double* needed, const double* speeds, int m,
                                       double T) {
  const double* b = needed;
  int len = m;
  while (len > 1) {
    const int half = len / 2;
    b = b[half] <= T ? b + half : b;  // invariant: entries before b are all ≤ T
    len -= half;
  }
  const int count = static_cast<int>(b - needed) + (*b <= T ? 1 : 0);  // entries ≤ T
  return count > 0 ? speeds[count - 1] : 0.0;
}

/// Everything the hit-speed prediction needs besides the candidate (see the file comment).
struct HitSpeedParams {
  double direction[3], gravity[3];
  double offset[3];   // sweet spot − CoG at the hit, base frame
  double lever[3];    // ∂(sweet spot − CoG)/∂q_r, signed by the swing direction, base frame
  double cos_yaw, sin_yaw;
  // the yaw rate at the hit, ψ̇ = yaw_rate + yaw_per_racket·ω_r (the body turning against the
  // racket: planning/yaw.py); both 0 for a yaw held fixed
  double yaw_rate, yaw_per_racket;
};

/// Predicted sweet-spot speed along d at the hit of one primitive: hit time T, jerk
/// coefficients (alpha, beta, gamma), end velocity v and end acceleration a, racket speed w_r.
AERIALSWING_INLINE double predict_hit_speed(const HitSpeedParams& p, double T,
                                            const double* alpha, const double* beta,
                                            const double* gamma, const double* v,
                                            const double* a, double w_r) {
  const double half_t2 = 0.5 * T * T;
  double j[3];
  for (int k = 0; k < 3; ++k) j[k] = gamma[k] + beta[k] * T + alpha[k] * half_t2;  // j(T)
  const double acc[3] = {a[0], a[1], a[2]};
  double b1[3], b2[3], n[3], inv;
  hit_attitude(acc, p.gravity, p.cos_yaw, p.sin_yaw, b1, b2, n, inv);
  const double* d = p.direction;
  // e = Rᵀd, the desired direction in the base frame
  const double ex = b1[0] * d[0] + b1[1] * d[1] + b1[2] * d[2];
  const double ey = b2[0] * d[0] + b2[1] * d[1] + b2[2] * d[2];
  const double ez = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
  // body rate (ZYX): ṅ = (j − (j·n) n)/‖a − g‖; in the yaw frame n' = Rz(ψ)ᵀn, whose rate is
  // ṅ' = Rz(ψ)ᵀṅ − ψ̇ ẑ × n'; roll φ = −asin(n'_y) (cos φ = √(1 − n'_y²), sin φ = −n'_y), rates
  // φ̇ = −ṅ'_y/cos φ, θ̇ = (n'_z ṅ'_x − n'_x ṅ'_z)/(n'_x² + n'_z²) (= cos²φ), and the body rate
  // (φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ sin φ cos θ, −θ̇ sin φ + ψ̇ cos φ cos θ) with
  // sin θ = n'_x/cos φ, cos θ = n'_z/cos φ
  const double jn = j[0] * n[0] + j[1] * n[1] + j[2] * n[2];
  const double dx = (j[0] - jn * n[0]) * inv, dy = (j[1] - jn * n[1]) * inv,
               dz = (j[2] - jn * n[2]) * inv;
  const double c = p.cos_yaw, s = p.sin_yaw;
  const double psi_rate = p.yaw_rate + p.yaw_per_racket * w_r;
  const double lx = c * n[0] + s * n[1], ly = -s * n[0] + c * n[1];
  const double ldx = c * dx + s * dy + psi_rate * ly, ldy = -s * dx + c * dy - psi_rate * lx;
  const double cos_roll = std::sqrt(nonnegative(1.0 - ly * ly));
  const double tilt2 = lx * lx + n[2] * n[2];
  const double both = 1.0 / (cos_roll * tilt2);  // one division for the two rates
  const double roll_rate = -ldy * tilt2 * both;
  const double pitch_rate = (n[2] * ldx - lx * dz) * cos_roll * both;
  const double by_yaw = psi_rate / cos_roll;
  const double wx = roll_rate - by_yaw * lx, wy = pitch_rate * cos_roll - by_yaw * ly * n[2],
               wz = pitch_rate * ly + psi_rate * n[2];
  // d·R(ω × o) = e·(ω × o) = ω·(o × e)
  const double* o = p.offset;
  const double spin = wx * (o[1] * ez - o[2] * ey) + wy * (o[2] * ex - o[0] * ez) +
                      wz * (o[0] * ey - o[1] * ex);
  const double* k = p.lever;
  const double racket = w_r * (ex * k[0] + ey * k[1] + ez * k[2]);
  return v[0] * d[0] + v[1] * d[1] + v[2] * d[2] + spin + racket;
}

/// The planner's room test (planning/selection.py, ``_stops_inside``): whether a candidate can stop
/// inside the compact swing's room after its hit. From the hit state (p, v, a) of the primitive at
/// T, the free-end recovery of duration D (per axis j = γ + βt, β = 12(v + aD/2)/D³) ends at
/// p + vD/2 + aD²/12, at the start height; D is ``slowdown`` times the shortest the acceleration
/// box allows (peak deceleration 1.5|v_k|/D ≤ deceleration_k), no shorter than ``shortest`` and
/// than the yaw's brake of the ball's kick, max(brake_min, brake_per_speed·speed). The end must
/// lie within ``reach`` of the box [box_lo, box_hi] (Euclidean; inf: no such test) and inside
/// [lo, hi] (the arena's walls less its margin and the recovery's room).
struct StopRoomParams {
  double p0[3], v0[3], a0[3];
  double deceleration[3];
  double slowdown, shortest, brake_per_speed, brake_min, height, reach;
  double box_lo[3], box_hi[3], lo[3], hi[3];
};

AERIALSWING_INLINE bool stops_inside(const StopRoomParams& q, double T, const double* alpha,
                                     const double* beta, const double* gamma, double speed) {
  double p[3], v[3], a[3];
  double D = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double al = alpha[k], be = beta[k], ga = gamma[k];
    p[k] = q.p0[k] + T * (q.v0[k] + T * (q.a0[k] / 2 + T * (ga / 6 + T * (be / 24 + T * al / 120))));
    v[k] = q.v0[k] + T * (q.a0[k] + T * (ga / 2 + T * (be / 6 + T * al / 24)));
    a[k] = q.a0[k] + T * (ga + T * (be / 2 + T * al / 6));
    const double need = 1.5 * std::fabs(v[k]) / q.deceleration[k];
    D = need > D ? need : D;
  }
  D *= q.slowdown;
  D = D > q.shortest ? D : q.shortest;
  const double brake = q.brake_per_speed * (speed > 0.0 ? speed : 0.0);
  const double brake_time = brake > q.brake_min ? brake : q.brake_min;
  D = D > brake_time ? D : brake_time;
  double out2 = 0.0;
  bool inside = true;
  for (int k = 0; k < 3; ++k) {
    const double end = k == 2 ? q.height : p[k] + v[k] * D / 2 + a[k] * D * D / 12;
    const double nearest = end < q.box_lo[k] ? q.box_lo[k] : (end > q.box_hi[k] ? q.box_hi[k] : end);
    out2 += (end - nearest) * (end - nearest);
    inside = inside && end >= q.lo[k] && end <= q.hi[k];
  }
  return inside && out2 <= q.reach * q.reach;   // NaN anywhere: not inside
}

// ---- host batch loops (not AERIALSWING_HD) --------------------------------------------------------

/// ``stops_inside`` of the candidates index[j], j in [b, e), with predicted speeds speed[j], into
/// out[j] (T, alpha, beta, gamma: the (N,) / (N, 3) arrays of every candidate).
inline void stops_inside_range(const StopRoomParams& params, const std::int64_t* __restrict index,
                               const double* __restrict T, const double* __restrict alpha,
                               const double* __restrict beta, const double* __restrict gamma,
                               const double* __restrict speed, std::size_t b, std::size_t e,
                               bool* __restrict out) {
  const StopRoomParams q = params;  // a local copy: the outputs cannot alias it (vectorisable)
  for (std::size_t j = b; j < e; ++j) {
    const std::size_t i = static_cast<std::size_t>(index[j]);
    out[j] = stops_inside(q, T[i], alpha + 3 * i, beta + 3 * i, gamma + 3 * i, speed[j]);
  }
}

/// Candidates [b, e) of uniforms u (7 rows of `row` values: uniform r of candidate i is
/// u[r * row + i]) into (N, 3) position/velocity/acceleration, (N,) duration and normal_ok.
inline void sample_candidates_range(const SamplingParams& params, const double* u,
                                    std::size_t row, std::size_t b, std::size_t e,
                                    double* __restrict position, double* __restrict velocity,
                                    double* __restrict acceleration, double* __restrict duration,
                                    bool* __restrict normal_ok) {
  const SamplingParams p = params;  // a local copy: the outputs cannot alias it (vectorisable)
  const double *__restrict u0 = u, *__restrict u1 = u + row, *__restrict u2 = u + 2 * row,
                           *__restrict u3 = u + 3 * row, *__restrict u4 = u + 4 * row,
                           *__restrict u5 = u + 5 * row, *__restrict u6 = u + 6 * row;
  for (std::size_t i = b; i < e; ++i) {
    const HitCandidate h = hit_candidate(p, u0[i], u1[i], u2[i], u3[i], u4[i], u5[i], u6[i]);
    for (int k = 0; k < 3; ++k) {
      position[3 * i + k] = h.position[k];
      velocity[3 * i + k] = h.velocity[k];
      acceleration[3 * i + k] = h.acceleration[k];
    }
    duration[i] = h.duration;
    normal_ok[i] = h.normal_ok;
  }
}

/// The planner's draw: candidates come in chunks of kDrawChunk; chunk k's uniforms are numpy's
/// ``Generator(PCG64(SeedSequence(seed, spawn_key=(k,)))).random((7, m))`` (m ≤ kDrawChunk its
/// candidates; row r, the r-th uniform of every candidate, is draws r·m … r·m + m − 1).
/// Fixed, so a seed gives the same candidates for any thread count or block split.
constexpr std::size_t kDrawChunk = 8192;
/// Candidates per block of the fused loop: the block's 7 × 512 uniforms (28 KB) and its outputs
/// stay in L1/L2 cache between the generator, the sampling and the solve.
constexpr std::size_t kDrawBlock = 512;

/// The seed as numpy's SeedSequence takes a non-negative int: little-endian 32-bit words ([0] for
/// 0).
struct DrawSeed {
  const std::uint32_t* words;
  int n_words;
};

/// The outputs of draw_and_solve_range, (N, 3) row-major and (N,). `position` may be null: the
/// planner needs the hit positions only for the solve (24 bytes per candidate less to write).
struct DrawOutputs {
  double *position, *velocity, *acceleration, *duration;
  bool* normal_ok;
  double *alpha, *beta, *gamma, *cost;
};

/// Candidates [b, e) of the planner's draw (see kDrawChunk), fused: the uniforms (numpy's stream,
/// rng.hpp), the hit states (sample_candidates_range) and the approach primitives from the start
/// state (params.start, V, A) to the hit states, with their costs (batch.hpp's
/// solve_fixed_range; blocks with a NaN end entry go through solve_batch, which takes NaN as a
/// free end: the same values the planner's separate solve gave). Block by block (kDrawBlock); the seven rows of a chunk are
/// seven jumped-ahead copies of its stream (pcg64_advance), so a block needs only its own
/// uniforms and the seven LCGs run interleaved. No allocation (the block's uniforms and
/// positions: 40 KB of stack).
inline void draw_and_solve_range(const SamplingParams& params, const DrawSeed& seed,
                                 std::size_t count, const double (&V)[3], const double (&A)[3],
                                 std::size_t b, std::size_t e, const DrawOutputs& out) {
  const double P[3] = {params.start[0], params.start[1], params.start[2]};
  double u[7 * kDrawBlock];
  double position[3 * kDrawBlock];  // the block's hit positions when out.position is null
  for (std::size_t x = b; x < e;) {
    const std::size_t k = x / kDrawChunk, chunk_begin = k * kDrawChunk;
    const std::size_t chunk_end =
        count - chunk_begin < kDrawChunk ? count : chunk_begin + kDrawChunk;
    const std::size_t y = e < chunk_end ? e : chunk_end;  // [x, y): this chunk's part of [b, e)
    const std::size_t m = chunk_end - chunk_begin;
    const Pcg64 stream = numpy_pcg64(seed.words, seed.n_words, static_cast<std::uint32_t>(k));
    Pcg64 row[7];
    for (int r = 0; r < 7; ++r) {
      row[r] = stream;
      pcg64_advance(row[r], static_cast<std::uint64_t>(r) * m + (x - chunk_begin));
    }
    for (std::size_t s = x; s < y; s += kDrawBlock) {
      const std::size_t len = y - s < kDrawBlock ? y - s : kDrawBlock;
      for (std::size_t j = 0; j < len; ++j) {
        AERIALSWING_UNROLL
        for (int r = 0; r < 7; ++r) u[r * kDrawBlock + j] = pcg64_double(row[r]);
      }
      double *pf = out.position != nullptr ? out.position + 3 * s : position,
             *vf = out.velocity + 3 * s, *af = out.acceleration + 3 * s, *T = out.duration + s;
      sample_candidates_range(params, u, kDrawBlock, 0, len, pf, vf, af, T, out.normal_ok + s);
      if (no_nan(pf, 3 * len) && no_nan(vf, 3 * len) && no_nan(af, 3 * len)) {
        solve_fixed_range(P, V, A, pf, vf, af, T, 0, len, out.alpha + 3 * s, out.beta + 3 * s,
                          out.gamma + 3 * s, out.cost + s);
      } else {
        // a degenerate hit attitude (a = g) gives a NaN position: solve_batch's general path
        solve_batch(len, Vec3View{P, 0}, Vec3View{V, 0}, Vec3View{A, 0}, Vec3View{pf, 3},
                    Vec3View{vf, 3}, Vec3View{af, 3}, ScalarView{T, 1}, out.alpha + 3 * s,
                    out.beta + 3 * s, out.gamma + 3 * s, out.cost + s, 1);
      }
    }
    x = y;
  }
}

/// Index of the first value of x[0, n) outside [0, 1) (NaN included), or n if there is none.
inline std::size_t first_outside_unit(const double* __restrict x, std::size_t n) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad += !((x[i] >= 0.0) & (x[i] < 1.0));  // vectorises
  if (bad == 0) return n;
  for (std::size_t i = 0; i < n; ++i)
    if (!(x[i] >= 0.0 && x[i] < 1.0)) return i;
  return n;
}

/// The racket table and the primitives' arrays the prediction reads: candidate i has duration
/// T[i], jerk coefficients alpha/beta/gamma[3i..3i+2], end velocity v and acceleration a.
struct HitSpeedInputs {
  const double* needed;
  const double* speeds;
  int table_size;
  const double *T, *alpha, *beta, *gamma, *v, *a;
};

/// racket_speed for T[0, m), m <= block: the same search steps for every T (they depend on the
/// table size only), taken for all T at once, so that each step is a vector gather.
inline void racket_speeds_block(const double* __restrict needed, const double* __restrict speeds,
                                int table_size, const double* __restrict T, std::size_t m,
                                int* __restrict pos, double* __restrict w) {
  for (std::size_t j = 0; j < m; ++j) pos[j] = 0;
  int len = table_size;
  while (len > 1) {
    const int half = len / 2;
    for (std::size_t j = 0; j < m; ++j) pos[j] += needed[pos[j] + half] <= T[j] ? half : 0;
    len -= half;
  }
  for (std::size_t j = 0; j < m; ++j) {
    const int count = pos[j] + (needed[pos[j]] <= T[j] ? 1 : 0);  // entries <= T
    w[j] = count > 0 ? speeds[count > 0 ? count - 1 : 0] : 0.0;
  }
}

/// Predicted speeds out[j] of candidates index[j], j in [b, e). In blocks: a gather pass (the
/// candidates' values into contiguous block arrays), the racket speeds (racket_speeds_block),
/// then the arithmetic on those arrays (no control flow, no gathers: it vectorises).
inline void predict_hit_speed_range(const HitSpeedParams& params, const HitSpeedInputs& in,
                                    const std::int64_t* __restrict index, std::size_t b,
                                    std::size_t e, double* __restrict out) {
  const HitSpeedParams p = params;  // local copies: the output cannot alias them
  const HitSpeedInputs q = in;
  constexpr std::size_t kBlock = 128;
  double T[kBlock], w[kBlock], x[15][kBlock];  // x: alpha, beta, gamma, v, a (3 rows each)
  int pos[kBlock];
  for (std::size_t start = b; start < e; start += kBlock) {
    const std::size_t m = e - start < kBlock ? e - start : kBlock;
    const std::int64_t* __restrict idx = index + start;
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t i = static_cast<std::size_t>(idx[j]);
      T[j] = q.T[i];
      const double* rows[5] = {q.alpha, q.beta, q.gamma, q.v, q.a};
      for (int r = 0; r < 5; ++r)
        for (int k = 0; k < 3; ++k) x[3 * r + k][j] = rows[r][3 * i + k];
    }
    racket_speeds_block(q.needed, q.speeds, q.table_size, T, m, pos, w);
    for (std::size_t j = 0; j < m; ++j) {
      const double al[3] = {x[0][j], x[1][j], x[2][j]}, be[3] = {x[3][j], x[4][j], x[5][j]},
                   ga[3] = {x[6][j], x[7][j], x[8][j]}, v[3] = {x[9][j], x[10][j], x[11][j]},
                   a[3] = {x[12][j], x[13][j], x[14][j]};
      out[start + j] = predict_hit_speed(p, T[j], al, be, ga, v, a, w[j]);
    }
  }
}

/// Whether (class, cost, index) a comes before b in the selection order (NaN classes and costs
/// after every number and equal to each other, as numpy's lexsort and argsort order them).
AERIALSWING_INLINE bool selection_before(double class_a, double cost_a, std::int64_t a,
                                         double class_b, double cost_b, std::int64_t b) {
  const bool na = class_a != class_a, nb = class_b != class_b;
  if (na != nb) return nb;
  if (!na && class_a != class_b) return class_a < class_b;
  const bool ca = cost_a != cost_a, cb = cost_b != cost_b;
  if (ca != cb) return cb;
  if (!ca && cost_a != cost_b) return cost_a < cost_b;
  return a < b;
}

/// Step 1 of the selection order over speeds [b, e): their largest value (−∞ if none) and
/// whether one is NaN (combined over ranges with max and or: the same as over all at once).
AERIALSWING_HD inline void speed_extent(const double* speed, std::size_t b, std::size_t e,
                                        double& best, bool& nan) {
  best = -INFINITY;
  nan = false;
  for (std::size_t i = b; i < e; ++i) {
    nan = nan || speed[i] != speed[i];
    best = speed[i] > best ? speed[i] : best;
  }
}

/// The selection threshold: target if the fastest predicted speed reaches it, else the fastest
/// minus `band`; NaN if a speed is NaN (numpy's max propagates NaN).
AERIALSWING_HD inline double selection_threshold(double best, bool nan, double target,
                                                 double band) {
  if (nan) best = NAN;
  return best >= target ? target : best - band;
}

/// Candidate `id` (class c, cost ci) into the first `kept` entries of order / classes_of_order,
/// kept sorted by (class, cost, index) and at most `count` long (count >= 1): false, and nothing
/// changed, when the order is full and it comes after the last entry. cost_of(index) reads an
/// entry's cost.
template <class CostOf>
AERIALSWING_HD inline bool insert_in_order(double c, double ci, std::int64_t id,
                                           std::size_t count, std::int64_t* order,
                                           double* classes_of_order, std::size_t& kept,
                                           const CostOf& cost_of) {
  if (kept == count && !selection_before(c, ci, id, classes_of_order[kept - 1],
                                         cost_of(order[kept - 1]), order[kept - 1]))
    return false;
  std::size_t j = kept < count ? kept++ : count - 1;
  for (; j > 0 && selection_before(c, ci, id, classes_of_order[j - 1], cost_of(order[j - 1]),
                                   order[j - 1]);
       --j) {
    order[j] = order[j - 1];
    classes_of_order[j] = classes_of_order[j - 1];
  }
  order[j] = id;
  classes_of_order[j] = c;
  return true;
}

/// Step 2 over candidates [b, e) for a threshold: each one's class (0 at or above the threshold,
/// else floor((threshold − speed) / band) + 1) and the first `count` of them by (class, cost,
/// index) into order / classes_of_order (kept in that order); returns how many (min(count,
/// e − b)). The indices are global (b … e − 1); candidate i's cost is cost[cost_index[i]] when
/// cost_index is given, else cost[i].
AERIALSWING_HD inline std::size_t select_range(const double* cost, const double* speed,
                                               std::size_t b, std::size_t e, double threshold,
                                               double band, std::size_t count,
                                               std::int64_t* order, double* classes_of_order,
                                               const std::int64_t* cost_index) {
  if (count == 0) return 0;
  const double step = band > 1e-12 ? band : 1e-12;  // Python's max(band, 1e-12)
  auto cost_of = [cost, cost_index](std::int64_t i) {
    return cost_index != nullptr ? cost[cost_index[i]] : cost[i];
  };
  std::size_t kept = 0;
  for (std::size_t i = b; i < e; ++i) {
    const double c = speed[i] >= threshold ? 0.0 : std::floor((threshold - speed[i]) / step) + 1.0;
    const double ci = cost_of(static_cast<std::int64_t>(i));
    insert_in_order(c, ci, static_cast<std::int64_t>(i), count, order, classes_of_order, kept,
                    cost_of);
  }
  return kept;
}

/// The selection order of planning/hit_speed.py's ``select_order``: the threshold
/// (``selection_threshold`` of all speeds), each candidate's class, and the first `count`
/// candidates by (class, cost, index) into `order`; returns how many (min(count, n)). One pass
/// keeping the `count` best in insertion order (``select_range`` over all candidates).
/// Candidate j's cost is cost[cost_index[j]] when cost_index is given (the feasible candidates'
/// costs read in place from all candidates' costs), else cost[j].
AERIALSWING_HD inline std::size_t select_order(const double* cost, const double* speed,
                                               std::size_t n, double target, double band,
                                               std::size_t count, std::int64_t* order,
                                               double* classes_of_order, double& threshold,
                                               const std::int64_t* cost_index = nullptr) {
  if (count == 0) return 0;
  double best;
  bool nan;
  speed_extent(speed, 0, n, best, nan);
  threshold = selection_threshold(best, nan, target, band);
  return select_range(cost, speed, 0, n, threshold, band, count, order, classes_of_order,
                      cost_index);
}

// ---- parallel host passes over the candidates (not AERIALSWING_HD) --------------------------------

/// Candidates per range of the parallel passes below (at least): each range's partial result
/// (its best `count`, its 256 counts) is merged afterwards, so ranges are few and large; there
/// are several per worker so that parallel_for's dynamic claiming balances unequal cores.
constexpr std::size_t kPassRange = 1 << 16;

/// Range r of n candidates cut into `ranges` equal parts: [n·r/ranges, n·(r+1)/ranges).
inline std::size_t pass_bound(std::size_t n, std::size_t ranges, std::size_t r) {
  return static_cast<std::size_t>(static_cast<unsigned long long>(n) * r / ranges);
}

/// How many ranges a parallel pass over n candidates on `threads` uses (1: run it serially).
inline std::size_t pass_ranges(std::size_t n, int threads) {
  const int t = worker_count(n, threads, kPassRange);
  if (t <= 1) return 1;
  const std::size_t by_size = n / kPassRange;
  const std::size_t wanted = 8 * static_cast<std::size_t>(t);
  return wanted < by_size ? wanted : by_size;
}

/// ``select_order`` on `threads` workers (0: all cores), the same result: every range keeps its
/// best `count` (select_range under the common threshold), then those are merged by inserting
/// them, range by range, into one best-`count` list. The order (class, cost, index) is total, so
/// the global best `count` — each of which is among its own range's best — come out exactly as
/// the serial pass gives them.
inline std::size_t select_order_parallel(const double* cost, const double* speed, std::size_t n,
                                         double target, double band, std::size_t count,
                                         std::int64_t* order, double* classes_of_order,
                                         double& threshold, const std::int64_t* cost_index,
                                         int threads) {
  const std::size_t R = pass_ranges(n, threads);
  // serial when a range's best `count` would be much of the range (nothing to gain by merging)
  if (R <= 1 || count == 0 || count > n / (4 * R))
    return select_order(cost, speed, n, target, band, count, order, classes_of_order, threshold,
                        cost_index);
  std::vector<double> best(R);
  std::vector<char> nan(R);
  parallel_for(R, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b; r < e; ++r) {
      bool x;
      speed_extent(speed, pass_bound(n, R, r), pass_bound(n, R, r + 1), best[r], x);
      nan[r] = x;
    }
  }, 1);
  double top = -INFINITY;
  bool any_nan = false;
  for (std::size_t r = 0; r < R; ++r) {
    any_nan = any_nan || nan[r] != 0;
    top = best[r] > top ? best[r] : top;
  }
  threshold = selection_threshold(top, any_nan, target, band);
  std::vector<std::int64_t> orders(R * count);
  std::vector<double> classes(R * count);
  std::vector<std::size_t> kept(R);
  const double t = threshold;
  parallel_for(R, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b; r < e; ++r)
      kept[r] = select_range(cost, speed, pass_bound(n, R, r), pass_bound(n, R, r + 1), t, band,
                             count, orders.data() + r * count, classes.data() + r * count,
                             cost_index);
  }, 1);
  // merge: insert every range's kept candidates (with their classes) into one list
  auto cost_of = [cost, cost_index](std::int64_t i) {
    return cost_index != nullptr ? cost[cost_index[i]] : cost[i];
  };
  std::size_t total = 0;
  for (std::size_t r = 0; r < R; ++r) {
    for (std::size_t x = 0; x < kept[r]; ++x) {
      const std::int64_t id = orders[r * count + x];
      const double c = classes[r * count + x], ci = cost_of(id);
      // this range's later ones come after its current one: once one stays out, all do
      if (!insert_in_order(c, ci, id, count, order, classes_of_order, total, cost_of)) break;
    }
  }
  return total;
}

/// ``status_census`` (verify.hpp) on `threads` workers (0: all cores), the same result: each
/// range counts its codes into its own 256 counts and writes its feasible indices where the
/// range starts (relative to it); then the counts are summed and the index runs moved down into
/// one ascending list, range by range (each run's destination starts at or before its source,
/// so a forward copy never overwrites an index not yet moved).
inline std::size_t status_census_parallel(const std::int8_t* status, const bool* ok,
                                          std::size_t n, std::int8_t feasible,
                                          std::int64_t* counts, std::int64_t* index,
                                          int threads) {
  // Serial below 2^22 candidates: the branch-free census takes ≈ 1.4 ns a candidate, and at 10^6
  // the serial move of the index runs (and the threads' start) cost more than the second worker
  // saved (measured: 1.38 ms on one thread, 1.67 ms on two).
  const std::size_t R = n < (std::size_t(1) << 22) ? 1 : pass_ranges(n, threads);
  if (R <= 1) return status_census(status, ok, n, feasible, counts, index);
  std::vector<std::int64_t> part(R * 256);
  std::vector<std::size_t> found(R);
  parallel_for(R, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t r = b; r < e; ++r) {
      const std::size_t lo = pass_bound(n, R, r), hi = pass_bound(n, R, r + 1);
      found[r] = status_census(status + lo, ok + lo, hi - lo, feasible, part.data() + 256 * r,
                               index + lo);
    }
  }, 1);
  for (int c = 0; c < 256; ++c) counts[c] = 0;
  std::size_t m = 0;
  for (std::size_t r = 0; r < R; ++r) {
    for (int c = 0; c < 256; ++c) counts[c] += part[256 * r + c];
    const std::size_t lo = pass_bound(n, R, r);
    const std::int64_t shift = static_cast<std::int64_t>(lo);
    for (std::size_t j = 0; j < found[r]; ++j) index[m + j] = index[lo + j] + shift;
    m += found[r];
  }
  return m;
}

}  // namespace aerialswing
