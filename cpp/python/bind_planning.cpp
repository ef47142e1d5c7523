// nanobind bindings of the planner's per-candidate kernels (aerialswing/candidates.hpp):
// ``CandidateSampler`` (``draw``: the planner's candidates from the seed — numpy's uniforms, hit
// states and poses, solved approach primitives — in one call; ``sample``: hit states and poses
// from given uniforms), ``HitSpeedModel`` (predicted
// sweet-spot speed of solved candidates) and ``racket_speed`` (the racket's hit-speed table);
// and the verification's per-sample kernels (aerialswing/verify.hpp): ``RacketBallTest`` (the
// sampled racket–ball test of one approach) and ``sample_pieces`` (the CoG and joint samples of
// the whole-body check's pieces). Those two work on one candidate's few hundred samples: no
// ``threads`` (a thread start costs more than the work), the GIL released all the same.
//
// As in bindings.cpp: shapes and values are checked here (ValueError naming the argument), raw
// pointers are taken with the GIL held, the compute runs with the GIL released, `threads` <= 0
// means all cores.
//
// The batch loops are compiled once per instruction set (GCC target_clones, chosen at load time):
// the kernels are written to vectorise, and without FMA contraction (-ffp-contract=off) every
// clone computes the same bits, so results do not depend on the machine's vector width.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/vector.h>

#include "binding_args.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <aerialswing/candidates.hpp>
#include <aerialswing/verify.hpp>

namespace nb = nanobind;
using namespace aerialswing;

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
// flatten: the header's loop and kernels are inlined into each clone (compiled for its ISA)
#define AERIALSWING_CLONES \
  __attribute__((flatten, target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#elif defined(__GNUC__)
#define AERIALSWING_CLONES __attribute__((flatten))
#else
#define AERIALSWING_CLONES
#endif

namespace {

using binding::In1;
using binding::In2;
using binding::Out1;
using binding::Out2;
using OutBool = binding::Array<bool, 1>;
using Index = binding::Array<const std::int64_t, 1>;
using OutIndex = binding::Array<std::int64_t, 1>;
using Codes = binding::Array<const std::int8_t, 1>;
using Flags = binding::Array<const bool, 1>;
using Words = binding::Array<const std::uint32_t, 1>;
using Vec3 = std::array<double, 3>;
using Interval = std::pair<double, double>;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string vec(const Vec3& v) { return "(" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + ")"; }

void finite(const char* name, double x) {
  if (!std::isfinite(x)) fail(std::string(name) + ": must be finite, got " + num(x));
}

void finite(const char* name, const Vec3& v) {
  for (double x : v)
    if (!std::isfinite(x)) fail(std::string(name) + ": must be finite, got " + vec(v));
}

void copy3(double (&dst)[3], const Vec3& src) {
  for (int k = 0; k < 3; ++k) dst[k] = src[k];
}

Vec3 unit(const char* name, const Vec3& v) {
  finite(name, v);
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(norm > 0.0)) fail(std::string(name) + ": must be a nonzero vector, got " + vec(v));
  return {v[0] / norm, v[1] / norm, v[2] / norm};
}

void rows(const char* name, std::size_t got, std::size_t cols, std::size_t want_rows,
          std::size_t want_cols) {
  if (got != want_rows || cols != want_cols)
    fail(std::string(name) + ": expected shape (" + std::to_string(want_rows) + ", " +
         std::to_string(want_cols) + "), got (" + std::to_string(got) + ", " +
         std::to_string(cols) + ")");
}

void length(const char* name, std::size_t got, std::size_t want) {
  if (got != want)
    fail(std::string(name) + ": expected shape (" + std::to_string(want) + ",), got (" +
         std::to_string(got) + ",)");
}

// ---- the batch loops, one clone per instruction set ---------------------------------------------
AERIALSWING_CLONES void sample_range(const SamplingParams& p, const double* u, std::size_t row,
                                     std::size_t b, std::size_t e, double* position,
                                     double* velocity, double* acceleration, double* duration,
                                     bool* normal_ok) {
  sample_candidates_range(p, u, row, b, e, position, velocity, acceleration, duration, normal_ok);
}

AERIALSWING_CLONES void draw_range(const SamplingParams& p, const DrawSeed& seed,
                                   std::size_t count, const double (&V)[3], const double (&A)[3],
                                   std::size_t b, std::size_t e, const DrawOutputs& out) {
  draw_and_solve_range(p, seed, count, V, A, b, e, out);
}

AERIALSWING_CLONES std::size_t check_unit(const double* x, std::size_t n) {
  return first_outside_unit(x, n);
}

AERIALSWING_CLONES void predict_range(const HitSpeedParams& p, const HitSpeedInputs& in,
                                      const std::int64_t* index, std::size_t b, std::size_t e,
                                      double* out) {
  predict_hit_speed_range(p, in, index, b, e, out);
}

AERIALSWING_CLONES void stops_range(const StopRoomParams& q, const std::int64_t* index, const double* T,
                                    const double* alpha, const double* beta, const double* gamma,
                                    const double* speed, std::size_t b, std::size_t e, bool* out) {
  stops_inside_range(q, index, T, alpha, beta, gamma, speed, b, e, out);
}

AERIALSWING_CLONES void lookup_range(const double* needed, const double* speeds, int m,
                                     const double* times, std::size_t b, std::size_t e,
                                     double* out) {
  for (std::size_t i = b; i < e; ++i) out[i] = racket_speed(needed, speeds, m, times[i]);
}

/// The racket table, checked: same length >= 1, `needed` non-decreasing without NaN, speeds
/// finite.
struct RacketTable {
  std::vector<double> needed, speeds;

  RacketTable(const In1& needed_in, const In1& speeds_in) {
    const std::size_t m = needed_in.shape(0);
    if (m < 1 || m > (1u << 30)) fail("needed: expected a table of 1 or more entries");
    length("speeds", speeds_in.shape(0), m);
    needed.assign(needed_in.data(), needed_in.data() + m);
    speeds.assign(speeds_in.data(), speeds_in.data() + m);
    for (std::size_t k = 0; k < m; ++k) {
      if (std::isnan(needed[k])) fail("needed: must not contain NaN (entry " + std::to_string(k) + ")");
      if (k > 0 && needed[k] < needed[k - 1])
        fail("needed: must be non-decreasing, entry " + std::to_string(k) + " = " +
             num(needed[k]) + " < " + num(needed[k - 1]));
      finite("speeds", speeds[k]);
    }
  }
  int size() const { return static_cast<int>(needed.size()); }
};

struct CandidateSampler {
  SamplingParams p;
};

struct HitSpeedModel {
  HitSpeedParams p;
  RacketTable table;
};


/// A joint's piecewise polynomial from (S,) starts and ends and (S, W) coefficients, checked:
/// S >= 1, W >= 1, matching lengths.
JointPiecewise joint_table(const In1& starts, const In1& ends, const In2& coefficients) {
  const std::size_t S = starts.shape(0);
  if (S < 1 || S > (1u << 20)) fail("starts: expected 1 or more segments");
  length("ends", ends.shape(0), S);
  if (coefficients.shape(0) != S || coefficients.shape(1) < 1 || coefficients.shape(1) > 64)
    fail("coefficients: expected shape (" + std::to_string(S) + ", W) with 1 <= W <= 64, got (" +
         std::to_string(coefficients.shape(0)) + ", " + std::to_string(coefficients.shape(1)) + ")");
  return JointPiecewise{starts.data(), ends.data(), coefficients.data(), static_cast<int>(S),
                        static_cast<int>(coefficients.shape(1))};
}


/// The candidates' jerk coefficients (n, 3) and indices into them (ValueError otherwise).
void candidate_rows(std::size_t n, const In2& alpha, const In2& beta, const In2& gamma,
                    const Index& index) {
  rows("alpha", alpha.shape(0), alpha.shape(1), n, 3);
  rows("beta", beta.shape(0), beta.shape(1), n, 3);
  rows("gamma", gamma.shape(0), gamma.shape(1), n, 3);
  const std::int64_t* idx = index.data();
  for (std::size_t j = 0; j < index.shape(0); ++j)
    if (idx[j] < 0 || static_cast<std::size_t>(idx[j]) >= n)
      fail("index[" + std::to_string(j) + "] = " + std::to_string(idx[j]) +
           ": out of range for " + std::to_string(n) + " candidates");
}

/// A YawMap over the coupling's Φ and the free yaw's joint table.
YawMap yaw_map(const binding::YawCoupling& coupling, const In1& starts, const In1& ends,
               const In2& coefficients) {
  return YawMap{joint_table(starts, ends, coefficients), coupling.phi.data(),
                static_cast<int>(coupling.phi.size()), coupling.center, coupling.scale};
}

}  // namespace

void bind_planning(nb::module_& m) {
  m.attr("DRAW_CHUNK") = kDrawChunk;
  nb::class_<CandidateSampler>(
      m, "CandidateSampler",
      "Hit states and hit poses of candidates from uniform random numbers (candidates.hpp).")
      .def(
          "__init__",
          [](CandidateSampler* self, Vec3 direction, double yaw, Vec3 gravity, Vec3 offset,
             Vec3 normal, Vec3 ball, Vec3 start, Interval hit_speed, double velocity_cone,
             double hit_acceleration_max, Interval average_speed, double path_stretch,
             Interval duration, double cos_tolerance) {
            SamplingParams p{};
            const Vec3 axis = unit("direction", direction);
            copy3(p.axis, axis);
            orthonormal_basis(p.axis, p.e1, p.e2);
            finite("yaw", yaw);
            p.cos_yaw = std::cos(yaw);
            p.sin_yaw = std::sin(yaw);
            finite("gravity", gravity);
            finite("offset", offset);
            finite("normal", normal);
            finite("ball", ball);
            finite("start", start);
            copy3(p.gravity, gravity);
            copy3(p.offset, offset);
            copy3(p.normal, normal);
            copy3(p.ball, ball);
            copy3(p.start, start);
            finite("hit_speed", hit_speed.first);
            finite("hit_speed", hit_speed.second);
            if (!(0.0 <= hit_speed.first && hit_speed.first <= hit_speed.second))
              fail("hit_speed: expected 0 <= lo <= hi, got (" + num(hit_speed.first) + ", " +
                   num(hit_speed.second) + ")");
            p.speed_lo = hit_speed.first;
            p.speed_span = hit_speed.second - hit_speed.first;
            if (!(velocity_cone >= 0.0 && velocity_cone <= 3.141592653589793))
              fail("velocity_cone: must be in [0, pi], got " + num(velocity_cone));
            p.cone_span = 1.0 - std::cos(velocity_cone);
            if (!(hit_acceleration_max >= 0.0 && std::isfinite(hit_acceleration_max)))
              fail("hit_acceleration_max: must be finite and >= 0, got " +
                   num(hit_acceleration_max));
            p.acceleration_max = hit_acceleration_max;
            if (!(average_speed.first > 0.0 && average_speed.first <= average_speed.second &&
                  std::isfinite(average_speed.second)))
              fail("average_speed: expected 0 < lo <= hi finite, got (" +
                   num(average_speed.first) + ", " + num(average_speed.second) + ")");
            p.average_lo = average_speed.first;
            p.average_span = average_speed.second - average_speed.first;
            if (!(path_stretch > 0.0 && std::isfinite(path_stretch)))
              fail("path_stretch: must be finite and > 0, got " + num(path_stretch));
            p.path_stretch = path_stretch;
            if (!(duration.first > 0.0 && duration.first <= duration.second &&
                  std::isfinite(duration.second)))
              fail("duration: expected 0 < lo <= hi finite, got (" + num(duration.first) + ", " +
                   num(duration.second) + ")");
            p.duration_lo = duration.first;
            p.duration_hi = duration.second;
            if (std::isnan(cos_tolerance)) fail("cos_tolerance: must not be NaN");
            p.cos_tolerance = cos_tolerance;
            new (self) CandidateSampler{p};
          },
          nb::arg("direction"), nb::arg("yaw"), nb::arg("gravity"), nb::arg("offset"),
          nb::arg("normal"), nb::arg("ball"), nb::arg("start"), nb::arg("hit_speed"),
          nb::arg("velocity_cone"), nb::arg("hit_acceleration_max"), nb::arg("average_speed"),
          nb::arg("path_stretch"), nb::arg("duration"), nb::arg("cos_tolerance"))
      .def_prop_ro("basis",
                   [](const CandidateSampler& s) {
                     const SamplingParams& p = s.p;
                     return std::array<Vec3, 3>{Vec3{p.axis[0], p.axis[1], p.axis[2]},
                                                Vec3{p.e1[0], p.e1[1], p.e1[2]},
                                                Vec3{p.e2[0], p.e2[1], p.e2[2]}};
                   },
                   "(d, e1, e2): the desired direction and its orthonormal complement")
      .def(
          "sample",
          [](const CandidateSampler& s, In2 uniforms, Out2 position, Out2 velocity,
             Out2 acceleration, Out1 duration, OutBool normal_ok, int threads) {
            const std::size_t n = uniforms.shape(1);
            rows("uniforms", uniforms.shape(0), n, 7, n);
            rows("position", position.shape(0), position.shape(1), n, 3);
            rows("velocity", velocity.shape(0), velocity.shape(1), n, 3);
            rows("acceleration", acceleration.shape(0), acceleration.shape(1), n, 3);
            length("duration", duration.shape(0), n);
            length("normal_ok", normal_ok.shape(0), n);
            const double* u = uniforms.data();
            double *P = position.data(), *V = velocity.data(), *A = acceleration.data(),
                   *T = duration.data();
            bool* ok = normal_ok.data();
            std::size_t bad;
            {
              nb::gil_scoped_release release;
              bad = check_unit(u, 7 * n);
              if (bad == 7 * n)
                parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
                  sample_range(s.p, u, n, b, e, P, V, A, T, ok);
                });
            }
            if (bad != 7 * n)
              fail("uniforms[" + std::to_string(bad / n) + ", " + std::to_string(bad % n) +
                   "] = " + num(u[bad]) + ": must be in [0, 1)");
          },
          nb::arg("uniforms"), nb::arg("position").noconvert(), nb::arg("velocity").noconvert(),
          nb::arg("acceleration").noconvert(), nb::arg("duration").noconvert(),
          nb::arg("normal_ok").noconvert(),
          nb::arg("threads") = 0,
          "Candidates of the uniforms (7, N), each in [0, 1), into the (N, 3) and (N,) outputs.")
      .def(
          "draw",
          [](const CandidateSampler& s, Words seed, Vec3 start_velocity, Vec3 start_acceleration,
             std::optional<Out2> position, Out2 velocity, Out2 acceleration, Out1 duration,
             OutBool normal_ok, Out2 alpha, Out2 beta, Out2 gamma, Out1 cost, int threads) {
            const std::size_t n = duration.shape(0), words = seed.shape(0);
            if (words < 1 || words > 4096)
              fail("seed: expected 1 to 4096 32-bit words (numpy's coercion of the seed), got " +
                   std::to_string(words));
            if (n / kDrawChunk >= (std::size_t(1) << 32))
              fail("duration: " + std::to_string(n) + " candidates are too many");
            finite("start_velocity", start_velocity);
            finite("start_acceleration", start_acceleration);
            if (position) rows("position", position->shape(0), position->shape(1), n, 3);
            rows("velocity", velocity.shape(0), velocity.shape(1), n, 3);
            rows("acceleration", acceleration.shape(0), acceleration.shape(1), n, 3);
            length("normal_ok", normal_ok.shape(0), n);
            rows("alpha", alpha.shape(0), alpha.shape(1), n, 3);
            rows("beta", beta.shape(0), beta.shape(1), n, 3);
            rows("gamma", gamma.shape(0), gamma.shape(1), n, 3);
            length("cost", cost.shape(0), n);
            const DrawSeed key{seed.data(), static_cast<int>(words)};
            const DrawOutputs out{position ? position->data() : nullptr,
                                  velocity.data(),
                                  acceleration.data(),
                                  duration.data(),
                                  normal_ok.data(),
                                  alpha.data(),
                                  beta.data(),
                                  gamma.data(),
                                  cost.data()};
            double V[3], A[3];
            copy3(V, start_velocity);
            copy3(A, start_acceleration);
            nb::gil_scoped_release release;
            parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
              draw_range(s.p, key, n, V, A, b, e, out);
            });
          },
          nb::arg("seed"), nb::arg("start_velocity"), nb::arg("start_acceleration"),
          nb::arg("position").noconvert().none(), nb::arg("velocity").noconvert(),
          nb::arg("acceleration").noconvert(),
          nb::arg("duration").noconvert(), nb::arg("normal_ok").noconvert(),
          nb::arg("alpha").noconvert(), nb::arg("beta").noconvert(),
          nb::arg("gamma").noconvert(), nb::arg("cost").noconvert(), nb::arg("threads") = 0,
          "The planner's N = len(duration) candidates in one call (candidates.hpp, "
          "draw_and_solve_range): numpy's uniforms of the seed (uint32 words), chunk k of "
          "8192 from SeedSequence(seed, spawn_key=(k,)); their hit states into the (N, 3) and "
          "(N,) outputs (position None: not kept); the approach primitives from (start, "
          "start_velocity, start_acceleration) to them: jerk coefficients alpha, beta, gamma "
          "(N, 3) and cost (N,).");

  nb::class_<HitSpeedModel>(
      m, "HitSpeedModel",
      "Predicted sweet-spot speed along the desired direction at solved candidates' hits.")
      .def(
          "__init__",
          [](HitSpeedModel* self, Vec3 direction, Vec3 gravity, double yaw, Vec3 offset,
             Vec3 lever, In1 needed, In1 speeds, double yaw_rate, double yaw_per_racket) {
            HitSpeedParams p{};
            finite("direction", direction);
            finite("gravity", gravity);
            finite("yaw", yaw);
            finite("yaw_rate", yaw_rate);
            finite("yaw_per_racket", yaw_per_racket);
            p.yaw_rate = yaw_rate;
            p.yaw_per_racket = yaw_per_racket;
            finite("offset", offset);
            finite("lever", lever);
            copy3(p.direction, direction);
            copy3(p.gravity, gravity);
            copy3(p.offset, offset);
            copy3(p.lever, lever);
            p.cos_yaw = std::cos(yaw);
            p.sin_yaw = std::sin(yaw);
            new (self) HitSpeedModel{p, RacketTable(needed, speeds)};
          },
          nb::arg("direction"), nb::arg("gravity"), nb::arg("yaw"), nb::arg("offset"),
          nb::arg("lever"), nb::arg("needed"), nb::arg("speeds"), nb::arg("yaw_rate") = 0.0,
          nb::arg("yaw_per_racket") = 0.0)
      .def(
          "predict",
          [](const HitSpeedModel& h, Index index, In1 duration, In2 alpha, In2 beta, In2 gamma,
             In2 hit_velocity, In2 hit_acceleration, Out1 out, int threads) {
            const std::size_t n = duration.shape(0), k = index.shape(0);
            candidate_rows(n, alpha, beta, gamma, index);
            rows("hit_velocity", hit_velocity.shape(0), hit_velocity.shape(1), n, 3);
            rows("hit_acceleration", hit_acceleration.shape(0), hit_acceleration.shape(1), n, 3);
            length("out", out.shape(0), k);
            const std::int64_t* idx = index.data();
            const HitSpeedInputs in{h.table.needed.data(), h.table.speeds.data(), h.table.size(),
                                    duration.data(), alpha.data(), beta.data(), gamma.data(),
                                    hit_velocity.data(), hit_acceleration.data()};
            double* o = out.data();
            nb::gil_scoped_release release;
            parallel_for(k, threads, [&](std::size_t b, std::size_t e) {
              predict_range(h.p, in, idx, b, e, o);
            });
          },
          nb::arg("index"), nb::arg("duration"), nb::arg("alpha"), nb::arg("beta"),
          nb::arg("gamma"), nb::arg("hit_velocity"), nb::arg("hit_acceleration"),
          nb::arg("out").noconvert(),
          nb::arg("threads") = 0,
          "Predicted speeds out[j] of the candidates index[j] (int64) of the (N,) / (N, 3) arrays.");

  m.def(
      "stops_inside",
      [](Vec3 p0, Vec3 v0, Vec3 a0, Vec3 deceleration, double slowdown, double shortest,
         double brake_per_speed, double brake_min, double height, double reach, Vec3 box_lo,
         Vec3 box_hi, Vec3 lo, Vec3 hi, Index index, In1 duration, In2 alpha, In2 beta, In2 gamma,
         In1 speed, OutBool out, int threads) {
        StopRoomParams q{};
        for (const auto& [name, v] : {std::pair<const char*, Vec3>{"p0", p0}, {"v0", v0},
                                      {"a0", a0}, {"deceleration", deceleration},
                                      {"box_lo", box_lo}, {"box_hi", box_hi}, {"lo", lo},
                                      {"hi", hi}})
          finite(name, v);
        for (double d : deceleration)
          if (!(d > 0.0)) fail("deceleration: must be > 0, got " + num(d));
        copy3(q.p0, p0);
        copy3(q.v0, v0);
        copy3(q.a0, a0);
        copy3(q.deceleration, deceleration);
        copy3(q.box_lo, box_lo);
        copy3(q.box_hi, box_hi);
        copy3(q.lo, lo);
        copy3(q.hi, hi);
        finite("slowdown", slowdown);
        finite("shortest", shortest);
        finite("brake_per_speed", brake_per_speed);
        finite("brake_min", brake_min);
        finite("height", height);
        if (!(reach >= 0.0)) fail("reach: must be >= 0 (inf: none), got " + num(reach));
        q.slowdown = slowdown;
        q.shortest = shortest;
        q.brake_per_speed = brake_per_speed;
        q.brake_min = brake_min;
        q.height = height;
        q.reach = reach;
        const std::size_t n = duration.shape(0), k = index.shape(0);
        candidate_rows(n, alpha, beta, gamma, index);
        length("speed", speed.shape(0), k);
        length("out", out.shape(0), k);
        const std::int64_t* idx = index.data();
        const double *T = duration.data(), *al = alpha.data(), *be = beta.data(),
                     *ga = gamma.data(), *sp = speed.data();
        bool* o = out.data();
        nb::gil_scoped_release release;
        parallel_for(k, threads, [&](std::size_t b, std::size_t e) {
          stops_range(q, idx, T, al, be, ga, sp, b, e, o);
        });
      },
      nb::arg("p0"), nb::arg("v0"), nb::arg("a0"), nb::arg("deceleration"), nb::arg("slowdown"),
      nb::arg("shortest"), nb::arg("brake_per_speed"), nb::arg("brake_min"), nb::arg("height"),
      nb::arg("reach"), nb::arg("box_lo"), nb::arg("box_hi"), nb::arg("lo"), nb::arg("hi"),
      nb::arg("index"), nb::arg("duration"), nb::arg("alpha"), nb::arg("beta"), nb::arg("gamma"),
      nb::arg("speed"), nb::arg("out").noconvert(), nb::arg("threads") = 0,
      "The planner's room test (candidates.hpp, stops_inside) of the candidates index[j] (int64) "
      "with predicted speeds speed[j], into out[j], on `threads` threads (0: all cores).");

  m.def(
      "racket_speed",
      [](In1 needed, In1 speeds, In1 hit_time, Out1 out, int threads) {
        const RacketTable table(needed, speeds);
        const std::size_t n = hit_time.shape(0);
        length("out", out.shape(0), n);
        const double* t = hit_time.data();
        double* o = out.data();
        nb::gil_scoped_release release;
        parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
          lookup_range(table.needed.data(), table.speeds.data(), table.size(), t, b, e, o);
        });
      },
      nb::arg("needed"), nb::arg("speeds"), nb::arg("hit_time"), nb::arg("out").noconvert(),
      nb::arg("threads") = 0,
      "speeds[k] for the largest k with needed[k] <= hit_time (0 if none), per hit time.");

  // bound as the kernel's own parameter struct, so that bind_wholebody.cpp's CandidateVerifier
  // can take it (one nanobind type, visible to both files through verify.hpp)
  nb::class_<RacketBallParams>(
      m, "RacketBallTest",
      "The sampled racket-ball test of an approach, in the racket's own frame (verify.hpp).")
      .def(
          "__init__",
          [](RacketBallParams* self, double close, double near, Vec3 cog, Vec3 k,
             double q_ref, Vec3 axis, double length, Vec3 normal, double front, double dt) {
            RacketBallParams p{};
            finite("cog", cog);
            finite("k", k);
            finite("q_ref", q_ref);
            finite("axis", axis);
            finite("normal", normal);
            finite("front", front);
            if (!(close >= 0.0)) fail("close: must be >= 0, got " + num(close));
            if (!(near >= 0.0)) fail("near: must be >= 0, got " + num(near));
            if (!(length >= 0.0 && std::isfinite(length)))
              fail("length: must be finite and >= 0, got " + num(length));
            if (!(dt > 0.0 && std::isfinite(dt))) fail("dt: must be finite and > 0, got " + num(dt));
            p.close = close;
            p.near = near;
            copy3(p.cog, cog);
            copy3(p.k, k);
            p.q_ref = q_ref;
            copy3(p.axis, axis);
            p.length = length;
            copy3(p.normal, normal);
            p.front = front;
            p.dt = dt;
            new (self) RacketBallParams(p);
          },
          nb::arg("close"), nb::arg("near"),
          nb::arg("cog"), nb::arg("k"), nb::arg("q_ref"), nb::arg("axis"), nb::arg("length"),
          nb::arg("normal"), nb::arg("front"), nb::arg("dt"))
      .def(
          "clear",
          [](const RacketBallParams& test, In1 primitive, double duration, In1 starts, In1 ends,
             In2 coefficients, In1 yaw_starts, In1 yaw_ends, In2 yaw_coefficients,
             const binding::YawCoupling& coupling, Vec3 ball, Vec3 gravity) {
            finite("ball", ball);
            finite("gravity", gravity);
            RacketBallParams p = test;
            copy3(p.ball, ball);
            copy3(p.gravity, gravity);
            length("primitive", primitive.shape(0), 18);
            if (!(duration >= 0.0 && std::isfinite(duration)))
              fail("duration: must be finite and >= 0, got " + num(duration));
            if (duration / test.dt > 1e7)
              fail("duration: " + num(duration) + " s is more than 1e7 samples of " + num(test.dt));
            const JointPiecewise racket = joint_table(starts, ends, coefficients);
            const YawMap yaw = yaw_map(coupling, yaw_starts, yaw_ends, yaw_coefficients);
            const Primitive approach = binding::primitive_from_row(primitive.data(), duration);
            nb::gil_scoped_release release;
            return racket_clear_of_ball(p, approach, racket, yaw);
          },
          nb::arg("primitive"), nb::arg("duration"), nb::arg("starts"), nb::arg("ends"),
          nb::arg("coefficients"), nb::arg("yaw_starts"), nb::arg("yaw_ends"),
          nb::arg("yaw_coefficients"), nb::arg("coupling"), nb::arg("ball"), nb::arg("gravity"),
          "Whether the racket (joint table starts, ends, (S, W) coefficients) stays clear of the "
          "ball (centre `ball`) before the hit of the primitive (p0, v0, a0, alpha, beta, gamma: "
          "(18,)) of this duration, under `gravity`, the body's yaw that of the yaw map (the "
          "free yaw's joint table yaw_*, the coupling Φ).");

  nb::class_<binding::YawCoupling>(
      m, "YawCoupling",
      "Φ(q) of a plan's yaw map (verify.hpp, YawMap): power-basis coefficients in "
      "x = (q - center) * scale.")
      .def(
          "__init__",
          [](binding::YawCoupling* self, In1 phi, double center, double scale) {
            const std::size_t n = phi.shape(0);
            if (n < 1 || n > 64) fail("phi: expected 1 to 64 coefficients");
            for (std::size_t k = 0; k < n; ++k)
              if (!std::isfinite(phi.data()[k])) fail("phi: contains NaN or inf");
            finite("center", center);
            if (!(std::isfinite(scale) && scale > 0.0))
              fail("scale: must be finite and > 0, got " + num(scale));
            new (self) binding::YawCoupling{std::vector<double>(phi.data(), phi.data() + n),
                                            center, scale};
          },
          nb::arg("phi"), nb::arg("center"), nb::arg("scale"))
      .def_prop_ro("phi", [](const binding::YawCoupling& c) { return c.phi; })
      .def_ro("center", &binding::YawCoupling::center)
      .def_ro("scale", &binding::YawCoupling::scale);

  m.def(
      "yaw_states",
      [](const binding::YawCoupling& coupling, In1 times, In1 q, In1 q_dot, In1 q_ddot,
         In1 yaw_starts, In1 yaw_ends, In2 yaw_coefficients, Out2 out) {
        const std::size_t K = times.shape(0);
        length("q", q.shape(0), K);
        length("q_dot", q_dot.shape(0), K);
        length("q_ddot", q_ddot.shape(0), K);
        rows("out", out.shape(0), out.shape(1), K, 3);
        const YawMap yaw = yaw_map(coupling, yaw_starts, yaw_ends, yaw_coefficients);
        const double *t = times.data(), *a = q.data(), *b = q_dot.data(), *c = q_ddot.data();
        double* o = out.data();
        nb::gil_scoped_release release;
        for (std::size_t k = 0; k < K; ++k)
          yaw_state(yaw, t[k], a[k], b[k], c[k], o[3 * k], o[3 * k + 1], o[3 * k + 2]);
      },
      nb::arg("coupling"), nb::arg("times"), nb::arg("q"), nb::arg("q_dot"), nb::arg("q_ddot"),
      nb::arg("yaw_starts"), nb::arg("yaw_ends"), nb::arg("yaw_coefficients"),
      nb::arg("out").noconvert(),
      "The yaw, yaw rate and yaw acceleration (K, 3) of a yaw map (verify.hpp, yaw_state) at "
      "times (K,) with the racket at q, q_dot, q_ddot (K,).");

  m.def(
      "select_order",
      [](In1 cost, In1 speed, double target, double band, std::size_t count, OutIndex order,
         std::optional<Index> cost_index, int threads) {
        const std::size_t n = speed.shape(0);
        const std::int64_t* ci = nullptr;
        if (cost_index) {
          length("cost_index", cost_index->shape(0), n);
          ci = cost_index->data();
          const std::int64_t m = static_cast<std::int64_t>(cost.shape(0));
          for (std::size_t j = 0; j < n; ++j)
            if (ci[j] < 0 || ci[j] >= m)
              fail("cost_index[" + std::to_string(j) + "] = " + std::to_string(ci[j]) +
                   ": out of range for " + std::to_string(m) + " costs");
        } else {
          length("cost", cost.shape(0), n);
        }
        if (!(band > 0.0 && std::isfinite(band))) fail("band: must be finite and > 0, got " + num(band));
        if (std::isnan(target)) fail("target: must not be NaN");
        if (threads < 0) fail("threads: must be >= 0 (0: all cores), got " + std::to_string(threads));
        if (order.shape(0) < std::min(count, n))
          fail("order: expected room for " + std::to_string(std::min(count, n)) + " indices");
        std::vector<double> classes(count);
        const double *c = cost.data(), *s = speed.data();
        std::int64_t* o = order.data();
        double threshold = 0.0;
        std::size_t kept;
        {
          nb::gil_scoped_release release;
          kept = select_order_parallel(c, s, n, target, band, count, o, classes.data(),
                                       threshold, ci, threads);
        }
        return std::make_pair(kept, threshold);
      },
      nb::arg("cost"), nb::arg("speed"), nb::arg("target"), nb::arg("band"), nb::arg("count"),
      nb::arg("order").noconvert(), nb::arg("cost_index").none() = nb::none(),
      nb::arg("threads") = 1,
      "The selection order (aerialswing/candidates.hpp, select_order): the first `count` "
      "candidates by (class, cost, index) into order (candidate j's cost cost[cost_index[j]] "
      "when cost_index is given, else cost[j]); returns (how many, the threshold). On `threads` "
      "workers (0: all cores; the same result for any number).");

  m.def(
      "sample_pieces",
      [](In2 parts, Index lengths, In1 times, In1 starts, In1 ends, In2 coefficients, In1 rest,
         int joint, Out2 out) {
        const std::size_t P = parts.shape(0), K = times.shape(0), n = rest.shape(0);
        rows("parts", P, parts.shape(1), P, 20);
        length("lengths", lengths.shape(0), P);
        std::size_t total = 0;
        for (std::size_t j = 0; j < P; ++j) {
          if (lengths.data()[j] < 0)
            fail("lengths[" + std::to_string(j) + "] = " + std::to_string(lengths.data()[j]) +
                 ": must be >= 0");
          total += static_cast<std::size_t>(lengths.data()[j]);
        }
        if (total != K)
          fail("lengths: sum to " + std::to_string(total) + " but times has " + std::to_string(K));
        if (n < 1 || n > 4096) fail("rest: expected 1 or more joint angles");
        if (joint < 0 || static_cast<std::size_t>(joint) >= n)
          fail("joint: " + std::to_string(joint) + " out of range for " + std::to_string(n) +
               " joints");
        rows("out", out.shape(0), out.shape(1), K, 15 + 3 * n);
        const JointPiecewise racket = joint_table(starts, ends, coefficients);
        const double *table = parts.data(), *t = times.data(), *r = rest.data();
        const std::int64_t* len = lengths.data();
        double* o = out.data();
        nb::gil_scoped_release release;
        std::size_t start = 0;
        for (std::size_t j = 0; j < P; ++j) {
          const double* row = table + 20 * j;
          const std::size_t count = static_cast<std::size_t>(len[j]);
          sample_piece(binding::primitive_from_row(row, row[18]), row[19], racket, r, static_cast<int>(n), joint,
                       t + start, count, o + (15 + 3 * n) * start);
          start += count;
        }
      },
      nb::arg("parts"), nb::arg("lengths"), nb::arg("times"), nb::arg("starts"), nb::arg("ends"),
      nb::arg("coefficients"), nb::arg("rest"), nb::arg("joint"), nb::arg("out").noconvert(),
      "The samples of P pieces (parts (P, 20): p0, v0, a0, alpha, beta, gamma, duration, offset) "
      "at their consecutive runs of `lengths` times, into out (K, 15 + 3n): the CoG state "
      "(position ... snap) at clamp(t - offset, 0, duration), then q, q_dot, q_ddot (n each): "
      "at `rest` except `joint`, which follows the piecewise polynomial (starts, ends, "
      "coefficients).");

  m.def(
      "time_grid",
      [](double end, std::size_t steps, double step, std::vector<double> extra, double offset,
         Out1 out) {
        if (!(end > 0.0 && std::isfinite(end))) fail("end: must be finite and > 0, got " + num(end));
        if (steps < 2 || steps > (1u << 26)) fail("steps: expected 2 or more, got " + std::to_string(steps));
        if (!(step > 0.0 && std::isfinite(step))) fail("step: must be finite and > 0, got " + num(step));
        finite("offset", offset);
        for (std::size_t i = 0; i < extra.size(); ++i)
          if (std::isnan(extra[i])) fail("extra[" + std::to_string(i) + "]: must not be NaN");
        if (out.shape(0) < steps + extra.size())
          fail("out: expected room for " + std::to_string(steps + extra.size()) + " points, got " +
               std::to_string(out.shape(0)));
        double* o = out.data();
        nb::gil_scoped_release release;
        return time_grid(end, steps, step, extra.data(), extra.size(), offset, o);
      },
      nb::arg("end"), nb::arg("steps"), nb::arg("step"), nb::arg("extra"), nb::arg("offset"),
      nb::arg("out").noconvert(),
      "offset + the grid k*step (k < steps, the last point `end`) merged with the `extra` points "
      "inside (0, end), near-repeats (<= 1e-9 s) dropped, into out; returns the point count.");

  m.def(
      "status_census",
      [](Codes status, Flags ok, int feasible, OutIndex counts, OutIndex index, int threads) {
        const std::size_t n = status.shape(0);
        length("ok", ok.shape(0), n);
        length("counts", counts.shape(0), 256);
        length("index", index.shape(0), n);
        if (feasible < -128 || feasible > 127) fail("feasible: must be an int8 code, got " + std::to_string(feasible));
        if (threads < 0) fail("threads: must be >= 0 (0: all cores), got " + std::to_string(threads));
        const std::int8_t* s = status.data();
        const bool* o = ok.data();
        std::int64_t *c = counts.data(), *i = index.data();
        nb::gil_scoped_release release;
        return status_census_parallel(s, o, n, static_cast<std::int8_t>(feasible), c, i, threads);
      },
      nb::arg("status"), nb::arg("ok"), nb::arg("feasible"), nb::arg("counts").noconvert(),
      nb::arg("index").noconvert(),
      nb::arg("threads") = 1,
      "Counts (256,) of the int8 status codes (as bytes) where ok, and the indices of the "
      "`feasible` ones among them into index; returns how many. On `threads` workers (0: all "
      "cores; the same result for any number).");

  auto swing_limits = [](double velocity, double acceleration, double jerk,
                         std::array<double, 3> peaks) {
    if (!(velocity > 0.0 && acceleration > 0.0 && jerk > 0.0))
      fail("limits: velocity, acceleration and jerk must be > 0, got " + num(velocity) + ", " +
           num(acceleration) + ", " + num(jerk));
    return SwingLimits{velocity, acceleration, jerk, peaks[0], peaks[1], peaks[2]};
  };

  m.def(
      "swing_layout",
      [swing_limits](double speed, double q0, double hit_angle, double direction, double velocity,
                     double acceleration, double jerk, std::array<double, 3> peaks) {
        const SwingLimits l = swing_limits(velocity, acceleration, jerk, peaks);
        double swept, needed;
        swing_layout(speed, q0, hit_angle, direction, l, swept, needed);
        return std::make_pair(swept, needed);
      },
      nb::arg("speed"), nb::arg("q0"), nb::arg("hit_angle"), nb::arg("direction"),
      nb::arg("velocity"), nb::arg("acceleration"), nb::arg("jerk"), nb::arg("peaks"),
      "(swept angle, time needed) of the racket swing at unsigned hit speed `speed`; `peaks`: the "
      "unit quintic's peak velocity, acceleration and jerk constants.");

  m.def(
      "swing_speed_fitting",
      [swing_limits](double low, double high, int iterations, double q0, double hit_angle,
                     double direction, double velocity, double acceleration, double jerk,
                     std::array<double, 3> peaks, double hit_time) {
        const SwingLimits l = swing_limits(velocity, acceleration, jerk, peaks);
        if (iterations < 0 || iterations > 1100)
          fail("iterations: expected 0..1100, got " + std::to_string(iterations));
        return swing_speed_fitting(low, high, iterations, q0, hit_angle, direction, l, hit_time);
      },
      nb::arg("low"), nb::arg("high"), nb::arg("iterations"), nb::arg("q0"), nb::arg("hit_angle"),
      nb::arg("direction"), nb::arg("velocity"), nb::arg("acceleration"), nb::arg("jerk"),
      nb::arg("peaks"), nb::arg("hit_time"),
      "The largest speed in [low, high] whose swing fits in hit_time, by `iterations` bisection "
      "steps (the last speed known to fit).");
}
