"""Input validation shared by the whole package: arrays and numbers in, ValueError naming the
argument and its value out.

Every public entry point (``primitives``, ``planning``, ``sim``, the CLI) converts its numeric
arguments here, so the rules are the same everywhere:

- a number is a real number: Python ``int``/``float``, a numpy integer or float, or an array or
  (nested) sequence of them. Strings (``'1.0'``), bytes, ``bool``, complex, datetime64 /
  timedelta64 and ``None`` entries are refused, not converted: numpy would parse the string,
  drop the imaginary part, count days, read ``True`` as 1 and ``None`` as NaN, all silently.
  (NaN itself is a float; each caller says whether it allows it, e.g. a free end quantity.)
- a Python int too large for a float (``10**400``) is a ValueError, not numpy's OverflowError.
- messages show values as plain Python (``30.0``, not ``np.float64(30.0)``) and shorten long
  ones (:func:`show`).
- settings classes test "is this a finite real number" with :func:`real_scalar` /
  :func:`real_in` (each keeping its own wording) and their plausible ranges with
  :func:`check_ranges`: a table per class, ``field: (low, high, unit, reason)``, which
  :func:`ranges_doc` appends to the class docstring, so an absurd but finite value (1e308,
  1e-308, a huge int) is refused where it is given, naming the field.

Why hand-written: numpy's ``asarray(x, dtype=float)`` is exactly the silent conversion to avoid,
and the argument names must appear in the message, which no validation library gives for free
without a schema per call.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

__all__ = ["as_float_array", "vec3_rows", "durations", "threads_arg", "first_bad", "show",
           "real_number", "real_scalar", "real_in", "in_range", "entries_in_range", "check_ranges",
           "ranges_doc", "integer", "MAX_THREADS"]

#: The largest ``threads`` argument (the C++ core takes an ``int``; more workers than this is
#: never useful, and the core never starts more than one per 2048 items anyway).
MAX_THREADS = 4096

_KIND_NAMES = {"b": "a boolean", "c": "complex", "U": "a string", "S": "bytes",
               "M": "a datetime64", "m": "a timedelta64", "V": "a structured value"}


def _is_int(x) -> bool:
    """A Python or numpy integer; not bool, not timedelta64 (a numpy integer subclass)."""
    return (isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))
            and not isinstance(x, np.timedelta64))


def show(value, limit: int = 80) -> str:
    """``repr`` of ``value`` for an error message: numpy scalars and arrays as plain Python,
    huge integers by their size, everything cut to about ``limit`` characters."""
    if _is_int(value):
        value = int(value)
        if abs(value) > 10**30:
            return f"an integer of {len(str(abs(value)))} digits"
        return repr(value)
    if isinstance(value, np.ndarray) and value.size > 64:
        return f"<array of shape {value.shape}>"
    text = repr(_plain(value))
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _plain(value):
    """numpy scalars and arrays, also inside tuples and lists, as Python numbers and lists."""
    if isinstance(value, (np.datetime64, np.timedelta64)):
        return value     # its repr says what it is; .item() would give a datetime.date
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist() if value.dtype.kind not in "mM" else value
    if type(value) in (tuple, list) and len(value) <= 64:
        return type(value)(_plain(x) for x in value)
    return value


def _is_real(x) -> bool:
    return _is_int(x) or (isinstance(x, (numbers.Real, np.floating))
                          and not isinstance(x, (bool, np.bool_, np.timedelta64)))


def _object_to_float(name: str, arr: np.ndarray, value) -> np.ndarray:
    """An object array (mixed types, huge ints, None entries) entry by entry."""
    out = np.empty(arr.shape, dtype=np.float64)
    flat = out.reshape(-1)
    for k, x in enumerate(arr.reshape(-1).tolist()):
        if not _is_real(x):
            where = _index(arr.shape, k)
            what = "None" if x is None else show(x)
            hint = " (NaN marks a free entry)" if x is None else ""
            raise ValueError(f"{name}{where} must be a real number, got {what}{hint}")
        try:
            flat[k] = float(x)
        except OverflowError:
            raise ValueError(f"{name}{_index(arr.shape, k)} is too large for a float, got "
                             f"{show(x)}") from None
    return out


def _first_bool(value, prefix=()):
    """(index, entry) of the first bool in nested lists/tuples, or None."""
    for i, x in enumerate(value):
        if isinstance(x, (bool, np.bool_)):
            return (*prefix, i), x
        if isinstance(x, (list, tuple)):
            found = _first_bool(x, (*prefix, i))
            if found is not None:
                return found
    return None


def _index(shape, k: int) -> str:
    if not shape:
        return ""
    return "[" + ", ".join(str(int(i)) for i in np.unravel_index(k, shape)) + "]"


def as_float_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array, or ValueError naming ``name`` (see the module docstring)."""
    if isinstance(value, np.ndarray):
        arr = value
    elif isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be numeric, got a string {show(value)}")
    else:
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError) as exc:   # ragged nesting, unconvertible objects
            raise ValueError(f"{name} must be numeric, got {show(value)}") from exc
        except OverflowError:
            raise ValueError(f"{name} is too large for a float, got {show(value)}") from None
    kind = arr.dtype.kind
    if kind in "iuf" and isinstance(value, (list, tuple)):
        where = _first_bool(value)   # numpy reads [False, 0, 0] as integers
        if where is not None:
            index, x = where
            raise ValueError(f"{name}[{', '.join(map(str, index))}] must be a real number, got {x!r}")
    if kind == "f":
        return arr if arr.dtype == np.float64 else arr.astype(np.float64)
    if kind in "iu":
        return arr.astype(np.float64)
    if kind == "O":
        return _object_to_float(name, arr, value)
    what = _KIND_NAMES.get(kind, f"dtype {arr.dtype}")
    raise ValueError(f"{name} must be a real number or array, got {what}: {show(value)}")


def real_number(name: str, value, *, finite: bool = True, minimum: float | None = None,
                strict_minimum: bool = False) -> float:
    """A real scalar as a Python float (finite unless ``finite=False``; >= or > ``minimum``)."""
    arr = as_float_array(name, value)
    if arr.ndim != 0:
        raise ValueError(f"{name} must be a scalar, got shape {arr.shape}")
    x = float(arr)
    if finite and not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x!r}")
    if minimum is not None and (x < minimum or (strict_minimum and x == minimum) or math.isnan(x)):
        raise ValueError(f"{name} must be {'>' if strict_minimum else '>='} {minimum!r}, got {x!r}")
    return x


def real_scalar(value) -> float | None:
    """A real scalar (Python or numpy int or float; not bool, string, None, complex or an array)
    as a float, an int too large for a float as ±inf; None for anything else. The one test of
    "is this a number" that the settings classes build their checks and messages on."""
    if _is_int(value):
        try:
            return float(value)
        except OverflowError:
            return math.inf if value > 0 else -math.inf
    return float(value) if _is_real(value) else None


def real_in(name: str, value, message: str, *, low: float = -math.inf, high: float = math.inf,
            low_open: bool = False, high_open: bool = False) -> float:
    """A finite real scalar (:func:`real_scalar`) in the interval from ``low`` to ``high`` (open
    at an end with ``low_open`` / ``high_open``) as a Python float; otherwise
    ``ValueError(message)`` with ``{name}`` and ``{value}`` (the value as :func:`show` prints it)
    filled in. The message is the caller's: each settings class keeps its own wording, the rule
    for what is a number is this module's."""
    x = real_scalar(value)
    if x is None or not math.isfinite(x) or not ((x > low if low_open else x >= low)
                                                 and (x < high if high_open else x <= high)):
        raise ValueError(message.format(name=name, value=show(value)))
    return x


def in_range(name: str, value, bounds: tuple) -> float:
    """``value`` checked against a plausible range ``bounds = (low, high, unit, why)`` (closed;
    ``why`` says where the bound comes from): a float, or a ValueError naming ``name``, the range
    with its reason and the value. For the settings classes' ``RANGES`` tables: absurd but finite
    values (1e308, 1e-308, a huge int) are refused where they are given, not deep in a run under
    an internal name."""
    low, high, unit, why = bounds
    return real_in(name, value, f"{{name}}: must be in {_span(low, high, unit)} ({why}), got {{value}}",
                   low=low, high=high)


def _span(low: float, high: float, unit: str) -> str:
    return f"[{low:g}, {high:g}]" + (f" {unit}" if unit else "")


def check_ranges(obj, ranges: dict, prefix: str = "") -> None:
    """Every field of ``obj`` named in ``ranges`` (:func:`in_range`'s bounds) inside its range:
    a scalar, or each entry of a tuple / list / array (named ``field[i]``); None is skipped
    (an optional field left out). Run after a class's own checks, which keep their messages."""
    for name, bounds in ranges.items():
        value = getattr(obj, name)
        if value is not None:
            entries_in_range(prefix + name, value, bounds)


def entries_in_range(name: str, value, bounds: tuple) -> None:
    """:func:`in_range` for a scalar, or for each entry of a tuple / list / array (named
    ``name[i]``; the entries already checked to be numbers)."""
    if isinstance(value, (tuple, list, np.ndarray)):
        for i, x in enumerate(np.asarray(value, dtype=float).reshape(-1).tolist()):
            in_range(f"{name}[{i}]", x, bounds)
    else:
        in_range(name, value, bounds)


def ranges_doc(ranges: dict) -> str:
    """Docstring lines for a ``RANGES`` table (appended to the class docstring, so that it states
    the bounds the class checks)."""
    lines = [f"    - ``{name}``: {_span(low, high, unit)} ({why})"
             for name, (low, high, unit, why) in ranges.items()]
    return ("\n\n    Plausible ranges (a ValueError names the field outside them):\n\n"
            + "\n".join(lines) + "\n")


def integer(name: str, value, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """An integer (Python or numpy int, not bool or float) in [minimum, maximum]."""
    if not _is_int(value):
        raise ValueError(f"{name} must be an integer, got {show(value)}")
    value = int(value)
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        low = "" if minimum is None else f">= {minimum}"
        high = "" if maximum is None else f"<= {maximum}"
        raise ValueError(f"{name} must be an integer {' and '.join(x for x in (low, high) if x)}, "
                         f"got {show(value)}")
    return value


def first_bad(name: str, arr: np.ndarray, bad: np.ndarray) -> str:
    """A short description of the first flagged entry: ``name[i, k] = value``."""
    idx = np.unravel_index(int(np.flatnonzero(bad)[0]), arr.shape) if arr.ndim else ()
    where = "[" + ", ".join(str(int(i)) for i in idx) + "]" if idx else ""
    return f"{name}{where} = {float(arr[idx])!r}"


def vec3_rows(name: str, value, *, free_nan: bool = False) -> np.ndarray:
    """A vector argument of shape (3,) or (N, 3) as a C-contiguous (M, 3) array (M = 1 or N).

    With ``free_nan`` NaN entries are allowed (they mark a free end quantity); infinities never.
    """
    arr = as_float_array(name, value)
    if arr.ndim == 1 and arr.shape[0] == 3:
        arr = arr.reshape(1, 3)
    elif not (arr.ndim == 2 and arr.shape[1] == 3):
        raise ValueError(f"{name} must have shape (3,) or (N, 3), got shape {arr.shape}")
    if free_nan:
        if np.isinf(arr).any():
            raise ValueError(
                f"{name} must be finite or NaN (free), got {first_bad(name, arr, np.isinf(arr))}")
    elif not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {first_bad(name, arr, ~np.isfinite(arr))}")
    return np.ascontiguousarray(arr)


def durations(name: str, value) -> np.ndarray:
    """Durations: scalar or (N,), finite and > 0, as a C-contiguous (M,) array."""
    arr = as_float_array(name, value)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    elif arr.ndim != 1:
        raise ValueError(f"{name} must be a scalar or have shape (N,), got shape {arr.shape}")
    bad = ~(np.isfinite(arr) & (arr > 0.0))
    if bad.any():
        raise ValueError(f"{name} must be finite and > 0, got {first_bad(name, arr, bad)}")
    return np.ascontiguousarray(arr)


def threads_arg(threads) -> int:
    """``threads=None`` means all cores (0 for the C++ core); otherwise an int in
    [1, MAX_THREADS]."""
    if threads is None:
        return 0
    if not _is_int(threads) or not 1 <= threads <= MAX_THREADS:
        raise ValueError(f"threads must be None or an integer in [1, {MAX_THREADS}], "
                         f"got {show(threads)}")
    return int(threads)


def broadcast_count(named_rows: list[tuple[str, int]]) -> int:
    """Common batch size N of arguments with M rows each (M = 1 broadcasts)."""
    n = 1
    first = None
    for name, m in named_rows:
        if m == 1:
            continue
        if first is None:
            n, first = m, name
        elif m != n:
            raise ValueError(
                f"{name} has {m} rows but {first} has {n}: batch sizes must match (or be 1)"
            )
    return n
