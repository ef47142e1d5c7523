"""``aerialswing plan`` writes a loadable plan.json and a plan.png, feasible or not; exit codes
0 (feasible), 3 (valid input, no feasible plan), 2 (bad input, nothing written)."""

import json

import numpy as np
import pytest

from aerialswing.cli import main
from cli_helpers import cli
from aerialswing.planning import SwingPlan


def test_plan_command_writes_json_and_png(tmp_path, capsys):
    out = tmp_path / "plan"
    rc = main(["plan", "--ball", "1.5", "0.5", "1.4", "--candidates", "800", "--threads", "1",
               "--out", str(out), "--json"])
    assert rc == 0
    plan = SwingPlan.from_json((out / "plan.json").read_text())
    assert plan.status == "ok" and plan.candidates == 800
    png = (out / "plan.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20000
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "ok" and summary["sweet_spot_speed_mps"] > 0
    # the hit-speed objective: achieved (from the model, along the ball direction) and asked for
    assert summary["hit_speed_mps"] == round(plan.hit_speed, 3) > 0
    assert summary["hit_speed_target_mps"] == round(plan.hit_speed_target, 3) > 0
    assert summary["hit_speed_met"] == (plan.hit_speed >= plan.hit_speed_target)


def test_plan_command_infeasible_exit_code_and_files(tmp_path, capsys):
    out = tmp_path / "low"
    rc = main(["plan", "--ball", "1.5", "0.5", "0.3", "--candidates", "500", "--threads", "1",
               "--out", str(out), "--json"])
    assert rc == 3
    assert SwingPlan.from_json((out / "plan.json").read_text()).status == "halfspace"
    assert (out / "plan.png").exists()
    assert json.loads(capsys.readouterr().out)["status"] == "halfspace"



@pytest.mark.parametrize("ball, needle", [
    (["1", "2", "nan"], "argument --ball: must be finite, got nan"),
    (["1.5", "0.5", "0.01"], "inside the floor"),            # the floor check of simulate
    (["1.5", "0.5", "0.25"], "too close to the floor"),
    (["0", "0", "1.5"], "at the robot's own start position: the hit direction cannot be derived "
                        "from it, give --hit-direction X Y Z"),
])
def test_plan_command_bad_ball(ball, needle, tmp_path, capsys):
    out = tmp_path / "x"
    assert cli(["plan", "--ball", *ball, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert not out.exists()      # refused before anything was written


@pytest.mark.parametrize("command", ["plan", "simulate"])
def test_a_start_too_close_to_the_floor_is_bad_input_for_both(command, tmp_path, capsys):
    """``plan --start 0 0 0.1`` planned and exited 3 ('halfspace'), ``simulate`` refused it
    (exit 2): both refuse it now, with one message."""
    out = ["--out", str(tmp_path / "x")] if command == "plan" else ["--json", str(tmp_path / "m.json")]
    assert cli([command, "--ball", "1.8", "0.6", "1.6", "--start", "0", "0", "0.1", *out]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"aerialswing {command}: --start at z = 0.100 m is too close to the floor (z >= 0.3 m)"


def test_plan_command_out_of_reach(tmp_path, capsys):
    """A ball beyond reach: exit 3, and the summary says "out of reach" (not a limit's name)."""
    out = tmp_path / "far"
    assert cli(["plan", "--ball", "40", "0", "1.6", "--candidates", "200", "--out", str(out), "--json"]) == 3
    summary = json.loads(capsys.readouterr().out)
    assert summary["status"] == "out_of_reach" and summary["message"].startswith("out of reach")
    assert (out / "plan.png").exists()


def test_plan_command_hit_direction(tmp_path, capsys):
    out = tmp_path / "dir"
    rc = cli(["plan", "--ball", "1.5", "0.5", "1.4", "--hit-direction", "2", "0", "0.2",
              "--candidates", "800", "--threads", "1", "--out", str(out)])
    plan = SwingPlan.from_json((out / "plan.json").read_text())
    want = np.array([2.0, 0.0, 0.2]) / np.linalg.norm([2.0, 0.0, 0.2])
    assert np.allclose(plan.hit_direction, want, rtol=0, atol=1e-15)
    assert rc == (0 if plan.feasible else 3)
    assert cli(["plan", "--ball", "1.5", "0.5", "1.4", "--hit-direction", "0", "0", "0",
                "--out", str(tmp_path / "zero")]) == 2
    assert "--hit-direction: must not be the zero vector" in capsys.readouterr().err


def test_plan_command_prints_aligned_text_like_simulate(tmp_path, capsys):
    """Without --json: one ``  name  value`` line per summary field, the values in one column,
    the same layout as ``simulate``'s metrics (aerialswing.textsummary)."""
    rc = main(["plan", "--ball", "1.5", "0.5", "1.4", "--candidates", "400", "--threads", "1",
               "--out", str(tmp_path / "p")])
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("planned swing to the ball at (1.5, 0.5, 1.4)")
    rows = lines[1:]
    assert {r.split()[0] for r in rows} >= {"status", "candidates", "hit_time_s", "sweet_spot_speed_mps"}
    columns = {len(r) - len(r[2:].split(" ", 1)[1].lstrip()) for r in rows}
    assert len(columns) == 1                                  # every value starts in the same column
    status = next(r for r in rows if r.split()[0] == "status")
    assert status.split()[1] == "ok"


@pytest.mark.parametrize("argv, values", [
    (["plan", "--ball", "1.8", "-6e-1", "1.6"], {"ball": [1.8, -0.6, 1.6]}),
    (["plan", "--ball", "1.8", "0.6", "1.6", "--start", "-1E+0", "-.5e0", "1.5"], {"start": [-1.0, -0.5, 1.5]}),
    (["simulate", "--throw", "4", "0", "1.5", "-4e0", "0", "3"], {"throw": [4.0, 0.0, 1.5, -4.0, 0.0, 3.0]}),
    (["sweep", "--arena", "-3e0", "3", "-3", "3", "0", "3"], {"arena": [-3.0, 3.0, -3.0, 3.0, 0.0, 3.0]}),
])
def test_negative_numbers_with_an_exponent_are_numbers(argv, values):
    """argparse (Python 3.11) took "-6e-1" for an unknown option: "expected 3 arguments"."""
    from aerialswing.cli import _parser

    args = _parser().parse_args(argv)
    assert {k: getattr(args, k) for k in values} == values


@pytest.mark.parametrize("text", ["-inf", "-NaN"])
def test_negative_inf_and_nan_are_refused_as_not_finite(text, capsys):
    assert cli(["plan", "--ball", "1.8", text, "1.6"]) == 2
    assert f"must be finite, got {text}" in capsys.readouterr().err
