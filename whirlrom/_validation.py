"""Input checks shared by the public constructors.

Every check raises ``TypeError`` or ``ValueError`` naming the parameter, its value and the
valid range, so that a user sees at once which argument was wrong.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import sys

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


def _show(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def real_array(name: str, value, *, ndim=None, shape=None, finite=True, dtype=float) -> np.ndarray:
    """Return ``value`` as a numpy array of ``dtype`` after type, shape and finiteness checks.

    Complex data where a real ``dtype`` is asked for is a TypeError (numpy would drop the
    imaginary parts with only a ComplexWarning), as are strings and other non-numeric data.
    """
    want = np.dtype(dtype)
    if want.kind in "biuf" and np.iscomplexobj(value):
        imag = float(np.max(np.abs(np.imag(np.asarray(value))), initial=0.0))
        raise TypeError(
            f"{name} must be real ({want.name}), got complex values (largest imaginary part "
            f"{imag:.3g}); pass the real part explicitly (numpy.real) if that is what is meant"
        )
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be array-like of {want.name}, got the string {_show(value)}")
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be array-like of {want.name}, got {_show(value)}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if shape is not None:
        for i, (got, want) in enumerate(zip(arr.shape, shape, strict=False)):
            if want is not None and got != want:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape} (axis {i})")
        if len(arr.shape) != len(shape):
            raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        first = tuple(int(i) for i in bad[0])
        where = f" (first at index {first}: {arr[first]!r})" if arr.ndim else ""
        raise ValueError(f"{name} contains non-finite values (NaN or inf){where}; valid values are finite")
    return arr


def omega_array(name: str, value) -> np.ndarray:
    """Angular frequencies in rad/s: 1-D, finite, real, non-empty."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name} must be real angular frequencies (rad/s), got complex values")
    if isinstance(value, str | bytes):
        raise TypeError(f"{name} must be real angular frequencies (rad/s), got the string {_show(value)}")
    arr = real_array(name, np.atleast_1d(value), ndim=1)
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one frequency (rad/s), got an empty array")
    return arr


def increasing_array(name: str, value, *, low=None, low_open: bool = False, min_size: int = 1,
                     units: str = "") -> np.ndarray:
    """A real, finite, strictly increasing 1-D array (e.g. rotor speeds), checked by name."""
    arr = np.atleast_1d(real_array(name, value))
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D sequence, got shape {arr.shape}")
    u = f" {units}" if units else ""
    if arr.size < min_size:
        raise ValueError(f"{name} must hold at least {min_size} value(s){u}, got {arr.size}")
    if low is not None:
        bad = arr <= low if low_open else arr < low
        if np.any(bad):
            op = ">" if low_open else ">="
            raise ValueError(f"{name} must be {op} {low}{u}, got {float(arr[bad][0])!r}")
    steps = np.diff(arr)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ValueError(f"{name} must be strictly increasing{u}, got {name}[{k}] = {float(arr[k])!r} "
                         f">= {name}[{k + 1}] = {float(arr[k + 1])!r}")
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


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
_CONTEXTLIB = os.path.abspath(contextlib.__file__)


def user_stacklevel() -> int:
    """``stacklevel`` for :func:`warnings.warn` that points at the first caller outside
    whirlrom (and outside :mod:`contextlib`, whose frames the BLAS-confinement decorator of
    the public entry points adds), so that a warning names the user's line whatever the depth
    of the call inside the package."""
    frame = sys._getframe(1)  # the function that warns
    level = 1
    while frame is not None:
        path = os.path.abspath(frame.f_code.co_filename)
        if not (path.startswith(_PACKAGE_DIR + os.sep) or path == _CONTEXTLIB):
            return level
        frame = frame.f_back
        level += 1
    return level
