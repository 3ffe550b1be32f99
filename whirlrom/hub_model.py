"""Linear hub models: the one labelled state-space type every propeller representation shares.

The exact linearised propeller (multi-blade transformed), a fitted ROM, the Houbolt-Reed
derivatives and any model a user brings are all written as

    x' = A x + B0 u + B1 u' + B2 u''
    y  = C x + D0 u + D1 u' + D2 u''

with named inputs ``u`` and named outputs ``y``. For a propeller the inputs are (a subset of)
the hub DOFs ``x .. psi`` and the outputs the hub loads ``Fx .. Mz``, but any distinct
labels are allowed: a control input such as ``pitch_1c`` (no derivative terms) or an extra
output signal. Coupling with a structure decides by label what connects: hub-DOF inputs are
driven by the structure and hub-load outputs load it; every other input and output passes
through (:func:`whirlrom.coupling.connect_hub`). The transfer matrix is

    H(s) = C (s I - A)^-1 (B0 + s B1 + s^2 B2) + D0 + s D1 + s^2 D2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _validation as v
from .labels import HUB_DOFS, HUB_LOADS, label_indices

__all__ = ["HubStateSpace", "ControlStateSpace", "label_names"]

# Relative size of a pole's real part counted as unstable: 1e-9 of the spectral radius is far
# below any physical damping (Wagner lag poles sit at |Re| ~ 10..1000 1/s).
_STABILITY_TOL = 1e-9


def label_names(name: str, value, size: int | None = None) -> tuple[str, ...]:
    """``value`` as a tuple of distinct non-empty strings (signal or state names).

    Parameters
    ----------
    name : str
        Parameter name used in error messages.
    value : sequence of str
        The labels.
    size : int, optional
        Required number of labels.

    Raises
    ------
    TypeError
        ``value`` is a string or not a sequence of strings.
    ValueError
        Empty or repeated labels, or not ``size`` of them.
    """
    if isinstance(value, str):
        raise TypeError(f"{name} must be a sequence of labels, got the string {value!r}; write ({value!r},)")
    try:
        labels = tuple(value)
    except TypeError as exc:
        raise TypeError(f"{name} must be a sequence of str labels, got {value!r}") from exc
    bad = [lab for lab in labels if not isinstance(lab, str) or not lab]
    if bad:
        raise ValueError(f"{name} must be non-empty strings, got {bad!r} in {labels!r}")
    if len(set(labels)) != len(labels):
        dup = sorted({lab for lab in labels if labels.count(lab) > 1})
        raise ValueError(f"{name} must be distinct, got {labels} (repeated: {dup})")
    if size is not None and len(labels) != size:
        raise ValueError(f"{name} must name all {size} entries, got {len(labels)} names {labels}")
    return labels


@dataclass(frozen=True, eq=False)
class HubStateSpace(v.FrozenPickle):
    """Real linear model with named signals and input-derivative terms (module notes).

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix, 1/s.
    B : array_like, shape (3, n, m)
        Input matrices ``B0, B1, B2`` of ``u``, ``u'`` and ``u''``.
    C : array_like, shape (p, n)
        Output matrix.
    D : array_like, shape (3, p, m)
        Feed-through matrices ``D0, D1, D2`` of ``u``, ``u'`` and ``u''`` (for hub loads:
        stiffness-, damping- and mass-like).
    inputs : sequence of str
        Distinct non-empty labels of the ``m`` inputs (default the six hub DOFs
        ``x, y, z, phi, theta, psi``).
    outputs : sequence of str
        Distinct non-empty labels of the ``p`` outputs (default the six hub loads
        ``Fx, Fy, Fz, Mx, My, Mz``).
    states : sequence of str, optional
        Distinct names of the ``n`` states; ``x0, x1, ...`` when omitted.
    mode_namer : object, optional
        Names propeller-dominated coupled modes from their state content: an object with
        ``name_modes(labels, eigenvalues, participation, shapes, state_names, offset)``
        returning the new labels (see :attr:`whirlrom.coupling.CoupledSystem.mode_labels`).
        None: no renaming.

    Notes
    -----
    Immutable: the matrices are private read-only copies. ``==`` is identity.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...] = HUB_DOFS
    outputs: tuple[str, ...] = HUB_LOADS
    states: tuple[str, ...] = field(default=())
    mode_namer: object | None = field(default=None, repr=False)

    def __post_init__(self):
        A = v.real_array("A", self.A)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise ValueError(f"A must be square (n, n), got shape {A.shape}")
        n = A.shape[0]
        inputs = label_names("inputs", self.inputs)
        outputs = label_names("outputs", self.outputs)
        m, p = len(inputs), len(outputs)
        B = v.real_array("B", self.B)
        if B.shape != (3, n, m):
            raise ValueError(f"B must have shape (3, n={n}, m={m}), got {B.shape}")
        C = v.real_array("C", self.C)
        if C.shape != (p, n):
            raise ValueError(f"C must have shape (p={p}, n={n}), got {C.shape}")
        D = v.real_array("D", self.D)
        if D.shape != (3, p, m):
            raise ValueError(f"D must have shape (3, p={p}, m={m}), got {D.shape}")
        states = (label_names("states", self.states, n) if len(tuple(self.states))
                  else tuple(f"x{i}" for i in range(n)))
        namer = self.mode_namer
        if namer is not None and not callable(getattr(namer, "name_modes", None)):
            raise TypeError(f"mode_namer must be None or have a name_modes(...) method, got "
                            f"{type(namer).__name__}")
        set_ = object.__setattr__
        set_(self, "A", v.frozen_array(A))
        set_(self, "B", v.frozen_array(B))
        set_(self, "C", v.frozen_array(C))
        set_(self, "D", v.frozen_array(D))
        set_(self, "inputs", inputs)
        set_(self, "outputs", outputs)
        set_(self, "states", states)

    # ---- sizes --------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        """Number of states ``n``."""
        return self.A.shape[0]

    @property
    def shape(self) -> tuple[int, int]:
        """``(p, m)``: number of outputs and inputs."""
        return len(self.outputs), len(self.inputs)

    # ---- poles and frequency response ------------------------------------------------------
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``, 1/s, read-only (sorted by imaginary then real part, for
        display only: identify modes by their shapes, not by this order)."""
        if self.n_states == 0:
            return v.frozen_array(np.zeros(0, complex), complex, copy=False)
        lam = np.linalg.eigvals(self.A)
        return v.frozen_array(lam[np.lexsort((lam.real, lam.imag))], complex, copy=False)

    @property
    def is_stable(self) -> bool:
        """Whether every pole has ``Re lambda < 1e-9 max(1, |lambda|_max)`` (a state-free model is)."""
        p = self.poles()
        if p.size == 0:
            return True
        return bool(np.all(p.real < _STABILITY_TOL * max(1.0, float(np.max(np.abs(p))))))

    def transfer_s(self, s) -> np.ndarray:
        """Transfer matrix at complex points ``s``.

        Parameters
        ----------
        s : complex or array_like of complex, shape (n_s,)
            Laplace variable, 1/s; finite.

        Returns
        -------
        ndarray of complex, shape (n_s, p, m)
            ``H[k, i, j] = d y_i / d u_j`` at ``s[k]``.
        """
        s = np.atleast_1d(np.asarray(s))
        if s.ndim != 1 or not np.issubdtype(s.dtype, np.number):
            raise ValueError(f"s must be a 1-D array of complex points (1/s), got shape {s.shape} "
                             f"and dtype {s.dtype}")
        s = s.astype(complex)
        if not np.all(np.isfinite(s)):
            raise ValueError("s contains non-finite values (NaN or inf)")
        s_ = s[:, None, None]
        H = self.D[0] + s_ * self.D[1] + s_**2 * self.D[2]
        if self.n_states:
            H = H + _dynamic_part(self.A, self.B, self.C, s)
        return H

    def transfer(self, omega) -> np.ndarray:
        """Frequency response at angular frequencies ``omega`` (``s = i omega``).

        Parameters
        ----------
        omega : float or array_like of float, shape (n_freq,)
            Angular frequencies, rad/s: real, finite, 1-D.

        Returns
        -------
        ndarray of complex, shape (n_freq, p, m)
            ``H[k, i, j] = d y_i / d u_j`` at ``i omega[k]``.
        """
        omega = v.omega_array("omega", omega)
        return self.transfer_s(1j * omega)

    # ---- derived models ---------------------------------------------------------------------
    def hub_state_space(self) -> HubStateSpace:
        """The model itself (the coupling interface every hub model provides)."""
        return self

    def select(self, inputs: Sequence[str] | None = None,
               outputs: Sequence[str] | None = None) -> HubStateSpace:
        """Sub-model with the given input and output labels (in the order given).

        Parameters
        ----------
        inputs : sequence of str, optional
            Input labels to keep, e.g. ``("y", "z", "theta", "psi")``; None keeps all.
        outputs : sequence of str, optional
            Output labels to keep, e.g. ``("Fy", "Fz", "My", "Mz")``; None keeps all.

        Returns
        -------
        HubStateSpace
            Same states, ``A`` and mode namer; ``B``, ``C`` and ``D`` restricted to the chosen
            channels (a plain HubStateSpace also for subclasses: their metadata describe the
            full model).
        """
        ii = label_indices(self.inputs, inputs if inputs is not None else self.inputs, name="inputs")
        oo = label_indices(self.outputs, outputs if outputs is not None else self.outputs, name="outputs")
        return HubStateSpace(
            self.A,
            self.B[:, :, ii],
            self.C[oo],
            self.D[:, oo][:, :, ii],
            inputs=tuple(self.inputs[i] for i in ii),
            outputs=tuple(self.outputs[i] for i in oo),
            states=self.states,
            mode_namer=self.mode_namer,
        )

    def proper_part(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The same transfer as a proper state space plus a polynomial in ``s``.

        With ``s (sI - A)^-1 = I + A (sI - A)^-1`` the input-derivative terms fold into

            H(s) = C (sI - A)^-1 Bp + Dp + s D1p + s^2 D2,
            Bp = B0 + A B1 + A^2 B2,  Dp = D0 + C B1 + C A B2,  D1p = D1 + C B2.

        Returns
        -------
        tuple of ndarray
            ``(A, Bp, C, Dp, D1p, D2)`` with shapes (n, n), (n, m), (p, n), (p, m), (p, m), (p, m).
        """
        A, (B0, B1, B2), C, (D0, D1, D2) = self.A, self.B, self.C, self.D
        Bp = B0 + A @ B1 + A @ (A @ B2)
        Dp = D0 + C @ B1 + C @ (A @ B2)
        D1p = D1 + C @ B2
        return np.array(A), Bp, np.array(C), Dp, D1p, np.array(D2)

    def to_control(self) -> ControlStateSpace:
        """The model for python-control (0.10): proper part as a ``control.StateSpace``.

        Returns
        -------
        ControlStateSpace
            ``sys, D1, D2 = model.to_control()`` with ``H(s) = sys(s) + D1 s + D2 s^2``:
            ``sys`` is the proper part of :meth:`proper_part` with the model's input, output
            and state names; ``D1``, ``D2`` (p, m) act on the input's first and second
            derivatives (for hub loads: damping- and mass-like).

        Notes
        -----
        The improper terms cannot live in a proper ``StateSpace``; they act on the hub velocity
        and acceleration, which a structural model provides. To close the loop with a
        structure ``M q'' + (D + G(Omega)) q' + K q = Phi^T F`` (hub motion ``X = Phi q``;
        ``Phi_in`` = rows of ``Phi`` for the model's inputs, ``Phi_out`` = rows of the DOFs
        conjugate to its outputs, x<->Fx, ..., psi<->Mz), move the polynomial terms into the
        structure,

            (M - Phi_out^T D2 Phi_in) q'' + (D + G - Phi_out^T D1 Phi_in) q' + K q = Phi_out^T y,

        write it as a state space with input ``y`` (the loads) and output ``X = Phi_in q``, and
        connect ``y = sys X`` by positive feedback: ``control.feedback(structure_sys, sys,
        sign=+1)``. :class:`whirlrom.coupling.CoupledSystem` assembles the same equations
        directly (tests/test_rom.py checks that both give the same eigenvalues). States of
        ``sys`` differ from the model's by ``B1 u + B2 u' + A B2 u`` when ``B1, B2 != 0``.
        """
        import control

        A, Bp, C, Dp, D1p, D2 = self.proper_part()
        sys = control.ss(A, Bp, C, Dp, inputs=list(self.inputs), outputs=list(self.outputs),
                         states=list(self.states) or None)
        return ControlStateSpace(sys=sys, D1=D1p, D2=D2)


@dataclass(frozen=True, eq=False)
class ControlStateSpace:
    """A :class:`HubStateSpace` for python-control: proper ``control.StateSpace`` plus ``D1, D2``.

    Unpacks as ``sys, D1, D2 = model.to_control()``.

    Parameters
    ----------
    sys : control.StateSpace
        Proper part with named inputs and outputs (see :meth:`HubStateSpace.proper_part`).
    D1 : array_like, shape (p, m)
        Outputs per unit first derivative of the inputs.
    D2 : array_like, shape (p, m)
        Outputs per unit second derivative of the inputs.
    """

    sys: object
    D1: np.ndarray
    D2: np.ndarray

    def __post_init__(self):
        p, m = self.sys.noutputs, self.sys.ninputs
        object.__setattr__(self, "D1", v.frozen_array(v.real_array("D1", self.D1, shape=(p, m))))
        object.__setattr__(self, "D2", v.frozen_array(v.real_array("D2", self.D2, shape=(p, m))))

    def __iter__(self):
        return iter((self.sys, self.D1, self.D2))

    @property
    def inputs(self) -> tuple[str, ...]:
        """Input labels of :attr:`sys`."""
        return tuple(self.sys.input_labels)

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output labels of :attr:`sys`."""
        return tuple(self.sys.output_labels)

    def transfer(self, omega) -> np.ndarray:
        """``H[n_freq, p, m]`` at ``omega`` through python-control's own evaluation.

        An independent path to :meth:`HubStateSpace.transfer` (python-control's frequency
        response of the proper part plus ``D1 s + D2 s^2``), used to check it.

        Parameters
        ----------
        omega : float or array_like of float, shape (n_freq,)
            Angular frequencies, rad/s.
        """
        import control

        omega = v.omega_array("omega", omega)
        resp = control.frequency_response(self.sys, omega)
        G = np.asarray(resp.complex).reshape(self.D1.shape + (omega.size,))
        s = (1j * omega)[:, None, None]
        return np.moveaxis(G, -1, 0) + s * self.D1 + s**2 * self.D2


def _dynamic_part(A: np.ndarray, B: np.ndarray, C: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``C (s I - A)^-1 (B0 + s B1 + s^2 B2)`` for every ``s``, vectorised over frequency.

    Uses the eigendecomposition of ``A`` when its eigenvector matrix is well conditioned
    (cost O(n p m) per frequency); falls back to batched LU solves otherwise.
    """
    n = A.shape[0]
    lam, V = np.linalg.eig(A)
    s_ = s[:, None, None]
    # cond(V) up to 1e6 keeps the modal route accurate to ~1e-10 relative in double precision
    if np.linalg.cond(V) < 1e6:
        Bm = np.linalg.solve(V, B.transpose(1, 0, 2).reshape(n, -1)).reshape(n, 3, -1)
        CG = (C @ V)[None, :, :] / (s[:, None] - lam[None, :])[:, None, :]  # (n_s, p, n)
        out = CG @ Bm[:, 0, :]
        if np.any(B[1]):
            out = out + s_ * (CG @ Bm[:, 1, :])
        if np.any(B[2]):
            out = out + s_**2 * (CG @ Bm[:, 2, :])
        return out
    rhs = B[0] + s_ * B[1] + s_**2 * B[2]
    return C @ np.linalg.solve(s_ * np.eye(n) - A, rhs.astype(complex))
