"""The simulate command: output file, and clear errors with a non-zero exit for bad input."""

import json
import math

import pytest

from aerialswing.cli import main


@pytest.mark.parametrize("ball, needle", [
    (["1.5", "0.5", "0.01"], "inside the floor"),
    (["1.5", "nan", "1.5"], "finite"),
    (["40", "0", "1.6"], "no feasible swing"),
])
def test_bad_ball_gives_message_and_exit_2(ball, needle, capsys):
    assert main(["simulate", "--ball", *ball, "--no-progress"]) == 2
    assert needle in capsys.readouterr().err


def test_simulate_writes_metrics_json(tmp_path, robot_model):
    path = tmp_path / "m.json"
    assert main(["simulate", "--ball", "-0.9", "1.4", "1.3", "--seed", "2", "--json", str(path), "--no-progress"]) == 0
    m = json.loads(path.read_text())
    assert m["hit"] is True and m["crashed"] is False
    assert math.isfinite(m["racket_speed_mps"])
