"""The command line: clear one-line errors and documented exit codes for anything a user can type
(issue 14 §3): 2 bad input, 3 no feasible plan, 1 internal error (--debug: the traceback);
output paths checked before the work starts."""

import json
import math
import os
import subprocess
import sys

import pytest

import aerialswing
from aerialswing.cli import main
from cli_helpers import cli
from aerialswing.cli_support import BadOutput, output_file, output_folder, run_guarded



@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "afile"
    path.write_text("not a folder\n")
    return path


@pytest.mark.parametrize("ball, code, needle", [
    (["1.5", "0.5", "0.01"], 2, "inside the floor"),
    (["1.5", "0.5", "0.2"], 2, "too close to the floor"),
    (["1.5", "nan", "1.5"], 2, "must be finite, got nan"),
    (["1.5", "inf", "1.5"], 2, "must be finite, got inf"),
    (["1.5", "x", "1.5"], 2, "must be a number, got 'x'"),
    (["0", "0", "1.5"], 2, "the robot's own start position"),
    (["0", "0", "2.0"], 2, "straight above or below the start"),
    (["40", "0", "1.6"], 3, "out of reach"),
])
def test_simulate_bad_ball_gives_one_line_and_exit_code(ball, code, needle, capsys):
    assert cli(["simulate", "--ball", *ball, "--no-progress"]) == code
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("aerialswing")


@pytest.mark.parametrize("argv, needle", [
    (["primitives-demo", "--n", "-1"], "argument --n: must be an integer in [1, 10000000], got -1"),
    (["primitives-demo", "--n", str(10**11)], "argument --n: must be an integer in [1, 10000000]"),
    (["primitives-demo", "--n", "1e3"], "argument --n: must be an integer, got '1e3'"),
    (["primitives-demo", "--threads", "0"], "argument --threads: must be an integer in [1, 4096]"),
    (["primitives-demo", "--threads", str(2**31)], "argument --threads"),
    (["primitives-demo", "--seed", "-1"], "argument --seed: must be an integer in [0, "),
    (["sweep", "--seed", "-5"], "argument --seed: must be an integer in [0, "),
    (["sweep", "--n", str(10**11)], "argument --n: must be an integer in [1, 100000]"),
    (["sweep", "--n", "0"], "argument --n: must be an integer in [1, 100000]"),
    (["plan", "--ball", "1", "2", "3", "--candidates", str(10**11)], "argument --candidates"),
    (["plan", "--ball", "1", "2", "3", "--yaw", "nan"], "argument --yaw: must be finite"),
    (["plan", "--ball", "1", "2", "3", "--hit-direction", "1", "0"], "--hit-direction"),
    (["simulate", "--ball", "1", "2", "3", "--seed", "-1"], "argument --seed"),
    (["demo", "--seed", "x"], "argument --seed: must be an integer, got 'x'"),
    (["plan", "--ball", "1.8", "0.6", "1.6", "--battery-voltage", "21"],
     "--battery-voltage: 21.0 V is outside the motor table's 22.2 .. 25.2 V"),
    (["simulate", "--ball", "1.8", "0.6", "1.6", "--battery-voltage", "26"], "--battery-voltage: 26.0 V"),
    (["sweep", "--n", "2", "--battery-voltage", "nan"], "argument --battery-voltage: must be finite"),
    (["demo", "--battery-voltage", "12", "--no-video"], "--battery-voltage: 12.0 V"),
])
def test_arguments_refused_before_any_work(argv, needle, capsys):
    assert cli(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_no_traceback_in_a_real_process():
    """The same through the console entry point, as a user runs it (on main: a ValueError
    traceback from numpy's seeding / the threads check)."""
    for argv in (["primitives-demo", "--n", "-1"], ["sweep", "--seed", "-5"]):
        out = subprocess.run([sys.executable, "-m", "aerialswing", *argv], capture_output=True,
                             text=True)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr


@pytest.mark.parametrize("kind", ["a file", "under /proc", "read-only /sys", "file parent"])
def test_unwritable_outputs_are_refused_before_the_work(kind, a_file, tmp_path, capsys):
    target = {"a file": str(a_file), "under /proc": "/proc/aerialswing-missing/out",
              "read-only /sys": "/sys", "file parent": str(a_file / "sub")}[kind]
    assert os.path.exists("/proc") and os.path.isdir("/sys")
    for argv in (["plan", "--ball", "1.5", "0.5", "1.4", "--out", target],
                 ["demo", "--out", target],
                 ["simulate", "--ball", "1.5", "0.5", "1.4", "--json", target + "/m.json"],
                 ["simulate", "--ball", "1.5", "0.5", "1.4", "--video", target + "/v.mp4"],
                 ["sweep", "--n", "1", "--json", target + "/s.json"]):
        assert cli([*argv, *(["--no-progress"] if argv[0] != "plan" else [])]) == 2, argv
        captured = capsys.readouterr()
        assert "--out" in captured.err or "--json" in captured.err or "--video" in captured.err
        assert "Traceback" not in captured.err
        # refused before the work: nothing planned or simulated, nothing printed on stdout
        assert captured.out == ""


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders; the /sys case "
                                              "covers a folder root cannot write")
def test_read_only_folder_is_refused(tmp_path, capsys):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        assert cli(["plan", "--ball", "1.5", "0.5", "1.4", "--out", str(folder)]) == 2
        assert "--out: cannot write" in capsys.readouterr().err
    finally:
        folder.chmod(0o700)


def test_output_paths_create_their_folders(tmp_path):
    assert output_folder("--out", tmp_path / "a" / "b").is_dir()
    path = output_file("--video", tmp_path / "c" / "d" / "v.mp4")
    assert path.parent.is_dir() and not path.exists()
    assert output_file("--json", None) is None
    with pytest.raises(BadOutput, match="is a folder, not a file"):
        output_file("--json", tmp_path)


def test_internal_error_is_one_line_and_debug_shows_the_traceback(monkeypatch, capsys):
    def boom(*args, **kwargs):
        raise RuntimeError("the kernel fell over\nsecond line")

    monkeypatch.setattr(sys.modules["aerialswing.primitives.demo"], "run", boom)
    assert cli(["primitives-demo", "--n", "10"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["aerialswing primitives-demo: internal error: RuntimeError: the kernel fell "
                   "over (run with --debug for the traceback)"]
    with pytest.raises(RuntimeError, match="the kernel fell over"):
        main(["--debug", "primitives-demo", "--n", "10"])
    with pytest.raises(RuntimeError, match="the kernel fell over"):
        main(["primitives-demo", "--n", "10", "--debug"])


def test_out_of_memory_is_an_internal_error_line(capsys):
    def hungry(_):
        raise MemoryError()

    assert run_guarded("plan", hungry, None, debug=False) == 1
    assert capsys.readouterr().err.strip() == ("aerialswing plan: internal error: MemoryError "
                                               "(run with --debug for the traceback)")


def test_version(capsys):
    assert cli(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"aerialswing {aerialswing.__version__}"


def test_simulate_writes_metrics_json_into_new_folders(tmp_path, robot_model):
    path = tmp_path / "new" / "sub" / "m.json"
    assert cli(["simulate", "--ball", "-0.9", "1.4", "1.3", "--seed", "2", "--json", str(path),
                "--no-progress"]) == 0
    m = json.loads(path.read_text())
    assert m["hit"] is True and m["crashed"] is False
    assert math.isfinite(m["racket_speed_mps"])


def test_a_closed_stdout_stops_quietly_with_141(monkeypatch, capsys):
    """``aerialswing plan ... | head``: the reader went away; no message, the SIGPIPE status."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    closed = open(write_end, "w", buffering=1)
    monkeypatch.setattr(sys, "stdout", closed)

    def prints(_):
        print("plan: ok in 12 ms, hit at t = 2.00 s")
        return 0

    try:
        assert run_guarded("plan", prints, None, debug=False) == 141
        assert capsys.readouterr().err == ""
        print("after the pipe broke")      # stdout now goes to /dev/null: no second error
        sys.stdout.flush()
    finally:
        monkeypatch.undo()
        closed.close()


def test_a_broken_pipe_to_a_worker_is_an_internal_error(capsys):
    def worker_gone(_):
        raise BrokenPipeError(32, "Broken pipe")

    assert run_guarded("sweep", worker_gone, None, debug=False) == 1
    assert "internal error: BrokenPipeError" in capsys.readouterr().err


def test_a_numerical_failure_is_an_internal_error_not_bad_input(capsys):
    """numpy's LinAlgError is a ValueError: it was reported as bad input (exit 2) with numpy's
    bare message; no input check raises it, so it is an internal error."""
    import numpy as np

    def singular(_):
        raise np.linalg.LinAlgError("Singular matrix")

    assert run_guarded("plan", singular, None, debug=False) == 1
    assert capsys.readouterr().err.strip() == ("aerialswing plan: internal error: LinAlgError: "
                                               "Singular matrix (run with --debug for the traceback)")
    with pytest.raises(np.linalg.LinAlgError):
        run_guarded("plan", singular, None, debug=True)


@pytest.mark.parametrize("flags, needle", [
    (["--json", "a.run.json", "--replay", "a.html"], "--replay's run file: "),
    (["--json", "a.json", "--video", "a.json"], "--video: "),
])
def test_two_outputs_of_one_run_must_be_different_files(flags, needle, tmp_path, capsys):
    """``--json a.run.json --replay a.html``: the metrics and the replay's run file were the same
    file, one overwrote the other. Refused before any work (exit 2)."""
    flags = [str(tmp_path / f) if not f.startswith("--") else f for f in flags]
    assert cli(["simulate", "--ball", "1.8", "0.6", "1.6", *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"aerialswing simulate: {needle}") and "is also the --json output" in err
    assert not any(tmp_path.iterdir())


def test_a_swing_request_with_a_huge_yaw_names_yaw(capsys):
    """SwingRequest(yaw=1e300) (demo or a script) reached the planner and was named start_yaw."""
    from aerialswing.sim.command import SwingRequest, run_simulate

    with pytest.raises(ValueError, match=r"^--yaw: \|yaw\| must be at most 1e\+06 rad"):
        run_simulate(SwingRequest((1.8, 0.6, 1.6), yaw=1e300), progress=False)
