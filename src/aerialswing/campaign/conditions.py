"""The robustness campaign's fixed table of conditions (issue 14 §5) and what each must show.

Each :class:`Condition` is a name, a ``sim.perturbation.Perturbation`` and its target: the least
hit rate and the most crashes. The nominal simulator runs a 20 ms motor lag
(``SimConfig.motor_time_constant``), so "lag x2" is 40 ms and "lag x3" 60 ms. Every condition
flies the same balls with the same seeds as ``aerialswing sweep --n N --seed S`` (paired
comparison: a difference between two rows is the perturbation's, not the balls').

A condition may also set ``battery_voltage`` (V): unlike a perturbation it is measured, so the
planner and the controller get it too -- the robot model of every job is
``load_hydrus(battery_voltage=V)``, its ``thrust_max`` from the motor table, and the simulator
builds its rotors' thrust limit from that same model (``SwingJob.battery_voltage``, as
``sweep --battery-voltage``). The mismatch there is none; what is tested is flying on 16.8 N rotors
instead of 20 N.
"""

from __future__ import annotations

from dataclasses import dataclass

from aerialswing.sim.perturbation import Perturbation

NOMINAL_LAG = 0.02   # s, the simulator's default motor time constant


@dataclass(frozen=True)
class Condition:
    name: str
    perturbation: Perturbation
    min_hit_rate: float | None     # None: hits may drop (only crashes count)
    max_crashes: int = 0
    battery_voltage: float | None = None   # V, planned and flown at it (None: the full battery)

    def meets(self, hits: int, crashes: int, n: int) -> bool:
        ok = crashes <= self.max_crashes
        if self.min_hit_rate is not None:
            ok = ok and n > 0 and hits / n >= self.min_hit_rate - 1e-12
        return ok

    @property
    def target(self) -> str:
        hits = "" if self.min_hit_rate is None else f">= {self.min_hit_rate:.0%} hits, "
        return f"{hits}{self.max_crashes} crashes"


P = Perturbation
CONDITIONS: tuple[Condition, ...] = (
    Condition("nominal", P(), 0.95),
    Condition("mass +15%", P(mass_scale=1.15), 0.95),
    Condition("mass -15%", P(mass_scale=0.85), 0.95),
    Condition("inertia +20%", P(inertia_scale=1.2), 0.95),
    Condition("inertia -20%", P(inertia_scale=0.8), 0.95),
    Condition("cog offset 2 cm", P(cog_offset=(0.02, 0.0, 0.0)), 0.95),
    Condition("lag x2", P(motor_lag=2 * NOMINAL_LAG), 0.95),
    Condition("noise x2", P(noise_scale=2.0), 0.95),
    Condition("battery 22.2 V", P(), 0.95, battery_voltage=22.2),
    Condition("mass +15%, noise x2, lag x2", P(mass_scale=1.15, noise_scale=2.0, motor_lag=2 * NOMINAL_LAG), 0.95),
    Condition("wind 2 m/s, gust 1 m/s", P(wind=(2.0, 0.0, 0.0), gust_sigma=1.0), 0.90),
    Condition("motor 1 at 90%", P(thrust_scale=(0.9, 1.0, 1.0, 1.0)), 0.90),
    Condition("noise x5, lag x3", P(noise_scale=5.0, motor_lag=3 * NOMINAL_LAG), None),
)


def find(names) -> tuple[Condition, ...]:
    """The conditions named (all when ``names`` is None/empty); ValueError for an unknown name or
    one named twice. Names hold commas, so the known ones are listed with semicolons."""
    if not names:
        return CONDITIONS
    by_name = {c.name: c for c in CONDITIONS}
    out = []
    for name in names:
        if name not in by_name:
            raise ValueError(f"--conditions: unknown condition {name!r} (known: {'; '.join(by_name)})")
        if by_name[name] in out:   # it would run (and be reported) twice
            raise ValueError(f"--conditions: {name!r} given twice")
        out.append(by_name[name])
    return tuple(out)
