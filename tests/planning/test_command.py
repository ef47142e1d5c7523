"""``aerialswing plan`` writes a loadable plan.json and a plan.png, feasible or not."""

import json

from aerialswing.cli import main
from aerialswing.planning import SwingPlan


def test_plan_command_writes_json_and_png(tmp_path, capsys):
    out = tmp_path / "plan"
    rc = main(["plan", "--ball", "1.5", "0.5", "1.4", "--candidates", "800", "--threads", "1",
               "--out", str(out)])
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
               "--out", str(out)])
    assert rc == 2
    assert SwingPlan.from_json((out / "plan.json").read_text()).status == "halfspace"
    assert (out / "plan.png").exists()
    assert json.loads(capsys.readouterr().out)["status"] == "halfspace"


def test_plan_command_bad_ball(tmp_path, capsys):
    assert main(["plan", "--ball", "1", "2", "nan", "--out", str(tmp_path / "x")]) == 1
    assert "ball_position" in capsys.readouterr().out
