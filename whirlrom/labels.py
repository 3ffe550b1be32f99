"""Names and units of the hub degrees of freedom and hub loads, and their symmetry rules.

The hub frame is non-rotating and right-handed: ``x`` forward along the spin axis
(thrust positive along +x), ``y`` starboard, ``z`` down (``docs/conventions.md#hub-frame-and-rotation``
and ``docs/conventions.md#labels``). Besides names and units this module owns what follows from the
labels alone: the +90 deg rotation about the spin axis (:data:`ROTATION_90`), the entries
that vanish by axial symmetry (:func:`vanishes_by_symmetry`) and the per-entry error scale
built on that rule (:func:`entry_scales`), shared by identification and fitting.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

HUB_DOFS: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi")
"""Hub motion labels: translations (m), then small rotations (rad) about x, y, z."""

HUB_LOADS: tuple[str, ...] = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
"""Labels of the loads the propeller exerts on the hub: forces (N), moments (N m)."""

IN_PLANE_DOFS: tuple[str, ...] = ("y", "z", "theta", "psi")
"""The cyclic (in-plane) hub DOFs: translations and rotations normal to the spin axis."""

IN_PLANE_LOADS: tuple[str, ...] = ("Fy", "Fz", "My", "Mz")
"""The cyclic (in-plane) hub loads."""

COLLECTIVE_DOFS: tuple[str, ...] = ("x", "phi")
"""Hub DOFs along and about the spin axis (seen alike by every blade)."""

COLLECTIVE_LOADS: tuple[str, ...] = ("Fx", "Mx")
"""Hub loads along and about the spin axis (thrust and torque)."""

PITCH_INPUTS: tuple[str, ...] = ("pitch_1c", "pitch_1s")
"""Cyclic blade-pitch inputs of the propeller (rad): blade ``k`` at azimuth ``psi_k`` pitches by
``pitch_1c cos psi_k + pitch_1s sin psi_k`` (swashplate cyclic pitch in the hub frame;
``docs/cyclic_pitch.md``). Like the in-plane hub DOFs they excite only the cyclic loads."""

PROPELLER_INPUTS: tuple[str, ...] = HUB_DOFS + PITCH_INPUTS
"""Every input of the propeller model: the hub DOFs, then the cyclic-pitch inputs."""

DOF_UNITS: dict[str, str] = {"x": "m", "y": "m", "z": "m", "phi": "rad", "theta": "rad", "psi": "rad"}
LOAD_UNITS: dict[str, str] = {"Fx": "N", "Fy": "N", "Fz": "N", "Mx": "N m", "My": "N m", "Mz": "N m"}
INPUT_UNITS: dict[str, str] = {**DOF_UNITS, "pitch_1c": "rad", "pitch_1s": "rad"}
"""Units of every propeller input (:data:`PROPELLER_INPUTS`)."""

# Rotation of the hub frame by +90 deg about the spin axis maps y -> z, z -> -y and
# theta -> psi, psi -> -theta; used to mirror identified columns (axisymmetric rotor). The
# cyclic pitch pattern c1 cos(psi) + c2 sin(psi) rotated by +90 deg is c1 sin(psi) - c2 cos(psi):
# pitch_1c -> pitch_1s, pitch_1s -> -pitch_1c (the pair transforms like (y, z)).
ROTATION_90: dict[str, tuple[str, int]] = {
    "x": ("x", 1),
    "y": ("z", 1),
    "z": ("y", -1),
    "phi": ("phi", 1),
    "theta": ("psi", 1),
    "psi": ("theta", -1),
    "pitch_1c": ("pitch_1s", 1),
    "pitch_1s": ("pitch_1c", -1),
    "Fx": ("Fx", 1),
    "Fy": ("Fz", 1),
    "Fz": ("Fy", -1),
    "Mx": ("Mx", 1),
    "My": ("Mz", 1),
    "Mz": ("My", -1),
}


def entry_unit(output: str, inp: str) -> str:
    """Unit of the transfer entry ``d output / d input`` (e.g. ``'N/m'``, ``'N m/rad'``)."""
    return f"{_unit(output)}/{_unit(inp)}"


def _unit(label: str) -> str:
    if label in INPUT_UNITS:
        return INPUT_UNITS[label]
    if label in LOAD_UNITS:
        return LOAD_UNITS[label]
    return "1"


def label_indices(labels: Sequence[str], wanted: Iterable[str], *, name: str) -> list[int]:
    """Positions of ``wanted`` labels in ``labels``; ValueError naming ``name`` if absent."""
    labels = tuple(labels)
    out = []
    for w in wanted:
        if w not in labels:
            raise ValueError(f"{name}: label {w!r} not available; valid labels are {labels}")
        out.append(labels.index(w))
    return out


def vanishes_by_symmetry(load: str, dof: str) -> bool:
    """True if the transfer entry ``d load / d dof`` is zero at linear order by axial symmetry.

    For N >= 3 isotropic blades the collective multi-blade coordinates decouple from the
    cyclic ones: the collective loads (Fx, Mx) do not respond to cyclic hub motion
    (y, z, theta, psi) or cyclic pitch (pitch_1c, pitch_1s) and the cyclic loads
    (Fy, Fz, My, Mz) not to collective motion (x, phi).

    Parameters
    ----------
    load : str
        Hub load label (one of :data:`HUB_LOADS`).
    dof : str
        Input label (one of :data:`PROPELLER_INPUTS`: a hub DOF or a cyclic-pitch input).

    Returns
    -------
    bool
    """
    return (load in COLLECTIVE_LOADS) != (dof in COLLECTIVE_DOFS)


def entry_scales(H: np.ndarray, inputs, floor: float = 0.0) -> np.ndarray:
    """Per-entry normalisation of spectrum errors, shape (6, n_in).

    An entry is judged against its own largest magnitude over the band (the accuracy measure
    of ``docs/verification.md#accuracy-measure``). Entries that vanish by axial symmetry
    (:func:`vanishes_by_symmetry`) carry only round-off and higher-order terms; they are
    judged against the largest entry of the same kind (force or moment rows) in their column.

    Parameters
    ----------
    H : ndarray, shape (n_freq, 6, n_in)
        Spectra with rows ``HUB_LOADS``.
    inputs : sequence of str
        Column DOF labels.
    floor : float
        No scale below ``floor`` times that same-kind column reference (0: none). A check
        whose absolute noise does not shrink with the entry (round-off of subtracted trim
        loads) sets it, so that a negligible entry is not read as a large relative error.

    Returns
    -------
    ndarray, shape (6, n_in)
        Positive scales (1 where a whole group is zero).
    """
    peak = np.abs(H).max(axis=0)  # (6, n_in)
    scale = peak.copy()
    for j, dof in enumerate(inputs):
        for g in (range(0, 3), range(3, 6)):
            live = [i for i in g if not vanishes_by_symmetry(HUB_LOADS[i], dof)]
            top = max((peak[i, j] for i in live), default=0.0)
            for i in g:
                if vanishes_by_symmetry(HUB_LOADS[i], dof):
                    scale[i, j] = top
                else:
                    scale[i, j] = max(scale[i, j], floor * top)
    return np.where(scale > 0, scale, 1.0)
