"""The critical mode of a map point: which coupled modes count, and what they are called.

A map point's damping is the least damping ratio of the modes that count:

* the structure-dominated modes, whose structural states ``q, q'`` hold at least
  :data:`MIN_PARTICIPATION` of the participation factors (the rule of
  :class:`whirlrom.coupling.CoupledSystem`);
* when the isolated hub model is stable, also every unstable mode, whatever its structural
  share. The share of a mode depends on the realisation of the hub model: with flap blades
  (60 Hz) on a soft pylon the strongly unstable backward whirl holds 0.98 of its participation
  in the structure with the exact linearisation but 0.46 with a fitted ROM, whose states
  carry the low-frequency coupling differently. An unstable coupled mode of a stable
  propeller is a coupled instability in any realisation, so counting it makes the map's
  boundary the coupled system's stability boundary for every method. When the hub model is
  unstable by itself, its own unstable modes would mask the structure, and only
  structure-dominated modes count.

Names follow :class:`~whirlrom.coupling.CoupledSystem`: its label rule, then the hub model's
mode namer (e.g. flap modes of the exact linearisation of flap blades). Only a mode that
counts for its instability alone can still be called ``'propeller'`` at that point; it is then
named as ``CoupledSystem`` names a structure-dominated mode (by the whirl sense of its hub
rotation on pylon structures, else by its dominant structural DOF), because ``'propeller'``
would call the whirl mode of a ROM map by another name than the exact map does.

:func:`critical_of_modes` applies the rules to any solver's :class:`~whirlrom.modes.Modes`
(pk, Floquet); the batched eigenproblems of :mod:`whirlrom.studies.maps.batched` apply the
same rules vectorised and name their modes with :func:`name_counted_modes`
(``docs/maps.md#which-modes-count``).
"""

from __future__ import annotations

import numpy as np

from ... import _eigen

__all__ = ["MIN_PARTICIPATION", "PROPELLER_LABEL", "counted_modes", "name_counted_modes", "critical_of_modes"]

#: Structural share of the participation above which a mode is structure-dominated
#: (CoupledSystem's rule).
MIN_PARTICIPATION = 0.5
#: CoupledSystem's name of a mode its structural states do not dominate.
PROPELLER_LABEL = "propeller"


def counted_modes(eigenvalues, share, *, hub_stable: bool, min_participation: float = MIN_PARTICIPATION):
    """Which modes count for a map point's damping (module notes).

    Parameters
    ----------
    eigenvalues : array_like, complex, shape (..., k)
        Eigenvalues, 1/s.
    share : array_like, shape (..., k)
        Structural share of each mode's participation (0..1).
    hub_stable : bool
        Whether the isolated hub model is stable (then unstable modes count whatever their
        share).
    min_participation : float
        Structural share from which a mode is structure-dominated.

    Returns
    -------
    ndarray of bool, shape (..., k)
    """
    lam = np.asarray(eigenvalues, complex)
    ok = np.asarray(share, float) >= min_participation
    if hub_stable:
        ok = ok | (lam.real > 0.0)
    return ok


def name_counted_modes(labels, eigenvalues, dof_weights, hub_rotation, dofs, *, whirl_labels: bool):
    """Names of counted modes: CoupledSystem's labels, with ``'propeller'`` (an unstable mode
    of low structural share) replaced by the name CoupledSystem gives a structure-dominated
    mode.

    Parameters
    ----------
    labels : sequence of str
        CoupledSystem's labels of the modes (k), after the hub model's mode namer.
    eigenvalues : array_like, complex, shape (k,)
        Eigenvalues, 1/s.
    dof_weights : array_like, shape (n_dofs, k)
        Weight of each structural DOF in each mode (participation of ``q_i`` and ``q_i'``);
        only their ratios within a column matter.
    hub_rotation : array_like, complex, shape (2, k)
        Hub ``(theta, psi)`` of each mode shape (the whirl sense).
    dofs : sequence of str
        Structural DOF names (``n_dofs``).
    whirl_labels : bool
        Name oscillatory modes by their whirl sense (the structure's ``whirl_labels``).

    Returns
    -------
    tuple of str
        The names (k).
    """
    from ...coupling.coupled_system import label_modes

    out = list(labels)
    idx = [i for i, lab in enumerate(out) if lab == PROPELLER_LABEL]
    if not idx:
        return tuple(out)
    lam = np.asarray(eigenvalues, complex)[idx]
    w = np.abs(np.asarray(dof_weights)[:, idx]).astype(float)
    w = w / np.maximum(w.sum(axis=0, keepdims=True), np.finfo(float).tiny)
    # the DOF weights as a participation matrix whose structural rows hold everything: the
    # label rule then takes its structure-dominated branch (whirl sense or dominant DOF)
    P = np.concatenate([w, np.zeros_like(w)], axis=0)
    names = label_modes(lam, P, tuple(dofs), np.asarray(hub_rotation, complex)[:, idx],
                        whirl_labels=whirl_labels)
    for i, name in zip(idx, names, strict=True):
        out[i] = name
    return tuple(out)


def critical_of_modes(modes, structure, *, hub_stable: bool = True,
                      min_participation: float = MIN_PARTICIPATION) -> tuple[float, complex, str]:
    """The map's per-point result from a solver's modes: the least damped counted mode.

    The one place where the modes of a per-point solver (pk, Floquet; any solver that returns
    :class:`~whirlrom.modes.Modes`) become a map point. ``Im lambda >= 0`` representatives
    of conjugate pairs are used, aperiodic modes included; the rules are those of the module
    notes. A solver that reports convergence per mode (``diagnostics['converged']``, pk) must
    have converged for every mode.

    Parameters
    ----------
    modes : Modes
        The solver's modes (``eigenvalues``, ``participation``, ``labels``, ``shapes``).
    structure : Structure
        The point's structure (``Phi``, ``dofs``, ``whirl_labels``), for the names.
    hub_stable : bool
        Whether the isolated propeller model is stable.
    min_participation : float
        Structural share from which a mode is structure-dominated.

    Returns
    -------
    damping : float
        Damping ratio ``-Re lambda / |lambda|`` of the critical mode (-1: aperiodic divergence).
    eigenvalue : complex
        Its eigenvalue, 1/s.
    mode : str
        Its name.

    Raises
    ------
    RuntimeError
        When a mode did not converge, or no mode counts.
    """
    converged = modes.diagnostics.get("converged")
    if converged is not None and not np.all(converged):
        bad = [lab for lab, c in zip(modes.labels, np.asarray(converged), strict=True) if not c]
        raise RuntimeError(f"{modes.method} did not converge for the modes {bad}")
    lam = np.asarray(modes.eigenvalues, complex)
    share = np.asarray(modes.participation, float)
    share = np.where(np.isnan(share), 1.0, share)  # a solver that cannot tell returns structural roots
    ok = counted_modes(lam, share, hub_stable=hub_stable, min_participation=min_participation)
    sel = np.flatnonzero((lam.imag >= 0) & ok & np.isfinite(lam))
    if sel.size == 0:
        raise RuntimeError(f"{modes.method} returned no structure-dominated mode")
    zeta = _eigen.damping_ratio(lam[sel])
    k = int(sel[int(np.argmin(zeta))])
    q = np.asarray(modes.shapes, complex)[:, [k]]
    Phi = np.asarray(structure.Phi, float)
    whirl = bool(getattr(structure, "whirl_labels", False))
    (name,) = name_counted_modes([modes.labels[k]], lam[[k]], np.abs(q) ** 2, Phi[4:6] @ q,
                                 tuple(structure.dofs), whirl_labels=whirl)
    return float(_eigen.damping_ratio(lam[k])), complex(lam[k]), name
