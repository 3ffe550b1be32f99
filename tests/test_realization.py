"""Gilbert realisation: state space vs pole-residue sum (two independent evaluation paths)."""

from __future__ import annotations

import numpy as np
import pytest

from whirlrom.hub_model import HubStateSpace
from whirlrom.rational import RationalModel, realize, to_hub_state_space, vector_fit


def rank_deficient_model(seed=0):
    """3x3 real model whose residues have ranks 1, 2 (real poles) and 1, 3 (complex pairs)."""
    rng = np.random.default_rng(seed)

    def low_rank(r, cplx):
        U = rng.standard_normal((3, r)) + (1j * rng.standard_normal((3, r)) if cplx else 0)
        V = rng.standard_normal((r, 3)) + (1j * rng.standard_normal((r, 3)) if cplx else 0)
        return U @ V

    real = np.array([-0.7, -4.0])
    upper = np.array([-0.1 + 2.0j, 0.05 + 6.0j])  # one unstable pair: no stability assumed
    poles = np.array([real[0], real[1], upper[0], upper[0].conj(), upper[1], upper[1].conj()])
    R1, R2 = low_rank(1, False), low_rank(2, False)
    C1, C3 = low_rank(1, True), low_rank(3, True)
    residues = np.stack([R1, R2, C1, C1.conj(), C3, C3.conj()]).astype(complex)
    poly = np.stack([rng.standard_normal((3, 3)), 0.1 * rng.standard_normal((3, 3)),
                     0.01 * rng.standard_normal((3, 3))])
    ranks = 1 + 2 + 2 * 1 + 2 * 3
    return poles, residues, poly, ranks


def pole_residue_sum(s, poles, residues, poly):
    out = sum(R[None] / (s[:, None, None] - a) for a, R in zip(poles, residues, strict=True))
    return out + sum(Dq[None] * s[:, None, None] ** q for q, Dq in enumerate(poly))


def test_realize_is_minimal_and_exact():
    poles, residues, poly, ranks = rank_deficient_model()
    ss = realize(poles, residues, poly)
    assert isinstance(ss, HubStateSpace)
    assert ss.n_states == ranks  # sum of residue ranks, x2 for complex pairs
    assert np.isrealobj(ss.A) and np.isrealobj(ss.B) and np.isrealobj(ss.C)
    assert np.all(ss.B[1:] == 0)  # driven by the input alone
    assert ss.inputs == ("u0", "u1", "u2") and ss.outputs == ("y0", "y1", "y2")
    s = np.concatenate([1j * np.linspace(0.0, 10.0, 101), 0.5 + 1j * np.linspace(-3, 3, 13)])
    ref = pole_residue_sum(s, poles, residues, poly)
    # modal resolvent of the real block form (HubStateSpace.transfer_s) vs the partial-fraction
    # sum: round-off only, observed 1.8e-14
    assert np.max(np.abs(ss.transfer_s(s) - ref)) < 1e-13 * np.max(np.abs(ref))
    # eigenvalues of A are the poles, each repeated by the rank of its residue (block
    # diagonal: observed 8.9e-16)
    expected = np.repeat(poles, [1, 2, 1, 1, 3, 3])
    lam = np.sort_complex(np.linalg.eigvals(ss.A))
    assert np.max(np.abs(lam - np.sort_complex(expected))) < 1e-14


def test_realize_pole_order_and_padding():
    poles, residues, poly, ranks = rank_deficient_model(1)
    perm = np.random.default_rng(3).permutation(poles.size)
    ss = realize(poles[perm], residues[perm], poly[:1])  # any order; only D0 given
    assert ss.n_states == ranks and ss.D.shape == (3, 3, 3)
    assert np.all(ss.D[1:] == 0)
    s = 1j * np.linspace(0.1, 5.0, 17)
    ref = pole_residue_sum(s, poles, residues, poly[:1])
    # round-off of the modal resolvent (eigenvectors of the permuted block form): observed
    # 3.9e-15 (4.4e-16 with the LU solve of 0.1)
    assert np.max(np.abs(ss.transfer_s(s) - ref)) < 2e-14 * np.max(np.abs(ref))


def test_rank_tol_truncates_small_singular_values():
    rng = np.random.default_rng(2)
    u, v = rng.standard_normal((2, 1)), rng.standard_normal((1, 2))
    R = u @ v + 1e-10 * rng.standard_normal((2, 2))  # numerically rank one
    poles = np.array([-1.0 + 0j])
    assert realize(poles, R[None], rank_tol=1e-8).n_states == 1
    assert realize(poles, R[None], rank_tol=1e-12).n_states == 2


def test_vector_fit_to_hub_state_space():
    """A fitted ROM as a HubStateSpace: its transfer equals the fit's own evaluation."""
    poles, residues, poly, ranks = rank_deficient_model(4)
    s = 1j * np.linspace(0.1, 10.0, 300)
    F = pole_residue_sum(s, poles, residues, poly)
    fit = vector_fit(s, F, poles.size, polynomial_order=2)
    assert isinstance(fit, RationalModel)
    hub = to_hub_state_space(fit, inputs=("y", "z", "theta"), outputs=("Fy", "Fz", "My"))
    assert isinstance(hub, HubStateSpace)
    # the fitted residues carry round-off (~1e-12) in their null directions; rank_tol=1e-8 drops it
    assert hub.n_states == ranks
    assert np.all(hub.B[1:] == 0) and np.allclose(hub.D, fit.polynomial, rtol=0, atol=0)
    omega = np.linspace(0.05, 12.0, 211)
    H_ss = hub.transfer(omega)
    H_fit = fit.evaluate(1j * omega)
    # round-off (and the truncated null directions): observed 2.9e-14; 3e-13
    assert np.max(np.abs(H_ss - H_fit)) < 3e-13 * np.max(np.abs(H_fit))
    assert hub.inputs == ("y", "z", "theta") and hub.outputs == ("Fy", "Fz", "My")


def test_to_hub_state_space_checks_labels_and_type():
    poles, residues, poly, _ = rank_deficient_model()
    ss = realize(poles, residues, poly)
    with pytest.raises(ValueError, match="3 inputs"):
        to_hub_state_space(ss, inputs=("y", "z"), outputs=("Fy", "Fz", "My"))
    with pytest.raises(TypeError, match="rational fit"):
        to_hub_state_space(np.eye(3), inputs=("y",), outputs=("Fy",))
    hub = to_hub_state_space(ss, inputs=("y", "z", "theta"), outputs=("Fy", "Fz", "My"))
    assert hub.n_states == ss.n_states


@pytest.mark.parametrize(
    ("poles", "residues", "match"),
    [
        (np.array([-1 + 2j]), np.ones((1, 1, 1), complex), "conjugation"),
        (np.array([-1 + 2j, -1 - 2j]), np.array([[[1 + 1j]], [[1 + 1j]]]), "not conjugate"),
        (np.array([-1.0 + 0j]), np.array([[[1 + 1j]]]), "not real"),
        (np.array([-1.0 + 0j]), np.ones((2, 1, 1)), "n_poles=1"),
        (np.array([np.nan + 0j]), np.ones((1, 1, 1)), "finite"),
    ],
)
def test_realize_rejects_non_real_systems(poles, residues, match):
    with pytest.raises(ValueError, match=match):
        realize(poles, residues)
