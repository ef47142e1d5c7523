// aerialswing core: the per-sample arithmetic of the planner's verification of one candidate
// (planning/selection.py, ``_verify``): the racket joint's piecewise polynomial, the sampled
// racket–ball test of the approach, and the CoG and joint samples of the whole-body check's
// pieces. Per plan these are a few hundred samples; in numpy each was a few dozen small array
// operations whose per-call overhead, not the arithmetic, was the cost.
//
// Racket joint (``JointPiecewise``, planning/swing_joint.py's ``JointTrajectory``): segments i
// with q(t) = Σ_k c_ik (t − start_i)^k on [start_i, end_i]; a time takes the last segment that
// starts at or before it (the first one before the first start), its local time is clipped to the
// segment, and outside the segment the rates are 0 (hold).
//
// Racket–ball test (``racket_clear_of_ball``): before the hit the racket may come near the ball
// only with its face, from behind the ball. Every `dt` on [0, T) (numpy's arange: t_i = i·dt,
// ⌈T/dt⌉ samples) the ball is taken into the racket's own frame — the base frame turned back by
// the racket angle δ about the racket joint —, where the racket's axis segment, sweet spot and
// face normal are constants:  w = Rz(−δ)·(Rᵀ(ball − p) + cog_b(δ) − joint), with R the attitude
// of the CoG acceleration at the fixed yaw ψ (flatness: in the yaw frame, with m = a − g,
// b₁ = (m_z, 0, −m_x)/h, b₂ = (−m_x m_y, h², −m_z m_y)/(f h), n = m/f, h = ‖(m_x, m_z)‖, f = ‖m‖)
// and cog_b(δ) − joint = Rz(δ)·(cog_ref − k − joint) + k (the CoG turns with the racket about the
// joint: ``RacketBallParams::cog``, ``k``). Where the ball is within (ball radius + head radius)
// of the segment {along·d, along ∈ [0, length]} it must lie in front of the face, w·n > front.
// Only where the CoG is within reach of the ball is the racket evaluated (‖ball − p‖² < close).
//
// Time grids (``time_grid``): the uniform grid k·step, k = 0 … steps − 1 (the last point exactly
// `end`), merged with extra points strictly inside (0, end); a point within 1e-9 of the one before
// it is dropped, never an end (the point before the end goes instead, with its exact repeats).
//
// Pieces (``sample_piece``): the CoG state (position … snap) of a minimum-jerk primitive at the
// local times clamp(t − offset, 0, T) (primitive.hpp's ``sample``), and the racket joint's angle,
// rate and acceleration at t.
//
// Racket swing timing (``swing_layout``, ``swing_speed_fitting``; planning/swing_joint.py): for an
// unsigned hit speed ω, the jerk-limited ramp rest → ω (peak acceleration a_p = min(a_max, √(ωJ)),
// ramp τ_j = a_p/J, plateau max(ω/a_p − τ_j, 0), swing time τ_s = 2τ_j + plateau), the swept angle
// ωτ_s/2, and the time the swing needs: τ_s plus the shortest rest-to-rest quintic backswing from
// q0 to hit angle − direction·swept, max(c_v|Δ|/v_max, √(c_a|Δ|/a_max), (c_j|Δ|/J)^(1/3)) with the
// quintic's peak constants c. The largest speed that fits a hit time is found by bisection
// (needed(ω) ≤ T holds below it and fails above it within the bracket).
//
// Census (``status_census``): the certified check's status codes counted (as bytes: −1, the
// planner's "unchecked", is 255) over the candidates whose face normal passed, and the indices of
// the feasible ones among them, in one pass over the candidates.
//
// Whole-body verification (``verify_whole_body``): the planner's decision over the final hover,
// the approach and the recovery tries (selection.py's ``_verify``), computing only what decides
// it. Its rule: with the hover feasible, the first recovery try that passes is taken and the
// approach decides (its reason if it fails); no try passes: the last try's reason; with the hover
// infeasible nothing is taken and the last try decides ("hover_" + the hover's reason if it
// passes, else its own). So a try before the last matters only through pass/fail: its samples are
// computed one by one and it is dropped at the first that fails for any sampling error
// (``wholebody::sample_reason`` with err = 0); the last try, the approach and the hover are checked
// in full (``wholebody::evaluate``). Every piece's samples come from ``sample_piece`` and its
// inverse dynamics from a fresh ``SampleCache``, the values of the separate pieces' checks.
//
// Kernels are AERIALSWING_HD: no allocation, no exceptions; the caller owns every buffer.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "config.hpp"
#include "primitive.hpp"
#include "wholebody.hpp"

namespace aerialswing {

/// One joint's piecewise polynomial: `count` segments, `width` coefficients each (row-major
/// (count, width), zero-padded), ascending starts.
struct JointPiecewise {
  const double* starts;
  const double* ends;
  const double* coefficients;
  int count;
  int width;
};

/// Angle, rate and acceleration of the joint at time t (see the file comment).
AERIALSWING_INLINE void joint_state(const JointPiecewise& j, double t, double& q, double& qd,
                                    double& qdd) {
  int i = j.count - 1;
  while (i > 0 && !(j.starts[i] <= t)) --i;  // the last segment that starts at or before t
  const double lo = j.starts[i], hi = j.ends[i];
  const double tau = (t < lo ? lo : (t > hi ? hi : t)) - lo;
  const double* c = j.coefficients + static_cast<std::size_t>(i) * j.width;
  double a = 0.0, b = 0.0, d = 0.0;  // Horner for q, q̇, q̈ together
  for (int k = j.width - 1; k >= 0; --k) {
    d = d * tau + 2.0 * b;
    b = b * tau + a;
    a = a * tau + c[k];
  }
  const bool moving = !(t > hi || t < lo);
  q = a;
  qd = moving ? b : 0.0;
  qdd = moving ? d : 0.0;
}

/// The joint's angle alone at time t.
AERIALSWING_INLINE double joint_angle(const JointPiecewise& j, double t) {
  int i = j.count - 1;
  while (i > 0 && !(j.starts[i] <= t)) --i;
  const double lo = j.starts[i], hi = j.ends[i];
  const double tau = (t < lo ? lo : (t > hi ? hi : t)) - lo;
  const double* c = j.coefficients + static_cast<std::size_t>(i) * j.width;
  double a = 0.0;
  for (int k = j.width - 1; k >= 0; --k) a = a * tau + c[k];
  return a;
}

/// The constants of the racket–ball test (racket frame; see the file comment).
struct RacketBallParams {
  double ball[3], gravity[3];
  double cos_yaw, sin_yaw;  // the fixed yaw ψ
  double close;             // (reach + ball radius + head radius)²: CoG near enough to test
  double near;              // (ball radius + head radius)²
  double cog[3];            // cog_ref − k − joint (racket frame at the reference angle)
  double k[3];              // the CoG's pivot offset (``RobotGeometry.cog_k``)
  double q_ref;             // the reference racket angle
  double axis[3];           // unit racket axis d from the joint
  double length;            // racket axis length
  double normal[3];         // face normal (signed by the pose's face)
  double front;             // (sweet spot − joint)·normal
  double dt;                // sampling step
};

/// Whether the racket stays clear of the ball before the hit of `approach` (the test of the file
/// comment, sampled every `dt` on [0, T)); NaN samples count as clear.
AERIALSWING_HD inline bool racket_clear_of_ball(const RacketBallParams& k, const Primitive& approach,
                                                const JointPiecewise& racket) {
  const double T = approach.duration;
  const double steps = std::ceil(T / k.dt);
  const long n = steps > 0.0 ? static_cast<long>(steps) : 0;
  const double c = k.cos_yaw, s = k.sin_yaw;
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * k.dt;
    const State x = sample(approach, t);
    // ball − p and a − g in the yaw frame (row vector times Rz(ψ))
    const double bx = k.ball[0] - x.position[0], by = k.ball[1] - x.position[1],
                 bz = k.ball[2] - x.position[2];
    const double gx = x.acceleration[0] - k.gravity[0], gy = x.acceleration[1] - k.gravity[1],
                 gz = x.acceleration[2] - k.gravity[2];
    const double ex = bx * c + by * s, ey = by * c - bx * s, ez = bz;
    if (!(ex * ex + ey * ey + ez * ez < k.close)) continue;
    const double mx = gx * c + gy * s, my = gy * c - gx * s, mz = gz;
    const double h2 = mx * mx + mz * mz;
    const double f2 = h2 + my * my;
    const double u = mx * ex + mz * ez;
    // Rᵀ(ball − p) + cog_b − joint at the reference angle's CoG offset
    const double px = (mz * ex - mx * ez) / std::sqrt(h2) + k.cog[0];
    const double py = (h2 * ey - my * u) / std::sqrt(f2 * h2) + k.cog[1];
    const double pz = (u + my * ey) / std::sqrt(f2) + k.cog[2];
    const double delta = joint_angle(racket, t) - k.q_ref;
    const double cd = std::cos(delta), sd = std::sin(delta);
    const double wx = cd * px + sd * py + k.k[0];
    const double wy = cd * py - sd * px + k.k[1];
    const double wz = pz + k.k[2];
    double along = wx * k.axis[0] + wy * k.axis[1] + wz * k.axis[2];
    along = along < 0.0 ? 0.0 : (along > k.length ? k.length : along);
    const double qx = wx - along * k.axis[0], qy = wy - along * k.axis[1],
                 qz = wz - along * k.axis[2];
    const bool near = qx * qx + qy * qy + qz * qz < k.near;
    const bool behind = wx * k.normal[0] + wy * k.normal[1] + wz * k.normal[2] <= k.front;
    if (near && behind) return false;
  }
  return true;
}

/// offset + the time grid of the file comment, into `out` (room for steps + n_extra points);
/// returns the number of points. `extra` is reordered in place (sorted).
AERIALSWING_HD inline std::size_t time_grid(double end, std::size_t steps, double step, double* extra,
                                            std::size_t n_extra, double offset, double* out) {
  // the extra points inside (0, end), sorted (insertion sort: a dozen points)
  std::size_t m = 0;
  for (std::size_t i = 0; i < n_extra; ++i)
    if (0.0 < extra[i] && extra[i] < end) extra[m++] = extra[i];
  for (std::size_t i = 1; i < m; ++i) {
    const double x = extra[i];
    std::size_t j = i;
    for (; j > 0 && extra[j - 1] > x; --j) extra[j] = extra[j - 1];
    extra[j] = x;
  }
  // merge with the grid (ties: the grid point first; equal values either way)
  std::size_t n = 0, e = 0;
  for (std::size_t k = 0; k < steps; ++k) {
    const double g = k + 1 == steps ? end : static_cast<double>(k) * step;
    while (e < m && extra[e] < g) out[n++] = extra[e++];
    out[n++] = g;
  }
  while (e < m) out[n++] = extra[e++];
  // drop near-repeats: keep[0], keep[i] = t_i − t_{i−1} > 1e-9, keep[last]; if the last two are
  // within 1e-9, every copy of the one before the end goes
  const bool tail = n > 2 && out[n - 1] - out[n - 2] <= 1e-9;
  const double before_end = n >= 2 ? out[n - 2] : 0.0;
  std::size_t kept = 0;
  double previous = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = out[i];
    const bool last = i + 1 == n;
    bool keep = i == 0 || last || t - previous > 1e-9;
    if (tail && !last && t == before_end) keep = false;
    previous = t;
    if (keep) out[kept++] = offset + t;
  }
  return kept;
}

/// The racket joint's limits and the unit quintic's peak constants (velocity, acceleration, jerk).
struct SwingLimits {
  double velocity, acceleration, jerk;
  double peak_velocity, peak_acceleration, peak_jerk;
};

/// Swept angle and time needed of the swing at unsigned hit speed `speed` (file comment), in
/// the order of operations of swing_joint.py's scalar code.
AERIALSWING_INLINE void swing_layout(double speed, double q0, double hit_angle, double direction,
                                     const SwingLimits& l, double& swept, double& needed) {
  const double root = std::sqrt(speed * l.jerk);
  const double peak = root < l.acceleration ? root : l.acceleration;  // Python's min(a, b)
  const double ramp = peak / l.jerk;
  double plateau = 0.0;
  if (peak > 0.0) {
    const double x = speed / peak - ramp;
    plateau = 0.0 > x ? 0.0 : x;                                       // Python's max(x, 0.0)
  }
  const double swing_time = 2.0 * ramp + plateau;
  swept = 0.5 * speed * swing_time;
  const double delta = std::fabs(hit_angle - direction * swept - q0);
  double back = l.peak_velocity * delta / l.velocity;                 // Python's max(a, b, c)
  const double by_acceleration = std::sqrt(l.peak_acceleration * delta / l.acceleration);
  if (by_acceleration > back) back = by_acceleration;
  const double by_jerk = std::pow(l.peak_jerk * delta / l.jerk, 1.0 / 3.0);
  if (by_jerk > back) back = by_jerk;
  needed = back + swing_time;
}

/// The largest speed in [low, high] whose swing fits in `hit_time` (needed ≤ hit_time), by
/// `iterations` halvings of the bracket; the last speed known to fit.
AERIALSWING_INLINE double swing_speed_fitting(double low, double high, int iterations, double q0,
                                              double hit_angle, double direction,
                                              const SwingLimits& l, double hit_time) {
  for (int k = 0; k < iterations; ++k) {
    const double mid = 0.5 * (low + high);
    double swept, needed;
    swing_layout(mid, q0, hit_angle, direction, l, swept, needed);
    if (needed <= hit_time)
      low = mid;
    else
      high = mid;
  }
  return low;
}

/// Counts of the status codes (`counts`: 256 entries, by code as a byte) over the candidates
/// with ok[i], and the indices of those with status `feasible` into `index`; returns how many.
AERIALSWING_HD inline std::size_t status_census(const std::int8_t* status, const bool* ok, std::size_t n,
                                                std::int8_t feasible, std::int64_t* counts,
                                                std::int64_t* index) {
  for (int c = 0; c < 256; ++c) counts[c] = 0;
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    ++counts[static_cast<std::uint8_t>(status[i])];
    if (status[i] == feasible) index[m++] = static_cast<std::int64_t>(i);
  }
  return m;
}

/// The samples of one piece into `out`, one row of 15 + 3·n_joints per time: the CoG state of `p`
/// at the local time clamp(times[i] − offset, 0, T) (position, velocity, acceleration, jerk,
/// snap), then the joint angles, rates and accelerations (n_joints each): every joint at rest at
/// `rest` except joint `joint`, the racket, at its angle, rate and acceleration at times[i].
AERIALSWING_HD inline void sample_piece(const Primitive& p, double offset, const JointPiecewise& racket,
                                        const double* rest, int n_joints, int joint,
                                        const double* times, std::size_t count, double* out) {
  const double T = p.duration;
  const std::size_t width = 15 + 3 * static_cast<std::size_t>(n_joints);
  for (std::size_t i = 0; i < count; ++i) {
    double local = times[i] - offset;
    local = local < 0.0 ? 0.0 : local;  // max then min, as ``Polynomial.evaluate`` clips
    local = local > T ? T : local;
    const State x = sample(p, local);
    double* row = out + width * i;
    for (int k = 0; k < 3; ++k) {
      row[k] = x.position[k];
      row[3 + k] = x.velocity[k];
      row[6 + k] = x.acceleration[k];
      row[9 + k] = x.jerk[k];
      row[12 + k] = x.snap[k];
    }
    double *q = row + 15, *q_dot = q + n_joints, *q_ddot = q_dot + n_joints;
    for (int k = 0; k < n_joints; ++k) {
      q[k] = rest[k];
      q_dot[k] = 0.0;
      q_ddot[k] = 0.0;
    }
    joint_state(racket, times[i], q[joint], q_dot[joint], q_ddot[joint]);
  }
}

/// What verify_whole_body needs besides the pieces: the robot (planar description, limits, mass,
/// gravity), the racket's piecewise polynomial, the joints' rest angles and the racket joint.
struct WholeBodyVerify {
  const wholebody::PlanarMultilink* model;
  const wholebody::Limits* limits;
  double mass, gravity, yaw, margin;
  JointPiecewise racket;
  const double* rest;  // (n) joint angles of the still joints
  int joint;           // the racket joint
};

/// Caller-owned buffers for one piece of at most `capacity` samples (n joints, N rotors): its
/// samples (capacity, 15 + 3n) and the inverse-dynamics outputs except the rotor thrusts (the
/// caller's destination rows).
struct WholeBodyScratch {
  double* samples;               // (capacity, 15 + 3n)
  double* attitude;              // (capacity, 9)
  double* body_rate;             // (capacity, 3)
  double* angular_acceleration;  // (capacity, 3)
  double* total_thrust;          // (capacity)
  double* torque;                // (capacity, 3)
  double* joint_torques;         // (capacity, n)
  double* allocation_condition;  // (capacity)
  double* base_position;         // (capacity, 3)
};

/// One piece: the samples of `p` (local time clamp(t − offset, 0, T)) at `times` (K), their
/// inverse dynamics (rotor thrusts into f (K, N)) and limit check. With `fail_fast`, stops at the
/// first sample that fails for any sampling error and returns its reason (the piece fails);
/// otherwise the full check's reason (wholebody::evaluate). `samples` (K, 15 + 3n) given: the
/// rows are taken from there instead (the hover: a state that is no primitive's sample).
AERIALSWING_INLINE int verify_piece(const WholeBodyVerify& v, const WholeBodyScratch& s,
                                    const Primitive& p, double offset, const double* times,
                                    std::size_t K, double* f, bool fail_fast,
                                    const double* samples = nullptr) {
  const int n = v.limits->n_joints;
  const std::ptrdiff_t width = 15 + 3 * n;
  const double* rows = samples != nullptr ? samples : s.samples;
  wholebody::PieceInputs in;
  in.position = wholebody::Strided{rows, width, 1};
  in.acceleration = wholebody::Strided{rows + 6, width, 1};
  in.jerk = wholebody::Strided{rows + 9, width, 1};
  in.snap = wholebody::Strided{rows + 12, width, 1};
  const double zero = 0.0;
  in.yaw = wholebody::Strided{&v.yaw, 0, 1};
  in.yaw_rate = in.yaw_acceleration = wholebody::Strided{&zero, 0, 1};
  in.q = wholebody::Strided{rows + 15, width, 1};
  in.q_dot = wholebody::Strided{rows + 15 + n, width, 1};
  in.q_ddot = wholebody::Strided{rows + 15 + 2 * n, width, 1};
  wholebody::Outputs out;
  out.attitude = s.attitude;
  out.body_rate = s.body_rate;
  out.angular_acceleration = s.angular_acceleration;
  out.total_thrust = s.total_thrust;
  out.torque = s.torque;
  out.rotor_thrusts = f;
  out.joint_torques = s.joint_torques;
  out.allocation_condition = s.allocation_condition;
  out.base_position = s.base_position;
  wholebody::SampleCache cache;
  for (std::size_t k = 0; k < K; ++k) {
    if (samples == nullptr)
      sample_piece(p, offset, v.racket, v.rest, n, v.joint, times + k, 1, s.samples + width * k);
    wholebody::inverse_dynamics_sample(*v.model, v.mass, v.gravity, in, k, out, k, cache);
    if (fail_fast) {
      const int reason = wholebody::sample_reason(*v.limits, k, in.q, in.q_dot, s.total_thrust,
                                                  s.attitude, s.torque, f, s.joint_torques,
                                                  s.allocation_condition, v.margin, 0.0);
      if (reason != wholebody::kOk) return reason;
    }
  }
  return wholebody::evaluate(*v.limits, K, times, in.q, in.q_dot, s.total_thrust, s.attitude,
                             s.torque, f, s.joint_torques, s.allocation_condition, v.margin)
      .reason;
}

/// Outcome of verify_whole_body.
struct WholeBodyVerdict {
  int chosen = -1;     // the recovery try taken (feasible plan), -1 if none
  int reason = 0;      // wholebody::Reason of the piece that decided (kOk when chosen >= 0)
  bool hover = false;  // the reason is the hover's ("hover_" + reason)
};

/// The decision of the file comment. Pieces: the approach (`approach`, at `approach_times`,
/// Ka samples), the recovery tries r (`tries[r]` at local times t − `try_offsets[r]`, at their
/// runs of `try_lengths` in `try_times`), the hover (one sample `hover_sample` (15 + 3n) at
/// `hover_time`). Rotor thrusts: the approach's into rows [0, Ka) of `thrusts`, the taken try's
/// after them, the hover's into `hover_thrusts` (N); scratch for the longest piece.
AERIALSWING_INLINE WholeBodyVerdict verify_whole_body(
    const WholeBodyVerify& v, const WholeBodyScratch& s, const Primitive& approach,
    const double* approach_times, std::size_t Ka, const Primitive* tries,
    const double* try_offsets, const double* try_times, const std::int64_t* try_lengths, int n_tries,
    const double* hover_sample, double hover_time, double* thrusts, double* hover_thrusts) {
  const int N = v.limits->n_rotors;
  WholeBodyVerdict verdict;
  const int hover = verify_piece(v, s, approach, 0.0, &hover_time, 1, hover_thrusts, false,
                                 hover_sample);
  double* recovery_thrusts = thrusts + Ka * static_cast<std::size_t>(N);
  const double* t = try_times;
  for (int r = 0; r < n_tries; ++r) {
    const std::size_t K = static_cast<std::size_t>(try_lengths[r]);
    const bool last = r + 1 == n_tries;
    if (hover != wholebody::kOk && !last) {  // only the last try can decide
      t += K;
      continue;
    }
    const int reason = verify_piece(v, s, tries[r], try_offsets[r], t, K, recovery_thrusts, !last);
    t += K;
    if (reason != wholebody::kOk) {
      verdict.reason = reason;
      continue;
    }
    if (hover != wholebody::kOk) {
      verdict.reason = hover;
      verdict.hover = true;
      return verdict;
    }
    verdict.reason = verify_piece(v, s, approach, 0.0, approach_times, Ka, thrusts, false);
    if (verdict.reason == wholebody::kOk) verdict.chosen = r;
    return verdict;
  }
  return verdict;
}

}  // namespace aerialswing
