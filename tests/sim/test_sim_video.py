"""Offscreen rendering: a short clip is written with the frames asked for; when no GL backend
works the renderer says so and returns None (the demo then writes everything else)."""

import os
import subprocess

import numpy as np
import pytest

from aerialswing.sim.build import SimConfig, build


@pytest.fixture(scope="module")
def small():
    return build(config=SimConfig(ball_position=(1.0, 0.5, 1.5)))


def test_short_clip_is_rendered(small, tmp_path):
    os.environ.setdefault("MUJOCO_GL", "egl")
    import imageio.v2 as imageio

    from aerialswing.viz.video import render_video

    q0 = small.model.key("hover").qpos.copy()
    frames = []
    for k in range(5):
        q = q0.copy()
        q[2] += 0.1 * k            # the robot rises 10 cm per frame
        frames.append((0.1 * k, q))
    out = render_video(small, frames, tmp_path / "clip.mp4", width=160, height=96, look_at=(0.5, 0.2, 1.5),
                       span=2.0, azimuth=90.0)
    if out is None:
        # scripts/bootstrap installs Mesa (EGL, OSMesa); in CI a missing backend is a failure.
        if os.environ.get("CI"):
            pytest.fail("no offscreen GL backend although scripts/bootstrap installs Mesa")
        pytest.skip("no offscreen GL backend on this machine (Mesa EGL/OSMesa not installed)")
    images = [f for f in imageio.get_reader(str(out))]
    assert len(images) == 5
    assert images[0].shape[:2] == (96, 160)
    assert images[0].std() > 5.0                           # a scene, not a blank frame
    assert np.abs(images[0].astype(float) - images[-1].astype(float)).mean() > 0.5   # the robot moved


def test_no_gl_backend_is_reported(small, tmp_path, monkeypatch, capsys):
    import aerialswing.viz.video as video

    def broken(*args, **kwargs):
        raise RuntimeError("no GL here")

    monkeypatch.setattr(video, "_render", broken)
    monkeypatch.setattr(subprocess, "run",
                        lambda *a, **k: subprocess.CompletedProcess(a, 1, "", "osmesa: not available"))
    q0 = small.model.key("hover").qpos.copy()
    assert video.render_video(small, [(0.0, q0)], tmp_path / "x.mp4") is None
    err = capsys.readouterr().err
    assert "no video written" in err and "no GL here" in err
