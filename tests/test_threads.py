"""BLAS threading: importing whirlrom changes nothing; whirlrom's entry points confine their limit.

The thread-pool sizes are read back through threadpoolctl (the libraries' own
``*_get_num_threads``), independently of how whirlrom set them.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import whirlrom
from whirlrom import _threads

ROOT = Path(whirlrom.__file__).resolve().parent.parent

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
               "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")

_IMPORT_PROBE = f"""
import json, os
THREAD_VARS = {THREAD_VARS!r}
import numpy, scipy.linalg  # load the BLAS libraries first, so that their pools exist
from threadpoolctl import threadpool_info
def pools():
    return sorted((i["filepath"], i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas")
env_before, pools_before = {{k: os.environ.get(k) for k in THREAD_VARS}}, pools()
import whirlrom, whirlrom.studies.demo, whirlrom.plotting, whirlrom.cli  # everything
env_after = {{k: os.environ.get(k) for k in THREAD_VARS}}
pools_after = [p for p in pools() if p[0] in {{f for f, _ in pools_before}}]
print(json.dumps({{"env": [env_before, env_after], "pools": [pools_before, pools_after]}}))
"""


def _blas_threads() -> list[int]:
    # single-threaded builds (threading layer "disabled", e.g. the OpenBLAS that SCS brings in
    # with cvxpy) stay at one thread whatever the limit: nothing to confine there
    return [i["num_threads"] for i in threadpool_info()
            if i["user_api"] == "blas" and i.get("threading_layer") != "disabled"]


def _fresh_env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS and k != _threads.ENV_VAR}
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


@pytest.mark.parametrize("opt_in", [None, "1"])
def test_import_has_no_global_threading_side_effect(opt_in):
    # a fresh interpreter: numpy's and scipy's BLAS pools at their default size (the machine's
    # cores), no thread variable set; importing whirlrom must leave both as they were, also
    # with the opt-in variable set (it acts inside whirlrom's own work only)
    extra = {} if opt_in is None else {_threads.ENV_VAR: opt_in}
    out = subprocess.run([sys.executable, "-c", _IMPORT_PROBE], env=_fresh_env(**extra),
                         capture_output=True, text=True, check=True, timeout=300)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    env_before, env_after = res["env"]
    assert env_before == env_after == dict.fromkeys(THREAD_VARS)
    pools_before, pools_after = res["pools"]
    assert pools_before and pools_before == pools_after


def test_confined_limit_applies_inside_and_is_restored():
    with threadpool_limits(limits=2, user_api="blas"):
        outside = _blas_threads()
        assert outside == [2] * len(outside)

        @_threads.blas_confined
        def work():
            inner = _blas_threads()
            with _threads.blas_confined:  # re-entrant: the nested entry changes nothing
                assert _blas_threads() == inner
            return inner

        assert work() == [1] * len(outside)
        assert _blas_threads() == outside
        # an exception inside still restores the pools
        with pytest.raises(RuntimeError), _threads.blas_confined:
            raise RuntimeError("boom")
        assert _blas_threads() == outside


def test_entry_points_carry_the_limit(monkeypatch):
    # a public entry point runs its BLAS work single-threaded and leaves the pools as they were
    from whirlrom.rational import vector_fit

    seen = []
    real_qr = np.linalg.qr

    def spy(*args, **kwargs):
        seen.append(_blas_threads())
        return real_qr(*args, **kwargs)

    monkeypatch.setattr(np.linalg, "qr", spy)
    s = 1j * np.linspace(0.1, 10.0, 200)
    F = (1.0 / (s - (-0.1 + 3j)) + 1.0 / (s - (-0.1 - 3j)))[:, None, None]
    with threadpool_limits(limits=2, user_api="blas"):
        vector_fit(s, F, 2)
        assert _blas_threads() == [2] * len(_blas_threads())
    assert seen and all(t == [1] * len(t) for t in seen)


def test_opt_out_and_count_from_the_environment(monkeypatch):
    with threadpool_limits(limits=4, user_api="blas"):
        monkeypatch.setenv(_threads.ENV_VAR, "0")  # leave BLAS alone
        with _threads.blas_confined:
            assert set(_blas_threads()) == {4}
        monkeypatch.setenv(_threads.ENV_VAR, "2")
        with _threads.blas_confined:
            assert set(_blas_threads()) == {2}
        assert set(_blas_threads()) == {4}
        with threadpool_limits(limits=1, user_api="blas"), _threads.blas_confined:
            assert set(_blas_threads()) == {1}  # a limit, never a raise above the user's
        monkeypatch.setenv(_threads.ENV_VAR, "many")
        with pytest.raises(ValueError, match=_threads.ENV_VAR):
            _threads.configured_threads()


def test_already_limited_pools_are_left_alone():
    # the user limited the process (or the test suite did): the entry point neither changes
    # nor "restores" anything
    with threadpool_limits(limits=1, user_api="blas"):
        with _threads.blas_confined:
            assert set(_blas_threads()) == {1}
        assert set(_blas_threads()) == {1}


_THREAD_PROBE = """
import json, threading
import numpy
from threadpoolctl import threadpool_info
from whirlrom import _threads
def pools():
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})
start = pools()
inside, release, seen = threading.Event(), threading.Event(), {}
def worker():
    with _threads.blas_confined:
        inside.set()
        release.wait(30)
        seen["worker"] = pools()
t = threading.Thread(target=worker)
t.start()
inside.wait(30)
with _threads.blas_confined:
    seen["main"] = pools()
seen["main_after"] = pools()
release.set()
t.join(30)
seen["start"], seen["end"] = start, pools()
print(json.dumps(seen))
"""


def test_other_threads_keep_their_own_depth():
    # A fresh process (nobody holds a limit): the worker thread's entry limits the pools; the
    # main thread, entering while the worker is inside, finds them limited and leaves them
    # alone, so its exit does not end the worker's confinement; the worker restores at the end.
    out = subprocess.run([sys.executable, "-c", _THREAD_PROBE],
                         env=_fresh_env(OPENBLAS_NUM_THREADS="2"), capture_output=True, text=True,
                         check=True, timeout=300)
    seen = json.loads(out.stdout.strip().splitlines()[-1])
    assert seen["start"] == [2] and seen["end"] == [2]
    assert seen["main"] == seen["main_after"] == seen["worker"] == [1]


def test_explicit_process_limit():
    with threadpool_limits(limits=2, user_api="blas"):
        limiter = whirlrom.limit_blas_threads(1)
        assert set(_blas_threads()) == {1}
        limiter.restore_original_limits()
        assert set(_blas_threads()) == {2}
        with whirlrom.limit_blas_threads(1):
            assert set(_blas_threads()) == {1}
        assert set(_blas_threads()) == {2}
    with pytest.raises(ValueError, match="n must be >= 1"):
        whirlrom.limit_blas_threads(0)
