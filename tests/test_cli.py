"""The command line: a propeller of one's own from a TOML file to a flutter result, checked
against the Python API and against an independent strip-theory calculation; output paths
checked before any work; exit codes; Ctrl-C; the report of result files."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import whirlrom
from whirlrom import cli
from whirlrom import reference as ref
from whirlrom.config import load_config
from whirlrom.identification import Harmonic

ROOT = Path(__file__).resolve().parents[1]

# A propeller that is not the reference: 4 blades, R = 1.2 m, c = 0.15 m, its own pylon.
OWN = """\
[propeller]
n_blades = 4
tip_radius = 1.2
hub_radius = 0.25
chord = 0.15
n_strips = 8
design_advance_ratio = 0.7

[propeller.blade]
kind = "rigid"

[operating_point]
airspeed = 105.0
rotor_speed = 125.0

[model]
aero = "{aero}"

[structure]
kind = "pylon"
pivot_distance = 0.9
inertia_pitch = 50.0
inertia_yaw = 50.0
pitch_frequency_hz = 4.0
yaw_frequency_hz = 4.5
polar_inertia = 3.0

[sweep]
method = "exact"
rpm = [{rpm}]
flutter_rtol = 1e-12
"""
RPM = (300.0, 450.0, 600.0, 750.0, 900.0, 1050.0, 1200.0, 1350.0, 1500.0)


def _write(tmp_path, aero="wagner", rpm=RPM, name="own.toml", text=None):
    path = tmp_path / name
    path.write_text(
        text if text is not None else OWN.format(aero=aero, rpm=", ".join(repr(float(x)) for x in rpm))
    )
    return path


def _api_case(aero, rpm=RPM):
    """The same case built by hand with the Python API."""
    prop = whirlrom.Propeller(
        n_blades=4,
        tip_radius=1.2,
        hub_radius=0.25,
        chord=0.15,
        n_strips=8,
        design_advance_ratio=0.7,
        blade=whirlrom.RigidBlade(),
    )
    pylon = whirlrom.Pylon2DOF(
        pivot_distance=0.9,
        inertia_pitch=50.0,
        inertia_yaw=50.0,
        stiffness_pitch=50.0 * (2 * math.pi * 4.0) ** 2,
        stiffness_yaw=50.0 * (2 * math.pi * 4.5) ** 2,
        polar_inertia=3.0,
    )
    return whirlrom.WhirlCase(
        propeller=prop,
        structure=pylon,
        aero=aero,
        advance_ratio=105.0 / (125.0 * 1.2),
        rotor_speeds=tuple(r * math.pi / 30 for r in rpm),
        name="own",
    )


# ---------------------------------------------------------------------------------------------
# a propeller of one's own: file -> whirlrom sweep -> file, against the Python API
# ---------------------------------------------------------------------------------------------
def test_sweep_of_own_propeller_equals_the_python_api(tmp_path, capsys):
    cfg = _write(tmp_path)
    out = tmp_path / "res" / "own.h5"
    out.parent.mkdir()
    fig = tmp_path / "res" / "own.png"
    assert cli.main(["sweep", str(cfg), "-o", str(out), "--plot", str(fig)]) == 0
    printed = capsys.readouterr().out
    got = whirlrom.FlutterSweep.load(out)
    api = whirlrom.flutter_sweep(_api_case("wagner"), method="exact", flutter_rtol=1e-12)
    assert got.onset is not None and api.onset is not None
    # the same computation on the same inputs: identical numbers
    assert got.onset.rotor_speed == api.onset.rotor_speed
    assert got.onset.frequency_hz == api.onset.frequency_hz
    assert got.onset.mode == api.onset.mode == "backward whirl"
    assert np.array_equal(got.eigenvalues, api.eigenvalues, equal_nan=True)
    assert np.array_equal(got.airspeeds, api.airspeeds)
    assert f"{api.onset.rotor_speed:.6g} rad/s" in printed
    assert fig.exists() and fig.stat().st_size > 1000
    assert sorted(p.name for p in out.parent.iterdir()) == ["own.h5", "own.png"]  # no temporary files


def test_several_methods_write_one_file_each(tmp_path):
    cfg = _write(
        tmp_path,
        text=OWN.format(aero="wagner", rpm="600.0, 1200.0, 1500.0").replace(
            'method = "exact"', 'methods = ["exact", "houbolt_reed"]'
        ),
    )
    assert cli.main(["sweep", str(cfg), "-o", str(tmp_path / "s.h5"), "-q"]) == 0
    a = whirlrom.FlutterSweep.load(tmp_path / "s_exact.h5")
    b = whirlrom.FlutterSweep.load(tmp_path / "s_houbolt_reed.h5")
    assert (a.method, b.method) == ("exact", "houbolt_reed")
    assert not (tmp_path / "s.h5").exists()


# ---------------------------------------------------------------------------------------------
# the quasi-steady flutter point against an independent strip-theory calculation
# ---------------------------------------------------------------------------------------------
def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _strip_hub_loads(X, Xd, t, g):
    """Hub loads (Fx..Mz) of rigid massless blades in quasi-steady strip theory, written from
    the physics alone: strip velocity relative to the air, lift 1/2 rho W c dr a alpha normal to
    the relative wind, moments about the hub centre. Hub rotation to first order (R = I + [r x]),
    which is all the derivatives at rest need."""
    N, r, dr, c, pitch, a = g["N"], g["r"], g["dr"], g["c"], g["pitch"], g["a"]
    V, Om, rho = g["V"], g["Om"], g["rho"]
    R = np.eye(3) + _skew(X[3:])
    Rd = _skew(Xd[3:])
    ex = np.array([1.0, 0.0, 0.0])
    az = Om * t + 2.0 * math.pi * np.arange(N) / N
    e_r = np.stack([np.zeros(N), np.cos(az), np.sin(az)], axis=1)
    e_t = np.stack([np.zeros(N), -np.sin(az), np.cos(az)], axis=1)
    normal = R @ ex
    tangent = e_t @ R.T
    arm = r[None, :, None] * e_r[:, None, :]
    pos = arm @ R.T
    vel = Xd[:3] + V * ex + arm @ Rd.T + Om * (r[None, :, None] * e_t[:, None, :]) @ R.T
    u_n = vel @ normal
    u_t = np.einsum("bsi,bi->bs", vel, tangent)
    W = np.hypot(u_n, u_t)
    alpha = pitch[None, :] - np.arctan2(u_n, u_t)
    q = 0.5 * rho * W * c * dr * a * alpha
    f = q[..., None] * (u_t[..., None] * normal - u_n[..., None] * tangent[:, None, :])
    return np.concatenate([f.sum(axis=(0, 1)), np.cross(pos, f).sum(axis=(0, 1))])


def _strip_derivatives(g, t=0.0, h=1e-3):
    """dF/dX and dF/dX' (6 x 6) by the fourth-order central difference (h = 1e-3 m, rad, m/s,
    rad/s: truncation and round-off balance there, see the time-invariance test)."""
    A0, A1, z = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros(6)
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        A0[:, j] = (
            8 * (_strip_hub_loads(e, z, t, g) - _strip_hub_loads(-e, z, t, g))
            - (_strip_hub_loads(2 * e, z, t, g) - _strip_hub_loads(-2 * e, z, t, g))
        ) / (12 * h)
        A1[:, j] = (
            8 * (_strip_hub_loads(z, e, t, g) - _strip_hub_loads(z, -e, t, g))
            - (_strip_hub_loads(z, 2 * e, t, g) - _strip_hub_loads(z, -2 * e, t, g))
        ) / (12 * h)
    return A0, A1


def _strip_case(Om):
    R, rh, ns, Jd = 1.2, 0.25, 8, 0.7
    dr = (R - rh) / ns
    r = rh + dr * (np.arange(ns) + 0.5)
    J = 105.0 / (125.0 * R)
    return dict(
        N=4, r=r, dr=dr, c=0.15, pitch=np.arctan(Jd * R / r), a=2 * math.pi, V=J * Om * R, Om=Om, rho=1.225
    )


def _pylon_eigenvalues(Om):
    """The pitch/yaw pylon (y = a psi, z = -a theta, gyroscopic J_p Omega) with the strip loads."""
    A0, A1 = _strip_derivatives(_strip_case(Om))
    a, I_, Jp = 0.9, 50.0, 3.0
    Phi = np.zeros((6, 2))
    Phi[1, 1], Phi[2, 0], Phi[4, 0], Phi[5, 1] = a, -a, 1.0, 1.0
    K = np.diag([I_ * (2 * math.pi * 4.0) ** 2, I_ * (2 * math.pi * 4.5) ** 2])
    G = Jp * Om * np.array([[0.0, 1.0], [-1.0, 0.0]])
    Mi = np.eye(2) / I_
    A = np.block(
        [[np.zeros((2, 2)), np.eye(2)], [-Mi @ (K - Phi.T @ A0 @ Phi), -Mi @ (G - Phi.T @ A1 @ Phi)]]
    )
    return np.linalg.eigvals(A)


def test_strip_derivatives_are_time_invariant():
    """For N = 4 the summed strip loads' derivatives do not depend on the azimuth (the premise of
    the time-invariant check below)."""
    A0a, A1a = _strip_derivatives(_strip_case(120.0), t=0.0)
    A0b, A1b = _strip_derivatives(_strip_case(120.0), t=0.0123)
    # observed 5e-13 and 6e-12 (finite-difference error of the fourth-order stencil)
    assert np.max(np.abs(A0a - A0b)) < 5e-12 * np.max(np.abs(A0a))
    assert np.max(np.abs(A1a - A1b)) < 5e-11 * np.max(np.abs(A1a))


def test_quasi_steady_flutter_point_against_independent_strip_theory(tmp_path):
    cfg = _write(tmp_path, aero="quasi-steady")
    out = tmp_path / "qs.h5"
    assert cli.main(["sweep", str(cfg), "-o", str(out), "-q"]) == 0
    onset = whirlrom.FlutterSweep.load(out).onset

    def growth(Om):
        return float(_pylon_eigenvalues(Om).real.max())

    speeds = np.array(RPM) * math.pi / 30
    g = [growth(om) for om in speeds]
    k = next(i for i in range(len(g) - 1) if g[i] < 0 <= g[i + 1])
    om_f = brentq(growth, speeds[k], speeds[k + 1], xtol=1e-13, rtol=1e-15)
    lam = _pylon_eigenvalues(om_f)
    f_hz = abs(lam[np.argmax(lam.real)].imag) / (2 * math.pi)
    # observed 1.1e-12 (rotor speed, airspeed: the root finds' own tolerance, 1e-12) and 6e-14
    # (frequency); the independent side's finite-difference derivatives are good to ~6e-12
    assert onset.rotor_speed == pytest.approx(om_f, rel=5e-12)
    assert onset.airspeed == pytest.approx(_strip_case(om_f)["V"], rel=5e-12)
    assert onset.frequency_hz == pytest.approx(f_hz, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# output paths are checked before any work
# ---------------------------------------------------------------------------------------------
@pytest.fixture
def no_work(monkeypatch):
    def forbidden(*a, **k):
        raise AssertionError("the command started working before checking its output paths")

    monkeypatch.setattr("whirlrom.studies.sweep.flutter_sweep", forbidden)
    monkeypatch.setattr("whirlrom.identification.identify", forbidden)
    return forbidden


@pytest.mark.parametrize(
    "target, option, words",
    [
        ("missing_dir/out.h5", "-o", ["-o/--output", "does not exist"]),
        ("adir", "-o", ["-o/--output", "is a directory"]),
        ("out.txt", "-o", ["-o/--output", ".h5"]),
        ("afile/out.h5", "-o", ["-o/--output", "not a directory"]),
        ("fig.xyz", "--plot", ["--plot", "figure extension"]),
        ("missing_dir/fig.png", "--plot", ["--plot", "does not exist"]),
    ],
)
def test_bad_output_paths_are_refused_before_work(tmp_path, capsys, no_work, target, option, words):
    cfg = _write(tmp_path)
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    args = ["sweep", str(cfg), "-o", str(tmp_path / "ok.h5")]
    if option == "-o":
        args[3] = str(tmp_path / target)
    else:
        args += ["--plot", str(tmp_path / target)]
    assert cli.main(args) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "ok.h5").exists()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_directory_is_refused(tmp_path, capsys, no_work):
    cfg = _write(tmp_path)
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert cli.main(["sweep", str(cfg), "-o", str(ro / "x.h5")]) == cli.EXIT_USAGE
        assert "not writable" in capsys.readouterr().err
    finally:
        ro.chmod(0o700)


def test_identify_output_checked_first(tmp_path, capsys, no_work):
    assert cli.main(["identify", "-o", str(tmp_path / "nodir" / "s.h5")]) == cli.EXIT_USAGE
    assert "does not exist" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# exit codes and messages
# ---------------------------------------------------------------------------------------------
def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"whirlrom {whirlrom.__version__}"


def test_configuration_error_exits_2_naming_the_key(tmp_path, capsys, no_work):
    cfg = _write(
        tmp_path,
        text=OWN.format(aero="wagner", rpm="300.0, 600.0").replace(
            "rotor_speed = 125.0", 'rotor_speed = "fast"'
        ),
    )
    assert cli.main(["sweep", str(cfg), "-o", str(tmp_path / "x.h5")]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert f"{cfg}:14: [operating_point] rotor_speed: expected a number" in err


def test_usage_errors_exit_2(tmp_path, capsys, no_work):
    assert cli.main(["sweep"]) == cli.EXIT_USAGE  # argparse: missing arguments
    capsys.readouterr()
    assert cli.main(["nonsense"]) == cli.EXIT_USAGE
    capsys.readouterr()
    cfg = _write(tmp_path)
    assert cli.main(["sweep", str(cfg), "-o", str(tmp_path / "x.h5"), "--method", "exakt"]) == cli.EXIT_USAGE
    assert "--method" in capsys.readouterr().err
    # --blade/--aero/--incidence-deg describe the reference case: refused with a TOML file
    assert cli.main(["identify", str(cfg), "--blade", "flap", "-o", str(tmp_path / "s.h5")]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "--blade" in err and "[propeller.blade]" in err
    assert (
        cli.main(
            [
                "identify",
                str(cfg),
                "--aero",
                "quasi-steady",
                "--incidence-deg",
                "2",
                "-o",
                str(tmp_path / "s.h5"),
            ]
        )
        == cli.EXIT_USAGE
    )
    err = capsys.readouterr().err
    assert "--aero" in err and "--incidence-deg" in err
    assert cli.main(["identify", "--rpm", "-5", "-o", str(tmp_path / "s.h5")]) == cli.EXIT_USAGE
    assert "--rpm" in capsys.readouterr().err
    assert cli.main(["report", str(cfg)]) == cli.EXIT_USAGE  # not an HDF5 file
    assert str(cfg) in capsys.readouterr().err


def test_failed_computation_exits_1_and_interrupt_130(tmp_path, capsys, monkeypatch):
    cfg = _write(tmp_path)
    out = tmp_path / "x.h5"

    def fails(*a, **k):
        raise np.linalg.LinAlgError("eigenvalues did not converge")

    monkeypatch.setattr("whirlrom.studies.sweep.flutter_sweep", fails)
    assert cli.main(["sweep", str(cfg), "-o", str(out)]) == cli.EXIT_FAILED
    err = capsys.readouterr().err
    assert "failed: LinAlgError: eigenvalues did not converge" in err and "Traceback" not in err

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("whirlrom.studies.sweep.flutter_sweep", interrupted)
    assert cli.main(["sweep", str(cfg), "-o", str(out)]) == cli.EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# Ctrl-C in a real process
# ---------------------------------------------------------------------------------------------
def _interrupt(args, ready: str, delay: float, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    # SIGINT as a terminal sends it; the default disposition even if this process ignores it
    proc = subprocess.Popen(
        [sys.executable, "-m", "whirlrom.cli", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    lines = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:
        line = proc.stderr.readline()
        lines.append(line)
        if ready in line or not line:
            break
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, "".join(lines) + err


@pytest.mark.parametrize("delay", [0.3, 1.0])
def test_sigint_during_a_sweep(tmp_path, delay):
    rpm = tuple(np.linspace(300.0, 1500.0, 241))  # a few seconds of work
    cfg = _write(tmp_path, rpm=rpm)
    results = tmp_path / "results"
    results.mkdir()
    rc, err = _interrupt(
        ["sweep", str(cfg), "-o", str(results / "own.h5"), "--plot", str(results / "own.png")],
        "method exact",
        delay,
        tmp_path,
    )
    assert rc == cli.EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "interrupted" in err
    assert list(results.iterdir()) == []


@pytest.mark.slow
def test_sigint_during_pulse_identification(tmp_path):
    """An interrupt while CVODES integrates (CasADi reports it as CV_RHSFUNC_FAIL) stays an
    interrupt, not 'the right-hand side ... became non-finite'."""
    results = tmp_path / "results"
    results.mkdir()
    rc, err = _interrupt(
        ["identify", "--blade", "flap", "--dofs", "all", "-o", str(results / "s.h5")],
        "pulse identification",
        1.5,
        tmp_path,
    )
    assert rc == cli.EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "non-finite" not in err
    assert list(results.iterdir()) == []


# ---------------------------------------------------------------------------------------------
# identify: the airspeed that follows --rpm, the harmonic duration estimate
# ---------------------------------------------------------------------------------------------
def test_rpm_moves_along_the_advance_ratio_and_says_so(tmp_path, capsys):
    out = tmp_path / "s.h5"
    assert (
        cli.main(["identify", "--rpm", "1500", "-o", str(out), "--n-frequencies", "64", "--f-max-hz", "20"])
        == 0
    )
    err = capsys.readouterr().err
    om = 1500 * math.pi / 30
    V = ref.ADVANCE_RATIO * om * ref.TIP_RADIUS
    assert "airspeed follows the advance ratio" in err and f"{V:.6g} m/s" in err
    op = whirlrom.TransferMatrix.load(out).operating_point
    assert op.rotor_speed == pytest.approx(om, rel=1e-15) and op.airspeed == pytest.approx(V, rel=1e-15)
    assert (
        cli.main(
            [
                "identify",
                "--rpm",
                "1500",
                "--airspeed",
                "80",
                "-o",
                str(out),
                "--n-frequencies",
                "64",
                "--f-max-hz",
                "20",
            ]
        )
        == 0
    )
    assert "advance ratio" not in capsys.readouterr().err
    assert whirlrom.TransferMatrix.load(out).operating_point.airspeed == 80.0


def test_harmonic_announces_its_duration_and_equals_identify(tmp_path, capsys):
    """The command line runs the harmonic identification in chunks after one timed run; the
    frequencies are independent, so the spectra equal one identify() call."""
    cfg = _write(tmp_path, aero="quasi-steady")
    out = tmp_path / "h.h5"
    assert (
        cli.main(
            [
                "identify",
                str(cfg),
                "--method",
                "harmonic",
                "--n-frequencies",
                "5",
                "--f-max-hz",
                "20",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    err = capsys.readouterr().err
    assert "5 frequencies x 2 perturbed DOFs (y, theta) = 10 simulations" in err and "takes about" in err
    tm = whirlrom.TransferMatrix.load(out)
    conf = load_config(cfg)
    w = np.linspace(0.0, 2 * math.pi * 20.0, 5)
    direct = whirlrom.identify(
        whirlrom.PropellerModel(conf.propeller, conf.aero),
        conf.operating_point,
        excitation=Harmonic(omega=w),
    )
    assert np.array_equal(tm.H, direct.H)
    assert tm.provenance["method"] == "harmonic"
    assert tm.provenance["diagnostics"]["n_simulations"] == direct.provenance["diagnostics"]["n_simulations"]


def test_no_progress_bars_when_not_a_terminal(tmp_path, capsys):
    cfg = _write(tmp_path, rpm=(600.0, 1200.0))
    assert cli.main(["sweep", str(cfg), "-o", str(tmp_path / "a.h5")]) == 0
    err = capsys.readouterr().err
    assert "whirlrom sweep:" in err and "it/s" not in err and "%|" not in err
    assert cli.main(["sweep", str(cfg), "-o", str(tmp_path / "b.h5"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------------------------------
# report
# ---------------------------------------------------------------------------------------------
def test_report_of_every_result_kind(tmp_path, capsys):
    cfg = _write(tmp_path, rpm=(600.0, 900.0, 1200.0, 1500.0))
    sweep = tmp_path / "sweep.h5"
    assert cli.main(["sweep", str(cfg), "-o", str(sweep), "-q"]) == 0
    spectra, rom = tmp_path / "s.h5", tmp_path / "r.h5"
    assert cli.main(["identify", str(cfg), "-o", str(spectra), "--n-frequencies", "201", "-q"]) == 0
    assert cli.main(["fit", str(spectra), "-o", str(rom), "-q"]) == 0
    capsys.readouterr()
    assert cli.main(["report", str(sweep), str(spectra), str(rom)]) == 0
    text = capsys.readouterr().out
    onset = whirlrom.FlutterSweep.load(sweep).onset
    r = whirlrom.PropellerROM.load(rom)
    for needle in (
        "kind:      FlutterSweep (schema 1)",
        f"{onset.rotor_speed:.8g} rad/s",
        "backward whirl",
        "kind:      TransferMatrix",
        "H[201, 6, 4]",
        "0..90 Hz",
        "pulse",
        "rigid",
        "kind:      PropellerROM",
        f"{r.n_states} states",
        f"whirlrom {whirlrom.__version__}",
    ):
        assert needle in text, needle


def test_report_of_an_unknown_kind_lists_its_datasets(tmp_path, capsys):
    from whirlrom import io as wio

    path = tmp_path / "other.h5"
    with wio.write_file(path, "SomethingNew", 3) as f:
        wio.write_array(f, "values", np.arange(4.0), units="m")
    assert cli.main(["report", str(path)]) == 0
    text = capsys.readouterr().out
    assert "SomethingNew (schema 3)" in text and "values: shape (4,)" in text and "units m" in text


# ---------------------------------------------------------------------------------------------
# the demo's completeness flag
# ---------------------------------------------------------------------------------------------
def test_interrupted_demo_says_so_and_stops(tmp_path, monkeypatch):
    from whirlrom.studies import demo, figures

    calls = []

    def spectra(blade, **kw):
        calls.append(blade)
        if blade == "flap":
            raise KeyboardInterrupt
        raise RuntimeError("a failing stage")  # reported, the demo goes on

    monkeypatch.setattr(figures, "spectra_comparison", spectra)
    monkeypatch.setattr(figures, "sweep_comparison", lambda *a, **k: pytest.fail("the demo did not stop"))
    with pytest.raises(KeyboardInterrupt):
        demo.run_demo(tmp_path, quick=True, progress=False)
    assert calls == ["rigid", "flap"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and summary["interrupted"] is True
    assert summary["interrupted_stage"] == "spectra flap"
    assert "spectra rigid" in summary["errors"]
    assert "INTERRUPTED" in (tmp_path / "summary.txt").read_text()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_completed_demo_is_marked_complete(tmp_path, monkeypatch):
    from whirlrom.studies import demo, figures

    def fails(*a, **k):
        raise RuntimeError("no numerics in this test")

    monkeypatch.setattr(figures, "spectra_comparison", fails)
    monkeypatch.setattr(figures, "sweep_comparison", fails)
    res = demo.run_demo(tmp_path, quick=True, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is True and summary["interrupted"] is False
    assert len(summary["errors"]) == 4 and res.summary == summary


# ---------------------------------------------------------------------------------------------
# whirlrom map on a propeller of one's own
# ---------------------------------------------------------------------------------------------
MAP = """
[map]
method = "exact"
x = { name = "pitch_frequency_hz", start = 3.0, stop = 6.0, num = 3 }
y = { name = "yaw_frequency_hz", values = [3.5, 5.0] }
"""


def test_map_of_own_propeller_equals_the_python_api(tmp_path, capsys):
    cfg = _write(tmp_path, text=OWN.format(aero="wagner", rpm="600.0, 1200.0") + MAP)
    out, fig = tmp_path / "map.h5", tmp_path / "map.png"
    assert cli.main(["map", str(cfg), "-o", str(out), "--plot", str(fig), "-q"]) == 0
    got = whirlrom.StabilityMap.load(out)
    case = _api_case("wagner").replace(nominal_rotor_speed=125.0)
    # the operating point the file gives is held fixed on the map
    api = whirlrom.stability_map(
        case,
        pitch_frequency_hz=[3.0, 4.5, 6.0],
        yaw_frequency_hz=[3.5, 5.0],
        rotor_speed=125.0,
        airspeed=105.0,
        density=1.225,
        method="exact",
    )
    assert np.array_equal(got.damping, api.damping)
    assert got.shape == (2, 3) and fig.stat().st_size > 1000
    capsys.readouterr()
    assert cli.main(["report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "kind:      StabilityMap" in text and "exact" in text


def test_map_names_checked_against_the_structure(tmp_path, capsys):
    text = OWN.format(aero="wagner", rpm="600.0, 1200.0") + MAP.replace("pitch_frequency_hz", "pitch_freq")
    cfg = _write(tmp_path, text=text)
    assert cli.main(["map", str(cfg), "-o", str(tmp_path / "m.h5")]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    line = text.splitlines().index(next(ln for ln in text.splitlines() if ln.startswith("x = "))) + 1
    assert f"{cfg}:{line}: [map] x.name: unknown stability-map parameter 'pitch_freq'" in err


def test_long_output_names_stay_valid(tmp_path):
    """Temporary names do not grow with the destination's: a 250-character name works."""
    cfg = _write(tmp_path, rpm=(600.0, 1200.0))
    out = tmp_path / ("s" * 247 + ".h5")
    fig = tmp_path / ("f" * 246 + ".png")
    assert cli.main(["sweep", str(cfg), "-o", str(out), "--plot", str(fig), "-q"]) == 0
    assert out.exists() and fig.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, fig.name, cfg.name])
