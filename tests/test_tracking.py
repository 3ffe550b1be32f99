"""MAC and mode tracking: one-to-one assignment through scrambled orders and crossings."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from whirlrom import reference
from whirlrom.coupling import CoupledSystem
from whirlrom.solvers import assign_modes, mac, track_modes


def test_mac_definition_and_invariance():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(5, 3)) + 1j * rng.normal(size=(5, 3))
    B = rng.normal(size=(5, 4)) + 1j * rng.normal(size=(5, 4))
    M = mac(A, B)
    assert M.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            a, b = A[:, i], B[:, j]
            ref = abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)
            assert M[i, j] == pytest.approx(ref, rel=3e-15, abs=0)  # round-off, observed 3.2e-16
    # invariant to complex scaling, 1 on itself, 0 for orthogonal vectors
    assert mac(A[:, 0], (2 - 3j) * A[:, 0])[0, 0] == pytest.approx(1.0, rel=4e-15, abs=0)  # obs. 4.4e-16
    assert mac(np.array([1.0, 0]), np.array([0, 1.0]))[0, 0] == 0.0
    assert mac(np.zeros(3), np.ones(3))[0, 0] == 0.0
    with pytest.raises(ValueError, match="same number of rows"):
        mac(np.ones(3), np.ones(4))


def _crossing_case(n_steps=41, seed=3):
    """Three modes with fixed, distinct shapes; modes 0 and 1 cross in frequency, mode 2
    crosses both. Returns the true eigenvalues (n_steps, 3), shapes (4, 3) and scrambled
    per-step arrays as LAPACK might return them (with the conjugates added)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_steps)
    f = np.stack([10.0 + 0 * t, 6.0 + 8.0 * t, 16.0 - 9.0 * t], axis=1)  # crossings inside
    zeta = np.stack([0.02 + 0 * t, 0.05 - 0.08 * t, 0.01 + 0.02 * t], axis=1)
    w = 2 * np.pi * f
    lam = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4)))
    shapes = Q[:, :3]
    eigs, vecs, perms = [], [], []
    for k in range(n_steps):
        e = np.concatenate([lam[k], lam[k].conj()])
        V = np.concatenate([shapes, shapes.conj()], axis=1) * rng.normal(size=6)  # any scaling
        p = rng.permutation(6)
        eigs.append(e[p])
        vecs.append(V[:, p])
        perms.append(p)
    return lam, shapes, eigs, vecs, perms


def test_track_modes_through_scrambled_crossings():
    lam, shapes, eigs, vecs, perms = _crossing_case()
    # the modes to follow: the Im > 0 members of step 0
    start = [int(np.flatnonzero(eigs[0] == lam[0, j])[0]) for j in range(3)]
    tr = track_modes(eigs, vecs, modes=start, weight=1.0)
    assert tr.eigenvalues.shape == (41, 3)
    assert np.array_equal(tr.eigenvalues, lam)  # exactly the same physical mode per column
    for k in range(41):
        # round-off: observed 6.7e-16
        assert mac(tr.shapes[k], shapes).diagonal() == pytest.approx(1.0, rel=5e-15, abs=0)
    # the example really needs tracking: sorting by frequency would swap modes
    srt = np.sort(lam.imag, axis=1)
    assert not np.allclose(srt, lam.imag)


def test_eigenvalue_only_tracking_with_predictor_handles_crossing():
    lam, _, eigs, _, _ = _crossing_case()
    start = [int(np.flatnonzero(eigs[0] == lam[0, j])[0]) for j in range(3)]
    tr = track_modes(eigs, None, modes=start, predict=True)
    assert np.array_equal(tr.eigenvalues, lam)


def test_exact_coincidence_resolved_by_mac():
    """At a step where two eigenvalues coincide exactly, only the shapes tell them apart."""
    s1, s2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    prev = np.array([10j, 12j])
    eigs = np.array([11j, 11j])
    order = assign_modes(prev, np.stack([s1, s2], 1), eigs, np.stack([s2, s1], 1), weight=1.0)
    assert list(order) == [1, 0]


def test_assign_modes_recovers_permutation_and_rectangular():
    rng = np.random.default_rng(5)
    e = rng.normal(size=7) + 1j * rng.uniform(1, 50, size=7)
    V = rng.normal(size=(7, 7))
    p = rng.permutation(7)
    order = assign_modes(e, V, e[p], V[:, p])
    assert np.array_equal(e[p][order], e)
    # more candidates than tracked modes
    order = assign_modes(e[:3], V[:, :3], e[p], V[:, p])
    assert np.array_equal(e[p][order], e[:3])
    with pytest.raises(ValueError, match="at least as many"):
        assign_modes(e, V, e[:3], V[:, :3])


def test_tracking_raw_lapack_output_of_a_coupled_sweep():
    """Whirl modes of a gyroscopic pylon followed through raw (unsorted) eig output: the
    tracked column keeps the label of the mode it started with at every rotor speed."""
    p = reference.pylon()
    oms = np.linspace(5.0, 170.0, 30)
    eigs, vecs, systems = [], [], []
    for om in oms:
        cs = CoupledSystem(p, None, reference.operating_point(om))
        lam, V = scipy.linalg.eig(cs.state_matrix)  # LAPACK order, no sorting
        eigs.append(lam)
        vecs.append(V[:2])
        systems.append(cs)
    start = [int(i) for i in np.flatnonzero(eigs[0].imag > 0)]
    tr = track_modes(eigs, vecs, modes=start)
    for k, cs in enumerate(systems):
        for j in range(2):
            i = int(np.argmin(np.abs(cs.eigenvalues - tr.eigenvalues[k, j])))
            assert cs.mode_labels[i] == systems[0].mode_labels[
                int(np.argmin(np.abs(systems[0].eigenvalues - tr.eigenvalues[0, j])))]
    # backward whirl frequency falls, forward whirl rises with rotor speed
    f = tr.frequency_hz
    b = int(np.argmin(f[-1]))
    assert np.all(np.diff(f[:, b]) < 0) and np.all(np.diff(f[:, 1 - b]) > 0)
