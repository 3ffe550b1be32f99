"""The one result type of every modal solver: eigenvalues, structural shapes and labels.

:class:`Modes` is what the coupled eigenproblem (:class:`whirlrom.coupling.CoupledSystem`),
the pk-, g- and cFRF solvers, Floquet analysis and every sweep method return: the same field
names for every solver, so that tracking, sweeps and plots read one type. What only one solver
knows lives in two read-only mappings: ``diagnostics`` (per-mode arrays, selected together with
the modes, e.g. the pk iteration counts) and ``details`` (solver-level data, e.g. the g-method's
frequency grid).

Measures of an eigenvalue ``lambda`` (1/s): damped frequency ``|Im lambda| / (2 pi)`` (Hz),
damping ratio ``-Re lambda / |lambda|`` (positive = stable), and the V-g convention
``g = 2 Re lambda / |Im lambda|`` (positive = unstable).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _eigen
from . import _validation as v
from .io import FrozenDict

__all__ = ["Modes"]

def _per_mode(name: str, value, k: int, dtype) -> np.ndarray:
    arr = np.asarray(value, dtype=dtype)
    if arr.shape[:1] != (k,):
        raise ValueError(f"{name} must have {k} entries along its first axis (one per mode), "
                         f"got shape {arr.shape}")
    return v.frozen_array(arr, None)


def _freeze_value(value):
    if isinstance(value, np.ndarray):
        return v.frozen_array(value, None)
    return value


@dataclass(frozen=True, eq=False)
class Modes(v.FrozenPickle, _eigen.EigenvalueMeasures):
    """Modes of a coupled system found by one solver at one operating point.

    Parameters
    ----------
    eigenvalues : array_like of complex, shape (k,)
        Eigenvalues ``lambda``, 1/s.
    shapes : array_like of complex, shape (n_dofs, k)
        Structural part ``q`` of each mode shape (columns), largest component 1.
    labels : sequence of str
        Mode names (``'backward whirl'``, ``'theta'``, ``'propeller'``, ``'regressive flap'``...).
    participation : array_like of float, shape (k,)
        Share of the structural states (``q``, ``q'``) in each mode's participation factors,
        0..1; NaN where the solver cannot tell (cFRF).
    whirl_ratio : array_like of float, shape (k,)
        Whirl sense of the hub rotation, +1 forward, -1 backward, 0 planar
        (:func:`whirlrom.coupling.whirl_ratio`).
    indices : array_like of int, shape (k,)
        Positions of the modes in the solver's full list of roots (e.g.
        :attr:`whirlrom.coupling.CoupledSystem.eigenvalues`).
    dofs : sequence of str
        Names of the structural DOFs (rows of ``shapes``).
    method : str
        Solver that found the modes (``'state space'``, ``'pk'``, ``'g'``, ``'cfrf'``,
        ``'floquet'``, or a sweep method's name).
    diagnostics : mapping of str to array_like, optional
        Per-mode solver data, each with ``k`` entries along its first axis, selected together
        with the modes by :meth:`take`: pk ``iterations``, ``converged``; g ``branch``,
        ``crossing``; cFRF ``strength``; Floquet ``multipliers``, ``harmonic``,
        ``harmonic_share``.
    details : mapping of str to object, optional
        Solver-level data kept unchanged by :meth:`take`: g ``omega``, ``sigma``; cFRF
        ``omega``, ``G``, ``fit``; Floquet ``op``, ``period``, ``state_shapes``.

    Notes
    -----
    Immutable: every array (also inside ``diagnostics`` and ``details``) is read-only.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    labels: tuple[str, ...]
    participation: np.ndarray
    whirl_ratio: np.ndarray
    indices: np.ndarray
    dofs: tuple[str, ...] = ()
    method: str = ""
    diagnostics: Mapping = field(default_factory=FrozenDict)
    details: Mapping = field(default_factory=FrozenDict, repr=False)

    def __post_init__(self):
        set_ = object.__setattr__
        lam = np.atleast_1d(np.asarray(self.eigenvalues, complex))
        if lam.ndim != 1:
            raise ValueError(f"eigenvalues must be 1-D, got shape {lam.shape}")
        k = lam.size
        shapes = np.asarray(self.shapes, complex)
        if shapes.ndim != 2 or shapes.shape[1] != k:
            raise ValueError(f"shapes must have shape (n_dofs, k={k}), got {shapes.shape}")
        labels = tuple(self.labels)
        if len(labels) != k or not all(isinstance(lab, str) for lab in labels):
            raise ValueError(f"labels must be {k} strings, got {labels!r}")
        dofs = tuple(self.dofs)
        if dofs and len(dofs) != shapes.shape[0]:
            raise ValueError(f"dofs must name the {shapes.shape[0]} rows of shapes, got {dofs}")
        set_(self, "eigenvalues", v.frozen_array(lam, complex))
        set_(self, "shapes", v.frozen_array(shapes, complex))
        set_(self, "labels", labels)
        set_(self, "dofs", dofs)
        set_(self, "participation", _per_mode("participation", self.participation, k, float))
        set_(self, "whirl_ratio", _per_mode("whirl_ratio", self.whirl_ratio, k, float))
        set_(self, "indices", _per_mode("indices", self.indices, k, np.int64))
        set_(self, "method", str(self.method))
        if not isinstance(self.diagnostics, Mapping) or not isinstance(self.details, Mapping):
            raise TypeError("diagnostics and details must be mappings")
        set_(self, "diagnostics", FrozenDict({str(key): _per_mode(f"diagnostics[{key!r}]", val, k, None)
                                              for key, val in self.diagnostics.items()}))
        set_(self, "details", FrozenDict({str(key): _freeze_value(val) for key, val in self.details.items()}))

    def __len__(self) -> int:
        return int(self.eigenvalues.size)

    # ---- measures (frequency_hz and damping_ratio come from EigenvalueMeasures) --------------
    @property
    def omega(self) -> np.ndarray:
        """Damped angular frequency ``|Im lambda|``, rad/s, shape (k,)."""
        return v.frozen_array(np.abs(self.eigenvalues.imag), copy=False)

    @property
    def g(self) -> np.ndarray:
        """``2 Re lambda / |Im lambda|`` (V-g convention, positive = unstable; +-inf for
        aperiodic roots, 0 at ``lambda = 0``), shape (k,)."""
        lam = self.eigenvalues
        with np.errstate(divide="ignore", invalid="ignore"):
            g = 2.0 * lam.real / np.abs(lam.imag)
        return v.frozen_array(np.where(np.isnan(g), 0.0, g), copy=False)

    @property
    def is_stable(self) -> bool:
        """Whether every mode has ``Re lambda < 0`` (an empty set is stable)."""
        return bool(np.all(self.eigenvalues.real < 0.0))

    # ---- selections ----------------------------------------------------------------------
    def take(self, idx: Sequence[int] | np.ndarray) -> Modes:
        """The modes at positions ``idx`` (in that order), with their diagnostics.

        Parameters
        ----------
        idx : sequence of int or ndarray of int or bool
            Positions in this set (a boolean mask of length ``k`` is accepted).
        """
        idx = np.asarray(idx)
        if idx.dtype == bool:
            idx = np.flatnonzero(idx)
        idx = idx.astype(int).reshape(-1)
        return Modes(
            eigenvalues=self.eigenvalues[idx], shapes=self.shapes[:, idx],
            labels=tuple(self.labels[i] for i in idx), participation=self.participation[idx],
            whirl_ratio=self.whirl_ratio[idx], indices=self.indices[idx], dofs=self.dofs,
            method=self.method, diagnostics={key: val[idx] for key, val in self.diagnostics.items()},
            details=self.details,
        )

    def by_label(self, label: str) -> Modes:
        """Modes whose label equals ``label``.

        Parameters
        ----------
        label : str
            Mode name, e.g. ``'backward whirl'``.
        """
        return self.take([i for i, lab in enumerate(self.labels) if lab == label])

    def structural(self, min_participation: float = 0.5) -> Modes:
        """Structure-dominated modes: structural share at least ``min_participation``.

        Parameters
        ----------
        min_participation : float
            Minimum share of the structural states in the participation factors (0..1);
            modes with an unknown share (NaN) are dropped.
        """
        mp = v.real_scalar("min_participation", min_participation, low=0.0, high=1.0)
        return self.take(np.flatnonzero(self.participation >= mp))

    def oscillatory(self) -> Modes:
        """The modes with ``Im lambda > 0`` (one per complex-conjugate pair, no real roots)."""
        return self.take(np.flatnonzero(self.eigenvalues.imag > 0))

    def nearest(self, p: complex) -> int:
        """Position of the mode whose eigenvalue is closest to ``p``.

        Parameters
        ----------
        p : complex
            Eigenvalue, 1/s.
        """
        if not len(self):
            raise ValueError("nearest: the mode set is empty")
        return int(np.argmin(np.abs(self.eigenvalues - complex(p))))

    def critical(self) -> Modes:
        """The mode with the smallest damping ratio (length 1; empty if there is none)."""
        if not len(self):
            return self
        return self.take([int(np.nanargmin(self.damping_ratio))])

    def replace_labels(self, labels: Sequence[str]) -> Modes:
        """Copy with other mode names.

        Parameters
        ----------
        labels : sequence of str
            One name per mode.
        """
        return dataclasses.replace(self, labels=tuple(labels))

    def __repr__(self) -> str:
        rows = ", ".join(f"{lab} {f:.4g} Hz zeta {z:.3g}"
                         for lab, f, z in zip(self.labels, self.frequency_hz, self.damping_ratio,
                                              strict=True))
        return f"Modes({self.method or 'modes'}: {len(self)} modes{': ' if rows else ''}{rows})"

