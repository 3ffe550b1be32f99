"""Executors: the same results serially, in a local process pool and on a real Dask cluster
(``LocalCluster`` with two worker processes), failures reported with their parameters."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from dask.distributed import Client, LocalCluster

from whirlrom import reference as ref
from whirlrom.parallel import TaskFailure, is_serial, resolve_executor, run_tasks
from whirlrom.studies.context import SweepContext
from whirlrom.studies.sweep import flutter_sweep, get_method, register_method, unregister_method
from whirlrom.warnings import WhirlromWarning

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def _sweep_speeds(n=5):
    return tuple(np.linspace(0.5, 1.2, n) * ref.ROTOR_SPEED)


def _same_sweep(a, b):
    assert np.array_equal(a.eigenvalues, b.eigenvalues, equal_nan=True)
    assert a.labels == b.labels
    assert [p.__dict__ for p in a.flutter_points] == [p.__dict__ for p in b.flutter_points]
    assert a.failures == b.failures


def test_executor_arguments_are_checked():
    assert is_serial(None) and is_serial("serial") and not is_serial("processes")
    with pytest.raises(ValueError, match="processes"):
        resolve_executor("threads")
    with pytest.raises(TypeError, match="Executor"):
        resolve_executor(3)


@pytest.mark.parametrize("executor", ["serial", "processes", "dask"])
def test_a_failing_task_is_reported_and_the_rest_kept(executor, client):
    ex = client.get_executor() if executor == "dask" else executor
    out = run_tasks(math.sqrt, [4.0, -1.0, 9.0], ex, max_workers=2)
    assert out[0] == 2.0 and out[2] == 3.0
    assert isinstance(out[1], TaskFailure)
    assert out[1].task == -1.0
    assert out[1].error.startswith("ValueError: math domain error")
    assert "Traceback" in out[1].traceback


def test_exact_sweep_is_bitwise_the_same_everywhere(client):
    case = ref.case("rigid").replace(rotor_speeds=_sweep_speeds())
    serial = flutter_sweep(case, "exact")
    pooled = flutter_sweep(case, "exact", executor="processes")
    dask = flutter_sweep(case, method="exact", find_flutter=True, executor=client.get_executor())
    _same_sweep(serial, pooled)
    _same_sweep(serial, dask)
    assert serial.onset is not None


@pytest.mark.slow
def test_sweep_on_identified_spectra_is_bitwise_the_same_on_dask(client):
    case = ref.case("rigid").replace(rotor_speeds=_sweep_speeds(4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        serial = flutter_sweep(case, "pk", context=SweepContext(case))
        ctx = SweepContext(case)
        dask = flutter_sweep(case, "pk", context=ctx, executor=client.get_executor())
    # identification in the workers (compiled code or the virtual machine, whichever is ready
    # there), root finding here on the spectra the workers sent back
    _same_sweep(serial, dask)
    assert set(case.rotor_speeds) <= set(ctx.cached_speeds())


@pytest.mark.slow
def test_parametric_nodes_on_dask_give_the_serial_model(client):
    case = ref.case("flap").replace(rotor_speeds=tuple(np.linspace(0.6, 1.2, 6) * ref.ROTOR_SPEED))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        serial = flutter_sweep(case, "rom", context=SweepContext(case))
        dask = flutter_sweep(case, "rom", context=SweepContext(case), executor=client.get_executor())
    _same_sweep(serial, dask)


def _fails_above(ctx, rotor_speed, options):
    # a user's method (importable by the spawned workers of a local pool)
    if rotor_speed > options["limit"]:
        raise RuntimeError(f"refused at {rotor_speed:.6g} rad/s")
    return get_method("exact").solve(ctx, rotor_speed, {})


def test_failing_sweep_points_are_reported_and_the_rest_kept():
    register_method("test-fails-above", _fails_above, replace=True)
    try:
        speeds = _sweep_speeds(5)
        case = ref.case("rigid").replace(rotor_speeds=speeds)
        opts = {"limit": speeds[2]}
        with pytest.warns(WhirlromWarning, match="failed"):
            pooled = flutter_sweep(case, "test-fails-above", options=opts, find_flutter=False,
                                   executor="processes")
        with pytest.warns(WhirlromWarning, match="failed"):
            serial = flutter_sweep(case, "test-fails-above", options=opts, find_flutter=False)
    finally:
        unregister_method("test-fails-above")
    assert [om for om, _ in pooled.failures] == list(speeds[3:])
    assert all("RuntimeError: refused at" in msg for _, msg in pooled.failures)
    assert np.all(np.isfinite(pooled.eigenvalues[:3])) and np.all(np.isnan(pooled.eigenvalues[3:]))
    _same_sweep(serial, pooled)


def test_stability_map_is_bitwise_the_same_on_dask(client):
    from whirlrom.studies.maps import stability_map

    case = ref.case("rigid")
    grid = dict(pitch_frequency_hz=np.linspace(3.0, 6.0, 4), yaw_frequency_hz=np.linspace(3.0, 6.0, 3))
    serial = stability_map(case, method="exact", **grid)
    dask = stability_map(case, method="exact", executor=client.get_executor(), **grid)
    assert np.array_equal(serial.damping, dask.damping)
    assert [c.__dict__ for c in serial.crossings] == [c.__dict__ for c in dask.crossings]
    assert len(serial.crossings) > 0


# ---- interrupts ------------------------------------------------------------------------------
_POOL_SCRIPT = textwrap.dedent("""
    import sys, time
    from whirlrom.parallel import run_tasks
    if __name__ == "__main__":
        print("start", flush=True)
        try:
            run_tasks(time.sleep, [60.0, 60.0, 60.0], "processes", max_workers=2)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(130)
        print("finished", flush=True)
""")


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


@pytest.mark.parametrize("delay", [0.05, 3.0])
def test_an_interrupted_pool_stops_its_workers(tmp_path, delay):
    """SIGINT to the calling process alone (not its process group): the workers stop too, and
    the tasks the pool had queued do not start (else: 60 s per task); no worker traceback,
    also while the workers are still starting (0.05 s)."""
    script = tmp_path / "pool.py"
    script.write_text(_POOL_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script)], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert proc.stdout.readline().strip() == "start"
        time.sleep(delay)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=40)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130 and "interrupted" in out, (out, err)
    assert time.monotonic() - t0 < 20.0  # observed 0.4 s to 1.9 s
    assert "Traceback" not in err, err


@pytest.mark.slow
def test_interrupted_demo_in_worker_processes(tmp_path):
    """whirlrom demo runs its blade models in two worker processes; Ctrl-C (to the process
    group, as a terminal sends it) stops it: exit code 130, no traceback, summary.json says
    interrupted, no temporary file left."""
    from whirlrom import cli

    out_dir = tmp_path / "demo"
    proc = subprocess.Popen([sys.executable, "-m", "whirlrom.cli", "demo", "--quick", "--out", str(out_dir)],
                            env=_env(), cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    try:
        time.sleep(8.0)  # the workers are identifying spectra by then
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == cli.EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "interrupted" in err, err
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["complete"] is False and summary["interrupted"] is True
    assert "worker processes" in summary["interrupted_stage"]
    assert not [p for p in out_dir.iterdir() if p.name.startswith(".")]
