// CUDA compile check of the header-only core (issue 16, part 1): built by ctest whenever nvcc is
// found (cpp/tests/CMakeLists.txt), for sm_80 and sm_90, with -Werror all-warnings and without
// --expt-relaxed-constexpr. See docs/primitives.md, "CUDA compile check".
//
// The __global__ kernels below call every AERIALSWING_HD kernel that the CPU batch runs, from the
// same headers: solve (solve_axis: all 8 fixed/free cases, chosen at run time per axis, and
// solve_axis_fixed), sample, cost, check() and check_given() (both instantiations of
// check_from, so every limit kind and every status path of the certificate is compiled for the
// device), the planner's random stream (rng.hpp) and the ball estimator's flight (ball.hpp).
// They are compiled, never launched: no GPU batch backend exists yet (part 2 of the issue lands
// only with a device run behind it).
//
// Not compiled here, because they are host only by nature: batch.hpp (std::thread workers) and the
// block fast path of check_batch (block.hpp, lanes.hpp: GCC vector-extension SIMD types, which
// device code does not have). check_batch's scalar path is check() / check_given(), which are.
//
// The host part (main) runs the same case table through the same __host__ __device__ functions,
// as compiled by nvcc's host pass, and checks that it reaches every status with the expected
// status (first principles: a hover needs |g| of thrust, a fixed end is reached, ...). It is the
// table a device run of these kernels would be compared on.
#include <aerialswing/ball.hpp>
#include <aerialswing/feasibility.hpp>
#include <aerialswing/polynomial.hpp>
#include <aerialswing/primitive.hpp>
#include <aerialswing/rng.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "expect.hpp"

using namespace aerialswing;

// ---- kernels (compile only) ---------------------------------------------------------------------

/// Solve primitive i from row i of the (n, 3) arrays (NaN entries of pf / vf / af: free), its cost.
__global__ void solve_kernel(int n, const double* p0, const double* v0, const double* a0,
                             const double* pf, const double* vf, const double* af,
                             const double* duration, Primitive* out, double* cost_out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const double(&P)[3] = *reinterpret_cast<const double(*)[3]>(p0 + 3 * i);
  const double(&V)[3] = *reinterpret_cast<const double(*)[3]>(v0 + 3 * i);
  const double(&A)[3] = *reinterpret_cast<const double(*)[3]>(a0 + 3 * i);
  const double(&Pf)[3] = *reinterpret_cast<const double(*)[3]>(pf + 3 * i);
  const double(&Vf)[3] = *reinterpret_cast<const double(*)[3]>(vf + 3 * i);
  const double(&Af)[3] = *reinterpret_cast<const double(*)[3]>(af + 3 * i);
  out[i] = solve(P, V, A, Pf, Vf, Af, duration[i]);
  cost_out[i] = cost(out[i]);
}

/// The fully fixed planner case (solve_batch's branch-free loop), axis by axis, with axis_cost.
__global__ void solve_fixed_kernel(int n, const double* p0, const double* v0, const double* a0,
                                   const double* pf, const double* vf, const double* af,
                                   const double* duration, double* alpha, double* beta,
                                   double* gamma, double* cost_out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const double T = duration[i], iT = 1.0 / T;
  double c = 0.0;
  for (int k = 0; k < 3; ++k) {
    const int j = 3 * i + k;
    const AxisCoefficients x = solve_axis_fixed(p0[j], v0[j], a0[j], pf[j], vf[j], af[j], T, iT);
    alpha[j] = x.alpha;
    beta[j] = x.beta;
    gamma[j] = x.gamma;
    c += axis_cost(x.alpha, x.beta, x.gamma, T);
  }
  cost_out[i] = c;
}

/// Sample primitive i at times[i] (sample_batch), and whether it is finite.
__global__ void sample_kernel(int n, const Primitive* prims, const double* times, State* out,
                              bool* finite_out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  out[i] = sample(prims[i], times[i]);
  finite_out[i] = is_finite(prims[i]);
}

/// Certified check of primitive i against `limits` (check_batch's scalar path), with the
/// root-level set-up computed here (check) or given (check_given, lane i % kSetupLanes).
__global__ void check_kernel(int n, const Primitive* prims, const double* gravity,
                             const Limits limits, const detail::SetupLanes* given,
                             std::int8_t* status_out, double* witness_out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const double g[3] = {gravity[0], gravity[1], gravity[2]};
  const CheckResult r = given != nullptr
                            ? check_given(prims[i], g, limits, given[i / detail::kSetupLanes],
                                          i % detail::kSetupLanes)
                            : check(prims[i], g, limits);
  status_out[i] = static_cast<std::int8_t>(r.status);
  witness_out[i] = r.witness;
}

/// The planner's uniforms: numpy's PCG64 stream (seeded, advanced, drawn).
__global__ void rng_kernel(int n, const std::uint32_t* entropy, int n_words, double* out) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  Pcg64 g = numpy_pcg64(entropy, n_words, 0u);
  pcg64_advance(g, static_cast<std::uint64_t>(i));
  out[i] = pcg64_double(g);
}

/// The ball estimator's flight model: one thread per sigma point (ball.hpp).
__global__ void ball_kernel(int n, const BallModel model, double* states, double h, int steps) {
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  ball_flow(model, states + i * kBallState, h, steps);
}

// ---- host: the case table through the same functions --------------------------------------------

static const double kG[3] = {0.0, 0.0, -9.81};
static const double kNan = std::nan("");

/// A primitive from a start at rest at the origin to (pf, vf, af) in T.
static Primitive move(const double (&pf)[3], const double (&vf)[3], const double (&af)[3],
                      double T) {
  const double z[3] = {0.0, 0.0, 0.0};
  return solve(z, z, z, pf, vf, af, T);
}

/// Every fixed/free combination of one axis reaches its fixed end values.
static void solve_cases() {
  const double z[3] = {0.0, 0.0, 0.0};
  for (int mask = 0; mask < 8; ++mask) {
    const double pf[3] = {mask & 4 ? 1.0 : kNan, 0.0, 0.0};
    const double vf[3] = {mask & 2 ? -0.5 : kNan, 0.0, 0.0};
    const double af[3] = {mask & 1 ? 2.0 : kNan, 0.0, 0.0};
    const Primitive p = solve(z, z, z, pf, vf, af, 1.5);
    const State s = sample(p, 1.5);
    if (mask & 4) EXPECT(std::fabs(s.position[0] - 1.0) < 1e-12, "case %d: p(T)", mask);
    if (mask & 2) EXPECT(std::fabs(s.velocity[0] + 0.5) < 1e-12, "case %d: v(T)", mask);
    if (mask & 1) EXPECT(std::fabs(s.acceleration[0] - 2.0) < 1e-12, "case %d: a(T)", mask);
    EXPECT(cost(p) >= 0.0 && std::isfinite(cost(p)), "case %d: cost %g", mask, cost(p));
    if (mask == 0) EXPECT(cost(p) == 0.0, "all free: zero jerk");
  }
}

/// One case of the check table: a primitive, the limits and the status it must get.
struct Case {
  const char* name;
  Primitive prim;
  Limits limits;
  Status expected;
};

static void check_cases() {
  const double z[3] = {0.0, 0.0, 0.0};
  const Primitive hover = move(z, z, z, 1.0);  // f = |g| = 9.81, at rest at the origin
  const double side[3] = {1.0, 0.0, 0.0};
  const Primitive swing = move(side, z, z, 1.0);  // rest to rest, 1 m along x in 1 s
  Primitive bad = hover;
  bad.p0[1] = kNan;
  Primitive far = hover;  // finite numbers, but x = 1e308 t^5 / 120 leaves the double range
  far.alpha[0] = 1e308;
  far.duration = 10.0;

  static const HalfSpace above = {{0.0, 0.0, 1.0}, 0.5};   // z > 0.5: the origin violates it
  static const HalfSpace below = {{0.0, 0.0, 1.0}, -0.5};  // z > -0.5: satisfied
  static const Sphere on = {{0.0, 0.0, 0.0}, 0.1};
  static const Sphere away_sphere = {{5.0, 5.0, 5.0}, 0.1};
  static const Box around = {{-0.1, -0.1, -0.1}, {0.1, 0.1, 0.1}};
  static const Box away = {{3.0, 3.0, 3.0}, {4.0, 4.0, 4.0}};

  Limits all;  // every limit kind, all satisfied by the hover (and, but for the thrust, the swing)
  all.check_thrust = true;
  all.thrust_min = 5.0;
  all.thrust_max = 20.0;
  all.check_body_rate = true;
  all.body_rate_max = 100.0;  // the swing's jerk peaks at 60 m/s^3 with f >= 9.81 m/s^2
  all.check_velocity = true;
  all.check_acceleration = true;
  for (int k = 0; k < 3; ++k) {
    all.velocity_min[k] = all.acceleration_min[k] = -10.0;
    all.velocity_max[k] = all.acceleration_max[k] = 10.0;
  }
  all.halfspaces = &below;
  all.n_halfspaces = 1;
  all.spheres = &away_sphere;
  all.n_spheres = 1;
  all.boxes = &away;
  all.n_boxes = 1;

  Limits high = all, low = all, rate = all, vel = all, acc = all, hs = all, sp = all, bx = all,
         und = all;
  high.thrust_max = 9.0;
  low.thrust_min = 10.0;
  rate.body_rate_max = 0.01;  // the swing tilts (lateral acceleration with jerk)
  for (int k = 0; k < 3; ++k) vel.velocity_max[k] = 0.5;  // the swing peaks at 1.875 m/s
  for (int k = 0; k < 3; ++k) acc.acceleration_max[k] = 1.0;  // and at 5.77 m/s^2
  hs.halfspaces = &above;
  sp.spheres = &on;
  bx.boxes = &around;
  und.thrust_max = 9.81;  // the hover's thrust exactly: slack 0 everywhere, not provable

  const Case cases[] = {
      {"feasible hover", hover, all, Status::kFeasible},
      {"thrust high", hover, high, Status::kThrustHigh},
      {"thrust low", hover, low, Status::kThrustLow},
      {"body rate", swing, rate, Status::kBodyRate},
      {"velocity", swing, vel, Status::kVelocity},
      {"acceleration", swing, acc, Status::kAcceleration},
      {"half-space", hover, hs, Status::kHalfspace},
      {"sphere", hover, sp, Status::kSphere},
      {"box", hover, bx, Status::kBox},
      {"indeterminate", hover, und, Status::kIndeterminate},
      {"not finite", bad, all, Status::kNotFinite},
      {"trajectory overflow", far, all, Status::kNotFinite},
  };
  bool reached[11] = {};
  for (const Case& c : cases) {
    const CheckResult r = check(c.prim, kG, c.limits);
    EXPECT(r.status == c.expected, "%s: status %d, expected %d", c.name,
           static_cast<int>(r.status), static_cast<int>(c.expected));
    const bool decided = r.status == Status::kFeasible || r.status == Status::kNotFinite;
    EXPECT(decided ? std::isnan(r.witness) : (r.witness >= 0.0 && r.witness <= c.prim.duration),
           "%s: witness %g", c.name, r.witness);
    reached[static_cast<int>(r.status)] = true;
  }
  for (int s = 0; s < 11; ++s) EXPECT(reached[s], "status %d not reached", s);
}

static void rng_cases() {
  const std::uint32_t entropy[2] = {12345u, 0u};
  Pcg64 a = numpy_pcg64(entropy, 2, 0u), b = a;
  for (int i = 0; i < 5; ++i) pcg64_next(a);
  pcg64_advance(b, 5);
  EXPECT(pcg64_double(a) == pcg64_double(b), "advance(5) == five steps");
}

/// Without drag the flight is a parabola, which RK4 integrates exactly (to rounding).
static void ball_cases() {
  const BallModel model = {{0.0, 0.0, -9.81}, 0.0, 0.0};
  double path[3 * kBallState];
  const double x0[kBallState] = {1.0, 2.0, 3.0, 4.0, -1.0, 5.0, 0.55};
  ball_flow_path(model, x0, 1, 0.01, 50, 2, path);
  const double t = 1.0, z = 3.0 + 5.0 * t - 0.5 * 9.81 * t * t;
  EXPECT(std::fabs(path[2 * kBallState + 0] - 5.0) < 1e-12, "ball: x(1 s)");
  EXPECT(std::fabs(path[2 * kBallState + 2] - z) < 1e-12, "ball: z(1 s) %g vs %g",
         path[2 * kBallState + 2], z);
  EXPECT(std::fabs(path[2 * kBallState + 5] - (5.0 - 9.81)) < 1e-12, "ball: vz(1 s)");
  EXPECT(path[2 * kBallState + 6] == 0.55, "ball: C_d is constant");
}

int main() {
  solve_cases();
  check_cases();
  rng_cases();
  ball_cases();
  return test_result("cuda_compile_check: host table passed (kernels compiled, not launched)");
}
