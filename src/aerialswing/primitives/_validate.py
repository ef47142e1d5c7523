"""Input validation shared by the primitives package: arrays in, ValueError naming the argument."""

from __future__ import annotations

import numpy as np

__all__ = ["as_float_array", "vec3_rows", "durations", "threads_arg", "first_bad"]


def as_float_array(name: str, value) -> np.ndarray:
    """``value`` as a float64 array, or ValueError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    return arr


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
    """``threads=None`` means all cores (0 for the C++ core); otherwise an int >= 1."""
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ValueError(f"threads must be None or an integer >= 1, got {threads!r}")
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
