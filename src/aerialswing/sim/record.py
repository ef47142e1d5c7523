"""A saved run: what the interactive replay (``aerialswing.viz.replay``) needs, as plain JSON.

``aerialswing simulate --replay``, ``demo`` and ``sweep --replay-dir`` write it next to the replay
(``run.json``); ``aerialswing replay RUN.json`` rebuilds the HTML from it alone, without MuJoCo or
the planner. It holds, per video frame of the simulation, the base link's pose and the joint
angles (enough for Pinocchio to place every link of the URDF) and the ball's position; the
planned CoG path, a thinned set of the planner's candidates, the phases, the hit and the metrics.

Why not the ``SwingPlan`` itself: the plan's fields change as the planner grows (yaw trajectory,
new metrics); the replay needs only sampled paths, which stay readable by later versions.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FORMAT = "aerialswing-run"
VERSION = 1


@dataclass
class RunRecord:
    urdf_path: str
    joint_names: list                  # in the order of the columns of ``q``
    time: np.ndarray                   # (F,) s
    base_position: np.ndarray          # (F, 3) base link origin, world
    base_quaternion: np.ndarray        # (F, 4) base link orientation, (w, x, y, z)
    q: np.ndarray                      # (F, n) joint angles, rad
    ball_position: np.ndarray          # (F, 3)
    ball_radius: float
    plan_time: np.ndarray              # (K,) s
    plan_cog: np.ndarray               # (K, 3) planned CoG path
    candidates: np.ndarray             # (M, P, 3) CoG paths of a thinned set of candidates
    candidates_feasible: np.ndarray    # (M,) bool
    phases: list                       # [(name, start, end)], see ``viz.phases``
    hit: bool                          # the racket's strings touched the ball
    contact_time: float | None         # s; first contact of the ball (racket or not)
    contact_point: np.ndarray | None   # (3,)
    planned_hit_time: float
    planned_hit_point: np.ndarray      # (3,) the plan's sweet spot at the hit
    racket_speed: float | None         # m/s, sweet spot at the contact
    slow_motion_window: tuple | None = None   # (t0, t1) the video plays 4x slower in it
    metrics: dict = field(default_factory=dict)

    # -- JSON ------------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        def plain(v):
            if isinstance(v, np.ndarray):
                return v.tolist()
            if isinstance(v, float) and not math.isfinite(v):
                return None
            return v

        data = {k: plain(v) for k, v in self.__dict__.items()}
        data["phases"] = [[str(n), float(a), None if not math.isfinite(b) else float(b)] for n, a, b in self.phases]
        return {"format": FORMAT, "version": VERSION, **data}

    def save(self, path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), default=json_default, allow_nan=False) + "\n")
        return path

    @classmethod
    def from_dict(cls, data: dict) -> "RunRecord":
        """The record of a run file's JSON, every field checked (:func:`_parse_fields`): a
        ValueError naming the field for anything ``save`` would not have written."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"run file: not an {FORMAT!r} file (format {data.get('format')!r})"
                             if isinstance(data, dict) else "run file: not a JSON object")
        version = data.get("version")
        if type(version) is not int or version != VERSION:
            raise ValueError(f"run file: version {version!r}, this aerialswing reads {VERSION}")
        record = cls(**_parse_fields({k: v for k, v in data.items() if k not in ("format", "version")}))
        record.check()
        return record

    @classmethod
    def load(cls, path) -> "RunRecord":
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except OSError as error:
            raise ValueError(f"RUN.json: cannot read {str(path)!r} ({error.strerror})") from None
        except json.JSONDecodeError as error:
            raise ValueError(f"RUN.json: {str(path)!r} is not JSON ({error})") from None
        return cls.from_dict(data)

    def check(self) -> None:
        """Consistent shapes (ValueError naming the field otherwise)."""
        f = len(self.time) if np.ndim(self.time) == 1 else 0
        n = len(self.joint_names)
        shapes = {"base_position": (f, 3), "base_quaternion": (f, 4), "q": (f, n), "ball_position": (f, 3),
                  "plan_time": (np.size(self.plan_time),), "plan_cog": (np.size(self.plan_time), 3)}
        if np.ndim(self.time) != 1 or f < 1:
            raise ValueError("run file: time: no frames" if np.ndim(self.time) == 1 else
                             f"run file: time: must be a list of frame times, got shape {np.shape(self.time)}")
        for key, shape in shapes.items():
            if np.shape(getattr(self, key)) != shape:
                raise ValueError(f"run file: {key}: shape {np.shape(getattr(self, key))}, expected {shape}")
        if self.candidates.size and (self.candidates.ndim != 3 or self.candidates.shape[2] != 3):
            raise ValueError(f"run file: candidates: shape {self.candidates.shape}, expected (M, P, 3)")
        if len(self.candidates_feasible) != len(self.candidates):
            raise ValueError("run file: candidates_feasible: one flag per candidate expected")
        for key in ("time", "plan_time"):
            if np.any(np.diff(getattr(self, key)) < 0):
                raise ValueError(f"run file: {key}: must be non-decreasing")
        if not np.all(np.linalg.norm(self.base_quaternion, axis=1) > 0.0):
            raise ValueError("run file: base_quaternion: a row is the zero quaternion")


#: the run file's arrays (float, finite), its optional 3-vectors and its scalars (None allowed
#: where ``record_run`` writes None)
_ARRAYS = ("time", "base_position", "base_quaternion", "q", "ball_position", "plan_time", "plan_cog",
           "candidates")
_POINTS = ("contact_point", "planned_hit_point")
_NUMBERS = {"ball_radius": False, "planned_hit_time": False, "contact_time": True, "racket_speed": True}


def _field(key: str) -> str:
    return f"run file: {key}"


def _finite_array(key: str, value) -> np.ndarray:
    """A finite float64 array (``as_float_array``'s rules: no strings, booleans or None entries)."""
    from aerialswing.primitives._validate import as_float_array, first_bad

    arr = np.array(as_float_array(_field(key), value), dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{_field(key)}: must be finite, got {first_bad(key, arr, ~np.isfinite(arr))}")
    return arr


def _number(key: str, value, *, allow_none: bool) -> float | None:
    if value is None and allow_none:
        return None
    from aerialswing.primitives._validate import real_in

    return real_in(_field(key), value, f"{{name}}: must be a finite number{' or null' if allow_none else ''}, "
                   "got {value}")


def _phases(value) -> list:
    if not isinstance(value, list) or not all(isinstance(p, list) and len(p) == 3 for p in value):
        raise ValueError(f"{_field('phases')}: must be a list of [name, start, end], got {value!r:.80}")
    out = []
    for i, (name, start, end) in enumerate(value):
        if not isinstance(name, str):
            raise ValueError(f"{_field('phases')}[{i}]: the name must be a string, got {name!r}")
        start = _number(f"phases[{i}] start", start, allow_none=False)
        end = _number(f"phases[{i}] end", end, allow_none=True)
        out.append((name, start, math.inf if end is None else end))
    return out


def _plain_fields(kw: dict) -> None:
    """The run file's non-numeric fields, checked in place."""
    if not isinstance(kw["urdf_path"], str):
        raise ValueError(f"{_field('urdf_path')}: must be a string, got {kw['urdf_path']!r}")
    names = kw["joint_names"]
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ValueError(f"{_field('joint_names')}: must be a list of strings, got {names!r:.80}")
    if type(kw["hit"]) is not bool:
        raise ValueError(f"{_field('hit')}: must be true or false, got {kw['hit']!r}")
    flags = kw["candidates_feasible"]
    if not isinstance(flags, list) or not all(type(f) is bool for f in flags):
        raise ValueError(f"{_field('candidates_feasible')}: must be a list of true/false, got {flags!r:.80}")
    kw["candidates_feasible"] = np.array(flags, dtype=bool)
    metrics = kw.get("metrics", {})
    if not isinstance(metrics, dict) or not all(
            isinstance(v, (int, float, bool, str, type(None))) for v in metrics.values()):
        raise ValueError(f"{_field('metrics')}: must be an object of plain values, got {metrics!r:.80}")


def _parse_fields(kw: dict) -> dict:
    """``RunRecord``'s keyword arguments from a run file's fields, each checked: a ValueError
    naming the field (``run file: time[3]: ...``) for a missing or unknown field, a wrong type, a
    non-finite number or a string where a number belongs."""
    from dataclasses import fields

    known = {f.name for f in fields(RunRecord)}
    optional = {"slow_motion_window", "metrics"}
    for key in sorted(set(kw) - known):
        raise ValueError(f"run file: unknown field {key!r}")
    for key in sorted(known - optional - set(kw)):
        raise ValueError(f"run file: missing field {key!r}")
    for key in _ARRAYS:
        kw[key] = _finite_array(key, kw[key])
    if kw["candidates"].size == 0:
        kw["candidates"] = np.zeros((0, 0, 3))
    for key in _POINTS:
        kw[key] = None if kw[key] is None else _finite_array(key, kw[key])
        if kw[key] is not None and kw[key].shape != (3,):
            raise ValueError(f"{_field(key)}: must be 3 numbers or null, got shape {kw[key].shape}")
    for key, allow_none in _NUMBERS.items():
        kw[key] = _number(key, kw[key], allow_none=allow_none)
    if kw["ball_radius"] <= 0:
        raise ValueError(f"{_field('ball_radius')}: must be > 0, got {kw['ball_radius']!r}")
    kw["phases"] = _phases(kw["phases"])
    window = kw.get("slow_motion_window")
    if window is not None:
        window = _finite_array("slow_motion_window", window)
        if window.shape != (2,) or window[0] > window[1]:
            raise ValueError(f"{_field('slow_motion_window')}: must be [t0, t1] with t0 <= t1 or null, "
                             f"got {window.tolist()!r}")
        kw["slow_motion_window"] = tuple(window.tolist())
    _plain_fields(kw)
    return kw


def json_default(o):
    """``json.dumps``'s ``default`` for numpy scalars and arrays (the run file, the CLI's JSON)."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def record_run(run, model, diagnostics: dict | None = None, *, candidates: int = 60, points: int = 40,
               slow_motion_window=None) -> RunRecord:
    """The record of ``run`` (a ``scenario.SwingRun`` simulated with ``frame_rate`` > 0) flown by
    ``model`` (the controller's ``RobotModel``); ``diagnostics`` from ``plan_swing`` gives the
    candidates (none without it)."""
    from aerialswing.planning.figure import candidate_paths
    from aerialswing.viz.phases import swing_phases

    plan, m = run.plan, run.metrics
    frames = _frames(run, model, fixed_ball=plan.ball_position)
    plan_time = np.linspace(0.0, float(plan.duration), 200)
    plan_cog = np.array([plan.sample(t).cog_position for t in plan_time])
    paths, feasible = candidate_paths(diagnostics, candidates=candidates, points=points)
    hit = bool(m.get("hit"))
    return RunRecord(
        **frames, plan_time=plan_time, plan_cog=plan_cog, candidates=paths, candidates_feasible=feasible,
        phases=[tuple(p) for p in swing_phases(plan, m.get("contact_time_s") if hit else None)],
        **_contact(run), planned_hit_time=float(plan.hit_time),
        planned_hit_point=np.asarray(plan.sweet_spot_at_hit[0], dtype=float),
        slow_motion_window=slow_motion_window)


def record_throw(run, model, *, slow_motion_window=None) -> RunRecord:
    """The record of a thrown ball's ``run`` (a ``sim.throw.ThrowRun`` simulated with
    ``frame_rate`` > 0). Its plan is the flown one: each plan the robot switched to, from the
    time it took effect to the next switch (on the simulation clock), the last one to its end,
    hover afterwards; the phases likewise (hover, the ball in flight before the first). The
    replanner keeps no candidates (none in the record); the planned hit is the last plan's.
    ValueError if the robot never switched to a plan (nothing planned to show)."""
    from aerialswing.viz.phases import flown_phases

    taken = [(float(at), plan) for at, plan, _ in run.record.taken]
    if not taken:
        raise ValueError("run: the robot never switched to a plan (no planned path to replay)")
    frames = _frames(run, model)
    at, last = taken[-1]
    plan_time = np.union1d(frames["time"][frames["time"] >= taken[0][0]],
                           np.linspace(taken[0][0], at + float(last.duration), 200))
    plan_cog = np.array([_flown(taken, t).cog_position for t in plan_time])
    m = run.metrics
    contact = m.get("contact_time_s") if m.get("hit") else None
    return RunRecord(
        **frames, plan_time=plan_time, plan_cog=plan_cog, candidates=np.zeros((0, 2, 3)),
        candidates_feasible=np.zeros(0, dtype=bool),
        phases=[tuple(p) for p in flown_phases(run.throw.launch_time, taken, contact)], **_contact(run),
        planned_hit_time=at + float(last.hit_time),
        planned_hit_point=np.asarray(last.sweet_spot_at_hit[0], dtype=float),
        slow_motion_window=slow_motion_window)


def _flown(taken, t):
    """The sample at simulation time ``t`` of the plan in effect then (``taken``: (effect time,
    plan) in time order; ``SwingPlan.sample`` holds its end state after its duration)."""
    at, plan = taken[0]
    for switch, later in taken[1:]:
        if switch > t:
            break
        at, plan = switch, later
    return plan.sample(max(t - at, 0.0))


def _frames(run, model, fixed_ball=None) -> dict:
    """The per-frame fields of a run's record: the base link's pose, the joint angles and the
    ball (``fixed_ball`` on every frame when the scene has no ball body), and the robot's
    description. ValueError when the run recorded no frames."""
    from aerialswing.sim.build import BALL_RADIUS

    sim, res = run.sim, run.result
    if not res.frames:
        raise ValueError("run: no frames recorded (simulate with frame_rate > 0)")
    mj = sim.model
    times = np.array([t for t, _ in res.frames])
    qpos = np.array([q for _, q in res.frames])
    base = mj.jnt_qposadr[mj.body_jntadr[sim.base_body]]
    if sim.ball_body is not None:
        ball_adr = mj.jnt_qposadr[mj.body_jntadr[sim.ball_body]]
        ball = qpos[:, ball_adr:ball_adr + 3]
    else:
        ball = np.tile(np.asarray(fixed_ball, dtype=float), (len(times), 1))
    return dict(urdf_path=str(model.urdf_path), joint_names=list(sim.description.joint_names), time=times,
                base_position=qpos[:, base:base + 3], base_quaternion=qpos[:, base + 3:base + 7],
                q=qpos[:, sim.joint_qpos], ball_position=ball, ball_radius=float(BALL_RADIUS))


def _contact(run) -> dict:
    """The record's hit and contact fields, and the metrics it keeps (the plain ones)."""
    contact, m = run.result.contact, run.metrics
    return dict(hit=bool(m.get("hit")), contact_time=None if contact is None else float(contact.time),
                contact_point=None if contact is None else np.asarray(contact.position, dtype=float),
                racket_speed=m.get("racket_speed_mps"),
                metrics={k: v for k, v in m.items() if isinstance(v, (int, float, bool, str, type(None)))})
