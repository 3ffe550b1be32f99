"""State-space reduced-order models (ROMs) of sampled propeller hub spectra.

:func:`fit_rom` turns a sampled hub transfer matrix (:class:`~whirlrom.transfer_matrix.TransferMatrix`,
from pulse identification or any other source) into a :class:`PropellerROM`, the real
state-space model (DESIGN.md section 1, step 4)::

    F = (D0 + D1 s + D2 s^2) X + C x_a,        x_a' = A x_a + B X

with hub motion ``X`` (named hub DOFs), hub loads ``F`` (named loads) and aerodynamic (and
blade) states ``x_a``. The transfer matrix is ``H(s) = C (sI - A)^-1 B + D0 + D1 s + D2 s^2``.

Fitting methods
---------------
``"vf"`` (default)
    Relaxed vector fitting with one pole set common to all entries
    (:func:`~whirlrom.rational.vector_fit`), at the sample points ``tm.s = a + i omega``
    (``a`` = exponential-window rate of windowed identification, 0 normally). With
    ``n_poles="auto"`` the order grows by one pole pair at a time (fresh starting poles over
    the band at every order) until the per-entry error (below) is at most ``tol``.
``"roger"``, ``"minimum-state"``
    Roger's and Karpel's RFAs with fixed real lag poles (for comparison: hub spectra have
    lightly damped complex poles shifted by the rotor speed that real lags cannot follow).

Accuracy metric
---------------
The project's standard (DESIGN.md section 5, rungs 3 and 4): for every entry
``e_ij = max_k |H_fit,ij - H_ij| / scale_ij`` over the fitted samples, with ``scale_ij`` the
entry's own largest magnitude ``max_k |H_ij|``. Entries that vanish by axial symmetry (the
collective loads Fx, Mx under cyclic motion y, z, theta, psi and the cyclic loads under
collective motion x, phi; :func:`whirlrom.identification.pulse.vanishes_by_symmetry`) hold only
round-off or second-order identification noise; they are measured against the largest entry
of the same kind (force or moment row) in their column, as the identification error is. Any
other entry below ``1e-8`` of that column reference is floored to it (no 0/0).

Minimal realisation
-------------------
Each pole (pair) contributes as many states as the rank of its residue (Gilbert,
:func:`~whirlrom.rational.realize`). Fitted residues of noisy data have full numerical rank
even where the physics gives a rank-one residue (a single whirl mode such as a cyclic flap
mode), so with ``rank_tol="auto"`` the ranks are reduced in the error metric: the SVD of every
residue (rows and columns scaled by the entry scales) is cut at the smallest rank for which
the model, with its output side and polynomial terms refitted by linear least squares (poles
and input directions, i.e. ``A`` and ``B``, fixed), stays within the error budget on the
samples. The budget is ``min(tol, e_fit + 0.1 tol)`` for a fit that met ``tol`` (the ROM
still meets it) and ``e_fit`` otherwise (no loss), ``e_fit`` being the error of the fit
before truncation.
"""

from __future__ import annotations

import functools
import logging
import math
import numbers
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import _eigen
from .. import _validation as v
from .. import io as wio
from .._threads import blas_confined
from ..hub_model import HubStateSpace
from ..labels import DOF_UNITS, HUB_DOFS, HUB_LOADS, LOAD_UNITS, entry_unit
from ..propeller import OperatingPoint
from ..transfer_matrix import TransferMatrix, _EntryErrors
from ..warnings import FitWarning, StabilityWarning
from .minimum_state import minimum_state_fit
from .realization import pole_residue_evaluate, realize
from .roger import roger_fit
from .vector_fit import _check_polynomial_order, _n_real_equations, vector_fit

__all__ = [
    "fit_rom", "PropellerROM", "FitAccuracy", "PoleTable",
    "KIND", "SCHEMA_VERSION", "METHODS", "DEFAULT_TOL", "error_scales",
]

logger = logging.getLogger(__name__)

KIND = "PropellerROM"
"""``whirlrom_kind`` of ROM files."""

SCHEMA_VERSION = 1
"""Newest ROM file layout written and read here.

Version 1: datasets ``A`` (n, n) [1/s], ``B`` (n, m) [1/(<input unit> s)], ``C`` (p, n)
[<output unit>], ``D`` (3, p, m) [D0 <out>/<in>, D1 <out> s/<in>, D2 <out> s^2/<in>];
``poles`` (n_poles,) complex [1/s]; ``residues`` (n_poles, p, m) complex
[<out>/(<in> s)]; ``pole_states`` (n_poles,) int [1]; ``inputs``, ``outputs`` label strings;
the accuracy on the fitted grid in the group ``error`` (datasets ``relative`` [1],
``absolute`` and ``scale`` [entry units], ``column_scaled`` (p, m) bool [1], ``omega``
[rad/s]; attribute ``abscissa`` [1/s]); root attributes ``operating_point`` and
``provenance`` (JSON text). The states ``x_a`` are the real block-form Gilbert states
(unit ``1``: ``C`` carries the load units).
"""

METHODS = ("vf", "roger", "minimum-state")
"""Fitting methods of :func:`fit_rom`."""

DEFAULT_TOL = 1e-4
"""Default target of the per-entry relative error of :func:`fit_rom` on the fitted samples
(a tenth of the 1e-3 ROM rung of DESIGN.md section 5, so that pulse-identified spectra, which
are themselves ~1e-4 from the exact ones, give ROMs within 1e-3 of the exact spectra)."""

# Entries below this fraction of their column's like-kind reference are measured against it.
_FLOOR = 1e-8
# Share of tol that residue-rank truncation may spend (rank_tol="auto", module notes).
_RANK_BUDGET = 0.1
# Real-part threshold of an unstable pole, relative to max(1, |lambda|) (as LinearPropeller).
_UNSTABLE_TOL = 1e-9
# Automatic order: stop after this many orders without a 10 % improvement of the best error.
_PATIENCE = 4
_MAX_LAGS = {"roger": 8, "minimum-state": 16}
_METHOD_NAMES = {"vf": "vector fitting", "roger": "Roger", "minimum-state": "minimum state"}


# --------------------------------------------------------------------------------------------
# small result objects
# --------------------------------------------------------------------------------------------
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


@dataclass(frozen=True, eq=False, repr=False)
class PoleTable:
    """The ROM's poles, one per real pole or conjugate pair (``Im >= 0`` representative).

    Parameters
    ----------
    poles : ndarray of complex, shape (k,)
        Poles, 1/s (real poles first, then pairs by frequency).
    frequency_hz : ndarray, shape (k,)
        Damped frequency ``|Im lambda| / (2 pi)``, Hz.
    natural_frequency_hz : ndarray, shape (k,)
        ``|lambda| / (2 pi)``, Hz.
    damping_ratio : ndarray, shape (k,)
        ``-Re lambda / |lambda|`` (negative: unstable).
    n_states : ndarray of int, shape (k,)
        States the pole contributes (residue rank, twice that for a pair).
    """

    poles: np.ndarray
    frequency_hz: np.ndarray
    natural_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    n_states: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "poles", v.frozen_array(self.poles, complex))
        for name in ("frequency_hz", "natural_frequency_hz", "damping_ratio"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "n_states", v.frozen_array(self.n_states, np.int64))

    def __len__(self) -> int:
        return int(self.poles.size)

    def table(self) -> str:
        """Plain-text table (one line per pole or pair)."""
        head = (f"{'#':>3} {'Re (1/s)':>12} {'Im (1/s)':>12} {'f (Hz)':>9} {'f_n (Hz)':>9} "
                f"{'zeta':>9} {'states':>6}")
        rows = [head]
        for k, lam in enumerate(self.poles):
            flag = "  UNSTABLE" if lam.real > _UNSTABLE_TOL * max(1.0, abs(lam)) else ""
            rows.append(f"{k + 1:>3} {lam.real:>12.5g} {lam.imag:>12.5g} "
                        f"{self.frequency_hz[k]:>9.4g} {self.natural_frequency_hz[k]:>9.4g} "
                        f"{self.damping_ratio[k]:>9.4f} {int(self.n_states[k]):>6d}{flag}")
        return "\n".join(rows)

    def __str__(self) -> str:
        return self.table()

    def __repr__(self) -> str:
        return f"PoleTable({len(self)} poles/pairs, {int(self.n_states.sum())} states)"


# --------------------------------------------------------------------------------------------
# the ROM
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False, repr=False)
class PropellerROM(v.FrozenPickle):
    """Real state-space ROM of the isolated propeller's hub transfer matrix.

    ``x_a' = A x_a + B X``, ``F = C x_a + D0 X + D1 X' + D2 X''``, i.e.
    ``H(s) = C (sI - A)^-1 B + D0 + D1 s + D2 s^2``, realised in real block form, minimal per
    pole (one state per rank of each residue, two for a conjugate pair). Build it with
    :func:`fit_rom`; the constructor only checks and freezes.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix, 1/s (block diagonal: ``a I`` per real pole, ``[[s I, -w I], [w I, s I]]``
        per pair ``s + i w``).
    B : ndarray, shape (n, m)
        Input matrix, 1/(<DOF unit> s) (states have unit 1).
    C : ndarray, shape (p, n)
        Output matrix, load units.
    D : ndarray, shape (3, p, m)
        ``D0, D1, D2``: loads per unit hub motion, velocity and acceleration.
    inputs : tuple of str
        Hub DOF labels of the ``m`` inputs.
    outputs : tuple of str
        Load labels of the ``p`` outputs.
    poles : ndarray of complex, shape (n_poles,)
        Distinct poles of the rational model, 1/s (conjugate pairs adjacent, ``Im > 0``
        first).
    residues : ndarray of complex, shape (n_poles, p, m)
        Residues of those poles (after rank truncation): ``H = sum R/(s - a) + D0 + ...``.
    pole_states : ndarray of int, shape (n_poles,)
        States each pole contributes (its residue rank; the pair's states are split between
        its two poles). Sums to ``n``.
    operating_point : OperatingPoint, optional
        Flight condition of the spectra.
    provenance : mapping, optional
        How the ROM was made (method, settings, order history, source spectra provenance,
        package version), normalised as a save/load cycle would.
    error : FitAccuracy, optional
        Accuracy of the realised ROM on the fitted samples.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    poles: np.ndarray
    residues: np.ndarray
    pole_states: np.ndarray
    operating_point: OperatingPoint | None = None
    provenance: wio.FrozenDict | None = None
    error: FitAccuracy | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        inputs = v.label_tuple("inputs", self.inputs, HUB_DOFS)
        outputs = v.label_tuple("outputs", self.outputs, HUB_LOADS)
        p, m = len(outputs), len(inputs)
        A = v.real_array("A", self.A)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square (n, n), got shape {A.shape}")
        n = A.shape[0]
        B = v.real_array("B", self.B, shape=(n, m))
        C = v.real_array("C", self.C, shape=(p, n))
        D = v.real_array("D", self.D, shape=(3, p, m))
        poles = np.atleast_1d(np.asarray(self.poles, dtype=complex))
        if poles.ndim != 1 or not np.all(np.isfinite(poles)):
            raise ValueError(f"poles must be a finite 1-D array, got shape {poles.shape}")
        residues = np.asarray(self.residues, dtype=complex)
        if residues.shape != (poles.size, p, m) or not np.all(np.isfinite(residues)):
            raise ValueError(f"residues must be finite with shape (n_poles, p, m) = "
                             f"{(poles.size, p, m)}, got {residues.shape}")
        ps = np.asarray(self.pole_states)
        if ps.shape != (poles.size,) or (ps.size and (not np.issubdtype(ps.dtype, np.integer)
                                                     or ps.min() < 0)):
            raise ValueError(f"pole_states must be {poles.size} non-negative integers, got {ps!r}")
        if int(ps.sum()) != n:
            raise ValueError(f"pole_states add up to {int(ps.sum())} states but A has {n}")
        op = self.operating_point
        if op is not None and not isinstance(op, OperatingPoint):
            raise TypeError(f"operating_point must be a whirlrom.OperatingPoint or None, got "
                            f"{type(op).__name__}")
        prov = {} if self.provenance is None else self.provenance
        if not isinstance(prov, Mapping):
            raise TypeError(f"provenance must be a mapping or None, got {type(prov).__name__}")
        if "whirlrom_version" not in prov:
            prov = {**prov, "whirlrom_version": wio._package_version()}
        err = self.error
        if err is not None:
            if not isinstance(err, FitAccuracy):
                raise TypeError(f"error must be a FitAccuracy or None, got {type(err).__name__}")
            if err.outputs != outputs or err.inputs != inputs:
                raise ValueError("error: labels differ from the ROM's inputs/outputs")
        set_(self, "inputs", inputs)
        set_(self, "outputs", outputs)
        for name, arr in (("A", A), ("B", B), ("C", C), ("D", D)):
            set_(self, name, v.frozen_array(arr))
        set_(self, "poles", v.frozen_array(poles, complex))
        set_(self, "residues", v.frozen_array(residues, complex))
        set_(self, "pole_states", v.frozen_array(ps.astype(np.int64), np.int64))
        set_(self, "provenance", wio.freeze(prov, name="provenance"))

    # ---- sizes ----------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        """Number of ROM states ``x_a``."""
        return self.A.shape[0]

    @property
    def n_poles(self) -> int:
        """Number of distinct poles (a pair counts two)."""
        return int(self.poles.size)

    @property
    def shape(self) -> tuple[int, int]:
        """``(p, m)``: outputs and inputs."""
        return len(self.outputs), len(self.inputs)

    @property
    def D0(self) -> np.ndarray:
        """Loads per unit hub motion (stiffness-like), ``D[0]``, (p, m)."""
        return self.D[0]

    @property
    def D1(self) -> np.ndarray:
        """Loads per unit hub velocity (damping-like), ``D[1]``, (p, m)."""
        return self.D[1]

    @property
    def D2(self) -> np.ndarray:
        """Loads per unit hub acceleration (mass-like), ``D[2]``, (p, m)."""
        return self.D[2]

    @property
    def method(self) -> str | None:
        """Fitting method recorded in the provenance (``'vf'``, ``'roger'``, ...)."""
        return self.provenance.get("method")

    @property
    def is_stable(self) -> bool:
        """Whether all poles have ``Re < 0`` (the isolated propeller is normally stable)."""
        return not np.any(_unstable(self.poles))

    # ---- evaluation -----------------------------------------------------------------------
    @functools.cached_property
    def state_space(self) -> HubStateSpace:
        """The ROM as a :class:`~whirlrom.hub_model.HubStateSpace`: ``B = (B, 0, 0)``, states
        ``xa0, xa1, ...``; what :meth:`transfer` evaluates and coupling uses."""
        # cached in the instance __dict__ (allowed for frozen dataclasses)
        B3 = np.zeros((3, self.n_states, len(self.inputs)))
        B3[0] = self.B
        return HubStateSpace(self.A, B3, self.C, self.D, inputs=self.inputs, outputs=self.outputs,
                             states=tuple(f"xa{i}" for i in range(self.n_states)))

    def hub_state_space(self) -> HubStateSpace:
        """Coupling interface: :attr:`state_space` (accepted by
        :class:`whirlrom.coupling.CoupledSystem` as the propeller model)."""
        return self.state_space

    def transfer_s(self, s) -> np.ndarray:
        """Transfer matrix at complex points, from the state space.

        Parameters
        ----------
        s : complex or array_like of complex, shape (n_s,)
            Laplace variable, 1/s.

        Returns
        -------
        ndarray of complex, shape (n_s, p, m)
        """
        return self.state_space.transfer_s(s)

    def transfer(self, omega) -> np.ndarray:
        """Frequency response at angular frequencies ``omega``.

        Parameters
        ----------
        omega : float or array_like of float, shape (n_freq,)
            Angular frequencies, rad/s.

        Returns
        -------
        ndarray of complex, shape (n_freq, p, m)
        """
        return self.state_space.transfer(omega)

    def spectra(self, omega=None) -> TransferMatrix:
        """The ROM sampled as a :class:`~whirlrom.transfer_matrix.TransferMatrix`.

        Parameters
        ----------
        omega : array_like, optional
            Angular frequencies, rad/s, strictly increasing; default the fitted grid.
        """
        if omega is None:
            if self.error is None:
                raise ValueError("omega is required: this ROM carries no fitted grid")
            omega = self.error.omega
        w = v.omega_array("omega", omega)
        return TransferMatrix(w, self.transfer(w), outputs=self.outputs, inputs=self.inputs,
                              operating_point=self.operating_point,
                              provenance={"method": "PropellerROM.transfer",
                                          "rom_method": self.method})

    def compare(self, reference: TransferMatrix) -> FitAccuracy:
        """Accuracy against reference spectra (e.g. exact ones), in the metric of the fit.

        Parameters
        ----------
        reference : TransferMatrix
            Spectra with (at least) the ROM's labels; evaluated at ``reference.s``.
        """
        if not isinstance(reference, TransferMatrix):
            raise TypeError(f"reference must be a TransferMatrix, got {type(reference).__name__}")
        ref = reference.select(outputs=self.outputs, inputs=self.inputs)
        return _accuracy(self.transfer_s(ref.s), ref.H, error_scales(ref.H, ref.outputs, ref.inputs),
                         ref.outputs, ref.inputs, ref.omega, ref.abscissa)

    # ---- poles ----------------------------------------------------------------------------
    def pole_table(self) -> PoleTable:
        """Poles with frequency (Hz), damping ratio and states, one row per pole or pair."""
        keep = self.poles.imag >= 0
        lam = self.poles[keep]
        states = self.pole_states.copy()
        # a pair's states are split between its two poles: report them on the Im > 0 one
        for k in np.flatnonzero(self.poles.imag > 0):
            states[k] += _conjugate_states(self.poles, self.pole_states, k)
        states = states[keep]
        order = np.lexsort((lam.real, np.abs(lam.imag), lam.imag != 0))
        lam, states = lam[order], states[order]
        return PoleTable(poles=v.frozen_array(lam, complex),
                         frequency_hz=v.frozen_array(_eigen.frequency_hz(lam)),
                         natural_frequency_hz=v.frozen_array(np.abs(lam) / (2 * math.pi)),
                         damping_ratio=v.frozen_array(_eigen.damping_ratio(lam)),
                         n_states=v.frozen_array(states, np.int64))

    # ---- exports --------------------------------------------------------------------------
    def to_statespace(self) -> HubStateSpace:
        """The labelled matrices as a :class:`~whirlrom.hub_model.HubStateSpace` (read-only
        arrays; ``D0, D1, D2 = D``): the same object as :attr:`state_space`."""
        return self.state_space

    def to_control(self):
        """The ROM for python-control (0.10): proper part as a ``control.StateSpace``.

        Returns
        -------
        whirlrom.hub_model.ControlStateSpace
            ``sys, D1, D2 = rom.to_control()``: ``sys`` is ``C (sI - A)^-1 B + D0`` with
            inputs named by the hub DOFs, outputs by the hub loads and states ``xa0, ...``;
            ``D1, D2`` (p, m) are the loads per unit hub velocity and acceleration, so that
            ``H(s) = sys(s) + D1 s + D2 s^2``. See :meth:`HubStateSpace.to_control` for closing
            the loop with a structure.
        """
        return self.state_space.to_control()

    # ---- report ---------------------------------------------------------------------------
    def fit_report(self) -> str:
        """Human-readable summary: method, order, states, error per entry, poles."""
        prov = self.provenance
        res = prov.get("result", {}) or {}
        settings = prov.get("settings", {}) or {}
        src = prov.get("source", {}) or {}
        name = _METHOD_NAMES.get(self.method, str(self.method))
        lines = [f"PropellerROM: {name}, {self.n_poles} poles, {self.n_states} states, "
                 f"{len(self.inputs)} inputs {self.inputs} -> {len(self.outputs)} outputs "
                 f"{self.outputs}"]
        if self.operating_point is not None:
            lines.append(f"operating point: {self.operating_point}")
        if src:
            band = src.get("band_hz")
            origin = src.get("method")
            bits = [f"{src.get('n_freq')} samples"]
            if band:
                bits.append(f"{band[0]:.4g}-{band[1]:.4g} Hz")
            bits.append(f"s = a + i omega with a = {src.get('abscissa', 0.0):g} 1/s")
            if origin:
                bits.append(f"source: {origin}")
            lines.append("fitted on " + ", ".join(bits))
        poly = settings.get("polynomial_order")
        lines.append(f"polynomial terms: D0 + D1 s + D2 s^2 (fitted up to order {poly})"
                     if poly is not None else "polynomial terms: none fitted (strictly proper)")
        if "order_history" in res and res["order_history"]:
            hist = ", ".join(f"{h[1]}: {h[2]:.2e}" for h in res["order_history"])
            lines.append(f"order search (poles: per-entry error before rank truncation): {hist}")
        if self.error is not None:
            o, i = self.error.worst_entry
            tol = settings.get("tol")
            lines.append(f"max per-entry relative error {self.error.max():.3e} at {o}/{i}"
                         + (f" (tol {tol:g})" if tol is not None else ""))
            lines.append("per-entry relative error max_k|err|/max_k|H_ij| on the fitted samples "
                         "(* = vanishes by symmetry or negligible: against the column's largest "
                         "entry of its kind):")
            lines.append(self.error.table())
        lines.append("poles (one row per real pole or conjugate pair):")
        lines.append(self.pole_table().table())
        if not self.is_stable:
            lines.append("WARNING: the ROM has unstable poles (it predicts an unstable isolated "
                         "propeller)")
        return "\n".join(lines)

    def __repr__(self) -> str:
        err = "" if self.error is None else f", max error {self.error.max():.2e}"
        return (f"PropellerROM(method={self.method!r}, n_poles={self.n_poles}, "
                f"n_states={self.n_states}, inputs={self.inputs}, outputs={self.outputs}{err})")

    # ---- files ----------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write the ROM to an HDF5 file atomically (layout :data:`SCHEMA_VERSION`).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; an existing file is replaced only if writing succeeds.
        """
        out_u = [LOAD_UNITS[o] for o in self.outputs]
        in_u = [DOF_UNITS[i] for i in self.inputs]
        entry = np.array([[entry_unit(o, i) for i in self.inputs] for o in self.outputs], dtype=object)
        d_units = np.array([[[f"{uo}{q}/{ui}" for ui in in_u] for uo in out_u]
                            for q in ("", " s", " s^2")], dtype=object)
        r_units = np.array([[f"{uo}/({ui} s)" for ui in in_u] for uo in out_u], dtype=object)
        with wio.write_file(path, KIND, SCHEMA_VERSION) as f:
            wio.write_array(f, "A", self.A, units="1/s")
            wio.write_array(f, "B", self.B, units=np.array([f"1/({u} s)" for u in in_u], dtype=object))
            wio.write_array(f, "C", self.C, units=np.array(out_u, dtype=object)[:, None])
            ds = wio.write_array(f, "D", self.D, units=d_units)
            ds.attrs["description"] = "D[q] multiplies the q-th time derivative of the hub motion"
            wio.write_array(f, "poles", self.poles, units="1/s")
            wio.write_array(f, "residues", self.residues, units=r_units)
            wio.write_array(f, "pole_states", self.pole_states, units="1")
            wio.write_strings(f, "inputs", self.inputs)
            wio.write_strings(f, "outputs", self.outputs)
            wio.write_json_attr(f, "operating_point", self.operating_point)
            wio.write_json_attr(f, "provenance", self.provenance)
            if self.error is not None:
                g = f.create_group("error")
                e = self.error
                wio.write_array(g, "relative", e.relative, units="1")
                wio.write_array(g, "absolute", e.absolute, units=entry)
                wio.write_array(g, "scale", e.scale, units=entry)
                wio.write_array(g, "column_scaled", e.column_scaled, units="1")
                wio.write_array(g, "omega", e.omega, units="rad/s")
                g.attrs["abscissa"] = float(e.abscissa)

    @classmethod
    def load(cls, path) -> PropellerROM:
        """Read a ROM written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            File to read.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        whirlrom.io.WhirlromFileError
            ``CorruptFileError`` (not HDF5, truncated), ``FileKindError`` (not a ROM file),
            ``SchemaVersionError``, ``MissingDataError``, ``ShapeMismatchError``,
            ``InvalidContentError``.
        """
        with wio.open_file(path, KIND, SCHEMA_VERSION) as f:
            fname = f.filename
            inputs = wio.read_strings(f, "inputs")
            outputs = wio.read_strings(f, "outputs")
            try:
                inputs = v.label_tuple("inputs", inputs, HUB_DOFS)
                outputs = v.label_tuple("outputs", outputs, HUB_LOADS)
            except (TypeError, ValueError) as exc:
                raise wio.InvalidContentError(fname, str(exc)) from exc
            p, m = len(outputs), len(inputs)
            A = wio.read_array(f, "A", ndim=2, units="1/s", complex_=False)
            n = A.shape[0]
            if A.shape != (n, n):
                raise wio.ShapeMismatchError(fname, f"/A must be square, got shape {A.shape}")
            B = wio.read_array(f, "B", shape=(n, m), complex_=False)
            C = wio.read_array(f, "C", shape=(p, n), complex_=False)
            D = wio.read_array(f, "D", shape=(3, p, m), complex_=False)
            poles = wio.read_array(f, "poles", ndim=1, units="1/s")
            residues = wio.read_array(f, "residues", shape=(poles.size, p, m))
            states = wio.read_array(f, "pole_states", shape=(poles.size,), complex_=False)
            op = wio.read_json_attr(f, "operating_point")
            prov = wio.read_json_attr(f, "provenance")
            error = None
            if "error" in f:
                g = f["error"]
                rel = wio.read_array(g, "relative", shape=(p, m), complex_=False)
                ab = wio.read_array(g, "absolute", shape=(p, m), complex_=False)
                sc = wio.read_array(g, "scale", shape=(p, m), complex_=False)
                cs = wio.read_array(g, "column_scaled", shape=(p, m), complex_=False)
                om = wio.read_array(g, "omega", ndim=1, units="rad/s", complex_=False)
                a = float(g.attrs.get("abscissa", 0.0))
                try:
                    error = FitAccuracy(relative=rel, absolute=ab, scale=sc,
                                        column_scaled=cs.astype(bool), outputs=outputs,
                                        inputs=inputs, omega=om, abscissa=a)
                except (TypeError, ValueError) as exc:
                    raise wio.InvalidContentError(fname, f"invalid error record: {exc}") from exc
        if states.dtype.kind not in "iu":
            raise wio.InvalidContentError(fname, f"/pole_states must be integers, got {states.dtype}")
        try:
            return cls(A=A, B=B, C=C, D=D, inputs=inputs, outputs=outputs, poles=poles,
                       residues=residues, pole_states=states, operating_point=op,
                       provenance=prov, error=error)
        except (TypeError, ValueError) as exc:
            raise wio.InvalidContentError(fname, f"invalid {KIND} data: {exc}") from exc


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------
def _unstable(poles: np.ndarray) -> np.ndarray:
    poles = np.asarray(poles, complex)
    return poles.real > _UNSTABLE_TOL * np.maximum(1.0, np.abs(poles))


def _conjugate_states(poles, states, k) -> int:
    below = np.flatnonzero(poles.imag < 0)
    if below.size == 0:
        return 0
    j = below[np.argmin(np.abs(poles[below] - np.conj(poles[k])))]
    return int(states[j])


def _vanishes(load: str, dof: str) -> bool:
    # the identification module owns the symmetry rule (one definition for both metrics)
    from ..labels import vanishes_by_symmetry

    return bool(vanishes_by_symmetry(load, dof))


def _column_reference(peak: np.ndarray, outputs, inputs):
    """``(reference (p, m), vanishing mask (p, m))``: largest like-kind non-vanishing peak."""
    p, m = peak.shape
    vanish = np.array([[_vanishes(o, i) for i in inputs] for o in outputs], dtype=bool).reshape(p, m)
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


def _pole_groups(poles: np.ndarray):
    """Index groups: ``[k]`` for real poles, ``[k, conj k]`` for pairs."""
    poles = np.asarray(poles, complex)
    scale = max(float(np.max(np.abs(poles))), 1e-300) if poles.size else 1.0
    real = np.abs(poles.imag) <= 1e-13 * scale
    groups = [[int(k)] for k in np.flatnonzero(real)]
    lower = list(np.flatnonzero(~real & (poles.imag < 0)))
    for k in np.flatnonzero(~real & (poles.imag > 0)):
        j = min(lower, key=lambda i: abs(poles[i] - np.conj(poles[k])))
        lower.remove(j)
        groups.append([int(k), int(j)])
    return groups


def _lstsq_refit(s, H, poles, groups, rights, n_poly, ew):
    """Left factors and polynomial terms for fixed poles and fixed right factors.

    ``H(s) ~ sum_k L_k V_k / (s - a_k) (+ conjugates) + sum_q D_q s^q`` is linear in the left
    factors ``L_k`` (p, rho_k) and ``D_q``: the "refit C, D with A, B fixed" step, solved in
    real arithmetic per output row with the entry weights ``ew`` (one QR per input column).

    Returns ``(residues (n_poles, p, m), polynomial (n_poly, p, m))``.
    """
    n, p, m = H.shape
    cols = []                                       # each (n, m): response per unit unknown
    for g, V in zip(groups, rights, strict=True):
        a = poles[g[0]]
        e1 = 1.0 / (s - a)
        if len(g) == 1:
            cols += [np.outer(e1, V[q].real) for q in range(V.shape[0])]
        else:
            e2 = 1.0 / (s - np.conj(a))
            for q in range(V.shape[0]):
                t1, t2 = np.outer(e1, V[q]), np.outer(e2, np.conj(V[q]))
                cols += [t1 + t2, 1j * (t1 - t2)]
    n_pole_cols = len(cols)
    for q in range(n_poly):
        for j in range(m):
            c = np.zeros((n, m), complex)
            c[:, j] = s**q
            cols.append(c)
    Mf = np.stack(cols, axis=-1)                    # (n, m, K)
    K = Mf.shape[-1]
    norm = np.sqrt(np.sum(np.abs(Mf) ** 2, axis=(0, 1)))
    norm[norm == 0] = 1.0
    Mf = Mf / norm
    R_blocks, T_blocks = [], []
    for j in range(m):
        Mj = np.concatenate([Mf[:, j].real, Mf[:, j].imag], axis=0)     # (2n, K)
        hj = np.concatenate([H[:, :, j].real, H[:, :, j].imag], axis=0)  # (2n, p)
        Q, R = np.linalg.qr(Mj, mode="reduced")
        R_blocks.append(R)
        T_blocks.append(Q.T @ hj)                                        # (K, p)
    X = np.zeros((K, p))
    for i in range(p):
        A = np.vstack([ew[i, j] * R_blocks[j] for j in range(m)])
        b = np.concatenate([ew[i, j] * T_blocks[j][:, i] for j in range(m)])
        X[:, i] = np.linalg.lstsq(A, b, rcond=None)[0]
    X = X / norm[:, None]
    residues = np.zeros((poles.size, p, m), complex)
    k = 0
    for g, V in zip(groups, rights, strict=True):
        rho = V.shape[0]
        if len(g) == 1:
            L = X[k:k + rho].T
            k += rho
            residues[g[0]] = (L @ V.real).astype(complex)
        else:
            blk = X[k:k + 2 * rho]
            k += 2 * rho
            L = (blk[0::2] + 1j * blk[1::2]).T                          # (p, rho)
            residues[g[0]] = L @ V
            residues[g[1]] = np.conj(residues[g[0]])
    poly = X[n_pole_cols:].reshape(n_poly, m, p).transpose(0, 2, 1) if n_poly else np.zeros((0, p, m))
    return residues, poly


def _truncate_ranks(s, H, poles, residues, polynomial, scale, ew, allowed):
    """Reduce residue ranks where the refitted model stays within ``allowed``.

    Every residue is factored by the SVD of ``diag(r) R diag(c)`` (``r_i c_j ~ 1 / scale_ij``,
    so that singular values are ranked in the metric's units). Pole by pole (those whose
    discarded tails are cheapest first), the smallest rank is kept for which the model, with
    the left factors and the polynomial terms refitted by :func:`_lstsq_refit` (right factors,
    i.e. ``A`` and ``B``, fixed), has a per-entry error within ``allowed`` on the samples.

    Returns ``(residues, polynomial, ranks per pole)``; the inputs unchanged if no rank drops.
    """
    groups = _pole_groups(poles)
    ranks = np.zeros(poles.size, np.int64)
    if not groups:
        return residues, polynomial, ranks
    n_poly = polynomial.shape[0]
    c = 1.0 / np.max(scale, axis=0)                       # (m,)
    r = 1.0 / np.max(scale * c[None, :], axis=1)          # (p,)
    rights, full, cost = [], [], []
    for g in groups:
        a = poles[g[0]]
        kern = np.abs(1.0 / (s - a)) + (np.abs(1.0 / (s - np.conj(a))) if len(g) == 2 else 0.0)
        U, S, Vh = np.linalg.svd(r[:, None] * residues[g[0]] * c[None, :], full_matrices=False)
        keep = int(np.count_nonzero(S > S[0] * 1e-14)) if S.size and S[0] > 0 else 0
        tail = ((U[:, 1:] * S[1:]) @ Vh[1:]) / r[:, None] / c[None, :]
        rights.append(Vh / c[None, :])                    # right factors in the data's units
        full.append(keep)
        cost.append(float(np.max(np.abs(tail) / scale) * kern.max()) if keep > 1 else np.inf)

    def error(res, poly):
        Hf = pole_residue_evaluate(s, poles, res, poly)
        return float(np.max(np.max(np.abs(Hf - H), axis=0) / scale))

    rank = list(full)
    best = None
    for k in np.argsort(cost, kind="stable"):
        if not np.isfinite(cost[k]):
            continue
        for rho in range(1, rank[k]):
            trial = list(rank)
            trial[k] = rho
            trial_rights = [V[:q] for V, q in zip(rights, trial, strict=True)]
            res, poly = _lstsq_refit(s, H, poles, groups, trial_rights, n_poly, ew)
            if error(res, poly) <= allowed:
                rank, best = trial, (res, poly)
                break
    for g, rho in zip(groups, rank, strict=True):
        for i in g:
            ranks[i] = rho
    if best is None:
        return residues, polynomial, ranks
    return best[0], best[1], ranks


def _allowed_error(e_fit: float, tol: float) -> float:
    # truncation may spend a tenth of the target, but never push a fit that met tol beyond it,
    # nor make a fit that missed it any worse
    if e_fit <= tol:
        return min(tol, e_fit + _RANK_BUDGET * tol)
    return e_fit


def _realise(s, H, model, scales, ew, *, rank_tol, tol):
    """Realise a rational fit; returns ``(ss, residues, states per pole)``."""
    poles = np.asarray(model.poles, complex)
    residues = np.asarray(model.residues, complex)
    polynomial = np.asarray(model.polynomial, float)
    poly = np.zeros((3,) + residues.shape[1:])
    if rank_tol == "auto":
        e_fit = float(np.max(np.max(np.abs(model.evaluate(s) - H), axis=0) / scales[0]))
        residues, polynomial, ranks = _truncate_ranks(s, H, poles, residues, polynomial,
                                                      scales[0], ew, _allowed_error(e_fit, tol))
        poly[: polynomial.shape[0]] = polynomial
        # the truncated residues have exact rank: a tight threshold finds it again
        ss = realize(poles, residues, poly, rank_tol=1e-10)
    else:
        poly[: polynomial.shape[0]] = polynomial
        ss = realize(poles, residues, poly, rank_tol=rank_tol)
        ranks = np.zeros(poles.size, np.int64)
        for g in _pole_groups(poles):
            S = np.linalg.svd(residues[g[0]], compute_uv=False)
            rk = int(np.count_nonzero(S > rank_tol * S[0])) if S.size and S[0] > 0 else 0
            for k in g:
                ranks[k] = rk
    if int(ranks.sum()) != ss.n_states:
        # realize() decided a different numerical rank somewhere: recount from its blocks
        logger.debug("rank bookkeeping %d != %d states; recounting", int(ranks.sum()), ss.n_states)
        ranks = _recount(ss, poles)
    return ss, residues, ranks


def _recount(ss, poles) -> np.ndarray:
    lam = np.linalg.eigvals(ss.A) if ss.n_states else np.zeros(0, complex)
    ranks = np.zeros(poles.size, np.int64)
    for x in lam:
        ranks[int(np.argmin(np.abs(poles - x)))] += 1
    return ranks


def _default_lags(n: int, omega_max: float, time_scale: float) -> np.ndarray:
    # beta_j = 1.7 k_max (j / (n + 1))^2 (METHODS.md section 2), k_max = omega_max * tau
    k_max = max(omega_max * time_scale, 1e-12)
    return 1.7 * k_max * (np.arange(1, n + 1) / (n + 1)) ** 2


def _entry_weight_array(entry_weights, scale, p, m):
    if isinstance(entry_weights, str):
        mode = v.choice("entry_weights", entry_weights, ("relative", "uniform"))
        return (1.0 / scale if mode == "relative" else np.ones((p, m))), mode
    if entry_weights is None:
        return np.ones((p, m)), "uniform"
    arr = v.real_array("entry_weights", entry_weights)
    if arr.shape != (p, m):
        raise ValueError(f"entry_weights must be 'relative', 'uniform' or an array of shape (p, m) = "
                         f"{(p, m)} (outputs x inputs of tm), got shape {arr.shape}")
    if np.any(arr < 0) or not np.any(arr > 0):
        raise ValueError("entry_weights must be >= 0 and not all zero")
    return arr, "custom"


def _n_poles_arg(n_poles):
    if isinstance(n_poles, str):
        if n_poles != "auto":
            raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles!r}")
        return "auto"
    if isinstance(n_poles, bool) or not isinstance(n_poles, numbers.Integral):
        raise TypeError(f"n_poles must be a positive integer or 'auto', got {n_poles!r} "
                        f"({type(n_poles).__name__})")
    if n_poles < 1:
        raise ValueError(f"n_poles must be a positive integer or 'auto', got {n_poles}")
    return int(n_poles)


# --------------------------------------------------------------------------------------------
# the fit
# --------------------------------------------------------------------------------------------
@blas_confined
def fit_rom(
    tm: TransferMatrix,
    method: str = "vf",
    *,
    n_poles="auto",
    polynomial_order: int | None = 2,
    tol: float = DEFAULT_TOL,
    entry_weights="relative",
    stable: bool = False,
    max_poles: int = 60,
    rank_tol="auto",
    lag_poles=None,
    time_scale: float = 1.0,
    fit_options: Mapping | None = None,
) -> PropellerROM:
    """Fit a real state-space ROM to sampled hub spectra.

    Parameters
    ----------
    tm : TransferMatrix
        Sampled hub transfer matrix ``H[n_freq, p, m]`` (any label subset), fitted at its
        sample points ``tm.s = a + i omega`` (``a`` = ``tm.abscissa``, 1/s).
    method : {'vf', 'roger', 'minimum-state'}
        Vector fitting with common poles (default), Roger's RFA (``m`` states per lag),
        or Karpel's minimum-state RFA (one state per lag), see the module notes.
    n_poles : int or 'auto'
        ``'vf'``: number of poles (a pair counts two); ``'auto'`` adds one pair at a time from
        2 poles until the per-entry error is at most ``tol`` (stops after four orders without a
        10 % improvement, or at ``max_poles``). ``'roger'``/``'minimum-state'``: number of
        lags; ``'auto'`` tries 1..8 (Roger) or 2, 4, .., 16 (minimum state) lags the same way.
        Ignored when ``lag_poles`` is given.
    polynomial_order : {2, 1, 0, None}
        Polynomial part ``D0 + D1 s + D2 s^2`` up to this power (``None``: strictly proper).
        Hub spectra need 2: blade inertia (``D2``, mass-like) and aerodynamic damping (``D1``).
    tol : float
        Target of the per-entry relative error ``max_k |err_ij| / scale_ij`` on the samples
        (module notes), > 0. A :class:`~whirlrom.warnings.FitWarning` reports a miss.
    entry_weights : {'relative', 'uniform'} or array_like, shape (p, m)
        Least-squares weights of the entries: ``'relative'`` (default) ``1 / scale_ij`` so that
        every entry counts relatively; ``'uniform'`` (or ``None``) all 1 (entries in their SI
        units); or explicit non-negative weights. The error metric is the same for all.
    stable : bool
        Reflect unstable poles into the left half plane during vector fitting. Off by default
        (DESIGN.md section 6); a fit with unstable poles gives a
        :class:`~whirlrom.warnings.StabilityWarning` (the ROM then predicts an unstable
        isolated propeller).
    max_poles : int
        Largest order tried by ``n_poles='auto'`` with ``'vf'`` (also limited by the data:
        ``2 n_poles + polynomial terms`` must not exceed the real equations per entry).
    rank_tol : 'auto' or float
        ``'auto'``: residue ranks reduced in the error metric with the output side refitted
        (module notes; costs at most a tenth of ``tol`` and never pushes the ROM past ``tol``);
        a float in [0, 1]: relative SVD threshold of :func:`~whirlrom.rational.realize` on the
        raw residues (no refit), e.g. 1e-8 as ``realize``.
    lag_poles : array_like of float, optional
        ``'roger'``/``'minimum-state'``: lag roots ``beta_j > 0`` in units of ``1/time_scale``
        (poles ``-beta_j / time_scale``). Default: ``1.7 k_max (j / (n + 1))^2``,
        ``j = 1..n``, with ``k_max = omega_max * time_scale`` (METHODS.md section 2), i.e.
        quadratically spread over the band up to 1.7 times its top frequency.
    time_scale : float
        ``tau`` (s) of the RFA variable ``p = s tau`` (e.g. ``b/V``), > 0; 1 s by default so
        that the lag roots are in 1/s. Only for ``'roger'``/``'minimum-state'``.
    fit_options : mapping, optional
        Extra keyword arguments of the underlying fit (:func:`~whirlrom.rational.vector_fit`,
        :func:`~whirlrom.rational.roger_fit` or :func:`~whirlrom.rational.minimum_state_fit`),
        e.g. ``{"n_iter_max": 50}`` or ``{"match_steady": True}``.

    Returns
    -------
    PropellerROM
        With labels, operating point, provenance (method, settings, order search, source
        provenance) and ``error`` (the realised ROM's accuracy on the fitted samples).

    Raises
    ------
    TypeError
        ``tm`` is not a TransferMatrix; wrong argument types.
    ValueError
        Unknown ``method``; invalid ``n_poles``, ``tol``, ``polynomial_order``,
        ``entry_weights``, ``lag_poles``, ``time_scale``, ``rank_tol``; more unknowns than
        the samples give equations; ``'roger'``/``'minimum-state'`` on windowed spectra
        (``tm.abscissa != 0``: those fits sample ``s = i omega`` only).

    Warns
    -----
    FitWarning
        The per-entry error exceeds ``tol`` (with the achieved error and advice).
    StabilityWarning
        The ROM has poles with ``Re > 0``.
    """
    t_start = time.perf_counter()
    if not isinstance(tm, TransferMatrix):
        raise TypeError(f"tm must be a whirlrom TransferMatrix, got {type(tm).__name__}")
    method = v.choice("method", method, METHODS)
    n_req = _n_poles_arg(n_poles)
    tol = v.real_scalar("tol", tol, low=0.0, low_open=True)
    stable = bool(stable)
    max_poles = v.integer("max_poles", max_poles, low=1)
    if isinstance(rank_tol, str):
        v.choice("rank_tol", rank_tol, ("auto",))
    else:
        rank_tol = v.real_scalar("rank_tol", rank_tol, low=0.0, high=1.0)
    if fit_options is not None and not isinstance(fit_options, Mapping):
        raise TypeError(f"fit_options must be a mapping of keyword arguments, got "
                        f"{type(fit_options).__name__}")
    opts = {} if fit_options is None else dict(fit_options)
    s, H = tm.s, np.asarray(tm.H)
    n, p, m = H.shape
    scales = error_scales(H, tm.outputs, tm.inputs)
    ew, ew_mode = _entry_weight_array(entry_weights, scales[0], p, m)

    def fit_error(model) -> float:
        return float(np.max(np.max(np.abs(model.evaluate(s) - H), axis=0) / scales[0]))

    n_poly = _check_polynomial_order(polynomial_order)
    if method == "vf":
        if lag_poles is not None:
            raise ValueError("lag_poles applies to method='roger' or 'minimum-state' only; vector "
                             "fitting places its poles itself (use n_poles)")
        fit_one = _vf_fitter(s, H, polynomial_order, stable, ew, opts)
        n_eq = _n_real_equations(s)
        orders = ([n_req] if n_req != "auto" else
                  list(range(2, max(2, min(max_poles, (n_eq - n_poly) // 2)) + 1, 2)))
    else:
        if tm.abscissa != 0.0:
            raise ValueError(
                f"method={method!r} fits spectra on the imaginary axis only, but tm is sampled at "
                f"s = a + i omega with a = tm.abscissa = {tm.abscissa:g} 1/s (exponential window); "
                "use method='vf', which fits any sample points")
        time_scale = v.real_scalar("time_scale", time_scale, low=0.0, low_open=True)
        if lag_poles is not None:
            beta = v.real_array("lag_poles", np.atleast_1d(lag_poles), ndim=1)
            orders = [beta.size]
        else:
            beta = None
            if n_req == "auto":
                orders = (list(range(1, _MAX_LAGS["roger"] + 1)) if method == "roger"
                          else list(range(2, _MAX_LAGS["minimum-state"] + 1, 2)))
            else:
                orders = [n_req]
        fit_one = _rfa_fitter(method, tm.omega, H, polynomial_order, ew, time_scale, beta, opts)

    best, best_err = None, math.inf
    history = []
    stale = 0
    for N in orders:
        with warnings.catch_warnings():
            # the per-order fits' own advice is replaced by the ROM-level warnings below
            warnings.simplefilter("ignore", FitWarning)
            model = fit_one(N)
        err = fit_error(model)
        history.append((int(N), int(np.asarray(model.poles).size), err))
        logger.info("fit_rom %s: order %d -> %d poles, per-entry error %.3e", method, N,
                    np.asarray(model.poles).size, err)
        stale = 0 if err < 0.9 * best_err else stale + 1
        if err < best_err:
            best, best_err = model, err
        if best_err <= tol or stale >= _PATIENCE:
            break

    model = best
    ss, residues, ranks = _realise(s, H, model, scales, ew, rank_tol=rank_tol, tol=tol)
    # the accuracy of the state space actually delivered (not of the pole-residue fit)
    accuracy = _accuracy(ss.transfer_s(s), H, scales, tm.outputs, tm.inputs, tm.omega,
                         tm.abscissa)
    err = accuracy.max()
    poles = np.asarray(model.poles, complex)
    settings = {
        "n_poles": n_req, "polynomial_order": polynomial_order, "tol": tol,
        "entry_weights": ew_mode, "stable": stable, "max_poles": max_poles,
        "rank_tol": rank_tol, "fit_options": {k: _plain(x) for k, x in opts.items()},
    }
    result = {
        "n_poles": int(poles.size), "n_states": int(ss.n_states), "max_error": err,
        "fit_error": best_err, "worst_entry": accuracy.worst_entry,
        "order_history": tuple(history), "reached_tol": bool(err <= tol),
    }
    if method == "vf":
        result.update(stop_reason=model.stop_reason, n_iter=int(model.n_iter),
                      removed_poles=np.asarray(model.removed_poles))
    else:
        settings.update(time_scale=time_scale, lag_poles=np.asarray(model.lag_poles))
    src_prov = tm.provenance
    prov = {
        "method": method,
        "settings": settings,
        "result": result,
        "source": {"method": src_prov.get("method"), "n_freq": int(n),
                   "band_hz": (float(tm.f_hz[0]), float(tm.f_hz[-1])),
                   "abscissa": float(tm.abscissa), "outputs": tm.outputs, "inputs": tm.inputs,
                   "provenance": src_prov},
        "wall_time_s": time.perf_counter() - t_start,
        "whirlrom_version": wio._package_version(),
    }
    rom = PropellerROM(A=ss.A, B=ss.B[0], C=ss.C, D=ss.D, inputs=tm.inputs, outputs=tm.outputs,
                       poles=poles, residues=residues, pole_states=ranks,
                       operating_point=tm.operating_point, provenance=prov, error=accuracy)

    if err > tol:
        o, i = accuracy.worst_entry
        if method == "vf":
            advice = ("try n_poles='auto' with a larger max_poles, polynomial_order=2, or check the "
                      "spectra for noise (the error may sit at the identification noise floor)"
                      if n_req == "auto" else "try more poles or n_poles='auto'")
        else:
            advice = ("real lag poles cannot follow the lightly damped complex poles of hub "
                      "spectra; use method='vf' for an accurate ROM")
        warnings.warn(
            f"fit_rom({method!r}): per-entry relative error {err:.3g} exceeds tol={tol:g} "
            f"(worst entry {o}/{i}, {poles.size} poles, {ss.n_states} states); {advice}.",
            FitWarning, stacklevel=2)
    bad = poles[_unstable(poles)]
    if bad.size:
        far = np.abs(bad) > 10.0 * float(np.max(np.abs(s)))
        hint = (" Poles far outside the band (here |a| > 10 max|s|) usually stand in for a missing "
                "polynomial term: use polynomial_order=2." if far.any() and n_poly < 3 else "")
        warnings.warn(
            f"fit_rom({method!r}): the ROM has {bad.size} unstable pole(s), e.g. {bad[0]:.4g} 1/s: "
            "it predicts an unstable isolated propeller. If the propeller is known to be stable, "
            f"refit with stable=True, fewer poles, or spectra with less noise.{hint}",
            StabilityWarning, stacklevel=2)
    return rom


def _plain(x):
    try:
        wio.to_plain(x)
        return x
    except TypeError:
        return repr(x)


def _vf_fitter(s, H, polynomial_order, stable, ew, opts):
    def fit(N):
        return vector_fit(s, H, N, polynomial_order, stable=stable, entry_weights=ew, **opts)
    return fit


def _rfa_fitter(method, omega, H, polynomial_order, ew, time_scale, beta, opts):
    n, p, m = H.shape

    def fit(N):
        lags = beta if beta is not None else _default_lags(N, float(np.max(np.abs(omega))), time_scale)
        if method == "roger":
            # entry weights cancel in Roger's entry-wise least squares; passed for the record
            w = np.broadcast_to(ew, (n, p, m))
            return roger_fit(omega, H, lags, polynomial_order, time_scale=time_scale, weights=w,
                             **opts)
        return minimum_state_fit(omega, H, lags, polynomial_order, time_scale=time_scale,
                                 entry_weights=ew, **opts)
    return fit
