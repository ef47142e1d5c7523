"""The run file: it round-trips, it places the robot as MuJoCo does (Pinocchio, a second engine),
it refuses what it cannot read, and the phases follow the plan's racket trajectory."""

import json
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from aerialswing.sim.record import RunRecord
from aerialswing.viz.phases import HIT_WINDOW, phase_at, swing_phases


def test_round_trip_is_exact(demo_record, tmp_path):
    path = demo_record.save(tmp_path / "r.run.json")
    back = RunRecord.load(path)
    for key, value in demo_record.__dict__.items():
        other = getattr(back, key)
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, other), key
        else:
            assert value == other or (value is None and other is None), key


def test_frames_are_the_simulation_frames(demo_swing, demo_record):
    _, run, _ = demo_swing
    assert len(demo_record.time) == len(run.result.frames)
    assert np.all(np.diff(demo_record.time) > 0)
    assert demo_record.hit and demo_record.contact_time == pytest.approx(run.metrics["contact_time_s"])


def test_pinocchio_places_the_racket_where_mujoco_does(demo_swing, demo_record):
    """The record's base pose and joint angles, read by Pinocchio from the URDF, put every link
    where MuJoCo's qpos puts it (quaternion order, joint order, base frame)."""
    _, run, _ = demo_swing
    sim = run.sim
    m, d = sim.model, mujoco.MjData(sim.model)
    model = pin.buildModelFromUrdf(demo_record.urdf_path, pin.JointModelFreeFlyer())
    data = model.createData()
    for k in np.linspace(0, len(demo_record.time) - 1, 9).astype(int):
        d.qpos[:] = run.result.frames[k][1]
        mujoco.mj_kinematics(m, d)
        q = pin.neutral(model)
        q[:3] = demo_record.base_position[k]
        w, x, y, z = demo_record.base_quaternion[k]
        q[3:7] = np.array([x, y, z, w]) / math.sqrt(w * w + x * x + y * y + z * z)
        for name in model.names[2:]:
            q[model.joints[model.getJointId(name)].idx_q] = demo_record.q[k, demo_record.joint_names.index(name)]
        pin.framesForwardKinematics(model, data, q)
        for link in ("link1", "link4", "racket"):
            placement = data.oMf[model.getFrameId(link)]
            body = m.body(link).id
            assert np.allclose(placement.translation, d.xpos[body], atol=1e-9), (k, link)
            assert np.allclose(placement.rotation, d.xmat[body].reshape(3, 3), atol=1e-9), (k, link)


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d.update(format="something"), "format"),
    (lambda d: d.update(version=99), "version"),
    (lambda d: d.update(q=d["q"][:-1]), "q"),
    (lambda d: d.pop("ball_position"), "ball_position"),
    # every field is checked as any other input: NaN, null, strings, wrong types, wrong shapes
    (lambda d: d["time"].__setitem__(3, math.nan), r"time: must be finite, got time\[3\] = nan"),
    (lambda d: d["time"].__setitem__(3, None), r"time\[3\] must be a real number"),
    (lambda d: d["time"].__setitem__(3, "1.0"), "time must be a real number or array, got a string"),
    (lambda d: d.update(time=d["time"][::-1]), "time: must be non-decreasing"),
    (lambda d: d.update(time=1.0), "time: must be a list of frame times"),
    (lambda d: d.update(plan_time=1.0), "plan_time: shape"),
    (lambda d: d["base_position"][2].__setitem__(0, math.inf), "base_position: must be finite"),
    (lambda d: d["base_quaternion"].__setitem__(2, [0.0, 0.0, 0.0, 0.0]), "base_quaternion: a row is the zero"),
    (lambda d: d["q"][2].__setitem__(0, math.nan), "q: must be finite"),
    (lambda d: d["ball_position"][2].__setitem__(0, math.nan), "ball_position: must be finite"),
    (lambda d: d["plan_cog"][0].__setitem__(0, math.nan), "plan_cog: must be finite"),
    (lambda d: d.update(ball_radius=-1), "ball_radius: must be > 0"),
    (lambda d: d.update(ball_radius="x"), "ball_radius: must be a finite number"),
    (lambda d: d.update(planned_hit_time=None), "planned_hit_time: must be a finite number"),
    (lambda d: d.update(racket_speed="fast"), "racket_speed: must be a finite number or null"),
    (lambda d: d.update(contact_point=[1.0, 2.0]), "contact_point: must be 3 numbers or null"),
    (lambda d: d.update(joint_names=[1, 2, 3, 4]), "joint_names: must be a list of strings"),
    (lambda d: d.update(urdf_path=5), "urdf_path: must be a string"),
    (lambda d: d.update(hit="yes"), "hit: must be true or false"),
    (lambda d: d.update(candidates_feasible=["no"] * len(d["candidates_feasible"])), "candidates_feasible: must be"),
    (lambda d: d["phases"][0].__setitem__(1, math.nan), r"phases\[0\] start: must be a finite number"),
    (lambda d: d.update(phases=[["a"]]), r"phases: must be a list of \[name, start, end\]"),
    (lambda d: d["phases"][0].__setitem__(0, 3), r"phases\[0\]: the name must be a string"),
    (lambda d: d.update(slow_motion_window=[5.0, 1.0]), "slow_motion_window: must be"),
    (lambda d: d.update(metrics=None), "metrics: must be an object"),
    (lambda d: d.update(zzz=1), "unknown field 'zzz'"),
    (lambda d: d.pop("hit"), "missing field 'hit'"),
    (lambda d: d.update(version=True), "version True"),
])
def test_bad_run_file_is_refused_by_name(demo_record, tmp_path, edit, needle):
    data = json.loads(json.dumps(demo_record.to_dict()))
    edit(data)
    path = tmp_path / "bad.run.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=needle):
        RunRecord.load(path)


def test_a_record_from_python_numbers_of_numpy_loads(demo_record):
    """from_dict of a dict built in Python (not read from JSON): numpy scalars are numbers."""
    data = demo_record.to_dict()
    data["racket_speed"], data["planned_hit_time"] = np.float64(4.5), np.float64(1.9)
    record = RunRecord.from_dict(data)
    assert record.racket_speed == 4.5 and type(record.planned_hit_time) is float
    data["ball_radius"] = 10**400
    with pytest.raises(ValueError, match="ball_radius"):
        RunRecord.from_dict(data)


def test_a_phase_name_cannot_end_the_pages_script(demo_record, tmp_path):
    """A phase name is text from the file: written into the page's script as JSON, a "</script>"
    in it must not close the script (the page's JSON escapes "<")."""
    from aerialswing.viz.replay import write_replay

    data = json.loads(json.dumps(demo_record.to_dict()))
    data["phases"][0][0] = "</script><script>alert(1)</script>"
    record = RunRecord.from_dict(data)
    html = write_replay(record, tmp_path / "r.html").read_text()
    assert "alert(1)" in html and "<script>alert(1)" not in html


def test_missing_or_broken_file(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        RunRecord.load(tmp_path / "nope.json")
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        RunRecord.load(tmp_path / "x.json")


def test_phases_follow_the_racket(demo_swing):
    """Sampled densely: the racket is still (q_dot = 0) while only the approach goes on, moves
    during the backswing, speeds up through the swing; phases tile [0, inf) in order."""
    _, run, _ = demo_swing
    plan = run.plan
    hit = run.metrics["contact_time_s"]
    phases = swing_phases(plan, hit)
    names = [p.name for p in phases]
    assert names == ["approach + backswing", "approach", "swing", "hit", "recovery", "hover"]
    assert phases[0].start == 0.0 and math.isinf(phases[-1].end)
    assert all(a.end == b.start for a, b in zip(phases, phases[1:]))
    by_name = {p.name: p for p in phases}
    assert by_name["hit"].start == pytest.approx(hit - HIT_WINDOW[0])
    assert by_name["recovery"].end == pytest.approx(plan.duration)
    r = plan.racket_joint
    for t in np.linspace(0.0, plan.duration + 1.0, 2000):
        rate = abs(plan.sample(t).q_dot[r])
        name = phase_at(phases, t)
        if name == "approach":
            assert rate < 1e-9, t
        if name == "approach + backswing" and 0.2 < t < by_name["approach"].start - 0.2:
            assert rate > 1e-3, t
    swing = np.linspace(by_name["swing"].start, by_name["swing"].end, 50)
    rates = [abs(plan.sample(t).q_dot[r]) for t in swing]
    assert np.all(np.diff(rates) >= -1e-12) and rates[-1] > 1.0
