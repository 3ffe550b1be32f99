"""Feedback controllers as labelled state spaces: construction, peak gain and the JSON file.

A controller ``u = K(s) y`` is a proper :class:`~whirlrom.hub_model.HubStateSpace`::

    x_c' = A x_c + B y,    u = C x_c + D y

(``B[1], B[2], D[1], D[2]`` zero), inputs the measured signals ``y`` (e.g. the pylon angles
``theta``, ``psi``, rad) and outputs the commanded propeller inputs ``u`` (the cyclic pitch
``pitch_1c``, ``pitch_1s``, rad), added to the plant's inputs of the same names.

JSON layout (``save_controller`` / ``load_controller``): an object with ``"A"`` (n, n),
``"B"`` (n, n_y), ``"C"`` (n_u, n), ``"D"`` (n_u, n_y) as nested lists, ``"inputs"``,
``"outputs"``, ``"states"`` (label lists), and ``"kind": "Controller"``,
``"schema_version"`` (:data:`SCHEMA_VERSION`), ``"units"`` (per input and output) and
``"convention"`` (a sentence) for the reader.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

from .. import _validation as v
from ..hub_model import HubStateSpace
from ..io.files import write_text
from ..labels import INPUT_UNITS, PITCH_INPUTS

__all__ = [
    "CONTROLLER_INPUTS", "CONTROLLER_OUTPUTS", "KIND", "SCHEMA_VERSION",
    "controller_state_space", "peak_gain", "save_controller", "load_controller",
]

CONTROLLER_INPUTS: tuple[str, ...] = ("theta", "psi")
"""Default measured signals: the pylon pitch and yaw angles, rad."""

CONTROLLER_OUTPUTS: tuple[str, ...] = PITCH_INPUTS
"""Default commanded inputs: the cyclic pitch ``pitch_1c``, ``pitch_1s``, rad."""

KIND = "Controller"
"""``"kind"`` of controller files."""

SCHEMA_VERSION = 1
"""Newest controller-file layout (module notes)."""

CONVENTION = ("u = K(s) y: x' = A x + B y, u = C x + D y; y the measured inputs, u the outputs, "
              "added to the plant's inputs of the same names")


def controller_state_space(A, B, C, D, *, inputs: Sequence[str] = CONTROLLER_INPUTS,
                           outputs: Sequence[str] = CONTROLLER_OUTPUTS,
                           states: Sequence[str] = ()) -> HubStateSpace:
    """A proper controller ``x' = A x + B y, u = C x + D y`` as a labelled state space.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix, 1/s.
    B : array_like, shape (n, n_y)
        Input matrix (per unit measured signal).
    C : array_like, shape (n_u, n)
        Output matrix.
    D : array_like, shape (n_u, n_y)
        Feed-through, rad/rad for angle measurements and pitch commands.
    inputs : sequence of str
        Labels of the measured signals ``y`` (default ``theta, psi``).
    outputs : sequence of str
        Labels of the commanded inputs ``u`` (default ``pitch_1c, pitch_1s``).
    states : sequence of str, optional
        State names (default ``x0, x1, ...``).

    Returns
    -------
    HubStateSpace
        With ``B[1], B[2], D[1], D[2]`` zero.
    """
    A = v.real_array("A", A)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square (n, n), got shape {A.shape}")
    n = A.shape[0]
    ny, nu = len(tuple(inputs)), len(tuple(outputs))
    B = v.real_array("B", B).reshape(n, -1) if n else np.zeros((0, ny))
    if B.shape != (n, ny):
        raise ValueError(f"B must have shape (n={n}, n_y={ny}), got {B.shape}")
    C = v.real_array("C", C).reshape(-1, n) if n else np.zeros((nu, 0))
    if C.shape != (nu, n):
        raise ValueError(f"C must have shape (n_u={nu}, n={n}), got {C.shape}")
    D = v.real_array("D", D)
    if D.shape != (nu, ny):
        raise ValueError(f"D must have shape (n_u={nu}, n_y={ny}), got {D.shape}")
    B3 = np.zeros((3, n, ny))
    D3 = np.zeros((3, nu, ny))
    B3[0], D3[0] = B, D
    return HubStateSpace(A, B3, C, D3, inputs=tuple(inputs), outputs=tuple(outputs), states=tuple(states))


def _check_proper(controller) -> HubStateSpace:
    if not isinstance(controller, HubStateSpace):
        raise TypeError(f"controller must be a whirlrom.HubStateSpace, got {type(controller).__name__}")
    if np.any(controller.B[1:]) or np.any(controller.D[1:]):
        raise ValueError("controller must be proper: B[1], B[2], D[1], D[2] must be zero")
    return controller


def peak_gain(controller: HubStateSpace, f_max_hz: float = 20.0, *,
              n_freq: int = 2001) -> tuple[float, float]:
    """Largest singular value of ``K(i omega)`` over ``0 .. f_max_hz`` and where it occurs.

    The maximum over a uniform grid is refined by a bounded scalar search between the grid
    neighbours of the largest sample (a peak narrower than the grid spacing is found if its
    shoulder shows on the grid).

    Parameters
    ----------
    controller : HubStateSpace
        Proper controller.
    f_max_hz : float
        Upper end of the band, Hz (> 0).
    n_freq : int
        Samples of the grid (>= 3).

    Returns
    -------
    (float, float)
        ``(sigma_max, f_hz)``: the peak gain (output units per input unit, e.g. rad/rad) and
        its frequency, Hz.
    """
    K = _check_proper(controller)
    f_max_hz = v.real_scalar("f_max_hz", f_max_hz, low=0.0, low_open=True)
    n_freq = v.integer("n_freq", n_freq, low=3)
    f = np.linspace(0.0, f_max_hz, n_freq)
    sig = np.linalg.svd(K.transfer(2 * math.pi * f), compute_uv=False)[:, 0]
    k = int(np.argmax(sig))
    lo, hi = f[max(k - 1, 0)], f[min(k + 1, n_freq - 1)]

    def neg(fh):
        return -float(np.linalg.svd(K.transfer([2 * math.pi * fh])[0], compute_uv=False)[0])

    res = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-6 * f_max_hz})
    if -res.fun > sig[k]:
        return float(-res.fun), float(res.x)
    return float(sig[k]), float(f[k])


def save_controller(path, controller: HubStateSpace) -> None:
    """Write a controller as JSON (layout in the module notes), atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Output file (conventionally ``controller.json``).
    controller : HubStateSpace
        Proper controller.
    """
    K = _check_proper(controller)
    data = {
        "kind": KIND,
        "schema_version": SCHEMA_VERSION,
        "convention": CONVENTION,
        "A": np.asarray(K.A).tolist(),
        "B": np.asarray(K.B[0]).tolist(),
        "C": np.asarray(K.C).tolist(),
        "D": np.asarray(K.D[0]).tolist(),
        "inputs": list(K.inputs),
        "outputs": list(K.outputs),
        "states": list(K.states),
        "units": {lab: INPUT_UNITS.get(lab, "rad") for lab in K.inputs + K.outputs},
    }
    write_text(path, json.dumps(data, indent=1))


def load_controller(path) -> HubStateSpace:
    """Read a controller written by :func:`save_controller` (or any JSON with that layout).

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.

    Returns
    -------
    HubStateSpace

    Raises
    ------
    ValueError
        A key is missing, the shapes do not match, or the file is of another kind or a newer
        schema version.
    """
    path = Path(os.fspath(path))
    data = json.loads(path.read_text())
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a controller file holds a JSON object, got {type(data).__name__}")
    missing = [k for k in ("A", "B", "C", "D", "inputs", "outputs") if k not in data]
    if missing:
        raise ValueError(f"{path}: controller file lacks the keys {missing}")
    if data.get("kind", KIND) != KIND:
        raise ValueError(f"{path}: kind {data['kind']!r} is not {KIND!r}")
    if int(data.get("schema_version", SCHEMA_VERSION)) > SCHEMA_VERSION:
        raise ValueError(f"{path}: schema_version {data['schema_version']} is newer than {SCHEMA_VERSION}")
    n = len(data["A"])
    ny, nu = len(data["inputs"]), len(data["outputs"])
    A = np.array(data["A"], float).reshape(n, n)
    B = np.array(data["B"], float).reshape(n, ny)
    C = np.array(data["C"], float).reshape(nu, n)
    D = np.array(data["D"], float).reshape(nu, ny)
    return controller_state_space(A, B, C, D, inputs=data["inputs"], outputs=data["outputs"],
                                  states=data.get("states", ()))
