"""The planner's tiered certified check (``TieredLimits.check`` → ``_core.tiered_check``, batch.hpp
``check_batch_tiered``) against its definition spelled out with the public API: ``Batch.check``
under the main limits, then ``Batch.check`` of the sub-batch of HALFSPACE rejections under the
near-floor limits, whose statuses and witnesses replace the first ones."""

import numpy as np
import pytest

from aerialswing import _core
from aerialswing import primitives as prim
from aerialswing.planning.selection import TieredLimits

HALFSPACE = int(prim.Status.HALFSPACE)


def _batch(rng, n, one_start):
    p0 = np.array([[0.0, 0.0, 1.5]]) if one_start else rng.uniform(-0.5, 0.5, (n, 3)) + [0, 0, 1.5]
    v0 = np.zeros((1, 3)) if one_start else rng.normal(0, 0.5, (n, 3))
    a0 = np.zeros((1, 3)) if one_start else rng.normal(0, 0.5, (n, 3))
    pf = rng.uniform([-1, -1, 0.3], [2, 2, 2.0], (n, 3))
    vf = rng.normal(0, 1.5, (n, 3))
    af = rng.normal(0, 2.0, (n, 3))
    T = rng.uniform(0.6, 2.5, n)
    return prim.solve(p0, v0, a0, T, pf=pf, vf=vf, af=af)


def _limits(floor, acc):
    return prim.Limits(thrust=(3.0, 18.0), body_rate=4.0, velocity=(-4.0, 4.0),
                       acceleration=(-acc, acc), halfspaces=[((0.0, 0.0, 1.0), floor)],
                       spheres=[((1.0, 0.5, 1.4), 0.4)])


def _reference(batch, main, near):
    status, witness = (np.array(a) for a in batch.check(main, threads=1))
    again = np.flatnonzero(status == HALFSPACE)
    if near is not None and len(again):
        s2, w2 = batch[again].check(near, threads=1)
        status[again], witness[again] = s2, w2
    return status, witness


@pytest.mark.parametrize("one_start", [True, False])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tiered_check_is_the_two_checks(seed, one_start):
    rng = np.random.default_rng(seed)
    batch = _batch(rng, 3000, one_start)
    main, near = _limits(0.9, 6.0), _limits(0.5, 3.0)
    tiered = TieredLimits(main, near, HALFSPACE)
    ref_status, ref_witness = _reference(batch, main, near)
    status = tiered.check(batch, 1)
    np.testing.assert_array_equal(status, ref_status)
    # the retried rows and both outcomes of the retry occur (the test can tell the tiers apart)
    first = np.asarray(batch.check(main, threads=1)[0])
    retried = first == HALFSPACE
    assert retried.sum() > 20
    assert np.any(status[retried] == prim.Status.FEASIBLE)
    assert np.any(status[retried] != prim.Status.FEASIBLE)
    # witnesses too, through the binding (TieredLimits returns statuses only)
    main_c, near_c = tiered.core_limits()
    s = np.empty(len(batch), dtype=np.int8)
    w = np.empty(len(batch))
    _core.tiered_check(batch._p0, batch._v0, batch._a0, batch._alpha, batch._beta, batch._gamma,
                       batch._T, batch._gravity, main_c, near_c, HALFSPACE, s, w, 2)
    np.testing.assert_array_equal(s, ref_status)
    np.testing.assert_array_equal(w, ref_witness)


def test_without_near_floor_is_one_check():
    batch = _batch(np.random.default_rng(5), 500, True)
    main = _limits(0.9, 6.0)
    status = TieredLimits(main, None, HALFSPACE).check(batch, 1)
    np.testing.assert_array_equal(status, np.asarray(batch.check(main, threads=1)[0]))


def test_bad_shapes_are_value_errors():
    batch = _batch(np.random.default_rng(6), 10, False)
    main_c, _ = TieredLimits(_limits(0.9, 6.0), None, HALFSPACE).core_limits()
    s, w = np.empty(10, dtype=np.int8), np.empty(10)
    args = [batch._p0, batch._v0, batch._a0, batch._alpha, batch._beta, batch._gamma, batch._T,
            batch._gravity]
    with pytest.raises(ValueError, match="p0"):
        _core.tiered_check(np.zeros((4, 3)), *args[1:], main_c, None, HALFSPACE, s, w, 1)
    with pytest.raises(ValueError, match="duration"):
        _core.tiered_check(*args[:6], np.ones(3), args[7], main_c, None, HALFSPACE, s, w, 1)
    with pytest.raises(ValueError, match="witness"):
        _core.tiered_check(*args, main_c, None, HALFSPACE, s, np.empty(3), 1)
