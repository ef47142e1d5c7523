// aerialswing core: minimum-jerk motion primitives (Mueller, Hehn & D'Andrea), per axis.
//
//   j(t) = gamma + beta t + alpha t^2 / 2
//   a(t) = a0 + gamma t + beta t^2/2 + alpha t^3/6
//   v(t) = v0 + a0 t + gamma t^2/2 + beta t^3/6 + alpha t^4/24
//   p(t) = p0 + v0 t + a0 t^2/2 + gamma t^3/6 + beta t^4/24 + alpha t^5/120,   t in [0, T]
//
// Each end quantity (position, velocity, acceleration) is fixed or free per axis; a free one is
// marked by NaN and gets its optimality condition (free a: j(T) = 0; free v: beta + alpha T = 0;
// free p: alpha = 0). See docs/primitives.md for the derivation of the 8 cases.
#pragma once

#include <cmath>

#include "config.hpp"

namespace aerialswing {

/// One primitive: start state, jerk-polynomial coefficients per axis, duration.
struct Primitive {
  double p0[3];
  double v0[3];
  double a0[3];
  double alpha[3];
  double beta[3];
  double gamma[3];
  double duration;
};

/// State of a primitive at one time.
struct State {
  double position[3];
  double velocity[3];
  double acceleration[3];
  double jerk[3];
  double snap[3];
};

/// Coefficients of one axis.
struct AxisCoefficients {
  double alpha, beta, gamma;
};

/// Solve one axis with the whole end state fixed (pf, vf, af all given), iT = 1/T. The same
/// arithmetic as solve_axis's fixed case (which calls it), without branches: batch loops of
/// fully fixed primitives vectorise it.
AERIALSWING_INLINE AxisCoefficients solve_axis_fixed(double p0, double v0, double a0, double pf,
                                                     double vf, double af, double T, double iT) {
  const double iT2 = iT * iT, iT3 = iT2 * iT;
  const double iT4 = iT2 * iT2, iT5 = iT4 * iT;
  const double dp = pf - p0 - v0 * T - 0.5 * a0 * T * T;
  const double dv = vf - v0 - a0 * T;
  const double da = af - a0;
  const double t2da = T * T * da, tdv = T * dv;
  AxisCoefficients c;
  c.alpha = 60.0 * (t2da - 6.0 * tdv + 12.0 * dp) * iT5;
  c.beta = -24.0 * (t2da - 7.0 * tdv + 15.0 * dp) * iT4;
  c.gamma = 3.0 * (t2da - 8.0 * tdv + 20.0 * dp) * iT3;
  return c;
}

/// Solve one axis. pf, vf, af: end values, NaN = free. T > 0.
AERIALSWING_INLINE AxisCoefficients solve_axis(double p0, double v0, double a0, double pf,
                                               double vf, double af, double T) {
  const bool fp = !std::isnan(pf), fv = !std::isnan(vf), fa = !std::isnan(af);
  const double iT = 1.0 / T;
  const double iT2 = iT * iT, iT3 = iT2 * iT;
  const double iT4 = iT2 * iT2, iT5 = iT4 * iT;
  const double dp = fp ? pf - p0 - v0 * T - 0.5 * a0 * T * T : 0.0;
  const double dv = fv ? vf - v0 - a0 * T : 0.0;
  const double da = fa ? af - a0 : 0.0;
  AxisCoefficients c{0.0, 0.0, 0.0};
  const int mask = (fp ? 4 : 0) | (fv ? 2 : 0) | (fa ? 1 : 0);
  switch (mask) {
    case 7:  // p, v, a fixed
      return solve_axis_fixed(p0, v0, a0, pf, vf, af, T, iT);
    case 6: {  // p, v fixed; a free
      const double tdv = T * dv;
      c.alpha = -40.0 * (3.0 * tdv - 8.0 * dp) * iT5;
      c.beta = 8.0 * (9.0 * tdv - 25.0 * dp) * iT4;
      c.gamma = -4.0 * (3.0 * tdv - 10.0 * dp) * iT3;
      break;
    }
    case 5: {  // p, a fixed; v free
      const double t2da = T * T * da;
      c.alpha = -7.5 * (t2da - 6.0 * dp) * iT5;
      c.beta = 7.5 * (t2da - 6.0 * dp) * iT4;
      c.gamma = -1.5 * (t2da - 10.0 * dp) * iT3;
      break;
    }
    case 4:  // p fixed only
      c.alpha = 20.0 * dp * iT5;
      c.beta = -20.0 * dp * iT4;
      c.gamma = 10.0 * dp * iT3;
      break;
    case 3:  // v, a fixed; p free
      c.beta = 6.0 * (T * da - 2.0 * dv) * iT3;
      c.gamma = -2.0 * (T * da - 3.0 * dv) * iT2;
      break;
    case 2:  // v fixed only
      c.beta = -3.0 * dv * iT3;
      c.gamma = 3.0 * dv * iT2;
      break;
    case 1:  // a fixed only
      c.gamma = da * iT;
      break;
    default:  // all free: zero jerk
      break;
  }
  return c;
}

/// Solve all three axes. pf, vf, af may contain NaN entries (free on that axis).
AERIALSWING_INLINE Primitive solve(const double (&p0)[3], const double (&v0)[3],
                                   const double (&a0)[3], const double (&pf)[3],
                                   const double (&vf)[3], const double (&af)[3], double T) {
  Primitive p;
  for (int k = 0; k < 3; ++k) {
    p.p0[k] = p0[k];
    p.v0[k] = v0[k];
    p.a0[k] = a0[k];
    const AxisCoefficients c = solve_axis(p0[k], v0[k], a0[k], pf[k], vf[k], af[k], T);
    p.alpha[k] = c.alpha;
    p.beta[k] = c.beta;
    p.gamma[k] = c.gamma;
  }
  p.duration = T;
  return p;
}

/// Cost integral_0^T j(t)^2 dt of one axis.
AERIALSWING_INLINE double axis_cost(double alpha, double beta, double gamma, double T) {
  // gamma^2 T + beta gamma T^2 + (beta^2 + alpha gamma) T^3/3 + alpha beta T^4/4 + alpha^2 T^5/20
  return T * (gamma * gamma +
              T * (beta * gamma +
                   T * ((beta * beta + alpha * gamma) * (1.0 / 3.0) +
                        T * (alpha * beta * 0.25 + T * (alpha * alpha * 0.05)))));
}

/// Cost J = integral_0^T |j(t)|^2 dt summed over the axes (not the time average).
AERIALSWING_INLINE double cost(const Primitive& p) {
  return axis_cost(p.alpha[0], p.beta[0], p.gamma[0], p.duration) +
         axis_cost(p.alpha[1], p.beta[1], p.gamma[1], p.duration) +
         axis_cost(p.alpha[2], p.beta[2], p.gamma[2], p.duration);
}

/// Evaluate the primitive at time t (any t: outside [0, T] this is the polynomial's extension).
AERIALSWING_INLINE State sample(const Primitive& p, double t) {
  State s;
  for (int k = 0; k < 3; ++k) {
    const double al = p.alpha[k], be = p.beta[k], ga = p.gamma[k];
    s.snap[k] = be + al * t;
    s.jerk[k] = ga + t * (be + t * (al * 0.5));
    s.acceleration[k] = p.a0[k] + t * (ga + t * (be * 0.5 + t * (al * (1.0 / 6.0))));
    s.velocity[k] =
        p.v0[k] + t * (p.a0[k] + t * (ga * 0.5 + t * (be * (1.0 / 6.0) + t * (al * (1.0 / 24.0)))));
    s.position[k] =
        p.p0[k] +
        t * (p.v0[k] +
             t * (p.a0[k] * 0.5 +
                  t * (ga * (1.0 / 6.0) + t * (be * (1.0 / 24.0) + t * (al * (1.0 / 120.0))))));
  }
  return s;
}

/// True when every number of the primitive is finite and the duration is > 0.
AERIALSWING_INLINE bool is_finite(const Primitive& p) {
  // x * 0 is 0 for finite x and NaN for inf or NaN; two independent sums of adjacent fields
  // (the compiler packs them into vector operations).
  double acc0 = p.duration * 0.0, acc1 = 0.0;
  for (int k = 0; k < 3; ++k) {
    acc0 += p.p0[k] * 0.0 + p.a0[k] * 0.0 + p.beta[k] * 0.0;
    acc1 += p.v0[k] * 0.0 + p.alpha[k] * 0.0 + p.gamma[k] * 0.0;
  }
  return acc0 + acc1 == 0.0 && p.duration > 0.0;
}

}  // namespace aerialswing
