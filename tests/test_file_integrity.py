"""Files a user can trust: dataset checksums verified on load, a ROM's realisation checked
against its poles, sweep metadata validated, short temporary names, dead writers' temporary
files cleaned safely, and errors that name the user's path.

The digests are recomputed with hashlib from the raw data plain h5py reads (an independent
reader of the documented layout).
"""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from file_helpers import reseal  # tests/ is on sys.path (pytest prepend import mode)

import whirlrom
from whirlrom import io as wio
from whirlrom import reference

OLD = time.time() - 7 * 24 * 3600  # a week ago


@pytest.fixture(scope="module")
def rom():
    op = reference.operating_point()
    lin = whirlrom.PropellerModel(reference.propeller("rigid")).linearize(op)
    tm = whirlrom.TransferMatrix.from_model(lin, np.linspace(0.0, 2 * np.pi * 90.0, 181), operating_point=op)
    return whirlrom.fit_rom(tm, tol=1e-4), tm


@pytest.fixture(scope="module")
def sweep():
    return whirlrom.flutter_sweep(reference.case("rigid", n_speeds=4), "exact")


def _alter(path, name, fn):
    with h5py.File(path, "r+") as f:
        f[name][...] = fn(np.array(f[name][()]))


def _strip_checksums(path):
    """Make ``path`` look like a file written before checksums existed."""
    with h5py.File(path, "r+") as f:
        del f.attrs["checksums"]
        for key in [k for k in f.attrs if k.endswith(".sha256")]:
            del f.attrs[key]

        def visit(name, obj):
            for key in [k for k in obj.attrs if k == "sha256" or k.endswith(".sha256")]:
                del obj.attrs[key]

        f.visititems(visit)


# ---- checksums ----------------------------------------------------------------------------------
def test_every_dataset_carries_the_digest_of_its_raw_bytes(rom, sweep, tmp_path):
    r, tm = rom
    paths = [tmp_path / "rom.h5", tmp_path / "tm.h5", tmp_path / "sweep.h5"]
    r.save(paths[0])
    tm.save(paths[1])
    sweep.save(paths[2])
    for path in paths:
        assert wio.read_header(path).checksums == "sha256"
        seen = []
        with h5py.File(path, "r") as f:
            def visit(name, obj, seen=seen, path=path):
                if isinstance(obj, h5py.Dataset):
                    if h5py.check_string_dtype(obj.dtype) is not None:
                        raw = b"".join(len(b).to_bytes(8, "little") + b
                                       for b in (s.encode() for s in obj.asstr()[()]))
                    else:
                        raw = np.ascontiguousarray(obj[()]).astype(obj.dtype.newbyteorder("<")).tobytes()
                    assert obj.attrs["sha256"] == hashlib.sha256(raw).hexdigest(), (path, name)
                    seen.append(name)

            f.visititems(visit)
            for key in f.attrs:
                if key + ".sha256" in f.attrs:
                    text = f.attrs[key]
                    assert f.attrs[key + ".sha256"] == hashlib.sha256(text.encode()).hexdigest()
        assert len(seen) >= 4


def test_a_changed_spectrum_value_does_not_load(rom, tmp_path):
    _, tm = rom
    path = tmp_path / "tm.h5"
    tm.save(path)
    _alter(path, "H", lambda H: np.where(np.arange(H.shape[0])[:, None, None, None] == 10, H * 1.01, H))
    with pytest.raises(wio.CorruptFileError, match=re.escape(str(path))) as err:
        whirlrom.TransferMatrix.load(path)
    assert "/H" in str(err.value) and "checksum" in str(err.value)


def test_changed_metadata_and_missing_digests_do_not_load(sweep, tmp_path):
    path = tmp_path / "sweep.h5"
    sweep.save(path)
    with h5py.File(path, "r+") as f:
        f.attrs["flutter_points"] = f.attrs["flutter_points"].replace("backward whirl", "forward whirl")
    with pytest.raises(wio.CorruptFileError, match="flutter_points"):
        whirlrom.FlutterSweep.load(path)
    sweep.save(path)
    with h5py.File(path, "r+") as f:
        del f["rotor_speeds"].attrs["sha256"]
    with pytest.raises(wio.CorruptFileError, match="rotor_speeds.*no SHA-256 checksum"):
        whirlrom.FlutterSweep.load(path)


def test_files_written_before_checksums_still_load(rom, sweep, tmp_path):
    r, tm = rom
    pairs = ((r, whirlrom.PropellerROM), (tm, whirlrom.TransferMatrix), (sweep, whirlrom.FlutterSweep))
    for obj, cls in pairs:
        path = tmp_path / f"{cls.__name__}.h5"
        obj.save(path)
        _strip_checksums(path)
        assert wio.read_header(path).checksums == ""
        cls.load(path)  # accepted (documented): no digests to verify
    with pytest.raises(wio.MissingDataError):  # (the other checks stay)
        with h5py.File(tmp_path / "TransferMatrix.h5", "r+") as f:
            del f["omega"].attrs["units"]
        whirlrom.TransferMatrix.load(tmp_path / "TransferMatrix.h5")


# ---- a ROM's realisation against its poles ----------------------------------------------------------
@pytest.mark.parametrize("checksums", [True, False])
def test_rom_with_an_altered_A_does_not_load(rom, tmp_path, checksums):
    """acceptance: PropellerROM.load raises on altered data (and cannot report is_stable=True
    for a model whose A has a pole in the right half plane)."""
    r, _ = rom
    path = tmp_path / "rom.h5"
    r.save(path)
    if not checksums:
        _strip_checksums(path)

    def flip(A):
        k = int(np.argmax(np.abs(np.diag(A))))
        A[k, k] = abs(A[k, k]) * 0.5
        return A

    _alter(path, "A", flip)
    error = wio.CorruptFileError if checksums else wio.InvalidContentError
    with pytest.raises(error, match=re.escape(str(path))) as err:
        whirlrom.PropellerROM.load(path)
    assert ("/A" in str(err.value)) if checksums else ("A does not match the poles" in str(err.value))


def test_rom_with_altered_residues_or_C_does_not_load(rom, tmp_path):
    r, _ = rom
    path = tmp_path / "rom.h5"
    for name, fn in (("residues", lambda R: R * 1.001), ("C", lambda C: C * 1.001)):
        r.save(path)
        _alter(path, name, fn)
        reseal(path)  # past the checksum: the realisation check alone
        with pytest.raises(wio.InvalidContentError, match="different transfer functions"):
            whirlrom.PropellerROM.load(path)
    r.save(path)
    assert whirlrom.PropellerROM.load(path).is_stable


def test_realisation_check_on_construction(rom):
    r, _ = rom
    A = np.array(r.A)
    A[0, 0] += 1.0
    with pytest.raises(ValueError, match=r"(?<![A-Za-z])A does not match the poles"):
        whirlrom.PropellerROM(A=A, B=r.B, C=r.C, D=r.D, inputs=r.inputs, outputs=r.outputs, poles=r.poles,
                              residues=r.residues, pole_states=r.pole_states)


# ---- sweep metadata ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name, value, match", [
    ("flutter_points", '[{"speed": 3}]', "unknown keys \\['speed'\\]"),
    ("flutter_points", "3", "expected a list"),
    ("flutter_points", '[{"rotor_speed": "fast", "airspeed": 1, "frequency_hz": 1, "mode": "m", '
                       '"method": "exact"}]', "wrong type"),
    ("failures", '[[1.0]]', "rotor speed"),
    ("method", "3", "expected a string"),
    ("timings", '{"solve": "long"}', "seconds"),
    ("flutter_points", "not json", "flutter_points"),
])
def test_sweep_metadata_is_validated(sweep, tmp_path, name, value, match):
    path = tmp_path / "sweep.h5"
    sweep.save(path)
    with h5py.File(path, "r+") as f:
        f.attrs[name] = value
    reseal(path)
    with pytest.raises(wio.InvalidContentError, match=name) as err:
        whirlrom.FlutterSweep.load(path)
    assert re.search(match, str(err.value)) and str(path) in str(err.value)


# ---- temporary files and paths ----------------------------------------------------------------------
def _tmp_names(d):
    return [n for n in os.listdir(d) if n.endswith(".tmp")]


@pytest.mark.parametrize("length", [242, 250, 255])
def test_long_valid_names_can_be_written(rom, tmp_path, length):
    r, _ = rom
    path = tmp_path / ("r" * (length - 3) + ".h5")
    r.save(path)
    assert whirlrom.PropellerROM.load(path).n_states == r.n_states
    assert _tmp_names(tmp_path) == []


def test_temporary_names_are_short_and_carry_the_writer(tmp_path):
    seen = {}
    path = tmp_path / ("x" * 200 + ".h5")
    with wio.write_file(path, "Sample", 1) as f:
        (name,) = _tmp_names(tmp_path)
        seen["tmp"] = name
        wio.write_array(f, "x", np.arange(3.0), units="m")
    assert len(seen["tmp"]) <= 62
    assert f"whirlrom-{os.getpid()}-" in seen["tmp"]


def test_errors_name_the_users_path(rom, tmp_path):
    r, _ = rom
    missing = tmp_path / "no" / "such" / "rom.h5"
    with pytest.raises(FileNotFoundError) as err:
        r.save(missing)
    assert str(missing) in str(err.value) and ".tmp" not in str(err.value)
    with pytest.raises(IsADirectoryError, match=re.escape(str(tmp_path))):
        r.save(tmp_path)
    too_long = tmp_path / ("r" * 300 + ".h5")
    with pytest.raises(OSError, match="longer than") as err:
        r.save(too_long)
    assert str(too_long) in str(err.value)
    assert wio.check_writable(tmp_path / "ok.h5") == str(tmp_path)


_KILLED_WRITER = """
import os, sys, whirlrom.io as wio
with wio.write_file(sys.argv[1], "Sample", 1) as f:
    os._exit(9)
"""

_LIVE_WRITER = """
import sys, time, whirlrom.io as wio
with wio.write_file(sys.argv[1], "Sample", 1) as f:
    print("writing", flush=True)
    time.sleep(120)
"""


def _run(code, *args, wait=True):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    if wait:
        return subprocess.run([sys.executable, "-c", code, *map(str, args)], env=env, check=False)
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], env=env, stdout=subprocess.PIPE,
                            text=True)


def test_dead_writers_temporary_files_are_removed_once_old(tmp_path):
    dest = tmp_path / "rom.h5"
    _run(_KILLED_WRITER, dest)
    (orphan,) = _tmp_names(tmp_path)
    wio.remove_orphans(tmp_path)
    assert _tmp_names(tmp_path) == [orphan]  # too recent: kept
    os.utime(tmp_path / orphan, (OLD, OLD))
    _write = wio.write_file(dest, "Sample", 1)
    with _write as f:
        wio.write_array(f, "x", np.arange(2.0), units="m")
    assert _tmp_names(tmp_path) == []
    # another host's (or process-id namespace's) file is never touched
    other = tmp_path / ".rom.h5.whirlrom-1-0123abcd-0000-abcdefgh.tmp"
    other.write_bytes(b"")
    os.utime(other, (OLD, OLD))
    assert wio.remove_orphans(tmp_path) == [] and other.exists()


def test_a_live_writers_temporary_file_is_never_removed(tmp_path):
    dest = tmp_path / "rom.h5"
    proc = _run(_LIVE_WRITER, dest, wait=False)
    try:
        assert proc.stdout.readline().strip() == "writing"
        (live,) = _tmp_names(tmp_path)
        os.utime(tmp_path / live, (OLD, OLD))  # old, but its writer is alive (and holds the lock)
        assert wio.remove_orphans(tmp_path) == []
        with wio.write_file(tmp_path / "other.h5", "Sample", 1) as f:
            wio.write_array(f, "x", np.arange(2.0), units="m")
        assert live in _tmp_names(tmp_path)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
