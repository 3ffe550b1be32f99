"""Parametric hub motions: ``X(t) = amplitude * direction * g(t; parameters)`` for shapes ``g``
from a small family, so that one compiled propeller simulation serves every pulse, sine or
ramp (the amplitude, direction, shape weights and parameters are inputs of the compiled code,
not constants in it). The same shapes drive the cyclic pitch ``(pitch_1c, pitch_1s) =
amplitude * pitch_direction * g(t)`` (rad): motions that move the pitch run on a second
compiled family with the pitch inputs (:data:`FAMILY_PITCH`), so that the hub-only family
stays the propeller's equations without them.

Shapes (``parameters`` in this order):

``gaussian`` ``(centre, width)``
    ``exp(-(t - centre)^2 / (2 width^2))``.
``one-minus-cosine`` ``(start, width)``
    ``(1 - cos(2 pi (t - start) / width)) / 2`` between ``start`` and ``start + width``, its
    ends smoothed by error functions of standard deviation ``width / 20`` (the motion must be
    analytic: the model differentiates it twice).
``sine`` ``(omega,)``
    ``sin(omega t)``, rad/s.
``ramp`` ``(tau,)``
    ``1 - exp(-(t / tau)^2)``: a smooth step to 1 over about ``tau``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import _validation as v
from ..labels import HUB_DOFS, PITCH_INPUTS, PROPELLER_INPUTS

__all__ = ["ShapedMotion", "MOTION_SHAPES", "shape_expression", "COS_EDGE_FRACTION", "FAMILY",
           "FAMILY_PITCH", "N_VALUES"]

COS_EDGE_FRACTION = 1.0 / 20.0
"""Standard deviation of the error-function edges of the 1-cos pulse, in units of its width."""

MOTION_SHAPES = {"gaussian": 2, "one-minus-cosine": 2, "sine": 1, "ramp": 1}
"""Shape names and their number of parameters."""

FAMILY = "shaped"
"""The one compiled-code family of every shape: a weighted sum of the shapes, the weights and
parameters being inputs, so that one compiled simulation per model serves pulses, sines and
ramps alike."""

FAMILY_PITCH = "shaped+pitch"
"""The compiled-code family of motions that move the cyclic pitch: the hub family's inputs
followed by the two pitch weights (:meth:`ShapedMotion.values`)."""

N_VALUES = 7 + sum(1 + n for n in MOTION_SHAPES.values())
"""Length of :meth:`ShapedMotion.values` of the hub family (:data:`FAMILY`); the pitch family
appends the 2 pitch weights."""


def shape_expression(shape: str, t, params):
    """The unit shape ``g(t; params)`` as a CasADi expression (or float).

    Parameters
    ----------
    shape : str
        One of :data:`MOTION_SHAPES`.
    t : casadi.SX, casadi.MX or float
        Time, s.
    params : sequence
        The shape's parameters (numbers or symbols), see the module notes.
    """
    if shape == "gaussian":
        centre, width = params[0], params[1]
        return ca.exp(-((t - centre) ** 2) / (2.0 * width**2))
    if shape == "one-minus-cosine":
        start, width = params[0], params[1]
        sig = COS_EDGE_FRACTION * width
        gate = 0.25 * (1.0 + ca.erf((t - start) / (math.sqrt(2.0) * sig))) * (
            1.0 + ca.erf((start + width - t) / (math.sqrt(2.0) * sig)))
        return 0.5 * (1.0 - ca.cos(2.0 * math.pi * (t - start) / width)) * gate
    if shape == "sine":
        return ca.sin(params[0] * t)
    if shape == "ramp":
        return 1.0 - ca.exp(-((t / params[0]) ** 2))
    raise ValueError(f"shape must be one of {tuple(MOTION_SHAPES)}, got {shape!r}")


@dataclass(frozen=True)
class ShapedMotion:
    """Hub motion ``X(t) = amplitude * direction * g(t; parameters)`` (module notes).

    Accepted by :meth:`whirlrom.model.PropellerModel.simulate` as ``hub_motion``; it is also a
    plain callable ``X(t)``.

    Parameters
    ----------
    shape : str
        One of :data:`MOTION_SHAPES`.
    parameters : tuple of float
        Shape parameters (s, or rad/s for the sine).
    amplitude : float
        Peak, m for translations and rad for rotations and the cyclic pitch (the sign is the
        direction's).
    dof : str, optional
        Input moved: a hub DOF (``direction`` is then its unit vector) or a cyclic-pitch input
        ``pitch_1c``, ``pitch_1s`` (``pitch_direction`` is then its unit vector, the hub at
        rest).
    direction : tuple of 6 float, optional
        Weights of ``x .. psi`` (instead of ``dof``).
    pitch_direction : tuple of 2 float, optional
        Weights of ``pitch_1c, pitch_1s`` (with ``direction``; default zero: no pitch).
    """

    shape: str
    parameters: tuple[float, ...]
    amplitude: float
    dof: str | None = None
    direction: tuple[float, ...] | None = None
    pitch_direction: tuple[float, ...] | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        v.choice("shape", self.shape, tuple(MOTION_SHAPES))
        params = tuple(float(v.real_scalar(f"parameters[{k}]", p)) for k, p in enumerate(self.parameters))
        if len(params) != MOTION_SHAPES[self.shape]:
            raise ValueError(f"parameters: shape {self.shape!r} takes {MOTION_SHAPES[self.shape]} "
                             f"parameters, got {len(params)}")
        set_(self, "parameters", params)
        set_(self, "amplitude", v.real_scalar("amplitude", self.amplitude))
        if (self.dof is None) == (self.direction is None):
            raise ValueError("give exactly one of dof= (an input label) and direction= (6 weights)")
        if self.dof is not None and self.pitch_direction is not None:
            raise ValueError("pitch_direction= goes with direction=, not with dof=")
        d, c = np.zeros(6), np.zeros(len(PITCH_INPUTS))
        if self.dof is not None:
            dof = v.choice("dof", self.dof, PROPELLER_INPUTS)
            if dof in PITCH_INPUTS:
                c[PITCH_INPUTS.index(dof)] = 1.0
            else:
                d[HUB_DOFS.index(dof)] = 1.0
        else:
            d = v.real_array("direction", self.direction, shape=(6,))
            if self.pitch_direction is not None:
                c = v.real_array("pitch_direction", self.pitch_direction, shape=(len(PITCH_INPUTS),))
        set_(self, "direction", tuple(float(x) for x in d))
        set_(self, "pitch_direction", tuple(float(x) for x in c))

    @property
    def moves_pitch(self) -> bool:
        """Whether the motion moves the cyclic pitch (a nonzero ``pitch_direction``)."""
        return any(x != 0.0 for x in self.pitch_direction)

    @property
    def family(self) -> str:
        """The compiled-code family: one for every shape (:data:`FAMILY`), another for the
        motions that move the cyclic pitch (:data:`FAMILY_PITCH`)."""
        return FAMILY_PITCH if self.moves_pitch else FAMILY

    def values(self) -> np.ndarray:
        """Numeric inputs of the compiled simulation (:meth:`n_values` of its family): direction
        (6), amplitude, then per shape of :data:`MOTION_SHAPES` a weight and its parameters
        (weight 1 for this motion's shape, 0 with harmless parameters for the others); in the
        pitch family the 2 pitch weights follow."""
        out = [*self.direction, self.amplitude]
        for shape, n in MOTION_SHAPES.items():
            if shape == self.shape:
                out += [1.0, *self.parameters]
            else:
                out += [0.0] + [1.0] * n  # unused: finite everywhere, weighted out exactly
        if self.moves_pitch:
            out += list(self.pitch_direction)
        return np.array(out)

    @staticmethod
    def n_values(family: str | None = None) -> int:
        """Length of :meth:`values` (the same for every shape).

        Parameters
        ----------
        family : str, optional
            :data:`FAMILY_PITCH` for the pitch family; anything else (a shape name, the hub
            family, None): the hub family's :data:`N_VALUES`.
        """
        return N_VALUES + len(PITCH_INPUTS) if family == FAMILY_PITCH else N_VALUES

    @staticmethod
    def _unit_shape(t, q):
        g = 0.0
        k = 7
        for name, n in MOTION_SHAPES.items():
            g = g + q[k] * shape_expression(name, t, [q[k + 1 + j] for j in range(n)])
            k += 1 + n
        return g

    @staticmethod
    def symbolic_pitch(t, q):
        """``(pitch_1c, pitch_1s)`` (2 expressions) for the symbol vector ``q`` of the pitch
        family (:meth:`values` layout): ``A c sum_shape w_shape g_shape(t)``.

        Parameters
        ----------
        t : casadi.SX
            Time symbol.
        q : casadi.SX
            Symbols of :meth:`values`, length ``n_values(FAMILY_PITCH)``.
        """
        g = ShapedMotion._unit_shape(t, q)
        return q[6] * g * q[N_VALUES:N_VALUES + len(PITCH_INPUTS)]

    @staticmethod
    def symbolic_inputs(shape, t, q):
        """``(X, X', X'')`` (18 expressions) for the symbol vector ``q`` (:meth:`values`
        layout): ``A d sum_shape w_shape g_shape(t)`` and its derivatives.

        A weight of 0 adds an exact zero, so the value of one shape is bitwise the value of
        that shape alone.

        Parameters
        ----------
        shape : str or None
            Ignored: the expression covers every shape.
        t : casadi.SX
            Time symbol.
        q : casadi.SX
            Symbols of :meth:`values`, length :data:`N_VALUES`.
        """
        g = ShapedMotion._unit_shape(t, q)
        gd = ca.jacobian(g, t)
        gdd = ca.jacobian(gd, t)
        d, a = q[:6], q[6]
        return ca.vertcat(a * g * d, a * gd * d, a * gdd * d)

    def __call__(self, t):
        """``X(t)``: the 6 hub DOFs (m, rad) for a time symbol or number ``t``.

        Parameters
        ----------
        t : casadi.SX or float
            Time, s.
        """
        g = shape_expression(self.shape, t, self.parameters)
        return [self.amplitude * di * g for di in self.direction]

    def pitch(self, t):
        """``(pitch_1c(t), pitch_1s(t))``, rad, for a time symbol or number ``t`` (the ``pitch=``
        function of :meth:`whirlrom.model.PropellerModel.simulate`).

        Parameters
        ----------
        t : casadi.SX or float
            Time, s.
        """
        g = shape_expression(self.shape, t, self.parameters)
        return [self.amplitude * ci * g for ci in self.pitch_direction]
