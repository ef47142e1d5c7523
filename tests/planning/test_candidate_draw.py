"""The planner's candidates in one C++ call (``CandidateSampler.draw`` behind
``sample_candidates``): numpy's random stream reproduced in C++, the approach primitives solved in
the same pass. Oracles: numpy's own generator (``Generator(PCG64(SeedSequence(seed,
spawn_key=(k,)))).random((7, m))``) fed to the transform-only ``CandidateSampler.sample``,
``primitives.solve`` of those hit states (the separate batch solve the planner used before), the
primitives' boundary conditions, and the thread count (the same bits for any)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from aerialswing import _core
from aerialswing import primitives as prim
from aerialswing.planning.problem import SamplingSettings
from aerialswing.planning.sampling import (CHUNK, HitRequest, candidate_batch, sample_candidates,
                                           seed_words)

G = np.array([0.0, 0.0, -9.81])
D = np.array([1.0, 0.2, 0.0]) / np.hypot(1.0, 0.2)
START = np.array([0.1, -0.2, 1.5])
V0 = np.array([0.3, -0.1, 0.05])
A0 = np.array([0.0, 0.4, -0.2])
HIT_STATE = ("hit_position", "hit_velocity", "hit_acceleration", "duration", "normal_ok")


def sampler(s, gravity=G, duration_min=0.5, cos_tolerance=math.cos(0.2)):
    lo = max(s.duration[0], duration_min)
    return _core.CandidateSampler(
        direction=tuple(D), yaw=0.4, gravity=tuple(gravity), offset=(0.3, -0.8, 0.0),
        normal=(1.0, 0.0, 0.0), ball=(1.0, 1.0, 1.2), start=tuple(START), hit_speed=s.hit_speed,
        velocity_cone=s.velocity_cone, hit_acceleration_max=s.hit_acceleration_max,
        average_speed=s.average_speed, path_stretch=s.path_stretch,
        duration=(lo, max(s.duration[1], lo)), cos_tolerance=cos_tolerance)


def request(gravity=G):
    return HitRequest(direction=D, yaw=0.4, gravity=gravity, offset=np.array([0.3, -0.8, 0.0]),
                      normal=np.array([1.0, 0.0, 0.0]), ball=np.array([1.0, 1.0, 1.2]),
                      start_position=START, duration_min=0.5, cos_tolerance=math.cos(0.2),
                      start_velocity=V0, start_acceleration=A0)


def draw(s, seed=None, threads=None, gravity=G):
    return sample_candidates(s.seed if seed is None else seed, s, request(gravity),
                             threads=threads)


def numpy_hit_states(s, seed, gravity=G):
    """The hit states of numpy's uniforms, chunk by chunk, through the transform-only kernel."""
    n = s.candidates
    out = {"hit_position": np.empty((n, 3)), "hit_velocity": np.empty((n, 3)),
           "hit_acceleration": np.empty((n, 3)), "duration": np.empty(n),
           "normal_ok": np.empty(n, dtype=bool)}
    kernel = sampler(s, gravity)
    for k, a in enumerate(range(0, n, CHUNK)):
        b = min(a + CHUNK, n)
        u = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(k,)))
                                ).random((7, b - a))
        kernel.sample(u, *(out[key][a:b] for key in HIT_STATE), threads=1)
    return out


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.one_of(st.integers(0, 2**32 - 1), st.integers(2**32, 2**140)),
       n=st.one_of(st.integers(1, 700), st.sampled_from([CHUNK - 1, CHUNK, CHUNK + 1,
                                                         2 * CHUNK + 513])),
       threads=st.sampled_from([1, 2, 3]))
def test_draw_is_numpys_stream_and_the_separate_solve(seed, n, threads):
    s = SamplingSettings(candidates=n, seed=seed, hit_acceleration_max=3.0)
    got = draw(s, threads=threads)
    want = numpy_hit_states(s, seed)
    for key in HIT_STATE:
        assert np.array_equal(got[key], want[key]), key
    # the approach primitives: the planner's former separate batch solve, the same bits
    batch = prim.solve(START, V0, A0, want["duration"], want["hit_position"],
                       want["hit_velocity"], want["hit_acceleration"], threads=1)
    for key in ("alpha", "beta", "gamma", "cost"):
        assert np.array_equal(got[key], getattr(batch, key)), key


def test_primitives_reach_the_hit_states():
    """First principles: each primitive starts at the start state and ends, at its duration, at
    its candidate's hit state; the cost is ∫‖j‖² (Gauss–Legendre quadrature)."""
    s = SamplingSettings(candidates=3000, seed=9)
    c = draw(s)
    batch = candidate_batch(c, START.reshape(1, 3).copy(), V0.reshape(1, 3).copy(),
                            A0.reshape(1, 3).copy(), G)
    start = batch.sample(0.0)
    assert np.allclose(start.position, START, atol=1e-12)
    assert np.allclose(start.velocity, V0, atol=1e-12)
    assert np.allclose(start.acceleration, A0, atol=1e-12)
    end = batch.sample(c["duration"])
    assert np.allclose(end.position, c["hit_position"], rtol=0, atol=1e-9)
    assert np.allclose(end.velocity, c["hit_velocity"], rtol=0, atol=1e-9)
    assert np.allclose(end.acceleration, c["hit_acceleration"], rtol=0, atol=1e-9)
    # the cost by 3-point Gauss–Legendre quadrature (exact for the degree-4 integrand ‖j‖²)
    rows = np.arange(0, 3000, 97)
    T = c["duration"][rows]
    nodes, weights = np.polynomial.legendre.leggauss(3)
    jerk = batch[rows].sample(T[:, None] * (nodes + 1.0)[None, :] / 2.0).jerk
    quadrature = ((jerk ** 2).sum(axis=2) * weights).sum(axis=1) * T / 2.0
    assert np.allclose(c["cost"][rows], quadrature, rtol=1e-10)
    assert not batch.duration.flags.writeable and not batch.alpha.flags.writeable


def test_thread_counts_give_the_same_bits():
    s = SamplingSettings(candidates=3 * CHUNK + 17, seed=11)
    one = draw(s, threads=1)
    for threads in (2, 5, None):
        other = draw(s, threads=threads)
        for key in one:
            assert np.array_equal(one[key], other[key]), (threads, key)


def test_without_hit_positions_the_rest_is_the_same():
    s = SamplingSettings(candidates=CHUNK + 600, seed=13)
    full = draw(s, threads=2)
    c = sample_candidates(13, s, request(), threads=2, hit_positions=False)
    assert "hit_position" not in c and set(full) - set(c) == {"hit_position"}
    for key in c:
        assert np.array_equal(c[key], full[key]), key


def test_degenerate_attitude_gives_free_ends_as_the_separate_solve():
    """Gravity 0 and no hit acceleration: a = g, no thrust direction, NaN hit positions and
    durations. The separate solve took NaN ends as free; the fused draw does the same (its
    fallback path)."""
    s = SamplingSettings(candidates=1200, seed=4, hit_acceleration_max=0.0)
    zero = np.zeros(3)
    got = draw(s, gravity=zero)
    assert np.isnan(got["hit_position"]).all() and not got["normal_ok"].any()
    want = numpy_hit_states(s, 4, gravity=zero)
    # (NaN durations too, which primitives.solve refuses: the raw batch solve the planner called)
    n = s.candidates
    solved = {key: np.empty((n, 3)) for key in ("alpha", "beta", "gamma")}
    solved["cost"] = np.empty(n)
    row = lambda v: np.array(v, dtype=float).reshape(1, 3)  # noqa: E731
    _core.solve(row(START), row(V0), row(A0), want["hit_position"], want["hit_velocity"],
                want["hit_acceleration"], want["duration"], solved["alpha"], solved["beta"],
                solved["gamma"], solved["cost"], 1)
    for key in ("alpha", "beta", "gamma", "cost"):
        assert np.array_equal(got[key], solved[key], equal_nan=True), key


@pytest.mark.parametrize("seed", [0, 1, 2**32 - 1, 2**32, 2**64 + 5, 3**90])
def test_seed_words_are_numpys_entropy_words(seed):
    words = seed_words(seed)
    assert words.dtype == np.uint32
    assert sum(int(w) << (32 * i) for i, w in enumerate(words)) == seed
    assert len(words) == max(1, -(-seed.bit_length() // 32))


def test_bad_input_raises_value_error():
    s = SamplingSettings(candidates=10)
    with pytest.raises(ValueError, match="seed"):
        draw(s, seed=-1)
    with pytest.raises(ValueError, match="threads"):
        draw(s, threads=0)
    kernel = sampler(s)
    n = 4
    out = dict(position=np.empty((n, 3)), velocity=np.empty((n, 3)),
               acceleration=np.empty((n, 3)), duration=np.empty(n),
               normal_ok=np.empty(n, dtype=bool), alpha=np.empty((n, 3)), beta=np.empty((n, 3)),
               gamma=np.empty((n, 3)), cost=np.empty(n))
    words = seed_words(3)
    kernel.draw(words, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), **out)
    assert np.isfinite(out["cost"]).all()
    with pytest.raises(ValueError, match="start_velocity"):
        kernel.draw(words, (0.0, math.nan, 0.0), (0.0, 0.0, 0.0), **out)
    with pytest.raises(ValueError, match="start_acceleration"):
        kernel.draw(words, (0.0, 0.0, 0.0), (math.inf, 0.0, 0.0), **out)
    with pytest.raises(ValueError, match="seed"):
        kernel.draw(np.empty(0, dtype=np.uint32), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), **out)
    for name, bad in (("position", np.empty((n + 1, 3))), ("alpha", np.empty((n, 2))),
                      ("cost", np.empty(n - 1)), ("normal_ok", np.empty(n + 2, dtype=bool))):
        with pytest.raises(ValueError, match=name):
            kernel.draw(words, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), **{**out, name: bad})
