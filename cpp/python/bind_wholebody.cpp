// nanobind bindings of the whole-body kernels (aerialswing/wholebody.hpp).
//
// WholeBodyModel holds one robot's planar-multilink description and limits (built once per model
// by aerialswing.robot.wholebody and cached on the model). wholebody_pieces evaluates a list of
// trajectory pieces, laid out as the Python API's tuples, in one call: it validates every piece
// (ValueError naming the piece and the argument), takes the pointers with the GIL held, releases
// it for the computation and returns one (reason, index, time, sampling_error) per piece.
// CandidateVerifier is the planner's own path (aerialswing/verify.hpp, ``verify_candidate``):
// built once per plan setup, its ``verify`` takes one candidate after its racket swing and does
// the racket–ball test, the recovery batch and tries, the grids and the whole-body decision in
// one call (only the pieces that decide computed), returning Python lists (what the plan
// stores). CertifiedLimits and recovery_batch are the planner's recovery batch (the primitives
// from the hit state to hover, certified under the recovery limits with the near-floor second
// chance) alone: batch.hpp's solve_batch and check_batch on the views the Python Batch would
// pass them (here, not in bind_planning.cpp, so that they are compiled with the same flags as
// bindings.cpp's solve and check); the reference path and the tests use it. Both work on one
// verified candidate (a few hundred samples, a dozen primitives): no `threads` (a thread start
// costs more than the work), the GIL released all the same.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <aerialswing/batch.hpp>
#include <aerialswing/verify.hpp>
#include <aerialswing/wholebody.hpp>

#include "binding_args.hpp"

namespace nb = nanobind;
using namespace aerialswing;
namespace wb = aerialswing::wholebody;

namespace {

using binding::In1;
using binding::In2;
using binding::Out1;
using binding::Out2;
using binding::Out3;
using InI = binding::Array<const std::int64_t, 1>;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

/// One robot: limits always, the planar description when the model has one (n_bodies > 0).
struct WholeBodyModel {
  double mass = 0.0, gravity = 0.0;
  std::vector<double> thrust_min, thrust_max, position_min, position_max, velocity_max, torque_max;
  std::vector<int> parent, rotor_body;
  std::vector<double> alpha, offset, axis_sign, body_mass, lever, inertia, rotor_hub, rotor_axis,
      rotor_spin;
  double drag_ratio = 0.0, allocation_length = 1.0, singular_tolerance = 0.05;

  int n_rotors() const { return static_cast<int>(thrust_min.size()); }
  int n_joints() const { return static_cast<int>(position_min.size()); }
  bool planar() const { return !parent.empty(); }

  wb::PlanarMultilink view() const {
    wb::PlanarMultilink m;
    m.n_bodies = static_cast<int>(parent.size());
    m.n_rotors = n_rotors();
    m.parent = parent.data();
    m.alpha = alpha.data();
    m.offset = offset.data();
    m.axis_sign = axis_sign.data();
    m.body_mass = body_mass.data();
    m.lever = lever.data();
    m.inertia = inertia.data();
    m.rotor_body = rotor_body.data();
    m.rotor_hub = rotor_hub.data();
    m.rotor_axis = rotor_axis.data();
    m.rotor_spin = rotor_spin.data();
    m.drag_ratio = drag_ratio;
    m.allocation_length = allocation_length;
    m.singular_tolerance = singular_tolerance;
    return m;
  }

  wb::Limits limits() const {
    wb::Limits l;
    l.n_rotors = n_rotors();
    l.n_joints = n_joints();
    l.thrust_min = thrust_min.data();
    l.thrust_max = thrust_max.data();
    l.position_min = position_min.data();
    l.position_max = position_max.data();
    l.velocity_max = velocity_max.data();
    l.torque_max = torque_max.data();
    l.singular_tolerance = singular_tolerance;
    return l;
  }
};

std::vector<double> vec(const In1& a, std::size_t n, const char* name, bool allow_inf = false) {
  if (a.shape(0) != n)
    fail(std::string(name) + ": expected shape (" + std::to_string(n) + ",), got (" +
         std::to_string(a.shape(0)) + ",)");
  std::vector<double> v(a.data(), a.data() + n);
  for (double x : v)
    if (std::isnan(x) || (!allow_inf && !std::isfinite(x)))
      fail(std::string(name) + (allow_inf ? ": contains NaN" : ": contains NaN or inf"));
  return v;
}

std::vector<double> rows(const In2& a, std::size_t n, std::size_t width, const char* name) {
  if (a.shape(0) != n || a.shape(1) != width)
    fail(std::string(name) + ": expected shape (" + std::to_string(n) + ", " +
         std::to_string(width) + ")");
  std::vector<double> v(a.data(), a.data() + n * width);
  for (double x : v)
    if (!std::isfinite(x)) fail(std::string(name) + ": contains NaN or inf");
  return v;
}

void make_model(WholeBodyModel* self, double mass, double gravity, In1 thrust_min,
                           In1 thrust_max, In1 position_min, In1 position_max, In1 velocity_max,
                           In1 torque_max, double singular_tolerance, double drag_ratio,
                           double allocation_length, In1 rotor_spin, InI parent, In1 alpha,
                           In2 offset, In1 axis_sign, In1 body_mass, In2 lever, In2 inertia,
                           InI rotor_body, In2 rotor_hub, In1 rotor_axis) {
  WholeBodyModel m;
  if (!(std::isfinite(mass) && mass > 0)) fail("mass: expected a positive number, got " + std::to_string(mass));
  if (!std::isfinite(gravity)) fail("gravity: expected a finite number");
  if (!(singular_tolerance >= 0 && std::isfinite(singular_tolerance)))
    fail("singular_tolerance: expected a finite number >= 0");
  if (!(std::isfinite(drag_ratio) && drag_ratio >= 0)) fail("drag_ratio: expected a finite number >= 0");
  if (!(std::isfinite(allocation_length) && allocation_length > 0))
    fail("allocation_length: expected a positive number");
  m.mass = mass;
  m.gravity = gravity;
  m.singular_tolerance = singular_tolerance;
  m.drag_ratio = drag_ratio;
  m.allocation_length = allocation_length;
  const std::size_t N = thrust_min.shape(0), n = position_min.shape(0);
  if (N < 1 || N > static_cast<std::size_t>(wb::kMaxRotors))
    fail("thrust_min: expected 1 to " + std::to_string(wb::kMaxRotors) + " rotors, got " + std::to_string(N));
  if (n + 1 > static_cast<std::size_t>(wb::kMaxBodies))
    fail("position_min: at most " + std::to_string(wb::kMaxBodies - 1) + " joints, got " + std::to_string(n));
  m.thrust_min = vec(thrust_min, N, "thrust_min", true);
  m.thrust_max = vec(thrust_max, N, "thrust_max", true);
  m.position_min = vec(position_min, n, "position_min", true);
  m.position_max = vec(position_max, n, "position_max", true);
  m.velocity_max = vec(velocity_max, n, "velocity_max", true);
  m.torque_max = vec(torque_max, n, "torque_max", true);
  m.rotor_spin = vec(rotor_spin, N, "rotor_spin");
  const std::size_t nb = parent.shape(0);
  if (nb > 0) {  // planar description
    if (nb != n + 1) fail("parent: expected " + std::to_string(n + 1) + " bodies (base + joints), got " + std::to_string(nb));
    for (std::size_t b = 0; b < nb; ++b) {
      const std::int64_t p = parent.data()[b];
      if (b == 0 ? p != -1 : (p < 0 || p >= static_cast<std::int64_t>(b)))
        fail("parent: body " + std::to_string(b) + " has parent " + std::to_string(p) +
             " (expected -1 for the base, else an earlier body)");
      m.parent.push_back(static_cast<int>(p));
    }
    m.alpha = vec(alpha, nb, "alpha");
    m.offset = rows(offset, nb, 3, "offset");
    m.axis_sign = vec(axis_sign, nb, "axis_sign");
    m.body_mass = vec(body_mass, nb, "body_mass");
    m.lever = rows(lever, nb, 3, "lever");
    m.inertia = rows(inertia, nb, 9, "inertia");
    double total = 0.0;
    for (double x : m.body_mass) {
      if (x < 0) fail("body_mass: expected masses >= 0");
      total += x;
    }
    if (!(total > 0)) fail("body_mass: the bodies' total mass must be positive");
    if (rotor_body.shape(0) != N) fail("rotor_body: expected shape (" + std::to_string(N) + ",)");
    for (std::size_t i = 0; i < N; ++i) {
      const std::int64_t b = rotor_body.data()[i];
      if (b < 0 || b >= static_cast<std::int64_t>(nb))
        fail("rotor_body: rotor " + std::to_string(i) + " on body " + std::to_string(b) + ", not in [0, " + std::to_string(nb) + ")");
      m.rotor_body.push_back(static_cast<int>(b));
    }
    m.rotor_hub = rows(rotor_hub, N, 3, "rotor_hub");
    m.rotor_axis = vec(rotor_axis, N, "rotor_axis");
  }
  new (self) WholeBodyModel(std::move(m));
}

// ---------------------------------------------------------------------------- piece parsing
const char* const kItemNames[12] = {"times", "cog_position", "cog_velocity", "cog_acceleration",
                                    "cog_jerk", "cog_snap", "yaw", "q", "q_dot", "q_ddot",
                                    "yaw_rate", "yaw_acceleration"};

struct Piece {
  wb::PieceInputs in;
  std::size_t K = 0;
  std::vector<double> times;  // contiguous copy (only when checking)
};

/// A float64 array seen through the buffer protocol (held while the view lives). Cheaper per
/// argument than nanobind's ndarray caster (which goes through numpy's __dlpack__), and the
/// pieces pass a dozen arrays each.
class Buffer {
 public:
  Buffer(PyObject* obj, bool writable) {
    ok_ = PyObject_GetBuffer(obj, &view_, writable ? PyBUF_RECORDS : PyBUF_RECORDS_RO) == 0;
    if (!ok_) PyErr_Clear();
  }
  ~Buffer() {
    if (ok_) PyBuffer_Release(&view_);
  }
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  /// A float64 array (native byte order) whose strides are whole elements.
  bool is_double() const {
    if (!ok_ || view_.itemsize != 8 || view_.format == nullptr) return false;
    const char* f = view_.format;
    if (f[0] == '@' || f[0] == '=' || f[0] == '<') ++f;  // native little-endian hosts
    if (f[0] != 'd' || f[1] != '\0') return false;
    for (int d = 0; d < view_.ndim; ++d)
      if (view_.strides[d] % 8 != 0) return false;
    return true;
  }
  int ndim() const { return view_.ndim; }
  std::size_t shape(int d) const { return static_cast<std::size_t>(view_.shape[d]); }
  std::ptrdiff_t stride(int d) const { return view_.strides[d] / 8; }  // in elements
  double* data() const { return static_cast<double*>(view_.buf); }
  std::string shape_str() const {
    std::string s = "(";
    for (int d = 0; d < view_.ndim; ++d) {
      if (d) s += ", ";
      s += std::to_string(view_.shape[d]);
    }
    return s + (view_.ndim == 1 ? ",)" : ")");
  }

 private:
  Py_buffer view_{};
  bool ok_ = false;
};

/// A (K, width) float64 array (any strides) as a Strided view; NaN/inf rejected.
wb::Strided matrix(PyObject* obj, std::size_t K, std::size_t width, const std::string& where,
                   const char* name, std::deque<Buffer>& keep) {
  const Buffer& a = keep.emplace_back(obj, false);
  if (!a.is_double())
    fail(where + name + ": expected a float64 array of shape (K, " + std::to_string(width) + ")");
  if (a.ndim() != 2 || a.shape(0) != K || a.shape(1) != width)
    fail(where + name + ": expected shape (" + std::to_string(K) + ", " + std::to_string(width) +
         "), got shape " + a.shape_str());
  const wb::Strided s{a.data(), a.stride(0), a.stride(1)};
  bool ok = true;
  if (s.col == 1 && s.row == static_cast<std::ptrdiff_t>(width)) {  // contiguous: one flat pass
    const double* x = a.data();
    for (std::size_t i = 0; i < K * width; ++i) ok &= std::isfinite(x[i]);
  } else {
    ok = false;
  }
  if (!ok)
    for (std::size_t k = 0; k < K; ++k)
      for (std::size_t c = 0; c < width; ++c)
        if (!std::isfinite(s.at(k, static_cast<int>(c))))
          fail(where + name + ": contains NaN or inf (first bad sample " + std::to_string(k) + ")");
  return s;
}

/// A scalar (broadcast) or a (K,) float64 array.
wb::Strided series(PyObject* obj, std::size_t K, const std::string& where, const char* name,
                   std::deque<Buffer>& keep, std::deque<double>& scalars) {
  if (PyFloat_Check(obj)) {  // the common case first: a Python float
    const double x = PyFloat_AS_DOUBLE(obj);
    if (!std::isfinite(x)) fail(where + name + ": contains NaN or inf");
    scalars.push_back(x);  // a deque: earlier addresses stay valid
    return wb::Strided{&scalars.back(), 0, 1};
  }
  const Buffer& a = keep.emplace_back(obj, false);
  if (a.is_double() && a.ndim() == 1) {
    if (a.shape(0) != K)
      fail(where + name + ": expected a scalar or a float64 array of shape (" + std::to_string(K) +
           ",), got shape " + a.shape_str());
    const wb::Strided s{a.data(), a.stride(0), 1};
    for (std::size_t k = 0; k < K; ++k)
      if (!std::isfinite(s.at(k)))
        fail(where + name + ": contains NaN or inf (first bad sample " + std::to_string(k) + ")");
    return s;
  }
  double x;
  if (!nb::try_cast(nb::handle(obj), x, true))
    fail(where + name + ": expected a scalar or a float64 array of shape (K,)");
  if (!std::isfinite(x)) fail(where + name + ": contains NaN or inf");
  scalars.push_back(x);
  return wb::Strided{&scalars.back(), 0, 1};
}

/// A C-contiguous float64 output of the given shape.
double* output(PyObject* obj, std::initializer_list<std::size_t> shape, const char* name,
               std::deque<Buffer>& keep) {
  const Buffer& a = keep.emplace_back(obj, true);
  bool ok = a.is_double() && a.ndim() == static_cast<int>(shape.size());
  std::ptrdiff_t expect = 1;
  int d = static_cast<int>(shape.size()) - 1;
  for (auto it = shape.end(); ok && it != shape.begin(); --d) {
    --it;
    ok = a.shape(d) == *it && (a.shape(d) <= 1 || a.stride(d) == expect);
    expect *= static_cast<std::ptrdiff_t>(*it);
  }
  if (!ok) {
    std::string want = "(";
    for (auto it = shape.begin(); it != shape.end(); ++it)
      want += (it == shape.begin() ? "" : ", ") + std::to_string(*it);
    fail(std::string(name) + ": expected a writable C-contiguous float64 array of shape " + want +
         (shape.size() == 1 ? ",)" : ")"));
  }
  return a.data();
}

nb::object run_pieces(const WholeBodyModel& model, nb::handle pieces, std::size_t items, bool check,
                      double margin, nb::handle attitude, nb::handle body_rate,
                      nb::handle angular_acceleration, nb::handle total_thrust, nb::handle torque,
                      nb::handle rotor_thrusts, nb::handle joint_torques,
                      nb::handle allocation_condition, nb::handle base_position, int threads) {
  if (!model.planar()) fail("model: no planar-multilink description (use method='pinocchio')");
  if (items != 10 && items != 12) fail("items: expected 10 or 12");
  if (check && !(std::isfinite(margin) && margin >= 0))
    fail("thrust_margin: expected a finite number >= 0, got " + std::to_string(margin));
  nb::object seq = nb::steal(PySequence_Fast(pieces.ptr(), "pieces: expected a sequence"));
  if (!seq.is_valid()) throw nb::python_error();
  const Py_ssize_t P = PySequence_Fast_GET_SIZE(seq.ptr());
  PyObject** pitems = PySequence_Fast_ITEMS(seq.ptr());
  const std::size_t n = static_cast<std::size_t>(model.n_joints());
  const int N = model.n_rotors();
  std::vector<Piece> parsed(static_cast<std::size_t>(P));
  std::deque<Buffer> keep;     // the argument views, held to the end (stable addresses)
  std::deque<double> scalars;  // broadcast scalars: stable addresses
  std::size_t total = 0;
  for (Py_ssize_t p = 0; p < P; ++p) {
    const std::string where = "pieces[" + std::to_string(p) + "] ";
    nb::object tup = nb::steal(PySequence_Fast(pitems[p], "piece: expected a tuple"));
    if (!tup.is_valid()) {
      PyErr_Clear();
      fail(where + ": expected a tuple");
    }
    if (static_cast<std::size_t>(PySequence_Fast_GET_SIZE(tup.ptr())) != items)
      fail("pieces[" + std::to_string(p) + "]: expected " + std::to_string(items) + " items, got " +
           std::to_string(PySequence_Fast_GET_SIZE(tup.ptr())));
    PyObject** it = PySequence_Fast_ITEMS(tup.ptr());
    std::size_t K;
    {
      const Buffer pos(it[1], false);
      if (!pos.is_double() || pos.ndim() != 2 || pos.shape(0) < 1)
        fail(where + "cog_position: expected a float64 array of shape (K, 3)");
      K = pos.shape(0);
    }
    Piece& pc = parsed[static_cast<std::size_t>(p)];
    pc.K = K;
    pc.in.position = matrix(it[1], K, 3, where, kItemNames[1], keep);
    matrix(it[2], K, 3, where, kItemNames[2], keep);  // velocity: validated, not needed
    pc.in.acceleration = matrix(it[3], K, 3, where, kItemNames[3], keep);
    pc.in.jerk = matrix(it[4], K, 3, where, kItemNames[4], keep);
    pc.in.snap = matrix(it[5], K, 3, where, kItemNames[5], keep);
    pc.in.yaw = series(it[6], K, where, kItemNames[6], keep, scalars);
    pc.in.q = matrix(it[7], K, n, where, kItemNames[7], keep);
    pc.in.q_dot = matrix(it[8], K, n, where, kItemNames[8], keep);
    pc.in.q_ddot = matrix(it[9], K, n, where, kItemNames[9], keep);
    if (items == 12) {
      pc.in.yaw_rate = series(it[10], K, where, kItemNames[10], keep, scalars);
      pc.in.yaw_acceleration = series(it[11], K, where, kItemNames[11], keep, scalars);
    } else {
      scalars.push_back(0.0);
      pc.in.yaw_rate = pc.in.yaw_acceleration = wb::Strided{&scalars.back(), 0, 1};
    }
    if (check) {
      const Buffer t(it[0], false);
      if (!t.is_double() || t.ndim() != 1) fail(where + "times: expected a finite 1-D float64 array");
      if (t.shape(0) != K)
        fail(where + "times: " + std::to_string(t.shape(0)) + " samples but the trajectory arguments have " + std::to_string(K));
      pc.times.resize(K);
      for (std::size_t k = 0; k < K; ++k) {
        pc.times[k] = t.data()[static_cast<std::ptrdiff_t>(k) * t.stride(0)];
        if (!std::isfinite(pc.times[k])) fail(where + "times: contains NaN or inf");
        if (k > 0 && !(pc.times[k] > pc.times[k - 1])) fail(where + "times: must be strictly increasing");
      }
    }
    total += K;
  }
  const std::size_t Kt = total;
  const std::size_t Nr = static_cast<std::size_t>(N);
  wb::Outputs out;
  out.attitude = output(attitude.ptr(), {Kt, 3, 3}, "attitude", keep);
  out.body_rate = output(body_rate.ptr(), {Kt, 3}, "body_rate", keep);
  out.angular_acceleration = output(angular_acceleration.ptr(), {Kt, 3}, "angular_acceleration", keep);
  out.total_thrust = output(total_thrust.ptr(), {Kt}, "total_thrust", keep);
  out.torque = output(torque.ptr(), {Kt, 3}, "torque", keep);
  out.rotor_thrusts = output(rotor_thrusts.ptr(), {Kt, Nr}, "rotor_thrusts", keep);
  out.joint_torques = output(joint_torques.ptr(), {Kt, n}, "joint_torques", keep);
  out.allocation_condition = output(allocation_condition.ptr(), {Kt}, "allocation_condition", keep);
  out.base_position = output(base_position.ptr(), {Kt, 3}, "base_position", keep);
  const wb::PlanarMultilink m = model.view();
  const wb::Limits lim = model.limits();
  std::vector<wb::CheckResult> results(parsed.size());
  {
    nb::gil_scoped_release release;
    std::size_t first = 0;
    for (std::size_t p = 0; p < parsed.size(); ++p) {
      const Piece& pc = parsed[p];
      wb::inverse_dynamics_piece(m, model.mass, model.gravity, pc.in, pc.K, out, first, threads);
      if (check)
        results[p] = wb::evaluate(lim, pc.K, pc.times.data(), pc.in.q, pc.in.q_dot,
                                  out.total_thrust + first, out.attitude + 9 * first,
                                  out.torque + 3 * first, out.rotor_thrusts + N * first,
                                  out.joint_torques + n * first,
                                  out.allocation_condition + first, margin);
      first += pc.K;
    }
  }
  if (!check) return nb::none();
  nb::list res;
  for (std::size_t p = 0; p < parsed.size(); ++p) {
    const wb::CheckResult& r = results[p];
    if (r.index < 0)
      res.append(nb::make_tuple(r.reason, nb::none(), nb::none(), r.sampling_error, parsed[p].K));
    else
      res.append(nb::make_tuple(r.reason, r.index, parsed[p].times[static_cast<std::size_t>(r.index)],
                                r.sampling_error, parsed[p].K));
  }
  return res;
}

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}


using binding::CertifiedLimits;

/// A Python list of n floats.
nb::object float_list(const double* x, std::size_t n) {
  PyObject* list = PyList_New(static_cast<Py_ssize_t>(n));
  if (list == nullptr) throw nb::python_error();
  for (std::size_t i = 0; i < n; ++i) {
    PyObject* f = PyFloat_FromDouble(x[i]);
    if (f == nullptr) {
      Py_DECREF(list);
      throw nb::python_error();
    }
    PyList_SET_ITEM(list, static_cast<Py_ssize_t>(i), f);
  }
  return nb::steal(list);
}

/// The planner's per-setup verifier of candidates (verify.hpp, ``verify_candidate``): the
/// constants of one plan setup (the robot, the racket–ball test, the recovery's certified limits
/// and durations, the tries' rule, the still joints, yaw, thrust margin, ball, gravity), checked
/// once; ``verify`` takes one candidate. The model and the limit sets are kept alive by nanobind
/// (keep_alive), their arrays referenced, not copied.
struct CandidateVerifier {
  const WholeBodyModel* model = nullptr;
  wb::PlanarMultilink view;
  wb::Limits limits;
  RacketBallParams racket_ball{};
  const Limits* main = nullptr;
  const Limits* near_floor = nullptr;
  std::int8_t retry = 0;
  std::vector<double> durations, rest;
  binding::YawCoupling coupling;
  double spread = 1.0, margin = 0.0;
  int max_tries = 1, joint = 0;
  double gravity[3] = {0.0, 0.0, 0.0};
};

void make_verifier(CandidateVerifier* self, const WholeBodyModel& model,
                   const RacketBallParams& racket_ball, const CertifiedLimits& main,
                   const CertifiedLimits* near_floor, int halfspace_code, In1 durations,
                   double spread, int max_tries, In1 rest, int joint,
                   const binding::YawCoupling& coupling, double margin, In1 ball, In1 gravity) {
  if (!model.planar()) fail("model: no planar-multilink description (use the reference path)");
  const std::size_t n = static_cast<std::size_t>(model.n_joints());
  CandidateVerifier v;
  v.model = &model;
  v.view = model.view();
  v.limits = model.limits();
  v.racket_ball = racket_ball;
  v.main = &main.lim;
  v.near_floor = near_floor == nullptr ? nullptr : &near_floor->lim;
  if (halfspace_code < -128 || halfspace_code > 127)
    fail("halfspace_code: expected a status code, got " + std::to_string(halfspace_code));
  v.retry = static_cast<std::int8_t>(halfspace_code);
  const std::size_t M = durations.shape(0);
  if (M < 1) fail("durations: expected at least one recovery duration");
  for (std::size_t j = 0; j < M; ++j) {
    const double d = durations.data()[j];
    if (!(d > 0.0 && std::isfinite(d)))
      fail("durations[" + std::to_string(j) + "] = " + number(d) + ": expected finite and > 0");
    if (j > 0 && !(d > durations.data()[j - 1])) fail("durations: must be strictly increasing");
  }
  v.durations.assign(durations.data(), durations.data() + M);
  if (!(spread >= 1.0 && std::isfinite(spread)))
    fail("spread: expected a finite number >= 1, got " + number(spread));
  v.spread = spread;
  if (max_tries < 1 || max_tries > kMaxTries)
    fail("max_tries: expected 1 to " + std::to_string(kMaxTries) + ", got " + std::to_string(max_tries));
  v.max_tries = max_tries;
  v.rest = vec(rest, n, "rest");
  if (joint < 0 || static_cast<std::size_t>(joint) >= n)
    fail("joint: " + std::to_string(joint) + " out of range for " + std::to_string(n) + " joints");
  v.joint = joint;
  v.coupling = coupling;
  if (!(std::isfinite(margin) && margin >= 0))
    fail("thrust_margin: expected a finite number >= 0, got " + number(margin));
  v.margin = margin;
  const std::vector<double> b = vec(ball, 3, "ball"), g = vec(gravity, 3, "gravity");
  for (int k = 0; k < 3; ++k) {
    v.racket_ball.ball[k] = b[k];
    v.racket_ball.gravity[k] = v.gravity[k] = g[k];
  }
  new (self) CandidateVerifier(std::move(v));
}

/// An interned attribute name (created once, kept for the module's life).
PyObject* name(const char* text) {
  PyObject* s = PyUnicode_InternFromString(text);
  if (s == nullptr) throw nb::python_error();
  return s;
}

/// Up to `most` floats of a sequence into out; returns how many (ValueError naming `what`).
std::size_t read_floats(PyObject* seq, double* out, std::size_t most, const std::string& what) {
  nb::object fast = nb::steal(PySequence_Fast(seq, "expected a sequence"));
  if (!fast.is_valid()) {
    PyErr_Clear();
    fail(what + ": expected a sequence of numbers");
  }
  const std::size_t n = static_cast<std::size_t>(PySequence_Fast_GET_SIZE(fast.ptr()));
  if (n > most) fail(what + ": expected at most " + std::to_string(most) + " numbers, got " + std::to_string(n));
  PyObject** items = PySequence_Fast_ITEMS(fast.ptr());
  for (std::size_t i = 0; i < n; ++i) {
    const double x = PyFloat_AsDouble(items[i]);
    if (x == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      fail(what + ": expected numbers");
    }
    out[i] = x;
  }
  return n;
}

/// Attribute `attr` of `obj` (ValueError naming `what` when missing).
nb::object attribute(PyObject* obj, PyObject* attr, const std::string& what) {
  PyObject* v = PyObject_GetAttr(obj, attr);
  if (v == nullptr) {
    PyErr_Clear();
    fail(what + ": missing");
  }
  return nb::steal(v);
}

/// A float attribute.
double float_attribute(PyObject* obj, PyObject* attr, const std::string& what) {
  nb::object v = attribute(obj, attr, what);
  const double x = PyFloat_AsDouble(v.ptr());
  if (x == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    fail(what + ": expected a number");
  }
  return x;
}

/// Segments (objects with start, end, coefficients: ``Segment``) as the (S,), (S,), (S, W)
/// table of a JointPiecewise (zero-padded), in `table` (ValueError naming `what`).
JointPiecewise read_segments(nb::handle segments, std::vector<double>& table,
                             const std::string& what_all) {
  static PyObject* const kStart = name("start");
  static PyObject* const kEnd = name("end");
  static PyObject* const kCoefficients = name("coefficients");
  nb::object seq = nb::steal(PySequence_Fast(segments.ptr(), "expected a sequence"));
  if (!seq.is_valid()) {
    PyErr_Clear();
    fail(what_all + ": expected a sequence of segments (start, end, coefficients)");
  }
  const std::size_t S = static_cast<std::size_t>(PySequence_Fast_GET_SIZE(seq.ptr()));
  if (S < 1 || S > 4096) fail(what_all + ": expected 1 to 4096 segments, got " + std::to_string(S));
  constexpr std::size_t kWidth = 64;
  if (table.size() < S * (2 + kWidth)) table.resize(S * (2 + kWidth));
  double *starts = table.data(), *ends = starts + S, *raw = ends + S;
  std::size_t W = 1;
  static thread_local std::vector<std::size_t> widths;
  if (widths.size() < S) widths.resize(S);
  PyObject** items = PySequence_Fast_ITEMS(seq.ptr());
  for (std::size_t i = 0; i < S; ++i) {
    const std::string what = what_all + "[" + std::to_string(i) + "]";
    starts[i] = float_attribute(items[i], kStart, what + ".start");
    ends[i] = float_attribute(items[i], kEnd, what + ".end");
    if (!std::isfinite(starts[i]) || !std::isfinite(ends[i])) fail(what + ": start, end must be finite");
    nb::object c = attribute(items[i], kCoefficients, what + ".coefficients");
    widths[i] = read_floats(c.ptr(), raw + kWidth * i, kWidth, what + ".coefficients");
    if (widths[i] < 1) fail(what + ".coefficients: expected 1 to 64 numbers");
    for (std::size_t k = 0; k < widths[i]; ++k)
      if (!std::isfinite(raw[kWidth * i + k])) fail(what + ".coefficients: contains NaN or inf");
    W = std::max(W, widths[i]);
  }
  // pack rows to width W in place (row i moves to i·W <= 64·i: never over a row not yet moved)
  double* coefficients = raw;
  for (std::size_t i = 0; i < S; ++i)
    for (std::size_t k = 0; k < W; ++k)
      coefficients[W * i + k] = k < widths[i] ? raw[kWidth * i + k] : 0.0;
  return JointPiecewise{starts, ends, coefficients, static_cast<int>(S), static_cast<int>(W)};
}

/// One candidate (verify.hpp, ``verify_candidate``); see the binding's docstring for the result.
/// The approach and the racket's segments are read from the planner's own objects
/// (``Polynomial``'s p0 … gamma lists and duration; ``Segment``'s start, end, coefficients):
/// no arrays built for them per candidate.
nb::tuple run_candidate(const CandidateVerifier& self, nb::handle approach_obj,
                        nb::handle segments, nb::handle yaw_segments,
                        nb::handle yaw_after_segments, double follow_through,
                        double end_angle,
                        std::array<double, 3> target, double dt) {
  static PyObject* const kFields[6] = {name("p0"), name("v0"), name("a0"),
                                       name("alpha"), name("beta"), name("gamma")};
  static PyObject* const kDuration = name("duration");
  static const char* const kFieldNames[6] = {"p0", "v0", "a0", "alpha", "beta", "gamma"};
  const std::size_t n = self.rest.size();
  const std::size_t N = static_cast<std::size_t>(self.limits.n_rotors);
  double approach_row[18];
  for (int f = 0; f < 6; ++f) {
    const std::string what = std::string("approach.") + kFieldNames[f];
    nb::object v = attribute(approach_obj.ptr(), kFields[f], what);
    if (read_floats(v.ptr(), approach_row + 3 * f, 3, what) != 3) fail(what + ": expected 3 numbers");
  }
  for (int i = 0; i < 18; ++i)
    if (!std::isfinite(approach_row[i])) fail("approach: contains NaN or inf");
  const double duration = float_attribute(approach_obj.ptr(), kDuration, "approach.duration");
  if (!(duration > 0.0 && std::isfinite(duration)))
    fail("approach.duration: must be finite and > 0, got " + number(duration));
  if (duration / self.racket_ball.dt > 1e7)
    fail("approach.duration: " + number(duration) + " s is more than 1e7 racket-ball samples");
  static thread_local std::vector<double> racket_table, yaw_table, yaw_after_table;
  const JointPiecewise racket = read_segments(segments, racket_table, "segments");
  const JointPiecewise yaw_free = read_segments(yaw_segments, yaw_table, "yaw_segments");
  const JointPiecewise yaw_after =
      read_segments(yaw_after_segments, yaw_after_table, "yaw_after_segments");
  const std::size_t S = static_cast<std::size_t>(racket.count);
  if (!(follow_through >= 0.0 && std::isfinite(follow_through)))
    fail("follow_through: must be finite and >= 0, got " + number(follow_through));
  if (!std::isfinite(end_angle)) fail("end_angle: must be finite, got " + number(end_angle));
  for (int k = 0; k < 3; ++k)
    if (std::isinf(target[k])) fail("target: must be finite or NaN (free), got " + number(target[k]));
  if (!(dt > 0.0 && std::isfinite(dt))) fail("dt: must be finite and > 0, got " + number(dt));
  const double longest = std::max(self.durations.back(), 1.2 * follow_through);
  if (!(std::max(duration, longest) / dt < 1e7))
    fail("dt: " + number(dt) + " s is too small for durations up to " + number(std::max(duration, longest)) + " s");
  const CandidateRoom room = candidate_room(duration, longest, dt, S);
  const std::size_t capacity = std::max(room.approach, room.recovery);
  const std::size_t width = 15 + 3 * n;
  const std::size_t M = self.durations.size() + 1;
  const std::size_t T = static_cast<std::size_t>(self.max_tries);
  const std::size_t rows = room.approach + room.recovery;
  // one buffer per thread, kept between calls (a fresh 100 kB per verified candidate is a
  // malloc/free of fresh pages; nothing in it is read before it is written)
  static thread_local std::vector<double> buffer;
  static thread_local std::vector<std::int8_t> codes;
  const std::size_t need = capacity * (width + 9 + 3 + 3 + 1 + 3 + n + 1 + 3 + 3) + M * 12 +
                           room.extra + T * room.recovery + width + rows * (1 + N) + N;
  if (buffer.size() < need) buffer.resize(need);
  if (codes.size() < M) codes.resize(M);
  double* b = buffer.data();
  auto take = [&b](std::size_t count) {
    double* p = b;
    b += count;
    return p;
  };
  CandidateScratch s;
  s.body.samples = take(capacity * width);
  s.body.attitude = take(capacity * 9);
  s.body.body_rate = take(capacity * 3);
  s.body.angular_acceleration = take(capacity * 3);
  s.body.total_thrust = take(capacity);
  s.body.torque = take(capacity * 3);
  s.body.joint_torques = take(capacity * n);
  s.body.allocation_condition = take(capacity);
  s.body.base_position = take(capacity * 3);
  s.body.yaw = take(capacity * 3);
  s.rec_durations = take(M);
  s.rec_alpha = take(3 * M);
  s.rec_beta = take(3 * M);
  s.rec_gamma = take(3 * M);
  s.rec_cost = take(M);
  s.rec_witness = take(M);
  s.rec_status = codes.data();
  s.extra = take(room.extra);
  s.try_times = take(T * room.recovery);
  s.hover_sample = take(width);
  double* times = take(rows);
  double* thrusts = take(rows * N);
  double* hover_thrusts = take(N);
  CandidateSetup setup;
  setup.body = WholeBodyVerify{&self.view, &self.limits, self.model->mass, self.model->gravity,
                               self.margin, racket,
                               YawMap{yaw_free, self.coupling.phi.data(),
                                      static_cast<int>(self.coupling.phi.size()),
                                      self.coupling.center, self.coupling.scale},
                               YawMap{yaw_after, self.coupling.phi.data(),
                                      static_cast<int>(self.coupling.phi.size()),
                                      self.coupling.center, self.coupling.scale},
                               self.rest.data(), self.joint};
  setup.racket_ball = self.racket_ball;
  setup.recovery_main = self.main;
  setup.recovery_near_floor = self.near_floor;
  setup.recovery_retry = self.retry;
  setup.durations = self.durations.data();
  setup.n_durations = self.durations.size();
  setup.spread = self.spread;
  setup.max_tries = self.max_tries;
  for (int k = 0; k < 3; ++k) setup.gravity[k] = self.gravity[k];
  CandidateInputs in;
  in.approach = binding::primitive_from_row(approach_row, duration);
  in.follow_through = follow_through;
  in.end_angle = end_angle;
  for (int k = 0; k < 3; ++k) in.target[k] = target[k];
  in.dt = dt;
  CandidateVerdict v;
  {
    nb::gil_scoped_release release;
    v = verify_candidate(setup, in, s, times, thrusts, hover_thrusts);
  }
  if (v.stage != kCandidateOk) return nb::make_tuple(v.stage, v.reason, v.hover);
  const std::size_t K = v.approach_points + v.recovery_points;
  PyObject* table = PyList_New(static_cast<Py_ssize_t>(K));
  if (table == nullptr) throw nb::python_error();
  nb::object rows_list = nb::steal(table);
  for (std::size_t k = 0; k < K; ++k)
    PyList_SET_ITEM(table, static_cast<Py_ssize_t>(k), float_list(thrusts + N * k, N).release().ptr());
  const std::size_t j = static_cast<std::size_t>(v.recovery);
  nb::tuple recovery = nb::make_tuple(
      float_list(v.hit, 3), float_list(v.hit + 3, 3), float_list(v.hit + 6, 3),
      float_list(s.rec_alpha + 3 * j, 3), float_list(s.rec_beta + 3 * j, 3),
      float_list(s.rec_gamma + 3 * j, 3), s.rec_durations[j], s.rec_cost[j]);
  return nb::make_tuple(static_cast<int>(kCandidateOk), float_list(times, K), rows_list, float_list(hover_thrusts, N),
                        recovery);
}


void make_limits(CertifiedLimits* self, bool use_thrust, double thrust_min, double thrust_max,
                 bool use_body_rate, double body_rate_max, bool use_velocity, In2 velocity,
                 bool use_acceleration, In2 acceleration, In2 halfspaces, In2 spheres, In2 boxes) {
  CertifiedLimits c;
  binding::build_limits(c, use_thrust, thrust_min, thrust_max, use_body_rate, body_rate_max,
                        use_velocity, velocity, use_acceleration, acceleration, halfspaces,
                        spheres, boxes);
  new (self) CertifiedLimits(std::move(c));
  self->point();
}

/// The recovery batch of one verified candidate: primitives from (position, velocity,
/// acceleration) = `start` rows to hover at `target` (NaN entries free; zero velocity and
/// acceleration) for each duration, solved as ``primitives.core._solve_rows`` does (the start and
/// end rows broadcast), certified under `main` and, for those it rejects with `halfspace_code`,
/// again under `near_floor` (``TieredLimits.check``: the rejected rows gathered into a sub-batch).
void run_recovery(In2 start, In1 target, In1 durations, In1 gravity, const CertifiedLimits& main,
                  const CertifiedLimits* near_floor, int halfspace_code, Out2 alpha, Out2 beta,
                  Out2 gamma, Out1 cost, binding::Array<std::int8_t, 1> status) {
  const std::size_t n = durations.shape(0);
  if (n < 1) fail("durations: expected at least one duration");
  if (start.shape(0) != 3 || start.shape(1) != 3)
    fail("start: expected shape (3, 3) (position, velocity, acceleration rows)");
  if (target.shape(0) != 3) fail("target: expected shape (3,)");
  if (gravity.shape(0) != 3) fail("gravity: expected shape (3,)");
  for (const Out2* o : {&alpha, &beta, &gamma})
    if (o->shape(0) != n || o->shape(1) != 3) fail("alpha, beta, gamma: expected (N, 3) outputs");
  if (cost.shape(0) != n) fail("cost: expected shape (" + std::to_string(n) + ",)");
  if (status.shape(0) != n) fail("status: expected shape (" + std::to_string(n) + ",)");
  const double g[3] = {gravity.data()[0], gravity.data()[1], gravity.data()[2]};
  const double *st = start.data(), *tg = target.data(), *T = durations.data();
  double *al = alpha.data(), *be = beta.data(), *ga = gamma.data(), *co = cost.data();
  std::int8_t* out = status.data();
  nb::gil_scoped_release release;
  std::vector<double> witness(n);
  recovery_batch(n, st, tg, T, g, main.lim, near_floor == nullptr ? nullptr : &near_floor->lim,
                 static_cast<std::int8_t>(halfspace_code), al, be, ga, co, out, witness.data());
}

/// The planner's certified check of its candidates (``TieredLimits.check``): a Batch's arrays
/// ((1, 3) or (N, 3) rows; T (1,) or (N,)), certified under `main` and, for those it rejects
/// with `halfspace_code`, again under `near_floor` (batch.hpp, check_batch_tiered).
void run_tiered_check(In2 p0, In2 v0, In2 a0, In2 alpha, In2 beta, In2 gamma, In1 duration,
                      In1 gravity, const CertifiedLimits& main, const CertifiedLimits* near_floor,
                      int halfspace_code,
                      binding::Array<std::int8_t, 1> status,
                      Out1 witness, int threads, bool exact_witness) {
  const std::size_t n = status.shape(0);
  if (witness.shape(0) != n) fail("witness: expected shape (" + std::to_string(n) + ",)");
  if (gravity.shape(0) != 3) fail("gravity: expected shape (3,)");
  auto rows = [n](const In2& a, const char* name) {
    if (a.shape(1) != 3 || (a.shape(0) != n && a.shape(0) != 1))
      fail(std::string(name) + ": expected shape (1, 3) or (" + std::to_string(n) + ", 3)");
    return Vec3View{a.data(), a.shape(0) == 1 && n != 1 ? std::size_t(0) : std::size_t(3)};
  };
  PrimitiveArrays P;
  P.p0 = rows(p0, "p0");
  P.v0 = rows(v0, "v0");
  P.a0 = rows(a0, "a0");
  P.alpha = rows(alpha, "alpha");
  P.beta = rows(beta, "beta");
  P.gamma = rows(gamma, "gamma");
  if (duration.shape(0) != n && duration.shape(0) != 1)
    fail("duration: expected shape (1,) or (" + std::to_string(n) + ",)");
  P.duration = ScalarView{duration.data(), duration.shape(0) == 1 && n != 1 ? std::size_t(0)
                                                                           : std::size_t(1)};
  const double g[3] = {gravity.data()[0], gravity.data()[1], gravity.data()[2]};
  std::int8_t* out = status.data();
  double* w = witness.data();
  nb::gil_scoped_release release;
  check_batch_tiered(n, P, g, main.lim, near_floor == nullptr ? nullptr : &near_floor->lim,
                     static_cast<std::int8_t>(halfspace_code), out, w, threads, exact_witness);
}

}  // namespace

void bind_wholebody(nb::module_& m) {
  nb::class_<WholeBodyModel>(m, "WholeBodyModel",
                             "One robot's limits and (planar models) multilink description for "
                             "the whole-body kernels (aerialswing/wholebody.hpp)")
      .def("__init__", &make_model, nb::arg("mass"), nb::arg("gravity"), nb::arg("thrust_min"),
           nb::arg("thrust_max"), nb::arg("position_min"), nb::arg("position_max"),
           nb::arg("velocity_max"), nb::arg("torque_max"), nb::arg("singular_tolerance"),
           nb::arg("drag_ratio"), nb::arg("allocation_length"), nb::arg("rotor_spin"),
           nb::arg("parent"), nb::arg("alpha"), nb::arg("offset"), nb::arg("axis_sign"),
           nb::arg("body_mass"), nb::arg("lever"), nb::arg("inertia"), nb::arg("rotor_body"),
           nb::arg("rotor_hub"), nb::arg("rotor_axis"),
           "Limits (per rotor / per joint) and, when parent is non-empty, the planar description: "
           "bodies (base first, parents before children) with joint placement yaw alpha and "
           "translation offset (nb, 3), joint axis signs, masses, CoMs lever (nb, 3), central "
           "inertias (nb, 9) in body frames; rotors' body, hub (N, 3) and axis sign.")
      .def_prop_ro("planar", &WholeBodyModel::planar)
      .def_prop_ro("n_rotors", &WholeBodyModel::n_rotors)
      .def_prop_ro("n_joints", &WholeBodyModel::n_joints);

  m.attr("WHOLEBODY_REASONS") =
      nb::make_tuple("ok", "non_finite", "singular_allocation", "joint_angle", "joint_velocity",
                     "rotor_low", "rotor_high", "joint_torque");

  m.def("wholebody_pieces", &run_pieces, nb::arg("model"), nb::arg("pieces"), nb::arg("items"),
        nb::arg("check"), nb::arg("thrust_margin"), nb::arg("attitude"), nb::arg("body_rate"),
        nb::arg("angular_acceleration"), nb::arg("total_thrust"), nb::arg("torque"),
        nb::arg("rotor_thrusts"), nb::arg("joint_torques"), nb::arg("allocation_condition"),
        nb::arg("base_position"), nb::arg("threads") = 1,
        "Whole-body inverse dynamics of the pieces (tuples of `items` = 10: times, cog position, "
        "velocity, acceleration, jerk, snap, yaw, q, q_dot, q_ddot; 12: plus yaw_rate, "
        "yaw_acceleration) into the concatenated (K_total, ...) outputs; with check, the limit "
        "check of each piece: a list of (reason code, index or None, time or None, "
        "sampling_error, K).");

  nb::class_<CertifiedLimits>(m, "CertifiedLimits",
                              "One certified limit set (primitives.Limits._pack()'s fields) held "
                              "as the C++ Limits, for recovery_batch")
      .def("__init__", &make_limits, nb::arg("use_thrust"), nb::arg("thrust_min"),
           nb::arg("thrust_max"), nb::arg("use_body_rate"), nb::arg("body_rate_max"),
           nb::arg("use_velocity"), nb::arg("velocity"), nb::arg("use_acceleration"),
           nb::arg("acceleration"), nb::arg("halfspaces"), nb::arg("spheres"), nb::arg("boxes"));

  m.def("recovery_batch", &run_recovery, nb::arg("start"), nb::arg("target"),
        nb::arg("durations"), nb::arg("gravity"), nb::arg("main"), nb::arg("near_floor").none(),
        nb::arg("halfspace_code"), nb::arg("alpha").noconvert(), nb::arg("beta").noconvert(),
        nb::arg("gamma").noconvert(), nb::arg("cost").noconvert(), nb::arg("status").noconvert(),
        "The planner's recovery batch: primitives from the start rows (3, 3) (position, "
        "velocity, acceleration) to hover at target (NaN entries free) for each duration into "
        "alpha, beta, gamma (N, 3) and cost (N,); their certified status under main, and under "
        "near_floor for those main rejects with halfspace_code, into status (N,) int8.");

  m.def("tiered_check", &run_tiered_check, nb::arg("p0"), nb::arg("v0"), nb::arg("a0"),
        nb::arg("alpha"), nb::arg("beta"), nb::arg("gamma"), nb::arg("duration"),
        nb::arg("gravity"), nb::arg("main"), nb::arg("near_floor").none(),
        nb::arg("halfspace_code"), nb::arg("status").noconvert(), nb::arg("witness").noconvert(),
        nb::arg("threads"),
        nb::arg("exact_witness") = true,
        "The planner's certified check of a batch's arrays: status (N,) int8 and witness (N,) "
        "under main, and under near_floor for those main rejects with halfspace_code "
        "(TieredLimits.check). exact_witness=False: the same statuses, the witnesses of the "
        "violations the block path decides are its own (batch.hpp check_batch).");

  nb::class_<CandidateVerifier>(
      m, "CandidateVerifier",
      "The planner's verification of one candidate after its racket swing (aerialswing/verify.hpp, "
      "verify_candidate), for one plan setup.")
      .def("__init__", &make_verifier, nb::arg("model"), nb::arg("racket_ball"), nb::arg("main"),
           nb::arg("near_floor").none(), nb::arg("halfspace_code"), nb::arg("durations"),
           nb::arg("spread"), nb::arg("max_tries"), nb::arg("rest"), nb::arg("joint"),
           nb::arg("coupling"), nb::arg("thrust_margin"), nb::arg("ball"), nb::arg("gravity"),
           nb::keep_alive<1, 2>(), nb::keep_alive<1, 4>(), nb::keep_alive<1, 5>(),
           "The setup: the planar model, the racket-ball test (RacketBallTest), the recovery's "
           "certified limits (main, near_floor or None, the status that gets the second chance), "
           "the recovery durations (ascending), the tries' spread and number, the joints' rest "
           "angles, the racket joint, the yaw coupling (YawCoupling), the whole-body thrust margin, the ball centre and "
           "gravity (3,).")
      .def("verify", &run_candidate, nb::arg("approach"), nb::arg("segments"),
           nb::arg("yaw_segments"), nb::arg("yaw_after_segments"), nb::arg("follow_through"), nb::arg("end_angle"), nb::arg("target"), nb::arg("dt"),
           "One candidate: the approach (a Polynomial: p0, v0, a0, alpha, beta, gamma, 3 numbers "
           "each, and duration), the racket's segments (start, end, coefficients each: "
           "JointTrajectory.segments), the free yaw's segments before and after the hit (the same form), the swing's follow-through duration and end angle, the "
           "recovery target (3,) (NaN: free), the check step dt. Returns (stage, reason, hover) "
           "when rejected — stage 1 racket-ball, 2 recovery (reason: the certified status of the "
           "shortest recovery), 3 whole body (reason: a WHOLEBODY_REASONS index, hover: the "
           "final hover's) —, else (0, times, rotor thrusts (rows), hover thrusts, the taken "
           "recovery (p0, v0, a0, alpha, beta, gamma, duration, cost)), all Python floats and "
           "lists.");

  m.def(
      "wholebody_flatness",
      [](double mass, double gravity, nb::handle acc, nb::handle jerk, nb::handle snap,
         nb::handle yaw, nb::handle yaw_rate, nb::handle yaw_acc, Out3 attitude, Out2 body_rate,
         Out2 angular_acceleration, Out1 total_thrust, int threads) {
        const std::size_t K = total_thrust.shape(0);
        std::deque<Buffer> keep;
        std::deque<double> scalars;
        const wb::Strided a = matrix(acc.ptr(), K, 3, "", "cog_acceleration", keep);
        const wb::Strided j = matrix(jerk.ptr(), K, 3, "", "cog_jerk", keep);
        const wb::Strided s = matrix(snap.ptr(), K, 3, "", "cog_snap", keep);
        const wb::Strided y = series(yaw.ptr(), K, "", "yaw", keep, scalars);
        const wb::Strided yr = series(yaw_rate.ptr(), K, "", "yaw_rate", keep, scalars);
        const wb::Strided ya = series(yaw_acc.ptr(), K, "", "yaw_acceleration", keep, scalars);
        if (attitude.shape(0) != K || attitude.shape(1) != 3 || attitude.shape(2) != 3)
          fail("attitude: expected shape (K, 3, 3)");
        if (body_rate.shape(0) != K || body_rate.shape(1) != 3) fail("body_rate: expected (K, 3)");
        if (angular_acceleration.shape(0) != K || angular_acceleration.shape(1) != 3)
          fail("angular_acceleration: expected (K, 3)");
        double *R = attitude.data(), *w = body_rate.data(), *wd = angular_acceleration.data(),
               *th = total_thrust.data();
        nb::gil_scoped_release release;
        parallel_for(K, threads, [&](std::size_t b, std::size_t e) {
          for (std::size_t k = b; k < e; ++k) {
            double av[3], jv[3], sv[3];
            for (int c = 0; c < 3; ++c) {
              av[c] = a.at(k, c);
              jv[c] = j.at(k, c);
              sv[c] = s.at(k, c);
            }
            wb::flatness(mass, gravity, av, jv, sv, y.at(k), yr.at(k), ya.at(k), R + 9 * k,
                         w + 3 * k, wd + 3 * k, th + k);
          }
        });
      },
      nb::arg("mass"), nb::arg("gravity"), nb::arg("acceleration"), nb::arg("jerk"),
      nb::arg("snap"), nb::arg("yaw"), nb::arg("yaw_rate"), nb::arg("yaw_acceleration"),
      nb::arg("attitude").noconvert(), nb::arg("body_rate").noconvert(),
      nb::arg("angular_acceleration").noconvert(),
      nb::arg("total_thrust").noconvert(), nb::arg("threads") = 1,
      "The flatness map alone (any model): attitude, body rate, angular acceleration and total "
      "thrust of K samples into the given outputs.");

  m.def(
      "wholebody_evaluate",
      [](const WholeBodyModel& model, In1 times, nb::handle q, nb::handle q_dot, In1 total_thrust,
         binding::Array<const double, 3> attitude,
         In2 torque, In2 rotor_thrusts, In2 joint_torques, In1 allocation_condition,
         double margin) {
        const std::size_t K = times.shape(0);
        const std::size_t n = static_cast<std::size_t>(model.n_joints());
        const std::size_t N = static_cast<std::size_t>(model.n_rotors());
        if (!(std::isfinite(margin) && margin >= 0)) fail("thrust_margin: expected a finite number >= 0");
        for (std::size_t k = 0; k < K; ++k) {
          if (!std::isfinite(times.data()[k])) fail("times: contains NaN or inf");
          if (k > 0 && !(times.data()[k] > times.data()[k - 1])) fail("times: must be strictly increasing");
        }
        std::deque<Buffer> keep;
        const wb::Strided Q = matrix(q.ptr(), K, n, "", "q", keep);
        const wb::Strided QD = matrix(q_dot.ptr(), K, n, "", "q_dot", keep);
        if (total_thrust.shape(0) != K) fail("total_thrust: expected shape (K,)");
        if (attitude.shape(0) != K || attitude.shape(1) != 3 || attitude.shape(2) != 3)
          fail("attitude: expected shape (K, 3, 3)");
        if (torque.shape(0) != K || torque.shape(1) != 3) fail("torque: expected shape (K, 3)");
        if (rotor_thrusts.shape(0) != K || rotor_thrusts.shape(1) != N)
          fail("rotor_thrusts: expected shape (K, N)");
        if (joint_torques.shape(0) != K || joint_torques.shape(1) != n)
          fail("joint_torques: expected shape (K, n)");
        if (allocation_condition.shape(0) != K) fail("allocation_condition: expected shape (K,)");
        const wb::Limits lim = model.limits();
        wb::CheckResult r;
        {
          nb::gil_scoped_release release;
          r = wb::evaluate(lim, K, times.data(), Q, QD, total_thrust.data(), attitude.data(),
                           torque.data(), rotor_thrusts.data(), joint_torques.data(),
                           allocation_condition.data(), margin);
        }
        if (r.index < 0) return nb::make_tuple(r.reason, nb::none(), nb::none(), r.sampling_error);
        return nb::make_tuple(r.reason, r.index, times.data()[r.index], r.sampling_error);
      },
      nb::arg("model"), nb::arg("times"), nb::arg("q"), nb::arg("q_dot"), nb::arg("total_thrust"),
      nb::arg("attitude"), nb::arg("torque"), nb::arg("rotor_thrusts"), nb::arg("joint_torques"),
      nb::arg("allocation_condition"), nb::arg("thrust_margin"),
      "The limit check alone on computed inverse dynamics (e.g. the Pinocchio reference path's): "
      "(reason code, index or None, time or None, sampling_error).");
}
