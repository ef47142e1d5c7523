// aerialswing core: the flight of a ball under gravity, quadratic air drag and viscous (Stokes)
// resistance: the motion model of the ball estimator (aerialswing/perception/estimator.py, whose
// module docstring states it). State y = [p (3), v (3), c], c the drag coefficient C_d:
//
//     dp/dt = v,   dv/dt = g - (k c |v| + b) v,   dc/dt = 0
//
// with k = rho A / (2 m) and b = 6 pi r mu / m. The flow is classical RK4 with a fixed step: exact
// for the drag-free parabola (a polynomial of degree 2 in t), fourth order with drag, whose time
// scale (~2 s) is a hundred of the estimator's 0.02-s steps.
//
// Why here and not in numpy: a 2-s prediction carries the filter's 15 sigma points over 100
// steps; in numpy that is ~3,000 calls on (15, 7) arrays (7.6 ms a prediction, every 20 ms while
// the robot replans); here it is a few microseconds. No allocation, no exceptions: the functions
// compile for CUDA too.
#pragma once

#include <cmath>

#include "config.hpp"

namespace aerialswing {

constexpr int kBallState = 7;  // [position (3), velocity (3), drag coefficient]

struct BallModel {
  double gravity[3];    // m/s^2, world frame
  double drag_gain;     // k = rho A / (2 m), 1/m
  double viscous_rate;  // b = 6 pi r mu / m, 1/s
};

// dy/dt at y (kBallState values each).
AERIALSWING_INLINE void ball_rate(const BallModel& m, const double* y, double* dy) {
  const double speed = std::sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5]);
  const double slow = m.drag_gain * y[6] * speed + m.viscous_rate;
  for (int i = 0; i < 3; ++i) {
    dy[i] = y[3 + i];
    dy[3 + i] = m.gravity[i] - slow * y[3 + i];
  }
  dy[6] = 0.0;
}

// y carried `steps` RK4 steps of h (s; any sign), in place.
AERIALSWING_INLINE void ball_flow(const BallModel& m, double* y, double h, int steps) {
  double k1[kBallState], k2[kBallState], k3[kBallState], k4[kBallState], t[kBallState];
  for (int s = 0; s < steps; ++s) {
    ball_rate(m, y, k1);
    for (int i = 0; i < kBallState; ++i) t[i] = y[i] + 0.5 * h * k1[i];
    ball_rate(m, t, k2);
    for (int i = 0; i < kBallState; ++i) t[i] = y[i] + 0.5 * h * k2[i];
    ball_rate(m, t, k3);
    for (int i = 0; i < kBallState; ++i) t[i] = y[i] + h * k3[i];
    ball_rate(m, t, k4);
    for (int i = 0; i < kBallState; ++i)
      y[i] += (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
}

// The path of `count` states x0 (count x kBallState, row-major) on a grid of `intervals`
// intervals of `steps` RK4 steps of h each: out ((intervals + 1) x count x kBallState) holds x0,
// then the states at the end of each interval.
AERIALSWING_INLINE void ball_flow_path(const BallModel& m, const double* x0, int count, double h,
                                       int steps, int intervals, double* out) {
  const long row = static_cast<long>(count) * kBallState;
  for (long i = 0; i < row; ++i) out[i] = x0[i];
  for (int j = 1; j <= intervals; ++j) {
    double* now = out + j * row;
    const double* before = now - row;
    for (long i = 0; i < row; ++i) now[i] = before[i];
    for (long p = 0; p < count; ++p) ball_flow(m, now + p * kBallState, h, steps);
  }
}

}  // namespace aerialswing
