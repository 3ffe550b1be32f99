"""The opt-in disk cache: keys, hits equal to the computed values, concurrent writers, damaged
entries, and the switch."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from whirlrom import cache as wc
from whirlrom import reference as ref
from whirlrom.identification import Pulse, identify
from whirlrom.model import PropellerModel
from whirlrom.studies.context import SweepContext
from whirlrom.transfer_matrix import TransferMatrix


@functools.cache
def _model():
    return PropellerModel(ref.propeller("flap"), "quasi-steady")  # 6 states: quick runs


def test_cache_directory_resolution(tmp_path, monkeypatch):
    monkeypatch.delenv(wc.ENV_VAR, raising=False)
    assert wc.cache_directory() is None
    monkeypatch.setenv(wc.ENV_VAR, str(tmp_path / "env"))
    assert wc.cache_directory() == tmp_path / "env"
    assert wc.cache_directory(False) is None
    assert wc.cache_directory(tmp_path / "arg") == tmp_path / "arg"
    with pytest.raises(TypeError, match="cache_dir"):
        wc.cache_directory(True)


def test_keys_change_with_every_input():
    op = ref.operating_point()
    base = wc.cache_key("spectra", ref.propeller("flap"), op, Pulse(), np.arange(3.0))
    assert base == wc.cache_key("spectra", ref.propeller("flap"), op, Pulse(), np.arange(3.0))
    others = [
        wc.cache_key("spectra", ref.propeller("rigid"), op, Pulse(), np.arange(3.0)),
        wc.cache_key("spectra", ref.propeller("flap"), ref.operating_point(100.0), Pulse(), np.arange(3.0)),
        wc.cache_key("spectra", ref.propeller("flap"), op, Pulse(rtol=1e-9), np.arange(3.0)),
        wc.cache_key("spectra", ref.propeller("flap"), op, Pulse(), np.arange(3.0) + 1e-12),
        wc.cache_key("rom", ref.propeller("flap"), op, Pulse(), np.arange(3.0)),
    ]
    assert len({base, *others}) == 6


def test_identify_hit_returns_the_computed_spectra(tmp_path):
    model, op = _model(), ref.operating_point()
    first = identify(model, op, cache_dir=tmp_path)
    files = list((tmp_path / "spectra").rglob("*.h5"))
    assert len(files) == 1
    again = identify(model, op, cache_dir=tmp_path)
    assert np.array_equal(first.H, again.H) and np.array_equal(first.omega, again.omega)
    assert again.provenance["diagnostics"]["wall_time_s"] == first.provenance["diagnostics"]["wall_time_s"]
    # another setting is another entry
    identify(model, op, Pulse(rtol=1e-9), cache_dir=tmp_path)
    assert len(list((tmp_path / "spectra").rglob("*.h5"))) == 2


def test_a_damaged_entry_is_recomputed(tmp_path, caplog):
    model, op = _model(), ref.operating_point()
    first = identify(model, op, cache_dir=tmp_path)
    (path,) = list((tmp_path / "spectra").rglob("*.h5"))
    path.write_bytes(b"not an hdf5 file")
    with caplog.at_level("WARNING", logger="whirlrom.cache"):
        again = identify(model, op, cache_dir=tmp_path)
    assert "unreadable" in caplog.text
    assert np.array_equal(first.H, again.H)
    assert np.array_equal(TransferMatrix.load(path).H, again.H)  # rewritten


_WRITER = textwrap.dedent("""
    import sys, numpy as np
    from whirlrom.cache import ResultCache
    from whirlrom.transfer_matrix import TransferMatrix
    store = ResultCache(sys.argv[1])
    w = np.linspace(0.0, 10.0, 2001)
    H = (np.arange(2001)[:, None, None] * np.ones((1, 6, 6)) + 1j).astype(complex)
    for _ in range(20):  # rewrite the same key again and again
        store.store(TransferMatrix(w, H), "spectra", "ab" * 32)
""")


def test_concurrent_writers_leave_one_complete_entry(tmp_path):
    env = {**os.environ}
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, str(tmp_path)], env=env) for _ in range(3)]
    store = wc.ResultCache(tmp_path)
    seen = 0
    while any(p.poll() is None for p in procs):
        got = store.load(TransferMatrix, "spectra", "ab" * 32)  # a reader never sees a partial file
        if got is not None:
            assert got.H.shape == (2001, 6, 6)
            seen += 1
    assert all(p.returncode == 0 for p in procs)
    final = store.load(TransferMatrix, "spectra", "ab" * 32)
    assert final is not None and final.H[5, 0, 0] == 5 + 1j
    leftovers = [p for p in (tmp_path / "spectra").rglob("*") if p.is_file() and p.suffix != ".h5"]
    assert leftovers == []


@pytest.mark.slow
def test_sweep_context_reuses_spectra_and_roms_from_disk(tmp_path):
    case = ref.case("rigid").replace(rotor_speeds=tuple(np.linspace(0.6, 1.1, 3) * ref.ROTOR_SPEED))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = SweepContext(case, parametric=False, cache_dir=tmp_path)
        rom_a = a.rom(case.rotor_speeds[1])
        b = SweepContext(case, parametric=False, cache_dir=tmp_path)
        rom_b = b.rom(case.rotor_speeds[1])
    assert np.array_equal(rom_a.A, rom_b.A) and np.array_equal(rom_a.C, rom_b.C)
    assert (b._store.hits, b._store.misses) == (1, 0)  # the ROM was loaded, not fitted
    assert len(list((tmp_path / "rom").rglob("*.h5"))) == 1
    assert len(list((tmp_path / "spectra").rglob("*.h5"))) == 1
