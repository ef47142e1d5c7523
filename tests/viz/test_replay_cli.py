"""The CLI around the replay: ``replay RUN.json`` rebuilds the same file from the saved run;
``simulate --start/--yaw/--candidates/--replay``; ``demo --ball --no-video``; bad input exits 2."""

import math

import numpy as np
import pytest

from aerialswing.cli import main
from aerialswing.sim.record import RunRecord


def _scene(path):
    """The replay's page with its meshcat commands decoded and their random UUIDs blanked."""
    import re

    from test_replay_html import _commands

    def strip(x):
        if isinstance(x, dict):
            return {k: ("-" if k in ("uuid", "geometry", "material") and isinstance(v, str) else strip(v))
                    for k, v in x.items()}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x

    html = path.read_text()
    page = re.sub(r"var COMMANDS = \[.*?\];", "", html, flags=re.S)
    return page, strip(_commands(html))


def test_replay_rebuilds_the_same_file(demo_swing, tmp_path, capsys):
    from aerialswing.sim.command import _write_replay, run_path_for

    model, run, diagnostics = demo_swing
    first = _write_replay(run, model, diagnostics, tmp_path / "replay.html", quiet=True)
    run_file = run_path_for(first)
    assert run_file.name == "replay.run.json" and run_file.exists()
    assert main(["replay", str(run_file), "--out", str(tmp_path / "again.html")]) == 0
    reference = _scene(first)
    assert _scene(tmp_path / "again.html") == reference
    first.unlink()
    assert main(["replay", str(run_file)]) == 0                # default: beside the run file
    assert _scene(tmp_path / "replay.html") == reference
    assert "replay ->" in capsys.readouterr().out


def test_replay_of_a_missing_or_foreign_file_exits_2(tmp_path, capsys):
    assert main(["replay", str(tmp_path / "none.run.json")]) == 2
    assert "cannot read" in capsys.readouterr().err
    (tmp_path / "m.json").write_text('{"hit": true}')
    assert main(["replay", str(tmp_path / "m.json")]) == 2
    assert "not an 'aerialswing-run' file" in capsys.readouterr().err


def test_replay_to_an_unwritable_out_exits_2(demo_record, tmp_path, capsys):
    """``--out`` is checked as every command's output path: a folder, or a path under a file, is
    bad input (exit 2, one line), not an internal error after the scene is built."""
    run_file = demo_record.save(tmp_path / "r.run.json")
    for out in (tmp_path, run_file / "x.html"):
        assert main(["replay", str(run_file), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("aerialswing replay: --out:"), err


def test_simulate_start_yaw_candidates_reach_the_run(tmp_path, capsys):
    html = tmp_path / "r.html"
    rc = main(["simulate", "--ball", "1.5", "0.5", "1.5", "--start", "0.2", "0.1", "1.4", "--yaw", "0.9",
               "--candidates", "600", "--replay", str(html), "--no-progress"])
    assert rc == 0
    assert "from (0.2, 0.1, 1.4)" in capsys.readouterr().out
    record = RunRecord.load(tmp_path / "r.run.json")
    assert np.allclose(record.plan_cog[0], (0.2, 0.1, 1.4))
    w, x, y, z = record.base_quaternion[0]
    assert math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) == pytest.approx(0.9, abs=1e-6)
    assert html.exists() and html.stat().st_size > 500_000


def _exit_code(argv) -> int:
    """``main``'s exit code, argparse's own errors (SystemExit) included."""
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def test_simulate_bad_start_and_candidates_exit_2(capsys):
    assert _exit_code(["simulate", "--ball", "1.5", "0.5", "1.5", "--start", "0", "0", "0.1",
                       "--no-progress"]) == 2
    assert "--start" in capsys.readouterr().err
    assert _exit_code(["simulate", "--ball", "1.5", "0.5", "1.5", "--candidates", "0",
                       "--no-progress"]) == 2
    assert "--candidates" in capsys.readouterr().err
    assert _exit_code(["simulate", "--ball", "1.5", "0.5", "1.5", "--yaw", "nan", "--no-progress"]) == 2
    assert "--yaw" in capsys.readouterr().err


def test_demo_ball_no_video(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--ball", "-0.9", "1.4", "1.3", "--no-video", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "ball at (-0.9, 1.4, 1.3) m" in text
    for name in ("metrics.json", "plan.json", "plan.png", "flight.png", "replay.html", "replay.run.json"):
        assert (out / name).exists(), name
    assert not (out / "swing.mp4").exists()
    assert np.allclose(RunRecord.load(out / "replay.run.json").ball_position[0], (-0.9, 1.4, 1.3))


def test_sweep_writes_one_replay_per_planned_swing(tmp_path, capsys):
    import json

    folder = tmp_path / "replays"
    assert main(["sweep", "--n", "2", "--seed", "3", "--replay-dir", str(folder), "--json", str(tmp_path / "s.json"),
                 "--no-progress"]) == 0
    rows = json.loads((tmp_path / "s.json").read_text())["rows"]
    planned = [r for r in rows if r["status"] == "ok"]
    assert planned, "no planned swing in this sweep: choose another seed"
    for r in planned:
        record = RunRecord.load(folder / f"swing_{r['index']:03d}.run.json")
        assert np.allclose(record.ball_position[0], r["ball_position"])
        assert r["replay"] == str(folder / f"swing_{r['index']:03d}.html")
    assert sorted(p.name for p in folder.glob("*.html")) == [f"swing_{r['index']:03d}.html" for r in planned]


def test_replay_of_a_run_from_another_checkout(demo_record, tmp_path, capsys):
    """The run file names the URDF by its absolute path; where that is gone, the packaged
    description of the same name is used (and said); an unknown one is an error."""
    import dataclasses

    moved = dataclasses.replace(demo_record, urdf_path="/elsewhere/checkout/hydrus.urdf")
    moved.save(tmp_path / "m.run.json")
    assert main(["replay", str(tmp_path / "m.run.json")]) == 0
    assert "using the packaged" in capsys.readouterr().err
    assert (tmp_path / "m.html").exists()
    dataclasses.replace(demo_record, urdf_path="/elsewhere/robot.urdf").save(tmp_path / "u.run.json")
    assert main(["replay", str(tmp_path / "u.run.json")]) == 2
    assert "urdf_path" in capsys.readouterr().err
