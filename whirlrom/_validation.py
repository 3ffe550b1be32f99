"""Input checks shared by the public constructors.

Every check raises ``TypeError`` or ``ValueError`` naming the parameter, its value and the
valid range, so that a user sees at once which argument was wrong.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def real_scalar(name: str, value, *, low=None, high=None, low_open=False, high_open=False) -> float:
    """Return ``value`` as float after checking type, finiteness and range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        # numpy 0-d arrays are accepted, other arrays are not
        if isinstance(value, np.ndarray) and value.ndim == 0 and np.isrealobj(value):
            value = value.item()
        else:
            raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v!r}")
    if low is not None and (v < low or (low_open and v == low)):
        op = ">" if low_open else ">="
        raise ValueError(f"{name} must be {op} {low}, got {v!r}")
    if high is not None and (v > high or (high_open and v == high)):
        op = "<" if high_open else "<="
        raise ValueError(f"{name} must be {op} {high}, got {v!r}")
    return v


def integer(name: str, value, *, low=None, high=None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    v = int(value)
    if low is not None and v < low:
        raise ValueError(f"{name} must be >= {low}, got {v}")
    if high is not None and v > high:
        raise ValueError(f"{name} must be <= {high}, got {v}")
    return v


def choice(name: str, value, options) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, one of {tuple(options)}; got {value!r}")
    if value not in options:
        raise ValueError(f"{name} must be one of {tuple(options)}, got {value!r}")
    return value


def real_array(name: str, value, *, ndim=None, shape=None, finite=True, dtype=float) -> np.ndarray:
    """Return ``value`` as a numpy array of ``dtype`` after shape and finiteness checks."""
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be array-like of {np.dtype(dtype).name}, got {value!r}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        for i, (got, want) in enumerate(zip(arr.shape, shape, strict=False)):
            if want is not None and got != want:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape} (axis {i})")
        if len(arr.shape) != len(shape):
            raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return arr


def omega_array(name: str, value) -> np.ndarray:
    """Angular frequencies in rad/s: 1-D, finite, real, non-empty."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name} must be real angular frequencies (rad/s), got complex values")
    arr = real_array(name, np.atleast_1d(value), ndim=1)
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one frequency (rad/s), got an empty array")
    return arr


def frozen_array(a, dtype=float, *, copy: bool = True) -> np.ndarray:
    """Read-only array of ``a`` as ``dtype`` (None: ``a``'s own dtype), for immutable results.

    ``copy=True`` takes a private copy, so that later changes to the caller's array cannot
    reach the frozen one; ``copy=False`` freezes ``a`` itself when it is already an ndarray of
    that dtype (for an array the caller has just made and does not keep).
    """
    a = np.array(a, dtype=dtype, copy=True) if copy else np.asarray(a, dtype=dtype)
    a.setflags(write=False)
    return a


class FrozenPickle:
    """Mixin of frozen dataclasses with read-only arrays: pickling goes through the constructor,
    so that an unpickled copy has read-only arrays again (plain pickling restores writeable
    ones)."""

    def __reduce__(self):
        import dataclasses

        kwargs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        return (_rebuild, (type(self), kwargs))


def _rebuild(cls, kwargs):
    return cls(**kwargs)


def label_tuple(name: str, value, valid: tuple[str, ...]) -> tuple[str, ...]:
    """Return ``value`` as a tuple of distinct labels from ``valid`` (at least one).

    Raises TypeError for a string or a non-sequence, ValueError for an empty sequence,
    unknown labels or repeated labels, naming the parameter ``name``.
    """
    if isinstance(value, str):
        raise TypeError(f"{name} must be a sequence of labels, got the string {value!r}; write ({value!r},)")
    try:
        labels = tuple(value)
    except TypeError as exc:
        raise TypeError(f"{name} must be a sequence of labels from {valid}, got {value!r}") from exc
    if not labels:
        raise ValueError(f"{name} must contain at least one label from {valid}, got ()")
    bad = [lab for lab in labels if not isinstance(lab, str) or lab not in valid]
    if bad:
        raise ValueError(f"{name}: unknown label(s) {bad}; valid labels are {valid}")
    if len(set(labels)) != len(labels):
        dup = sorted({lab for lab in labels if labels.count(lab) > 1})
        raise ValueError(f"{name} must be distinct, got {labels} (repeated: {dup})")
    return labels
