"""Bad input raises ValueError naming the argument; reprs are runnable; arrays are read-only."""

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import aerialswing
from aerialswing import primitives as prim

Z = np.zeros(3)
P = np.array([0.0, 0.0, 1.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(p0=(np.nan, 0, 1)), "p0"),
        (dict(v0=(0, np.inf, 0)), "v0"),
        (dict(a0=(0, 0, -np.inf)), "a0"),
        (dict(pf=(np.inf, 0, 0)), "pf"),
        (dict(vf=(0, -np.inf, 0)), "vf"),
        (dict(af=(np.inf, np.nan, 0)), "af"),
        (dict(T=0.0), "T"),
        (dict(T=-1.0), "T"),
        (dict(T=np.nan), "T"),
        (dict(T=np.inf), "T"),
        (dict(T=[1.0, 0.0]), "T"),
        (dict(p0=np.zeros((4, 3)), v0=np.zeros((5, 3))), "v0.*p0|p0.*v0"),
        (dict(p0=np.zeros((4, 3)), T=np.ones(5)), "T"),
        (dict(pf=np.zeros((2, 3)), vf=np.zeros((3, 3))), "vf.*pf|pf.*vf"),
        (dict(p0=(0, 0)), "p0"),
        (dict(p0=np.zeros((2, 2))), "p0"),
        (dict(T=np.ones((2, 2))), "T"),
        (dict(p0="abc"), "p0"),
        (dict(gravity=(0, 0)), "gravity"),
        (dict(gravity=(0, 0, np.nan)), "gravity"),
        (dict(threads=0), "threads"),
        (dict(threads=1.5), "threads"),
    ],
)
def test_solve_bad_input(kwargs, match):
    args = dict(p0=P, v0=Z, a0=Z, T=1.0, pf=P + 1, vf=Z, af=Z)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        prim.solve(**args)


def test_solve_error_names_the_bad_entry():
    p0 = np.zeros((5, 3))
    p0[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"p0\[3, 1\] = (np\.float64\()?nan"):
        prim.solve(p0, Z, Z, 1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(thrust=(30, 5)), "f_min"),
        (dict(thrust=(5, 5)), "f_min"),
        (dict(thrust=(-1, 5)), "f_min"),
        (dict(thrust=(np.nan, 5)), "thrust"),
        (dict(thrust=(1, np.inf)), "thrust"),
        (dict(thrust=5), "thrust"),
        (dict(body_rate=-1.0), "body_rate"),
        (dict(body_rate=np.nan), "body_rate"),
        (dict(velocity=((1, 1, 1), (0, 2, 2))), "velocity.*lo > hi"),
        (dict(velocity=((np.nan, 0, 0), (1, 1, 1))), "velocity"),
        (dict(velocity=((np.inf, 0, 0), (np.inf, 1, 1))), "velocity"),
        (dict(acceleration=((0, 0, 0), (1, -1, 1))), "acceleration.*lo > hi"),
        (dict(acceleration=(0, 1, 2)), "acceleration"),
        (dict(halfspaces=[((0, 0, 0), 0.0)]), "halfspaces\\[0\\].*zero normal"),
        (dict(halfspaces=[((0, 0, 1), np.nan)]), "halfspaces\\[0\\]"),
        (dict(halfspaces=[((0, np.inf, 1), 0.0)]), "halfspaces\\[0\\]"),
        (dict(spheres=[((0, 0, 0), 1.0), ((1, 1, 1), -0.5)]), "spheres\\[1\\].*negative radius"),
        (dict(spheres=[((0, 0, np.nan), 1.0)]), "spheres\\[0\\]"),
        (dict(boxes=[((0, 0, 0), (1, -1, 1))]), "boxes\\[0\\].*lo > hi"),
        (dict(boxes=[((0, 0, 0), (1, np.inf, 1))]), "boxes\\[0\\]"),
        (dict(boxes=[((0, 0), (1, 1))]), "boxes\\[0\\]"),
    ],
)
def test_limits_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        prim.Limits(**kwargs)


def test_check_requires_limits():
    b = prim.solve(P, Z, Z, 1.0, pf=P + 1)
    with pytest.raises(ValueError, match="limits"):
        b.check({"thrust": (5, 30)})


def test_primitive_and_limits_repr_are_runnable():
    rng = np.random.default_rng(2)
    b = prim.solve(rng.uniform(0, 5, (3, 3)), rng.normal(size=3), rng.normal(size=3),
                   rng.uniform(0.5, 3, 3), pf=rng.uniform(0, 5, (3, 3)), gravity=(0.1, 0, -9.7))
    for p in b:
        q = eval(repr(p), {"aerialswing": aerialswing})
        assert isinstance(q, prim.Primitive) and q == p
        for name in ("p0", "v0", "a0", "alpha", "beta", "gamma", "gravity"):
            assert np.array_equal(getattr(q, name), getattr(p, name))
        assert q.duration == p.duration and q.cost == p.cost
    lim = prim.Limits(thrust=(5, 30), body_rate=20, velocity=(-np.inf, (1, 2, 3)),
                      acceleration=((-1, -2, -3), 4), halfspaces=[((0, 0, 1), 0.0)],
                      spheres=[((1, 2, 3), 0.5)], boxes=[((0, 0, 0), (1, 1, 1))])
    lim2 = eval(repr(lim), {"aerialswing": aerialswing})
    assert lim2 == lim and repr(lim2) == repr(lim)
    assert lim2.velocity == ((-np.inf,) * 3, (1.0, 2.0, 3.0))
    # the repr of a primitive reproduces its check result
    status, witness = b.check(lim)
    for i, p in enumerate(b):
        q = eval(repr(p), {"aerialswing": aerialswing})
        assert q.check(lim)[0] == status[i]


def test_repr_runs_in_a_fresh_interpreter():
    p = prim.solve(P, Z, Z, 1.5, pf=(1, 2, 3))[0]
    code = f"import aerialswing.primitives\np = {p!r}\nprint(p.cost)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout) == p.cost


def test_arrays_are_read_only_and_private():
    p0 = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    b = prim.solve(p0, Z, Z, 1.0, pf=P)
    p0[0, 0] = 99.0  # the caller's array is not shared
    assert b.p0[0, 0] == 0.0
    for name in ("alpha", "beta", "gamma", "cost", "duration", "p0", "v0", "a0"):
        arr = getattr(b, name)
        with pytest.raises(ValueError):
            arr[0] = 1.0


def test_indexing():
    rng = np.random.default_rng(4)
    b = prim.solve(rng.uniform(0, 5, (10, 3)), Z, Z, rng.uniform(0.5, 3, 10), pf=P)
    assert isinstance(b[-1], prim.Primitive)
    assert np.array_equal(b[-1].alpha, b.alpha[9])
    sub = b[b.duration > 1.5]
    assert isinstance(sub, prim.Batch) and len(sub) == int(np.sum(b.duration > 1.5))
    assert np.array_equal(sub.cost, b.cost[b.duration > 1.5])
    assert np.array_equal(b[2:5].gamma, b.gamma[2:5])
    with pytest.raises(IndexError):
        b[10]
    rebuilt = prim.Batch(b.p0, b.v0, b.a0, b.alpha, b.beta, b.gamma, b.duration)
    assert np.array_equal(rebuilt.cost, b.cost)


def test_cli_primitives_demo_runs():
    out = subprocess.run([sys.executable, "-m", "aerialswing", "primitives-demo", "--n", "500",
                          "--threads", "1"], capture_output=True, text=True, check=True)
    assert "FEASIBLE" in out.stdout and "cheapest feasible" in out.stdout


def test_batch_calls_release_the_gil():
    """A Python loop keeps its pace while check() runs in C++ on another thread (threads=1).

    Measured here: about 1.0 of its solo rate with the GIL released, about 0.15 with the GIL held
    for the call."""
    import threading
    import time

    rng = np.random.default_rng(8)
    n = 400_000
    b = prim.solve(rng.uniform(0, 5, (n, 3)), Z, Z, rng.uniform(0.5, 3, n),
                   pf=rng.uniform(0, 5, (n, 3)))
    lim = prim.Limits(thrust=(5, 30), body_rate=20, halfspaces=[((0, 0, 1), 0.0)])
    ratios = []
    for _ in range(3):
        state = {"done": False}

        def work():
            state["t0"] = time.perf_counter()
            b.check(lim, threads=1)
            state["t1"] = time.perf_counter()
            state["done"] = True

        t = time.perf_counter()
        count = 0
        while time.perf_counter() - t < 0.05:
            count += 1
        solo_rate = count / 0.05
        th = threading.Thread(target=work)
        th.start()
        count = 0
        while not state["done"]:
            time.perf_counter()
            count += 1
        th.join()
        ratios.append(count / (state["t1"] - state["t0"]) / solo_rate)
    assert max(ratios) > 0.4, ratios


# ---- issue 14 §1: every bad input a ValueError naming the argument and its value ----------------
BIG = 10**400  # a Python int that no float holds


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(T=BIG), r"^T is too large for a float, got an integer of 401 digits"),
        (dict(p0=(BIG, 0, 1)), r"^p0\[0\] is too large for a float"),
        (dict(pf=(0, BIG, 1)), r"^pf\[1\] is too large"),
        (dict(gravity=(0, 0, -BIG)), r"^gravity\[2\] is too large"),
        (dict(threads=2**31), r"^threads must be None or an integer in \[1, \d+\], got 2147483648"),
        (dict(T="1.0"), r"^T must be numeric, got a string '1.0'"),
        (dict(p0=["1", "2", "3"]), r"^p0 must be a real number or array, got a string"),
        (dict(p0=np.array(["1", "2", "3"])), r"^p0 .*string"),
        (dict(p0=b"abc"), r"^p0 .*string"),
        (dict(p0=np.array([0, 0, 1 + 0j])), r"^p0 .*complex"),
        (dict(vf=[0j, 0, 0]), r"^vf .*complex"),
        (dict(T=np.datetime64(1, "D")), r"^T .*datetime64"),
        (dict(T=np.timedelta64(1, "s")), r"^T .*timedelta64"),
        (dict(T=True), r"^T .*boolean: True"),
        (dict(T=np.array([True, True])), r"^T .*boolean"),
        (dict(a0=[False, 0, 0]), r"^a0\[0\] must be a real number, got False"),
        (dict(pf=[1, None, 2]), r"^pf\[1\] must be a real number, got None \(NaN marks a free entry\)"),
        (dict(af=[[0, 0, 0], [0, None, 0]]), r"^af\[1, 1\] must be a real number, got None"),
        (dict(p0=[0, 0, object()]), r"^p0\[2\] must be a real number"),
    ],
)
def test_solve_refuses_what_numpy_would_convert(kwargs, match):
    """Each of these failed on main: OverflowError, TypeError, or silently converted."""
    args = dict(p0=P, v0=Z, a0=Z, T=1.0, pf=P + 1, vf=Z, af=Z)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        prim.solve(**args)


def test_nan_still_frees_an_axis_and_none_still_frees_all():
    """The documented ways to free an end quantity keep working (None for the whole vector)."""
    b_nan = prim.solve(P, Z, Z, 1.0, pf=(1.0, np.nan, 2.0))
    b_axis = prim.solve(P, Z, Z, 1.0, pf=(1.0, np.nan, 2.0), vf=None)
    assert np.array_equal(b_nan.alpha, b_axis.alpha)
    assert b_nan.alpha[0, 1] == 0.0   # free position on y: alpha = 0 (optimality)
    # numpy ints and floats are numbers: the same primitive as Python floats
    same = prim.solve(np.array([0, 0, 1], dtype=np.int32), Z, Z, np.float32(1.0),
                      pf=[np.int64(1), np.float64(np.nan), 2])
    assert np.array_equal(same.alpha, b_nan.alpha)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(body_rate=BIG), r"^body_rate is too large for a float"),
        (dict(thrust=(0, BIG)), r"^thrust f_max is too large"),
        (dict(thrust=("1", 5)), r"^thrust f_min .*string"),
        (dict(body_rate=True), r"^body_rate .*boolean"),
        (dict(body_rate=3 + 0j), r"^body_rate .*complex"),
        (dict(spheres=[((0, 0, BIG), 1.0)]), r"^spheres\[0\] center\[2\] is too large"),
        (dict(halfspaces=[((0, 0, 1), None)]), r"^halfspaces\[0\] offset must be a real number, got None"),
        (dict(velocity=((-1, None, -1), 1)), r"^velocity lo\[1\] must be a real number, got None"),
    ],
)
def test_limits_refuse_what_numpy_would_convert(kwargs, match):
    with pytest.raises(ValueError, match=match):
        prim.Limits(**kwargs)


def test_messages_show_plain_python_values():
    """np.float64(30.0) in a message reads as 30.0 (numpy 2 reprs name the type)."""
    with pytest.raises(ValueError) as info:
        prim.Limits(thrust=(np.float64(30.0), np.float64(5.0)))
    assert "(30.0, 5.0)" in str(info.value) and "np." not in str(info.value)
    with pytest.raises(ValueError) as info:
        prim.solve(P, Z, Z, 1.0, threads=np.int64(0))
    assert str(info.value).endswith("got 0")


def test_batch_methods_refuse_bad_times_and_threads():
    b = prim.solve(P, Z, Z, 1.0, pf=P + 1)
    with pytest.raises(ValueError, match=r"^t .*string"):
        b.sample("0.5")
    with pytest.raises(ValueError, match=r"^t is too large"):
        b.sample(BIG)
    with pytest.raises(ValueError, match=r"^threads"):
        b.check(prim.Limits(body_rate=1.0), threads=2**31)
    with pytest.raises(ValueError, match=r"^duration .*boolean"):
        prim.Primitive(Z, Z, Z, Z, Z, Z, True)


@pytest.mark.parametrize("kwargs, match", [
    (dict(n=-1), r"^n must be an integer >= 1, got -1"),
    (dict(n=10.0), r"^n must be an integer, got 10.0"),
    (dict(seed=-1), r"^seed must be an integer >= 0"),
    (dict(threads=0), r"^threads"),
])
def test_demo_refuses_bad_counts(kwargs, match):
    with pytest.raises(ValueError, match=match):
        prim.demo(**kwargs, out=lambda *_: None)


def test_limits_with_spheres_is_the_constructor_with_those_spheres():
    base = prim.Limits(thrust=(1.0, 20.0), body_rate=3.0, velocity=((-4, -4, -2), (4, 4, 2)),
                       acceleration=(-5.0, 5.0), halfspaces=[((0, 0, 1), 0.5)],
                       spheres=[((1, 2, 3), 0.5)], boxes=[((0, 0, 0), (1, 1, 1))])
    base._pack()                      # a packed base hands its packed arrays on
    spheres = [((4.0, 5.0, 6.0), 0.25), ((1, 2, 3), 0.5)]
    derived = base.with_spheres(spheres)
    fresh = prim.Limits(thrust=(1.0, 20.0), body_rate=3.0, velocity=((-4, -4, -2), (4, 4, 2)),
                        acceleration=(-5.0, 5.0), halfspaces=[((0, 0, 1), 0.5)],
                        spheres=spheres, boxes=[((0, 0, 0), (1, 1, 1))])
    assert repr(derived) == repr(fresh) and derived == fresh
    for key, value in fresh._pack().items():
        assert np.array_equal(derived._pack()[key], value), key
    assert base.spheres == (((1.0, 2.0, 3.0), 0.5),)          # the base is unchanged
    unpacked = prim.Limits(spheres=[((0, 0, 0), 1.0)]).with_spheres([])
    assert unpacked.spheres == () and unpacked._pack()["spheres"].shape == (0, 4)


@pytest.mark.parametrize("spheres, match", [
    ([((0, 0, np.nan), 1.0)], r"spheres\[0\] center"),
    ([((0, 0, 0), -1.0)], r"spheres\[0\]: negative radius"),
    ([((0, 0, 0),)], r"spheres\[0\] must be a pair"),
    ([((0.0, 0.0, 0.0), 1.0), ((0.0, 0.0, 0.0), float("inf"))], r"spheres\[1\] radius"),
    ([((0.0, 0.0, 0.0), 1.0), ((0.0, 0.0, "1"), 1.0)], r"spheres\[1\] center"),
])
def test_limits_with_spheres_validates_them(spheres, match):
    with pytest.raises(ValueError, match=match):
        prim.Limits(body_rate=1.0).with_spheres(spheres)


@pytest.mark.parametrize("kwargs, match", [
    (dict(halfspaces=np.zeros((2, 4))), r"^halfspaces\[0\] must be a pair \(normal, offset\)"),
    (dict(spheres=np.zeros((1, 4))), r"^spheres\[0\] must be a pair \(center, radius\)"),
    (dict(boxes=np.zeros((1, 6))), r"^boxes\[0\] must be a pair \(lo, hi\)"),
    (dict(halfspaces=[(0, 0, 1)]), r"^halfspaces\[0\] must be a pair \(normal, offset\)"),
])
def test_limits_name_a_list_given_as_an_array(kwargs, match):
    """An array for a list argument raised numpy's "truth value of an array ... is ambiguous"
    (``halfspaces or ()``), naming no argument; a halfspace was asked to be "(lo, hi)"."""
    with pytest.raises(ValueError, match=match):
        prim.Limits(**kwargs)


def _core_outputs(n=4, k=5):
    """A valid raw call of each wrapped core function, its outputs by name, and the call."""
    from aerialswing import _core

    b = prim.solve(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.ones(n),
                   pf=np.ones((n, 3)))
    ins = [np.ascontiguousarray(x) for x in (b.p0, b.v0, b.a0, b.alpha, b.beta, b.gamma)]
    T, g = np.ascontiguousarray(b.duration), np.ascontiguousarray(b.gravity)
    ends = [np.ones((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))]
    limits = prim.Limits(thrust=(5, 30))._pack()
    times = np.ones((n, k))
    return {
        "solve": (dict(alpha=(n, 3), beta=(n, 3), gamma=(n, 3), cost=(n,)),
                  lambda o: _core.solve(*ins[:3], *ends, T, o["alpha"], o["beta"], o["gamma"],
                                        o["cost"], 1)),
        "cost": (dict(out=(n,)), lambda o: _core.cost(*ins, T, o["out"], 1)),
        "check": (dict(status=(n,), witness=(n,)),
                  lambda o: _core.check(*ins, T, g, **limits, status=o["status"],
                                        witness=o["witness"], threads=1)),
        "sample": (dict(position=(n, k, 3), velocity=(n, k, 3), acceleration=(n, k, 3),
                        jerk=(n, k, 3), snap=(n, k, 3)),
                   lambda o: _core.sample(*ins, T, times, o["position"], o["velocity"],
                                          o["acceleration"], o["jerk"], o["snap"], 1)),
    }


def _outputs(shapes, bad=None, how=None):
    out = {name: np.empty(shape, dtype=np.int8 if name == "status" else np.float64)
           for name, shape in shapes.items()}
    if bad is not None:
        shape = shapes[bad]
        out[bad] = {"int64": lambda: np.zeros(shape, dtype=np.int64),
                    "float32": lambda: np.zeros(shape, dtype=np.float32),
                    "strided": lambda: np.zeros(shape[:-1] + (2 * shape[-1],))[..., ::2],
                    "fortran": lambda: np.asfortranarray(np.zeros(shape))}[how]()
    return out


@pytest.mark.parametrize("how", ["int64", "float32", "strided", "fortran"])
@pytest.mark.parametrize("function", ["solve", "cost", "check", "sample"])
def test_core_refuses_outputs_it_would_fill_a_copy_of(function, how):
    """nanobind converted an output of another dtype or layout to a temporary float64 copy and
    the core wrote into that: the call returned, the caller's array unchanged (results lost
    silently). Now a TypeError; the right outputs still work."""
    shapes, call = _core_outputs()[function]
    call(_outputs(shapes))
    for name, shape in shapes.items():
        if how == "fortran" and len(shape) == 1:
            continue   # a 1-D array is C- and Fortran-contiguous at once
        if name == "status" and how in ("int64", "float32"):
            continue   # status is int8: another integer or float type is the same case as below
        with pytest.raises(TypeError, match="incompatible function arguments"):
            call(_outputs(shapes, name, how))
    if "status" in shapes:
        with pytest.raises(TypeError, match="incompatible function arguments"):
            call(dict(_outputs(shapes), status=np.zeros(4, dtype=np.int32)))

_ANYTHING = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**400, 10**400),
                      st.booleans(), st.none(), st.text(max_size=3), st.complex_numbers(max_magnitude=10),
                      st.just(np.float32(2.5)), st.just(np.int64(-7)), st.just(np.array(1.0)))


@settings(max_examples=400, deadline=None, derandomize=True)
@given(_ANYTHING, st.floats(-1e3, 1e3), st.floats(0.0, 1e3), st.booleans())
def test_real_in_accepts_exactly_the_finite_real_numbers_of_its_interval(value, low, width, open_low):
    """The settings' shared rule (``_validate.real_in``, built on ``real_scalar``): a Python or
    numpy int or float, not bool, finite (a huge int is not), inside [low, high] (open at low on
    request); anything else is the caller's message with the name and the plainly shown value."""
    from aerialswing.primitives._validate import real_in, show

    high = low + width
    is_real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    try:
        x = float(value) if is_real else None
    except OverflowError:   # an int beyond the double range: a number, not a finite one
        x = math.nan
    inside = x is not None and math.isfinite(x) and (x > low if open_low else x >= low) and x <= high
    if inside:
        assert real_in("k", value, "{name}: bad {value}", low=low, high=high, low_open=open_low) == x
    else:
        with pytest.raises(ValueError) as caught:
            real_in("k", value, "{name}: bad {value}", low=low, high=high, low_open=open_low)
        assert str(caught.value) == f"k: bad {show(value)}"


def test_check_ranges_names_the_entry_and_skips_none():
    from types import SimpleNamespace

    from aerialswing.primitives._validate import check_ranges, ranges_doc

    table = {"speed": (0.0, 50.0, "m/s", "faster than flight"), "pair": (-1.0, 1.0, "", "a share")}
    check_ranges(SimpleNamespace(speed=50.0, pair=None), table)
    with pytest.raises(ValueError, match=r"^s\.pair\[1\]: must be in \[-1, 1\] \(a share\), got 2\.0$"):
        check_ranges(SimpleNamespace(speed=1.0, pair=(0.5, 2.0)), table, "s.")
    with pytest.raises(ValueError, match=r"^speed: must be in \[0, 50\] m/s \(faster than flight\), got 1e\+308$"):
        check_ranges(SimpleNamespace(speed=1e308, pair=None), table)
    assert "- ``speed``: [0, 50] m/s (faster than flight)" in ranges_doc(table)
