"""Tests of TransferMatrix: validation, label slicing, interpolation, error metric, files.

The analytic reference is a pole-residue model H(s) = sum_r R_r/(s - p_r) + conj, s = i omega,
whose samples, values between samples and fourth derivative are known in closed form; the
interpolation and the error metric are compared against it, never against their own output.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pickle

import h5py
import numpy as np
import pytest
from file_helpers import reseal  # tests/ is on sys.path (pytest prepend import mode)

import whirlrom
from whirlrom import io as wio
from whirlrom.hub_model import HubStateSpace
from whirlrom.labels import HUB_DOFS, HUB_LOADS
from whirlrom.propeller import OperatingPoint
from whirlrom.reference import operating_point, propeller
from whirlrom.transfer_matrix import SCHEMA_VERSION, SpectrumError, TransferMatrix

TAU = 2.0 * math.pi
# a lightly damped 30 Hz mode (damping 2 Hz) and a heavily damped 8 Hz one
POLES = np.array([-TAU * 2.0 + 1j * TAU * 30.0, -TAU * 5.0 + 1j * TAU * 8.0])


def residues(p: int, m: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    return rng.standard_normal((POLES.size, p, m)) + 1j * rng.standard_normal((POLES.size, p, m))


def analytic(omega, p=6, m=6) -> np.ndarray:
    """H(i omega) of a real pole-residue model, shape (n, p, m)."""
    s = 1j * np.asarray(omega, dtype=float)[:, None, None]
    out = np.zeros((s.shape[0], p, m), complex)
    for pole, r in zip(POLES, residues(p, m), strict=True):
        out += r / (s - pole) + np.conj(r) / (s - np.conj(pole))
    return out


def fourth_derivative_bound(omega, p=6, m=6) -> np.ndarray:
    """Upper bound of |d^4 H / d omega^4| per entry: d^4/dw^4 [R/(i w - p)] = 24 R/(i w - p)^5,
    summed in absolute value (triangle inequality)."""
    s = 1j * np.asarray(omega, dtype=float)[:, None, None]
    out = np.zeros((s.shape[0], p, m))
    for pole, r in zip(POLES, residues(p, m), strict=True):
        out += 24.0 * np.abs(r) * (1.0 / np.abs(s - pole) ** 5 + 1.0 / np.abs(s - np.conj(pole)) ** 5)
    return out.max(axis=0)


def make_tm(n=201, f_max=90.0, **kw) -> TransferMatrix:
    w = np.linspace(0.0, TAU * f_max, n)
    return TransferMatrix(w, analytic(w), **kw)


# ---------------------------------------------------------------------------------------
# construction and validation
# ---------------------------------------------------------------------------------------
def test_basic_properties():
    tm = make_tm(n=11, f_max=10.0)
    assert tm.shape == (11, 6, 6) and tm.n_freq == 11
    assert tm.outputs == HUB_LOADS and tm.inputs == HUB_DOFS
    np.testing.assert_allclose(tm.f_hz, np.linspace(0.0, 10.0, 11), rtol=0, atol=1e-14)  # observed 0
    assert tm.band == (0.0, TAU * 10.0)
    # units of docs/conventions.md#labels: forces in N, moments in N m, translations m, rotations rad
    assert tm.unit("My", "theta") == "N m/rad"
    assert tm.unit("Fy", "y") == "N/m"
    assert tm.unit("Fz", "psi") == "N/rad"
    assert tm.unit("Mx", "x") == "N m/m"
    assert tm.units.shape == (6, 6)
    assert "n_freq=11" in repr(tm)


def test_arrays_are_private_read_only_copies():
    w = np.linspace(0.0, 10.0, 5)
    H = analytic(w)
    tm = TransferMatrix(w, H)
    w[0] = -1.0
    H[0] = 0.0
    assert tm.omega[0] == 0.0 and np.all(tm.H[0] == analytic([0.0])[0])
    for arr in (tm.omega, tm.H, tm.f_hz, tm.entry("Fy", "theta"), tm.units):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        tm.omega = w
    with pytest.raises(TypeError):
        tm.provenance["method"] = "changed"


@pytest.mark.parametrize(
    "omega, match",
    [
        ([0.0, 2.0, 1.0], r"omega must be strictly increasing.*omega\[1\] = 2.0 >= omega\[2\] = 1.0"),
        ([0.0, 1.0, 1.0], r"omega must be strictly increasing"),
        ([0.0, np.nan, 2.0], r"omega contains non-finite"),
        ([0.0, 1.0, np.inf], r"omega contains non-finite"),
        ([], r"omega must contain at least one"),
        ([[0.0, 1.0, 2.0]], r"omega must have 1 dimension"),
    ],
)
def test_omega_validation(omega, match):
    n = max(np.size(omega), 1)
    with pytest.raises(ValueError, match=match):
        TransferMatrix(omega, np.zeros((n, 6, 6)))


def test_complex_omega_rejected():
    with pytest.raises(TypeError, match="omega must be real"):
        TransferMatrix(np.array([1.0, 2.0]) + 0j, np.zeros((2, 6, 6)))


def test_H_validation():
    w = np.array([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"H must have shape \(n_freq, n_out, n_in\) = \(3, 6, 6\)"):
        TransferMatrix(w, np.zeros((3, 6, 5)))
    with pytest.raises(ValueError, match=r"H must have shape .* = \(3, 2, 1\)"):
        TransferMatrix(w, np.zeros((2, 2, 1)), outputs=("Fy", "Fz"), inputs=("theta",))
    H = np.zeros((3, 6, 6), complex)
    H[2, 4, 4] = np.nan
    with pytest.raises(ValueError, match=r"H contains non-finite.*H\[2, 4, 4\].*My/theta"):
        TransferMatrix(w, H)
    with pytest.raises(TypeError, match="H must be an array of complex"):
        TransferMatrix(w, [["a"]])


@pytest.mark.parametrize(
    "kw, exc, match",
    [
        ({"outputs": ("Fy", "Fq")}, ValueError, r"outputs: unknown label\(s\) \['Fq'\]"),
        ({"inputs": ("theta", "alpha")}, ValueError, r"inputs: unknown label\(s\) \['alpha'\]"),
        ({"outputs": ("Fy", "Fy")}, ValueError, "outputs must be distinct"),
        ({"inputs": ("y",)}, ValueError, None),  # shape mismatch only, labels valid
        ({"outputs": "Fy"}, TypeError, "outputs must be a sequence of labels, got the string"),
        ({"outputs": ()}, ValueError, "outputs must contain at least one"),
        ({"inputs": ("x", "y", "z", "phi", "theta", "My")}, ValueError, "inputs: unknown"),
    ],
)
def test_label_validation(kw, exc, match):
    w = np.array([1.0, 2.0])
    with pytest.raises(exc, match=match):
        TransferMatrix(w, np.zeros((2, 6, 6)), **kw)


def test_metadata_validation():
    w = np.array([1.0, 2.0])
    H = np.zeros((2, 6, 6))
    with pytest.raises(TypeError, match="operating_point must be a whirlrom.OperatingPoint"):
        TransferMatrix(w, H, operating_point={"airspeed": 100.0})
    with pytest.raises(TypeError, match="provenance must be a mapping"):
        TransferMatrix(w, H, provenance=["pulse"])
    with pytest.raises(TypeError, match=r"provenance\['fn'\]"):
        TransferMatrix(w, H, provenance={"fn": lambda x: x})


def test_provenance_version_and_normalisation():
    tm = make_tm(n=5, provenance={"method": "pulse", "settings": {"amplitudes": [1e-6, -1e-6]}})
    assert tm.provenance["whirlrom_version"] == whirlrom.__version__
    assert tm.provenance["settings"]["amplitudes"] == (1e-6, -1e-6)  # as a reload gives
    kept = make_tm(n=5, provenance={"whirlrom_version": "0.0.1"})
    assert kept.provenance["whirlrom_version"] == "0.0.1"  # a loaded file keeps its writer


def test_with_provenance_merges_and_copies():
    tm = make_tm(n=5, provenance={"method": "pulse", "a": 1})
    tm2 = tm.with_provenance({"a": 2}, note="mirrored")
    assert tm2.provenance == {
        "method": "pulse",
        "a": 2,
        "note": "mirrored",
        "whirlrom_version": whirlrom.__version__,
    }
    assert tm.provenance["a"] == 1 and "note" not in tm.provenance
    assert tm2.H.tobytes() == tm.H.tobytes()


def test_from_model_matches_closed_form():
    # one-state hub model: H(s) = C B0 / (s + a) + D0 + s D1, written out by hand
    rng = np.random.default_rng(7)
    a = 12.0
    b0 = rng.standard_normal((1, 6))
    c = rng.standard_normal((6, 1))
    d0, d1 = rng.standard_normal((6, 6)), rng.standard_normal((6, 6))
    B = np.stack([b0, np.zeros((1, 6)), np.zeros((1, 6))])
    D = np.stack([d0, d1, np.zeros((6, 6))])
    model = HubStateSpace(A=[[-a]], B=B, C=c, D=D)
    w = np.linspace(0.0, 300.0, 31)
    tm = TransferMatrix.from_model(model, w, operating_point=operating_point())
    s = 1j * w[:, None, None]
    expected = (c @ b0)[None] / (s + a) + d0[None] + s * d1[None]
    # same arithmetic up to operation order: round-off level (observed 2.8e-17 absolute on
    # entries up to ~10)
    np.testing.assert_allclose(tm.H, expected, rtol=1e-14, atol=1e-15)
    assert tm.provenance["method"] == "HubStateSpace.transfer"
    sub = TransferMatrix.from_model(model.select(inputs=("theta",), outputs=("My", "Fz")), w)
    assert sub.outputs == ("My", "Fz") and sub.inputs == ("theta",)
    np.testing.assert_allclose(sub.H[:, :, 0], expected[:, [4, 2], 4], rtol=1e-14, atol=1e-15)


def test_from_function_checks_shape():
    w = np.linspace(0.0, 1.0, 4)
    with pytest.raises(ValueError, match=r"func returned an array of shape \(4, 6\)"):
        TransferMatrix.from_function(w, lambda om: np.zeros((om.size, 6)))
    with pytest.raises(TypeError, match="func must be callable"):
        TransferMatrix.from_function(w, 3.0)
    tm = TransferMatrix.from_function(
        w, lambda om: analytic(om, 2, 1), outputs=("Fy", "Fz"), inputs=("theta",)
    )
    assert tm.shape == (4, 2, 1)


# ---------------------------------------------------------------------------------------
# label slicing
# ---------------------------------------------------------------------------------------
def test_label_slicing():
    tm = make_tm(n=7)
    H = analytic(tm.omega)
    # docs/conventions.md#labels order: Fx Fy Fz Mx My Mz / x y z phi theta psi -> My = 4, theta = 4, Fz = 2
    np.testing.assert_array_equal(tm["My", "theta"], H[:, 4, 4])
    np.testing.assert_array_equal(tm.entry("Fz", "psi"), H[:, 2, 5])
    sub = tm[("Fy", "Fz"), "theta"]
    assert isinstance(sub, TransferMatrix)
    assert sub.outputs == ("Fy", "Fz") and sub.inputs == ("theta",)
    np.testing.assert_array_equal(sub.H, H[:, [1, 2]][:, :, [4]])
    rev = tm[:, ("psi", "theta")]
    assert rev.outputs == HUB_LOADS and rev.inputs == ("psi", "theta")
    np.testing.assert_array_equal(rev.H, H[:, :, [5, 4]])
    sel = tm.select(outputs="Mz", inputs=("y", "z"))
    np.testing.assert_array_equal(sel.H, H[:, [5]][:, :, [1, 2]])
    assert sel.provenance == tm.provenance
    np.testing.assert_array_equal(sub["Fz", "theta"], H[:, 2, 4])


def test_label_slicing_errors():
    tm = make_tm(n=3).select(outputs=("Fy", "Fz"), inputs=("theta",))
    with pytest.raises(ValueError, match="output: label 'My' not available"):
        tm["My", "theta"]
    with pytest.raises(ValueError, match="inputs: label 'psi' not available"):
        tm.select(inputs=("psi",))
    with pytest.raises(TypeError, match="index a TransferMatrix by"):
        tm[0]
    with pytest.raises(TypeError, match="expected a label"):
        tm[0, "theta"]


# ---------------------------------------------------------------------------------------
# interpolation
# ---------------------------------------------------------------------------------------
def test_at_reproduces_samples():
    tm = make_tm(n=101)
    # at the sample frequencies the interpolant is the data itself (also at the last sample,
    # where the end cubic alone would leave polynomial-evaluation round-off)
    np.testing.assert_array_equal(tm.at(tm.omega), tm.H)
    np.testing.assert_array_equal(tm.at(tm.omega[[7, 0, -1]]), tm.H[[7, 0, -1]])


def test_transfer_is_the_frequency_response_protocol():
    """transfer(omega): the interpolant inside the band (the solvers' protocol), a clear error
    outside it and for spectra sampled off the imaginary axis."""
    tm = make_tm(n=101)
    w = np.array([tm.omega[3], 0.5 * (tm.omega[10] + tm.omega[11]), tm.omega[-1]])
    np.testing.assert_array_equal(tm.transfer(w), tm.at(w))
    with pytest.raises(ValueError, match="outside the sampled band"):
        tm.transfer([tm.omega[-1] * 1.01])
    with pytest.raises(TypeError, match="real angular frequencies"):
        tm.transfer([1j])
    windowed = tm.with_provenance(exponential_window=5.0)
    assert windowed.abscissa == 5.0
    with pytest.raises(ValueError, match="exponential window"):
        windowed.transfer(w)


def test_at_reproduces_cubics_exactly_on_uneven_grid():
    # A not-a-knot cubic spline reproduces any cubic exactly (also when extrapolating).
    rng = np.random.default_rng(11)
    w = np.sort(rng.uniform(0.0, 10.0, 40))
    coef = rng.standard_normal((4, 2, 3)) + 1j * rng.standard_normal((4, 2, 3))

    def cubic(x):
        x = np.asarray(x)[:, None, None]
        return coef[0] + coef[1] * x + coef[2] * x**2 + coef[3] * x**3

    tm = TransferMatrix(w, cubic(w), outputs=("Fy", "Fz"), inputs=("y", "z", "theta"))
    wq = np.linspace(w[0], w[-1], 333)
    scale = np.abs(cubic(wq)).max()
    # round-off of the spline solve on a 40-point grid: observed 3.4e-16 of the values inside,
    # 5.0e-15 when extrapolating; 5e-15 and 5e-14
    np.testing.assert_allclose(tm.at(wq), cubic(wq), rtol=0, atol=5e-15 * scale)
    wx = np.array([w[0] - 0.5, w[-1] + 0.5])
    np.testing.assert_allclose(tm.at(wx, extrapolate=True), cubic(wx), rtol=0, atol=5e-14 * scale)


def test_at_accuracy_on_rational_function():
    """Cubic spline error against the closed form, with the error bound as tolerance.

    Hall & Meyer (1976): a cubic spline interpolant with exact end slopes satisfies
    |f - s| <= 5/384 h^4 max|f''''| for each real function; applied to the real and the
    imaginary part this gives |H - s| <= sqrt(2) 5/384 h^4 max|H''''|. The not-a-knot end
    conditions used here change the error only by an end correction that decays by a
    factor (2 - sqrt 3) ~ 0.27 per interval, so the bound is checked 4 intervals away
    from the ends; over the whole band the error must fall like h^4 (ratio 16 when h
    halves; > 12 accepted for the pre-asymptotic regime).
    """
    band = TAU * 90.0
    max_err = []
    for n in (276, 551, 1101):
        tm = make_tm(n=n)
        h = tm.omega[1] - tm.omega[0]
        wq = np.linspace(0.0, band, 20 * n)  # between and at the samples
        err = np.abs(tm.at(wq) - analytic(wq))
        bound = math.sqrt(2.0) * 5.0 / 384.0 * h**4 * fourth_derivative_bound(np.linspace(0.0, band, 100 * n))
        inner = (wq >= tm.omega[4]) & (wq <= tm.omega[-5])
        assert np.all(err[inner].max(axis=0) <= bound), (n, (err[inner].max(axis=0) / bound).max())
        max_err.append(err.max())
    ratios = np.array(max_err[:-1]) / np.array(max_err[1:])
    assert np.all(ratios > 12.0), ratios


def test_at_band_limits():
    tm = make_tm(n=11, f_max=10.0)
    lo, hi = tm.band
    with pytest.raises(ValueError, match=r"omega = .* lies outside the sampled band.*extrapolate=True"):
        tm.at([hi * 1.01])
    with pytest.raises(ValueError, match="outside"):
        tm.at(-1.0)
    # an end point recomputed with rounding (a few ulps beyond) counts as inside
    edge = np.nextafter(np.nextafter(hi, np.inf), np.inf)
    np.testing.assert_array_equal(tm.at([edge]), tm.at([hi]))
    assert tm.at(hi * 1.01, extrapolate=True).shape == (1, 6, 6)
    # any order of the query points
    q = np.array([30.0, 5.0, 12.0])
    np.testing.assert_array_equal(tm.at(q)[1], tm.at([5.0])[0])


def test_resample_records_provenance():
    tm = make_tm(n=101)
    w2 = np.linspace(10.0, 500.0, 37)
    r = tm.resample(w2)
    np.testing.assert_array_equal(r.H, tm.at(w2))
    assert r.provenance["resampled_from"]["n_freq"] == 101
    assert "cubic spline" in r.provenance["resampled_from"]["interpolation"]


# ---------------------------------------------------------------------------------------
# the error metric
# ---------------------------------------------------------------------------------------
def test_relative_error_of_known_perturbation():
    ref = make_tm(n=301)
    rng = np.random.default_rng(5)
    delta = 10.0 ** rng.uniform(-6, -1, (6, 6)) * np.exp(1j * rng.uniform(0, TAU, (6, 6)))
    pert = TransferMatrix(ref.omega, ref.H * (1.0 + delta[None]))
    err = pert.relative_error(ref)
    assert isinstance(err, SpectrumError)
    # max_k |delta H| / max_k |H| = |delta| for a constant factor. Rounding H (1 + delta)
    # costs ~eps |H| before the subtraction, i.e. ~eps in the metric's own (relative) units,
    # hence the absolute tolerance of a few eps next to the round-off rtol.
    np.testing.assert_allclose(err.relative, np.abs(delta), rtol=1e-14, atol=4 * np.finfo(float).eps)
    np.testing.assert_allclose(err.scale, np.abs(ref.H).max(axis=0), rtol=0)
    i, j = np.unravel_index(np.argmax(np.abs(delta)), delta.shape)
    assert err.worst_entry == (HUB_LOADS[i], HUB_DOFS[j])
    assert err.max() == pytest.approx(np.abs(delta).max(), rel=1e-14, abs=4 * np.finfo(float).eps)
    assert err.entry("My", "theta") == pytest.approx(abs(delta[4, 4]), rel=1e-14, abs=4 * np.finfo(float).eps)
    assert "Fx" in err.table() and "max=" in repr(err)


def test_relative_error_matches_labels_not_positions():
    ref = make_tm(n=51)
    mine = ref.select(outputs=("Mz", "Fy"), inputs=("psi", "y"))
    mine = TransferMatrix(mine.omega, mine.H * 1.01, outputs=mine.outputs, inputs=mine.inputs)
    err = mine.relative_error(ref)  # reference has all 36 entries in another order
    assert err.outputs == ("Mz", "Fy") and err.inputs == ("psi", "y")
    np.testing.assert_allclose(err.relative, 0.01, rtol=5e-14)  # observed 4.9e-15
    with pytest.raises(ValueError, match=r"other: reference lacks label\(s\) \['Fx', 'Fz'"):
        ref.relative_error(mine)


def test_relative_error_on_different_grids():
    # identified spectra on a midpoint grid against a reference on the 1101-point grid:
    # the reference is interpolated, so the metric equals the interpolation error, which
    # the cubic spline bound limits (see test_at_accuracy_on_rational_function)
    ref = make_tm(n=1101)
    h = ref.omega[1] - ref.omega[0]
    w_mid = ref.omega[4:-5] + 0.5 * h
    exact = TransferMatrix(w_mid, analytic(w_mid))
    err = exact.relative_error(ref)
    bound = math.sqrt(2.0) * 5.0 / 384.0 * h**4 * fourth_derivative_bound(np.linspace(0, TAU * 90, 100000))
    assert np.all(err.absolute <= bound)
    assert err.max() < 1e-6  # observed 2.2e-7: the 1101-point grid is far finer than the spectra need
    with pytest.raises(ValueError, match="other: cannot interpolate the reference"):
        make_tm(n=11, f_max=100.0).relative_error(ref)
    # explicit common grid inside both bands
    e2 = make_tm(n=11, f_max=100.0).relative_error(ref, omega=np.linspace(1.0, 500.0, 50))
    assert e2.omega.shape == (50,)


def test_relative_error_zero_reference_entries():
    w = np.linspace(0.0, 10.0, 5)
    H = np.ones((5, 1, 2), complex)
    H[:, 0, 1] = 0.0
    ref = TransferMatrix(w, H, outputs=("Fx",), inputs=("x", "phi"))
    same = TransferMatrix(w, H, outputs=("Fx",), inputs=("x", "phi"))
    assert np.all(same.relative_error(ref).relative == 0.0)
    H2 = H.copy()
    H2[:, 0, 1] = 1e-12
    e = TransferMatrix(w, H2, outputs=("Fx",), inputs=("x", "phi")).relative_error(ref)
    assert e.relative[0, 1] == np.inf and e.worst_entry == ("Fx", "phi")
    assert e.max() == np.inf
    assert e.max(ignore_small=1e-9) == 0.0  # entry zero by symmetry skipped


# ---------------------------------------------------------------------------------------
# pickling and files
# ---------------------------------------------------------------------------------------
def rich_tm(**kw) -> TransferMatrix:
    prov = {
        "model": propeller("flap", incidence_deg=5.0),
        "method": "pulse",
        "settings": {
            "amplitude": 1e-6,
            "record_s": 12.5,
            "mirror": True,
            "window": None,
            "band_hz": (0.0, 90.0),
        },
    }
    return make_tm(n=1101, operating_point=operating_point(), provenance=prov, **kw)


def test_pickle_round_trip():
    tm = rich_tm()
    tm.at([1.0])  # populate the cached spline: it must not get in the way
    tm2 = pickle.loads(pickle.dumps(tm))
    assert tm2.identical(tm)
    assert not tm2.H.flags.writeable and not tm2.omega.flags.writeable
    np.testing.assert_array_equal(tm2.at([3.0]), tm.at([3.0]))


def test_save_load_round_trip_exact(tmp_path):
    tm = rich_tm()
    path = tmp_path / "tm.h5"
    tm.save(path)
    back = TransferMatrix.load(path)
    assert back.omega.tobytes() == tm.omega.tobytes()
    assert back.H.tobytes() == tm.H.tobytes()
    assert back.outputs == tm.outputs and back.inputs == tm.inputs
    assert type(back.operating_point) is OperatingPoint and back.operating_point == tm.operating_point
    assert back.provenance == tm.provenance
    assert back.provenance["model"] == propeller("flap", incidence_deg=5.0)
    assert back.identical(tm)
    assert os.listdir(tmp_path) == ["tm.h5"]


def test_save_load_subset_without_metadata(tmp_path):
    w = np.array([0.5, 1.0, 7.0])
    tm = TransferMatrix(w, analytic(w, 2, 2), outputs=("Mz", "Fy"), inputs=("psi", "y"))
    tm.save(tmp_path / "s.h5")
    back = TransferMatrix.load(str(tmp_path / "s.h5"))
    assert back.identical(tm) and back.operating_point is None


def test_file_layout(tmp_path):
    path = tmp_path / "tm.h5"
    make_tm(n=5).select(outputs=("Fy", "My"), inputs=("y", "theta")).save(path)
    with h5py.File(path, "r") as f:  # plain h5py, as another tool would read it
        assert f.attrs["whirlrom_kind"] == "TransferMatrix"
        assert int(f.attrs["schema_version"]) == SCHEMA_VERSION
        assert f["omega"].attrs["units"] == "rad/s"
        assert f["H"].shape == (5, 2, 2, 2)
        assert f["H"].attrs["units"].tolist() == [["N/m", "N/rad"], ["N m/m", "N m/rad"]]
        assert [s.decode() for s in f["outputs"][()]] == ["Fy", "My"]


@pytest.fixture
def saved(tmp_path):
    path = tmp_path / "tm.h5"
    make_tm(n=21, operating_point=operating_point()).save(path)
    return path


def test_load_wrong_kind(tmp_path):
    path = tmp_path / "rom.h5"
    with wio.write_file(path, "PropellerROM", 1) as f:
        wio.write_array(f, "A", np.eye(2), units="1/s")
    with pytest.raises(wio.FileKindError, match="'PropellerROM' file, expected a 'TransferMatrix'"):
        TransferMatrix.load(path)


def test_load_newer_schema(saved):
    with h5py.File(saved, "a") as f:
        f.attrs["schema_version"] = np.int64(SCHEMA_VERSION + 1)
    with pytest.raises(wio.SchemaVersionError, match="newer.*upgrade whirlrom"):
        TransferMatrix.load(saved)


def test_load_missing_schema(saved):
    with h5py.File(saved, "a") as f:
        del f.attrs["schema_version"]
    with pytest.raises(wio.SchemaVersionError, match="schema_version"):
        TransferMatrix.load(saved)


def test_load_missing_dataset(saved):
    with h5py.File(saved, "a") as f:
        del f["H"]
    with pytest.raises(wio.MissingDataError, match="/H is missing"):
        TransferMatrix.load(saved)


def test_load_shape_mismatch(saved):
    with h5py.File(saved, "a") as f:
        h = f["H"][()]
        attrs = dict(f["H"].attrs)
        del f["H"]
        f["H"] = h[:-1]
        f["H"].attrs.update(attrs)
    reseal(saved)  # past the checksum, as for a file written before checksums existed
    with pytest.raises(wio.ShapeMismatchError, match=r"/H has shape \(20, 6, 6\), expected .* \(21, 6, 6\)"):
        TransferMatrix.load(saved)


def test_load_wrong_units(saved):
    with h5py.File(saved, "a") as f:
        f["omega"].attrs["units"] = "Hz"
    with pytest.raises(wio.InvalidContentError, match="units 'Hz' found, expected 'rad/s'"):
        TransferMatrix.load(saved)


def test_load_invalid_content(saved):
    with h5py.File(saved, "a") as f:
        f["omega"][3] = 0.0  # unsorted now
    reseal(saved)
    with pytest.raises(wio.InvalidContentError, match="omega must be strictly increasing"):
        TransferMatrix.load(saved)


def test_load_corrupt_and_truncated(saved, tmp_path):
    data = saved.read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: len(data) // 3])
    with pytest.raises(wio.CorruptFileError, match="truncated") as exc:
        TransferMatrix.load(cut)
    assert str(cut) in str(exc.value)
    noise = tmp_path / "noise.h5"
    noise.write_bytes(np.random.default_rng(2).integers(0, 256, len(data), dtype=np.uint8).tobytes())
    with pytest.raises(wio.CorruptFileError, match="not a readable HDF5 file"):
        TransferMatrix.load(noise)


def test_failed_save_keeps_old_file(tmp_path, monkeypatch):
    path = tmp_path / "tm.h5"
    old = make_tm(n=21, provenance={"method": "old"})
    old.save(path)
    real = h5py.Group.create_dataset
    calls = {"n": 0}

    def flaky(self, *args, **kwargs):  # fails on H, after omega was written
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError("simulated disk failure")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", flaky)
    with pytest.raises(OSError, match="simulated"):
        make_tm(n=31, provenance={"method": "new"}).save(path)
    monkeypatch.undo()
    assert TransferMatrix.load(path).identical(old)
    assert os.listdir(tmp_path) == ["tm.h5"]


def test_take_keeps_the_samples_labels_and_provenance():
    w = np.linspace(0.0, 10.0, 11)
    H = (np.arange(11)[:, None, None] * (1 + 1j)) * np.ones((11, 2, 2))
    tm = TransferMatrix(w, H, outputs=("Fy", "My"), inputs=("y", "theta"), provenance={"method": "test"})
    sub = tm.take(np.array([0, 3, 10]))
    assert np.array_equal(sub.omega, w[[0, 3, 10]]) and np.array_equal(sub.H, H[[0, 3, 10]])
    assert (sub.outputs, sub.inputs, sub.provenance["method"]) == (tm.outputs, tm.inputs, "test")
    with pytest.raises(TypeError, match="indices"):
        tm.take(np.array([0.0, 1.0]))
