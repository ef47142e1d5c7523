"""``aerialswing campaign`` (issue 14 §5): the fixed table of conditions, its jobs (the sweep's
balls and seeds under each perturbation), the CLI's errors and a small run end to end."""

import json
import pickle

import pytest

from aerialswing.campaign import conditions as table
from aerialswing.campaign.command import campaign_jobs, summarise
from aerialswing.campaign.jobs import sweep_jobs
from cli_helpers import cli
from aerialswing.sim.perturbation import Perturbation



def test_the_table_holds_the_issues_conditions_and_targets():
    by_name = {c.name: c for c in table.CONDITIONS}
    assert len(by_name) == len(table.CONDITIONS)
    assert by_name["nominal"].perturbation.is_nominal
    assert by_name["mass +15%"].perturbation.mass_scale == 1.15
    assert by_name["mass -15%"].perturbation.mass_scale == 0.85
    assert {by_name["inertia +20%"].perturbation.inertia_scale, by_name["inertia -20%"].perturbation.inertia_scale} == {1.2, 0.8}
    assert max(abs(x) for x in by_name["cog offset 2 cm"].perturbation.cog_offset) == 0.02
    assert by_name["lag x2"].perturbation.motor_lag == pytest.approx(0.04)
    combined = by_name["mass +15%, noise x2, lag x2"].perturbation
    assert (combined.mass_scale, combined.noise_scale, combined.motor_lag) == (1.15, 2.0, pytest.approx(0.04))
    wind = by_name["wind 2 m/s, gust 1 m/s"]
    assert wind.perturbation.wind == (2.0, 0.0, 0.0) and wind.perturbation.gust_sigma == 1.0
    assert wind.min_hit_rate == 0.90 and by_name["motor 1 at 90%"].min_hit_rate == 0.90
    worst = by_name["noise x5, lag x3"]
    assert worst.min_hit_rate is None and worst.max_crashes == 0
    assert worst.perturbation.noise_scale == 5.0 and worst.perturbation.motor_lag == pytest.approx(0.06)
    for c in table.CONDITIONS:
        if c.name not in ("wind 2 m/s, gust 1 m/s", "motor 1 at 90%", "noise x5, lag x3"):
            assert c.min_hit_rate == 0.95 and c.max_crashes == 0, c.name
    battery = by_name["battery 22.2 V"]
    assert battery.battery_voltage == 22.2 and battery.perturbation.is_nominal
    assert (battery.min_hit_rate, battery.max_crashes) == (0.95, 0)
    assert all(c.battery_voltage is None for c in table.CONDITIONS if c is not battery)
    assert [c.name for c in table.CONDITIONS] == [        # the issue's table, in its order
        "nominal", "mass +15%", "mass -15%", "inertia +20%", "inertia -20%", "cog offset 2 cm", "lag x2",
        "noise x2", "battery 22.2 V", "mass +15%, noise x2, lag x2", "wind 2 m/s, gust 1 m/s", "motor 1 at 90%",
        "noise x5, lag x3"]
    with pytest.raises(ValueError, match="unknown condition 'storm'"):
        table.find(["storm"])
    with pytest.raises(ValueError, match="'nominal' given twice"):   # ran twice, reported twice
        table.find(["nominal", "lag x2", "nominal"])


def test_targets_are_judged_on_hits_and_crashes():
    nominal = table.CONDITIONS[0]
    assert nominal.meets(48, 0, 50) and not nominal.meets(47, 0, 50) and not nominal.meets(50, 1, 50)
    worst = table.find(["noise x5, lag x3"])[0]
    assert worst.meets(0, 0, 50) and not worst.meets(50, 1, 50)
    rows = [{"status": "ok", "hit": True, "crashed": False, "recovered": True, "aborted": False, "racket_speed_mps": 4.0},
            {"status": "ok", "hit": False, "crashed": False, "recovered": False, "aborted": True,
             "abort_reason": "tilt"}]
    s = summarise(nominal, rows)
    assert (s["hits"], s["aborts"], s["abort_reasons"], s["hit_rate"]) == (1, 1, {"tilt": 1}, 0.5)
    assert not s["meets_target"]


def test_every_condition_flies_the_sweeps_balls_and_seeds():
    chosen = table.CONDITIONS[:3]
    jobs = campaign_jobs(chosen, 4, 7)
    sweep = sweep_jobs(4, 7)
    assert [j.index for j in jobs] == list(range(12))
    for k, c in enumerate(chosen):
        for job, ref in zip(jobs[4 * k:4 * k + 4], sweep):
            assert (job.ball, job.seed, job.start) == (ref.ball, ref.seed, ref.start)
            assert job.perturbation == c.perturbation
    assert pickle.loads(pickle.dumps(jobs[5])) == jobs[5]      # travels to pool workers and Ray tasks


@pytest.mark.parametrize("argv, needle", [
    (["--n", "0"], "must be an integer in [1, 100000], got 0"),
    (["--seed", "-1"], "got -1"),
    (["--conditions", "storm"], "unknown condition 'storm'"),
    (["--workers", "0"], "must be an integer in [1, 4096], got 0"),
])
def test_campaign_bad_input_exits_2_with_one_line(argv, needle, capsys):
    assert cli(["campaign", *argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_campaign_json_to_a_folder_exits_2(tmp_path, capsys):
    assert cli(["campaign", "--n", "1", "--json", str(tmp_path), "--no-progress"]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_a_small_campaign_prints_the_table_and_writes_the_json(tmp_path, capsys):
    path = tmp_path / "c.json"
    assert cli(["campaign", "--n", "1", "--conditions", "nominal", "motor 1 at 90%", "--workers", "1",
                "--json", str(path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "nominal" in out and "motor 1 at 90%" in out and "abort" in out
    data = json.loads(path.read_text())
    assert [c["condition"] for c in data["conditions"]] == ["nominal", "motor 1 at 90%"]
    assert len(data["rows"]) == 2 and data["rows"][1]["condition"] == "motor 1 at 90%"
    for c in data["conditions"]:
        assert c["n"] == 1 and c["crashes"] == 0
        assert set(c) >= {"hit_rate", "crash_rate", "recovery_rate", "abort_rate", "meets_target"}
    assert data["conditions"][1]["perturbation"]["thrust_scale"] == [0.9, 1.0, 1.0, 1.0]
    assert Perturbation(**{k: tuple(v) if isinstance(v, list) else v
                           for k, v in data["conditions"][1]["perturbation"].items()}) == table.find(["motor 1 at 90%"])[0].perturbation


# ---- the battery row: planned and flown on the measured 22.2 V ------------------------------------
def test_the_battery_rows_jobs_plan_and_fly_with_the_tables_thrust():
    """The motor table gives 16.8 N at 22.2 V: the battery row's swing is certified for 16.8 N per
    rotor and the simulated rotors (and the controller's allocation) stop there; the nominal
    row's same ball gets the full battery's 20 N."""
    from aerialswing.campaign.jobs import run_swing_job

    # ball 0 of ``sweep --n 2``: planned on both batteries (ball 0 of ``--n 1`` is not at 22.2 V)
    nominal, _, battery, _ = campaign_jobs(table.find(["nominal", "battery 22.2 V"]), 2, 0)
    assert battery.battery_voltage == 22.2 and nominal.battery_voltage is None
    assert (battery.ball, battery.seed) == (nominal.ball, nominal.seed)
    low, full = run_swing_job(battery), run_swing_job(nominal)
    assert low["status"] == "ok" and full["status"] == "ok"
    assert low["plan_thrust_max_n"] == [pytest.approx(16.8)] * 4 and low["sim_thrust_max_n"] == pytest.approx(16.8)
    assert full["plan_thrust_max_n"] == [pytest.approx(20.0)] * 4 and full["sim_thrust_max_n"] == pytest.approx(20.0)
    assert not low["crashed"]


def test_at_22_2_volts_the_simulated_rotors_saturate_at_16_8_newtons():
    """Commanded 30 N, each simulated rotor delivers the table's 16.8 N (MuJoCo clamps the
    command to the actuator's range; the filter's state converges to it), at 25.2 V 20 N."""
    import mujoco
    import numpy as np

    from aerialswing.robot import load_hydrus
    from aerialswing.sim.build import SimConfig, build

    for volts, limit in ((22.2, 16.8), (25.2, 20.0)):
        sim = build(load_hydrus(battery_voltage=volts), SimConfig(ball_position=(1.8, 0.6, 1.6)))
        m, d = sim.model, mujoco.MjData(sim.model)
        rotors = np.asarray(sim.rotor_actuators)
        np.testing.assert_allclose(m.actuator_ctrlrange[rotors, 1], limit)
        d.ctrl[rotors] = 30.0
        for _ in range(int(0.5 / m.opt.timestep)):             # 25 motor time constants
            mujoco.mj_step(m, d)
        np.testing.assert_allclose(d.actuator_force[rotors], limit, rtol=1e-6)
