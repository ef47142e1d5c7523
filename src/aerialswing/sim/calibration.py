"""Measurements that tune the simulator's contact parameters (used by tests and the docs)."""

from __future__ import annotations

import mujoco
import numpy as np

from aerialswing.sim.build import SimConfig, build


def measure_restitution(speed: float = 5.0, *, sim=None, incidence_deg: float = 0.0,
                        duration: float = 0.03) -> dict:
    """Throw the ball at the strings' sweet spot along the face normal (or at ``incidence_deg``
    from it) with gravity and actuation off, and measure the coefficient of restitution

        e = -(v_ball' - v_strings') . n / ((v_ball - v_strings) . n)

    from the velocities just before the first contact and after the last (Newton's impact law for
    two bodies, valid whatever the racket and robot recoil). Returns e, the contact duration and
    the velocities."""
    if sim is None:
        sim = build(config=SimConfig(ball_position=(0.0, 0.0, 3.0)))
    m, s = sim.model, sim
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("hover").id)
    m_opt_gravity = m.opt.gravity.copy()
    flags = m.opt.disableflags
    m.opt.gravity[:] = 0.0
    m.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
    try:
        mujoco.mj_forward(m, d)
        racket_R = d.xmat[s.racket_body].reshape(3, 3)
        normal = racket_R @ np.asarray(s.description.racket["face_normal"], dtype=float)
        spot = d.site_xpos[s.sweet_spot_site].copy()
        tangent = racket_R[:, 0]
        a = np.deg2rad(incidence_deg)
        direction = -(np.cos(a) * normal + np.sin(a) * tangent)
        ball_adr = m.jnt_qposadr[m.body_jntadr[s.ball_body]]
        ball_dof = m.jnt_dofadr[m.body_jntadr[s.ball_body]]
        start = spot - direction * 0.05 - direction * 0.0
        start = spot + normal * (0.0335 + 0.02) - tangent * np.tan(a) * 0.02 if a else spot + normal * (0.0335 + 0.02)
        d.qpos[ball_adr:ball_adr + 3] = start
        d.qvel[ball_dof:ball_dof + 3] = direction * speed
        mujoco.mj_forward(m, d)
        vel6 = np.zeros(6)
        before = after = None
        t_first = t_last = None
        in_contact_prev = False
        n = int(duration / m.opt.timestep)
        for _ in range(n):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s.sweet_spot_site, vel6, 0)
            vb, vs = d.qvel[ball_dof:ball_dof + 3].copy(), vel6[3:].copy()
            mujoco.mj_step(m, d)
            in_contact = any(s.ball_geom in (c.geom1, c.geom2) for c in d.contact[: d.ncon])
            if in_contact and t_first is None:
                t_first, before = d.time, (vb, vs)
            if in_contact:
                t_last = d.time
            if in_contact_prev and not in_contact:
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, s.sweet_spot_site, vel6, 0)
                after = (d.qvel[ball_dof:ball_dof + 3].copy(), vel6[3:].copy())
                break
            in_contact_prev = in_contact
        if before is None or after is None:
            raise RuntimeError("the ball did not touch the strings (or stayed in contact)")
        rel_in = (before[0] - before[1]) @ normal
        rel_out = (after[0] - after[1]) @ normal
        return {"restitution": float(-rel_out / rel_in), "contact_duration_s": float(t_last - t_first + m.opt.timestep),
                "ball_velocity_before": before[0], "ball_velocity_after": after[0],
                "strings_velocity_after": after[1], "normal": normal}
    finally:
        m.opt.gravity[:] = m_opt_gravity
        m.opt.disableflags = flags
