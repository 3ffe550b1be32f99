"""The reduced-order model as a value: :class:`PropellerROM`, its pole table and its file.

A :class:`PropellerROM` is the real state-space model of the isolated propeller's hub loads
(``docs/rational.md#reduced-order-model``)::

    F = (D0 + D1 s + D2 s^2) X + C x_a,        x_a' = A x_a + B X

with hub motion ``X`` (named hub DOFs), hub loads ``F`` (named loads) and aerodynamic (and
blade) states ``x_a``; ``H(s) = C (sI - A)^-1 B + D0 + D1 s + D2 s^2``. It is made by
:func:`~whirlrom.rational.rom.fit_rom`, carries its poles and residues, the accuracy of the fit
(:class:`~whirlrom.rational.accuracy.FitAccuracy`) and its provenance, evaluates, exports to a
:class:`~whirlrom.hub_model.HubStateSpace` or python-control, and is stored in an HDF5 file
(layout :data:`SCHEMA_VERSION`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .. import _eigen
from .. import _validation as v
from .. import io as wio
from ..hub_model import HubStateSpace
from ..labels import HUB_LOADS, INPUT_UNITS, LOAD_UNITS, PROPELLER_INPUTS, entry_unit
from ..propeller import OperatingPoint
from ..transfer_matrix import TransferMatrix
from .accuracy import FitAccuracy, _accuracy, error_scales

__all__ = ["PropellerROM", "PoleTable", "KIND", "SCHEMA_VERSION"]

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

# Real-part threshold of an unstable pole, relative to max(1, |lambda|) (as LinearPropeller).
_UNSTABLE_TOL = 1e-9
# Consistency of the realisation with the stored pole-residue form (checked on construction,
# hence on load): A is assembled block by block from the poles, so its eigenvalues equal
# them to round-off (observed 2e-16 relative on the demo ROMs); the state-space transfer
# function equals sum R / (s - p) + D0 + D1 s + D2 s^2 to round-off of each entry's scale
# (observed 3e-16). 1e-9 leaves room for any platform's eigensolver while an altered entry
# of A, B, C, D, the poles or the residues shows at once.
_REALISATION_RTOL = 1e-9
_METHOD_NAMES = {"vf": "vector fitting", "roger": "Roger", "minimum-state": "minimum state"}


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
        Labels of the ``m`` inputs: hub DOFs, and the cyclic-pitch inputs ``pitch_1c``,
        ``pitch_1s`` (whose ``D1``, ``D2`` columns are zero, see :func:`fit_rom`).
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
        inputs = v.label_tuple("inputs", self.inputs, PROPELLER_INPUTS)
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
        _check_realisation(A, B, C, D, poles, residues, ps, outputs, inputs)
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
        in_u = [INPUT_UNITS[i] for i in self.inputs]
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
                inputs = v.label_tuple("inputs", inputs, PROPELLER_INPUTS)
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


def _check_realisation(A, B, C, D, poles, residues, pole_states, outputs, inputs) -> None:
    """Raise ValueError unless ``(A, B, C, D)`` realises the pole-residue form: the eigenvalues
    of ``A`` are the poles, each ``pole_states`` times, and both forms give the same transfer
    function at the poles' frequencies (so that a file whose ``A`` was altered cannot load and
    report the stability of other poles)."""
    from scipy.optimize import linear_sum_assignment

    n = A.shape[0]
    if n == 0:
        return
    want = np.repeat(poles, pole_states)
    got = np.linalg.eigvals(A)
    gap = np.abs(got[:, None] - want[None, :]) / np.maximum(1.0, np.abs(want))[None, :]
    rows, cols = linear_sum_assignment(gap)
    worst = int(np.argmax(gap[rows, cols]))
    if gap[rows, cols][worst] > _REALISATION_RTOL:
        raise ValueError(
            f"A does not match the poles: its eigenvalue {complex(got[rows[worst]]):.6g} 1/s is "
            f"{gap[rows, cols][worst]:.2e} (relative) from the pole {complex(want[cols[worst]]):.6g} "
            "1/s; the realisation and the pole-residue form describe different models"
        )
    s = 1j * np.unique(np.r_[0.0, np.abs(poles), 2.0 * np.abs(poles).max()])
    ss = HubStateSpace(A, np.stack([B, np.zeros_like(B), np.zeros_like(B)]), C, D,
                       inputs=inputs, outputs=outputs)
    H_ss = ss.transfer_s(s)
    H_pr = (np.einsum("kpm,sk->spm", residues, 1.0 / (s[:, None] - poles[None, :]))
            + D[0] + s[:, None, None] * D[1] + s[:, None, None] ** 2 * D[2])
    scale, _ = error_scales(H_pr, outputs, inputs)
    err = np.max(np.abs(H_ss - H_pr), axis=0) / np.where(scale > 0, scale, 1.0)
    if err.max() > _REALISATION_RTOL:
        i, j = np.unravel_index(int(np.argmax(err)), err.shape)
        raise ValueError(
            f"the realisation (A, B, C, D) and the poles and residues give different transfer functions "
            f"(entry {outputs[i]}/{inputs[j]} differs by {err.max():.2e} of its scale)"
        )


def _unstable(poles: np.ndarray) -> np.ndarray:
    poles = np.asarray(poles, complex)
    return poles.real > _UNSTABLE_TOL * np.maximum(1.0, np.abs(poles))


def _conjugate_states(poles, states, k) -> int:
    below = np.flatnonzero(poles.imag < 0)
    if below.size == 0:
        return 0
    j = below[np.argmin(np.abs(poles[below] - np.conj(poles[k])))]
    return int(states[j])
