"""Offscreen MuJoCo rendering of a simulated flight to MP4 (imageio + imageio-ffmpeg).

The GL backend comes from ``MUJOCO_GL`` (the CLI sets ``egl`` unless the user chose one). If the
renderer cannot be created in this process, rendering is retried once in a subprocess with
``MUJOCO_GL=osmesa``; :func:`render_video` returns ``None`` (and says why) when neither works, so
callers can still write everything else.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np


def _camera(model, look_at, span: float, azimuth: float):
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = look_at
    cam.distance = max(2.5, 0.9 * span + 1.2)
    cam.azimuth = azimuth
    cam.elevation = -20.0
    return cam


def _render(model_path: str, frames_path: str, out_path: str, width: int, height: int, fps: float,
            progress: bool = False) -> int:
    import imageio.v2 as imageio
    import mujoco

    model = mujoco.MjModel.from_binary_path(model_path)
    data = mujoco.MjData(model)
    z = np.load(frames_path)
    qpos = z["qpos"]
    look_at, span, azimuth = z["look_at"], float(z["span"]), float(z["azimuth"])
    track = int(z["track_body"]) if "track_body" in z else -1
    renderer = mujoco.Renderer(model, height=height, width=width)
    cam = _camera(model, look_at, span, azimuth)
    if track >= 0:
        cam.distance = float(z["distance"])
    smooth = None
    opt = mujoco.MjvOption()
    writer = imageio.get_writer(out_path, fps=fps, codec="libx264", quality=7, macro_block_size=8,
                                ffmpeg_log_level="error")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(qpos), desc="rendering", unit="frame", leave=False, file=sys.stderr)
    try:
        for q in qpos:
            if bar is not None:
                bar.update(1)
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            if track >= 0:  # follow the robot's CoG, low-pass filtered so the view does not shake
                c = data.subtree_com[track]
                smooth = c.copy() if smooth is None else smooth + 0.15 * (c - smooth)
                cam.lookat[:] = smooth
            renderer.update_scene(data, camera=cam, scene_option=opt)
            writer.append_data(renderer.render())
    finally:
        if bar is not None:
            bar.close()
        writer.close()
        renderer.close()
    return len(qpos)


def render_video(sim_model, frames, path, *, fps: float = 30.0, width: int = 960, height: int = 544,
                 look_at=None, span: float = 3.0, azimuth: float | None = None, progress: bool = False,
                 track_body: int | None = None, distance: float = 3.2):
    """Render ``frames`` (list of ``(time, qpos)``) of ``sim_model`` (a ``SimModel``) to ``path``.
    With ``track_body`` the free camera follows that body's subtree CoG at ``distance``; otherwise
    it looks at ``look_at`` from a distance fitted to ``span``.
    Returns the path, or ``None`` with a message on stderr if no GL backend works."""
    import mujoco

    path = Path(path)
    if not frames:
        return None
    if look_at is None:
        look_at = np.array(frames[0][1][:3])
    if azimuth is None:
        azimuth = 90.0
    with tempfile.TemporaryDirectory() as tmp:
        model_path = os.path.join(tmp, "model.mjb")
        frames_path = os.path.join(tmp, "frames.npz")
        mujoco.mj_saveModel(sim_model.model, model_path, None)
        np.savez(frames_path, qpos=np.array([q for _, q in frames]), time=np.array([t for t, _ in frames]),
                 look_at=np.asarray(look_at, dtype=float), span=span, azimuth=azimuth,
                 track_body=-1 if track_body is None else int(track_body), distance=distance)
        try:
            _render(model_path, frames_path, str(path), width, height, fps, progress)
            return path
        except Exception as first:  # noqa: BLE001 - any GL failure: try the other backend
            err = f"{type(first).__name__}: {first}"
        env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa")
        proc = subprocess.run([sys.executable, "-m", "aerialswing.viz.video", model_path, frames_path, str(path),
                               str(width), str(height), str(fps)], env=env, capture_output=True, text=True)
        if proc.returncode == 0 and path.exists():
            print(f"video: MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} failed ({err}); rendered with osmesa",
                  file=sys.stderr)
            return path
        print(f"video: offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} ({err}) "
              f"and with osmesa ({proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else 'no output'}); "
              "no video written", file=sys.stderr)
        return None


if __name__ == "__main__":
    model_path, frames_path, out_path, w, h, fps = sys.argv[1:7]
    _render(model_path, frames_path, out_path, int(w), int(h), float(fps))
