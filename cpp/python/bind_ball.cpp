// aerialswing Python bindings: the ball's flight (aerialswing/ball.hpp), for the ball estimator
// (aerialswing/perception/estimator.py). Thin: shape and value checks, then the header's kernels.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <climits>
#include <cmath>
#include <stdexcept>
#include <string>

#include <aerialswing/ball.hpp>

#include "binding_args.hpp"

namespace nb = nanobind;
using namespace aerialswing;

namespace {

using binding::In2;
using Out3 = binding::Out3;
using Out2 = binding::Out2;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

BallModel ball_model(double gx, double gy, double gz, double drag_gain, double viscous_rate) {
  for (double x : {gx, gy, gz, drag_gain, viscous_rate})
    if (!std::isfinite(x)) fail("gravity, drag_gain, viscous_rate: must be finite");
  if (drag_gain < 0.0 || viscous_rate < 0.0) fail("drag_gain, viscous_rate: must be >= 0");
  return BallModel{{gx, gy, gz}, drag_gain, viscous_rate};
}

void check_steps(double h, int steps) {
  if (!std::isfinite(h)) fail("h: must be finite, got " + std::to_string(h));
  if (steps < 1) fail("steps: must be >= 1, got " + std::to_string(steps));
}

void check_states(const char* name, std::size_t rows, std::size_t cols) {
  if (cols != static_cast<std::size_t>(kBallState))
    fail(std::string(name) + ": expected (M, 7) states, got (" + std::to_string(rows) + ", " +
         std::to_string(cols) + ")");
  if (rows > static_cast<std::size_t>(INT_MAX / kBallState))
    fail(std::string(name) + ": too many states (" + std::to_string(rows) + ")");
}

}  // namespace

void bind_ball(nb::module_& m) {
  m.def(
      "ball_flow",
      [](Out2 y, double h, int steps, double gx, double gy, double gz, double drag_gain,
         double viscous_rate) {
        check_states("y", y.shape(0), y.shape(1));
        check_steps(h, steps);
        const BallModel model = ball_model(gx, gy, gz, drag_gain, viscous_rate);
        double* p = y.data();
        const std::size_t count = y.shape(0);
        nb::gil_scoped_release release;
        for (std::size_t i = 0; i < count; ++i) ball_flow(model, p + i * kBallState, h, steps);
      },
      // noconvert: y is written in place, so a copy nanobind made of a strided or float32 array
      // would take the result away from the caller; such arrays are refused (TypeError)
      nb::arg("y").noconvert(), nb::arg("h"), nb::arg("steps"), nb::arg("gx"), nb::arg("gy"),
      nb::arg("gz"),
      nb::arg("drag_gain"), nb::arg("viscous_rate"),
      "The states y (M, 7) = [p, v, C_d] carried `steps` RK4 steps of h s, in place.");

  m.def(
      "ball_flow_path",
      [](In2 x0, double h, int steps, Out3 out, double gx, double gy, double gz,
         double drag_gain, double viscous_rate) {
        check_states("x0", x0.shape(0), x0.shape(1));
        check_steps(h, steps);
        const std::size_t count = x0.shape(0);
        if (out.shape(0) < 1 || out.shape(0) > static_cast<std::size_t>(INT_MAX) ||
            out.shape(1) != count || out.shape(2) != static_cast<std::size_t>(kBallState))
          fail("out: expected (K + 1, " + std::to_string(count) + ", 7)");
        const BallModel model = ball_model(gx, gy, gz, drag_gain, viscous_rate);
        const double* x = x0.data();
        double* o = out.data();
        const int intervals = static_cast<int>(out.shape(0)) - 1;
        nb::gil_scoped_release release;
        ball_flow_path(model, x, static_cast<int>(count), h, steps, intervals, o);
      },
      nb::arg("x0"), nb::arg("h"), nb::arg("steps"), nb::arg("out").noconvert(), nb::arg("gx"),
      nb::arg("gy"), nb::arg("gz"), nb::arg("drag_gain"), nb::arg("viscous_rate"),
      "The path of the states x0 (M, 7) into out (K + 1, M, 7): x0, then the states after each "
      "of K intervals of `steps` RK4 steps of h s.");
}
