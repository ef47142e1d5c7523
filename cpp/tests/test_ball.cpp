// C++ tests of the ball's flight (ball.hpp), run by ctest. Oracles are closed forms:
// - no air: the parabola p0 + v0 t + g t^2 / 2, which RK4 integrates exactly (to rounding);
// - quadratic drag alone (g = 0, b = 0) along one axis: v(t) = v0 / (1 + k c v0 t),
//   x(t) = ln(1 + k c v0 t) / (k c), RK4's fourth order with its error bound checked as h halves;
// - Stokes drag alone: v(t) = v0 e^{-b t};
// - the path kernel is the flow interval by interval.
#include <aerialswing/ball.hpp>

#include <cmath>
#include <cstdio>

using namespace aerialswing;

#include "expect.hpp"

static void test_parabola() {
  const BallModel m = {{0.0, 0.0, -9.80665}, 0.0, 0.0};
  double y[kBallState] = {1.0, -2.0, 1.5, 3.0, 0.5, 4.0, 0.55};
  ball_flow(m, y, 0.02, 70);  // 1.4 s
  const double t = 1.4;
  EXPECT(std::fabs(y[0] - (1.0 + 3.0 * t)) < 1e-12, "x %g", y[0]);
  EXPECT(std::fabs(y[1] - (-2.0 + 0.5 * t)) < 1e-12, "y %g", y[1]);
  EXPECT(std::fabs(y[2] - (1.5 + 4.0 * t - 0.5 * 9.80665 * t * t)) < 1e-12, "z %g", y[2]);
  EXPECT(std::fabs(y[5] - (4.0 - 9.80665 * t)) < 1e-12, "vz %g", y[5]);
  EXPECT(y[6] == 0.55, "C_d changed: %g", y[6]);
}

static double drag_error(double h) {
  const double k = 0.0124, c = 0.55, v0 = 12.0, t = 2.0;
  const BallModel m = {{0.0, 0.0, 0.0}, k, 0.0};
  double y[kBallState] = {0.0, 0.0, 0.0, v0, 0.0, 0.0, c};
  ball_flow(m, y, h, static_cast<int>(std::lround(t / h)));
  const double s = 1.0 + k * c * v0 * t;
  EXPECT(y[1] == 0.0 && y[2] == 0.0 && y[4] == 0.0, "off-axis motion");
  return std::fmax(std::fabs(y[3] - v0 / s), std::fabs(y[0] - std::log(s) / (k * c)));
}

static void test_quadratic_drag() {
  const double coarse = drag_error(0.04), fine = drag_error(0.02);
  EXPECT(fine < 1e-8, "error at h = 0.02 s: %g", fine);
  // fourth order: halving the step divides the error by ~16
  EXPECT(coarse / fine > 12.0 && coarse / fine < 20.0, "order: %g / %g", coarse, fine);
}

static void test_stokes_drag() {
  const double b = 0.017;
  const BallModel m = {{0.0, 0.0, 0.0}, 0.0, b};
  double y[kBallState] = {0.0, 0.0, 0.0, 0.0, -7.0, 0.0, 0.5};
  ball_flow(m, y, 0.02, 100);
  EXPECT(std::fabs(y[4] + 7.0 * std::exp(-2.0 * b)) < 1e-12, "vy %g", y[4]);
  EXPECT(std::fabs(y[1] + 7.0 * (1.0 - std::exp(-2.0 * b)) / b) < 1e-11, "y %g", y[1]);
}

static void test_path_is_the_flow() {
  const BallModel m = {{0.0, 0.0, -9.80665}, 0.0124, 0.0165};
  const double x0[2 * kBallState] = {0, 0, 1, 8, -1, 4, 0.45, 3, 1, 2, -6, 2, 1, 0.65};
  double path[4 * 2 * kBallState];
  ball_flow_path(m, x0, 2, 0.01, 3, 3, path);
  double y[2 * kBallState];
  for (int i = 0; i < 2 * kBallState; ++i) y[i] = x0[i];
  for (int j = 0; j <= 3; ++j) {
    for (int i = 0; i < 2 * kBallState; ++i)
      EXPECT(path[j * 2 * kBallState + i] == y[i], "interval %d, entry %d", j, i);
    ball_flow(m, y, 0.01, 3);
    ball_flow(m, y + kBallState, 0.01, 3);
  }
}

int main() {
  test_parabola();
  test_quadratic_drag();
  test_stokes_drag();
  test_path_is_the_flow();
  return test_result("test_ball: all passed");
}
