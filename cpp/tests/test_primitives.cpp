// C++ tests of the primitive core (run by ctest, under ASan/UBSan in scripts/test).
// Oracles: explicit formulas, dense sampling and Simpson quadrature, not the code under test.
#include <aerialswing/aerialswing.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

using namespace aerialswing;

#include "expect.hpp"

static bool close(double a, double b, double rel, double scale = 1.0) {
  return std::fabs(a - b) <= rel * std::fmax(std::fabs(b), scale);
}

static const double kG[3] = {0.0, 0.0, -9.81};

// ---- polynomial helpers -------------------------------------------------------------------------
static void test_bernstein() {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    double c[7], b[7];
    for (double& x : c) x = U(rng);
    poly::power_to_bernstein<6>(c, b);
    // explicit Bernstein evaluation equals Horner; coefficients bound the values
    double lo = b[0], hi = b[0];
    for (double x : b) { lo = std::fmin(lo, x); hi = std::fmax(hi, x); }
    for (int i = 0; i <= 100; ++i) {
      const double s = i / 100.0;
      double bern = 0.0;
      for (int k = 0; k <= 6; ++k)
        bern += b[k] * poly::binomial(6, k) * std::pow(s, k) * std::pow(1 - s, 6 - k);
      const double h = poly::horner<6>(c, s);
      EXPECT(close(bern, h, 1e-12, 10.0), "bernstein %g vs horner %g", bern, h);
      EXPECT(h >= lo - 1e-12 && h <= hi + 1e-12, "range");
    }
    EXPECT(b[0] == c[0], "b0");
    // de Casteljau halves reproduce the polynomial on [0, 1/2] and [1/2, 1]
    double l[7], r[7];
    poly::split_half<6>(b, l, r);
    for (int i = 0; i <= 20; ++i) {
      const double s = i / 20.0;
      double vl = 0.0, vr = 0.0;
      for (int k = 0; k <= 6; ++k) {
        const double w = poly::binomial(6, k) * std::pow(s, k) * std::pow(1 - s, 6 - k);
        vl += l[k] * w;
        vr += r[k] * w;
      }
      EXPECT(close(vl, poly::horner<6>(c, 0.5 * s), 1e-12, 10.0), "left half");
      EXPECT(close(vr, poly::horner<6>(c, 0.5 + 0.5 * s), 1e-12, 10.0), "right half");
    }
  }
}

// ---- solve, sample, cost ------------------------------------------------------------------------
static void test_solve_cases() {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(-3.0, 3.0), UT(0.5, 3.0);
  const double nan = std::nan("");
  for (int mask = 0; mask < 8; ++mask) {
    for (int trial = 0; trial < 50; ++trial) {
      double p0[3], v0[3], a0[3], pf[3], vf[3], af[3], pt[3], vt[3], at[3];
      for (int k = 0; k < 3; ++k) {
        p0[k] = U(rng); v0[k] = U(rng); a0[k] = U(rng);
        pt[k] = U(rng); vt[k] = U(rng); at[k] = U(rng);
        pf[k] = (mask & 4) ? pt[k] : nan;
        vf[k] = (mask & 2) ? vt[k] : nan;
        af[k] = (mask & 1) ? at[k] : nan;
      }
      const double T = UT(rng);
      const Primitive p = solve(p0, v0, a0, pf, vf, af, T);
      const State s = sample(p, T);
      const State s0 = sample(p, 0.0);
      for (int k = 0; k < 3; ++k) {
        EXPECT(s0.position[k] == p0[k] && s0.velocity[k] == v0[k] && s0.acceleration[k] == a0[k],
               "start state");
        if (mask & 4) EXPECT(close(s.position[k], pt[k], 1e-9, 3.0), "pf mask %d", mask);
        else EXPECT(p.alpha[k] == 0.0, "free p: alpha = 0 (mask %d)", mask);
        const double sc = std::fabs(p.beta[k]) + std::fabs(p.alpha[k]) * T + 1e-300;
        if (mask & 2) EXPECT(close(s.velocity[k], vt[k], 1e-9, 3.0), "vf mask %d", mask);
        else EXPECT(std::fabs(p.beta[k] + p.alpha[k] * T) <= 1e-9 * sc, "free v (mask %d)", mask);
        const double jc = std::fabs(p.gamma[k]) + sc * T;
        if (mask & 1) EXPECT(close(s.acceleration[k], at[k], 1e-9, 3.0), "af mask %d", mask);
        else EXPECT(std::fabs(s.jerk[k]) <= 1e-9 * jc, "free a: j(T) = 0 (mask %d)", mask);
      }
      // cost = integral of |j|^2 by composite 3-point Gauss-Legendre (exact up to degree 5;
      // the integrand is a quartic)
      const int m = 4;
      const double gx[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
      double integral = 0.0;
      for (int i = 0; i < m; ++i) {
        const double a = T * i / m, h = T / m;
        for (int q = 0; q < 3; ++q) {
          const State si = sample(p, a + 0.5 * h * (1.0 + gx[q]));
          integral += 0.5 * h * gw[q] *
                      (si.jerk[0] * si.jerk[0] + si.jerk[1] * si.jerk[1] + si.jerk[2] * si.jerk[2]);
        }
      }
      EXPECT(close(cost(p), integral, 1e-9, 1e-9), "cost %g vs %g", cost(p), integral);
    }
  }
}

// ---- feasibility --------------------------------------------------------------------------------
static Primitive floor_dip() {
  const double p0[3] = {0, 0, 0.5}, v0[3] = {0, 0, -3}, a0[3] = {0, 0, 3};
  const double pf[3] = {0, 0, 1}, vf[3] = {0, 0, 6}, af[3] = {0, 0, 15};
  return solve(p0, v0, a0, pf, vf, af, 1.0);
}

static void test_floor_dip_and_edge_cases() {
  const Primitive p = floor_dip();
  HalfSpace floor{{0, 0, 1}, 0.0};
  Limits lim;
  lim.halfspaces = &floor;
  lim.n_halfspaces = 1;
  CheckResult r = check(p, kG, lim);
  EXPECT(r.status == Status::kHalfspace, "floor dip status %d", int(r.status));
  EXPECT(r.witness >= 0 && r.witness <= 1 && sample(p, r.witness).position[2] <= 0.0,
         "witness %g z %g", r.witness, sample(p, r.witness).position[2]);

  // hover at 1 m: thrust = g, zero body rate; feasible for all checks
  const double h[3] = {0, 0, 1}, z[3] = {0, 0, 0};
  const Primitive hover = solve(h, z, z, h, z, z, 2.0);
  Limits all;
  all.check_thrust = true; all.thrust_min = 5; all.thrust_max = 30;
  all.check_body_rate = true; all.body_rate_max = 1.0;
  all.check_velocity = true;
  all.check_acceleration = true;
  for (int k = 0; k < 3; ++k) {
    all.velocity_min[k] = -1; all.velocity_max[k] = 1;
    all.acceleration_min[k] = -1; all.acceleration_max[k] = 1;
  }
  all.halfspaces = &floor; all.n_halfspaces = 1;
  Sphere sp{{3, 0, 1}, 1.0};
  all.spheres = &sp; all.n_spheres = 1;
  Box bx{{-1, -1, 2}, {1, 1, 3}};
  all.boxes = &bx; all.n_boxes = 1;
  r = check(hover, kG, all);
  EXPECT(r.status == Status::kFeasible && std::isnan(r.witness), "hover %d", int(r.status));
  // the hover sits on the face of this box (z = 1 = lo): not inside the open box
  Box touching{{-1, -1, 1}, {1, 1, 3}};
  Limits tl;
  tl.boxes = &touching; tl.n_boxes = 1;
  r = check(hover, kG, tl);
  EXPECT(r.status == Status::kFeasible || r.status == Status::kIndeterminate, "box touch %d",
         int(r.status));
  Box inside{{-1, -1, 0.5}, {1, 1, 3}};
  tl.boxes = &inside;
  r = check(hover, kG, tl);
  EXPECT(r.status == Status::kBox, "inside box %d", int(r.status));

  // NaN anywhere is never FEASIBLE
  Primitive bad = hover;
  bad.beta[1] = std::nan("");
  EXPECT(check(bad, kG, all).status == Status::kNotFinite, "nan coefficient");
  EXPECT(check(bad, kG, Limits{}).status == Status::kNotFinite, "nan, no limits");
  Limits nanlim = all;
  nanlim.thrust_max = std::nan("");
  EXPECT(check(hover, kG, nanlim).status != Status::kFeasible, "nan limit");
  HalfSpace nanfloor{{0, 0, std::nan("")}, 0.0};
  Limits nl;
  nl.halfspaces = &nanfloor; nl.n_halfspaces = 1;
  EXPECT(check(hover, kG, nl).status != Status::kFeasible, "nan normal");
  const double ng[3] = {0, 0, std::nan("")};
  EXPECT(check(hover, ng, all).status == Status::kNotFinite, "nan gravity");
  Primitive zero_t = hover;
  zero_t.duration = 0.0;
  EXPECT(check(zero_t, kG, all).status == Status::kNotFinite, "T = 0");
}

// Dense-sampling oracle of every enabled check at time t; returns the violated status or
// kFeasible. Written from the definitions (norms, cross products), not from the slack polynomials.
static Status violated_at(const Primitive& p, const Limits& lim, double t, Status only) {
  const State s = sample(p, t);
  double u[3];
  for (int k = 0; k < 3; ++k) u[k] = s.acceleration[k] - kG[k];
  const double f = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  auto want = [&](Status st) { return only == Status::kFeasible || only == st; };
  if (lim.check_thrust && want(Status::kThrustHigh) && f > lim.thrust_max) return Status::kThrustHigh;
  if (lim.check_thrust && want(Status::kThrustLow) && f < lim.thrust_min) return Status::kThrustLow;
  if (lim.check_body_rate && want(Status::kBodyRate)) {
    const double c[3] = {u[1] * s.jerk[2] - u[2] * s.jerk[1], u[2] * s.jerk[0] - u[0] * s.jerk[2],
                         u[0] * s.jerk[1] - u[1] * s.jerk[0]};
    const double w = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) / (f * f);
    if (w > lim.body_rate_max) return Status::kBodyRate;
  }
  for (int k = 0; k < 3; ++k) {
    if (lim.check_velocity && want(Status::kVelocity) &&
        (s.velocity[k] < lim.velocity_min[k] || s.velocity[k] > lim.velocity_max[k]))
      return Status::kVelocity;
    if (lim.check_acceleration && want(Status::kAcceleration) &&
        (s.acceleration[k] < lim.acceleration_min[k] || s.acceleration[k] > lim.acceleration_max[k]))
      return Status::kAcceleration;
  }
  for (int h = 0; h < lim.n_halfspaces && want(Status::kHalfspace); ++h) {
    const HalfSpace& hs = lim.halfspaces[h];
    double d = -hs.offset;
    for (int k = 0; k < 3; ++k) d += hs.normal[k] * s.position[k];
    if (!(d > 0.0)) return Status::kHalfspace;
  }
  for (int h = 0; h < lim.n_spheres && want(Status::kSphere); ++h) {
    double d2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double e = s.position[k] - lim.spheres[h].center[k];
      d2 += e * e;
    }
    if (std::sqrt(d2) < lim.spheres[h].radius) return Status::kSphere;
  }
  for (int h = 0; h < lim.n_boxes && want(Status::kBox); ++h) {
    bool in = true;
    for (int k = 0; k < 3; ++k)
      in = in && s.position[k] > lim.boxes[h].lo[k] && s.position[k] < lim.boxes[h].hi[k];
    if (in) return Status::kBox;
  }
  return Status::kFeasible;
}

static void test_random_against_sampling() {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U5(0.0, 5.0), U3(-2.0, 2.0), UT(0.5, 3.0);
  HalfSpace hs[2] = {{{0, 0, 1}, 0.0}, {{0.3, -0.2, 0.9}, 0.5}};
  Sphere sp[2] = {{{2.5, 2.5, 2.5}, 1.0}, {{1, 4, 2}, 0.7}};
  Box bx[2] = {{{1, 1, 1}, {2, 3, 2}}, {{3, 0, 0}, {4.5, 1.5, 4}}};
  Limits lim;
  lim.check_thrust = true; lim.thrust_min = 5; lim.thrust_max = 30;
  lim.check_body_rate = true; lim.body_rate_max = 20;
  lim.check_velocity = true; lim.check_acceleration = true;
  for (int k = 0; k < 3; ++k) {
    lim.velocity_min[k] = -5; lim.velocity_max[k] = 5;
    lim.acceleration_min[k] = -25; lim.acceleration_max[k] = 25;
  }
  lim.halfspaces = hs; lim.n_halfspaces = 2;
  lim.spheres = sp; lim.n_spheres = 2;
  lim.boxes = bx; lim.n_boxes = 2;
  int counts[11] = {0};
  for (int trial = 0; trial < 400; ++trial) {
    double p0[3], v0[3], a0[3], pf[3], vf[3], af[3];
    for (int k = 0; k < 3; ++k) {
      p0[k] = U5(rng); pf[k] = U5(rng); v0[k] = U3(rng); vf[k] = U3(rng);
      a0[k] = U3(rng); af[k] = trial % 2 ? U3(rng) : std::nan("");
    }
    const Primitive p = solve(p0, v0, a0, pf, vf, af, UT(rng));
    const CheckResult r = check(p, kG, lim);
    counts[int(r.status)]++;
    if (r.status == Status::kFeasible) {
      for (int i = 0; i <= 1000; ++i) {
        const Status v = violated_at(p, lim, p.duration * i / 1000.0, Status::kFeasible);
        EXPECT(v == Status::kFeasible, "FEASIBLE but %d violated at sample %d", int(v), i);
      }
    } else if (r.status != Status::kIndeterminate) {
      EXPECT(r.witness >= 0.0 && r.witness <= p.duration, "witness in range");
      EXPECT(violated_at(p, lim, r.witness, r.status) == r.status,
             "status %d not violated at witness %g", int(r.status), r.witness);
    }
  }
  EXPECT(counts[0] > 10 && counts[0] < 390, "feasible count %d (generator degenerate?)", counts[0]);
  EXPECT(counts[int(Status::kIndeterminate)] == 0, "indeterminate %d", counts[9]);
}

// ---- box sides of a cubic between its critical points; the sphere slack from Bernstein forms ----
static void test_split_at_and_cubic_critical_points() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-3.0, 3.0), U01(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    double c[4], b[4];
    for (double& x : c) x = U(rng);
    poly::power_to_bernstein<3>(c, b);
    // split_at reproduces the polynomial on [0, t] and [t, 1]
    const double t = U01(rng);
    double l[4], r[4];
    poly::split_at<3>(b, t, l, r);
    for (int i = 0; i <= 20; ++i) {
      const double s = i / 20.0;
      double vl = 0.0, vr = 0.0;
      for (int k = 0; k <= 3; ++k) {
        const double w = poly::binomial(3, k) * std::pow(s, k) * std::pow(1 - s, 3 - k);
        vl += l[k] * w;
        vr += r[k] * w;
      }
      EXPECT(close(vl, poly::horner<3>(c, t * s), 1e-12, 10.0), "split_at left");
      EXPECT(close(vr, poly::horner<3>(c, t + (1 - t) * s), 1e-12, 10.0), "split_at right");
    }
    // the hull after the critical-point split is the exact range: dense sampling of the cubic
    double vmin = 1e300, vmax = -1e300;
    for (int i = 0; i <= 20000; ++i) {
      const double v = poly::horner<3>(c, i / 20000.0);
      vmin = std::fmin(vmin, v);
      vmax = std::fmax(vmax, v);
    }
    const double A = poly::abs_sum<3>(c);
    // limits just outside / inside the true range (relative 1e-7 of the size); as in
    // check_interval, the root hull first (exact already when no critical point is inside)
    double bmin, bmax;
    detail::minmax<3>(b, bmin, bmax);
    for (double rel : {1e-7, -1e-7}) {
      bool lo_ok = bmin > vmin - rel * A, hi_ok = bmax < vmax + rel * A;
      detail::cubic_sides_by_critical_points(c, b, vmin - rel * A, vmax + rel * A, lo_ok, hi_ok);
      EXPECT(lo_ok == (rel > 0), "lower side %d at rel %g (min %g)", int(lo_ok), rel, vmin);
      EXPECT(hi_ok == (rel > 0), "upper side %d at rel %g (max %g)", int(hi_ok), rel, vmax);
    }
  }
}

static void test_sphere_slack_bernstein() {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    double pos[3][6], PB[3][6], center[3];
    double A = 0.0;
    for (int k = 0; k < 3; ++k) {
      for (double& x : pos[k]) x = U(rng);
      center[k] = U(rng);
      poly::power_to_bernstein<5>(pos[k], PB[k]);
      const double m = poly::abs_sum<5>(pos[k]) + std::fabs(center[k]);
      A += m * m;
    }
    const double r = 1.3;
    double QB[11];
    detail::sphere_slack_bernstein(PB, center, r * r, QB);
    // the independent route: square the power forms, convert to Bernstein
    double q[11] = {0};
    for (int k = 0; k < 3; ++k) {
      double d[6];
      for (int i = 0; i < 6; ++i) d[i] = pos[k][i];
      d[0] -= center[k];
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) q[i + j] += d[i] * d[j];
    }
    q[0] -= r * r;
    double QB2[11];
    poly::power_to_bernstein<10>(q, QB2);
    for (int m = 0; m <= 10; ++m)
      EXPECT(std::fabs(QB[m] - QB2[m]) <= 1e-13 * (A + r * r), "QB[%d] %g vs %g", m, QB[m], QB2[m]);
    // and the Bernstein sum is |p(s) - c|^2 - r^2
    for (int i = 0; i <= 10; ++i) {
      const double s = i / 10.0;
      double bern = 0.0, direct = -r * r;
      for (int m = 0; m <= 10; ++m)
        bern += QB[m] * poly::binomial(10, m) * std::pow(s, m) * std::pow(1 - s, 10 - m);
      for (int k = 0; k < 3; ++k) {
        const double e = poly::horner<5>(pos[k], s) - center[k];
        direct += e * e;
      }
      EXPECT(close(bern, direct, 1e-11, A), "sphere slack at %g: %g vs %g", s, bern, direct);
    }
  }
}

// Planner-like limits: a tight acceleration box and a keep-out sphere that every trajectory ends
// next to (the case the critical-point split and the Bernstein sphere slack are for). FEASIBLE is
// checked by dense sampling, violations at their witnesses; and check_interval's fast steps must
// give the same outcome as certifying both sides (certify_side) directly.
static void test_tight_acceleration_box_and_end_sphere() {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(-1.0, 1.0), UT(1.4, 4.0);
  const double pf[3] = {1.0, 0.2, 1.3};
  Sphere sp{{1.5, 0.5, 1.4}, 0.5};  // the end point is ~0.59 m from the centre
  Limits lim;
  lim.check_acceleration = true;
  const double alo[3] = {-4, -4, -3}, ahi[3] = {4, 4, 5};
  for (int k = 0; k < 3; ++k) {
    lim.acceleration_min[k] = alo[k];
    lim.acceleration_max[k] = ahi[k];
  }
  lim.spheres = &sp;
  lim.n_spheres = 1;
  int counts[11] = {0};
  for (int trial = 0; trial < 600; ++trial) {
    const double p0[3] = {0, 0, 1.5}, z[3] = {0, 0, 0};
    double vf[3], af[3];
    for (int k = 0; k < 3; ++k) {
      vf[k] = 4.0 * U(rng);
      af[k] = 2.0 * U(rng);
    }
    const Primitive p = solve(p0, z, z, pf, vf, af, UT(rng));
    const CheckResult r = check(p, kG, lim);
    counts[int(r.status)]++;
    if (r.status == Status::kFeasible) {
      for (int i = 0; i <= 2000; ++i) {
        const Status v = violated_at(p, lim, p.duration * i / 2000.0, Status::kFeasible);
        EXPECT(v == Status::kFeasible, "FEASIBLE but %d violated at sample %d", int(v), i);
      }
    } else {
      EXPECT(r.status != Status::kIndeterminate, "indeterminate");
      EXPECT(violated_at(p, lim, r.witness, r.status) == r.status, "status %d at witness %g",
             int(r.status), r.witness);
    }
    const double T = p.duration, T2 = T * T, T3 = T2 * T;
    for (int k = 0; k < 3; ++k) {
      double c[4], b[4];
      detail::acceleration_coefs(p.a0[k], p.gamma[k], p.beta[k], p.alpha[k], T, T2, T3, c);
      poly::power_to_bernstein<3>(c, b);
      auto value = [&](double t) { return detail::acc_at(p, k, t); };
      const double A = poly::abs_sum<3>(c);
      const detail::Outcome fast = detail::check_interval<3>(c, b, A, alo[k], ahi[k], T, value);
      detail::Outcome ref = detail::certify_side<3>(c, b, A, alo[k], false, T, value);
      if (ref.code != 1) {
        const detail::Outcome hi = detail::certify_side<3>(c, b, A, ahi[k], true, T, value);
        if (hi.code == 1 || (hi.code == 2 && ref.code == 0)) ref = hi;
      }
      // the same outcome; a violation's witness is certify's, or the cubic's critical point
      // (where the jerk on this axis vanishes) with the acceleration beyond the box there
      EXPECT(fast.code == ref.code, "check_interval %d %g vs certify %d %g", fast.code, fast.t,
             ref.code, ref.t);
      if (fast.code == 1 && ref.code == 1 && fast.t != ref.t) {
        const double a = value(fast.t), j = detail::jerk_at(p, k, fast.t);
        const double jscale = std::fabs(p.gamma[k]) + T * (std::fabs(p.beta[k]) + T * std::fabs(p.alpha[k]));
        EXPECT(a < alo[k] || a > ahi[k], "witness %g: a = %g inside [%g, %g]", fast.t, a, alo[k],
               ahi[k]);
        EXPECT(std::fabs(j) <= 1e-9 * jscale, "witness %g: jerk %g, not a critical point", fast.t, j);
      }
    }
  }
  EXPECT(counts[0] > 30 && counts[int(Status::kAcceleration)] > 30 &&
             counts[int(Status::kSphere)] > 5,
         "feasible %d acceleration %d sphere %d (generator degenerate?)", counts[0],
         counts[int(Status::kAcceleration)], counts[int(Status::kSphere)]);
}

// ---- batch --------------------------------------------------------------------------------------
static void test_batch_threads_and_broadcast() {
  const std::size_t n = 5000;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U5(0.0, 5.0), UT(0.5, 3.0);
  std::vector<double> p0(3 * n), pf(3 * n), T(n);
  for (auto& x : p0) x = U5(rng);
  for (auto& x : pf) x = U5(rng);
  for (auto& x : T) x = UT(rng);
  const double zero[3] = {0, 0, 0};
  const double nan3[3] = {std::nan(""), std::nan(""), std::nan("")};
  std::vector<double> al1(3 * n), be1(3 * n), ga1(3 * n), c1(n), al2(3 * n), be2(3 * n),
      ga2(3 * n), c2(n);
  Vec3View P0{p0.data(), 3}, Z{zero, 0}, Pf{pf.data(), 3}, Free{nan3, 0};
  ScalarView D{T.data(), 1};
  solve_batch(n, P0, Z, Z, Pf, Z, Free, D, al1.data(), be1.data(), ga1.data(), c1.data(), 1);
  solve_batch(n, P0, Z, Z, Pf, Z, Free, D, al2.data(), be2.data(), ga2.data(), c2.data(), 2);
  bool same = true;
  for (std::size_t i = 0; i < 3 * n; ++i) same = same && al1[i] == al2[i] && ga1[i] == ga2[i];
  EXPECT(same, "threads=1 and threads=2 differ");
  const double p00[3] = {p0[0], p0[1], p0[2]}, pf0[3] = {pf[0], pf[1], pf[2]};
  const Primitive ref = solve(p00, zero, zero, pf0, zero, nan3, T[0]);
  EXPECT(ref.alpha[2] == al1[2] && ref.gamma[0] == ga1[0], "batch row 0 equals solve()");
  EXPECT(close(c1[0], cost(ref), 1e-15), "batch cost");

  PrimitiveArrays arr;
  arr.p0 = P0; arr.v0 = Z; arr.a0 = Z;
  arr.alpha = Vec3View{al1.data(), 3}; arr.beta = Vec3View{be1.data(), 3};
  arr.gamma = Vec3View{ga1.data(), 3}; arr.duration = D;
  HalfSpace floor{{0, 0, 1}, 0.0};
  Limits lim;
  lim.check_thrust = true; lim.thrust_min = 5; lim.thrust_max = 30;
  lim.check_body_rate = true; lim.body_rate_max = 20;
  lim.halfspaces = &floor; lim.n_halfspaces = 1;
  std::vector<std::int8_t> s1(n), s2(n);
  std::vector<double> w1(n), w2(n);
  check_batch(n, arr, kG, lim, s1.data(), w1.data(), 1);
  check_batch(n, arr, kG, lim, s2.data(), w2.data(), 2);
  int feasible = 0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT(s1[i] == s2[i], "status differs at %zu", i);
    feasible += s1[i] == 0;
  }
  EXPECT(feasible > 0 && feasible < int(n), "feasible %d", feasible);
  // the block fast path (default) and the scalar path alone give the same statuses and witnesses
  std::vector<std::int8_t> s3(n);
  std::vector<double> w3(n);
  check_batch(n, arr, kG, lim, s3.data(), w3.data(), 1, /*fast_path=*/false);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT(s1[i] == s3[i], "fast/scalar status differs at %zu", i);
    EXPECT(w1[i] == w3[i] || (std::isnan(w1[i]) && std::isnan(w3[i])), "witness differs at %zu", i);
  }
}

// Cheap sufficient body-rate test (w <= max|j| / f_low): constant lateral jerk J from hover has
// w(t) = 9.81 J / (J^2 t^2 + 9.81^2), largest at t = 0 (J / 9.81), exactly where the cheap test
// is tight. Just above the maximum it must prove FEASIBLE, just below find the violation at t = 0;
// jerk along the thrust (w = 0) must be proven by the exact slack although the cheap test fails.
static void test_body_rate_cheap_test() {
  for (double J : {3.0, 50.0, 400.0}) {
    for (double rel : {1e-3, 1e-6, -1e-6, -1e-3}) {
      for (int with_thrust = 0; with_thrust < 2; ++with_thrust) {
        Primitive p{};
        p.p0[2] = 1.0;
        p.gamma[0] = J;
        p.duration = 1.0;
        Limits lim;
        lim.check_body_rate = true;
        lim.body_rate_max = J / 9.81 * (1.0 + rel);
        lim.check_thrust = with_thrust == 1;
        lim.thrust_min = 5.0;
        lim.thrust_max = 1.01 * std::sqrt(9.81 * 9.81 + J * J);
        const CheckResult r = check(p, kG, lim);
        if (rel > 0) {
          EXPECT(r.status == Status::kFeasible, "J %g rel %g status %d", J, rel, int(r.status));
          for (int i = 0; i <= 2000; ++i)
            EXPECT(violated_at(p, lim, i / 2000.0, Status::kFeasible) == Status::kFeasible,
                   "J %g rel %g t %g", J, rel, i / 2000.0);
        } else {
          EXPECT(r.status == Status::kBodyRate, "J %g rel %g status %d", J, rel, int(r.status));
          EXPECT(violated_at(p, lim, r.witness, Status::kBodyRate) == Status::kBodyRate,
                 "J %g rel %g witness %g", J, rel, r.witness);
        }
      }
    }
  }
  Primitive q{};
  q.p0[2] = 1.0;
  q.gamma[2] = 1000.0;
  q.duration = 1.0;
  Limits lim;
  lim.check_body_rate = true;
  lim.body_rate_max = 1.0;
  EXPECT(check(q, kG, lim).status == Status::kFeasible, "jerk along thrust");
}

// Interior body-rate maximum 5e-4 below the limit at low thrust (f ~ 5.4): the degree-12 slack's
// rounding bound over the whole primitive exceeds the band (was INDETERMINATE); the undecided
// pieces are re-expanded from the restricted primitive and decided. Oracle: dense sampling.
static void test_body_rate_local_reexpansion() {
  Primitive p{{4.835294444393872, 0.057180267743868196, 0.39298753396361574},
              {1.4906315025382104, 0.4614298137440038, -0.9825232564094427},
              {0.2973391000074455, 1.0019519484709225, -0.9471605511145135},
              {-365.66408825837266, 566.3350877093834, 938.3489302399871},
              {237.99133579337303, -360.72259831508484, -610.6563304020187},
              {-52.72406917598639, 76.52873572735685, 135.84801368503437},
              1.2889251167960714};
  Limits lim;
  lim.check_body_rate = true;
  lim.body_rate_max = 20.0;
  double wmax = 0.0;
  for (int i = 0; i <= 200000; ++i) {
    const State s = sample(p, p.duration * i / 200000.0);
    double u[3];
    for (int k = 0; k < 3; ++k) u[k] = s.acceleration[k] - kG[k];
    const double c[3] = {u[1] * s.jerk[2] - u[2] * s.jerk[1], u[2] * s.jerk[0] - u[0] * s.jerk[2],
                         u[0] * s.jerk[1] - u[1] * s.jerk[0]};
    const double f2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    wmax = std::fmax(wmax, std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]) / f2);
  }
  EXPECT(wmax > 19.98 && wmax < 20.0, "oracle %g", wmax);
  CheckResult r = check(p, kG, lim);
  EXPECT(r.status == Status::kFeasible, "status %d", int(r.status));
  lim.body_rate_max = wmax * (1.0 - 1e-6);
  r = check(p, kG, lim);
  EXPECT(r.status == Status::kBodyRate, "below max: status %d", int(r.status));
  EXPECT(violated_at(p, lim, r.witness, Status::kBodyRate) == Status::kBodyRate, "witness %g",
         r.witness);
}

// The block fast path on a planner-like batch (rest start, ends 0.15 m outside a keep-out sphere
// on the side facing the start, the planner's limit set): it must prove most of the feasible
// primitives (the sphere by its slack piece by piece, the body rate by E = w^2 f^2 - |j|^2), every
// primitive it proves must be FEASIBLE for the scalar check and by dense sampling, and
// check_batch must give the scalar path's statuses and witnesses for every compiled version.
static void test_block_proves_planner_like_batch() {
  const double start[3] = {0.0, 0.0, 1.5}, ball[3] = {1.5, 0.5, 1.4}, R = 0.73;
  const std::size_t n = 2000;
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<double> al(3 * n), be(3 * n), ga(3 * n), T(n);
  double toward[3], tn = 0.0;
  for (int k = 0; k < 3; ++k) tn += (start[k] - ball[k]) * (start[k] - ball[k]);
  for (int k = 0; k < 3; ++k) toward[k] = (start[k] - ball[k]) / std::sqrt(tn);
  for (std::size_t i = 0; i < n; ++i) {
    double d[3], dn = 0.0;
    for (int k = 0; k < 3; ++k) {
      d[k] = toward[k] + 0.5 * normal(rng);
      dn += d[k] * d[k];
    }
    T[i] = 1.5 + 2.5 * uni(rng);
    for (int k = 0; k < 3; ++k) {
      const double pf = ball[k] + d[k] / std::sqrt(dn) * (R + 0.15);
      const AxisCoefficients x = solve_axis(start[k], 0.0, 0.0, pf, 0.7 * normal(rng),
                                            0.7 * normal(rng), T[i]);
      al[3 * i + k] = x.alpha;
      be[3 * i + k] = x.beta;
      ga[3 * i + k] = x.gamma;
    }
  }
  const double zero[3] = {0.0, 0.0, 0.0};
  PrimitiveArrays arr;
  arr.p0 = Vec3View{start, 0}; arr.v0 = Vec3View{zero, 0}; arr.a0 = Vec3View{zero, 0};
  arr.alpha = Vec3View{al.data(), 3}; arr.beta = Vec3View{be.data(), 3};
  arr.gamma = Vec3View{ga.data(), 3}; arr.duration = ScalarView{T.data(), 1};
  HalfSpace floor{{0, 0, 1}, 0.9};
  Sphere sphere{{ball[0], ball[1], ball[2]}, R};
  Limits lim;
  lim.check_thrust = true; lim.thrust_min = 3.83; lim.thrust_max = 17.05;
  lim.check_body_rate = true; lim.body_rate_max = 3.0;
  lim.check_velocity = true; lim.check_acceleration = true;
  for (int k = 0; k < 3; ++k) {
    lim.velocity_min[k] = k == 2 ? -2.0 : -4.5; lim.velocity_max[k] = k == 2 ? 2.0 : 4.5;
    lim.acceleration_min[k] = k == 2 ? -3.0 : -4.0; lim.acceleration_max[k] = k == 2 ? 5.0 : 4.0;
  }
  lim.halfspaces = &floor; lim.n_halfspaces = 1;
  lim.spheres = &sphere; lim.n_spheres = 1;
  std::vector<std::int8_t> st(n), st2(n);
  std::vector<double> wi(n), wi2(n);
  check_batch(n, arr, kG, lim, st.data(), wi.data(), 1, /*fast_path=*/false);
  for (int isa = 1; isa <= 3; ++isa) {
    if (!block_isa_supported(static_cast<BlockIsa>(isa))) continue;
    check_batch(n, arr, kG, lim, st2.data(), wi2.data(), 1, true, static_cast<BlockIsa>(isa));
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT(st[i] == st2[i], "isa %d: status %d vs %d at %zu", isa, st2[i], st[i], i);
      EXPECT(std::memcmp(&wi[i], &wi2[i], sizeof(double)) == 0, "isa %d: witness at %zu", isa, i);
    }
    // the planner's mode (exact_witness = false): the same statuses; a witness that moved belongs
    // to an ACCELERATION rejection and is a time in [0, T] where an axis is outside the box
    check_batch(n, arr, kG, lim, st2.data(), wi2.data(), 1, true, static_cast<BlockIsa>(isa),
                /*exact_witness=*/false);
    int moved = 0, acceleration = 0;
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT(st[i] == st2[i], "isa %d, planner mode: status %d vs %d at %zu", isa, st2[i], st[i], i);
      acceleration += st[i] == static_cast<std::int8_t>(Status::kAcceleration);
      if (std::memcmp(&wi[i], &wi2[i], sizeof(double)) == 0) continue;
      ++moved;
      // (a BODY_RATE witness of the block is an end, as check()'s are on such batches: it
      // moves only where check()'s came from its sufficient test's failure point)
      EXPECT(st[i] == static_cast<std::int8_t>(Status::kAcceleration) ||
                 st[i] == static_cast<std::int8_t>(Status::kBodyRate),
             "isa %d, planner mode: witness moved for status %d at %zu", isa, st[i], i);
      const Primitive p = arr.get(i);
      const double t = wi2[i];
      EXPECT(t >= 0.0 && t <= p.duration, "isa %d, planner mode: witness %g at %zu", isa, t, i);
      const Status want = static_cast<Status>(st[i]);
      EXPECT(violated_at(p, lim, t, want) == want,
             "isa %d, planner mode: witness %g at %zu is no violation of status %d", isa, t, i,
             st[i]);
    }
    std::printf("block, planner-like batch (isa %d), planner mode: %d witnesses moved (%d "
                "ACCELERATION rejections)\n", isa, moved, acceleration);
    const block::Plan plan = block::make_plan(kG, lim);
    EXPECT(plan.usable, "plan usable");
    detail::SetupLanes setup;
    for (int k = 0; k < 3; ++k) setup.need_axis[k] = plan.need_axis[k];
    const ProveBlockFn prove = prove_block_for_cpu(static_cast<BlockIsa>(isa));
    int feasible = 0, proven = 0;
    for (std::size_t i = 0; i < n; i += block::kBlock) {
      const int count = static_cast<int>(std::min<std::size_t>(block::kBlock, n - i));
      unsigned stored = 0;
      const unsigned bits = prove(arr, i, count, plan, setup, stored);
      for (int l = 0; l < count; ++l) {
        feasible += st[i + l] == 0;
        if (!(bits >> l & 1u)) continue;
        ++proven;
        EXPECT(st[i + l] == 0, "isa %d: proven but scalar status %d at %zu", isa, st[i + l], i + l);
        const Primitive p = arr.get(i + l);
        for (int j = 0; j <= 400; ++j)
          EXPECT(violated_at(p, lim, p.duration * j / 400.0, Status::kFeasible) == Status::kFeasible,
                 "isa %d: proven but violated at %zu, s %g", isa, i + l, j / 400.0);
      }
    }
    // measured: 95 % of the feasible ones are proven by the 4-lane versions (38 % before the
    // piecewise sphere slack and the E bound); the 2-lane baseline has no piecewise sphere test
    // (it costs more than it saves there): 39 %
    EXPECT(feasible > 200 && proven > (isa == 1 ? feasible / 4 : feasible / 2),
           "isa %d: proven %d of %d feasible", isa, proven, feasible);
    std::printf("block, planner-like batch (isa %d): proven %d of %d feasible\n", isa, proven,
                feasible);
  }
}

int main() {
  test_bernstein();
  test_solve_cases();
  test_floor_dip_and_edge_cases();
  test_random_against_sampling();
  test_batch_threads_and_broadcast();
  test_body_rate_cheap_test();
  test_body_rate_local_reexpansion();
  test_split_at_and_cubic_critical_points();
  test_sphere_slack_bernstein();
  test_tight_acceleration_box_and_end_sphere();
  test_block_proves_planner_like_batch();
  return test_result("ok");
}
