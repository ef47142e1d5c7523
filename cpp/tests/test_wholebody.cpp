// C++ tests of the whole-body kernels (run by ctest, under ASan/UBSan in scripts/test).
// Oracles: hover statics, the allocation equations rebuilt from 3-D forward kinematics with
// rotation matrices, finite differences of the attitude and of the angular momentum about the
// CoG (computed from its definition), the minimum-norm conditions, hand-built limit cases.
#include <aerialswing/aerialswing.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

using namespace aerialswing::wholebody;
using aerialswing::wholebody::Strided;

#include "expect.hpp"

static const double kG = 9.81;

// A Hydrus-like chain: base link, three yaw-jointed links, a racket on a yaw joint at the end;
// one rotor per link (N = 4) or an extra rotor on the base link (N = 5).
struct TestRobot {
  int parent[5] = {-1, 0, 1, 2, 3};
  double alpha[5] = {0.0, 0.0, 0.0, 0.0, 0.2};
  double offset[15] = {0, 0, 0, 0.6, 0, 0, 0.6, 0, 0, 0.6, 0, 0.01, 0.6, 0, 0.05};
  double axis_sign[5] = {0, 1, 1, -1, 1};
  double mass[5] = {0.9, 0.85, 0.95, 0.9, 0.3};
  double lever[15] = {0.3, 0.01, 0.0, 0.31, 0, 0.02, 0.29, -0.01, 0, 0.3, 0, -0.01, 0.33, 0, 0.0};
  double inertia[45];
  int rotor_body[5] = {0, 1, 2, 3, 0};
  double hub[15] = {0.3, 0, 0.013, 0.3, 0, 0.013, 0.3, 0, 0.013, 0.3, 0, 0.013, 0.1, 0.05, 0.013};
  double rotor_axis[5] = {1, 1, 1, 1, 1};
  double spin[5] = {-1, 1, -1, 1, 1};
  PlanarMultilink m;

  explicit TestRobot(int n_rotors) {
    for (int b = 0; b < 5; ++b) {
      double* I = inertia + 9 * b;
      const double d[3] = {0.004 + 0.001 * b, 0.03 + 0.002 * b, 0.032 + 0.001 * b};
      const double xy = 0.0005 * (b + 1), xz = 0.0003 * (b - 2), yz = -0.0004 * b;
      const double v[9] = {d[0], xy, xz, xy, d[1], yz, xz, yz, d[2]};
      for (int k = 0; k < 9; ++k) I[k] = v[k];
    }
    m.n_bodies = 5;
    m.n_rotors = n_rotors;
    m.parent = parent;
    m.alpha = alpha;
    m.offset = offset;
    m.axis_sign = axis_sign;
    m.body_mass = mass;
    m.lever = lever;
    m.inertia = inertia;
    m.rotor_body = rotor_body;
    m.rotor_hub = hub;
    m.rotor_axis = rotor_axis;
    m.rotor_spin = spin;
    m.drag_ratio = 0.0172;
    m.allocation_length = 0.3;
    m.singular_tolerance = 0.05;
  }
  double total_mass() const { return mass[0] + mass[1] + mass[2] + mass[3] + mass[4]; }
};

// ---- 3-D forward kinematics with rotation matrices (the test's own) ----------------------------
struct Mat3 {
  double a[9];
};
static Mat3 rz(double t) { return Mat3{{std::cos(t), -std::sin(t), 0, std::sin(t), std::cos(t), 0, 0, 0, 1}}; }
static Mat3 mul(const Mat3& A, const Mat3& B) {
  Mat3 C{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) C.a[3 * i + j] += A.a[3 * i + k] * B.a[3 * k + j];
  return C;
}
static void apply(const Mat3& A, const double* x, double* y) {
  for (int i = 0; i < 3; ++i) y[i] = A.a[3 * i] * x[0] + A.a[3 * i + 1] * x[1] + A.a[3 * i + 2] * x[2];
}
static Mat3 transpose(const Mat3& A) {
  Mat3 T;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) T.a[3 * i + j] = A.a[3 * j + i];
  return T;
}

struct Pose {
  Mat3 R[5];        // body rotations in the base frame
  double o[5][3];   // joint origins in the base frame
  double c[5][3];   // CoMs in the base frame
  double hub[5][3]; // rotor hubs in the base frame
};
static Pose forward(const TestRobot& r, const double* q) {
  Pose P;
  for (int b = 0; b < 5; ++b) {
    if (b == 0) {
      P.R[0] = rz(0.0);
      for (int k = 0; k < 3; ++k) P.o[0][k] = 0.0;
    } else {
      const int p = r.parent[b];
      double x[3];
      apply(P.R[p], r.offset + 3 * b, x);
      for (int k = 0; k < 3; ++k) P.o[b][k] = P.o[p][k] + x[k];
      P.R[b] = mul(P.R[p], rz(r.alpha[b] + r.axis_sign[b] * q[b - 1]));
    }
    double x[3];
    apply(P.R[b], r.lever + 3 * b, x);
    for (int k = 0; k < 3; ++k) P.c[b][k] = P.o[b][k] + x[k];
  }
  for (int i = 0; i < r.m.n_rotors; ++i) {
    const int b = r.rotor_body[i];
    double x[3];
    apply(P.R[b], r.hub + 3 * i, x);
    for (int k = 0; k < 3; ++k) P.hub[i][k] = P.o[b][k] + x[k];
  }
  return P;
}

// One sample through the public kernel.
struct Sample {
  double R[9], w[3], wd[3], thrust, torque[3], f[5], tau[4], cond, base[3];
};
static Sample run(const TestRobot& r, const double* a, const double* j, const double* s, double yaw,
                  double yaw_rate, double yaw_acc, const double* q, const double* qd, const double* qdd) {
  const double p[3] = {0.0, 0.0, 0.0};
  PieceInputs in;
  in.position = Strided{p, 0, 1};
  in.acceleration = Strided{a, 0, 1};
  in.jerk = Strided{j, 0, 1};
  in.snap = Strided{s, 0, 1};
  in.yaw = Strided{&yaw, 0, 1};
  in.yaw_rate = Strided{&yaw_rate, 0, 1};
  in.yaw_acceleration = Strided{&yaw_acc, 0, 1};
  in.q = Strided{q, 0, 1};
  in.q_dot = Strided{qd, 0, 1};
  in.q_ddot = Strided{qdd, 0, 1};
  Sample S;
  Outputs out{S.R, S.w, S.wd, &S.thrust, S.torque, S.f, S.tau, &S.cond, S.base};
  SampleCache cache;
  inverse_dynamics_sample(r.m, r.total_mass(), kG, in, 0, out, 0, cache);
  return S;
}

// Allocation about the CoG from the 3-D hubs: column i = [s, (r - G) x s e_z, -drag spin s].
static void allocation_3d(const TestRobot& r, const Pose& P, const double* G, double A[4][5]) {
  for (int i = 0; i < r.m.n_rotors; ++i) {
    const double s = r.rotor_axis[i];
    const double dx = P.hub[i][0] - G[0], dy = P.hub[i][1] - G[1];
    A[0][i] = s;
    A[1][i] = dy * s;   // (d x s e_z)_x = d_y s
    A[2][i] = -dx * s;  // (d x s e_z)_y = -d_x s
    A[3][i] = -r.m.drag_ratio * r.spin[i] * s;
  }
}

static void test_hover() {
  for (int N : {4, 5}) {
    TestRobot r(N);
    const double zero[3] = {0, 0, 0};
    const double q[4] = {1.5708, 1.5708, -1.5708, 0.4};
    const double z4[4] = {0, 0, 0, 0};
    const Sample S = run(r, zero, zero, zero, 0.3, 0.0, 0.0, q, z4, z4);
    const double mg = r.total_mass() * kG;
    EXPECT(std::fabs(S.thrust - mg) < 1e-12 * mg, "thrust %.15g vs m g %.15g", S.thrust, mg);
    for (int k = 0; k < 3; ++k) {
      EXPECT(std::fabs(S.w[k]) < 1e-15 && std::fabs(S.wd[k]) < 1e-15, "rates at rest");
      EXPECT(std::fabs(S.torque[k]) < 1e-12, "torque at rest %g", S.torque[k]);
    }
    // attitude: yaw 0.3 about z
    const Mat3 Rz = rz(0.3);
    for (int k = 0; k < 9; ++k) EXPECT(std::fabs(S.R[k] - Rz.a[k]) < 1e-15, "attitude %d", k);
    // the thrusts balance weight and give no torque about the CoG (allocation from 3-D kinematics)
    const Pose P = forward(r, q);
    double G[3] = {0, 0, 0};
    for (int b = 0; b < 5; ++b)
      for (int k = 0; k < 3; ++k) G[k] += r.mass[b] * P.c[b][k] / r.total_mass();
    double A[4][5];
    allocation_3d(r, P, G, A);
    const double want[4] = {mg, 0, 0, 0};
    for (int row = 0; row < 4; ++row) {
      double v = 0.0;
      for (int i = 0; i < N; ++i) v += A[row][i] * S.f[i];
      EXPECT(std::fabs(v - want[row]) < 1e-10, "N=%d hover row %d: %g vs %g", N, row, v, want[row]);
    }
    double sum = 0.0;
    for (int i = 0; i < N; ++i) sum += S.f[i];
    EXPECT(std::fabs(sum - mg) < 1e-10, "sum of thrusts %g vs m g %g", sum, mg);
    EXPECT(S.cond > 0.05 && S.cond <= 1.0, "conditioning %g", S.cond);
    // base position = p_cog - R G
    double RG[3];
    apply(Rz, G, RG);
    for (int k = 0; k < 3; ++k) EXPECT(std::fabs(S.base[k] + RG[k]) < 1e-12, "base position");
    if (N == 5) {
      // minimum norm: f is in the row space of A, i.e. orthogonal to A's null space. Null vector:
      // z = e_4 - A4^-1-combination of the first four columns; f . z = 0.
      double M4[16], b4[4];
      for (int row = 0; row < 4; ++row) {
        for (int c = 0; c < 4; ++c) M4[4 * row + c] = A[row][c];
        b4[row] = -A[row][4];
      }
      // solve M4 y = b4 by Gaussian elimination (no pivoting needed for this well-posed case)
      for (int jj = 0; jj < 4; ++jj) {
        int piv = jj;
        for (int i = jj + 1; i < 4; ++i)
          if (std::fabs(M4[4 * i + jj]) > std::fabs(M4[4 * piv + jj])) piv = i;
        for (int k = 0; k < 4; ++k) std::swap(M4[4 * jj + k], M4[4 * piv + k]);
        std::swap(b4[jj], b4[piv]);
        for (int i = jj + 1; i < 4; ++i) {
          const double fct = M4[4 * i + jj] / M4[5 * jj];
          for (int k = jj; k < 4; ++k) M4[4 * i + k] -= fct * M4[4 * jj + k];
          b4[i] -= fct * b4[jj];
        }
      }
      double y[4];
      for (int i = 3; i >= 0; --i) {
        double v = b4[i];
        for (int k = i + 1; k < 4; ++k) v -= M4[4 * i + k] * y[k];
        y[i] = v / M4[5 * i];
      }
      const double z[5] = {y[0], y[1], y[2], y[3], 1.0};
      double fz = 0.0, zz = 0.0;
      for (int i = 0; i < 5; ++i) {
        fz += S.f[i] * z[i];
        zz += z[i] * z[i];
      }
      EXPECT(std::fabs(fz) < 1e-10 * std::sqrt(zz), "min norm: f . null = %g", fz);
    }
  }
}

static void test_singular_line() {
  TestRobot r(4);
  const double zero[3] = {0, 0, 0};
  const double q[4] = {0.0, 0.0, 0.0, 0.0};  // rotors collinear along the base x axis
  const double z4[4] = {0, 0, 0, 0};
  const Sample S = run(r, zero, zero, zero, 0.0, 0.0, 0.0, q, z4, z4);
  EXPECT(S.cond == 0.0, "collinear conditioning %g", S.cond);
  for (int i = 0; i < 4; ++i) EXPECT(std::isnan(S.f[i]), "collinear thrust %d not NaN", i);
  for (int i = 0; i < 4; ++i) EXPECT(std::isnan(S.tau[i]), "collinear joint torque %d not NaN", i);
  // free fall: no thrust direction, every output of the flatness non-finite
  const double fall[3] = {0.0, 0.0, -kG};
  const double qs[4] = {1.5708, 1.5708, 1.5708, 0.0};
  const Sample F = run(r, fall, zero, zero, 0.0, 0.0, 0.0, qs, z4, z4);
  EXPECT(!std::isfinite(F.R[0]) && !std::isfinite(F.torque[0]), "free fall is not finite");
}

// Trajectory: polynomial CoG acceleration (so jerk and snap are exact derivatives), polynomial
// joints and yaw.
struct Traj {
  double ca[3][3], cq[4][3], cy[3];
  void eval(double t, double* a, double* j, double* s, double* q, double* qd, double* qdd, double* yaw,
            double* yr, double* ya) const {
    for (int k = 0; k < 3; ++k) {
      a[k] = ca[k][0] + ca[k][1] * t + ca[k][2] * t * t;
      j[k] = ca[k][1] + 2 * ca[k][2] * t;
      s[k] = 2 * ca[k][2];
    }
    for (int k = 0; k < 4; ++k) {
      q[k] = cq[k][0] + cq[k][1] * t + cq[k][2] * t * t;
      qd[k] = cq[k][1] + 2 * cq[k][2] * t;
      qdd[k] = 2 * cq[k][2];
    }
    *yaw = cy[0] + cy[1] * t + cy[2] * t * t;
    *yr = cy[1] + 2 * cy[2] * t;
    *ya = 2 * cy[2];
  }
};

// The bodies' poses at q and at q -/+ eps qd (central differences of the 3-D kinematics), the
// CoG G (base frame) and its rate Gd.
struct Kinematics {
  Pose P, Pp, Pm;
  double G[3] = {0, 0, 0}, Gd[3] = {0, 0, 0};
  double eps = 1e-6;
  // rate of a body CoM or hub position from the two displaced poses
  double rate(double plus, double minus) const { return (plus - minus) / (2 * eps); }
};
static Kinematics kinematics(const TestRobot& r, const double* q, const double* qd) {
  Kinematics K;
  double qp[4], qm[4];
  for (int k = 0; k < 4; ++k) {
    qp[k] = q[k] + K.eps * qd[k];
    qm[k] = q[k] - K.eps * qd[k];
  }
  K.P = forward(r, q);
  K.Pp = forward(r, qp);
  K.Pm = forward(r, qm);
  const double M = r.total_mass();
  for (int b = 0; b < 5; ++b)
    for (int k = 0; k < 3; ++k) {
      K.G[k] += r.mass[b] * K.P.c[b][k] / M;
      K.Gd[k] += r.mass[b] * K.rate(K.Pp.c[b][k], K.Pm.c[b][k]) / M;
    }
  return K;
}

// Body b's angular velocity W (base axes: the base rate w plus its joints' rates about z) and its
// spin angular momentum L = R_b I_b R_b^T W.
static void body_spin(const TestRobot& r, const Pose& P, int b, const double* w, const double* qd,
                      double (&W)[3], double (&L)[3]) {
  double thd = 0.0;
  for (int k = b; k > 0; k = r.parent[k]) thd += r.axis_sign[k] * qd[k - 1];
  W[0] = w[0];
  W[1] = w[1];
  W[2] = w[2] + thd;
  Mat3 I;
  for (int k = 0; k < 9; ++k) I.a[k] = r.inertia[9 * b + k];
  const Mat3 Ib = mul(mul(P.R[b], I), transpose(P.R[b]));
  apply(Ib, W, L);
}

// Angular momentum about the CoG in the world frame, from its definition, given the base
// attitude R and body rate w (base axes) and the joints.
static void momentum(const TestRobot& r, const double* R9, const double* w, const double* q,
                     const double* qd, double* h) {
  // body CoM velocities relative to the base frame by central differences of the 3-D kinematics
  const Kinematics K = kinematics(r, q, qd);
  const Pose& P = K.P;
  const double *G = K.G, *Gd = K.Gd;
  double cd[5][3];
  for (int b = 0; b < 5; ++b)
    for (int k = 0; k < 3; ++k) cd[b][k] = K.rate(K.Pp.c[b][k], K.Pm.c[b][k]);
  double hb[3] = {0, 0, 0};  // base axes
  for (int b = 0; b < 5; ++b) {
    double d[3], dd[3], v[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = P.c[b][k] - G[k];
      dd[k] = cd[b][k] - Gd[k];
    }
    // relative velocity in the base axes of the inertial frame: w x d + d_dot
    v[0] = w[1] * d[2] - w[2] * d[1] + dd[0];
    v[1] = w[2] * d[0] - w[0] * d[2] + dd[1];
    v[2] = w[0] * d[1] - w[1] * d[0] + dd[2];
    hb[0] += r.mass[b] * (d[1] * v[2] - d[2] * v[1]);
    hb[1] += r.mass[b] * (d[2] * v[0] - d[0] * v[2]);
    hb[2] += r.mass[b] * (d[0] * v[1] - d[1] * v[0]);
    // spin: R_b I_b R_b^T (w + theta_dot_b e_z); theta_dot_b from the chain
    double W[3], L[3];
    body_spin(r, P, b, w, qd, W, L);
    for (int k = 0; k < 3; ++k) hb[k] += L[k];
  }
  Mat3 R;
  for (int k = 0; k < 9; ++k) R.a[k] = R9[k];
  apply(R, hb, h);
}

// Kinetic energy (world frame) from its definition, for CoG velocity vG (world), attitude R, body
// rate w (base axes) and the joints; also the bodies' velocities, the hubs' and the bodies' angular
// velocities (base axes, relative to the world) for the power of the rotors.
struct Motion {
  double T;
  double v_hub[5][3];  // hub velocity, base axes
  double W[5][3];      // body angular velocity, base axes
};
static Motion motion(const TestRobot& r, const double* R9, const double* w, const double* vG,
                     const double* q, const double* qd) {
  const Kinematics K = kinematics(r, q, qd);
  const Pose &P = K.P, &Pp = K.Pp, &Pm = K.Pm;
  const double *G = K.G, *Gd = K.Gd;
  Mat3 R;
  for (int k = 0; k < 9; ++k) R.a[k] = R9[k];
  double vGb[3];
  apply(transpose(R), vG, vGb);  // CoG velocity in base axes
  // velocity (base axes) of a point x(q) of the base frame: vG + w x (x - G) + d/dt (x - G)
  auto velocity = [&](const double* x, const double* xd, double* v) {
    const double d[3] = {x[0] - G[0], x[1] - G[1], x[2] - G[2]};
    v[0] = vGb[0] + w[1] * d[2] - w[2] * d[1] + xd[0] - Gd[0];
    v[1] = vGb[1] + w[2] * d[0] - w[0] * d[2] + xd[1] - Gd[1];
    v[2] = vGb[2] + w[0] * d[1] - w[1] * d[0] + xd[2] - Gd[2];
  };
  Motion out{};
  for (int b = 0; b < 5; ++b) {
    double cd[3], v[3];
    for (int k = 0; k < 3; ++k) cd[k] = K.rate(Pp.c[b][k], Pm.c[b][k]);
    velocity(P.c[b], cd, v);
    double W[3], L[3];
    body_spin(r, P, b, w, qd, W, L);
    out.T += 0.5 * r.mass[b] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) +
             0.5 * (W[0] * L[0] + W[1] * L[1] + W[2] * L[2]);
    for (int k = 0; k < 3; ++k) out.W[b][k] = W[k];
  }
  for (int i = 0; i < r.m.n_rotors; ++i) {
    double hd[3];
    for (int k = 0; k < 3; ++k) hd[k] = K.rate(Pp.hub[i][k], Pm.hub[i][k]);
    velocity(P.hub[i], hd, out.v_hub[i]);
  }
  return out;
}

// A random smooth trajectory for the dynamics tests: CoG acceleration, joint angles (moving on
// even trials, still links on odd ones) and yaw polynomials.
static Traj random_traj(std::mt19937_64& rng, int trial) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Traj T;
  for (auto& row : T.ca)
    for (double& x : row) x = 1.5 * U(rng);
  for (int k = 0; k < 4; ++k) {
    T.cq[k][0] = (k < 3 ? 1.2 : 0.0) + 0.3 * U(rng);
    T.cq[k][1] = 1.0 * U(rng);
    T.cq[k][2] = 1.0 * U(rng);
  }
  if (trial % 2)
    for (int k = 0; k < 3; ++k) T.cq[k][1] = T.cq[k][2] = 0.0;  // still links
  for (double& x : T.cy) x = 0.5 * U(rng);
  return T;
}

// Power balance: dT/dt = rotor thrusts' and drag torques' power + gravity's + the joint servos'
// (sum tau_j q_dot_j). Checks the joint torques from first principles.
static void test_power_balance() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int N : {4, 5}) {
    TestRobot r(N);
    for (int trial = 0; trial < 20; ++trial) {
      const Traj T = random_traj(rng, trial);
      double v0[3];
      for (double& x : v0) x = U(rng);
      // CoG velocity consistent with the acceleration polynomial
      auto vG = [&](double t, double* v) {
        for (int k = 0; k < 3; ++k)
          v[k] = v0[k] + T.ca[k][0] * t + T.ca[k][1] * t * t / 2 + T.ca[k][2] * t * t * t / 3;
      };
      const double t0 = 0.3, h = 1e-4;
      double Ts[2];
      for (int side = 0; side < 2; ++side) {
        const double t = t0 + (side ? h : -h);
        double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya, v[3];
        T.eval(t, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
        vG(t, v);
        const Sample S = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
        Ts[side] = motion(r, S.R, S.w, v, q, qd).T;
      }
      double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya, v[3];
      T.eval(t0, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
      vG(t0, v);
      const Sample S = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
      if (!(S.cond >= r.m.singular_tolerance)) continue;
      const Motion Mo = motion(r, S.R, S.w, v, q, qd);
      double P = -r.total_mass() * kG * v[2];  // gravity
      for (int i = 0; i < N; ++i) {
        const int b = r.rotor_body[i];
        const double sgn = r.rotor_axis[i];
        P += S.f[i] * sgn * Mo.v_hub[i][2];                                  // thrust along base z
        P += -r.m.drag_ratio * r.spin[i] * sgn * S.f[i] * Mo.W[b][2];        // drag torque about it
      }
      for (int k = 0; k < 4; ++k) P += S.tau[k] * qd[k];
      const double dT = (Ts[1] - Ts[0]) / (2 * h);
      EXPECT(std::fabs(dT - P) < 1e-5 * std::fmax(1.0, std::fabs(P)), "N=%d trial %d power: dT/dt %.9g vs %.9g",
             N, trial, dT, P);
    }
  }
}

// World-frame kinematics at time t: body CoMs x_b, body rotations, joint origins, hubs; from the
// CoG position p_G(t) (the acceleration polynomial integrated twice), the kernel's attitude and
// the test's own 3-D forward kinematics.
struct World {
  double x[5][3], o[5][3], hub[5][3];
  Mat3 Rb[5];
  double R[9];
  double Wb[5][3];  // body angular velocities, world
};
static World world(const TestRobot& r, const Traj& T, const double* v0, double t) {
  double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya;
  T.eval(t, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
  const Sample S = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
  const Pose P = forward(r, q);
  World W;
  Mat3 R;
  for (int k = 0; k < 9; ++k) W.R[k] = R.a[k] = S.R[k];
  double G[3] = {0, 0, 0};
  for (int b = 0; b < 5; ++b)
    for (int k = 0; k < 3; ++k) G[k] += r.mass[b] * P.c[b][k] / r.total_mass();
  double pG[3];
  for (int k = 0; k < 3; ++k)
    pG[k] = v0[k] * t + T.ca[k][0] * t * t / 2 + T.ca[k][1] * t * t * t / 6 + T.ca[k][2] * t * t * t * t / 12;
  auto place = [&](const double* xb, double* xw) {
    const double d[3] = {xb[0] - G[0], xb[1] - G[1], xb[2] - G[2]};
    apply(R, d, xw);
    for (int k = 0; k < 3; ++k) xw[k] += pG[k];
  };
  for (int b = 0; b < 5; ++b) {
    place(P.c[b], W.x[b]);
    place(P.o[b], W.o[b]);
    W.Rb[b] = mul(R, P.R[b]);
    double thd = 0.0;
    for (int k = b; k > 0; k = r.parent[k]) thd += r.axis_sign[k] * qd[k - 1];
    const double Wl[3] = {S.w[0], S.w[1], S.w[2] + thd};
    apply(R, Wl, W.Wb[b]);
  }
  for (int i = 0; i < r.m.n_rotors; ++i) place(P.hub[i], W.hub[i]);
  return W;
}

static void cross(const double* a, const double* b, double* c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// Newton-Euler on each joint's subtree about the joint origin, in the world frame, with the
// accelerations from second differences of the world positions: the joint torque is the axis
// component of the moment the subtree needs minus the rotors' (thrust and drag) moments.
static void test_subtree_newton_euler() {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int N : {4, 5}) {
    TestRobot r(N);
    for (int trial = 0; trial < 20; ++trial) {
      const Traj T = random_traj(rng, trial);
      double v0[3];
      for (double& x : v0) x = U(rng);
      const double t0 = 0.3, h = 1e-3;
      const World Wm = world(r, T, v0, t0 - h), W0 = world(r, T, v0, t0), Wp = world(r, T, v0, t0 + h);
      double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya;
      T.eval(t0, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
      const Sample S = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
      if (!(S.cond >= r.m.singular_tolerance)) continue;
      const double ez[3] = {W0.R[2], W0.R[5], W0.R[8]};  // base z axis in the world
      for (int jt = 0; jt < 4; ++jt) {
        const int root = jt + 1;
        auto in_sub = [&](int b) {
          for (int k = b; k > 0; k = r.parent[k])
            if (k == root) return true;
          return false;
        };
        double Mw[3] = {0, 0, 0};
        for (int b = 0; b < 5; ++b) {
          if (!in_sub(b)) continue;
          double acc[3], d[3], m_a[3], tq[3];
          for (int k = 0; k < 3; ++k) {
            acc[k] = (Wp.x[b][k] - 2 * W0.x[b][k] + Wm.x[b][k]) / (h * h);
            d[k] = W0.x[b][k] - W0.o[root][k];
          }
          acc[2] += kG;  // the subtree's weight, moved to the left side
          for (int k = 0; k < 3; ++k) m_a[k] = r.mass[b] * acc[k];
          cross(d, m_a, tq);
          // I dW/dt + W x I W (world)
          Mat3 I;
          for (int k = 0; k < 9; ++k) I.a[k] = r.inertia[9 * b + k];
          const Mat3 Iw = mul(mul(W0.Rb[b], I), transpose(W0.Rb[b]));
          double Wd[3], IWd[3], IW[3], WxIW[3];
          for (int k = 0; k < 3; ++k) Wd[k] = (Wp.Wb[b][k] - Wm.Wb[b][k]) / (2 * h);
          apply(Iw, Wd, IWd);
          apply(Iw, W0.Wb[b], IW);
          cross(W0.Wb[b], IW, WxIW);
          for (int k = 0; k < 3; ++k) Mw[k] += tq[k] + IWd[k] + WxIW[k];
        }
        for (int i = 0; i < N; ++i) {
          if (!in_sub(r.rotor_body[i])) continue;
          const double sgn = r.rotor_axis[i];
          double d[3], F[3], tq[3];
          for (int k = 0; k < 3; ++k) {
            d[k] = W0.hub[i][k] - W0.o[root][k];
            F[k] = S.f[i] * sgn * ez[k];
          }
          cross(d, F, tq);
          for (int k = 0; k < 3; ++k) Mw[k] -= tq[k] - r.m.drag_ratio * r.spin[i] * sgn * S.f[i] * ez[k];
        }
        const double want = r.axis_sign[root] * (Mw[0] * ez[0] + Mw[1] * ez[1] + Mw[2] * ez[2]);
        EXPECT(std::fabs(want - S.tau[jt]) < 2e-5 * std::fmax(1.0, std::fabs(want)),
               "N=%d trial %d joint %d: Newton-Euler %.9g vs kernel %.9g", N, trial, jt, want, S.tau[jt]);
      }
    }
  }
}

static void test_momentum_rate() {
  std::mt19937_64 rng(7);
  for (int N : {4, 5}) {
    TestRobot r(N);
    for (int trial = 0; trial < 20; ++trial) {
      const Traj T = random_traj(rng, trial);  // odd trials: only the racket moves (still cluster)
      const double t0 = 0.3, h = 1e-4;
      double hm[3] = {}, hp[3] = {}, R0[9] = {};  // set at side 0; zeroed for -O3 -Werror (GCC cannot see that)
      Sample S0{};
      for (int side = -1; side <= 1; ++side) {
        double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya;
        T.eval(t0 + side * h, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
        const Sample S = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
        if (side == 0) {
          S0 = S;
          for (int k = 0; k < 9; ++k) R0[k] = S.R[k];
        } else {
          momentum(r, S.R, S.w, q, qd, side < 0 ? hm : hp);
        }
      }
      // torque about the CoG (base axes) in the world frame = dh_G/dt
      double tw[3];
      Mat3 R;
      for (int k = 0; k < 9; ++k) R.a[k] = R0[k];
      apply(R, S0.torque, tw);
      double scale = 1.0;
      for (int k = 0; k < 3; ++k) scale = std::fmax(scale, std::fabs(tw[k]));
      for (int k = 0; k < 3; ++k) {
        const double fd = (hp[k] - hm[k]) / (2 * h);
        EXPECT(std::fabs(fd - tw[k]) < 2e-5 * scale, "N=%d trial %d dh/dt[%d] %.9g vs torque %.9g",
               N, trial, k, fd, tw[k]);
      }
      // the thrusts reproduce [total thrust, torque] through the 3-D allocation
      if (S0.cond >= r.m.singular_tolerance) {
        double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya;
        T.eval(t0, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
        const Pose P = forward(r, q);
        double G[3] = {0, 0, 0};
        for (int b = 0; b < 5; ++b)
          for (int k = 0; k < 3; ++k) G[k] += r.mass[b] * P.c[b][k] / r.total_mass();
        double A[4][5];
        allocation_3d(r, P, G, A);
        const double want[4] = {S0.thrust, S0.torque[0], S0.torque[1], S0.torque[2]};
        for (int row = 0; row < 4; ++row) {
          double v = 0.0;
          for (int i = 0; i < N; ++i) v += A[row][i] * S0.f[i];
          EXPECT(std::fabs(v - want[row]) < 1e-9 * std::fmax(1.0, std::fabs(want[row])),
                 "allocation row %d: %g vs %g", row, v, want[row]);
        }
      }
      // the attitude's derivative: R^T dR/dt = [w]_x (central differences of the flatness map)
      {
        double a[3], j[3], s[3], q[4], qd[4], qdd[4], yaw, yr, ya;
        T.eval(t0 + h, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
        const Sample Sp = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
        T.eval(t0 - h, a, j, s, q, qd, qdd, &yaw, &yr, &ya);
        const Sample Sm = run(r, a, j, s, yaw, yr, ya, q, qd, qdd);
        Mat3 Rd;
        for (int k = 0; k < 9; ++k) Rd.a[k] = (Sp.R[k] - Sm.R[k]) / (2 * h);
        const Mat3 Wx = mul(transpose(R), Rd);
        const double w_fd[3] = {Wx.a[7], Wx.a[2], Wx.a[3]};
        double wd_fd[3];
        for (int k = 0; k < 3; ++k) {
          wd_fd[k] = (Sp.w[k] - Sm.w[k]) / (2 * h);
          EXPECT(std::fabs(w_fd[k] - S0.w[k]) < 1e-6 * std::fmax(1.0, std::fabs(S0.w[k])),
                 "body rate %d: %g vs %g", k, w_fd[k], S0.w[k]);
          EXPECT(std::fabs(wd_fd[k] - S0.wd[k]) < 1e-5 * std::fmax(1.0, std::fabs(S0.wd[k])),
                 "angular acceleration %d: %g vs %g", k, wd_fd[k], S0.wd[k]);
        }
        // ZYX yaw of the attitude is the requested yaw
        double a0[3], j0[3], s0[3], q0[4], qd0[4], qdd0[4], yaw0, yr0, ya0;
        T.eval(t0, a0, j0, s0, q0, qd0, qdd0, &yaw0, &yr0, &ya0);
        EXPECT(std::fabs(std::remainder(std::atan2(R0[3], R0[0]) - yaw0, 2 * M_PI)) < 1e-12, "yaw");
      }
    }
  }
}

static void test_sampling_error_and_evaluate() {
  // f = c t^2 on a uniform grid: h^2 f'' / 8 = c h^2 / 4 exactly
  const int K = 11, N = 4, n = 2;
  std::vector<double> t(K), f(K * N), tau(K * n, 0.0), thrust(K, 40.0), R(9 * K, 0.0),
      torque(3 * K, 0.0), cond(K, 0.9), q(K * n, 0.0), qd(K * n, 0.0);
  const double h = 0.125, c = 3.0;
  for (int k = 0; k < K; ++k) {
    t[k] = k * h;
    for (int i = 0; i < N; ++i) f[k * N + i] = 5.0 + (i == 2 ? c : 0.5) * t[k] * t[k];
    R[9 * k] = R[9 * k + 4] = R[9 * k + 8] = 1.0;
  }
  const double err = sampling_error(t.data(), K, f.data(), N);
  EXPECT(std::fabs(err - c * h * h / 4.0) < 1e-12, "uniform sampling error %g vs %g", err, c * h * h / 4.0);
  // non-uniform grid: the second divided difference of a quadratic is exact
  std::vector<double> tn(K), fn(K * N);
  for (int k = 0; k < K; ++k) {
    tn[k] = 0.1 * k + 0.02 * k * k;
    for (int i = 0; i < N; ++i) fn[k * N + i] = 2.0 * tn[k] * tn[k];
  }
  double hmax = 0.0;
  for (int k = 1; k + 1 < K; ++k) hmax = std::fmax(hmax, tn[k + 1] - tn[k]);
  const double errn = sampling_error(tn.data(), K, fn.data(), N);
  EXPECT(std::fabs(errn - 4.0 * hmax * hmax / 8.0) < 1e-12, "non-uniform error %g vs %g", errn,
         4.0 * hmax * hmax / 8.0);

  const double tmin[4] = {1, 1, 1, 1}, tmax[4] = {20, 20, 20, 20};
  const double pmin[2] = {-1, -1}, pmax[2] = {1, 1}, vmax[2] = {2, 2}, taumax[2] = {3, 3};
  Limits lim{N, n, tmin, tmax, pmin, pmax, vmax, taumax, 0.05};
  const Strided Q{q.data(), n, 1}, QD{qd.data(), n, 1};
  auto eval = [&](double margin) {
    return evaluate(lim, K, t.data(), Q, QD, thrust.data(), R.data(), torque.data(), f.data(),
                    tau.data(), cond.data(), margin);
  };
  CheckResult r = eval(0.0);
  EXPECT(r.reason == kOk && r.index == -1, "feasible case: reason %d", r.reason);
  EXPECT(r.sampling_error == err, "error reported");
  // the tightened lower limit: f = 5 >= 1 + margin + err fails for margin 4 - err/2... at t = 0
  r = eval(4.0);
  EXPECT(r.reason == kRotorLow && r.index == 0, "rotor low at 0: %d %lld", r.reason, (long long)r.index);
  // rotor high at sample 7, a joint torque at sample 4 (earlier wins), joint angle at 4 too (ranks first)
  f[7 * N + 1] = 19.999;  // above 20 - err
  r = eval(0.0);
  EXPECT(r.reason == kRotorHigh && r.index == 7, "rotor high at 7: %d %lld", r.reason, (long long)r.index);
  tau[4 * n + 1] = -3.5;
  r = eval(0.0);
  EXPECT(r.reason == kJointTorque && r.index == 4, "joint torque at 4: %d", r.reason);
  qd[4 * n] = 2.0 + 1e-10;  // within the 1e-9 tolerance: not a violation
  r = eval(0.0);
  EXPECT(r.reason == kJointTorque, "velocity tolerance");
  qd[4 * n] = -2.1;
  r = eval(0.0);
  EXPECT(r.reason == kJointVelocity && r.index == 4, "joint velocity at 4: %d", r.reason);
  q[4 * n + 1] = 1.2;
  r = eval(0.0);
  EXPECT(r.reason == kJointAngle && r.index == 4, "joint angle at 4: %d", r.reason);
  cond[3] = 0.01;
  for (int i = 0; i < N; ++i) f[3 * N + i] = std::nan("");
  r = eval(0.0);
  EXPECT(r.reason == kSingularAllocation && r.index == 3, "singular at 3: %d", r.reason);
  {
    // a NaN row is left out of the sampling error (the three triples through it are skipped)
    std::vector<double> g(f.size());
    for (int k = 0; k < K; ++k)
      for (int i = 0; i < N; ++i) g[k * N + i] = 5.0 + (i == 2 ? c : 0.5) * t[k] * t[k];
    g[5 * N + 0] = std::nan("");
    const double e2 = sampling_error(t.data(), K, g.data(), N);
    EXPECT(std::fabs(e2 - c * h * h / 4.0) < 1e-12, "error with a NaN row %g", e2);
  }
  thrust[2] = std::nan("");
  r = eval(0.0);
  EXPECT(r.reason == kNonFinite && r.index == 2, "non-finite at 2: %d", r.reason);
  // NaN is never feasible: a NaN thrust with a fine conditioning is non_finite
  thrust[2] = 40.0;
  cond[3] = 0.9;
  r = eval(0.0);
  EXPECT(r.reason == kNonFinite && r.index == 3, "NaN thrusts at 3: %d", r.reason);
}

static void test_cache_consistency() {
  // a sequence evaluated with one cache equals each sample evaluated alone (bitwise)
  TestRobot r(4);
  const int K = 30;
  std::vector<double> a(3 * K), j(3 * K), s(3 * K), p(3 * K, 0.0), q(4 * K), qd(4 * K), qdd(4 * K);
  for (int k = 0; k < K; ++k) {
    for (int c = 0; c < 3; ++c) {
      a[3 * k + c] = 0.1 * c + 0.01 * k;
      j[3 * k + c] = 0.2 - 0.01 * c;
      s[3 * k + c] = 0.05 * c;
    }
    for (int c = 0; c < 4; ++c) {
      q[4 * k + c] = c < 3 ? 1.5 : -0.5 + 0.05 * k;   // link joints still, racket moving
      qd[4 * k + c] = c < 3 ? 0.0 : 1.0;
      qdd[4 * k + c] = c < 3 ? 0.0 : 0.5 * (k % 3);
    }
    if (k >= 20) q[4 * k] = 1.4;  // the links move once: the cached layout changes
    if (k >= 10 && k < 13) qd[4 * k + 3] = qdd[4 * k + 3] = 0.0;  // the racket rests: it joins the still cluster
  }
  const double yaw = 0.2, zero = 0.0;
  PieceInputs in;
  in.position = Strided{p.data(), 3, 1};
  in.acceleration = Strided{a.data(), 3, 1};
  in.jerk = Strided{j.data(), 3, 1};
  in.snap = Strided{s.data(), 3, 1};
  in.yaw = Strided{&yaw, 0, 1};
  in.yaw_rate = Strided{&zero, 0, 1};
  in.yaw_acceleration = Strided{&zero, 0, 1};
  in.q = Strided{q.data(), 4, 1};
  in.q_dot = Strided{qd.data(), 4, 1};
  in.q_ddot = Strided{qdd.data(), 4, 1};
  std::vector<double> R(9 * K), w(3 * K), wd(3 * K), th(K), tq(3 * K), f(4 * K), tau(4 * K), cond(K), pb(3 * K);
  Outputs out{R.data(), w.data(), wd.data(), th.data(), tq.data(), f.data(), tau.data(), cond.data(), pb.data()};
  aerialswing::wholebody::inverse_dynamics_piece(r.m, r.total_mass(), kG, in, K, out, 0, 1);
  for (int k = 0; k < K; ++k) {
    double R1[9], w1[3], wd1[3], th1, tq1[3], f1[4], tau1[4], cond1, pb1[3];
    Outputs one{R1, w1, wd1, &th1, tq1, f1, tau1, &cond1, pb1};
    SampleCache fresh;
    inverse_dynamics_sample(r.m, r.total_mass(), kG, in, static_cast<std::size_t>(k), one, 0, fresh);
    bool same = th1 == th[k] && cond1 == cond[k];
    for (int i = 0; i < 4; ++i) same = same && f1[i] == f[4 * k + i] && tau1[i] == tau[4 * k + i];
    for (int i = 0; i < 3; ++i) same = same && tq1[i] == tq[3 * k + i];
    EXPECT(same, "sample %d: cached sequence differs from a fresh evaluation", k);
  }
}

int main() {
  test_hover();
  test_singular_line();
  test_momentum_rate();
  test_power_balance();
  test_subtree_newton_euler();
  test_sampling_error_and_evaluate();
  test_cache_consistency();
  return test_result("test_wholebody: all passed");
}
