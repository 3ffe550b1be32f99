"""Sampled hub transfer matrices: the one container for hub spectra ``H(i omega)``.

A :class:`TransferMatrix` holds ``H[k, i, j] = dF_i / dX_j`` at angular frequencies
``omega[k]`` (rad/s) with the load labels of its rows and the hub-DOF labels of its columns
(``docs/conventions.md#transfer-arrays``), the operating point it belongs to and a provenance
record (what model, which method, which settings, which whirlrom version). It is what
identification produces, what fitting consumes, what the pk/g-methods interpolate
(:meth:`TransferMatrix.transfer`), and what tests compare
(:meth:`TransferMatrix.relative_error`, the metric of ``docs/verification.md#accuracy-measure``).

Interpolation
-------------
:meth:`TransferMatrix.at` interpolates every entry with a cubic spline with not-a-knot end
conditions (``scipy.interpolate.CubicSpline``), which is the same as splining the real and the
imaginary parts separately. For smooth spectra the error is ``O(h^4 max|d^4 H / d omega^4|)``
(``h`` the sample spacing), one order better than PCHIP, whose shape preservation is of no use
for the oscillating real and imaginary parts of a spectrum. Near a lightly damped pole of
damping ``sigma`` the fourth derivative grows like ``sigma^-5``: sample such bands with
``h`` well below ``sigma``.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from . import _validation as v
from . import io as wio
from .labels import HUB_DOFS, HUB_LOADS, PROPELLER_INPUTS, entry_unit, label_indices
from .propeller import OperatingPoint

__all__ = ["TransferMatrix", "SpectrumError", "KIND", "SCHEMA_VERSION"]

logger = logging.getLogger(__name__)

KIND = "TransferMatrix"
"""``whirlrom_kind`` of transfer-matrix files."""

SCHEMA_VERSION = 1
"""Newest transfer-matrix file layout this module writes and reads.

Version 1 layout: datasets ``omega`` (n,) float64 [rad/s]; ``H`` (n, n_out, n_in) complex
(stored as (n, n_out, n_in, 2) real/imag, see :mod:`whirlrom.io`) whose ``units`` attribute is
an (n_out, n_in) string array of entry units; ``outputs`` and ``inputs`` label strings; root
attributes ``operating_point`` and ``provenance`` as JSON text.
"""

_INTERPOLATION = "cubic spline, not-a-knot, on real and imaginary parts (scipy CubicSpline)"


def _omega(name: str, value) -> np.ndarray:
    if np.iscomplexobj(value):
        raise TypeError(f"{name} must be real angular frequencies (rad/s), got complex values")
    return v.omega_array(name, value)


def _band_tolerance(lo: float, hi: float) -> float:
    # Grid end points recomputed by a caller (e.g. 2 pi f_max) may differ from the stored
    # ones by a few ulps; accept that much as "inside".
    return 8.0 * np.finfo(float).eps * max(abs(lo), abs(hi), 1.0)


# ----------------------------------------------------------------------------------------
# comparison result
# ----------------------------------------------------------------------------------------
class _EntryErrors:
    """Label look-ups and text output shared by per-entry error results.

    A base of :class:`SpectrumError` and :class:`whirlrom.rational.FitAccuracy`: the subclass
    holds ``relative`` (ndarray, shape (n_out, n_in)), ``outputs``, ``inputs`` and ``omega``
    and defines ``max()`` and ``table()``.
    """

    @property
    def worst_entry(self) -> tuple[str, str]:
        """``(output, input)`` label pair of the largest relative error."""
        i, j = np.unravel_index(int(np.argmax(self.relative)), self.relative.shape)
        return (self.outputs[i], self.inputs[j])

    def entry(self, output: str, input: str) -> float:  # noqa: A002 - label name as in docs/conventions.md#labels
        """Relative error of entry ``output / input``.

        Parameters
        ----------
        output : str
            Row (load) label.
        input : str
            Column (hub-DOF) label.
        """
        (i,) = label_indices(self.outputs, [output], name="output")
        (j,) = label_indices(self.inputs, [input], name="input")
        return float(self.relative[i, j])

    def _format_table(self, width: int, marks: np.ndarray | None = None) -> str:
        # one row per output, one column of ``width`` characters per input; a cell of a True
        # ``marks`` entry ends in '*' (its number then takes width - 1 characters)
        rows = [" " * 6 + "".join(f"{lab:>{width}}" for lab in self.inputs)]
        for i, o in enumerate(self.outputs):
            if marks is None:
                cells = [f"{self.relative[i, j]:>{width}.2e}" for j in range(len(self.inputs))]
            else:
                cells = [
                    f"{self.relative[i, j]:>{width - 1}.2e}{'*' if marks[i, j] else ' '}"
                    for j in range(len(self.inputs))
                ]
            rows.append(f"{o:<6}" + "".join(cells))
        return "\n".join(rows)

    def _summary(self, samples: str) -> str:
        o, i = self.worst_entry
        return (
            f"{type(self).__name__}(max={self.max():.3e} at {o}/{i}, "
            f"{len(self.outputs)}x{len(self.inputs)} entries, {self.omega.size} {samples})"
        )

    def __str__(self) -> str:
        return self.table()


@dataclass(frozen=True, eq=False, repr=False)
class SpectrumError(_EntryErrors):
    """Per-entry error of one spectrum against a reference (``docs/verification.md#accuracy-measure``).

    ``relative[i, j] = max_k |H_a - H_b| / max_k |H_b|`` over the common frequency grid,
    where ``H_b`` is the reference. An entry whose reference is identically zero has relative
    error 0 if it matches exactly and ``inf`` otherwise; use ``ignore_small`` in :meth:`max`
    to skip entries that are zero by symmetry (their reference is round-off).

    Parameters
    ----------
    relative : ndarray, shape (n_out, n_in)
        Relative error per entry (dimensionless).
    absolute : ndarray, shape (n_out, n_in)
        ``max_k |H_a - H_b|`` per entry, in the entry's units.
    scale : ndarray, shape (n_out, n_in)
        ``max_k |H_b|`` per entry, in the entry's units.
    outputs, inputs : tuple of str
        Row and column labels.
    omega : ndarray, shape (n,)
        Grid on which the spectra were compared, rad/s.
    """

    relative: np.ndarray
    absolute: np.ndarray
    scale: np.ndarray
    outputs: tuple[str, ...]
    inputs: tuple[str, ...]
    omega: np.ndarray

    def max(self, ignore_small: float = 0.0) -> float:
        """Largest relative error over the entries.

        Parameters
        ----------
        ignore_small : float
            Skip entries whose reference magnitude ``scale`` is at most ``ignore_small``
            times the largest ``scale`` of all entries in the same units (default 0: skip
            only identically zero references that are matched exactly). In [0, 1).
        """
        mask = self._mask(ignore_small)
        return float(self.relative[mask].max()) if mask.any() else 0.0

    def _mask(self, ignore_small: float) -> np.ndarray:
        frac = v.real_scalar("ignore_small", ignore_small, low=0.0, high=1.0, high_open=True)
        units = np.array([[entry_unit(o, i) for i in self.inputs] for o in self.outputs], dtype=object)
        ref = np.zeros_like(self.scale)
        for u in set(units.ravel()):
            sel = units == u
            ref[sel] = self.scale[sel].max()
        mask = self.scale > frac * ref
        if frac == 0.0:
            mask |= self.relative > 0  # an exactly-zero reference with a nonzero error counts
        return mask

    def table(self) -> str:
        """Plain-text table of the relative errors (rows: outputs, columns: inputs)."""
        return self._format_table(width=10)

    def __repr__(self) -> str:
        return self._summary("frequencies")


# ----------------------------------------------------------------------------------------
# the container
# ----------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False, repr=False)
class TransferMatrix:
    """Sampled hub transfer matrix ``H[k, i, j] = dF_i / dX_j`` at ``omega[k]``.

    Immutable: the arrays are private read-only copies, the provenance is a
    :class:`whirlrom.io.FrozenDict`. Use :func:`dataclasses.replace` or
    :meth:`with_provenance` to derive modified copies. ``==`` is identity; compare
    contents with :meth:`identical` or :meth:`relative_error`.

    Parameters
    ----------
    omega : array_like, shape (n_freq,)
        Angular frequencies, rad/s: real, finite, strictly increasing (not sorted for you,
        so that ``H`` cannot silently be permuted against it).
    H : array_like, shape (n_freq, n_out, n_in)
        Complex transfer entries; units per entry ``unit(output, input)``, e.g. N/m,
        N m/rad.
    outputs : sequence of str
        Distinct load labels of the rows, from ``HUB_LOADS`` (default all six).
    inputs : sequence of str
        Distinct input labels of the columns: hub DOFs from ``HUB_DOFS`` (default all six)
        and the cyclic-pitch inputs ``pitch_1c``, ``pitch_1s`` (:data:`whirlrom.labels.PROPELLER_INPUTS`).
    operating_point : OperatingPoint, optional
        Flight condition the spectra belong to.
    provenance : mapping, optional
        What produced the spectra: e.g. ``{"model": <Propeller>, "method": "pulse",
        "settings": {...}}``. Values: plain values, mappings, sequences, numpy arrays and
        whirlrom dataclasses (see :mod:`whirlrom.io`); normalised as a save/load cycle
        would (sequences become tuples). ``whirlrom_version`` is filled in when absent.
    """

    omega: np.ndarray
    H: np.ndarray
    outputs: tuple[str, ...] = HUB_LOADS
    inputs: tuple[str, ...] = HUB_DOFS
    operating_point: OperatingPoint | None = None
    provenance: wio.FrozenDict | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        outputs = v.label_tuple("outputs", self.outputs, HUB_LOADS)
        inputs = v.label_tuple("inputs", self.inputs, PROPELLER_INPUTS)
        omega = np.array(_omega("omega", self.omega), dtype=float, copy=True)
        steps = np.diff(omega)
        if np.any(steps <= 0):
            k = int(np.flatnonzero(steps <= 0)[0])
            raise ValueError(
                f"omega must be strictly increasing (rad/s), got omega[{k}] = {float(omega[k])!r} >= "
                f"omega[{k + 1}] = {float(omega[k + 1])!r}; sort omega and H together (and drop "
                "repeated frequencies) before building a TransferMatrix"
            )
        try:
            H = np.array(self.H, dtype=complex, copy=True)
        except (TypeError, ValueError) as exc:
            raise TypeError(f"H must be an array of complex numbers, got {type(self.H).__name__}") from exc
        want = (omega.size, len(outputs), len(inputs))
        if H.shape != want:
            raise ValueError(
                f"H must have shape (n_freq, n_out, n_in) = {want} to match omega {omega.shape}, "
                f"outputs {outputs} and inputs {inputs}; got {H.shape}"
            )
        finite = np.isfinite(H)
        if not finite.all():
            k, i, j = (int(x) for x in np.argwhere(~finite)[0])
            raise ValueError(
                f"H contains non-finite values (NaN or inf), first at H[{k}, {i}, {j}] "
                f"(omega = {float(omega[k])!r} rad/s, entry {outputs[i]}/{inputs[j]}): "
                f"{complex(H[k, i, j])!r}"
            )
        op = self.operating_point
        if op is not None and not isinstance(op, OperatingPoint):
            raise TypeError(
                f"operating_point must be a whirlrom.OperatingPoint or None, got {type(op).__name__}"
            )
        prov = {} if self.provenance is None else self.provenance
        if not isinstance(prov, Mapping):
            raise TypeError(f"provenance must be a mapping (dict) or None, got {type(prov).__name__}")
        if "whirlrom_version" not in prov:
            prov = {**prov, "whirlrom_version": wio._package_version()}
        prov = wio.freeze(prov, name="provenance")
        set_(self, "omega", v.frozen_array(omega, None, copy=False))
        set_(self, "H", v.frozen_array(H, None, copy=False))
        set_(self, "outputs", outputs)
        set_(self, "inputs", inputs)
        set_(self, "provenance", prov)

    # ---- pickling: rebuild through the constructor so that arrays are read-only again ----
    def __reduce__(self):
        return (
            self.__class__,
            (self.omega, self.H, self.outputs, self.inputs, self.operating_point, self.provenance),
        )

    # ---- construction helpers ----------------------------------------------------------
    @classmethod
    def from_function(
        cls,
        omega,
        func: Callable[[np.ndarray], Any],
        *,
        outputs: Sequence[str] = HUB_LOADS,
        inputs: Sequence[str] = HUB_DOFS,
        operating_point: OperatingPoint | None = None,
        provenance: Mapping[str, Any] | None = None,
    ) -> TransferMatrix:
        """Sample a callable ``func(omega) -> H[n_freq, n_out, n_in]`` (e.g. ``model.transfer``).

        Parameters
        ----------
        omega : array_like, shape (n_freq,)
            Angular frequencies, rad/s, strictly increasing.
        func : callable
            Called once with the 1-D float array ``omega``; must return the complex array
            ``H[n_freq, n_out, n_in]`` for the given labels.
        outputs, inputs : sequence of str
            Row and column labels of what ``func`` returns.
        operating_point : OperatingPoint, optional
            Flight condition.
        provenance : mapping, optional
            Provenance record (see the class docstring).
        """
        if not callable(func):
            raise TypeError(f"func must be callable (omega -> H[n_freq, n_out, n_in]), got {func!r}")
        w = _omega("omega", omega)
        H = np.asarray(func(w))
        want = (w.size, len(tuple(outputs)), len(tuple(inputs)))
        if H.shape != want:
            raise ValueError(
                f"func returned an array of shape {H.shape}; expected (n_freq, n_out, n_in) = "
                f"{want} "
                f"for omega of length {w.size}, outputs {tuple(outputs)} and inputs {tuple(inputs)}"
            )
        return cls(
            w,
            H,
            outputs=outputs,
            inputs=inputs,
            operating_point=operating_point,
            provenance=provenance,
        )

    @classmethod
    def from_model(
        cls,
        model,
        omega,
        *,
        operating_point: OperatingPoint | None = None,
        provenance: Mapping[str, Any] | None = None,
    ) -> TransferMatrix:
        """Sample any model with ``transfer(omega)``, ``outputs`` and ``inputs`` (e.g.
        :class:`whirlrom.HubStateSpace`).

        Parameters
        ----------
        model : object
            Has ``transfer(omega) -> H[n_freq, n_out, n_in]`` and label tuples ``outputs``,
            ``inputs``.
        omega : array_like, shape (n_freq,)
            Angular frequencies, rad/s, strictly increasing.
        operating_point : OperatingPoint, optional
            Flight condition.
        provenance : mapping, optional
            Provenance; default ``{"method": "<ModelClass>.transfer"}``.
        """
        for attr in ("transfer", "outputs", "inputs"):
            if not hasattr(model, attr):
                raise TypeError(
                    f"model must have transfer(), outputs and inputs; {type(model).__name__} lacks {attr!r}"
                )
        if provenance is None:
            provenance = {"method": f"{type(model).__name__}.transfer"}
        return cls.from_function(
            omega,
            model.transfer,
            outputs=model.outputs,
            inputs=model.inputs,
            operating_point=operating_point,
            provenance=provenance,
        )

    # ---- basic properties ----------------------------------------------------------------
    @property
    def f_hz(self) -> np.ndarray:
        """Frequencies in Hz, shape (n_freq,)."""
        return v.frozen_array(self.omega / (2.0 * math.pi), None, copy=False)

    @property
    def abscissa(self) -> float:
        """Real part ``a`` (1/s) of the sample points ``s = a + i omega``.

        0 for spectra on the imaginary axis; the decay rate of the exponential window for
        windowed pulse identification, which samples ``H(a + i omega)`` exactly (recorded by
        :func:`whirlrom.identify` as ``provenance['exponential_window']``).
        """
        a = self.provenance.get("exponential_window", 0.0) if self.provenance else 0.0
        return float(a or 0.0)

    @property
    def s(self) -> np.ndarray:
        """Complex sample points ``a + i omega`` (1/s), shape (n_freq,) (read-only)."""
        return v.frozen_array(self.abscissa + 1j * self.omega, complex, copy=False)

    @property
    def n_freq(self) -> int:
        """Number of samples."""
        return int(self.omega.size)

    @property
    def n_outputs(self) -> int:
        """Number of outputs (rows)."""
        return len(self.outputs)

    @property
    def n_inputs(self) -> int:
        """Number of inputs (columns)."""
        return len(self.inputs)

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(n_freq, n_out, n_in)``."""
        return self.H.shape

    @property
    def band(self) -> tuple[float, float]:
        """``(omega_min, omega_max)``, rad/s."""
        return (float(self.omega[0]), float(self.omega[-1]))

    @property
    def units(self) -> np.ndarray:
        """Units of each entry, object array of str, shape (n_out, n_in), e.g. ``'N m/rad'``."""
        u = np.array([[entry_unit(o, i) for i in self.inputs] for o in self.outputs], dtype=object)
        return v.frozen_array(u, None, copy=False)

    def unit(self, output: str, input: str) -> str:  # noqa: A002
        """Unit of entry ``output / input`` (e.g. ``'N/m'``).

        Parameters
        ----------
        output : str
            Row (load) label.
        input : str
            Column (hub-DOF) label.
        """
        self._index(output, input)
        return entry_unit(output, input)

    def _index(self, output: str, input: str) -> tuple[int, int]:  # noqa: A002
        (i,) = label_indices(self.outputs, [output], name="output")
        (j,) = label_indices(self.inputs, [input], name="input")
        return i, j

    def entry(self, output: str, input: str) -> np.ndarray:  # noqa: A002
        """Samples of entry ``d output / d input``, complex, shape (n_freq,) (read-only view).

        Parameters
        ----------
        output : str
            Row (load) label.
        input : str
            Column (hub-DOF) label.
        """
        i, j = self._index(output, input)
        return self.H[:, i, j]

    def select(
        self, outputs: Sequence[str] | str | None = None, inputs: Sequence[str] | str | None = None
    ) -> TransferMatrix:
        """Sub-matrix with the given labels, in the order given.

        Parameters
        ----------
        outputs : str or sequence of str, optional
            Load labels to keep (default all).
        inputs : str or sequence of str, optional
            Hub-DOF labels to keep (default all).
        """
        outs = (
            self.outputs if outputs is None else ((outputs,) if isinstance(outputs, str) else tuple(outputs))
        )
        ins = self.inputs if inputs is None else ((inputs,) if isinstance(inputs, str) else tuple(inputs))
        oo = label_indices(self.outputs, outs, name="outputs")
        ii = label_indices(self.inputs, ins, name="inputs")
        return TransferMatrix(
            self.omega,
            self.H[:, oo][:, :, ii],
            outputs=outs,
            inputs=ins,
            operating_point=self.operating_point,
            provenance=self.provenance,
        )

    def __getitem__(self, key):
        """``tm["My", "theta"]`` -> (n_freq,) entry; ``tm[("Fy", "Fz"), "theta"]`` or
        ``tm[:, ("theta", "psi")]`` -> sub-:class:`TransferMatrix`."""
        if not (isinstance(key, tuple) and len(key) == 2):
            raise TypeError(
                "index a TransferMatrix by (outputs, inputs) labels, e.g. tm['My', 'theta'], "
                f"tm[('Fy', 'Fz'), 'theta'] or tm[:, 'psi']; got {key!r}"
            )
        o, i = key
        if isinstance(o, str) and isinstance(i, str):
            return self.entry(o, i)
        return self.select(
            outputs=self._spec(o, self.outputs, "outputs"),
            inputs=self._spec(i, self.inputs, "inputs"),
        )

    @staticmethod
    def _spec(spec, labels, name):
        if isinstance(spec, slice):
            if spec != slice(None):
                raise TypeError(f"{name}: only the full slice ':' is supported, got {spec!r}")
            return labels
        if isinstance(spec, str):
            return (spec,)
        if isinstance(spec, Sequence) and all(isinstance(s, str) for s in spec):
            return tuple(spec)
        raise TypeError(f"{name}: expected a label, a sequence of labels or ':', got {spec!r}")

    # ---- interpolation -------------------------------------------------------------------
    @functools.cached_property
    def _spline(self) -> CubicSpline:
        # cached in the instance __dict__ (allowed for frozen dataclasses); not pickled
        return CubicSpline(self.omega, self.H, axis=0, bc_type="not-a-knot", extrapolate=True)

    def at(self, omega, *, extrapolate: bool = False) -> np.ndarray:
        """Interpolated transfer matrix at ``omega`` (rad/s), ``H[n, n_out, n_in]``.

        Cubic spline (not-a-knot) through the samples of every entry, i.e. on its real and
        imaginary parts; error ``O(h^4 max|H''''|)`` for smooth spectra (module docstring).

        Parameters
        ----------
        omega : float or array_like, shape (n,)
            Angular frequencies, rad/s (any order).
        extrapolate : bool
            Evaluate the end cubics outside the sampled band instead of raising (reliable
            only within a sample spacing or so).

        Raises
        ------
        ValueError
            If a frequency lies outside ``band`` (beyond round-off) and not ``extrapolate``,
            or if there is a single sample and ``omega`` differs from it.
        """
        w = _omega("omega", omega)
        lo, hi = self.band
        tol = _band_tolerance(lo, hi)
        if not extrapolate:
            outside = (w < lo - tol) | (w > hi + tol)
            if outside.any():
                bad, tau = float(w[outside][0]), 2.0 * math.pi
                raise ValueError(
                    f"omega = {bad!r} rad/s ({bad / tau:.6g} Hz) lies outside the sampled "
                    f"band [{lo!r}, {hi!r}] rad/s ([{lo / tau:.6g}, {hi / tau:.6g}] Hz); "
                    "pass extrapolate=True to extrapolate the end cubics"
                )
            w = np.clip(w, lo, hi)
        if self.n_freq == 1:
            if np.all(np.abs(w - lo) <= tol):
                return np.repeat(np.array(self.H), w.size, axis=0)
            raise ValueError(
                f"omega: a TransferMatrix with a single sample at {lo!r} rad/s cannot be "
                "interpolated elsewhere"
            )
        H = self._spline(w)
        # at a sample frequency the interpolant is the sample itself (the spline's end cubic
        # reproduces the last sample only to round-off)
        k = np.clip(np.searchsorted(self.omega, w), 0, self.n_freq - 1)
        hit = self.omega[k] == w
        H[hit] = self.H[k[hit]]
        return H

    def transfer(self, omega) -> np.ndarray:
        """Frequency response ``H[n, n_out, n_in]`` at ``omega`` (rad/s), interpolated in the band.

        The frequency-response protocol of the pk-, g- and cFRF solvers
        (:class:`whirlrom.solvers.FrequencyResponse`): :meth:`at` without extrapolation, i.e.
        the samples at the sample frequencies and the cubic spline between them.

        Parameters
        ----------
        omega : float or array_like, shape (n,)
            Angular frequencies, rad/s, inside :attr:`band`.

        Raises
        ------
        ValueError
            If a frequency lies outside :attr:`band`, or if the spectra are sampled off the
            imaginary axis (``abscissa != 0``, exponential window: ``H(i omega)`` is not known;
            fit a ROM with :func:`whirlrom.fit_rom`, which handles such samples).
        """
        if self.abscissa != 0.0:
            raise ValueError(
                f"these spectra are sampled at s = a + i omega with a = {self.abscissa:g} 1/s "
                "(exponential window), not on the imaginary axis: H(i omega) is not available. "
                "Fit a ROM (whirlrom.fit_rom handles a != 0) and use the ROM instead.")
        return self.at(omega)

    def take(self, indices) -> TransferMatrix:
        """The samples ``indices`` (increasing) as a new :class:`TransferMatrix`, same labels,
        operating point and provenance (no interpolation; e.g. a thinned grid for a fit).

        Parameters
        ----------
        indices : array_like of int
            Sample indices, strictly increasing.
        """
        idx = np.asarray(indices)
        if idx.ndim != 1 or idx.dtype.kind not in "iu":
            raise TypeError(f"indices must be a 1-D array of integers, got {indices!r}")
        return TransferMatrix(
            self.omega[idx],
            self.H[idx],
            outputs=self.outputs,
            inputs=self.inputs,
            operating_point=self.operating_point,
            provenance=self.provenance,
        )

    def resample(self, omega, *, extrapolate: bool = False) -> TransferMatrix:
        """New :class:`TransferMatrix` on the grid ``omega`` (rad/s, strictly increasing),
        interpolated with :meth:`at`; the provenance records the original grid.

        Parameters
        ----------
        omega : array_like, shape (n_freq,)
            New angular-frequency grid, rad/s, strictly increasing.
        extrapolate : bool
            Allow points outside the sampled ``band`` (end cubics extrapolated, see :meth:`at`);
            otherwise such points raise ValueError.
        """
        w = _omega("omega", omega)
        prov = dict(self.provenance)
        prov["resampled_from"] = {
            "n_freq": self.n_freq,
            "omega_min": self.band[0],
            "omega_max": self.band[1],
            "interpolation": _INTERPOLATION,
        }
        return TransferMatrix(
            w,
            self.at(w, extrapolate=extrapolate),
            outputs=self.outputs,
            inputs=self.inputs,
            operating_point=self.operating_point,
            provenance=prov,
        )

    # ---- metadata --------------------------------------------------------------------------
    def with_provenance(self, updates: Mapping[str, Any] | None = None, /, **items) -> TransferMatrix:
        """Copy with the provenance updated (shallow merge: ``{**old, **updates, **items}``).

        Parameters
        ----------
        updates : mapping, optional
            Entries to add or replace.
        **items
            More entries to add or replace.
        """
        if updates is not None and not isinstance(updates, Mapping):
            raise TypeError(f"updates must be a mapping, got {type(updates).__name__}")
        prov = {**self.provenance, **(updates or {}), **items}
        return dataclasses.replace(self, provenance=prov)

    # ---- comparison --------------------------------------------------------------------
    def relative_error(self, other: TransferMatrix, *, omega=None) -> SpectrumError:
        """Per-entry error of ``self`` against the reference ``other``
        (``docs/verification.md#accuracy-measure``).

        ``e[i, j] = max_k |H_self - H_other| / max_k |H_other|``, entries matched by label
        (``other`` must contain all of ``self``'s labels; it may have more).

        Parameters
        ----------
        other : TransferMatrix
            Reference spectra.
        omega : array_like, optional
            Comparison grid, rad/s. Default: ``self.omega``; ``other`` is interpolated
            (:meth:`at`) when its grid differs, so it must cover ``self``'s band.

        Returns
        -------
        SpectrumError
        """
        if not isinstance(other, TransferMatrix):
            raise TypeError(f"other must be a TransferMatrix, got {type(other).__name__}")
        missing = [lab for lab in self.outputs if lab not in other.outputs] + [
            lab for lab in self.inputs if lab not in other.inputs
        ]
        if missing:
            raise ValueError(
                f"other: reference lacks label(s) {missing}; it has outputs {other.outputs} and "
                f"inputs {other.inputs}"
            )
        ref = other.select(outputs=self.outputs, inputs=self.inputs)
        if omega is None:
            grid, Ha = self.omega, self.H
        else:
            grid = _omega("omega", omega)
            Ha = self.H if _same_grid(grid, self.omega) else self.at(grid)
        if _same_grid(grid, ref.omega):
            Hb = ref.H
        else:
            try:
                Hb = ref.at(grid)
            except ValueError as exc:
                raise ValueError(
                    f"other: cannot interpolate the reference onto the comparison grid ({exc}); "
                    "pass omega= within both bands"
                ) from exc
        absolute = np.max(np.abs(Ha - Hb), axis=0)
        scale = np.max(np.abs(Hb), axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(
                scale > 0,
                absolute / np.where(scale > 0, scale, 1.0),
                np.where(absolute == 0, 0.0, np.inf),
            )
        return SpectrumError(
            relative=v.frozen_array(rel, None, copy=False),
            absolute=v.frozen_array(absolute, None, copy=False),
            scale=v.frozen_array(scale, None, copy=False),
            outputs=self.outputs,
            inputs=self.inputs,
            omega=v.frozen_array(grid),
        )

    def identical(self, other: TransferMatrix) -> bool:
        """True if both hold bitwise equal arrays and equal labels, operating point and
        provenance.

        Parameters
        ----------
        other : TransferMatrix
            Matrix to compare with; any other type gives False.
        """
        return (
            isinstance(other, TransferMatrix)
            and self.omega.shape == other.omega.shape
            and self.omega.tobytes() == other.omega.tobytes()
            and self.H.shape == other.H.shape
            and self.H.tobytes() == other.H.tobytes()
            and self.outputs == other.outputs
            and self.inputs == other.inputs
            and self.operating_point == other.operating_point
            and self.provenance == other.provenance
        )

    # ---- files ---------------------------------------------------------------------------
    def save(self, path) -> None:
        """Write to an HDF5 file atomically (see :mod:`whirlrom.io`; schema ``SCHEMA_VERSION``).

        Parameters
        ----------
        path : str or os.PathLike
            Destination; an existing file is replaced only if writing succeeds.
        """
        with wio.write_file(path, KIND, SCHEMA_VERSION) as f:
            ds = wio.write_array(f, "omega", self.omega, units="rad/s")
            ds.attrs["description"] = "angular frequency"
            ds = wio.write_array(f, "H", self.H, units=self.units)
            ds.attrs["description"] = (
                "H[k, i, j] = dF_i/dX_j: load the propeller exerts on the hub per unit hub motion, "
                "at omega[k]; complex, last axis (real, imag); units per (output, input)"
            )
            wio.write_strings(f, "outputs", self.outputs)
            wio.write_strings(f, "inputs", self.inputs)
            wio.write_json_attr(f, "operating_point", self.operating_point)
            wio.write_json_attr(f, "provenance", self.provenance)

    @classmethod
    def load(cls, path) -> TransferMatrix:
        """Read a file written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            File to read.

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        whirlrom.io.WhirlromFileError
            Subclass naming the problem: ``CorruptFileError`` (not HDF5, truncated),
            ``FileKindError`` (not a transfer-matrix file), ``SchemaVersionError``,
            ``MissingDataError``, ``ShapeMismatchError``, ``InvalidContentError``.
        """
        with wio.open_file(path, KIND, SCHEMA_VERSION) as f:
            fname = f.filename
            outputs = wio.read_strings(f, "outputs")
            inputs = wio.read_strings(f, "inputs")
            try:
                outputs = v.label_tuple("outputs", outputs, HUB_LOADS)
                inputs = v.label_tuple("inputs", inputs, PROPELLER_INPUTS)
            except (TypeError, ValueError) as exc:
                raise wio.InvalidContentError(fname, str(exc)) from exc
            omega = wio.read_array(f, "omega", ndim=1, units="rad/s", complex_=False)
            units = np.array([[entry_unit(o, i) for i in inputs] for o in outputs], dtype=object)
            H = wio.read_array(f, "H", ndim=3, complex_=None)
            if H.shape != (omega.size, len(outputs), len(inputs)):
                raise wio.ShapeMismatchError(
                    fname,
                    f"/H has shape {H.shape}, expected (n_freq, n_out, n_in) = "
                    f"{(omega.size, len(outputs), len(inputs))} from /omega and the labels",
                )
            got_units = wio.read_units(f, "H")
            if isinstance(got_units, str) or np.shape(got_units) != units.shape:
                raise wio.ShapeMismatchError(
                    fname,
                    f"/H units must be an array of shape {units.shape} (one per entry), got {got_units!r}",
                )
            if not np.all(got_units == units):
                raise wio.InvalidContentError(
                    fname,
                    f"/H units {np.asarray(got_units).tolist()} differ from the SI entry units "
                    f"{units.tolist()}",
                )
            op = wio.read_json_attr(f, "operating_point")
            prov = wio.read_json_attr(f, "provenance")
        try:
            return cls(omega, H, outputs=outputs, inputs=inputs, operating_point=op, provenance=prov)
        except (TypeError, ValueError) as exc:
            raise wio.InvalidContentError(fname, f"invalid {KIND} data: {exc}") from exc

    # ---- display -----------------------------------------------------------------------
    def __repr__(self) -> str:
        lo, hi = self.band
        op = "" if self.operating_point is None else f", operating_point={self.operating_point!r}"
        method = self.provenance.get("method")
        m = f", method={method!r}" if method is not None else ""
        return (
            f"TransferMatrix(n_freq={self.n_freq}, band=[{lo / (2 * math.pi):.4g}, "
            f"{hi / (2 * math.pi):.4g}] Hz, outputs={self.outputs}, inputs={self.inputs}{op}{m})"
        )


def _same_grid(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(a, b))
