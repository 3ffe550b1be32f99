"""Accuracy of a rational model on sampled hub spectra: the project's per-entry error metric.

The metric (``docs/verification.md#accuracy-measure``; rungs 3 and 4 of
``docs/verification.md#the-ladder``): for every entry ``e_ij = max_k |H_fit,ij - H_ij| / scale_ij``
over the fitted samples, with ``scale_ij`` the entry's own largest magnitude ``max_k |H_ij|``.
Entries that vanish by axial symmetry (the collective loads Fx, Mx under cyclic motion y, z,
theta, psi and the cyclic loads under collective motion x, phi;
:func:`whirlrom.labels.vanishes_by_symmetry`) hold only round-off or second-order
identification noise; they are measured against the largest entry of the same kind (force or
moment row) in their column, as the identification error is. Any other entry below ``1e-8``
of that column reference is floored to it (no 0/0).

:func:`error_scales` gives the scales, :class:`FitAccuracy` the per-entry result that
:func:`~whirlrom.rational.rom.fit_rom` records and
:meth:`~whirlrom.rational.propeller_rom.PropellerROM.compare` returns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..labels import LOAD_UNITS, entry_unit, vanishes_by_symmetry
from ..transfer_matrix import _EntryErrors

__all__ = ["FitAccuracy", "error_scales"]

# Entries below this fraction of their column's like-kind reference are measured against it.
_FLOOR = 1e-8


@dataclass(frozen=True, eq=False, repr=False)
class FitAccuracy(v.FrozenPickle, _EntryErrors):
    """Per-entry accuracy of a ROM against sampled spectra (the project metric, module notes).

    Parameters
    ----------
    relative : ndarray, shape (p, m)
        ``max_k |H_rom - H| / scale`` per entry (dimensionless).
    absolute : ndarray, shape (p, m)
        ``max_k |H_rom - H|`` per entry, in the entry's units.
    scale : ndarray, shape (p, m)
        Reference magnitude of each entry (its own ``max_k |H|``, or the column reference for
        entries that vanish by symmetry or are negligible), entry units.
    column_scaled : ndarray of bool, shape (p, m)
        True where ``scale`` is the column reference instead of the entry's own peak.
    outputs, inputs : tuple of str
        Row and column labels.
    omega : ndarray, shape (n,)
        Angular frequencies of the samples, rad/s.
    abscissa : float
        Real part ``a`` of the sample points ``s = a + i omega``, 1/s.
    """

    relative: np.ndarray
    absolute: np.ndarray
    scale: np.ndarray
    column_scaled: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    omega: np.ndarray
    abscissa: float = 0.0

    def __post_init__(self):
        p, m = len(self.outputs), len(self.inputs)
        for name in ("relative", "absolute", "scale"):
            arr = v.real_array(name, getattr(self, name), shape=(p, m), finite=False)
            object.__setattr__(self, name, v.frozen_array(arr))
        mask = np.asarray(self.column_scaled, dtype=bool)
        if mask.shape != (p, m):
            raise ValueError(f"column_scaled must have shape {(p, m)}, got {mask.shape}")
        object.__setattr__(self, "column_scaled", v.frozen_array(mask, bool))
        object.__setattr__(self, "omega", v.frozen_array(v.omega_array("omega", self.omega)))
        object.__setattr__(self, "abscissa", v.real_scalar("abscissa", self.abscissa))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "inputs", tuple(self.inputs))

    def max(self) -> float:
        """Largest relative error over all entries."""
        return float(np.max(self.relative)) if self.relative.size else 0.0

    def table(self) -> str:
        """Plain-text table of the relative errors; ``*`` marks column-scaled entries."""
        return self._format_table(width=11, marks=self.column_scaled)

    def __repr__(self) -> str:
        return self._summary("samples")


def _column_reference(peak: np.ndarray, outputs, inputs):
    """``(reference (p, m), vanishing mask (p, m))``: largest like-kind non-vanishing peak."""
    p, m = peak.shape
    # one symmetry rule (whirlrom.labels) for this metric and the identification error
    vanish = np.array([[bool(vanishes_by_symmetry(o, i)) for i in inputs] for o in outputs],
                      dtype=bool).reshape(p, m)
    kind = np.array([LOAD_UNITS[o] for o in outputs])
    ref = np.zeros((p, m))
    for j in range(m):
        for u in set(kind):
            rows = kind == u
            live = rows & ~vanish[:, j]
            pool = peak[live, j] if live.any() else peak[rows, j]
            ref[rows, j] = pool.max() if pool.size else 0.0
    return ref, vanish


def error_scales(H, outputs, inputs) -> tuple[np.ndarray, np.ndarray]:
    """Reference magnitude of every entry for the per-entry relative error (module notes).

    Parameters
    ----------
    H : array_like of complex, shape (n, p, m)
        Spectra; rows labelled ``outputs`` (loads), columns ``inputs`` (hub DOFs).
    outputs, inputs : sequence of str
        Row and column labels.

    Returns
    -------
    (scale, column_scaled)
        ``scale`` (p, m) in entry units: ``max_k |H_ij|``, replaced by the largest like-kind
        (force or moment row) non-vanishing entry of column ``j`` where the entry vanishes by
        axial symmetry or lies below 1e-8 of that reference; ``column_scaled`` (p, m) bool
        marks the replaced ones.
    """
    H = np.asarray(H)
    peak = np.max(np.abs(H), axis=0)
    ref, vanish = _column_reference(peak, tuple(outputs), tuple(inputs))
    col = vanish | (peak < _FLOOR * ref)
    scale = np.where(col, ref, peak)
    if np.any(scale <= 0):
        # a whole like-kind column is zero: measure against the largest entry of the same unit
        units = np.array([[entry_unit(o, i) for i in inputs] for o in outputs], dtype=object)
        for u in set(units[scale <= 0]):
            sel = units == u
            top = scale[sel].max()
            scale[sel & (scale <= 0)] = top if top > 0 else (scale.max() if scale.max() > 0 else 1.0)
        col = col | (peak < scale)
    return scale, col


def _accuracy(Hfit, H, scales, outputs, inputs, omega, abscissa) -> FitAccuracy:
    scale, col = scales
    absolute = np.max(np.abs(Hfit - H), axis=0)
    return FitAccuracy(relative=absolute / scale, absolute=absolute, scale=scale, column_scaled=col,
                       outputs=tuple(outputs), inputs=tuple(inputs), omega=omega,
                       abscissa=abscissa)
