"""Structures: the 2-DOF pylon (``docs/conventions.md#pylon-model-and-gyroscopic-sign``) and general
modal models."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from whirlrom import reference
from whirlrom.labels import HUB_DOFS
from whirlrom.structure import ModalStructure, Pylon2DOF, Structure, equivalent_viscous_damping
from whirlrom.warnings import AssumptionWarning


def _pylon(**kw):
    base = dict(pivot_distance=0.8, inertia_pitch=40.0, inertia_yaw=30.0, stiffness_pitch=2.5e4,
                stiffness_yaw=1.8e4, damping_pitch=3.0, damping_yaw=4.0, polar_inertia=2.0)
    base.update(kw)
    return Pylon2DOF(**base)


def test_pylon_hub_kinematics_follow_design_convention():
    # docs/conventions.md#pylon-model-and-gyroscopic-sign: y = a psi, z = -a theta, hub rotations
    # equal pylon rotations
    p = _pylon()
    a = p.pivot_distance
    theta, psi = 0.013, -0.021
    X = dict(zip(HUB_DOFS, p.Phi @ np.array([theta, psi]), strict=True))
    assert X == pytest.approx({"x": 0.0, "y": a * psi, "z": -a * theta, "phi": 0.0,
                               "theta": theta, "psi": psi}, abs=0, rel=1e-15)
    assert p.dofs == ("theta", "psi") and p.n_dofs == 2
    assert isinstance(p, Structure)


def test_pylon_matrices():
    p = _pylon()
    assert np.array_equal(p.M, np.diag([40.0, 30.0]))
    assert np.array_equal(p.K, np.diag([2.5e4, 1.8e4]))
    om = 123.0
    assert np.array_equal(p.D(om), np.array([[3.0, 2.0 * om], [-2.0 * om, 4.0]]))
    assert np.array_equal(p.D(), np.diag([3.0, 4.0]))


def test_gyroscopic_matrix_from_angular_momentum():
    """Independent path: the moment the spinning rotor exerts on the pylon is -dH/dt with
    H = J_p Omega (R e_x) for the finite rotation R of rotation vector (0, theta, psi); the
    structure's G q' on the left-hand side must equal dH/dt projected on (y, z)."""
    jp, om = 2.0, 150.0
    p = _pylon(polar_inertia=jp)

    def q(t):  # an arbitrary small motion
        return np.array([1e-4 * math.sin(3.0 * t + 0.2), 1e-4 * math.cos(5.0 * t)])

    def spin_axis(t):
        return Rotation.from_rotvec([0.0, *q(t)]).apply([1.0, 0.0, 0.0])

    t, h = 0.37, 1e-6
    dHdt = jp * om * (spin_axis(t + h) - spin_axis(t - h)) / (2 * h)
    qdot = (q(t + h) - q(t - h)) / (2 * h)
    # pylon: I q'' + G q' + K q = rotor moment = -dH/dt (about y, z)
    # O(h^2) differencing, its round-off and O(q^2) finite-rotation terms: observed 1.0e-8
    # relative to |G q'|; 1e-7
    assert p.G(om) @ qdot == pytest.approx(dHdt[1:], rel=1e-7, abs=1e-12)
    # skew: no energy from the gyroscopic term
    assert p.G(om) == pytest.approx(-p.G(om).T, abs=0)


def test_from_frequencies_gives_uncoupled_frequencies_and_damping():
    p = Pylon2DOF.from_frequencies(0.8, 40.0, 35.0, 4.0, 5.0, damping_ratio=0.02, polar_inertia=1.5)
    # round-off: observed 1.1e-16
    assert p.natural_frequencies() == pytest.approx([2 * math.pi * 4.0, 2 * math.pi * 5.0], rel=2e-15, abs=0)
    # SDOF pitch: I s^2 + c s + K = 0 -> zeta = c / (2 sqrt(K I))
    for c, k, i in ((p.damping_pitch, p.stiffness_pitch, 40.0), (p.damping_yaw, p.stiffness_yaw, 35.0)):
        lam = np.roots([i, c, k])
        assert -lam[0].real / abs(lam[0]) == pytest.approx(0.02, rel=1e-14, abs=0)  # observed 1.2e-15
    assert p.polar_inertia == 1.5


def test_reference_pylon_matches_design_table():
    # docs/conventions.md#reference-case: a = 0.8 m, I = 40 kg m^2, K = 40 (2 pi 4)^2, J_p = 2 kg m^2
    p = reference.pylon()
    assert p.pivot_distance == 0.8
    assert p.inertia_pitch == p.inertia_yaw == 40.0
    assert p.stiffness_pitch == pytest.approx(40.0 * (2 * math.pi * 4.0) ** 2, rel=1e-15, abs=0)
    assert p.polar_inertia == 2.0
    pm = reference.pylon("rigid-mass")
    assert pm.polar_inertia == 0.0
    assert pm.inertia_pitch == pytest.approx(40.0 - (4.8 * 0.64 + 0.99), rel=1e-15, abs=0)  # observed 0


@pytest.mark.parametrize("name, value, exc", [
    ("inertia_pitch", 0.0, ValueError), ("inertia_yaw", -1.0, ValueError),
    ("stiffness_pitch", -1.0, ValueError), ("damping_yaw", -0.1, ValueError),
    ("polar_inertia", -2.0, ValueError), ("structural_damping", -0.01, ValueError),
    ("pivot_distance", float("nan"), ValueError), ("inertia_pitch", "40", TypeError),
])
def test_pylon_validation(name, value, exc):
    with pytest.raises(exc, match=name):
        _pylon(**{name: value})


def test_pylon_replace_and_to_modal():
    p = _pylon()
    q = p.replace(polar_inertia=0.0)
    assert q.polar_inertia == 0.0 and p.polar_inertia == 2.0
    m = p.to_modal()
    for om in (0.0, 77.0):
        assert np.array_equal(m.D(om), p.D(om))
    assert np.array_equal(m.Phi, p.Phi) and m.dofs == p.dofs


def _modal_args(n=3, seed=1):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    M = A @ A.T + n * np.eye(n)
    B = rng.normal(size=(n, n))
    K = B @ B.T
    D = 0.01 * K
    Phi = rng.normal(size=(6, n))
    return M, D, K, Phi


def test_modal_structure_basic():
    M, D, K, Phi = _modal_args()
    gyro = np.array([[0, 1.0, 0], [-1.0, 0, 0.5], [0, -0.5, 0]])
    s = ModalStructure(M, D, K, Phi, gyro=gyro, dofs=("a", "b", "c"), structural_damping=0.02)
    assert s.n_dofs == 3 and s.dofs == ("a", "b", "c")
    assert np.array_equal(s.D(10.0), D + 10.0 * gyro)
    assert np.array_equal(s.D(), D)
    assert s.structural_damping == 0.02
    assert isinstance(s, Structure)
    assert not s.M.flags.writeable
    s2 = s.replace(structural_damping=0.0)
    assert s2.structural_damping == 0.0 and np.array_equal(s2.M, s.M)
    with pytest.raises(TypeError, match="unknown"):
        s.replace(mass=M)
    assert ModalStructure(M, D, K, Phi).dofs == ("q1", "q2", "q3")


def test_modal_structure_validation():
    M, D, K, Phi = _modal_args()
    with pytest.raises(ValueError, match="D must have shape"):
        ModalStructure(M, D[:2], K, Phi)
    with pytest.raises(ValueError, match="K must have shape"):
        ModalStructure(M, D, K[:, :2], Phi)
    with pytest.raises(ValueError, match="Phi_hub must have shape"):
        ModalStructure(M, D, K, Phi[:5])
    Ma = M.copy()
    Ma[0, 1] += 1e-3
    with pytest.raises(ValueError, match="M must be symmetric"):
        ModalStructure(Ma, D, K, Phi)
    with pytest.raises(ValueError, match="M must be positive definite"):
        ModalStructure(np.diag([1.0, 0.0, 1.0]), D, K, Phi)
    with pytest.raises(ValueError, match="K must be positive semi-definite"):
        ModalStructure(M, D, K - 10 * np.eye(3) * np.abs(K).max(), Phi)
    Kn = K.copy()
    Kn[0, 2] += 1.0
    with pytest.raises(ValueError, match="K must be symmetric"):
        ModalStructure(M, D, Kn, Phi)
    Dn = D.copy()
    Dn[1, 1] = np.inf
    with pytest.raises(ValueError, match="non-finite"):
        ModalStructure(M, Dn, K, Phi)
    with pytest.raises(ValueError, match="dofs"):
        ModalStructure(M, D, K, Phi, dofs=("a", "a", "b"))
    with pytest.raises(ValueError, match="gyro"):
        ModalStructure(M, D, K, Phi, gyro=np.eye(2))
    with pytest.warns(AssumptionWarning, match="skew"):
        ModalStructure(M, D, K, Phi, gyro=np.eye(3))
    with pytest.raises(ValueError, match="structural_damping"):
        ModalStructure(M, D, K, Phi, structural_damping=-0.1)
    # a rigid-body mode (zero stiffness) is legal
    ModalStructure(np.eye(2), np.zeros((2, 2)), np.diag([0.0, 4.0]), np.zeros((6, 2)))


def test_equivalent_viscous_damping_gives_g_over_two_in_every_mode():
    """D_eq from hysteretic g: each in-vacuo mode gets zeta = g / 2 (damping c_r = g w_r,
    hysteretic g w_r^2 = viscous w c_r at w = w_r). Checked by the quadratic eigenproblem."""
    M, _, K, _ = _modal_args(n=4, seed=3)
    g = 0.04
    Deq = equivalent_viscous_damping(M, K, g)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, Deq)]])
    lam = np.linalg.eigvals(A)
    zeta = -lam.real / np.abs(lam)
    # the modes of M, K diagonalise D_eq exactly, so zeta = g/2 to round-off (observed 5.9e-16
    # and an asymmetry of 6.7e-17 of the largest entry)
    assert zeta == pytest.approx(np.full(2 * n, g / 2), abs=5e-15)
    assert Deq == pytest.approx(Deq.T, abs=1e-15 * np.abs(Deq).max())
