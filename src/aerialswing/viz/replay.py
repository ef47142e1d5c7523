"""Interactive 3D replay of a run: one self-contained HTML file that works offline, with no server.

Built on meshcat (its three.js viewer, ``main.min.js``, ships inside the ``meshcat`` package) and
Pinocchio's ``MeshcatVisualizer``, which loads the robot from the same URDF as the planner and the
simulator (its collision primitives and colours) and places every geometry from ``q``:

* the scene is drawn with meshcat-python's own objects and commands (``SetObject``,
  ``SetTransform``, ``SetAnimation``, packed with ``umsgpack`` exactly as meshcat's
  ``ViewerWindow.send`` does);
* the flight is a meshcat ``Animation`` (key times in seconds: one clip per node, ``fps = 1``);
  Pinocchio's ``display(q)`` writes each frame's link placements into it, so the viewer's own
  "Animations" panel gives the time slider, play, pause and the time scale;
* the file is meshcat's static-HTML layout (the viewer script inlined, then the commands).

Why not ``Visualizer.static_html()``: it asks a meshcat ZMQ/tornado server (started as a
subprocess on local ports) for the scene. :class:`SceneRecorder` is a meshcat *window* that keeps
the packed commands in this process instead, so building a replay opens no port and needs no
network. The commands run synchronously from base64 strings (meshcat's own export uses
``fetch(data:...)`` promises), so that a page script can act once the scene and the animation are
loaded: ``replay.html?t=1.23`` (or ``?t=hit``) pauses the animation at that time (used by the
browser test and to share a view); ``?play=0`` loads it paused at the start.
"""

from __future__ import annotations

import base64
import json
import math
import sys
from pathlib import Path

import numpy as np

BALL_COLOR = 0xD4F000        # tennis-ball yellow-green (the browser test looks for it)
BALL_PATH_COLOR = 0xFF8C00
PLAN_COLOR = 0xD62728
CANDIDATE_COLOR = 0x2CA02C
REJECTED_COLOR = 0xA8D8A0
HIT_COLOR = 0xE000E0


def _meshcat():
    """``import meshcat``, without the DeprecationWarning its (unused here) ZMQ server module
    raises on import with current pyzmq."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
    return meshcat


class SceneRecorder:
    """A meshcat window (the object ``meshcat.Visualizer(window=...)`` sends commands to) that keeps
    each command, packed as meshcat's ``ViewerWindow.send`` packs it, in order."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))


def _rotation_matrix_wxyz(quaternion) -> np.ndarray:
    w, x, y, z = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _robot(record, vis):
    """Pinocchio's meshcat visualizer of the record's URDF on ``vis``, and a function that gives
    Pinocchio's q for frame k."""
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    urdf = record.urdf_path
    if not Path(urdf).is_file():
        # a run saved in another checkout: the packaged description of the same name, if any
        from aerialswing.robot.model import HYDRUS_DIR

        packaged = HYDRUS_DIR / Path(urdf).name
        if not packaged.is_file():
            raise ValueError(f"run file: urdf_path {urdf!r} does not exist")
        print(f"replay: {urdf} not found; using the packaged {packaged}", file=sys.stderr)
        urdf = str(packaged)
    try:
        model, collision, visual = pin.buildModelsFromUrdf(urdf, root_joint=pin.JointModelFreeFlyer())
    except ValueError as error:     # not a URDF: Pinocchio's message, under the field's name
        raise ValueError(f"run file: urdf_path {urdf!r}: {error}") from None
    viz = MeshcatVisualizer(model, collision, visual)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="robot")
    columns = []
    for name in model.names[2:]:          # universe, the free flyer, then the URDF's joints
        if name not in record.joint_names:
            raise ValueError(f"run file: joint_names lacks the URDF joint {name!r}")
        columns.append(record.joint_names.index(name))
    q_index = [model.joints[model.getJointId(n)].idx_q for n in model.names[2:]]

    def configuration(k: int) -> np.ndarray:
        q = pin.neutral(model)
        q[:3] = record.base_position[k]
        w, x, y, z = record.base_quaternion[k]
        q[3:7] = np.array([x, y, z, w]) / math.sqrt(w * w + x * x + y * y + z * z)
        q[q_index] = record.q[k, columns]
        return q

    return viz, configuration


def _line(vis, path, points, color, points_too: bool = False):
    import meshcat.geometry as g

    pts = np.asarray(points, dtype=np.float32).T
    vis[path].set_object(g.Line(g.PointsGeometry(pts), g.LineBasicMaterial(color=color)))
    if points_too:
        vis[path + "_dots"].set_object(g.PointsGeometry(pts), g.PointsMaterial(size=0.025, color=color))


def _static_scene(record, vis) -> None:
    import meshcat.geometry as g

    _line(vis, "plan/cog_path", record.plan_cog, PLAN_COLOR, points_too=True)
    if len(record.candidates):
        for ok, color, name in ((True, CANDIDATE_COLOR, "feasible"), (False, REJECTED_COLOR, "rejected")):
            paths = record.candidates[record.candidates_feasible == ok]
            if not len(paths):
                continue
            seg = np.concatenate([np.stack([p[:-1], p[1:]], axis=1).reshape(-1, 3) for p in paths]).T
            vis[f"plan/candidates_{name}"].set_object(
                g.LineSegments(g.PointsGeometry(seg.astype(np.float32)), g.LineBasicMaterial(color=color)))
    _line(vis, "ball_path", record.ball_position, BALL_PATH_COLOR)
    hit_point = record.contact_point if record.contact_point is not None else record.planned_hit_point
    if hit_point is not None and np.all(np.isfinite(hit_point)):
        vis["hit_point"].set_object(g.Sphere(0.02), g.MeshLambertMaterial(color=HIT_COLOR, opacity=0.6,
                                                                          transparent=True))
        vis["hit_point"].set_transform(_translation(hit_point))
    vis["ball"].set_object(g.Sphere(record.ball_radius), g.MeshLambertMaterial(color=BALL_COLOR))
    vis["ball"].set_transform(_translation(record.ball_position[0]))


def _camera(record, vis) -> None:
    """A view of the swing from its side: the orbit target at the hit, the camera perpendicular to
    the start-ball line and 28 deg above it (the robot is flat: seen edge-on it hides its shape),
    far enough for meshcat's 75 deg vertical field of view (about 105 deg across a 16:9 window) to
    hold the robot's whole path; a light background so that colours read true."""
    hit = record.contact_point if record.contact_point is not None else record.planned_hit_point
    center = hit if hit is not None and np.all(np.isfinite(hit)) else record.ball_position[0]
    offsets = record.base_position - center
    reach = float(np.max(np.linalg.norm(offsets[:, :2], axis=1)))
    d = record.ball_position[0, :2] - record.base_position[0, :2]
    d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-9 else np.array([1.0, 0.0])
    side = np.array([-d[1], d[0], 0.0])
    distance = max(2.0, 0.35 * reach + 0.8)
    elevation = math.radians(28.0)
    eye = distance * (-math.cos(elevation) * side + np.array([0.0, 0.0, math.sin(elevation)]))
    # The viewer's orbit controls turn about its world origin (a target elsewhere is not honoured
    # by this viewer's y-up camera node), so the scene is shifted instead: the origin of what is
    # drawn (/meshcat), of the floor grid and of the axes is moved to -center.
    for node in ("/meshcat", "/Grid", "/Axes"):
        vis[node].set_transform(_translation(-center))
    # the world axes hidden (Controls → Axes shows them): their blue is the robot's modules' hue
    vis["/Axes"].set_property("visible", False)
    # meshcat's camera node is y-up ("rotated"): world (x, y, z) is (x, z, -y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(eye[0]), float(eye[2]),
                                                                       float(-eye[1])])
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
    vis["/Background"].set_property("bottom_color", [0.80, 0.82, 0.85])


def _animation(record, vis, viz, configuration):
    from meshcat.animation import Animation

    anim = Animation(default_framerate=1)          # fps 1: a frame number is a time in seconds
    viewer = viz.viewer
    try:
        for k, t in enumerate(record.time):
            frame = anim.at_frame(vis, float(t))
            viz.viewer = frame                     # Pinocchio writes the placements into the frame
            viz.display(configuration(k))
            frame["ball"].set_transform(_translation(record.ball_position[k]))
    finally:
        viz.viewer = viewer
    return anim


def page_info(record) -> dict:
    """What the page's script shows beside the viewer (time, phase, hit)."""
    slow = record.slow_motion_window
    return {"phases": [[n, a, b if math.isfinite(b) else 1e9] for n, a, b in record.phases],
            "hit_time": record.contact_time if record.hit else record.planned_hit_time,
            "hit": bool(record.hit), "racket_speed": record.racket_speed,
            "duration": float(record.time[-1]), "slow_motion_window": list(slow) if slow else None}


def build_scene(record) -> list[bytes]:
    """The packed meshcat commands that draw ``record`` (a ``RunRecord``) and animate it."""
    meshcat = _meshcat()
    from meshcat.commands import SetAnimation

    recorder = SceneRecorder()
    vis = meshcat.Visualizer(window=recorder)
    viz, configuration = _robot(record, vis)
    _static_scene(record, vis)
    _camera(record, vis)
    viz.display(configuration(0))
    anim = _animation(record, vis, viz, configuration)
    recorder.send(SetAnimation(anim, play=True, repetitions=1))
    return recorder.commands


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#hud {{ position: absolute; left: 10px; top: 10px; padding: 6px 10px; background: rgba(255,255,255,0.85);
        font: 14px/1.35 sans-serif; color: #111; border-radius: 4px; pointer-events: none; }}
#hud b {{ font-size: 16px; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="hud"><b>{title}</b><br><span id="hud-time"></span><br><span id="hud-note">{note}</span></div>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var REPLAY = {info};
var COMMANDS = [
{commands}
];
function decode64(s) {{
  var b = atob(s), a = new Uint8Array(b.length);
  for (var i = 0; i < b.length; i++) a[i] = b.charCodeAt(i);
  return a;
}}
COMMANDS.forEach(function (c) {{ viewer.handle_command_bytearray(decode64(c)); }});
function phaseAt(t) {{
  for (var i = 0; i < REPLAY.phases.length; i++) {{
    var p = REPLAY.phases[i];
    if (p[1] <= t && t < p[2]) return p[0];
  }}
  return REPLAY.phases.length ? REPLAY.phases[REPLAY.phases.length - 1][0] : "";
}}
function seekTo(t) {{
  var a = viewer.animator;
  a.pause();
  a.seek(t);
  a.display_progress(t);
}}
(function () {{
  viewer.gui.open();                      // the Animations panel (time slider, play, pause) shows
  var params = new URLSearchParams(window.location.search);
  var t = params.get("t");
  if (t !== null) seekTo(t === "hit" ? REPLAY.hit_time : parseFloat(t));
  else if (params.get("play") === "0") seekTo(0);
  var hudTime = document.getElementById("hud-time");
  function hud() {{
    var now = viewer.animator.time || 0;
    var text = "t = " + now.toFixed(3) + " s \\u00b7 " + phaseAt(now);
    if (REPLAY.hit_time !== null && now >= REPLAY.hit_time && REPLAY.racket_speed !== null)
      text += " \\u00b7 racket speed at the hit " + REPLAY.racket_speed.toFixed(2) + " m/s";
    hudTime.textContent = text;
    window.requestAnimationFrame(hud);
  }}
  hud();
}})();
</script>
</body>
</html>
"""


def write_replay(record, path, *, title: str = "aerialswing replay") -> Path:
    """Write the self-contained replay of ``record`` (a ``RunRecord``) to ``path``."""
    meshcat = _meshcat()

    viewer_js = (Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js").read_text()
    commands = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in build_scene(record))
    m = record.metrics
    hit = ("hit" if record.hit else "no hit") + (f", racket {record.racket_speed:.2f} m/s"
                                                 if record.racket_speed is not None else "")
    note = (f"{hit}; ball at {tuple(round(float(x), 2) for x in record.ball_position[0])} m at "
            f"t = {float(record.time[0]):.2f} s"
            + ("; crashed" if m.get("crashed") else "") + ". Drag to orbit, scroll to zoom; "
            "Controls \u2192 Animations: play, pause, time.")
    page = _PAGE.format(title=title, note=note, viewer_js=viewer_js.replace("</script", "<\\/script"),
                        info=json.dumps(page_info(record)).replace("<", "\\u003c"),  # no "</script>" from a file
                        commands=commands)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page)
    return path
