"""Hit geometry: where the CoG must be at the hit, which racket angle and yaw align the face, and
how far the robot reaches around its CoG (for floor clearance and obstacles).

Why: the planner plans the CoG (the flat output), but what must meet the ball is the racket's
sweet spot, and what must clear the floor is every part of the robot. Everything here is derived
from the robot model's own answers (``model.sweet_spot``, ``model.cog``, ``model.rotor_positions``)
for the robot's current shape, so another multilink shape or racket mount needs no code change.

Facts used (checked, not assumed, in ``RobotGeometry.__init__``):

- the racket joint turns about the base-link z axis (all Hydrus joints are yaw joints), so in the
  base frame the sweet spot, the face normal and the racket's own CoG turn rigidly about the
  racket-joint axis as the racket angle changes. The joint axis position follows from the
  sweet-spot velocity for a unit racket rate: v = ẑ × (s − j);
- the CoG moves with the racket angle only through the racket's mass: cog(q) = cog(q_ref) +
  (Rz(q − q_ref) − I)·k, with k fitted from one extra ``model.cog`` call and verified on a third.

Hit condition (for attitude R at the hit, from the hit acceleration and yaw): sweet spot at the
ball, p_cog = ball − R·(s_b(q_hit) − cog_b(q_hit)); face normal R·n_b(q_hit) within the tolerance
of the desired direction. With the yaw fixed, the racket angle is the one that turns the normal
onto the desired direction's heading; with the yaw free, the yaw is chosen so that this racket
angle sits in the middle of the racket's collision-free range (largest swing, fastest racket).

Self-collision of the racket: the racket (a segment from its joint to its tip, the head a vertical
disk) must keep clear of every propeller disk and of link4 (its own link) in the rotor plane;
the admissible racket interval is the connected range of angles around the hit angle that does.

Reach bounds (base frame, about the CoG, over the whole admissible racket range):

- every non-racket part lies within ``link_reach`` (default 0.3 m: half the 0.6 m link, more than
  the 0.2025 m propeller radius) of a rotor hub horizontally, and within ``body_depth`` of the
  rotor plane vertically (legs reach 0.17 m below);
- the racket lies within its segment horizontally (the head is a vertical disk), within the head
  radius vertically.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

ANGLE_GRID = 721  # racket angles scanned for self-collision (0.5° steps over ±π)


def _rz(angle):
    if np.ndim(angle) == 0:
        c, s = math.cos(float(angle)), math.sin(float(angle))
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    c, s = np.cos(angle), np.sin(angle)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def wrap_angle(angle):
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def _propeller_radius(model, default: float = 0.2025) -> float:
    """Largest collision-cylinder radius of the rotor frames in the URDF (the propeller disk)."""
    try:
        root = ET.parse(model.urdf_path).getroot()
        frames = {r["frame"] for r in model.params["rotors"]}
        radii = []
        for link in root.iter("link"):
            if link.get("name") in frames:
                for cyl in link.iter("cylinder"):
                    radii.append(float(cyl.get("radius")))
        return max(radii) if radii else default
    except (OSError, ET.ParseError, KeyError, TypeError, ValueError):
        return default


def _segment_point_distance(a, b, p):
    """Horizontal distance from points p (M,2) to segments a→b ((K,2) each); (K, M)."""
    ab = b - a
    ap = p[None, :, :] - a[:, None, :]
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)[:, None]
    s = np.clip(np.sum(ap * ab[:, None, :], axis=-1) / denom, 0.0, 1.0)
    closest = a[:, None, :] + s[..., None] * ab[:, None, :]
    return np.linalg.norm(p[None, :, :] - closest, axis=-1)


def _segment_segment_distance(a, b, c, d, samples: int = 33):
    """Horizontal distance between segments a→b ((K,2)) and one segment c→d, by sampling c→d
    finely plus the exact point-segment distances of the endpoints (enough for a clearance test
    with a margin of a few cm; the segments are 0.6 m)."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    points = c[None, :] + s * (d - c)[None, :]
    return _segment_point_distance(a, b, points).min(axis=1)


@dataclass
class HitPose:
    """The racket angle, yaw and body-frame vectors at the hit."""

    yaw: float
    hit_angle: float
    swing_direction: float      # +1/−1: joint-velocity sign that moves the face along the normal
    offset: np.ndarray          # sweet spot − CoG, base frame (3,)
    normal: np.ndarray          # normal of the hitting face, base frame (3,)
    lever: np.ndarray           # ∂(sweet spot)/∂q_racket, base frame (3,)
    admissible: tuple           # (low, high) collision-free racket interval containing hit_angle
    face: float = 1.0           # +1: the model's face normal hits (forehand), −1: the other face


class RobotGeometry:
    """Geometry of one robot shape (all joints but the racket fixed), from the robot model."""

    def __init__(self, model, q, racket_joint: int, *, link_reach: float = 0.3,
                 racket_clearance: float = 0.03):
        self.model = model
        self.q = np.array(q, dtype=float)
        self.racket_joint = racket_joint
        self.q_ref = float(self.q[racket_joint])
        identity = (np.zeros(3), np.eye(3))
        unit_rate = np.zeros_like(self.q)
        unit_rate[racket_joint] = 1.0
        spot, lever, normal = model.sweet_spot(identity, self.q, base_velocity=(np.zeros(3), np.zeros(3)),
                                               q_dot=unit_rate)
        self.spot_ref = np.asarray(spot, dtype=float)
        self.lever_ref = np.asarray(lever, dtype=float)
        self.normal_ref = np.asarray(normal, dtype=float)
        # joint axis through j, along base z: lever = ẑ × (spot − j)
        self.joint_position = self.spot_ref - np.array([self.lever_ref[1], -self.lever_ref[0], 0.0])
        if abs(self.lever_ref[2]) > 1e-9 * max(1.0, np.linalg.norm(self.lever_ref)):
            raise ValueError("model: the racket joint must turn about the base-link z axis "
                             f"(sweet-spot velocity for a unit racket rate {self.lever_ref.tolist()})")
        racket = model.params["racket"]
        self.racket_length = float(racket["length"])
        self.head_radius = float(racket.get("head_radius", 0.0))
        arm = self.spot_ref - self.joint_position
        self.racket_direction_ref = arm / np.linalg.norm(arm)
        # CoG as a function of the racket angle: cog_ref + (Rz(Δ) − I) k
        self.cog_ref = np.asarray(model.cog(self.q), dtype=float)
        q90 = self.q.copy()
        q90[racket_joint] += math.pi / 2
        shift = np.asarray(model.cog(q90), dtype=float) - self.cog_ref
        # (Rz(π/2) − I) k = (−k_y − k_x, k_x − k_y)
        m = np.array([[-1.0, -1.0], [1.0, -1.0]])
        self.cog_k = np.append(np.linalg.solve(m, shift[:2]), 0.0)
        q_check = self.q.copy()
        q_check[racket_joint] -= 1.0
        predicted = self.cog_at(self.q_ref - 1.0)
        actual = np.asarray(model.cog(q_check), dtype=float)
        if np.linalg.norm(predicted - actual) > 1e-9 + 1e-7 * np.linalg.norm(actual):
            raise ValueError("model: the CoG does not move rigidly with the racket about base z "
                             f"(predicted {predicted.tolist()}, model {actual.tolist()})")
        self.hubs = (np.asarray(model.rotor_positions(self.q), dtype=float) + self.cog_ref)  # base frame
        self.link_reach = float(link_reach)
        self.propeller_radius = _propeller_radius(model)
        self.racket_clearance = float(racket_clearance)
        joint = model.params["joints"][model.joint_names[racket_joint]]
        self.joint_limits = (float(joint["position_min"]), float(joint["position_max"]))
        self.racket_velocity_max = float(joint["velocity_max"])
        self.racket_torque_max = float(joint["torque_max"])
        self._collision_free = self._scan_collisions()
        self._runs = _free_runs(self._collision_free[1])
        self._widest = None
        self._reach_cache: dict = {}
        self._interval_cache: dict = {}

    # ---- closed forms in the racket angle (scalar → (3,), array (K,) → (K, 3)) --------------
    def _turn(self, angle, vector):
        """Rz(angle − q_ref)·vector."""
        delta = np.asarray(angle, dtype=float) - self.q_ref
        c, s = np.cos(delta), np.sin(delta)
        out = np.empty(np.shape(delta) + (3,))
        out[..., 0] = c * vector[0] - s * vector[1]
        out[..., 1] = s * vector[0] + c * vector[1]
        out[..., 2] = vector[2]
        return out

    def racket_frames_at(self, angle):
        """(``cog_at``, ``tip_at``, ``spot_at``, ``normal_at``) at ``angle`` (each (K, 3) for angles
        (K,)): the same values as the four functions, with the cosine and sine computed once."""
        delta = np.asarray(angle, dtype=float) - self.q_ref
        c, s = np.cos(delta), np.sin(delta)

        def turn(vector):
            out = np.empty(np.shape(delta) + (3,))
            out[..., 0] = c * vector[0] - s * vector[1]
            out[..., 1] = s * vector[0] + c * vector[1]
            out[..., 2] = vector[2]
            return out

        cog = self.cog_ref - self.cog_k + turn(self.cog_k)
        tip = self.joint_position + self.racket_length * turn(self.racket_direction_ref)
        spot = self.joint_position + turn(self.spot_ref - self.joint_position)
        return cog, tip, spot, turn(self.normal_ref)

    def cog_at(self, angle):
        return self.cog_ref - self.cog_k + self._turn(angle, self.cog_k)

    def spot_at(self, angle):
        return self.joint_position + self._turn(angle, self.spot_ref - self.joint_position)

    def normal_at(self, angle):
        return self._turn(angle, self.normal_ref)

    def lever_at(self, angle):
        return self._turn(angle, self.lever_ref)

    def tip_at(self, angle):
        return self.joint_position + self.racket_length * self._turn(angle, self.racket_direction_ref)

    # ---- self-collision ---------------------------------------------------------------------
    def _scan_collisions(self):
        lo, hi = self.joint_limits
        angles = np.linspace(max(lo, -math.pi), min(hi, math.pi), ANGLE_GRID)
        j = np.broadcast_to(self.joint_position[:2], (len(angles), 2))
        tips = self.tip_at(angles)[:, :2]
        distance = _segment_point_distance(j, tips, self.hubs[:, :2])  # (K, n_rotors)
        free = np.all(distance >= self.propeller_radius + self.racket_clearance, axis=1)
        # link4: from the hub nearest the racket joint, through it, to the joint (hub = midpoint)
        nearest = self.hubs[np.argmin(np.linalg.norm(self.hubs[:, :2] - self.joint_position[:2], axis=1))]
        link_start = 2.0 * nearest[:2] - self.joint_position[:2]
        # the racket's first few cm are on the joint itself: test from beyond the hub clearance
        start = j + (tips - j) * (self.propeller_radius / self.racket_length)
        link_distance = _segment_segment_distance(start, tips, link_start, self.joint_position[:2])
        free &= link_distance >= self.racket_clearance
        return angles, free

    def admissible_interval(self, angle: float):
        """The collision-free, within-limits racket interval containing ``angle`` (or None)."""
        key = float(angle)
        if key not in self._interval_cache:
            if len(self._interval_cache) > 256:
                self._interval_cache.clear()
            self._interval_cache[key] = self._admissible_interval(key)
        return self._interval_cache[key]

    def _admissible_interval(self, angle: float):
        angles, free = self._collision_free
        if not (angles[0] <= angle <= angles[-1]):
            return None
        i = int(np.clip(np.searchsorted(angles, angle), 0, len(angles) - 1))
        if not free[i] or (i > 0 and not free[i - 1] and angles[i] != angle):
            return None
        first, last = self._runs
        return float(angles[first[i]]), float(angles[last[i]])

    def widest_interval(self):
        if self._widest is None:
            self._widest = self._widest_interval()
        return self._widest

    def _widest_interval(self):
        angles, free = self._collision_free
        best, start = None, None
        for i, ok in enumerate(np.append(free, False)):
            if ok and start is None:
                start = i
            elif not ok and start is not None:
                if best is None or angles[i - 1] - angles[start] > best[1] - best[0]:
                    best = (float(angles[start]), float(angles[i - 1]))
                start = None
        return best

    # ---- hit pose ------------------------------------------------------------------------------
    def hit_pose(self, direction: np.ndarray, yaw: float | None) -> HitPose | None:
        """Racket angle (and yaw if ``yaw`` is None) putting a face normal on ``direction``'s
        heading. None if no collision-free racket angle does.

        The strings have two faces: the model's face normal n (forehand) and −n (backhand, the
        racket turned by π). With the yaw free, the forehand mid-range. With the yaw fixed, of the
        collision-free angles that align either face, the one with the most room on both sides
        (the fastest swing)."""
        heading = math.atan2(direction[1], direction[0])
        normal_heading_ref = math.atan2(self.normal_ref[1], self.normal_ref[0])
        if yaw is None:
            interval = self.widest_interval()
            if interval is None:
                return None
            angle, face = 0.5 * (interval[0] + interval[1]), 1.0
            yaw = float(wrap_angle(heading - normal_heading_ref - (angle - self.q_ref)))
        else:
            forehand = self.q_ref + float(wrap_angle(heading - yaw - normal_heading_ref))
            lo, hi = self.joint_limits
            best = None
            for face, base in ((1.0, forehand), (-1.0, forehand + math.pi)):
                # the same physical angle may be reachable one turn away within wide joint limits
                for candidate in (base, base - 2 * math.pi, base + 2 * math.pi):
                    if not lo <= candidate <= hi:
                        continue
                    interval = self.admissible_interval(candidate)
                    if interval is None:
                        continue
                    room = min(candidate - interval[0], interval[1] - candidate)
                    if best is None or room > best[0] + 1e-12:
                        best = (room, candidate, face)
            if best is None:
                return None
            _, angle, face = best
        interval = self.admissible_interval(angle)
        if interval is None:
            return None
        lever = self.lever_at(angle)
        normal = face * self.normal_at(angle)
        direction_body = _rz(-yaw) @ direction
        sign = 1.0 if float(lever @ direction_body) >= 0.0 else -1.0
        return HitPose(yaw=float(yaw), hit_angle=float(angle), swing_direction=sign,
                       offset=self.spot_at(angle) - self.cog_at(angle), normal=normal, lever=lever,
                       admissible=interval, face=face)

    # ---- reach bounds ----------------------------------------------------------------------
    def reach(self, interval, body_depth: float):
        """(horizontal reach incl. racket, 3-D radius of the body without racket, 3-D radius with
        racket), all about the CoG, over racket angles in ``interval``."""
        key = (tuple(interval), float(body_depth))
        if key not in self._reach_cache:
            self._reach_cache[key] = self._reach(interval, body_depth)
        return self._reach_cache[key]

    def _reach(self, interval, body_depth: float):
        angles = np.linspace(interval[0], interval[1], 181)
        cogs = self.cog_at(angles)                                   # (K, 3)
        hub_distance = np.linalg.norm(self.hubs[None, :, :2] - cogs[:, None, :2], axis=-1)
        body_horizontal = float(hub_distance.max()) + self.link_reach
        joint_distance = np.linalg.norm(self.joint_position[None, :2] - cogs[:, :2], axis=-1)
        tip_distance = np.linalg.norm(self.tip_at(angles)[:, :2] - cogs[:, :2], axis=-1)
        racket_horizontal = float(max(joint_distance.max(), tip_distance.max()))
        horizontal = max(body_horizontal, racket_horizontal)
        depth = max(body_depth, self.head_radius)
        body_radius = math.hypot(body_horizontal, body_depth)
        full_radius = math.hypot(horizontal, depth)
        return horizontal, body_radius, full_radius


def robot_outline(geometry: RobotGeometry, position, attitude, racket_angle: float) -> dict:
    """World-frame polylines of the robot for drawing: links, propeller disks, racket.

    The CoG sits at ``position``; links are drawn from the rotor hubs (each at its link's
    midpoint, the Hydrus layout), chained back from the racket joint. Drawing only.
    """
    position = np.asarray(position, dtype=float)
    R = np.asarray(attitude, dtype=float)
    cog = geometry.cog_at(racket_angle)

    def world(points_base):
        return (np.asarray(points_base) - cog) @ R.T + position

    hubs = geometry.hubs
    ends = [geometry.joint_position]
    for hub in hubs[::-1]:
        ends.append(2.0 * hub - ends[-1])
    chain = np.array(ends[::-1])
    chain[:, 2] = hubs[:, 2].mean()
    circle = np.linspace(0.0, 2.0 * np.pi, 33)
    disks = [world(hub + geometry.propeller_radius * np.stack([np.cos(circle), np.sin(circle),
                                                               np.zeros_like(circle)], -1))
             for hub in hubs]
    tip = geometry.tip_at(racket_angle)
    direction = (tip - geometry.joint_position) / geometry.racket_length
    head_center = tip - geometry.head_radius * direction
    head = head_center + geometry.head_radius * (np.cos(circle)[:, None] * direction
                                                 + np.sin(circle)[:, None] * np.array([0, 0, 1.0]))
    handle = np.array([geometry.joint_position, head_center - geometry.head_radius * direction])
    return {"links": world(chain), "propellers": disks, "racket_handle": world(handle),
            "racket_head": world(head), "sweet_spot": world(geometry.spot_at(racket_angle)[None])[0]}


def _free_runs(free: np.ndarray) -> tuple:
    """For each grid point, the first and last index of the run of collision-free points it
    belongs to ((K,) int arrays; meaningful where ``free``): a hit pose's interval is then a
    look-up, not a walk along the grid (the yaw's fixed point asks for a dozen angles a plan)."""
    k = np.arange(len(free))
    starts = np.maximum.accumulate(np.where(free & ~np.r_[False, free[:-1]], k, 0))
    ends = np.where(free & ~np.r_[free[1:], False], k, len(free) - 1)
    ends = np.minimum.accumulate(ends[::-1])[::-1]
    return starts, ends

