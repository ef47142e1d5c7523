"""The C++ whole-body binding (``_core.wholebody_*``, ``_core.WholeBodyModel``): bad input is a
ValueError naming the argument (never a crash), NaN is never feasible, and every accepted input
layout (strided views, Fortran order, lists, (3,) vectors for one sample, int arrays) gives the
numbers of the plain float64 layout."""

import numpy as np
import pytest
from robot_helpers import SQUARE, poly_trajectory

from aerialswing import _core
from aerialswing.robot import wholebody as wb


def plain_piece(model, K=6, seed=0):
    rng = np.random.default_rng(seed)
    args, _ = poly_trajectory(rng, model.n_joints, np.r_[SQUARE, 0.2], np.linspace(0, 1, K), joint_scale=0.2)
    return (np.linspace(0.0, 1.0, K), *args[:5], 0.1, *args[6:9])


def outputs(model, K):
    N, n = model.n_rotors, model.n_joints
    return [np.empty((K, 3, 3)), np.empty((K, 3)), np.empty((K, 3)), np.empty(K), np.empty((K, 3)),
            np.empty((K, N)), np.empty((K, n)), np.empty(K), np.empty((K, 3))]


def call(model, pieces, K, items=10, check=True, margin=0.0, out=None):
    out = outputs(model, K) if out is None else out
    return _core.wholebody_pieces(model._fast, pieces, items, check, margin, *out), out


def test_kernel_call_matches_the_api(hydrus):
    piece = plain_piece(hydrus)
    res, out = call(hydrus, [piece], 6)
    chk = hydrus.check_whole_body(*piece)
    assert res[0][0] == wb._CODES.index(chk.reason) and res[0][4] == 6
    np.testing.assert_array_equal(out[5], chk.inverse_dynamics.rotor_thrusts)


@pytest.mark.parametrize("index, name", [(1, "cog_position"), (2, "cog_velocity"), (3, "cog_acceleration"),
                                         (4, "cog_jerk"), (5, "cog_snap"), (7, "q"), (8, "q_dot"), (9, "q_ddot")])
def test_bad_arrays_name_the_argument(hydrus, index, name):
    piece = list(plain_piece(hydrus))
    good = piece[index]
    for bad in (good[:, :2].copy(), good[:4].copy(), good.astype(np.float32), good[None], "text"):
        piece[index] = bad
        # K is cog_position's row count: fewer rows there are reported on the next argument
        word = "cog_velocity: expected shape \\(4, 3\\)" if index == 1 and np.shape(bad) == (4, 3) else name
        with pytest.raises(ValueError, match=rf"pieces\[0\] {word}"):
            call(hydrus, [tuple(piece)], 6)
    nan = good.copy()
    nan[3, 0] = np.nan
    piece[index] = nan
    with pytest.raises(ValueError, match=rf"pieces\[0\] {name}: contains NaN or inf \(first bad sample 3\)"):
        call(hydrus, [tuple(piece)], 6)
    inf = good.copy()
    inf[0, -1] = np.inf
    piece[index] = inf
    with pytest.raises(ValueError, match=rf"{name}: contains NaN or inf \(first bad sample 0\)"):
        call(hydrus, [tuple(piece)], 6)


def test_bad_pieces_times_yaw_margin_outputs(hydrus):
    piece = plain_piece(hydrus)
    with pytest.raises(ValueError, match=r"pieces\[1\]: expected 10 items, got 9"):
        call(hydrus, [piece, piece[:9]], 12)
    with pytest.raises(ValueError, match=r"pieces\[0\] times: must be strictly increasing"):
        call(hydrus, [(piece[0][::-1], *piece[1:])], 6)
    with pytest.raises(ValueError, match=r"pieces\[0\] times: 5 samples"):
        call(hydrus, [(piece[0][:5], *piece[1:])], 6)
    with pytest.raises(ValueError, match=r"pieces\[0\] times"):
        call(hydrus, [(np.r_[0.0, np.nan, 1, 2, 3, 4], *piece[1:])], 6)
    with pytest.raises(ValueError, match=r"pieces\[0\] yaw"):
        call(hydrus, [(*piece[:6], np.zeros(4), *piece[7:])], 6)
    with pytest.raises(ValueError, match=r"pieces\[0\] yaw"):
        call(hydrus, [(*piece[:6], float("nan"), *piece[7:])], 6)
    with pytest.raises(ValueError, match=r"pieces\[0\] yaw"):
        call(hydrus, [(*piece[:6], "north", *piece[7:])], 6)
    for margin in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="thrust_margin"):
            call(hydrus, [piece], 6, margin=margin)
    out = outputs(hydrus, 6)
    out[5] = np.empty((6, 3))
    with pytest.raises(ValueError, match="rotor_thrusts"):
        call(hydrus, [piece], 6, out=out)
    with pytest.raises(ValueError, match="attitude"):
        call(hydrus, [piece], 7)                       # outputs sized for another K
    with pytest.raises(ValueError, match="items"):
        call(hydrus, [piece], 6, items=11)
    with pytest.raises((ValueError, TypeError)):
        call(hydrus, 5, 6)
    with pytest.raises(ValueError, match=r"pieces\[0\]"):
        call(hydrus, [5], 6)
    # inverse dynamics only: times unused (None)
    res, out = call(hydrus, [(None, *piece[1:])], 6, check=False)
    assert res is None and np.isfinite(out[5]).all()


def test_model_description_checks(hydrus):
    fk = hydrus._fast
    assert fk.planar and fk.n_rotors == hydrus.n_rotors and fk.n_joints == hydrus.n_joints
    limits_only = wb._description(hydrus)
    assert not limits_only.planar
    piece = plain_piece(hydrus)
    with pytest.raises(ValueError, match="model: no planar"):
        _core.wholebody_pieces(limits_only, [piece], 10, True, 0.0, *outputs(hydrus, 6))
    pm = hydrus._pin
    base = dict(mass=hydrus.mass, gravity=hydrus.gravity, thrust_min=hydrus.thrust_min, thrust_max=hydrus.thrust_max,
                position_min=hydrus.joint_position_min, position_max=hydrus.joint_position_max,
                velocity_max=hydrus.joint_velocity_max, torque_max=hydrus.joint_torque_max,
                singular_tolerance=0.05, drag_ratio=hydrus.drag_ratio, allocation_length=0.3,
                rotor_spin=hydrus.rotor_spin)
    nb = pm.njoints - 1
    planar = dict(parent=np.arange(-1, nb - 1), alpha=np.zeros(nb), offset=np.zeros((nb, 3)), axis_sign=np.ones(nb),
                  body_mass=np.ones(nb), lever=np.zeros((nb, 3)), inertia=np.tile(np.eye(3).ravel(), (nb, 1)),
                  rotor_body=np.arange(4), rotor_hub=np.zeros((4, 3)), rotor_axis=np.ones(4))
    _core.WholeBodyModel(**base, **planar)             # well-formed
    for key, bad, word in [("parent", np.array([0, 0, 1, 2, 3]), "parent"),
                           ("parent", np.array([-1, 0, 4, 2, 3]), "parent"),
                           ("parent", np.arange(-1, nb), "parent"),
                           ("rotor_body", np.array([0, 1, 2, 9]), "rotor_body"),
                           ("body_mass", -np.ones(nb), "body_mass"),
                           ("inertia", np.zeros((nb, 8)), "inertia"),
                           ("lever", np.full((nb, 3), np.nan), "lever")]:
        with pytest.raises(ValueError, match=word):
            _core.WholeBodyModel(**base, **{**planar, key: bad})
    for key, bad, word in [("mass", -1.0, "mass"), ("mass", float("nan"), "mass"),
                           ("thrust_min", np.zeros(40), "thrust_min"),
                           ("thrust_max", np.full(4, np.nan), "thrust_max"),
                           ("velocity_max", np.zeros(3), "velocity_max"),
                           ("allocation_length", 0.0, "allocation_length"),
                           ("drag_ratio", -0.1, "drag_ratio")]:
        with pytest.raises(ValueError, match=word):
            _core.WholeBodyModel(**{**base, key: bad}, **planar)
    # no limit (inf) is allowed, NaN is not
    _core.WholeBodyModel(**{**base, "torque_max": np.full(hydrus.n_joints, np.inf)}, **planar)


def test_flatness_and_evaluate_bindings_check_shapes(hydrus):
    K = 4
    z = np.zeros((K, 3))
    R, w, wd, th = np.empty((K, 3, 3)), np.empty((K, 3)), np.empty((K, 3)), np.empty(K)
    _core.wholebody_flatness(1.0, 9.81, z, z, z, 0.0, 0.0, 0.0, R, w, wd, th)
    np.testing.assert_array_equal(R, np.tile(np.eye(3), (K, 1, 1)))
    assert (th == 9.81).all()
    with pytest.raises(ValueError, match="cog_jerk"):
        _core.wholebody_flatness(1.0, 9.81, z, z[:3], z, 0.0, 0.0, 0.0, R, w, wd, th)
    with pytest.raises(ValueError, match="yaw_rate"):
        _core.wholebody_flatness(1.0, 9.81, z, z, z, 0.0, np.zeros(3), 0.0, R, w, wd, th)
    with pytest.raises(ValueError, match="body_rate"):
        _core.wholebody_flatness(1.0, 9.81, z, z, z, 0.0, 0.0, 0.0, R, w[:2], wd, th)
    n, N = hydrus.n_joints, hydrus.n_rotors
    t = np.linspace(0, 1, K)
    q = np.zeros((K, n))
    args = [t, q, q, th, R, np.zeros((K, 3)), np.full((K, N), 9.0), np.zeros((K, n)), np.ones(K), 0.0]
    code, index, time, err, = _core.wholebody_evaluate(hydrus._fast, *args)
    assert (code, index, time) == (0, None, None) and err == 0.0
    for i, word in [(1, "q"), (5, "torque"), (6, "rotor_thrusts"), (7, "joint_torques"), (8, "allocation_condition")]:
        bad = list(args)
        bad[i] = bad[i][:2]
        with pytest.raises(ValueError, match=word):
            _core.wholebody_evaluate(hydrus._fast, *bad)
    bad = list(args)
    bad[0] = t[::-1].copy()
    with pytest.raises(ValueError, match="times"):
        _core.wholebody_evaluate(hydrus._fast, *bad)
    # NaN results are never feasible
    nan = list(args)
    nan[6] = nan[6].copy()
    nan[6][2, 1] = np.nan
    assert _core.wholebody_evaluate(hydrus._fast, *nan)[:3] == (wb._CODES.index("non_finite"), 2, t[2])


def test_every_input_layout_gives_the_same_numbers(hydrus):
    piece = plain_piece(hydrus, K=5, seed=3)
    args = piece[1:]
    want = hydrus.inverse_dynamics(*args)
    # strided views and Fortran order go to the kernel without copies; lists and ints are converted
    wide = [np.asfortranarray(x) if isinstance(x, np.ndarray) else x for x in args]
    strided = [np.repeat(x, 2, axis=1)[:, ::2] if isinstance(x, np.ndarray) else x for x in args]
    assert not strided[0].flags.c_contiguous
    lists = [x.tolist() if isinstance(x, np.ndarray) else x for x in args]
    for variant in (wide, strided, lists):
        got = hydrus.inverse_dynamics(*variant)
        for name in wb._ID_FIELDS:
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    ints = [np.zeros((5, 3), dtype=int)] * 5 + [0, np.tile(np.r_[1, 1, 1, 0], (5, 1)), np.zeros((5, 4), int),
                                               np.zeros((5, 4), int)]
    floats = [np.zeros((5, 3))] * 5 + [0.0, np.tile(np.r_[1.0, 1, 1, 0], (5, 1)), np.zeros((5, 4)), np.zeros((5, 4))]
    a, b = hydrus.inverse_dynamics(*ints), hydrus.inverse_dynamics(*floats)
    np.testing.assert_array_equal(a.rotor_thrusts, b.rotor_thrusts)
    # one sample as (3,) / (n,) vectors
    one = hydrus.inverse_dynamics(*[x[0] if isinstance(x, np.ndarray) else x for x in args])
    np.testing.assert_array_equal(one.rotor_thrusts, want.rotor_thrusts[:1])
    # per-sample yaw equals the scalar yaw repeated
    rep = hydrus.inverse_dynamics(*args[:5], np.full(5, args[5]), *args[6:])
    np.testing.assert_array_equal(rep.rotor_thrusts, want.rotor_thrusts)
