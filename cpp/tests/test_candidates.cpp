// C++ tests of the planner's candidate kernels (candidates.hpp), run by ctest.
// Oracles: long double libm, explicit Euler-angle rotations, finite differences of the sweet
// spot's path, a linear scan of the racket table — not the code under test.
#include <aerialswing/candidates.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <algorithm>
#include <random>
#include <vector>

using namespace aerialswing;

#include "expect.hpp"

static const long double kTwoPiL = 6.283185307179586476925286766559005768L;
static const double kG[3] = {0.0, 0.0, -9.81};

// ---- cos/sin of 2πu and the cube root: within about 1 ulp ------------------------------------------
static void test_sincos_turns() {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<double> us = {0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0 - 0x1p-53,
                            0x1p-53, 0.1, 0.3};
  for (int i = 0; i < 200000; ++i) us.push_back(U(rng));
  double worst = 0.0;
  for (double u : us) {
    double c, s;
    sincos_turns(u, c, s);
    const long double a = kTwoPiL * static_cast<long double>(u);
    const double ec = std::fabs(static_cast<double>(c - cosl(a)));
    const double es = std::fabs(static_cast<double>(s - sinl(a)));
    // values in [−1, 1]: an absolute error of one ulp of 1 (2^-52) is about 1 ulp or better
    worst = std::fmax(worst, std::fmax(ec, es));
    EXPECT(ec <= 0x1p-52 && es <= 0x1p-52, "u = %.17g: cos err %g, sin err %g", u, ec, es);
  }
  double c, s;
  sincos_turns(0.0, c, s);
  EXPECT(c == 1.0 && s == 0.0, "u = 0: (%g, %g)", c, s);
  sincos_turns(0.25, c, s);
  EXPECT(c == 0.0 && s == 1.0, "u = 1/4: (%g, %g)", c, s);
  sincos_turns(0.5, c, s);
  EXPECT(c == -1.0 && s == 0.0, "u = 1/2: (%g, %g)", c, s);
  std::printf("sincos_turns: worst abs error %.3g\n", worst);
}

static void test_cbrt_unit() {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<double> xs = {1.0, 0.125, 0.5, 0x1p-53, 0x1p-48, 0x1p-24, 0x1p-3, 0x1.fffffffffffffp-1,
                            1e-10, 0.3};
  for (int i = 0; i < 200000; ++i) xs.push_back(U(rng));
  for (int i = 0; i < 20000; ++i) xs.push_back(std::ldexp(U(rng), -static_cast<int>(rng() % 53)));
  double worst = 0.0;
  for (double x : xs) {
    if (x == 0.0) continue;
    const double t = cbrt_unit(x);
    const long double exact = cbrtl(static_cast<long double>(x));
    const double ulp = std::nextafter(static_cast<double>(exact), 2.0) - static_cast<double>(exact);
    const double err = std::fabs(static_cast<double>(t - exact)) / ulp;
    worst = std::fmax(worst, err);
    EXPECT(err <= 1.0, "x = %.17g: cbrt error %.3g ulp", x, err);
  }
  EXPECT(cbrt_unit(0.0) == 0.0, "cbrt(0) = %g", cbrt_unit(0.0));
  EXPECT(cbrt_unit(1.0) == 1.0 && cbrt_unit(0.125) == 0.5, "exact cubes");
  std::printf("cbrt_unit: worst error %.3g ulp\n", worst);
}

static void test_orthonormal_basis() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    double a[3] = {N(rng), N(rng), trial % 5 == 0 ? 30.0 : N(rng)};  // some near ±z
    const double na = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    for (double& x : a) x /= na;
    double e1[3], e2[3];
    orthonormal_basis(a, e1, e2);
    auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
    EXPECT(std::fabs(dot(e1, e1) - 1) < 1e-15 && std::fabs(dot(e2, e2) - 1) < 1e-15, "unit");
    EXPECT(std::fabs(dot(a, e1)) < 1e-15 && std::fabs(dot(a, e2)) < 1e-15 &&
               std::fabs(dot(e1, e2)) < 1e-15, "orthogonal");
    // right-handed: a × e1 = e2
    const double c[3] = {a[1] * e1[2] - a[2] * e1[1], a[2] * e1[0] - a[0] * e1[2],
                         a[0] * e1[1] - a[1] * e1[0]};
    EXPECT(std::fabs(c[0] - e2[0]) + std::fabs(c[1] - e2[1]) + std::fabs(c[2] - e2[2]) < 1e-15,
           "right-handed");
  }
}

// ---- the hit attitude: against the ZYX Euler construction ------------------------------------------
struct Mat {
  double m[3][3];
};

static Mat rotation_zyx(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch),
               sp = std::sin(pitch), cy = std::cos(yaw), sy = std::sin(yaw);
  Mat R;
  R.m[0][0] = cy * cp; R.m[0][1] = cy * sp * sr - sy * cr; R.m[0][2] = cy * sp * cr + sy * sr;
  R.m[1][0] = sy * cp; R.m[1][1] = sy * sp * sr + cy * cr; R.m[1][2] = sy * sp * cr - cy * sr;
  R.m[2][0] = -sp;     R.m[2][1] = cp * sr;                R.m[2][2] = cp * cr;
  return R;
}

/// Attitude at fixed yaw with body z along a − g (roll = −asin n'_y, pitch = atan2(n'_x, n'_z)).
static Mat attitude(const double (&a)[3], double yaw) {
  double n[3] = {a[0] - kG[0], a[1] - kG[1], a[2] - kG[2]};
  const double f = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& x : n) x /= f;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double lx = c * n[0] + s * n[1], ly = -s * n[0] + c * n[1], lz = n[2];
  return rotation_zyx(-std::asin(ly), std::atan2(lx, lz), yaw);
}

static void apply(const Mat& R, const double* x, double* y) {
  for (int i = 0; i < 3; ++i) y[i] = R.m[i][0] * x[0] + R.m[i][1] * x[1] + R.m[i][2] * x[2];
}

static void test_hit_candidate() {
  SamplingParams p{};
  const double d[3] = {0.8, 0.6, 0.0};
  for (int k = 0; k < 3; ++k) p.axis[k] = d[k];
  orthonormal_basis(p.axis, p.e1, p.e2);
  const double cone = 0.4, yaw = 0.7;
  p.speed_lo = 0.5;
  p.speed_span = 3.5;
  p.cone_span = 1.0 - std::cos(cone);
  p.acceleration_max = 2.5;
  p.average_lo = 0.3;
  p.average_span = 2.7;
  p.cos_yaw = std::cos(yaw);
  p.sin_yaw = std::sin(yaw);
  for (int k = 0; k < 3; ++k) p.gravity[k] = kG[k];
  const double offset[3] = {0.35, -0.7, 0.05}, normal[3] = {0.9, 0.1, 0.42};
  const double ball[3] = {1.5, 0.5, 1.4}, start[3] = {0.0, 0.0, 1.5};
  for (int k = 0; k < 3; ++k) {
    p.offset[k] = offset[k];
    p.normal[k] = normal[k];
    p.ball[k] = ball[k];
    p.start[k] = start[k];
  }
  p.path_stretch = 1.2;
  p.duration_lo = 0.8;
  p.duration_hi = 4.0;
  p.cos_tolerance = 0.9;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int ok_count = 0, clipped = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double u[7] = {U(rng), U(rng), U(rng), U(rng), U(rng), U(rng), U(rng)};
    const HitCandidate h = hit_candidate(p, u[0], u[1], u[2], u[3], u[4], u[5], u[6]);
    const double speed = std::sqrt(h.velocity[0] * h.velocity[0] + h.velocity[1] * h.velocity[1] +
                                   h.velocity[2] * h.velocity[2]);
    EXPECT(std::fabs(speed - (0.5 + 3.5 * u[0])) < 1e-14, "speed %g", speed);
    const double along = (h.velocity[0] * d[0] + h.velocity[1] * d[1] + h.velocity[2] * d[2]) / speed;
    EXPECT(std::fabs(along - (1.0 - p.cone_span * u[1])) < 1e-14, "cos angle %g", along);
    const double* a = h.acceleration;
    const double r = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    EXPECT(std::fabs(r - 2.5 * std::cbrt(u[4])) < 1e-14, "radius %g", r);
    EXPECT(std::fabs(a[2] - r * (2 * u[3] - 1)) < 1e-14, "polar");
    // the sweet spot on the ball: hit position + R·offset = ball, R from Euler angles
    const double acc[3] = {a[0], a[1], a[2]};
    const Mat R = attitude(acc, yaw);
    double o[3], m[3];
    apply(R, offset, o);
    apply(R, normal, m);
    for (int k = 0; k < 3; ++k)
      EXPECT(std::fabs(h.position[k] + o[k] - ball[k]) < 1e-14, "sweet spot axis %d", k);
    const double cos_normal = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
    if (std::fabs(cos_normal - p.cos_tolerance) > 1e-12)
      EXPECT(h.normal_ok == (cos_normal >= p.cos_tolerance), "normal_ok %d vs %g", h.normal_ok,
             cos_normal);
    ok_count += h.normal_ok;
    // duration: stretched distance / average speed, clipped
    double dist2 = 0.0;
    for (int k = 0; k < 3; ++k) dist2 += (h.position[k] - start[k]) * (h.position[k] - start[k]);
    const double T = std::fmin(4.0, std::fmax(0.8, 1.2 * std::sqrt(dist2) / (0.3 + 2.7 * u[6])));
    EXPECT(std::fabs(h.duration - T) < 1e-14 * T, "duration %g vs %g", h.duration, T);
    clipped += (h.duration == 0.8 || h.duration == 4.0);
  }
  EXPECT(ok_count > 0 && ok_count < n, "normal_ok must filter: %d of %d", ok_count, n);
  EXPECT(clipped > 0 && clipped < n, "durations clipped: %d of %d", clipped, n);
  // a degenerate attitude (a = g: no thrust direction) is NaN and never normal_ok
  SamplingParams q = p;
  q.gravity[2] = -2.5 * 0.5;  // radius 2.5·∛(1/8) = 1.25 straight down (cos θ = −1) equals g
  const HitCandidate h = hit_candidate(q, 0.5, 0.5, 0.5, 0.0, 0.125, 0.0, 0.5);
  EXPECT(!h.normal_ok && std::isnan(h.position[0]) && std::isnan(h.duration),
         "degenerate: ok %d, position %g, duration %g", h.normal_ok, h.position[0], h.duration);
}

// ---- the racket table: against a linear scan -------------------------------------------------------
static void test_racket_speed() {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int m : {1, 2, 3, 7, 64, 257}) {
    std::vector<double> needed(m), speeds(m);
    double t = 0.3;
    for (int k = 0; k < m; ++k) {
      t += (k % 4 == 0) ? 0.0 : U(rng) * 0.05;  // repeated entries too
      needed[k] = t;
      speeds[k] = 0.1 * k + 0.05;
    }
    for (int trial = 0; trial < 2000; ++trial) {
      const double T = trial < m ? needed[trial] : 0.2 + U(rng) * (t + 0.2);
      int last = -1;
      for (int k = 0; k < m; ++k)
        if (needed[k] <= T) last = k;
      const double want = last >= 0 ? speeds[last] : 0.0;
      const double got = racket_speed(needed.data(), speeds.data(), m, T);
      EXPECT(got == want, "m = %d, T = %g: %g vs %g", m, T, got, want);
    }
    EXPECT(racket_speed(needed.data(), speeds.data(), m, std::nan("")) == 0.0, "NaN time");
  }
}

// ---- predicted hit speed: against a finite difference of the sweet spot's path ---------------------
static void test_predict_hit_speed() {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    HitSpeedParams p{};
    double d[3] = {U(rng), U(rng), 0.3 * U(rng)};
    const double nd = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int k = 0; k < 3; ++k) {
      p.direction[k] = d[k] / nd;
      p.gravity[k] = kG[k];
      p.offset[k] = 0.6 * U(rng);
      p.lever[k] = 0.5 * U(rng);
    }
    const double yaw = 3.0 * U(rng);
    p.cos_yaw = std::cos(yaw);
    p.sin_yaw = std::sin(yaw);
    const double T = 1.0 + U(rng) * 0.5, w_r = 4.0 + 3.0 * U(rng);
    double alpha[3], beta[3], gamma[3], v[3], a[3], j[3];
    for (int k = 0; k < 3; ++k) {
      alpha[k] = 3 * U(rng);
      beta[k] = 3 * U(rng);
      gamma[k] = 3 * U(rng);
      v[k] = 2 * U(rng);
      a[k] = 2 * U(rng);
      j[k] = gamma[k] + beta[k] * T + alpha[k] * T * T / 2;
    }
    const double got = predict_hit_speed(p, T, alpha, beta, gamma, v, a, w_r);
    // sweet spot path near the hit: CoG x(t) = v s + a s²/2 + j s³/6 (s = t − T), attitude from
    // a(s) = a + j s, racket turning at w_r: base-frame offset o + k w_r s
    auto spot = [&](double s, double* out) {
      const double acc[3] = {a[0] + j[0] * s, a[1] + j[1] * s, a[2] + j[2] * s};
      const Mat R = attitude(acc, yaw);
      const double o[3] = {p.offset[0] + p.lever[0] * w_r * s, p.offset[1] + p.lever[1] * w_r * s,
                           p.offset[2] + p.lever[2] * w_r * s};
      double ro[3];
      apply(R, o, ro);
      for (int k = 0; k < 3; ++k)
        out[k] = v[k] * s + a[k] * s * s / 2 + j[k] * s * s * s / 6 + ro[k];
    };
    const double h = 1e-5;
    double sp[3], sm[3];
    spot(h, sp);
    spot(-h, sm);
    double want = 0.0;
    for (int k = 0; k < 3; ++k) want += (sp[k] - sm[k]) / (2 * h) * p.direction[k];
    EXPECT(std::fabs(got - want) < 1e-7 * (1 + std::fabs(want)), "trial %d: %.12g vs %.12g",
           trial, got, want);
  }
}

// ---- batch loops: the same as the kernels, any range split -----------------------------------------
static void test_batch_loops() {
  SamplingParams p{};
  p.axis[0] = 1.0;
  orthonormal_basis(p.axis, p.e1, p.e2);
  p.speed_span = 1.0;
  p.cone_span = 0.1;
  p.acceleration_max = 2.0;
  p.average_lo = 1.0;
  p.cos_yaw = 1.0;
  p.gravity[2] = -9.81;
  p.offset[0] = 0.3;
  p.normal[0] = 1.0;
  p.ball[0] = 1.0;
  p.path_stretch = 1.0;
  p.duration_lo = 0.5;
  p.duration_hi = 3.0;
  p.cos_tolerance = 0.95;
  const std::size_t n = 1000;
  std::vector<double> u(7 * n);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (double& x : u) x = U(rng);
  std::vector<double> P(3 * n), V(3 * n), A(3 * n), T(n);
  std::vector<char> ok(n);
  sample_candidates_range(p, u.data(), n, 0, 400, P.data(), V.data(), A.data(), T.data(),
                          reinterpret_cast<bool*>(ok.data()));
  sample_candidates_range(p, u.data(), n, 400, n, P.data(), V.data(), A.data(), T.data(),
                          reinterpret_cast<bool*>(ok.data()));
  for (std::size_t i = 0; i < n; i += 37) {
    const HitCandidate h = hit_candidate(p, u[i], u[n + i], u[2 * n + i], u[3 * n + i],
                                         u[4 * n + i], u[5 * n + i], u[6 * n + i]);
    for (int k = 0; k < 3; ++k)
      EXPECT(P[3 * i + k] == h.position[k] && V[3 * i + k] == h.velocity[k] &&
                 A[3 * i + k] == h.acceleration[k], "row %zu", i);
    EXPECT(T[i] == h.duration && static_cast<bool>(ok[i]) == h.normal_ok, "row %zu", i);
  }
  EXPECT(first_outside_unit(u.data(), 7 * n) == 7 * n, "all in [0, 1)");
  u[123] = 1.0;
  EXPECT(first_outside_unit(u.data(), 7 * n) == 123, "u = 1 is outside");
  u[50] = std::nan("");
  EXPECT(first_outside_unit(u.data(), 7 * n) == 50, "NaN is outside");
}

// ---- the selection order: a full sort of every candidate by (class, cost, index) ---------------
static void test_select_order() {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t n = 1 + rng() % 300;
    const std::size_t count = 1 + rng() % 9;
    std::vector<double> cost(n), speed(n);
    for (std::size_t i = 0; i < n; ++i) {
      cost[i] = trial % 4 == 0 ? std::floor(4.0 * U(rng)) : 5.0 * U(rng);  // ties on every 4th
      speed[i] = trial % 5 == 0 ? 0.5 * std::floor(12.0 * U(rng)) : 6.0 * U(rng);
    }
    if (trial % 7 == 0) cost[rng() % n] = std::nan("");
    if (trial % 11 == 0) speed[rng() % n] = std::nan("");
    const double target = trial % 3 == 0 ? 0.0 : 5.5, band = 0.2;
    std::vector<std::int64_t> order(count);
    std::vector<double> classes(count);
    double threshold = 0.0;
    const std::size_t kept = select_order(cost.data(), speed.data(), n, target, band, count,
                                          order.data(), classes.data(), threshold);
    // the oracle: the threshold and classes from their definitions, every index sorted
    bool any_nan = false;
    double best = -INFINITY;
    for (double s : speed) {
      any_nan |= std::isnan(s);
      best = std::max(best, s);
    }
    const double want_threshold = any_nan ? std::nan("") : (best >= target ? target : best - band);
    std::vector<double> klass(n);
    for (std::size_t i = 0; i < n; ++i)
      klass[i] = speed[i] >= want_threshold ? 0.0 : std::floor((want_threshold - speed[i]) / band) + 1.0;
    std::vector<std::int64_t> all(n);
    for (std::size_t i = 0; i < n; ++i) all[i] = static_cast<std::int64_t>(i);
    auto key = [](double x) { return std::isnan(x) ? INFINITY : x; };  // NaN last, NaNs equal
    std::stable_sort(all.begin(), all.end(), [&](std::int64_t a, std::int64_t b) {
      const bool na = std::isnan(klass[a]), nb = std::isnan(klass[b]);
      if (na != nb) return nb;
      if (!na && klass[a] != klass[b]) return klass[a] < klass[b];
      const bool ca = std::isnan(cost[a]), cb = std::isnan(cost[b]);
      if (ca != cb) return cb;
      return !ca && key(cost[a]) < key(cost[b]);
    });
    EXPECT(kept == std::min(count, n), "trial %d: kept %zu", trial, kept);
    EXPECT(std::isnan(want_threshold) ? std::isnan(threshold) : threshold == want_threshold,
           "trial %d: threshold %g, want %g", trial, threshold, want_threshold);
    for (std::size_t j = 0; j < kept; ++j)
      EXPECT(order[j] == all[j], "trial %d: order[%zu] = %lld, want %lld", trial, j,
             static_cast<long long>(order[j]), static_cast<long long>(all[j]));
  }
}

int main() {
  test_sincos_turns();
  test_cbrt_unit();
  test_orthonormal_basis();
  test_hit_candidate();
  test_racket_speed();
  test_predict_hit_speed();
  test_batch_loops();
  test_select_order();
  return test_result("all candidate tests passed");
}
