"""Stability maps: grid points against the coupled eigenproblem solved point by point, boundary
crossings across methods (ROM, exact linearisation, Floquet, pk, Houbolt-Reed), axisymmetry,
the isotropic diagonal against rotor-speed sweeps, the boundary topology on analytic fields,
files, input checks."""

from __future__ import annotations

import math
import pickle
import warnings

import h5py
import numpy as np
import pytest

import whirlrom
from whirlrom import CoupledSystem
from whirlrom import io as wio
from whirlrom import reference as ref
from whirlrom.studies.maps import StabilityMap, design_value, map_parameters, stability_map
from whirlrom.studies.maps.batched import coupled_blocks, structural_shares
from whirlrom.studies.maps.boundary import (
    Segment,
    locate_roots,
    polygon_area,
    trace_boundary,
    unstable_polygons,
)
from whirlrom.studies.maps.critical import critical_of_modes
from whirlrom.studies.maps.parameters import structure_at
from whirlrom.studies.maps.points import MapEvaluator, MapSpec, PointValues
from whirlrom.studies.maps.tasks import CrossingTask, GridTask, run_task

F_GRID = np.array([3.0, 4.5, 6.0, 7.5])  # Hz: the backward-whirl boundary crosses it twice


@pytest.fixture(scope="module")
def rigid():
    case = ref.case("rigid")
    return case, whirlrom.SweepContext(case)


@pytest.fixture(scope="module")
def exact_map(rigid):
    case, ctx = rigid
    return stability_map(case, pitch_frequency_hz=F_GRID, yaw_frequency_hz=np.array([3.0, 4.0, 5.5, 7.0]),
                         method="exact", context=ctx)


def _critical(case, ctx, fp, fy, method="exact"):
    """Critical mode of one point, solved alone by CoupledSystem (the unbatched path)."""
    op = case.nominal_operating_point()
    st = structure_at(case, {"pitch_frequency_hz": fp, "yaw_frequency_hz": fy})
    hub = ctx.model.linearize(op) if method == "exact" else ctx.rom(op.rotor_speed)
    return CoupledSystem(st, hub, op).critical_mode()


# ---------------------------------------------------------------------------------------------
# parameters and input checks
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("blade", ["rigid", "rigid-mass", "flap"])
def test_uncoupled_frequency_uses_the_total_inertia(blade):
    # every reference case has 40 kg m^2 in pitch and yaw, shared between the structure and
    # the blades the propeller model carries; 4.0 Hz is the design frequency of the table
    case = ref.case(blade)
    assert design_value(case, "pitch_frequency_hz") == pytest.approx(ref.PYLON_FREQUENCY_HZ, rel=1e-14)
    st = structure_at(case, {"pitch_frequency_hz": 6.0, "yaw_frequency_hz": 2.0})
    assert st.stiffness_pitch == pytest.approx(ref.PYLON_INERTIA * (2 * math.pi * 6.0) ** 2, rel=1e-14)
    assert st.stiffness_yaw == pytest.approx(ref.PYLON_INERTIA * (2 * math.pi * 2.0) ** 2, rel=1e-14)
    assert st.inertia_pitch == case.structure.inertia_pitch  # only the springs change


def test_unknown_and_conflicting_names_are_refused(rigid):
    case, ctx = rigid
    with pytest.raises(ValueError, match="unknown stability-map parameter 'pitch_freq'.*pitch_frequency_hz"):
        stability_map(case, pitch_freq=F_GRID, yaw_frequency_hz=F_GRID, context=ctx)
    with pytest.raises(ValueError, match="both set the stiffness"):
        stability_map(case, pitch_frequency_hz=F_GRID, stiffness_pitch=F_GRID, context=ctx)
    with pytest.raises(ValueError, match="exactly two grid parameters"):
        stability_map(case, pitch_frequency_hz=F_GRID, context=ctx)
    with pytest.raises(ValueError, match="not options of method 'exact'"):
        stability_map(case, pitch_frequency_hz=F_GRID, yaw_frequency_hz=F_GRID, method="exact",
                      options={"theodorsen": True}, context=ctx)
    with pytest.raises(ValueError, match="context belongs to another case"):
        stability_map(case, pitch_frequency_hz=F_GRID, yaw_frequency_hz=F_GRID,
                      context=whirlrom.SweepContext(ref.case("flap")))


@pytest.mark.parametrize("grid, message", [
    ([3.0, 5.0, 4.0], "strictly increasing"),
    ([3.0, 3.0], "strictly increasing"),
    ([3.0, np.nan], "finite"),
    ([], "at least one value"),
    ([[3.0, 4.0]], "1-D grid"),
    ([-1.0, 3.0], ">= 0"),
])
def test_bad_grids_are_refused(rigid, grid, message):
    case, ctx = rigid
    with pytest.raises(ValueError, match=f"yaw_frequency_hz.*{message}|{message}"):
        stability_map(case, pitch_frequency_hz=F_GRID, yaw_frequency_hz=grid, method="exact", context=ctx)


def test_nominal_operating_point(rigid, exact_map):
    case, ctx = rigid
    assert exact_map.fixed["rotor_speed"] == ref.ROTOR_SPEED
    assert case.nominal_operating_point().airspeed == pytest.approx(ref.AIRSPEED, rel=1e-15)
    bare = case.replace(nominal_rotor_speed=None)
    with pytest.raises(ValueError, match="no nominal_rotor_speed"):
        stability_map(bare, pitch_frequency_hz=F_GRID, yaw_frequency_hz=F_GRID, method="exact")


# ---------------------------------------------------------------------------------------------
# grid points: the batched path against CoupledSystem point by point
# ---------------------------------------------------------------------------------------------
def test_grid_points_equal_coupled_system(rigid, exact_map):
    case, ctx = rigid
    m = exact_map
    for j, fy in enumerate(m.y):
        for i, fp in enumerate(m.x):
            cm = _critical(case, ctx, fp, fy)
            # the same matrix through LAPACK with and without eigenvectors: observed bitwise
            # equal; round-off of a different eigenvalue path would be ~1e-15
            assert m.damping[j, i] == pytest.approx(cm.damping_ratio[0], rel=1e-13, abs=1e-16)
            assert m.frequency_hz[j, i] == pytest.approx(cm.frequency_hz[0], rel=1e-13)
            assert m.mode[j, i] == cm.labels[0]


def test_operating_and_geometry_axes_equal_coupled_system(rigid):
    """Axes that change the operating point (density; airspeed held off the advance-ratio line)
    and the hub mode shapes (pivot distance), point by point against CoupledSystem."""
    from whirlrom.propeller import OperatingPoint

    case, ctx = rigid
    a = np.array([0.4, 0.8, 1.2])
    rho = np.array([0.6, 1.225])
    m = stability_map(case, pivot_distance=a, density=rho, airspeed=90.0, method="exact", context=ctx)
    for j, r in enumerate(rho):
        op = OperatingPoint(airspeed=90.0, rotor_speed=ref.ROTOR_SPEED, density=r)
        lin = ctx.model.linearize(op)
        for i, d in enumerate(a):
            cm = CoupledSystem(case.structure.replace(pivot_distance=d), lin, op).critical_mode()
            # observed bitwise equal
            assert m.damping[j, i] == pytest.approx(cm.damping_ratio[0], rel=1e-13, abs=1e-16)
            assert m.mode[j, i] == cm.labels[0]
    assert m.fixed == {"airspeed": 90.0, "rotor_speed": ref.ROTOR_SPEED}


@pytest.mark.parametrize("blade, method", [("flap", "exact"), ("rigid", "rom"), ("rigid-mass", "exact")])
def test_participation_from_the_characteristic_matrix(blade, method):
    """The eigenvectors from T(lambda) in the hub basis (Woodbury for B2 != 0, flap blades) and
    from inverse iteration, against CoupledSystem's participation from inv(V), for every mode."""
    case = ref.case(blade)
    ctx = whirlrom.SweepContext(case)
    ev = MapEvaluator(MapSpec(case, method, "pitch_frequency_hz", "yaw_frequency_hz",
                              nominal_rotor_speed=ref.ROTOR_SPEED), ctx)
    op = case.nominal_operating_point()
    hub = ev.aero(op)
    pts = [(3.0, 7.0), (5.0, 5.0)]
    mats = [ev.matrices({"pitch_frequency_hz": x, "yaw_frequency_hz": y}) for x, y in pts]
    stack = [np.stack([getattr(a, k) for a in mats]) for k in ("M", "D0", "G1", "K", "Phi")]
    blocks = coupled_blocks(hub, stack[0], stack[1] + op.rotor_speed * stack[2], stack[3], stack[4])
    S = blocks.state_matrices()
    for k, (x, y) in enumerate(pts):
        cs = CoupledSystem(ev.structure({"pitch_frequency_hz": x, "yaw_frequency_hz": y}), hub, op)
        assert np.array_equal(S[k], cs.state_matrix)  # same algebra, same operations
        lam = cs.eigenvalues
        idx = np.full(lam.size, k)
        n2 = 2 * cs.n_dofs
        auto = structural_shares(blocks, idx, lam)[0][:, :n2].sum(axis=1)
        inv = structural_shares(blocks, idx, lam, method="inverse-iteration")[0][:, :n2].sum(axis=1)
        # observed: 1.5e-14 (hub basis), 2.4e-10 (inverse iteration, shift offset 1e-10)
        np.testing.assert_allclose(auto, cs.participation, atol=1e-12)
        np.testing.assert_allclose(inv, cs.participation, atol=1e-8)


def test_modal_structure_axes_equal_pylon_axes():
    """The same pylon as a ModalStructure: 'frequency_hz[theta]' axes (general route, blades'
    inertia added by the modal formula) give the pylon map's damping."""
    case = ref.case("rigid-mass")
    ctx = whirlrom.SweepContext(case)
    f = np.array([3.0, 5.0, 7.0])
    a = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact", context=ctx)
    modal = case.replace(structure=case.structure.to_modal())
    assert "frequency_hz[psi]" in map_parameters(modal)
    b = stability_map(modal, parameters={"frequency_hz[theta]": f, "frequency_hz[psi]": f}, method="exact",
                      context=whirlrom.SweepContext(modal))
    # observed bitwise equal (the same matrices reach the same batched eigenvalue call)
    np.testing.assert_allclose(b.damping, a.damping, rtol=1e-13, atol=1e-16)


# ---------------------------------------------------------------------------------------------
# boundary crossings
# ---------------------------------------------------------------------------------------------
def test_crossings_are_zeros_on_their_grid_lines(rigid, exact_map):
    case, ctx = rigid
    m = exact_map
    assert m.crossings
    for c in m.crossings:
        if c.along == "x":
            assert c.y == m.y[c.line] and m.x[c.segment] < c.x < m.x[c.segment + 1]
        else:
            assert c.x == m.x[c.line] and m.y[c.segment] < c.y < m.y[c.segment + 1]
        # the point-by-point damping changes sign within 2 rtol of the crossing
        t = c.coordinate
        lo, hi = t * (1 - 2 * m.rtol), t * (1 + 2 * m.rtol)
        pts = [(lo, c.y), (hi, c.y)] if c.along == "x" else [(c.x, lo), (c.x, hi)]
        z = [_critical(case, ctx, *p).damping_ratio[0] for p in pts]
        assert z[0] * z[1] < 0
        assert (z[0] >= 0) == c.onset


def test_crossings_agree_across_methods(rigid):
    """The issue's acceptance on one grid line: rom vs exact within 1e-3 relative, floquet vs
    exact within 1e-6 (tolerances below are sized on what the methods show)."""
    case, ctx = rigid
    kw = dict(pitch_frequency_hz=F_GRID, yaw_frequency_hz=np.array([4.0]), context=ctx)
    exact = stability_map(case, method="exact", rtol=1e-13, **kw)
    x_exact = exact.crossings_along("x", 0)
    assert x_exact.size == 1 and exact.is_line
    rom = stability_map(case, method="rom", rtol=1e-9, **kw).crossings_along("x", 0)
    floquet = stability_map(case, method="floquet", rtol=1e-13, **kw).crossings_along("x", 0)
    pk = stability_map(case, method="pk", rtol=1e-9, **kw).crossings_along("x", 0)
    # observed: rom 6.2e-6 (ROM fit to the identified spectra), floquet 1.3e-14 (the same
    # linear system; with the monodromy integrated to 1e-10 instead of 1e-12 it is 2e-13),
    # pk 2.9e-9 (tabulated spectra)
    np.testing.assert_allclose(rom, x_exact, rtol=3e-5)
    np.testing.assert_allclose(floquet, x_exact, rtol=6e-14)
    np.testing.assert_allclose(pk, x_exact, rtol=1.5e-8)


def test_houbolt_reed_quasi_steady_equals_the_exact_quasi_steady_map():
    """At windmilling, quasi-steady Houbolt-Reed derivatives (closed form) are the exact
    linearisation of the quasi-steady strip model (CasADi): identical maps."""
    case = ref.case("rigid", "quasi-steady")
    ctx = whirlrom.SweepContext(case)
    kw = dict(pitch_frequency_hz=F_GRID, yaw_frequency_hz=F_GRID, context=ctx)
    a = stability_map(case, method="exact", **kw)
    b = stability_map(case, method="houbolt_reed", **kw)
    assert b.options["theodorsen"] is False  # a quasi-steady case defaults to no correction
    # observed: damping 2.8e-16, crossings 4.3e-15 (the root finder sees the same values)
    np.testing.assert_allclose(b.damping, a.damping, rtol=0, atol=1.5e-15)
    np.testing.assert_allclose([c.coordinate for c in b.crossings], [c.coordinate for c in a.crossings],
                               rtol=2e-14)


def test_axisymmetry_transposes_the_map(rigid):
    case, ctx = rigid
    xs, ys = np.array([2.5, 4.0, 5.5, 7.0]), np.array([3.0, 4.4, 6.1])
    a = stability_map(case, pitch_frequency_hz=xs, yaw_frequency_hz=ys, method="exact", context=ctx)
    b = stability_map(case, pitch_frequency_hz=ys, yaw_frequency_hz=xs, method="exact", context=ctx)
    # swapping the pitch and yaw springs turns the pylon by 90 deg about the spin axis; the
    # isotropic rotor does not notice (the issue asks 1e-8). observed: damping 1.6e-14,
    # crossings 8.6e-14
    np.testing.assert_allclose(b.damping, a.damping.T, rtol=0, atol=6e-14)
    pa = {("x" if c.along == "y" else "y", c.line, c.segment): c.coordinate for c in a.crossings}
    pb = {(c.along, c.line, c.segment): c.coordinate for c in b.crossings}
    assert pa.keys() == pb.keys() and pa
    for k in pa:
        assert pb[k] == pytest.approx(pa[k], rel=4e-13)


def test_isotropic_diagonal_equals_flutter_sweep(rigid):
    """Along the rotor speed at an isotropic stiffness, the map's crossing is the flutter point
    of flutter_sweep for that stiffness (a separate root find on a tracked mode)."""
    case, ctx = rigid
    ks = ref.PYLON_STIFFNESS * np.array([0.5, 1.0, 2.0])
    om = ref.ROTOR_SPEED * np.linspace(0.25, 1.2, 6)
    m = stability_map(case, stiffness=ks, rotor_speed=om, method="exact", context=ctx, rtol=1e-11)
    for i, k in enumerate(ks):
        variant = case.replace(structure=case.structure.replace(stiffness_pitch=k, stiffness_yaw=k))
        sw = whirlrom.flutter_sweep(variant, "exact", om, flutter_rtol=1e-11)
        # observed 1.0e-14 .. 1.5e-13 (two root finders to 1e-11; at their default 1e-8: 3e-9)
        np.testing.assert_allclose(m.crossings_along("y", i), [sw.onset.rotor_speed], rtol=6e-13)


def test_thrust_shrinks_the_quasi_steady_whirl_region():
    """The seed's qualitative finding, with quasi-steady aerodynamics: at 5 deg incidence the
    whirl-flutter region is smaller than at windmilling (the steady thrust also brings a
    static divergence of a soft pylon, counted apart)."""
    from whirlrom.studies.map_figures import unstable_area_by_kind

    f = np.linspace(2.0, 10.0, 13)
    areas = {}
    for inc in (0.0, 5.0):
        case = ref.case("rigid", "quasi-steady", inc)
        m = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact")
        areas[inc] = unstable_area_by_kind(m)
        assert sum(areas[inc].values()) == pytest.approx(m.unstable_area, rel=1e-12)
    assert areas[0.0]["divergence"] == 0.0 and areas[5.0]["divergence"] > 0.0
    # at 25 x 25 points: 17.49 -> 15.13 Hz^2 (whirl flutter), divergence 2.34 Hz^2
    assert areas[5.0]["flutter"] < 0.95 * areas[0.0]["flutter"]


@pytest.mark.slow
def test_unstable_modes_count_whatever_their_share():
    """Flap blades (60 Hz) on a soft pylon: the strongly unstable backward whirl holds 0.98 of
    its participation in the structure with the exact model, but less than half with the ROM
    (its states carry the low-frequency coupling). Unstable modes count regardless, so the ROM
    map sees the instability the exact map sees."""
    case = ref.case("flap", flap_frequency_hz=60.0)
    ctx = whirlrom.SweepContext(case)
    f = np.array([2.0])
    rom = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="rom", context=ctx)
    exact = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="exact", context=ctx)
    op = case.nominal_operating_point()
    st = structure_at(case, {"pitch_frequency_hz": 2.0, "yaw_frequency_hz": 2.0})
    cs = CoupledSystem(st, ctx.rom(op.rotor_speed), op)
    ms = cs.modes()
    k = int(np.argmin(np.abs(ms.eigenvalues - rom.eigenvalue[0, 0])))
    # the ROM states' participation factors put less than half in the structure; the
    # realisation-independent structural share that names modes does not (observed 0.54)
    assert cs.participation[ms.indices[k]] < 0.5 and ms.participation[k] > 0.5
    assert ms.labels[k] == "backward whirl"
    assert exact.mode[0, 0] == "backward whirl" and exact.damping[0, 0] < -0.5
    # the ROM map names the mode by its hub whirl sense, as CoupledSystem names the exact one
    assert rom.mode[0, 0] == "backward whirl"
    # the per-point path (a solver's Modes) applies the same rules: observed bitwise equal
    zeta, lam, name = critical_of_modes(ms, st)
    assert (zeta, name) == (pytest.approx(rom.damping[0, 0], rel=1e-12), "backward whirl")
    assert lam == pytest.approx(rom.eigenvalue[0, 0], rel=1e-12)
    # by its structural share the mode counts even without the stable-propeller rule
    assert critical_of_modes(ms, st, hub_stable=False)[0] == pytest.approx(rom.damping[0, 0], rel=1e-12)
    # observed 3.3e-4 (ROM fit)
    assert rom.damping[0, 0] == pytest.approx(exact.damping[0, 0], rel=1e-3)


def test_houbolt_reed_defaults_to_theodorsen_with_wagner_aerodynamics(rigid):
    """A Wagner case's Houbolt-Reed map is Theodorsen-corrected by default (the aerodynamic
    model's ``unsteady``), point by point against CoupledSystem with the corrected derivatives
    built directly; the correction moves the map by far more than round-off."""
    from whirlrom.identification import houbolt_reed

    case, ctx = rigid
    assert case.aero.unsteady
    f = np.array([3.0, 5.0, 7.0])
    m = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="houbolt_reed", context=ctx)
    qs = stability_map(case, pitch_frequency_hz=f, yaw_frequency_hz=f, method="houbolt_reed", context=ctx,
                       options={"theodorsen": False})
    assert m.options["theodorsen"] is True and qs.options["theodorsen"] is False
    op = case.nominal_operating_point()
    hr = houbolt_reed(case.propeller, op, theodorsen=True)
    for j, fy in enumerate(f):
        for i, fp in enumerate(f):
            st = structure_at(case, {"pitch_frequency_hz": fp, "yaw_frequency_hz": fy})
            cm = CoupledSystem(st, hr, op).critical_mode()  # rigid massless blades: no inertia to add
            # observed bitwise equal (the same matrices through the batched call)
            assert m.damping[j, i] == pytest.approx(cm.damping_ratio[0], rel=1e-13, abs=1e-16)
    # observed: the correction changes the damping by up to 0.10 (a silently dropped default
    # would leave the two maps equal)
    assert np.max(np.abs(m.damping - qs.damping)) > 1e-2


@pytest.mark.filterwarnings("ignore::whirlrom.warnings.AssumptionWarning")  # off windmilling: expected
def test_failing_points_are_nan_and_reported():
    # Houbolt-Reed derivatives need airspeed > 0: the V = 0 row fails, the rest is kept
    case = ref.case("rigid")
    with pytest.warns(whirlrom.warnings.WhirlromWarning, match="failed") as rec:
        m = stability_map(case, pitch_frequency_hz=F_GRID, airspeed=np.array([0.0, 60.0, 100.0]),
                          method="houbolt_reed")
    # the warning points at the caller's line (past the BLAS-confinement wrapper)
    assert [r.filename for r in rec if "failed" in str(r.message)] == [__file__]
    assert np.all(np.isnan(m.damping[0])) and np.all(np.isfinite(m.damping[1:]))
    assert len(m.failures) == F_GRID.size and "airspeed" in m.failures[0][2]


# ---------------------------------------------------------------------------------------------
# line studies and the boundary on analytic fields
# ---------------------------------------------------------------------------------------------
def test_one_row_grid_is_a_line_study(rigid, exact_map):
    case, ctx = rigid
    j = 1
    line = stability_map(case, pitch_frequency_hz=exact_map.x, yaw_frequency_hz=exact_map.y[j : j + 1],
                         method="exact", context=ctx)
    assert line.damping.shape == (1, exact_map.x.size) and line.is_line
    np.testing.assert_array_equal(line.damping[0], exact_map.damping[j])
    np.testing.assert_array_equal(line.crossings_along("x", 0), exact_map.crossings_along("x", j))
    assert all(b.shape == (1, 2) for b in line.boundary) and len(line.boundary) == len(line.crossings)
    c = line.crossings_along("x", 0)
    # unstable from the first node (damping < 0 at 3 Hz) up to the crossing
    assert line.damping[0, 0] < 0 and line.unstable_area == pytest.approx(c[0] - line.x[0], rel=1e-14)


def _analytic_map(fun, x, y):
    """Damping field and exact crossings of an analytic function (roots on the grid lines by
    bisection to round-off)."""
    d = fun(x[None, :], y[:, None])
    hx = np.full((y.size, x.size - 1), np.nan)
    vy = np.full((y.size - 1, x.size), np.nan)

    def root(g, a, b):
        for _ in range(200):
            m = 0.5 * (a + b)
            if (g(m) < 0) == (g(a) < 0):
                a = m
            else:
                b = m
        return 0.5 * (a + b)

    for j in range(y.size):
        for i in range(x.size - 1):
            if (d[j, i] < 0) != (d[j, i + 1] < 0):
                hx[j, i] = root(lambda t, j=j: fun(t, y[j]), x[i], x[i + 1])
    for j in range(y.size - 1):
        for i in range(x.size):
            if (d[j, i] < 0) != (d[j + 1, i] < 0):
                vy[j, i] = root(lambda t, i=i: fun(x[i], t), y[j], y[j + 1])
    return d, hx, vy


def test_marching_squares_on_a_circle():
    R = 0.7
    x = np.linspace(-1.0, 1.0, 41)
    d, hx, vy = _analytic_map(lambda a, b: np.hypot(a, b) - R, x, x)
    (curve,) = trace_boundary(x, x, d, hx, vy)
    assert np.array_equal(curve[0], curve[-1])  # closed
    np.testing.assert_allclose(np.hypot(curve[:, 0], curve[:, 1]), R, rtol=1e-13)
    # unstable (inside) on the left: counter-clockwise; the chord polygon of a circle
    area = polygon_area(curve)
    assert 0 < area < math.pi * R**2 and area == pytest.approx(math.pi * R**2, rel=2e-3)
    cells = sum(polygon_area(p) for p in unstable_polygons(x, x, d, hx, vy))
    assert cells == pytest.approx(area, rel=1e-12)  # the cell polygons tile the same region


@pytest.mark.parametrize("c, connected", [(0.02, True), (-0.02, False)])
def test_saddle_cells_follow_the_asymptotic_decider(c, connected):
    # d = -(x - 0.5)(y - 0.5) - c on one cell: unstable corners (0, 0) and (1, 1); the bilinear
    # saddle value -c decides whether they connect through the centre
    x = np.array([0.0, 1.0])
    d, hx, vy = _analytic_map(lambda a, b: -(a - 0.5) * (b - 0.5) - c, x, x)
    curves = trace_boundary(x, x, d, hx, vy)
    polys = unstable_polygons(x, x, d, hx, vy)
    assert len(curves) == 2
    assert len(polys) == (1 if connected else 2)
    corners = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    for (ax_, ay), (bx, by) in curves:
        # the corner this segment cuts off: stable when the unstable corners connect
        cx, cy = corners[np.argmin(np.hypot(*(corners - [0.5 * (ax_ + bx), 0.5 * (ay + by)]).T))]
        unstable = d[int(cy), int(cx)] < 0
        assert unstable != connected
        left = (bx - ax_) * (cy - ay) - (by - ay) * (cx - ax_) > 0
        assert left == unstable  # the unstable side is on the left


def test_root_finder_on_smooth_and_jumping_functions():
    def evaluate_with(f):
        def ev(xy):
            out = PointValues.empty(len(xy))
            for k, (t, _) in enumerate(xy):
                out.set(k, f(t), complex(0.0, 1.0), "m")
            return out
        return ev

    segs = [Segment("x", 0, 0, 0.0, 1.0, 2.0, 1.0 - 2.0 ** 0.5, 4.0 - 2.0 ** 0.5)]
    (r,) = locate_roots(evaluate_with(lambda t: t * t - 2.0), segs, np.array([1e-12]))
    assert r.t == pytest.approx(2.0**0.5, abs=2e-12) and r.evaluations < 12
    # an aperiodic divergence: the damping ratio jumps from +1 to -1 at the root
    segs = [Segment("x", 0, 0, 0.0, 0.0, 1.0, 1.0, -1.0)]
    (r,) = locate_roots(evaluate_with(lambda t: 1.0 if t < 0.3 else -1.0), segs, np.array([1e-10]))
    assert r.t == pytest.approx(0.3, abs=2e-10) and r.evaluations < 80


# ---------------------------------------------------------------------------------------------
# results, files, tasks
# ---------------------------------------------------------------------------------------------
def test_result_arrays_are_read_only(exact_map):
    for m in (exact_map, pickle.loads(pickle.dumps(exact_map))):
        for arr in (m.damping, m.x, m.mode, m.eigenvalue, m.boundary[0]):
            with pytest.raises(ValueError):
                arr[(0,) * arr.ndim] = 0
        with pytest.raises(TypeError):
            m.fixed["rotor_speed"] = 1.0


def test_save_load_round_trip_and_bad_files(exact_map, tmp_path):
    p = tmp_path / "map.h5"
    exact_map.save(p)
    m = StabilityMap.load(p)
    for name in ("x", "y", "damping", "frequency_hz", "eigenvalue", "mode"):
        np.testing.assert_array_equal(getattr(m, name), getattr(exact_map, name))
    assert m.crossings == exact_map.crossings
    assert len(m.boundary) == len(exact_map.boundary)
    for a, b in zip(m.boundary, exact_map.boundary, strict=True):
        np.testing.assert_array_equal(a, b)
    assert m.fixed == exact_map.fixed and m.design_point == exact_map.design_point
    assert (m.x_units, m.method, m.rtol) == ("Hz", "exact", exact_map.rtol)
    assert not m.damping.flags.writeable
    (tmp_path / "junk.h5").write_bytes(b"not hdf5")
    with pytest.raises(wio.CorruptFileError):
        StabilityMap.load(tmp_path / "junk.h5")
    with wio.write_file(tmp_path / "other.h5", "FlutterSweep", 1):
        pass
    with pytest.raises(wio.FileKindError):
        StabilityMap.load(tmp_path / "other.h5")
    with h5py.File(p, "a") as f:  # a damping grid that does not match the axes
        del f["damping"]
        wio.write_array(f, "damping", np.zeros((2, 2)), units="1")
    with pytest.raises(wio.ShapeMismatchError):
        StabilityMap.load(p)


def test_tasks_are_picklable_and_run_in_a_fresh_process_state(rigid, exact_map):
    case, ctx = rigid
    spec = MapSpec(case, "exact", "pitch_frequency_hz", "yaw_frequency_hz",
                   nominal_rotor_speed=ref.ROTOR_SPEED)
    task = GridTask(spec, tuple((x, exact_map.y[1]) for x in exact_map.x), tuple((i, 1) for i in range(4)))
    res = run_task(pickle.loads(pickle.dumps(task)))  # a new evaluator, as in a worker
    np.testing.assert_array_equal(res.damping, exact_map.damping[1])
    c = next(c for c in exact_map.crossings if c.along == "x")
    seg = Segment("x", c.line, c.segment, c.y, exact_map.x[c.segment], exact_map.x[c.segment + 1],
                  exact_map.damping[c.line, c.segment], exact_map.damping[c.line, c.segment + 1])
    ctask = CrossingTask(spec, (seg,), (exact_map.rtol * seg.b,))
    (r,) = run_task(pickle.loads(pickle.dumps(ctask)))
    assert r.t == c.x  # the same root-finding steps in the worker


def test_map_config_is_strict(tmp_path):
    from whirlrom.config import load_map_config

    good = """reference = "rigid"
[model]
aero = "quasi-steady"
[operating_point]
rpm = 1200.0
[map]
method = "exact"
x = { name = "pitch_frequency_hz", start = 3.0, stop = 7.5, num = 4 }
y = { name = "yaw_frequency_hz", values = [4.0] }
"""
    p = tmp_path / "m.toml"
    p.write_text(good)
    cfg = load_map_config(p)
    np.testing.assert_allclose(cfg.x.values, F_GRID, rtol=1e-15)
    assert cfg.fixed == {"rotor_speed": pytest.approx(1200.0 * math.pi / 30.0, rel=1e-15)}
    p.write_text(good + "colour = 'red'\n")
    with pytest.raises(ValueError, match=r"m.toml:10: \[map\] unknown key 'colour'"):
        load_map_config(p)
    p.write_text(good.replace("values = [4.0]", "values = [4.0], num = 3"))
    with pytest.raises(ValueError, match="either values"):
        load_map_config(p)
    p.write_text(good.replace("method = \"exact\"", "method = \"exact\"\ntheodorsen = true"))
    with pytest.raises(ValueError, match="theodorsen applies to method = 'houbolt_reed'"):
        load_map_config(p)


def test_map_command(tmp_path):
    from whirlrom import cli

    cfg = tmp_path / "m.toml"
    cfg.write_text("""reference = "rigid"
[model]
aero = "quasi-steady"
[map]
method = "houbolt_reed"
x = { name = "pitch_frequency_hz", start = 3.0, stop = 7.5, num = 4 }
y = { name = "yaw_frequency_hz", start = 3.0, stop = 7.5, num = 4 }
""")
    out, fig = tmp_path / "map.h5", tmp_path / "map.png"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert cli.main(["map", str(cfg), "-o", str(out), "--plot", str(fig), "--no-progress"]) == 0
    m = StabilityMap.load(out)
    assert fig.stat().st_size > 0 and m.method == "houbolt_reed" and m.shape == (4, 4)
    direct = stability_map(ref.case("rigid", "quasi-steady"), pitch_frequency_hz=F_GRID,
                           yaw_frequency_hz=F_GRID, method="houbolt_reed")
    np.testing.assert_allclose(m.damping, direct.damping, rtol=1e-14)
    cfg.write_text(cfg.read_text().replace('name = "pitch_frequency_hz"', 'name = "pitch_hz"'))
    assert cli.main(["map", str(cfg), "-o", str(out), "--no-progress"]) == 2
