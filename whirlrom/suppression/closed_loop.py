"""Closing a feedback loop ``u = K(s) y`` around a labelled plant, and the closed-loop modes.

The plant is a python-control ``StateSpace`` with named signals, typically
:meth:`whirlrom.coupling.CoupledSystem.to_control` (inputs ``Q_<dof>`` and the hub model's
pass-through inputs such as ``pitch_1c``, ``pitch_1s``; outputs the structural DOFs and the
hub motion)::

    x' = A x + B_w w + B_u u,    z = C x + D_w w + D_u u,

``u`` the plant inputs named like the controller's outputs, ``w`` the others, ``y`` the rows
of ``z`` named like the controller's inputs. With the controller
``x_c' = A_c x_c + B_c y``, ``u = C_c x_c + D_c y`` the algebraic loop is solved exactly,
``u = E (D_c C_y x + C_c x_c + D_c D_yw w)``, ``E = (I - D_c D_yu)^-1``, and the closed loop
is the state space in ``(x, x_c)`` from ``w`` to ``(z, u)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from .._eigen import EigenvalueMeasures
from ..hub_model import HubStateSpace
from .controller import _check_proper

__all__ = ["ClosedLoop", "close_loop"]


@dataclass(frozen=True, eq=False)
class ClosedLoop(v.FrozenPickle, EigenvalueMeasures):
    """A plant with a feedback controller: matrices, labels and eigenvalues (read-only).

    Parameters
    ----------
    A : ndarray, shape (N, N)
        Closed-loop state matrix of ``(x, x_c)``, 1/s.
    B : ndarray, shape (N, n_w)
        Per unit external input ``w``.
    C : ndarray, shape (n_z + n_u, N)
        Plant outputs ``z``, then the commanded inputs ``u``.
    D : ndarray, shape (n_z + n_u, n_w)
        Feed-through.
    inputs : tuple of str
        External inputs ``w`` (the plant's inputs the controller does not drive).
    outputs : tuple of str
        The plant's outputs, then the controller's outputs (the commanded inputs).
    states : tuple of str
        Plant state names, then ``ctrl.<state>``.
    eigenvalues : ndarray, complex, shape (N,)
        Eigenvalues of ``A``, 1/s (no particular order).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    eigenvalues: np.ndarray

    def __post_init__(self):
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))
        object.__setattr__(self, "eigenvalues", v.frozen_array(self.eigenvalues, complex))
        for name in ("inputs", "outputs", "states"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    @property
    def is_stable(self) -> bool:
        """Whether every eigenvalue has a negative real part."""
        return bool(np.all(self.eigenvalues.real < 0.0))

    @property
    def spectral_abscissa(self) -> float:
        """Largest real part of the eigenvalues, 1/s."""
        return float(np.max(self.eigenvalues.real)) if self.eigenvalues.size else -math.inf

    def band(self, f_max_hz: float = 10.0) -> np.ndarray:
        """Eigenvalues with damped frequency below ``f_max_hz`` (``Im >= 0`` of each pair), 1/s.

        Parameters
        ----------
        f_max_hz : float
            Upper end of the band, Hz (the whirl band: 10 Hz).
        """
        f_max_hz = v.real_scalar("f_max_hz", f_max_hz, low=0.0, low_open=True)
        lam = self.eigenvalues
        keep = (lam.imag >= 0) & (np.abs(lam.imag) < 2.0 * math.pi * f_max_hz)
        return v.frozen_array(lam[keep], complex, copy=False)

    def min_damping_ratio(self, f_max_hz: float = 10.0) -> float:
        """Smallest damping ratio ``-Re / |lambda|`` of the modes in the band (real ones included).

        Parameters
        ----------
        f_max_hz : float
            Upper end of the band, Hz.
        """
        lam = self.band(f_max_hz)
        if lam.size == 0:
            return math.inf
        return float(np.min(-lam.real / np.abs(lam)))

    def to_control(self):
        """The closed loop as a python-control ``StateSpace`` with the labels above."""
        import control

        return control.ss(np.array(self.A), np.array(self.B), np.array(self.C), np.array(self.D),
                          inputs=list(self.inputs), outputs=list(self.outputs), states=list(self.states))


def _plant_matrices(plant):
    for attr in ("A", "B", "C", "D", "input_labels", "output_labels"):
        if not hasattr(plant, attr):
            raise TypeError(f"plant must be a python-control StateSpace with named signals (e.g. "
                            f"CoupledSystem.to_control()), got {type(plant).__name__}")
    states = getattr(plant, "state_labels", None) or [f"x{i}" for i in range(np.asarray(plant.A).shape[0])]
    return (np.asarray(plant.A, float), np.asarray(plant.B, float), np.asarray(plant.C, float),
            np.asarray(plant.D, float), tuple(plant.input_labels), tuple(plant.output_labels), tuple(states))


def close_loop(plant, controller: HubStateSpace) -> ClosedLoop:
    """Close ``u = K(s) y`` around ``plant`` (module notes).

    Parameters
    ----------
    plant : control.StateSpace or CoupledSystem
        Plant with named inputs and outputs; a :class:`~whirlrom.coupling.CoupledSystem` is
        converted with its ``to_control()``.
    controller : HubStateSpace
        Proper controller whose inputs are plant outputs and whose outputs are plant inputs.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    ValueError
        A controller label that the plant lacks, or a singular algebraic loop.
    """
    if hasattr(plant, "to_control") and not hasattr(plant, "input_labels"):
        plant = plant.to_control()
    K = _check_proper(controller)
    A, B, C, D, ins, outs, states = _plant_matrices(plant)
    bad_y = [lab for lab in K.inputs if lab not in outs]
    bad_u = [lab for lab in K.outputs if lab not in ins]
    if bad_y or bad_u:
        raise ValueError(f"controller labels not in the plant: inputs {bad_y} (plant outputs {outs}), "
                         f"outputs {bad_u} (plant inputs {ins})")
    iu = [ins.index(lab) for lab in K.outputs]
    iw = [j for j in range(len(ins)) if j not in iu]
    iy = [outs.index(lab) for lab in K.inputs]
    Bu, Bw = B[:, iu], B[:, iw]
    Cy, Dyu, Dyw = C[iy], D[np.ix_(iy, iu)], D[np.ix_(iy, iw)]
    Ac, Bc, Cc, Dc = np.asarray(K.A), np.asarray(K.B[0]), np.asarray(K.C), np.asarray(K.D[0])
    nu = len(iu)
    loop = np.eye(nu) - Dc @ Dyu
    if np.linalg.cond(loop) > 1e12:
        raise ValueError("the algebraic loop I - D_c D_yu is singular (ill-posed feedback)")
    E = np.linalg.inv(loop)
    # u = Ux x + Uc x_c + Uw w
    Ux, Uc, Uw = E @ Dc @ Cy, E @ Cc, E @ Dc @ Dyw
    # y = Cy x + Dyu u + Dyw w
    Yx, Yc, Yw = Cy + Dyu @ Ux, Dyu @ Uc, Dyw + Dyu @ Uw
    Acl = np.block([[A + Bu @ Ux, Bu @ Uc], [Bc @ Yx, Ac + Bc @ Yc]])
    Bcl = np.vstack([Bw + Bu @ Uw, Bc @ Yw])
    Ccl = np.vstack([np.hstack([C + D[:, iu] @ Ux, D[:, iu] @ Uc]), np.hstack([Ux, Uc])])
    Dcl = np.vstack([D[:, iw] + D[:, iu] @ Uw, Uw])
    lam = np.linalg.eigvals(Acl) if Acl.size else np.zeros(0, complex)
    return ClosedLoop(
        A=Acl, B=Bcl, C=Ccl, D=Dcl, inputs=tuple(ins[j] for j in iw), outputs=outs + tuple(K.outputs),
        states=states + tuple(f"ctrl.{s}" for s in K.states), eigenvalues=lam,
    )
