"""The thrown ball at the command line (issue 13 §5): ``simulate --throw``, ``sweep --throws``,
``demo --throw``; bad input is one line and exit code 2, before any simulation."""

import json

import pytest

from cli_helpers import cli
from aerialswing.planning import SwingPlan
from aerialswing.sim.record import RunRecord
from aerialswing.sim.throw_command import DEMO_THROW
from aerialswing.sim.throws import sample_throws



@pytest.mark.parametrize("argv, needle", [
    (["--throw", "1", "2", "3", "4", "5", "nan"], "must be finite, got nan"),
    (["--throw", "1", "2", "3", "4", "5"], "expected 6 arguments"),
    (["--throw", "5", "0", "-1", "-4", "0", "5"], "below the floor"),
    (["--throw", "0.2", "0", "1.5", "-4", "0", "5"], "within 1 m of the robot"),
    (["--throw", "8", "0", "1.5", "-400", "0", "5"], "exceeds 60 m/s"),
    (["--throw", "8", "0", "1.5", "-4", "0", "5", "--drag-coefficient", "-1"], "--drag-coefficient"),
    (["--throw", "8", "0", "1.5", "-4", "0", "5", "--ball", "1", "0", "1.5"], "not allowed with"),
    (["--throw", "8", "0", "1.5", "-4", "0", "5", "--yaw", "0.3"], "--yaw: not used with --throw"),
])
def test_bad_throws_are_one_line_and_exit_2(argv, needle, capsys):
    assert cli(["simulate", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert needle in err[-1] and "Traceback" not in "\n".join(err)


def test_simulate_a_throw_writes_its_metrics(tmp_path, capsys):
    """The demo throw through ``simulate --throw``: the metrics the issue names, consistent with
    each other (a hit has a contact time after the launch, replan percentiles are ordered)."""
    count, seed, index = DEMO_THROW
    t = sample_throws(count, seed)[index]
    argv = ["simulate", "--throw", *(repr(float(x)) for x in [*t.launch_position, *t.launch_velocity]),
            "--drag-coefficient", repr(float(t.drag_coefficient)), "--no-progress", "--json", str(tmp_path / "m.json"),
            "--replay", str(tmp_path / "r.html")]
    assert cli(argv) == 0
    m = json.loads((tmp_path / "m.json").read_text())
    # the replay's run file holds the same run: its metrics are the JSON's
    record = RunRecord.load(tmp_path / "r.run.json")
    assert (tmp_path / "r.html").stat().st_size > 0 and record.metrics["hit"] == m["hit"]
    assert record.metrics["replans"] == m["replans"]
    for key in ("replans", "replan_ms_p50", "replan_ms_p99", "first_plan_s", "prediction_error_at_hit_m",
                "observations_rejected", "time_to_hit_s", "excursion_m", "racket_speed_mps",
                "ball_launch_direction_error_deg"):
        assert key in m, key
    assert m["hit"] and m["replan_ms_p50"] <= m["replan_ms_p99"]
    assert 0.0 < m["time_to_hit_s"] < 2.5 and m["first_plan_s"] < m["time_to_hit_s"]
    assert "replans" in capsys.readouterr().out


def test_sweep_throws_json_rows_and_aggregate(tmp_path):
    assert cli(["sweep", "--throws", "--n", "2", "--seed", "3", "--workers", "1", "--no-progress",
                "--json", str(tmp_path / "s.json")]) == 0
    data = json.loads((tmp_path / "s.json").read_text())
    rows, agg = data["rows"], data["aggregate"]
    assert [r["index"] for r in rows] == [0, 1] and agg["n"] == 2
    assert agg["hit_rate"] == sum(bool(r["hit"]) for r in rows) / 2
    assert agg["crash_rate"] == sum(bool(r["crashed"]) for r in rows) / 2
    # the launches are the envelope's for that seed
    for r, t in zip(rows, sample_throws(2, 3)):
        assert r["launch_position"] == pytest.approx(t.launch_position.tolist(), abs=0)
    # wall-clock figures only in the timing section
    assert "replan_ms_p99" not in rows[0] and "replan_ms_p99" in data["timing"]["rows"][0]


def test_sweep_throws_replays_are_the_rows_runs(tmp_path):
    """``--replay-dir``: a replay per throw the robot planned (None in the row otherwise); the
    frames it records change nothing else in the rows, and each run file's metrics are its row's."""
    base = ["sweep", "--throws", "--n", "6", "--seed", "0", "--workers", "2", "--no-progress"]   # throw 3: the demo throw
    assert cli([*base, "--json", str(tmp_path / "plain.json")]) == 0
    assert cli([*base, "--json", str(tmp_path / "replayed.json"), "--replay-dir", str(tmp_path / "r")]) == 0
    plain = json.loads((tmp_path / "plain.json").read_text())["rows"]
    replayed = json.loads((tmp_path / "replayed.json").read_text())["rows"]
    assert {r["status"] for r in plain} == {"ok", "no_plan"}      # both kinds of row are checked
    for a, b in zip(plain, replayed):
        path = b.pop("replay")
        assert a == b
        if a["status"] == "ok":
            record = RunRecord.load(path[:-len(".html")] + ".run.json")
            assert record.metrics["hit"] == a["hit"] and record.metrics["replans"] == a["replans"]
        else:
            assert path is None


def test_sweep_throws_refuses_fixed_ball_options(capsys):
    assert cli(["sweep", "--throws", "--n", "2", "--arena", "-1", "1", "-1", "1", "0", "3"]) == 2
    assert "not used with --throws" in capsys.readouterr().err


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "--throw", "8", "0", "1.5", "-4", "0", "5", "--mass-scale", "2"], "--mass-scale: not used with --throw"),
    (["simulate", "--throw", "8", "0", "1.5", "-4", "0", "5", "--wind", "3", "0", "0", "--gust", "1"],
     "--wind, --gust: not used with --throw"),
    (["simulate", "--throw", "8", "0", "1.5", "-4", "0", "5", "--camera", "follow"], "--camera: not used with --throw"),
    (["simulate", "--throw", "8", "0", "1.5", "-4", "0", "5", "--json", "same.json", "--replay", "same.json"],
     "--replay"),
    (["sweep", "--throws", "--n", "1", "--thrust-scale", "0.9", "1", "1", "1"], "--thrust-scale: not used with --throws"),
    (["demo", "--throw", "--no-video", "--ball", "1", "0", "1.5"], "--ball: not used with --throw"),
    (["demo", "--throw", "--no-video", "--arena", "-3", "3", "-3", "3", "0", "3"], "--arena: not used with --throw"),
    (["demo", "--throw", "--no-video", "--camera", "follow"], "--camera: not used with --throw"),
])
def test_throw_commands_refuse_options_they_would_ignore(argv, needle, tmp_path, capsys):
    """An option the thrown ball's commands do not use (the perturbations, the fixed ball's
    ball, arena and camera) is bad input, not silently dropped: exit 2 before any simulation."""
    assert cli([*argv, *(["--out", str(tmp_path / "demo")] if argv[0] == "demo" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert needle in err[-1] and "Traceback" not in "\n".join(err)
    assert not (tmp_path / "demo").exists()


def test_demo_throw_writes_its_outputs(tmp_path):
    out = tmp_path / "demo"
    assert cli(["demo", "--throw", "--no-video", "--no-progress", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"metrics.json", "plan.json", "plan.png", "flight.png",
                                               "replay.html", "replay.run.json"}
    assert json.loads((out / "metrics.json").read_text())["hit"]
    # the replay's planned hit is the saved plan's hit (plan.json: the last plan the robot took)
    plan = SwingPlan.from_json((out / "plan.json").read_text())
    record = RunRecord.load(out / "replay.run.json")
    assert record.planned_hit_point == pytest.approx(plan.sweet_spot_at_hit[0], abs=1e-12)


def test_sweep_throws_results_do_not_depend_on_the_workers(tmp_path):
    """The replanner's latency is a fixed budget, so a throw's result does not depend on the
    wall clock: the same rows and aggregate on one worker and on two."""
    out = []
    for workers in (1, 2):
        path = tmp_path / f"w{workers}.json"
        assert cli(["sweep", "--throws", "--n", "2", "--seed", "5", "--workers", str(workers), "--no-progress",
                    "--json", str(path)]) == 0
        data = json.loads(path.read_text())
        out.append((data["rows"], data["aggregate"]))
    assert out[0] == out[1]


@pytest.mark.parametrize("kwargs, needle", [
    (dict(launch_position=(8.0, float("nan"), 1.5)), "launch_position: must be finite, got [8.0, nan, 1.5]"),
    (dict(launch_position=(8.0, "x", 1.5)), "launch_position"),
    (dict(launch_position=(8.0, 0.0)), "launch_position"),
    (dict(launch_position=(0.5, 0.0, 1.5)), "within 1 m"),
    (dict(launch_velocity=(-100.0, 0.0, 5.0)), "exceeds 60 m/s"),
    (dict(drag_coefficient="0.5"), "drag_coefficient"),
    (dict(drag_coefficient=True), "drag_coefficient"),
    (dict(aim_time=0.0), "aim_time"),
    (dict(launch_time=-1.0), "launch_time"),
    (dict(seed=-1), "seed"),
])
def test_simulate_throw_bad_input_names_the_argument(kwargs, needle):
    from aerialswing.sim.throw import simulate_throw

    args = {"launch_position": (8.0, 0.0, 1.5), "launch_velocity": (-5.0, 0.0, 6.0), **kwargs}
    with pytest.raises(ValueError) as error:
        simulate_throw(args.pop("launch_position"), args.pop("launch_velocity"), **args)
    assert needle in str(error.value)


def test_simulate_throw_leaves_the_callers_run_config_alone():
    from aerialswing.sim.runner import RunConfig
    from aerialswing.sim.throw import simulate_throw

    cfg = RunConfig(seed=3)
    before = dict(cfg.__dict__)
    simulate_throw((8.0, 0.0, 1.5), (-5.0, 0.0, 6.0), seed=3, run_config=cfg, aim_time=0.3)
    assert cfg.__dict__ == before
