"""Tests of the HDF5 file layer (whirlrom.io).

The reference for every round trip is the value that went in (bitwise for arrays), and the
raw HDF5 content is read back with plain h5py as a second, independent reader of the
documented layout.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import math
import os
import pickle

import h5py
import numpy as np
import pytest
from file_helpers import reseal  # tests/ is on sys.path (pytest prepend import mode)

import whirlrom
from whirlrom import io as wio
from whirlrom.propeller import FlapBlade, OperatingPoint, Propeller, RigidBlade


def _write_sample(path, kind="Sample", version=1):
    with wio.write_file(path, kind, version) as f:
        wio.write_array(f, "x", np.arange(5.0), units="m")
    return path


def _listing(d):
    return sorted(os.listdir(d))


# ---------------------------------------------------------------------------------------
# round trips
# ---------------------------------------------------------------------------------------
def test_arrays_round_trip_bitwise(tmp_path):
    rng = np.random.default_rng(1)
    specials = np.array([0.0, -0.0, 5e-324, -1e308, np.inf, -np.inf, np.nan, 1.0 / 3.0, math.pi], dtype=float)
    c128 = rng.standard_normal((4, 3, 2)) + 1j * rng.standard_normal((4, 3, 2))
    flat = c128.reshape(-1)  # a view: the specials land in c128
    flat.real[: specials.size] = specials  # set parts directly: 1j * inf would make NaNs
    flat.imag[: specials.size] = specials[::-1]
    arrays = {
        "c128": c128,
        "c64": (rng.standard_normal(7) + 1j * rng.standard_normal(7)).astype(np.complex64),
        "f64": specials,
        "f32": rng.standard_normal((2, 2)).astype(np.float32),
        "i64": np.array([-(2**62), 0, 2**62 + 7], dtype=np.int64),
        "b": np.array([True, False, True]),
        "scalar": np.float64(2.5),
    }
    path = tmp_path / "a.h5"
    with wio.write_file(path, "Sample", 3) as f:
        for name, a in arrays.items():
            wio.write_array(f, name, a, units="1")
    with wio.open_file(path, "Sample", max_schema_version=3) as f:
        for name, a in arrays.items():
            got = wio.read_array(f, name, units="1")
            a = np.asarray(a)
            assert got.dtype == a.dtype, name
            assert got.shape == a.shape, name
            assert got.tobytes() == a.tobytes(), name  # bitwise, NaN payloads and -0.0 included


def test_complex_layout_readable_by_plain_h5py(tmp_path):
    # The documented layout: real float array with a trailing (real, imag) axis.
    z = np.array([[1 + 2j, -3.5 - 0.25j], [0j, 1e-300 + 1e300j]])
    path = tmp_path / "c.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_array(f, "z", z, units="N/m")
    with h5py.File(path, "r") as f:
        raw = f["z"][()]
        assert raw.dtype == np.float64 and raw.shape == (2, 2, 2)
        np.testing.assert_array_equal(raw[..., 0], z.real)
        np.testing.assert_array_equal(raw[..., 1], z.imag)
        assert f["z"].attrs["complex_layout"] == "real_imag_last_axis"
        assert f["z"].attrs["units"] == "N/m"


def test_header_attributes(tmp_path):
    path = _write_sample(tmp_path / "h.h5", kind="FlutterSweep", version=2)
    head = wio.read_header(path)
    assert head.kind == "FlutterSweep"
    assert head.schema_version == 2 and isinstance(head.schema_version, int)
    assert head.whirlrom_version == whirlrom.__version__
    created = dt.datetime.fromisoformat(head.created)
    assert created.utcoffset() == dt.timedelta(0)  # stored in UTC
    with h5py.File(path, "r") as f:  # raw attribute types, as other tools see them
        assert isinstance(f.attrs["whirlrom_kind"], str)
        assert np.issubdtype(type(f.attrs["schema_version"]), np.integer)


def test_every_dataset_carries_units(tmp_path):
    path = tmp_path / "u.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_array(f, "a", np.ones(3), units="rad/s")
        wio.write_array(f, "b", np.ones((2, 2, 2), complex), units=[["N/m", "N/rad"], ["N m/m", "N m/rad"]])
        wio.write_strings(f, "labels", ("x", "theta"))
        g = f.create_group("sub")
        wio.write_array(g, "c", np.zeros(2), units="1")
    seen = []
    with h5py.File(path, "r") as f:
        f.visititems(
            lambda name, obj: (
                seen.append((name, "units" in obj.attrs)) if isinstance(obj, h5py.Dataset) else None
            )
        )
    assert len(seen) == 4 and all(has for _, has in seen), seen
    with wio.open_file(path, "Sample", 1) as f:
        assert wio.read_units(f, "b").tolist() == [["N/m", "N/rad"], ["N m/m", "N m/rad"]]


def test_strings_round_trip(tmp_path):
    labels = ("Fx", "My", "θ-Wagner", "", "a b")
    path = tmp_path / "s.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_strings(f, "labels", labels)
    with wio.open_file(path, "Sample", 1) as f:
        assert wio.read_strings(f, "labels", length=5) == labels


def test_json_metadata_round_trip(tmp_path):
    meta = {
        "method": "pulse",
        "floats": [0.1, 1.0 / 3.0, 1e-300, -0.0, 2.0**60],
        "ints": (0, -7, 2**70),
        "flags": {"mirror": True, "window": None},
        "complex": 1.5 - 2.25j,
        "np": {"f": np.float64(0.3), "i": np.int64(4), "b": np.bool_(False), "arr": np.eye(2)},
        "nested": {"a": {"b": {"c": "deep"}}},
    }
    # What a reload must give: sequences -> tuples, mappings -> FrozenDict (== dict),
    # numpy scalars -> Python scalars, arrays -> nested tuples.
    expected = {
        "method": "pulse",
        "floats": (0.1, 1.0 / 3.0, 1e-300, -0.0, 2.0**60),
        "ints": (0, -7, 2**70),
        "flags": {"mirror": True, "window": None},
        "complex": 1.5 - 2.25j,
        "np": {"f": 0.3, "i": 4, "b": False, "arr": ((1.0, 0.0), (0.0, 1.0))},
        "nested": {"a": {"b": {"c": "deep"}}},
    }
    path = tmp_path / "j.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_json_attr(f, "provenance", meta)
    with wio.open_file(path, "Sample", 1) as f:
        got = wio.read_json_attr(f, "provenance")
    assert isinstance(got, wio.FrozenDict)
    assert got == expected
    assert math.copysign(1.0, got["floats"][3]) == -1.0  # -0.0 kept
    assert type(got["np"]["i"]) is int and type(got["np"]["b"]) is bool
    assert wio.freeze(meta) == got  # freeze() is exactly what a save/load cycle gives


@pytest.mark.parametrize(
    "obj",
    [
        OperatingPoint(airspeed=100.0, rotor_speed=2 * math.pi * 23.0, density=1.225),
        RigidBlade(mass_per_length=2.0),
        FlapBlade(mass_per_length=2.0, flap_frequency_hz=30.0, hinge_damping=0.1),
        FlapBlade(mass_per_length=1.5, hinge_stiffness=-3.0),
        whirlrom.reference.propeller("flap", incidence_deg=5.0),
        Propeller(
            n_blades=4,
            tip_radius=1.2,
            hub_radius=0.1,
            chord=(0.1, 0.2, 0.3),
            n_strips=3,
            pitch=(0.5, 0.4, 0.3),
            blade=RigidBlade(1.0),
        ),
    ],
    ids=lambda o: type(o).__name__,
)
def test_dataclass_round_trip(tmp_path, obj):
    path = tmp_path / "d.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_json_attr(f, "obj", obj)
    with wio.open_file(path, "Sample", 1) as f:
        got = wio.read_json_attr(f, "obj")
    assert type(got) is type(obj)
    assert got == obj
    if isinstance(obj, Propeller):
        assert type(got.blade) is type(obj.blade)


def test_dataclass_dict_has_type_tag():
    d = wio.dataclass_to_dict(OperatingPoint(airspeed=50.0, rotor_speed=10.0))
    assert d == {
        "__dataclass__": "whirlrom.propeller:OperatingPoint",
        "fields": {"airspeed": 50.0, "rotor_speed": 10.0, "density": 1.225},
    }
    assert wio.dataclass_from_dict(d) == OperatingPoint(airspeed=50.0, rotor_speed=10.0)


def test_foreign_and_mutable_dataclasses_are_refused():
    @dataclasses.dataclass(frozen=True)
    class Foreign:
        a: float = 1.0

    with pytest.raises(TypeError, match="only whirlrom's own dataclasses"):
        wio.dumps({"x": Foreign()}, name="provenance")

    @dataclasses.dataclass
    class Mutable:
        a: float = 1.0

    Mutable.__module__ = "whirlrom.labels"  # pretend to be ours: still refused, not frozen
    with pytest.raises(TypeError, match="must be frozen"):
        wio.dumps(Mutable())


@pytest.mark.parametrize(
    "tag",
    [
        "os:system",
        "builtins:dict",
        "whirlrom.io:_package_version",
        "whirlrom.labels:entry_unit",
        "whirlrom.propeller:NoSuchClass",
        "whirlromx.evil:Thing",
        "no-colon",
    ],
)
def test_dataclass_tags_outside_whirlrom_are_refused(tmp_path, tag):
    with pytest.raises(ValueError):
        wio.dataclass_from_dict({"__dataclass__": tag, "fields": {}})
    # ... and inside a file, as a typed file error naming the attribute
    path = tmp_path / "evil.h5"
    with wio.write_file(path, "Sample", 1) as f:
        f.attrs["obj"] = json.dumps({"__dataclass__": tag, "fields": {}})
    reseal(path, json_attrs=("obj",))  # a crafted file with valid checksums
    with wio.open_file(path, "Sample", 1) as f, pytest.raises(wio.InvalidContentError, match="obj"):
        wio.read_json_attr(f, "obj")


def test_unstorable_metadata_names_the_position():
    with pytest.raises(TypeError, match=r"provenance\['settings'\]\['fn'\]"):
        wio.dumps({"settings": {"fn": print}}, name="provenance")
    with pytest.raises(TypeError, match="keys must be strings"):
        wio.dumps({1: "a"}, name="provenance")
    with pytest.raises(TypeError, match="reserved"):
        wio.dumps({"__dataclass__": "x"}, name="provenance")


def test_frozen_dict_is_immutable_hashable_picklable():
    fd = wio.freeze({"a": [1, 2], "b": {"c": 3.0}})
    with pytest.raises(TypeError):
        fd["a"] = 0
    with pytest.raises(AttributeError):
        fd.x = 1
    assert fd == {"a": (1, 2), "b": {"c": 3.0}}
    assert hash(fd) == hash(wio.freeze({"a": (1, 2), "b": {"c": 3.0}}))
    assert pickle.loads(pickle.dumps(fd)) == fd
    thawed = fd.thaw()
    assert thawed == {"a": [1, 2], "b": {"c": 3.0}} and type(thawed["b"]) is dict


# ---------------------------------------------------------------------------------------
# loading errors
# ---------------------------------------------------------------------------------------
def test_random_bytes_file(tmp_path):
    path = tmp_path / "noise.h5"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(wio.CorruptFileError, match="not a readable HDF5 file") as exc:
        with wio.open_file(path, "Sample", 1):
            pass
    assert exc.value.path == str(path) and str(path) in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_empty_file(tmp_path):
    path = tmp_path / "empty.h5"
    path.write_bytes(b"")
    with pytest.raises(wio.CorruptFileError, match="0 bytes"):
        wio.read_header(path)


def test_truncated_file(tmp_path):
    path = tmp_path / "cut.h5"
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_array(f, "x", np.random.default_rng(0).standard_normal(20000), units="1")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(wio.CorruptFileError, match="truncated"):
        with wio.open_file(path, "Sample", 1) as f:
            wio.read_array(f, "x")


def test_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        with wio.open_file(tmp_path / "nope.h5", "Sample", 1):
            pass


def test_plain_hdf5_file_is_not_a_whirlrom_file(tmp_path):
    path = tmp_path / "plain.h5"
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(wio.FileKindError, match="not a whirlrom file.*whirlrom_kind"):
        with wio.open_file(path, "Sample", 1):
            pass


def test_wrong_kind(tmp_path):
    path = _write_sample(tmp_path / "rom.h5", kind="PropellerROM")
    with pytest.raises(wio.FileKindError, match="'PropellerROM' file, expected a 'TransferMatrix'"):
        with wio.open_file(path, "TransferMatrix", 1):
            pass


def test_schema_newer_than_supported(tmp_path):
    path = _write_sample(tmp_path / "new.h5", version=7)
    with pytest.raises(wio.SchemaVersionError, match="schema_version 7.*newer.*reads, 2"):
        with wio.open_file(path, "Sample", max_schema_version=2):
            pass


def test_schema_older_than_supported(tmp_path):
    path = _write_sample(tmp_path / "old.h5", version=1)
    with pytest.raises(wio.SchemaVersionError, match="older"):
        with wio.open_file(path, "Sample", max_schema_version=3, min_schema_version=2):
            pass


@pytest.mark.parametrize("bad", [None, "1", 1.0, np.array([1, 2])])
def test_schema_missing_or_malformed(tmp_path, bad):
    path = _write_sample(tmp_path / "s.h5")
    with h5py.File(path, "a") as f:
        del f.attrs["schema_version"]
        if bad is not None:
            f.attrs["schema_version"] = bad
    with pytest.raises(wio.SchemaVersionError, match="schema_version"):
        with wio.open_file(path, "Sample", 1):
            pass


def test_missing_dataset_and_units(tmp_path):
    path = _write_sample(tmp_path / "m.h5")
    with h5py.File(path, "a") as f:
        f["bare"] = np.zeros(2)  # no units attribute
    reseal(path)
    with wio.open_file(path, "Sample", 1) as f:
        with pytest.raises(wio.MissingDataError, match="/H is missing"):
            wio.read_array(f, "H")
        with pytest.raises(wio.MissingDataError, match="units"):
            wio.read_array(f, "bare")


def test_shape_dtype_and_units_checks(tmp_path):
    path = _write_sample(tmp_path / "x.h5")
    with wio.open_file(path, "Sample", 1) as f:
        with pytest.raises(wio.ShapeMismatchError, match=r"expected shape \(4,\), got \(5,\)"):
            wio.read_array(f, "x", shape=(4,))
        with pytest.raises(wio.ShapeMismatchError, match="2 dimension"):
            wio.read_array(f, "x", ndim=2)
        with pytest.raises(wio.InvalidContentError, match="expected complex"):
            wio.read_array(f, "x", complex_=True)
        with pytest.raises(wio.InvalidContentError, match="units 'm' found, expected 'rad'"):
            wio.read_array(f, "x", units="rad")
        np.testing.assert_array_equal(wio.read_array(f, "x", shape=(None,), units="m"), np.arange(5.0))


def test_file_errors_pickle():
    e = wio.ShapeMismatchError("/a/b.h5", "bad shape")
    e2 = pickle.loads(pickle.dumps(e))
    assert type(e2) is wio.ShapeMismatchError and e2.path == "/a/b.h5" and e2.problem == "bad shape"


# ---------------------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------------------
def test_failure_midway_leaves_old_file_intact(tmp_path):
    path = _write_sample(tmp_path / "keep.h5")
    before = path.read_bytes()
    listing = _listing(tmp_path)
    with pytest.raises(RuntimeError, match="disk full"):
        with wio.write_file(path, "Sample", 1) as f:
            wio.write_array(f, "x", np.zeros(1000), units="m")
            raise RuntimeError("disk full")
    assert path.read_bytes() == before
    assert _listing(tmp_path) == listing  # no temporary file left behind


def test_failing_writer_helper_leaves_old_file_intact(tmp_path, monkeypatch):
    path = _write_sample(tmp_path / "keep.h5")
    before = path.read_bytes()
    listing = _listing(tmp_path)
    calls = {"n": 0}
    real = h5py.Group.create_dataset

    def flaky(self, *args, **kwargs):  # the second dataset write fails
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError("simulated write failure")
        return real(self, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", flaky)
    with pytest.raises(OSError, match="simulated"):
        with wio.write_file(path, "Sample", 1) as f:
            wio.write_array(f, "a", np.ones(3), units="1")
            wio.write_array(f, "b", np.ones(3), units="1")
    assert path.read_bytes() == before
    assert _listing(tmp_path) == listing


def test_failing_rename_and_interrupt_leave_no_temp(tmp_path, monkeypatch):
    path = _write_sample(tmp_path / "keep.h5")
    before = path.read_bytes()
    listing = _listing(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        with wio.write_file(path, "Sample", 1):
            raise KeyboardInterrupt
    assert _listing(tmp_path) == listing

    def no_replace(src, dst):
        raise PermissionError("simulated rename failure")

    monkeypatch.setattr(wio.files.os, "replace", no_replace)  # the atomic write lives in io/files.py
    with pytest.raises(PermissionError):
        _write_sample(path)
    assert path.read_bytes() == before
    assert _listing(tmp_path) == listing


def test_successful_write_replaces_with_normal_permissions(tmp_path):
    path = _write_sample(tmp_path / "new.h5")
    with wio.write_file(path, "Sample", 1) as f:
        wio.write_array(f, "x", np.arange(3.0), units="m")
    with wio.open_file(path, "Sample", 1) as f:
        np.testing.assert_array_equal(wio.read_array(f, "x"), np.arange(3.0))
    # same permissions as a file made by a plain open() in the same directory
    ref = tmp_path / "ref.txt"
    ref.write_text("x")
    fresh = tmp_path / "fresh.h5"
    _write_sample(fresh)
    assert (fresh.stat().st_mode & 0o777) == (ref.stat().st_mode & 0o777)
    assert _listing(tmp_path) == ["fresh.h5", "new.h5", "ref.txt"]


def test_write_into_missing_directory_fails_cleanly(tmp_path):
    with pytest.raises(FileNotFoundError):
        _write_sample(tmp_path / "no_such_dir" / "a.h5")
    assert _listing(tmp_path) == []


def test_write_file_argument_checks(tmp_path):
    with pytest.raises(ValueError, match="schema_version"):
        _write_sample(tmp_path / "a.h5", version=0)
    with pytest.raises(TypeError, match="kind"):
        _write_sample(tmp_path / "a.h5", kind="")
    assert _listing(tmp_path) == []


def test_package_modules_partition_the_public_names():
    # whirlrom.io is split by responsibility; every public name is still reached as wio.<name>
    from whirlrom.io import datasets, errors, files, plain_values

    owners = {}
    for mod in (errors, files, datasets, plain_values):
        for name in mod.__all__:
            assert name not in owners, f"{name} is public in {owners.get(name)} and {mod.__name__}"
            owners[name] = mod
    assert set(wio.__all__) <= set(owners)
    for name in wio.__all__:
        assert getattr(wio, name) is getattr(owners[name], name)
    # the names other modules of the package use beside __all__
    assert wio.COMPLEX_LAYOUT == "real_imag_last_axis"
    assert wio._package_version() == whirlrom.__version__


def test_write_text_replaces_atomically_and_names_the_path(tmp_path):
    from whirlrom.io import write_text

    dest = tmp_path / "summary.json"
    dest.write_text("old")
    write_text(dest, '{"a": 1}\n')
    assert dest.read_text() == '{"a": 1}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]  # no temporary left
    with pytest.raises(TypeError, match="text"):
        write_text(dest, b"bytes")
    missing = tmp_path / "no_such_folder" / "x.json"
    with pytest.raises(OSError, match="no_such_folder"):
        write_text(missing, "x")
    assert dest.read_text() == '{"a": 1}\n'
