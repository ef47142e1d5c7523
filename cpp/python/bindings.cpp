// nanobind bindings of the header-only core (aerialswing._core).
//
// Thin layer: arrays in, arrays out. The Python package (aerialswing.primitives) validates the
// input and allocates the outputs; these functions re-check shapes (so a wrong call raises
// ValueError instead of crashing), take raw pointers while holding the GIL, then release it.
// Outputs are .noconvert(): nanobind would otherwise write into a converted copy of an output of
// another dtype or layout (int64, float32, a strided view) and drop the results silently; such a
// call is a TypeError instead.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>

#include <optional>
#include <thread>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <aerialswing/aerialswing.hpp>

#include "binding_args.hpp"

namespace nb = nanobind;
using namespace aerialswing;

namespace {

using binding::In2;
using binding::In1;
using binding::Out2;
using binding::Out1;
using binding::Out3;
using OutStatus = binding::Array<std::int8_t, 1>;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

Vec3View vec3(const In2& a, std::size_t n, const char* name) {
  if (a.shape(1) != 3 || (a.shape(0) != n && a.shape(0) != 1))
    fail(std::string(name) + ": expected shape (N, 3) or (1, 3) with N = " + std::to_string(n));
  Vec3View v;
  v.data = a.data();
  v.stride = (a.shape(0) == 1 && n != 1) ? 0 : 3;
  return v;
}

ScalarView scalar(const In1& a, std::size_t n, const char* name) {
  if (a.shape(0) != n && a.shape(0) != 1)
    fail(std::string(name) + ": expected shape (N,) or (1,) with N = " + std::to_string(n));
  ScalarView v;
  v.data = a.data();
  v.stride = (a.shape(0) == 1 && n != 1) ? 0 : 1;
  return v;
}

PrimitiveArrays prims(const In2& p0, const In2& v0, const In2& a0, const In2& alpha,
                      const In2& beta, const In2& gamma, const In1& duration, std::size_t n) {
  PrimitiveArrays p;
  p.p0 = vec3(p0, n, "p0");
  p.v0 = vec3(v0, n, "v0");
  p.a0 = vec3(a0, n, "a0");
  p.alpha = vec3(alpha, n, "alpha");
  p.beta = vec3(beta, n, "beta");
  p.gamma = vec3(gamma, n, "gamma");
  p.duration = scalar(duration, n, "duration");
  return p;
}

}  // namespace

void bind_wholebody(nb::module_& m);  // bind_wholebody.cpp
void bind_planning(nb::module_& m);  // bind_planning.cpp
void bind_ball(nb::module_& m);      // bind_ball.cpp

NB_MODULE(_core, m) {
  m.doc() = "aerialswing C++ core (motion primitives, certified feasibility)";

  nb::enum_<Status>(m, "Status", "Check result codes (aerialswing::Status)")
      .value("FEASIBLE", Status::kFeasible)
      .value("THRUST_HIGH", Status::kThrustHigh)
      .value("THRUST_LOW", Status::kThrustLow)
      .value("BODY_RATE", Status::kBodyRate)
      .value("VELOCITY", Status::kVelocity)
      .value("ACCELERATION", Status::kAcceleration)
      .value("HALFSPACE", Status::kHalfspace)
      .value("SPHERE", Status::kSphere)
      .value("BOX", Status::kBox)
      .value("INDETERMINATE", Status::kIndeterminate)
      .value("NOT_FINITE", Status::kNotFinite);

  m.attr("MARGIN_RELATIVE") = kMarginRelative;
  m.attr("BAND_RELATIVE") = kBandRelative;
  m.attr("MAX_DEPTH") = poly::kMaxDepth;

  m.def("hardware_threads", [] { return static_cast<int>(std::thread::hardware_concurrency()); });

  m.def(
      "solve",
      [](In2 p0, In2 v0, In2 a0, In2 pf, In2 vf, In2 af, In1 duration, Out2 alpha, Out2 beta,
         Out2 gamma, std::optional<Out1> cost, int threads) {
        const std::size_t n = alpha.shape(0);
        if (alpha.shape(1) != 3 || beta.shape(0) != n || beta.shape(1) != 3 ||
            gamma.shape(0) != n || gamma.shape(1) != 3)
          fail("alpha/beta/gamma: expected (N, 3) outputs");
        if (cost && cost->shape(0) != n) fail("cost: expected (N,) output");
        const Vec3View P0 = vec3(p0, n, "p0"), V0 = vec3(v0, n, "v0"), A0 = vec3(a0, n, "a0");
        const Vec3View Pf = vec3(pf, n, "pf"), Vf = vec3(vf, n, "vf"), Af = vec3(af, n, "af");
        const ScalarView T = scalar(duration, n, "T");
        double* al = alpha.data();
        double* be = beta.data();
        double* ga = gamma.data();
        double* co = cost ? cost->data() : nullptr;
        nb::gil_scoped_release release;
        solve_batch(n, P0, V0, A0, Pf, Vf, Af, T, al, be, ga, co, threads);
      },
      nb::arg("p0"), nb::arg("v0"), nb::arg("a0"), nb::arg("pf"), nb::arg("vf"), nb::arg("af"),
      nb::arg("duration"), nb::arg("alpha").noconvert(), nb::arg("beta").noconvert(),
      nb::arg("gamma").noconvert(), nb::arg("cost").none().noconvert(), nb::arg("threads") = 0,
      "Solve N primitives into the given (N, 3) outputs (NaN end entries = free).");

  m.def(
      "cost",
      [](In2 p0, In2 v0, In2 a0, In2 alpha, In2 beta, In2 gamma, In1 duration, Out1 out,
         int threads) {
        const std::size_t n = out.shape(0);
        const PrimitiveArrays P = prims(p0, v0, a0, alpha, beta, gamma, duration, n);
        double* o = out.data();
        nb::gil_scoped_release release;
        cost_batch(n, P, o, threads);
      },
      nb::arg("p0"), nb::arg("v0"), nb::arg("a0"), nb::arg("alpha"), nb::arg("beta"),
      nb::arg("gamma"), nb::arg("duration"), nb::arg("out").noconvert(), nb::arg("threads") = 0);

  m.def(
      "check",
      [](In2 p0, In2 v0, In2 a0, In2 alpha, In2 beta, In2 gamma, In1 duration, In1 gravity,
         bool use_thrust, double thrust_min, double thrust_max, bool use_body_rate,
         double body_rate_max, bool use_velocity, In2 velocity, bool use_acceleration,
         In2 acceleration, In2 halfspaces, In2 spheres, In2 boxes, OutStatus status,
         Out1 witness, int threads, bool fast_path, int block_isa, bool exact_witness) {
        const std::size_t n = status.shape(0);
        if (block_isa < 0 || block_isa > 3 || !block_isa_supported(static_cast<BlockIsa>(block_isa)))
          fail("block_isa: " + std::to_string(block_isa) +
               " is not a block-path version this build and CPU run (0 auto, 1 baseline, 2 AVX2, "
               "3 AVX-512VL; see block_isa_supported)");
        if (witness.shape(0) != n) fail("witness: expected (N,) output");
        const PrimitiveArrays P = prims(p0, v0, a0, alpha, beta, gamma, duration, n);
        if (gravity.shape(0) != 3) fail("gravity: expected shape (3,)");
        const double g[3] = {gravity.data()[0], gravity.data()[1], gravity.data()[2]};
        binding::CertifiedLimits c;
        binding::build_limits(c, use_thrust, thrust_min, thrust_max, use_body_rate,
                              body_rate_max, use_velocity, velocity, use_acceleration,
                              acceleration, halfspaces, spheres, boxes);
        const Limits& lim = c.lim;
        std::int8_t* st = status.data();
        double* wi = witness.data();
        nb::gil_scoped_release release;
        check_batch(n, P, g, lim, st, wi, threads, fast_path, static_cast<BlockIsa>(block_isa),
                    exact_witness);
      },
      nb::arg("p0"), nb::arg("v0"), nb::arg("a0"), nb::arg("alpha"), nb::arg("beta"),
      nb::arg("gamma"), nb::arg("duration"), nb::arg("gravity"), nb::arg("use_thrust"),
      nb::arg("thrust_min"), nb::arg("thrust_max"), nb::arg("use_body_rate"),
      nb::arg("body_rate_max"), nb::arg("use_velocity"), nb::arg("velocity"),
      nb::arg("use_acceleration"), nb::arg("acceleration"), nb::arg("halfspaces"),
      nb::arg("spheres"), nb::arg("boxes"), nb::arg("status").noconvert(),
      nb::arg("witness").noconvert(),
      nb::arg("threads") = 0, nb::arg("fast_path") = true, nb::arg("block_isa") = 0,
      nb::arg("exact_witness") = true,
      "Certified feasibility of N primitives into status/witness. fast_path=False skips the block\n"
      "fast path (every primitive through the scalar check; same results, for tests); block_isa\n"
      "picks its compiled version (0 auto, 1 baseline, 2 AVX2, 3 AVX-512VL; for tests);\n"
      "exact_witness=False: the same statuses, but the witness of a violation the block path\n"
      "decided is its own violation time (the planner's mode, batch.hpp check_batch).");
  m.def(
      "block_isa_supported",
      [](int isa) { return isa >= 0 && isa <= 3 && block_isa_supported(static_cast<BlockIsa>(isa)); },
      nb::arg("isa"), "Whether this build and CPU run block-path version `isa` (see check).");
  m.def(
      "block_isa_auto", [] { return static_cast<int>(block_isa_auto()); },
      "The block-path version check uses by default on this CPU (1 baseline, 2 AVX2, 3 AVX-512VL).");

  m.def(
      "sample",
      [](In2 p0, In2 v0, In2 a0, In2 alpha, In2 beta, In2 gamma, In1 duration, In2 times,
         Out3 pos, Out3 vel, Out3 acc, Out3 jerk, Out3 snap, int threads) {
        const std::size_t n = pos.shape(0);
        const PrimitiveArrays P = prims(p0, v0, a0, alpha, beta, gamma, duration, n);
        const std::size_t k = times.shape(1);
        if (times.shape(0) != n && times.shape(0) != 1) fail("t: expected (N, K) or (1, K)");
        for (const Out3* o : {&pos, &vel, &acc, &jerk, &snap})
          if (o->shape(0) != n || o->shape(1) != k || o->shape(2) != 3)
            fail("sample outputs: expected (N, K, 3)");
        const std::size_t ts = (times.shape(0) == 1 && n != 1) ? 0 : k;
        const double* t = times.data();
        double *p = pos.data(), *v = vel.data(), *a = acc.data(), *j = jerk.data(),
               *s = snap.data();
        nb::gil_scoped_release release;
        sample_batch(n, P, t, k, ts, p, v, a, j, s, threads);
      },
      nb::arg("p0"), nb::arg("v0"), nb::arg("a0"), nb::arg("alpha"), nb::arg("beta"),
      nb::arg("gamma"), nb::arg("duration"), nb::arg("times"), nb::arg("position").noconvert(),
      nb::arg("velocity").noconvert(), nb::arg("acceleration").noconvert(),
      nb::arg("jerk").noconvert(), nb::arg("snap").noconvert(), nb::arg("threads") = 0);

  bind_wholebody(m);
  bind_planning(m);
  bind_ball(m);
}
