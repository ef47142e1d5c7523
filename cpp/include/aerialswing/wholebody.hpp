// aerialswing core: whole-body inverse dynamics and feasibility of planar multilinks.
//
// Per sample of a CoG trajectory (acceleration, jerk, snap, yaw and its rate/acceleration) and a
// joint trajectory (q, q_dot, q_ddot):
//  1. flatness: t = m (a + g e3), b3 = t/|t|, b1 = normalize(y_c x b3), b2 = b3 x b1 with
//     y_c = (-sin yaw, cos yaw, 0); the jerk and snap give b3_dot, b3_ddot (derivatives of t/|t|),
//     hence the roll/pitch parts of the body rate omega and angular acceleration omega_dot, and the
//     yaw convention y_c . b1 = 0 differentiated once and twice their z parts;
//  2. the torque the rotors supply about the CoG = the rate of change of the multibody's angular
//     momentum about its CoG, sum_b m_b (c_b - G) x a_b + I_b dOmega_b/dt + Omega_b x I_b Omega_b,
//     every body's acceleration and angular velocity composed from the base motion and the joints;
//  3. rotor thrusts from allocation(q) f = [|t|, tau] (N = 4 exact, N > 4 minimum norm), shapes
//     whose allocation conditioning is below the model's tolerance not inverted (NaN thrusts);
//  4. joint torques: the axis component of the moment about each joint origin that the subtree
//     beyond it needs, minus the yaw drag torque of the rotors mounted on that subtree;
// and over a time grid the limit check (rotor thrusts tightened by the sampling-error estimate
// h^2 |f''| / 8 from second differences, joint angles/velocities/torques, first violation).
//
// "Planar" (see src/aerialswing/robot/wholebody.py): every movable joint rotates about an axis
// parallel to the base z axis and every rotor thrusts along it, so each body's rotation in the base
// frame is a yaw e^{i theta}; planar vectors are complex numbers x + iy plus a real z. With
// p = (Ixx+Iyy)/2, kappa = (Ixx-Iyy)/2 + i Ixy, gamma = Ixz + i Iyz, c = Izz of a body's central
// inertia in its frame, the base-frame inertia applied to u is p u + kappa e^{2i theta} conj(u_xy)
// + gamma e^{i theta} u_z (xy) and Re(conj(gamma e^{i theta}) u_xy) + c u_z (z).
//
// Kernels are AERIALSWING_HD: no allocation (fixed maxima kMaxBodies / kMaxRotors, checked when
// the description is built), no exceptions, no virtual calls; the caller owns every buffer.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "batch.hpp"
#include "config.hpp"

namespace aerialswing {
namespace wholebody {

constexpr int kMaxBodies = 32;  // base + movable joints
constexpr int kMaxRotors = 32;

/// Planar multilink: bodies 0..nb-1 (0 = base, body b > 0 carried by movable joint b-1), parents
/// before children. All arrays are owned by the caller (built once per model).
struct PlanarMultilink {
  int n_bodies = 0;
  int n_rotors = 0;
  const int* parent = nullptr;        // (nb) parent body, -1 for the base
  const double* alpha = nullptr;      // (nb) constant yaw of the joint placement in the parent frame
  const double* offset = nullptr;     // (nb, 3) joint placement translation in the parent frame
  const double* axis_sign = nullptr;  // (nb) joint axis = axis_sign e_z (entry 0 unused)
  const double* body_mass = nullptr;  // (nb)
  const double* lever = nullptr;      // (nb, 3) CoM in the body frame
  const double* inertia = nullptr;    // (nb, 9) central inertia in the body frame, row-major
  const int* rotor_body = nullptr;    // (N) body carrying rotor i
  const double* rotor_hub = nullptr;  // (N, 3) hub in that body's frame (z unused)
  const double* rotor_axis = nullptr; // (N) thrust axis = rotor_axis e_z (+-1)
  const double* rotor_spin = nullptr; // (N) spin sign; yaw drag torque -drag_ratio spin f
  double drag_ratio = 0.0;
  double allocation_length = 1.0;     // roll/pitch unit of the allocation conditioning
  double singular_tolerance = 0.05;   // conditioning below this: singular, not inverted
};

/// Limits of the feasibility check (per rotor and per joint arrays, caller-owned).
struct Limits {
  int n_rotors = 0;
  int n_joints = 0;
  const double* thrust_min = nullptr;      // (N)
  const double* thrust_max = nullptr;      // (N)
  const double* position_min = nullptr;    // (n)
  const double* position_max = nullptr;    // (n)
  const double* velocity_max = nullptr;    // (n)
  const double* torque_max = nullptr;      // (n)
  double singular_tolerance = 0.05;
};

/// First-violation codes, in the order they win at one sample (0 = feasible).
enum Reason : int {
  kOk = 0,
  kNonFinite = 1,
  kSingularAllocation = 2,
  kJointAngle = 3,
  kJointVelocity = 4,
  kRotorLow = 5,
  kRotorHigh = 6,
  kJointTorque = 7,
};

// ---------------------------------------------------------------------------- small helpers
struct Cx {
  double re, im;
};
AERIALSWING_INLINE Cx operator+(Cx a, Cx b) { return {a.re + b.re, a.im + b.im}; }
AERIALSWING_INLINE Cx operator-(Cx a, Cx b) { return {a.re - b.re, a.im - b.im}; }
AERIALSWING_INLINE Cx operator*(Cx a, Cx b) {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
AERIALSWING_INLINE Cx operator*(double s, Cx a) { return {s * a.re, s * a.im}; }
AERIALSWING_INLINE Cx conj(Cx a) { return {a.re, -a.im}; }
AERIALSWING_INLINE Cx times_i(Cx a) { return {-a.im, a.re}; }
/// Im(conj(a) b) = (a x b)_z of two planar vectors.
AERIALSWING_INLINE double cross_z(Cx a, Cx b) { return a.re * b.im - a.im * b.re; }
/// Re(conj(a) b) = a . b of two planar vectors.
AERIALSWING_INLINE double dot_xy(Cx a, Cx b) { return a.re * b.re + a.im * b.im; }

AERIALSWING_INLINE double dot3(const double* a, const double* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
AERIALSWING_INLINE void cross3(const double* a, const double* b, double* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

// ---------------------------------------------------------------------------- 1. flatness
/// Attitude R (row-major 3x3, columns b1 b2 b3), body rate w and angular acceleration wd (base
/// axes) and total thrust |t| from the CoG acceleration, jerk, snap and the yaw, its rate and
/// acceleration. A thrust vector of zero (free fall) or a horizontal b3 gives NaN/inf entries.
/// flatness() with the yaw given by its cosine and sine.
AERIALSWING_INLINE void flatness_cs(double mass, double gravity, const double* acc,
                                    const double* jerk, const double* snap, double cy, double sy,
                                    double yaw_rate, double yaw_acc, double* R, double* w,
                                    double* wd, double* thrust) {
  const double t[3] = {mass * acc[0], mass * acc[1], mass * acc[2] + mass * gravity};
  const double td[3] = {mass * jerk[0], mass * jerk[1], mass * jerk[2]};
  const double tdd[3] = {mass * snap[0], mass * snap[1], mass * snap[2]};
  // u = t/|t| and its first two derivatives (u |t| = t differentiated twice)
  const double n = std::sqrt(dot3(t, t));
  const double b3[3] = {t[0] / n, t[1] / n, t[2] / n};
  const double nd = dot3(b3, td);
  double b3d[3], b3dd[3];
  for (int k = 0; k < 3; ++k) b3d[k] = (td[k] - b3[k] * nd) / n;
  const double ndd = dot3(b3d, td) + dot3(b3, tdd);
  for (int k = 0; k < 3; ++k) b3dd[k] = (tdd[k] - 2.0 * b3d[k] * nd - b3[k] * ndd) / n;
  const double yc[3] = {-sy, cy, 0.0};
  double v[3], b1[3], b2[3];
  cross3(yc, b3, v);
  const double nv = std::sqrt(dot3(v, v));
  for (int k = 0; k < 3; ++k) b1[k] = v[k] / nv;
  cross3(b3, b1, b2);
  const double wx = -dot3(b2, b3d);
  const double wy = dot3(b1, b3d);
  const double yb2 = dot3(yc, b2), yb3 = dot3(yc, b3);
  // y_c and its derivatives (zero for a fixed yaw)
  const double ycd[3] = {-cy * yaw_rate, -sy * yaw_rate, 0.0};
  const double ycdd[3] = {sy * yaw_rate * yaw_rate - cy * yaw_acc,
                          -cy * yaw_rate * yaw_rate - sy * yaw_acc, 0.0};
  const double wz = (wy * yb3 - dot3(ycd, b1)) / yb2;
  const double ax = -dot3(b2, b3dd) + wy * wz;
  const double ay = dot3(b1, b3dd) - wx * wz;
  const double num = ay * yb3 - wx * (wy * yb2 + wz * yb3) - dot3(ycdd, b1) -
                     2.0 * (wz * dot3(ycd, b2) - wy * dot3(ycd, b3));
  const double az = num / yb2;
  for (int r = 0; r < 3; ++r) {
    R[3 * r + 0] = b1[r];
    R[3 * r + 1] = b2[r];
    R[3 * r + 2] = b3[r];
  }
  w[0] = wx;
  w[1] = wy;
  w[2] = wz;
  wd[0] = ax;
  wd[1] = ay;
  wd[2] = az;
  *thrust = n;
}

AERIALSWING_INLINE void flatness(double mass, double gravity, const double* acc, const double* jerk,
                                 const double* snap, double yaw, double yaw_rate, double yaw_acc,
                                 double* R, double* w, double* wd, double* thrust) {
  flatness_cs(mass, gravity, acc, jerk, snap, std::cos(yaw), std::sin(yaw), yaw_rate, yaw_acc, R,
              w, wd, thrust);
}

// ---------------------------------------------------------------------------- per-sequence cache
/// What consecutive samples of a trajectory usually share, kept by the caller between samples
/// (one per sequential loop; start with `SampleCache cache;`): the last yaw and body angles with their
/// cosines/sines (link joints held still: only the racket's angle changes), and the allocation
/// constants of the last rotor layout in the base frame (hubs still in the base frame: only the
/// CoG moves); the composite inertias of the bodies that do not move in the base frame. A hit
/// reuses numbers computed from bit-identical inputs, so results do not depend on the order or
/// grouping of the samples. Only the flags and scalars are initialised: every array is read only
/// behind the flag that is set when it is filled (zeroing the 13 kB of arrays for every piece was
/// ~9% of the planner's whole-body work).
struct SampleCache {
  bool yaw_valid = false;
  double yaw = 0.0, cy = 1.0, sy = 0.0;
  int bodies_valid = 0;
  double th[kMaxBodies];
  double cth[kMaxBodies], sth[kMaxBodies];
  // the still cluster (bodies whose chain from the base has zero joint rates and accelerations):
  // which bodies, their angles, and its composites per subtree (see planar_dynamics)
  bool cluster_valid = false;
  bool still[kMaxBodies];
  double still_q[kMaxBodies];   // joint angle of each still body (entry 0 unused)
  double still_th[kMaxBodies];  // and its kinematics: yaw, e^{i theta}, joint origin, CoM
  Cx still_e[kMaxBodies], still_o[kMaxBodies], still_c[kMaxBodies];
  double still_oz[kMaxBodies], still_cz[kMaxBodies];
  double J[kMaxBodies][9];  // sum over still bodies of sub(b): I_b + m (|c|^2 1 - c c^T), base axes
  double S[kMaxBodies][3];  // sum over still bodies of sub(b): m c
  double Mc[kMaxBodies];    // their mass
  bool drag_valid = false;
  double drag[kMaxRotors * (kMaxBodies - 1)];  // drag_to_joint
  bool layout_valid = false;
  // the layout's hubs are those of the current still cluster (every rotor on a still body): while
  // the cluster is reused they are recomputed bit for bit, so neither computed nor compared
  bool hubs_still = false;
  double hub[2 * kMaxRotors];
  bool layout_singular = false;  // det(A_r A_r^T) not positive
  double det_s = 0.0;            // det(A_r A_r^T) (unscaled)
  double sum_x = 0.0, sum_y = 0.0, sum_r2 = 0.0, sum_d2 = 0.0;
  double H[16];             // (A_r A_r^T)^-1
  double P[4 * kMaxRotors]; // (N, 4) map w_r -> f: A_r^-1 (N = 4) or A_r^T H
};

// ---------------------------------------------------------------------------- 2. dynamics
/// J w for a symmetric 3x3 J (row-major).
AERIALSWING_INLINE void sym_apply(const double* J, const double* w, double* out) {
  out[0] = J[0] * w[0] + J[1] * w[1] + J[2] * w[2];
  out[1] = J[3] * w[0] + J[4] * w[1] + J[5] * w[2];
  out[2] = J[6] * w[0] + J[7] * w[1] + J[8] * w[2];
}

/// Torque about the CoG (base axes), CoG offset G from the base origin (base axes), rotor hubs xy
/// in the base frame (hub_xy (N, 2)) and the joints' moments before the rotors' drag
/// (joint_moment (n)), for body rate w and angular acceleration wd (base axes).
///
/// With every body's acceleration A_b taken relative to the base origin's (the base origin's own
/// acceleration drops out: sum m_b (c_b - G) = 0), the torque is
///   tau_G = sum_b [m_b c_b x A_b + I_b dOmega_b/dt + Omega_b x I_b Omega_b] - G x sum_b m_b A_b.
/// Bodies that do not move in the base frame (the "still cluster": the base and every body whose
/// chain has zero joint rates and accelerations at this sample) form one rigid body: their terms
/// sum to J wd + w x J w and sum m A = wd x S + w x (w x S), with J their inertia about the base
/// origin and S their first moment of mass. Those composites, per subtree for the joint moments,
/// are cached while the cluster and its angles do not change (the planner's swings move only the
/// racket); the moving bodies are summed one by one.
AERIALSWING_INLINE void planar_dynamics(const PlanarMultilink& m, const double* q, const double* qd,
                                        const double* qdd, const double* w, const double* wd,
                                        double* torque, double* G, double* hub_xy,
                                        double* joint_moment, SampleCache& cache,
                                        bool* hubs_unchanged = nullptr) {
  const int nb = m.n_bodies;
  double th[kMaxBodies], thd[kMaxBodies], thdd[kMaxBodies], cz[kMaxBodies], oz[kMaxBodies];
  Cx e[kMaxBodies], o[kMaxBodies], od[kMaxBodies], odd[kMaxBodies];
  Cx c[kMaxBodies], cd[kMaxBodies], cdd[kMaxBodies];
  bool still[kMaxBodies];
  bool same_cluster = cache.cluster_valid;
  double M = 0.0, Gz = 0.0;
  Cx Gxy{0.0, 0.0};
  bool reuse[kMaxBodies];
  for (int b = 0; b < nb; ++b) {
    const int p = m.parent[b];
    still[b] = p < 0 || (still[p] && qd[b - 1] == 0.0 && qdd[b - 1] == 0.0);
    // a still body whose chain kept its angles: its kinematics from the cache
    reuse[b] = still[b] && cache.cluster_valid && cache.still[b] &&
               (p < 0 || (reuse[p] && q[b - 1] == cache.still_q[b]));
    same_cluster = same_cluster && still[b] == cache.still[b] && (!still[b] || reuse[b]);
    if (reuse[b]) {
      th[b] = cache.still_th[b];
      thd[b] = thdd[b] = 0.0;
      e[b] = cache.still_e[b];
      o[b] = cache.still_o[b];
      c[b] = cache.still_c[b];
      oz[b] = cache.still_oz[b];
      cz[b] = cache.still_cz[b];
      od[b] = odd[b] = cd[b] = cdd[b] = Cx{0.0, 0.0};
    } else {
      if (p < 0) {
        th[b] = thd[b] = thdd[b] = oz[b] = 0.0;
        o[b] = od[b] = odd[b] = Cx{0.0, 0.0};
      } else {
        const double s = m.axis_sign[b];
        th[b] = th[p] + m.alpha[b] + s * q[b - 1];
        thd[b] = thd[p] + s * qd[b - 1];
        thdd[b] = thdd[p] + s * qdd[b - 1];
        // joint origin: the parent's origin plus its e^{i theta} times the placement (and
        // derivatives; multiplications by i theta_dot etc. written out: no products with zero parts)
        const Cx X = e[p] * Cx{m.offset[3 * b], m.offset[3 * b + 1]};
        o[b] = o[p] + X;
        od[b] = od[p] + times_i(thd[p] * X);
        odd[b] = odd[p] + (-thd[p] * thd[p]) * X + times_i(thdd[p] * X);
        oz[b] = oz[p] + m.offset[3 * b + 2];
      }
      if (b < cache.bodies_valid && cache.th[b] == th[b]) {
        e[b] = Cx{cache.cth[b], cache.sth[b]};
      } else {
        e[b] = Cx{std::cos(th[b]), std::sin(th[b])};
        cache.th[b] = th[b];
        cache.cth[b] = e[b].re;
        cache.sth[b] = e[b].im;
      }
      const Cx Y = e[b] * Cx{m.lever[3 * b], m.lever[3 * b + 1]};
      c[b] = o[b] + Y;
      cd[b] = od[b] + times_i(thd[b] * Y);
      cdd[b] = odd[b] + (-thd[b] * thd[b]) * Y + times_i(thdd[b] * Y);
      cz[b] = oz[b] + m.lever[3 * b + 2];
    }
    const double mb = m.body_mass[b];
    M += mb;
    Gxy = Gxy + mb * c[b];
    Gz += mb * cz[b];
  }
  cache.bodies_valid = nb;
  Gxy = (1.0 / M) * Gxy;
  Gz /= M;
  if (!same_cluster) {
    cache.hubs_still = false;
    // the still bodies' inertias about the base origin (base axes), summed over each subtree
    for (int b = nb - 1; b >= 0; --b) {
      double* J = cache.J[b];
      double* S = cache.S[b];
      for (int k = 0; k < 9; ++k) J[k] = 0.0;
      S[0] = S[1] = S[2] = 0.0;
      cache.Mc[b] = 0.0;
      cache.still[b] = still[b];
      cache.still_q[b] = b > 0 ? q[b - 1] : 0.0;
      cache.still_th[b] = th[b];
      cache.still_e[b] = e[b];
      cache.still_o[b] = o[b];
      cache.still_c[b] = c[b];
      cache.still_oz[b] = oz[b];
      cache.still_cz[b] = cz[b];
    }
    for (int b = nb - 1; b >= 0; --b) {
      if (!still[b]) continue;
      const double* I = m.inertia + 9 * b;
      const double ct = e[b].re, st = e[b].im, mb = m.body_mass[b];
      // R I R^T with R = Rz(theta)
      const double RI[9] = {ct * I[0] - st * I[3], ct * I[1] - st * I[4], ct * I[2] - st * I[5],
                            st * I[0] + ct * I[3], st * I[1] + ct * I[4], st * I[2] + ct * I[5],
                            I[6], I[7], I[8]};
      const double Ib[9] = {RI[0] * ct - RI[1] * st, RI[0] * st + RI[1] * ct, RI[2],
                            RI[3] * ct - RI[4] * st, RI[3] * st + RI[4] * ct, RI[5],
                            RI[6] * ct - RI[7] * st, RI[6] * st + RI[7] * ct, RI[8]};
      const double cv[3] = {c[b].re, c[b].im, cz[b]};
      const double c2 = cv[0] * cv[0] + cv[1] * cv[1] + cv[2] * cv[2];
      double* J = cache.J[b];
      double* S = cache.S[b];
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) J[3 * r + k] += Ib[3 * r + k] - mb * cv[r] * cv[k];
        J[4 * r] += mb * c2;
        S[r] += mb * cv[r];
      }
      cache.Mc[b] += mb;
      const int p = m.parent[b];
      if (p >= 0) {
        for (int k = 0; k < 9; ++k) cache.J[p][k] += J[k];
        for (int k = 0; k < 3; ++k) cache.S[p][k] += S[k];
        cache.Mc[p] += cache.Mc[b];
      }
    }
    cache.cluster_valid = true;
  }
  const Cx wxy{w[0], w[1]}, axy{wd[0], wd[1]};
  const double wz = w[2], az = wd[2];
  const double w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  const Cx cw = conj(wxy);
  // the still cluster: J wd + w x J w, and wd x S + w x (w x S) (as a body at S with no motion)
  double Jw[3], Jwd[3];
  sym_apply(cache.J[0], w, Jw);
  sym_apply(cache.J[0], wd, Jwd);
  Cx txy{Jwd[0] + (w[1] * Jw[2] - w[2] * Jw[1]), Jwd[1] + (w[2] * Jw[0] - w[0] * Jw[2])};
  double tz = Jwd[2] + (w[0] * Jw[1] - w[1] * Jw[0]);
  const Cx S0{cache.S[0][0], cache.S[0][1]};
  const double S0z = cache.S[0][2];
  const double wdotS = dot_xy(wxy, S0) + wz * S0z;
  Cx sum_mA = (-w2) * S0 + wdotS * wxy + times_i(az * S0 - S0z * axy);
  double sum_mAz = cross_z(axy, S0) + wz * wdotS - S0z * w2;
  // moving bodies one by one; their subtree sums for the joint moments
  Cx SF[kMaxBodies], SS[kMaxBodies];
  double SL[kMaxBodies], SM[kMaxBodies];
  for (int b = 0; b < nb; ++b) {
    SF[b] = SS[b] = Cx{0.0, 0.0};
    SL[b] = SM[b] = 0.0;
    if (still[b]) continue;
    // body CoG acceleration relative to the base origin's: wd x c + w (w.c) - c |w|^2 + 2 w x cd + cdd
    const double wdotc = dot_xy(wxy, c[b]) + wz * cz[b];
    const Cx Axy = (-w2) * c[b] + wdotc * wxy + cdd[b] +
                   times_i(az * c[b] - cz[b] * axy + (2.0 * wz) * cd[b]);
    const double Az = cross_z(axy, c[b]) + wz * wdotc - cz[b] * w2 + 2.0 * cross_z(wxy, cd[b]);
    // I_b dOmega/dt + Omega x I_b Omega in base axes, Omega = w + thd e_z
    const double* I = m.inertia + 9 * b;
    const double pin = 0.5 * (I[0] + I[4]), cin = I[8];
    const Cx kap = Cx{0.5 * (I[0] - I[4]), I[1]} * (e[b] * e[b]);
    const Cx gam = Cx{I[2], I[5]} * e[b];
    const double Wz = wz + thd[b];
    const Cx Dxy = axy - times_i(thd[b] * wxy);
    const double Dz = az + thdd[b];
    const Cx LWxy = pin * wxy + kap * cw + Wz * gam;
    const double LWz = dot_xy(gam, wxy) + cin * Wz;
    const Cx nxy = pin * Dxy + kap * conj(Dxy) + Dz * gam + times_i(Wz * LWxy - LWz * wxy);
    const double nz = dot_xy(gam, Dxy) + cin * Dz + cross_z(wxy, LWxy);
    // m c x A + n about the base origin
    const double mb = m.body_mass[b];
    const Cx mA = mb * Axy;
    const double mAz = mb * Az;
    txy = txy + times_i(cz[b] * mA - mAz * c[b]) + nxy;
    SL[b] = cross_z(c[b], mA) + nz;
    tz += SL[b];
    sum_mA = sum_mA + mA;
    sum_mAz += mAz;
    SF[b] = mA;
    SS[b] = mb * c[b];
    SM[b] = mb;
  }
  // about the CoG: - G x sum m A
  txy = txy - times_i(Gz * sum_mA - sum_mAz * Gxy);
  tz -= cross_z(Gxy, sum_mA);
  torque[0] = txy.re;
  torque[1] = txy.im;
  torque[2] = tz;
  G[0] = Gxy.re;
  G[1] = Gxy.im;
  G[2] = Gz;
  // joint moments: the z-moment about the joint origin of the subtree's forces, each body's force
  // taken with the base origin's true acceleration (the CoG moves as asked, so the xy forces sum
  // to zero: F_b = m_b A_b - m_b mean, mean = sum m A / M)
  for (int b = nb - 1; b > 1; --b) {
    const int p = m.parent[b];
    if (p > 0) {
      SF[p] = SF[p] + SF[b];
      SS[p] = SS[p] + SS[b];
      SL[p] += SL[b];
      SM[p] += SM[b];
    }
  }
  const Cx mean = (1.0 / M) * sum_mA;
  for (int b = 1; b < nb; ++b) {
    double L = SL[b];
    Cx FA = SF[b], Sxy = SS[b];
    double Msub = SM[b];
    if (cache.Mc[b] > 0.0) {  // the still part of the subtree
      // z of J wd + w x J w: J's third row against wd, its first two against w
      const double* J = cache.J[b];
      const double Jw_x = J[0] * w[0] + J[1] * w[1] + J[2] * w[2];
      const double Jw_y = J[3] * w[0] + J[4] * w[1] + J[5] * w[2];
      L += (J[6] * wd[0] + J[7] * wd[1] + J[8] * wd[2]) + (w[0] * Jw_y - w[1] * Jw_x);
      const Cx Sb{cache.S[b][0], cache.S[b][1]};
      const double Sbz = cache.S[b][2];
      const double wdotSb = dot_xy(wxy, Sb) + wz * Sbz;
      FA = FA + (-w2) * Sb + wdotSb * wxy + times_i(az * Sb - Sbz * axy);
      Sxy = Sxy + Sb;
      Msub += cache.Mc[b];
    }
    joint_moment[b - 1] = L - cross_z(Sxy, mean) - cross_z(o[b], FA - Msub * mean);
  }
  if (hubs_unchanged != nullptr) {
    bool reused = cache.hubs_still;
    for (int i = 0; i < m.n_rotors && reused; ++i) reused = reuse[m.rotor_body[i]];
    *hubs_unchanged = reused;
    if (reused) return;  // hub_xy not written: allocate keeps the cached layout
    bool on_still = true;
    for (int i = 0; i < m.n_rotors; ++i) on_still = on_still && still[m.rotor_body[i]];
    cache.hubs_still = on_still;  // true once allocate has taken these hubs as its layout
  }
  for (int i = 0; i < m.n_rotors; ++i) {
    const int rb = m.rotor_body[i];
    const Cx r = o[rb] + e[rb] * Cx{m.rotor_hub[3 * i], m.rotor_hub[3 * i + 1]};
    hub_xy[2 * i] = r.re;
    hub_xy[2 * i + 1] = r.im;
  }
}

// ---------------------------------------------------------------------------- 3. allocation
/// Cholesky of a symmetric 4x4 (row-major) in place (lower triangle); false if not positive.
AERIALSWING_INLINE bool cholesky4(double* S) {
  for (int j = 0; j < 4; ++j) {
    double d = S[5 * j];
    for (int k = 0; k < j; ++k) d -= S[4 * j + k] * S[4 * j + k];
    if (!(d > 0.0)) return false;
    d = std::sqrt(d);
    S[5 * j] = d;
    for (int i = j + 1; i < 4; ++i) {
      double s = S[4 * i + j];
      for (int k = 0; k < j; ++k) s -= S[4 * i + k] * S[4 * j + k];
      S[4 * i + j] = s / d;
    }
  }
  return true;
}

/// Solve L L^T x = b with the factor of cholesky4 (b overwritten by x).
AERIALSWING_INLINE void cholesky4_solve(const double* L, double* b) {
  for (int i = 0; i < 4; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= L[4 * i + k] * b[k];
    b[i] = s / L[5 * i];
  }
  for (int i = 3; i >= 0; --i) {
    double s = b[i];
    for (int k = i + 1; k < 4; ++k) s -= L[4 * k + i] * b[k];
    b[i] = s / L[5 * i];
  }
}

/// Allocation constants of one rotor layout (hubs xy in the base frame) into the cache: A_r, the
/// allocation about the base origin (column i = [s_i, y_i s_i, -x_i s_i, -drag_ratio spin_i s_i]),
/// S = A_r A_r^T, H = S^-1 and the map P from w_r to the thrusts (A_r^-1 for N = 4, by Gaussian
/// elimination with partial pivoting; the minimum-norm A_r^T H for N > 4, by Cholesky).
AERIALSWING_INLINE void allocation_layout(const PlanarMultilink& m, const double* hub_xy,
                                          SampleCache& cache) {
  const int N = m.n_rotors;
  double A[4 * kMaxRotors];  // row-major 4 x N
  cache.sum_x = cache.sum_y = cache.sum_r2 = cache.sum_d2 = 0.0;
  for (int i = 0; i < N; ++i) {
    const double s = m.rotor_axis[i], x = hub_xy[2 * i], y = hub_xy[2 * i + 1];
    const double d = -m.drag_ratio * m.rotor_spin[i] * s;
    A[i] = s;
    A[N + i] = y * s;
    A[2 * N + i] = -x * s;
    A[3 * N + i] = d;
    cache.hub[2 * i] = x;
    cache.hub[2 * i + 1] = y;
    cache.sum_x += x;
    cache.sum_y += y;
    cache.sum_r2 += x * x + y * y;
    cache.sum_d2 += d * d;
  }
  cache.layout_valid = true;
  cache.layout_singular = true;
  double* H = cache.H;
  double* P = cache.P;
  if (N == 4) {
    // LU with partial pivoting of A_r, then its inverse P column by column
    double LU[16];
    int perm[4] = {0, 1, 2, 3};
    for (int k = 0; k < 16; ++k) LU[k] = A[k];
    double det = 1.0;
    for (int j = 0; j < 4; ++j) {
      int piv = j;
      for (int i = j + 1; i < 4; ++i)
        if (std::fabs(LU[4 * i + j]) > std::fabs(LU[4 * piv + j])) piv = i;
      if (!(LU[4 * piv + j] != 0.0)) return;  // exactly singular (or NaN)
      if (piv != j) {
        for (int k = 0; k < 4; ++k) {
          const double t = LU[4 * j + k];
          LU[4 * j + k] = LU[4 * piv + k];
          LU[4 * piv + k] = t;
        }
        const int t = perm[j];
        perm[j] = perm[piv];
        perm[piv] = t;
      }
      det *= LU[5 * j] * LU[5 * j];
      for (int i = j + 1; i < 4; ++i) {
        const double f = LU[4 * i + j] / LU[5 * j];
        LU[4 * i + j] = f;
        for (int k = j + 1; k < 4; ++k) LU[4 * i + k] -= f * LU[4 * j + k];
      }
    }
    for (int c = 0; c < 4; ++c) {  // column c of A_r^-1: solve A_r x = e_c
      double x[4];
      for (int i = 0; i < 4; ++i) {
        double v = perm[i] == c ? 1.0 : 0.0;
        for (int k = 0; k < i; ++k) v -= LU[4 * i + k] * x[k];
        x[i] = v;
      }
      for (int i = 3; i >= 0; --i) {
        double v = x[i];
        for (int k = i + 1; k < 4; ++k) v -= LU[4 * i + k] * x[k];
        x[i] = v / LU[5 * i];
      }
      for (int i = 0; i < 4; ++i) P[4 * i + c] = x[i];
    }
    // H = (A_r A_r^T)^-1 = A_r^-T A_r^-1
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) {
        double v = 0.0;
        for (int i = 0; i < 4; ++i) v += P[4 * i + r] * P[4 * i + c];
        H[4 * r + c] = v;
      }
    cache.det_s = det;
  } else {
    double S[16];
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k <= r; ++k) {
        double v = 0.0;
        for (int i = 0; i < N; ++i) v += A[r * N + i] * A[k * N + i];
        S[4 * r + k] = S[4 * k + r] = v;
      }
    if (!cholesky4(S)) return;
    double det = 1.0;
    for (int j = 0; j < 4; ++j) det *= S[5 * j] * S[5 * j];
    for (int c = 0; c < 4; ++c) {
      double x[4] = {0.0, 0.0, 0.0, 0.0};
      x[c] = 1.0;
      cholesky4_solve(S, x);
      for (int r = 0; r < 4; ++r) H[4 * r + c] = x[r];
    }
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 4; ++c) {
        double v = 0.0;
        for (int r = 0; r < 4; ++r) v += A[r * N + i] * H[4 * r + c];
        P[4 * i + c] = v;
      }
    cache.det_s = det;
  }
  cache.layout_singular = false;
}

/// Rotor thrusts f (N) from [thrust, torque about the CoG G] for rotor hubs hub_xy (N, 2) in the
/// base frame. The allocation about the CoG is A = L A_r, L unit lower-triangular (it only adds
/// G x thrust to the torque rows), so A f = w <=> A_r f = w_r = L^-1 w = (T, tx + Gy T, ty - Gx T,
/// tz), the minimum-norm solutions agree, and det(A A^T) = det(A_r A_r^T): the layout's constants
/// (allocation_layout, cached while the hubs do not move) serve every CoG. Returns the
/// conditioning kappa = 4 / sqrt(tr M tr M^-1), M = A~ A~^T, A~ = diag(1, 1/l, 1/l, 1/c) A
/// (c = drag_ratio, or l if that is 0): tr M = N + (|x - Gx|^2 + |y - Gy|^2) / l^2 + |d|^2 / c^2,
/// tr M^-1 = u^T H u + l^2 (H_11 + H_22) + c^2 H_33 with u = (1, Gy, -Gx, 0); 0 when
/// det M <= 1e-24 (tr M / 4)^4 (collinear rotors). Below the model's tolerance f is NaN.
AERIALSWING_INLINE double allocate(const PlanarMultilink& m, const double* hub_xy, const double* G,
                                   double thrust, const double* torque, double* f,
                                   SampleCache& cache, bool hubs_unchanged = false) {
  const int N = m.n_rotors;
  if (!hubs_unchanged) {  // hubs_unchanged: planar_dynamics found the cached layout's hubs
    bool same = cache.layout_valid;
    for (int i = 0; i < 2 * N && same; ++i) same = cache.hub[i] == hub_xy[i];
    if (!same) allocation_layout(m, hub_xy, cache);
  }
  const double ell = m.allocation_length;
  const double cy = m.drag_ratio > 0.0 ? m.drag_ratio : ell;
  const double Gx = G[0], Gy = G[1];
  double cond = 0.0;
  if (!cache.layout_singular) {
    const double* H = cache.H;
    const double arms = cache.sum_r2 - 2.0 * (Gx * cache.sum_x + Gy * cache.sum_y) +
                        N * (Gx * Gx + Gy * Gy);
    const double tr = N + arms / (ell * ell) + cache.sum_d2 / (cy * cy);
    // det M = det(D)^2 det S, D = diag(1, 1/l, 1/l, 1/c)
    const double det = cache.det_s / ((ell * ell) * (ell * ell) * (cy * cy));
    const double q = tr / 4.0;
    if (det > 1e-24 * (q * q) * (q * q)) {
      const double uHu = H[0] + Gy * Gy * H[5] + Gx * Gx * H[10] + 2.0 * Gy * H[1] -
                         2.0 * Gx * H[2] - 2.0 * Gx * Gy * H[6];
      const double trinv = uHu + ell * ell * (H[5] + H[10]) + cy * cy * H[15];
      cond = 4.0 / std::sqrt(tr * trinv);
    }
  }
  if (!(cond >= m.singular_tolerance)) {
    const double nan = std::nan("");
    for (int i = 0; i < N; ++i) f[i] = nan;
    return cond;
  }
  const double wr[4] = {thrust, torque[0] + Gy * thrust, torque[1] - Gx * thrust, torque[2]};
  const double* P = cache.P;
  for (int i = 0; i < N; ++i)
    f[i] = P[4 * i] * wr[0] + P[4 * i + 1] * wr[1] + P[4 * i + 2] * wr[2] + P[4 * i + 3] * wr[3];
  return cond;
}

/// Joint torques (n) from the joint moments and the rotor thrusts: axis component of the moment
/// minus the drag torque of the rotors on each joint's subtree (NaN thrusts give NaN torques).
/// The (N, n) map from rotor thrusts to the joints' drag torques: drag_ratio spin_i s_i sign_j for
/// rotor i on joint j's subtree, else 0 (computed once per sequence into the cache).
AERIALSWING_INLINE void drag_to_joint(const PlanarMultilink& m, double* D) {
  const int n = m.n_bodies - 1;
  for (int i = 0; i < m.n_rotors; ++i) {
    for (int j = 0; j < n; ++j) D[i * n + j] = 0.0;
    const double drag = m.drag_ratio * m.rotor_spin[i] * m.rotor_axis[i];
    for (int b = m.rotor_body[i]; b > 0; b = m.parent[b]) D[i * n + b - 1] = drag * m.axis_sign[b];
  }
}

/// Joint torques (n) from the joint moments and the rotor thrusts: axis component of the moment
/// minus the drag torque of the rotors on each joint's subtree (NaN thrusts give NaN torques), D
/// from drag_to_joint.
AERIALSWING_INLINE void joint_torques(const PlanarMultilink& m, const double* D,
                                      const double* joint_moment, const double* f, double* tau) {
  const int n = m.n_bodies - 1;
  for (int j = 0; j < n; ++j) tau[j] = m.axis_sign[j + 1] * joint_moment[j];
  for (int i = 0; i < m.n_rotors; ++i)
    for (int j = 0; j < n; ++j) tau[j] += f[i] * D[i * n + j];
}

// ---------------------------------------------------------------------------- one sample
/// Row k of an (K, width) array given by a pointer, a row stride and a column stride (elements);
/// row stride 0 broadcasts one row.
struct Strided {
  const double* data = nullptr;
  std::ptrdiff_t row = 0;
  std::ptrdiff_t col = 1;
  AERIALSWING_HD double at(std::size_t k, int c = 0) const {
    return data[static_cast<std::ptrdiff_t>(k) * row + c * col];
  }
};

/// Inputs of one trajectory piece (K samples). velocity does not enter the dynamics.
struct PieceInputs {
  Strided position, acceleration, jerk, snap;  // (K, 3)
  Strided yaw, yaw_rate, yaw_acceleration;     // (K,) or broadcast
  Strided q, q_dot, q_ddot;                    // (K, n)
};

/// Outputs, row-major and contiguous, row k at (first + k) * width.
struct Outputs {
  double* attitude = nullptr;              // (K, 3, 3)
  double* body_rate = nullptr;             // (K, 3)
  double* angular_acceleration = nullptr;  // (K, 3)
  double* total_thrust = nullptr;          // (K,)
  double* torque = nullptr;                // (K, 3)
  double* rotor_thrusts = nullptr;         // (K, N)
  double* joint_torques = nullptr;         // (K, n)
  double* allocation_condition = nullptr;  // (K,)
  double* base_position = nullptr;         // (K, 3) p_cog - R G
};

/// Whole-body inverse dynamics of sample k of `in` into row `row` of `out`.
AERIALSWING_INLINE void inverse_dynamics_sample(const PlanarMultilink& m, double mass,
                                                double gravity, const PieceInputs& in,
                                                std::size_t k, const Outputs& out,
                                                std::size_t row, SampleCache& cache) {
  const int n = m.n_bodies - 1, N = m.n_rotors;
  double a[3], j[3], s[3], q[kMaxBodies], qd[kMaxBodies], qdd[kMaxBodies];
  for (int c = 0; c < 3; ++c) {
    a[c] = in.acceleration.at(k, c);
    j[c] = in.jerk.at(k, c);
    s[c] = in.snap.at(k, c);
  }
  for (int c = 0; c < n; ++c) {
    q[c] = in.q.at(k, c);
    qd[c] = in.q_dot.at(k, c);
    qdd[c] = in.q_ddot.at(k, c);
  }
  double* R = out.attitude + 9 * row;
  double* w = out.body_rate + 3 * row;
  double* wd = out.angular_acceleration + 3 * row;
  double* torque = out.torque + 3 * row;
  double* f = out.rotor_thrusts + static_cast<std::size_t>(N) * row;
  double thrust;
  const double yaw = in.yaw.at(k);
  if (!cache.yaw_valid || cache.yaw != yaw) {
    cache.yaw_valid = true;
    cache.yaw = yaw;
    cache.cy = std::cos(yaw);
    cache.sy = std::sin(yaw);
  }
  flatness_cs(mass, gravity, a, j, s, cache.cy, cache.sy, in.yaw_rate.at(k),
              in.yaw_acceleration.at(k), R, w, wd, &thrust);
  out.total_thrust[row] = thrust;
  double G[3], hub[2 * kMaxRotors], moment[kMaxBodies];
  bool hubs_unchanged = false;
  planar_dynamics(m, q, qd, qdd, w, wd, torque, G, hub, moment, cache, &hubs_unchanged);
  out.allocation_condition[row] = allocate(m, hub, G, thrust, torque, f, cache, hubs_unchanged);
  if (!cache.drag_valid) {
    drag_to_joint(m, cache.drag);
    cache.drag_valid = true;
  }
  joint_torques(m, cache.drag, moment, f, out.joint_torques + static_cast<std::size_t>(n) * row);
  double* pb = out.base_position + 3 * row;
  for (int r = 0; r < 3; ++r)
    pb[r] = in.position.at(k, r) - (R[3 * r] * G[0] + R[3 * r + 1] * G[1] + R[3 * r + 2] * G[2]);
}

// ---------------------------------------------------------------------------- 4. the check
/// max over rotors and sample triples of h^2 |f''| / 8 estimated from second differences (uniform
/// grid: |f_{k+1} - 2 f_k + f_{k-1}|; otherwise the second divided difference times the larger
/// neighbouring step squared), over triples whose three rows are all finite; 0 for K < 3.
AERIALSWING_INLINE double sampling_error(const double* t, std::size_t K, const double* f, int N) {
  if (K < 3) return 0.0;
  double dmin = t[1] - t[0], dmax = dmin;
  for (std::size_t k = 1; k + 1 < K; ++k) {
    const double d = t[k + 1] - t[k];
    dmin = d < dmin ? d : dmin;
    dmax = d > dmax ? d : dmax;
  }
  const bool uniform = dmax - dmin <= 1e-9 * dmax;
  auto row_finite = [f, N](std::size_t k) {
    bool ok = true;
    for (int i = 0; i < N; ++i) ok &= std::isfinite(f[k * N + i]);
    return ok;
  };
  double err = 0.0;
  bool good0 = row_finite(0), good1 = row_finite(1);  // rolling: each row tested once
  for (std::size_t k = 1; k + 1 < K; ++k) {
    const double *f0 = f + (k - 1) * N, *f1 = f + k * N, *f2 = f + (k + 1) * N;
    const bool good2 = row_finite(k + 1);
    const bool good = good0 && good1 && good2;
    good0 = good1;
    good1 = good2;
    if (!good) continue;
    const double h1 = t[k] - t[k - 1], h2 = t[k + 1] - t[k];
    const double hm = h1 > h2 ? h1 : h2;
    for (int i = 0; i < N; ++i) {
      const double e = uniform ? std::fabs(f2[i] - 2.0 * f1[i] + f0[i])
                               : std::fabs(2.0 * ((f2[i] - f1[i]) / h2 - (f1[i] - f0[i]) / h1) /
                                           (h1 + h2)) * (hm * hm);
      err = e > err ? e : err;
    }
  }
  return err / 8.0;
}

struct CheckResult {
  int reason = kOk;
  std::int64_t index = -1;  // first binding sample, -1 if feasible
  double sampling_error = 0.0;
};

/// The limit check of sample k of computed inverse dynamics (rows of the Outputs-layout arrays,
/// q/q_dot views) with sampling error `err`: the first of Reason's order that binds there, kOk if
/// none. With err = 0 a non-kOk answer holds for every err >= 0 (only the rotor limits depend on
/// err, and they only tighten): the sample fails whatever the piece's sampling error.
AERIALSWING_INLINE int sample_reason(const Limits& lim, std::size_t k, const Strided& q,
                                     const Strided& qd, const double* total_thrust,
                                     const double* attitude, const double* torque, const double* f,
                                     const double* tau, const double* cond, double margin,
                                     double err) {
  const int N = lim.n_rotors, n = lim.n_joints;
  const double tol = 1e-9;
  bool finite_state = std::isfinite(total_thrust[k]);
  for (int c = 0; c < 9; ++c) finite_state = finite_state && std::isfinite(attitude[9 * k + c]);
  for (int c = 0; c < 3; ++c) finite_state = finite_state && std::isfinite(torque[3 * k + c]);
  const double* fk = f + k * N;
  const double* tk = tau + k * n;
  bool good = true, good_tau = true;
  for (int i = 0; i < N; ++i) good = good && std::isfinite(fk[i]);
  for (int i = 0; i < n; ++i) good_tau = good_tau && std::isfinite(tk[i]);
  const bool singular = finite_state && cond[k] < lim.singular_tolerance;
  if (!finite_state || (!singular && !(good && good_tau))) return kNonFinite;
  if (singular) return kSingularAllocation;
  bool angle = false, velocity = false, low = false, high = false, torque_hit = false;
  for (int i = 0; i < n; ++i) {
    const double qi = q.at(k, i), qdi = qd.at(k, i);
    angle = angle || qi < lim.position_min[i] - tol || qi > lim.position_max[i] + tol;
    velocity = velocity || std::fabs(qdi) > lim.velocity_max[i] + tol;
    torque_hit = torque_hit || std::fabs(tk[i]) > lim.torque_max[i];
  }
  for (int i = 0; i < N; ++i) {
    low = low || fk[i] < lim.thrust_min[i] + margin + err;
    high = high || fk[i] > lim.thrust_max[i] - margin - err;
  }
  return angle ? kJointAngle
         : velocity ? kJointVelocity
         : low ? kRotorLow
         : high ? kRotorHigh
         : torque_hit ? kJointTorque
                      : kOk;
}

/// The limit check of K computed samples (rows of the Outputs-layout arrays, q/q_dot views).
/// Rotor limits thrust_min + margin + e <= f <= thrust_max - margin - e with e the sampling error;
/// joint angles and velocities with a 1e-9 tolerance; the earliest binding sample, and at one
/// sample the order of Reason (sample_reason).
AERIALSWING_INLINE CheckResult evaluate(const Limits& lim, std::size_t K, const double* t,
                                        const Strided& q, const Strided& qd,
                                        const double* total_thrust, const double* attitude,
                                        const double* torque, const double* f, const double* tau,
                                        const double* cond, double margin) {
  CheckResult res;
  res.sampling_error = sampling_error(t, K, f, lim.n_rotors);
  const double err = res.sampling_error;
  for (std::size_t k = 0; k < K; ++k) {
    const int reason = sample_reason(lim, k, q, qd, total_thrust, attitude, torque, f, tau, cond,
                                     margin, err);
    if (reason != kOk) {
      res.reason = reason;
      res.index = static_cast<std::int64_t>(k);
      return res;
    }
  }
  return res;
}

// ---------------------------------------------------------------------------- batch (host)
/// Inverse dynamics of samples [0, K) of one piece into rows [first, first + K) of out.
inline void inverse_dynamics_piece(const PlanarMultilink& m, double mass, double gravity,
                                   const PieceInputs& in, std::size_t K, const Outputs& out,
                                   std::size_t first, int threads) {
  auto body = [&](std::size_t b, std::size_t e) {
    SampleCache cache;
    for (std::size_t k = b; k < e; ++k)
      inverse_dynamics_sample(m, mass, gravity, in, k, out, first + k, cache);
  };
  if (threads == 1 || K < 2048) {  // one worker anyway (parallel_for's min chunk): skip its set-up
    body(0, K);
    return;
  }
  parallel_for(K, threads, body);
}

}  // namespace wholebody
}  // namespace aerialswing
