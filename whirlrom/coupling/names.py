"""Names of propeller-dominated coupled modes from their multi-blade state content.

Coupled modes labelled ``'propeller'`` by :func:`~whirlrom.coupling.coupled_system.label_modes`
are renamed when most of their participation lies in the flap states:

- ``'collective flap'``: ``beta_0`` (and its rate) dominate;
- ``'regressive flap'`` / ``'progressive flap'``: the cyclic flap ``(beta_1c, beta_1s)`` whirls
  against / with the rotor. A cyclic mode whose blades share a phase pattern
  ``beta_k = cos(w_beta t + e 2 pi k / N)`` has the fixed-frame frequency ``w_beta - e Omega``
  and a tip-path plane turning backward for ``e = +1`` (the low-frequency, regressive mode when
  ``w_beta > Omega``) and forward for ``e = -1`` (the progressive mode at ``w_beta + Omega``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["name_flap_modes", "FlapModeNamer", "mode_namer_for"]


def name_flap_modes(labels, eigenvalues, P, shapes, state_names, offset: int) -> tuple[str, ...]:
    """Rename ``'propeller'`` modes dominated by flap states.

    Parameters
    ----------
    labels : sequence of str
        Current mode labels (k).
    eigenvalues : ndarray, complex, shape (k,)
        Eigenvalues of the modes, 1/s.
    P : ndarray, shape (N_states, k)
        Normalised participation factors of the coupled states in each mode.
    shapes : ndarray, complex, shape (N_states, k)
        Coupled mode shapes (right eigenvectors) in the same state order.
    state_names : sequence of str
        Names of the propeller states (multi-blade), which start at row ``offset``.
    offset : int
        Row of the first propeller state in ``P`` and ``shapes``.
    """
    from .coupled_system import whirl_ratio

    names = list(state_names)
    rows = {name: offset + i for i, name in enumerate(names)}
    if "beta_1c" not in rows and "beta_0" not in rows:
        return tuple(labels)
    cyc = [rows[n] for n in ("beta_1c", "beta_1s", "beta_dot_1c", "beta_dot_1s") if n in rows]
    col = [rows[n] for n in ("beta_0", "beta_dot_0") if n in rows]
    out = list(labels)
    lam = np.asarray(eigenvalues, complex)
    for j, lab in enumerate(labels):
        if lab != "propeller":
            continue
        s_cyc = float(P[cyc, j].sum()) if cyc else 0.0
        s_col = float(P[col, j].sum()) if col else 0.0
        if max(s_cyc, s_col) < 0.5 or lam[j].imag == 0:
            continue
        if s_col >= s_cyc:
            out[j] = "collective flap"
        else:
            ratio = whirl_ratio(shapes[rows["beta_1c"], j], shapes[rows["beta_1s"], j], lam[j])
            out[j] = "progressive flap" if float(ratio) > 0 else "regressive flap"
    return tuple(out)


class FlapModeNamer:
    """Mode namer of multi-blade flap states (the hook of :attr:`CoupledSystem.mode_labels`).

    ``name_modes`` is :func:`name_flap_modes`: ``'propeller'`` modes dominated by the
    ``beta_*`` states become collective, regressive or progressive flap modes.
    """

    def name_modes(self, labels, eigenvalues, participation, shapes, state_names, offset: int):
        """Rename flap-dominated ``'propeller'`` modes (see :func:`name_flap_modes`).

        Parameters
        ----------
        labels : sequence of str
            Current mode labels (k).
        eigenvalues : ndarray, complex, shape (k,)
            Eigenvalues, 1/s.
        participation : ndarray, shape (N_states, k)
            Normalised participation factors of the coupled states in each mode.
        shapes : ndarray, complex, shape (N_states, k)
            Right eigenvectors in the same state order.
        state_names : sequence of str
            Names of the hub model's states, which start at row ``offset``.
        offset : int
            Row of the first hub-model state.
        """
        return name_flap_modes(labels, eigenvalues, participation, shapes, state_names, offset)

    def __repr__(self) -> str:
        return "FlapModeNamer()"


def mode_namer_for(propeller, state_names):
    """The mode namer of a propeller's linear model.

    The blade object names its modes when it has a ``name_modes`` method (the contract of
    :attr:`whirlrom.coupling.CoupledSystem.mode_labels`); otherwise multi-blade flap states
    (names starting with ``beta_``) get a :class:`FlapModeNamer`, and other models none.

    Parameters
    ----------
    propeller : Propeller or None
        Propeller whose ``blade`` may name the modes.
    state_names : sequence of str
        Multi-blade state names of the linear model.

    Returns
    -------
    object or None
        An object with ``name_modes(...)``, or None.
    """
    blade = getattr(propeller, "blade", None)
    if callable(getattr(blade, "name_modes", None)):
        return blade
    if any(str(n).startswith("beta_") for n in state_names):
        return FlapModeNamer()
    return None
