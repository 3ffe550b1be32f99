"""One mode identity across methods: the structural share that names modes does not depend on
how a method represents the propeller, and every method names the same mode alike.

The share (``whirlrom.coupling.mode_names``) is checked against independent paths: its
closed forms (1 without aerodynamics; the sum rule ``2 tr(M M_eff^-1)``), its invariance
under a change of the hub model's state basis, and its value from the pk/g matrices and from
cFRF residues against the state space.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections import Counter

import numpy as np
import pytest

import whirlrom
from whirlrom import reference
from whirlrom.coupling import CoupledSystem
from whirlrom.coupling.mode_names import VISIBLE_MIN, is_propeller_label
from whirlrom.hub_model import HubStateSpace
from whirlrom.studies.sweep import SweepContext, solve_point


def four_blade_flap_case():
    """The reference flap propeller with 4 blades on a pylon of the same total inertia."""
    prop = dataclasses.replace(reference.propeller("flap"), n_blades=4)
    carried = prop.blades_mass * reference.PIVOT_DISTANCE**2 + prop.polar_inertia / 2
    inertia = reference.PYLON_INERTIA - carried
    pylon = reference.pylon("flap").replace(inertia_pitch=inertia, inertia_yaw=inertia)
    return reference.case("flap").replace(propeller=prop, structure=pylon, name="4-blade flap")


def _mixed_basis(hub: HubStateSpace, seed: int = 1) -> HubStateSpace:
    """The same transfer function in another state basis (a seeded, non-orthogonal T)."""
    rng = np.random.default_rng(seed)
    T = np.eye(hub.n_states) + rng.standard_normal((hub.n_states, hub.n_states))
    Ti = np.linalg.inv(T)
    return HubStateSpace(T @ hub.A @ Ti, np.stack([T @ b for b in hub.B]), hub.C @ Ti, hub.D,
                         inputs=hub.inputs, outputs=hub.outputs, mode_namer=hub.mode_namer)


def _match(a, b):
    """Indices into ``b`` of the eigenvalues nearest to each of ``a``, and the relative gaps."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    j = np.argmin(np.abs(a[:, None] - b[None, :]), axis=1)
    return j, np.abs(a - b[j]) / np.abs(a)


@pytest.fixture(scope="module")
def flap_lin():
    op = reference.operating_point(80.0)
    return whirlrom.PropellerModel(reference.propeller("flap")).linearize(op), op


def test_share_does_not_depend_on_the_state_basis(flap_lin):
    """The failure of the participation factors that named the 4-blade case's backward whirl
    'regressive flap' with a ROM: in another state basis of the same hub model they change
    (0.99 -> 0.1 here), the share does not."""
    lin, op = flap_lin
    st = reference.pylon("flap")
    plain = CoupledSystem(st, lin, op)
    mixed = CoupledSystem(st, _mixed_basis(lin), op)
    j, gap = _match(plain.eigenvalues, mixed.eigenvalues)
    assert gap.max() < 1e-8  # observed 3e-11: the same coupled system
    whirl = [plain.mode_labels.index(lab) for lab in ("backward whirl", "forward whirl")]
    # the old, realisation-dependent measure moves a lot
    assert np.max(np.abs(plain.participation[whirl] - mixed.participation[j[whirl]])) > 0.3
    seen = np.abs(plain.structural_share) >= VISIBLE_MIN
    # observed 2e-10 (the transform has condition number ~1e2)
    assert np.max(np.abs(plain.structural_share[seen] - mixed.structural_share[j[seen]])) < 1e-7
    assert [mixed.mode_labels[k] for k in j[seen]] == [lab for lab, s in zip(plain.mode_labels, seen,
                                                                                 strict=True) if s]


def test_share_closed_forms(flap_lin):
    lin, op = flap_lin
    st = reference.pylon("flap")
    # without a hub model every mode is the structure's own: share 1
    alone = CoupledSystem(st, None, op)
    assert alone.structural_share == pytest.approx(np.ones(4), abs=1e-12)
    # the residues of G = T^-1 give sum_i sigma_i = 2 tr(M M_eff^-1) (G ~ M_eff^-1 / s^2)
    cs = CoupledSystem(st, lin, op)
    M_eff = st.M - cs.connection.phi_out.T @ lin.D[2] @ cs.connection.phi_in
    expected = 2 * np.trace(st.M @ np.linalg.inv(M_eff))
    # observed 4e-14 relative
    assert cs.structural_share.sum() == pytest.approx(expected, rel=1e-10)
    assert abs(cs.structural_share.sum().imag) < 1e-10


def test_pk_g_cfrf_shares_match_the_state_space(flap_lin):
    """pk and g evaluate the share on their own matrices (first-order expansion about i w),
    cFRF on its fitted residues; the state space on the exact eigenvectors."""
    from whirlrom.solvers.cfrf import cfrf_modes

    lin, op = flap_lin
    st = reference.pylon("flap")
    omega = np.linspace(0.0, 2 * math.pi * 90.0, 1101)
    tm = whirlrom.TransferMatrix.from_model(lin, omega, operating_point=op)
    ss = CoupledSystem(st, lin, op).modes()
    ss = ss.take([i for i, lab in enumerate(ss.labels) if lab.endswith("whirl")])
    share = ss.diagnostics["structural_share"]
    for ms, tol in ((whirlrom.pk_solve(st, tm, op), 1e-2), (whirlrom.g_method(st, tm, op), 1e-2)):
        j, gap = _match(ss.eigenvalues, ms.eigenvalues)
        # the roots themselves are approximations about i w (observed share errors: pk 3e-3,
        # g 3e-3)
        assert np.abs(ms.diagnostics["structural_share"][j] - share).max() < tol, ms.method
        assert tuple(ms.labels[k] for k in j) == ss.labels
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cf = cfrf_modes(st, tm, op).oscillatory()
    j, gap = _match(ss.eigenvalues, cf.eigenvalues)
    assert gap.max() < 1e-6
    # the vector fit reproduces the receptance to about its tolerance (observed share error 1.5e-5)
    assert np.abs(cf.diagnostics["structural_share"][j] - share).max() < 5e-5
    assert tuple(cf.labels[k] for k in j) == ss.labels


def test_degenerate_collective_and_differential_modes_are_told_apart():
    """N = 4: the collective and the differential flap modes share one eigenvalue; LAPACK and
    the Floquet analysis return arbitrary mixtures of them. Both are named, once each."""
    from whirlrom.solvers.floquet import floquet_analysis

    case = four_blade_flap_case()
    ctx = SweepContext(case)
    op = case.operating_point(50.9)
    for ms in (CoupledSystem(case.structure, ctx.model.linearize(op), op).modes(),
               floquet_analysis(ctx.coupled_model, op)):
        names = [ms.labels[i] for i in range(len(ms))
                 if abs(ms.frequency_hz[i] - 31.64) < 0.05 and ms.eigenvalues[i].imag > 0]
        assert sorted(names) == ["collective flap", "differential flap"], ms.method


CASES = {
    "rigid": lambda: reference.case("rigid"),
    "flap": lambda: reference.case("flap"),
    "4-blade flap": four_blade_flap_case,
}
METHODS = ("exact", "floquet", "rom", "pk", "g", "cfrf", "houbolt_reed")


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CASES))
def test_every_method_names_the_tracked_modes_alike(name):
    """Along a sweep, every mode a method finds gets the exact method's name for the same
    eigenvalue (Houbolt-Reed: its structural modes, a different model within 4 % in
    frequency), and no method lists a name twice."""
    case = CASES[name]()
    ctx = SweepContext(case)
    speeds = np.array([0.3, 0.55, 0.8, 1.05]) * reference.ROTOR_SPEED
    band = 2 * math.pi * case.band_hz
    table = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for om in speeds:
            exact = solve_point(ctx, "exact", om)
            for method in METHODS[1:]:
                ms = solve_point(ctx, method, om)
                keep = [i for i, (lam, lab) in enumerate(zip(ms.eigenvalues, ms.labels, strict=True))
                        if ms.damping_ratio[i] < 0.25 and lam.imag < band
                        and (method != "houbolt_reed" or not is_propeller_label(lab))]
                j, _ = _match(ms.eigenvalues[keep], exact.eigenvalues)
                lam = ms.eigenvalues[keep]
                gap = np.abs(lam.imag - exact.eigenvalues[j].imag) / np.abs(lam.imag)
                # the nearest eigenvalues pair the modes; observed frequency gaps (flap case):
                # Floquet 3e-13, rom/cfrf 2e-5, g 4e-4, pk 5e-4 (its root approximates H(p)
                # by H(i Im p)), Houbolt-Reed 3.6e-2 (rigid-blade quasi-steady derivatives)
                limit = {"houbolt_reed": 0.1, "pk": 5e-3}.get(method, 2e-3)
                assert gap.max(initial=0) < limit, (method, om, gap)
                # modes with one eigenvalue (the collective and differential modes of 4 blades)
                # are compared as a group: which eigenvector is which is arbitrary
                cluster = [tuple(np.flatnonzero(np.abs(exact.eigenvalues - exact.eigenvalues[k])
                                                <= 1e-8 * abs(exact.eigenvalues[k]))) for k in j]
                for c in set(cluster):
                    got = Counter(ms.labels[keep[i]] for i, ci in enumerate(cluster) if ci == c)
                    want = Counter(exact.labels[k] for k in c)
                    assert not got - want, (name, method, om, dict(got), dict(want))
                table.setdefault(method, set()).update(ms.labels[i] for i in keep)
        for method in METHODS:
            sweep = whirlrom.flutter_sweep(case, method, speeds, context=ctx, find_flutter=False)
            assert len(set(sweep.labels)) == len(sweep.labels), (method, sweep.labels)
    assert {"backward whirl", "forward whirl"} <= table["rom"]
    if name != "rigid":
        assert {"regressive flap", "progressive flap"} <= table["rom"] & table["floquet"] & table["cfrf"]
