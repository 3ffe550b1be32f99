"""Contents of a whirlrom file: numeric arrays with units, string datasets, JSON attributes.

Units
    Every dataset carries a ``units`` attribute. It is a scalar string (``"rad/s"``), or an
    array of strings that broadcasts against the trailing axes of the data (e.g. one unit per
    ``(output, input)`` entry of ``H[n_freq, n_out, n_in]``). Datasets of labels carry
    ``units = ""`` (not a physical quantity). ``"1"`` means dimensionless.
Complex arrays
    Stored as real floating-point arrays with one extra trailing axis of length 2 holding the
    real and the imaginary part (``[..., 0]`` real, ``[..., 1]`` imaginary), marked by the
    dataset attribute ``complex_layout = "real_imag_last_axis"``. This is bitwise exact (the
    bytes are those of numpy's interleaved complex layout) and any HDF5 reader (MATLAB, Julia,
    h5dump, C) sees a plain float array, without having to know h5py's compound convention.
Metadata
    JSON text attributes (:func:`write_json_attr`), encoded as described in
    :mod:`whirlrom.io.plain_values`.
Checksums
    Files written by this version carry the root attribute ``checksums = "sha256"``; then
    every dataset written here has an attribute ``sha256``: the hex SHA-256 digest of its raw
    data as stored, little-endian, C order (``hashlib.sha256(ds[()].tobytes())`` with plain
    h5py on a little-endian machine; for string datasets, of each string's UTF-8 bytes
    preceded by their length as an 8-byte little-endian integer), and every JSON attribute
    ``name`` a companion ``name.sha256`` (digest of the UTF-8 text). The readers verify
    them: a mismatch, or a missing digest in a file that declares them, is a
    :class:`~whirlrom.io.CorruptFileError` naming the file and the dataset. Files without
    the root attribute (written before checksums existed) are read without verification
    (:attr:`whirlrom.io.FileHeader.checksums` is ``""`` for them).
"""

from __future__ import annotations

import hashlib
import struct
from typing import Any

import h5py
import numpy as np

from .errors import CorruptFileError, InvalidContentError, MissingDataError, ShapeMismatchError
from .plain_values import dumps, loads

__all__ = [
    "COMPLEX_LAYOUT",
    "write_array",
    "read_array",
    "read_units",
    "write_strings",
    "read_strings",
    "write_json_attr",
    "read_json_attr",
]

COMPLEX_LAYOUT = "real_imag_last_axis"

CHECKSUMS = "sha256"
"""Value of the root attribute ``checksums`` of files whose datasets carry SHA-256 digests."""
DIGEST_ATTR = "sha256"
"""Dataset attribute holding the digest (JSON attributes: ``<name>.sha256``)."""


def array_digest(arr: np.ndarray) -> str:
    """Hex SHA-256 of an array's raw bytes, little-endian, C order (the stored layout).

    Parameters
    ----------
    arr : ndarray
        Numeric data as stored (complex data as its real/imaginary float view).
    """
    a = np.ascontiguousarray(arr)
    if a.dtype.byteorder == ">" or (a.dtype.byteorder == "=" and np.little_endian is False):
        a = a.astype(a.dtype.newbyteorder("<"))
    return hashlib.sha256(a.tobytes()).hexdigest()


def strings_digest(values) -> str:
    """Hex SHA-256 of strings: each one's UTF-8 bytes after their length (8 bytes, little-endian).

    Parameters
    ----------
    values : sequence of str
        The strings in order.
    """
    h = hashlib.sha256()
    for text in values:
        raw = text.encode("utf-8")
        h.update(struct.pack("<Q", len(raw)))
        h.update(raw)
    return h.hexdigest()


def _declares_checksums(obj) -> bool:
    try:
        raw = obj.file.attrs.get("checksums")
    except Exception:  # noqa: BLE001 - a closed or anonymous file declares nothing
        return False
    if isinstance(raw, bytes):
        raw = raw.decode("utf-8", "replace")
    return raw == CHECKSUMS


def _verify(obj, what: str, expected, actual: str) -> None:
    """Compare a stored digest with the data's (files that declare checksums only)."""
    if not _declares_checksums(obj):
        return
    path = _path_of(obj)
    if expected is None:
        raise CorruptFileError(path, f"{what} has no SHA-256 checksum although the file declares them "
                                     "(the file was changed after it was written)")
    if isinstance(expected, bytes):
        expected = expected.decode("ascii", "replace")
    if str(expected) != actual:
        raise CorruptFileError(path, f"{what}: SHA-256 checksum mismatch, the stored data differs from what "
                                     "was written (changed or corrupted after writing)")


def _path_of(group) -> str:
    try:
        return group.file.filename
    except Exception:  # closed or anonymous file
        return "<unknown>"


def _units_value(units):
    if isinstance(units, str):
        return units
    arr = np.asarray(units, dtype=object)
    if not all(isinstance(u, str) for u in arr.ravel()):
        raise TypeError(f"units must be a string or an array of strings, got {units!r}")
    return np.array(arr, dtype=h5py.string_dtype("utf-8"))


def write_array(
    group: h5py.Group, name: str, value, *, units, compression: str | None = None
) -> h5py.Dataset:
    """Write a numeric array (real or complex) with its units.

    Parameters
    ----------
    group : h5py.Group
        Parent group (e.g. the file yielded by :func:`write_file`).
    name : str
        Dataset name.
    value : array_like
        Bool, integer, real or complex data; complex data is stored as a real array with a
        trailing axis of length 2 (real, imaginary), bitwise exact.
    units : str or array_like of str
        Units string (``"1"`` for dimensionless), or an array of strings broadcasting against
        the trailing axes of ``value``.
    compression : str, optional
        HDF5 filter (e.g. ``"gzip"``; lossless). Default: none.
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "biufc":
        raise TypeError(f"{name}: write_array needs numeric data, got dtype {arr.dtype}")
    attrs: dict[str, Any] = {"units": _units_value(units)}
    if arr.dtype.kind == "c":
        real_dtype = (
            np.float64 if arr.dtype == np.complex128 else (np.float32 if arr.dtype == np.complex64 else None)
        )
        if real_dtype is None:
            arr = arr.astype(np.complex128)
            real_dtype = np.float64
        arr = np.ascontiguousarray(arr).view(real_dtype).reshape(arr.shape + (2,))
        attrs["complex_layout"] = COMPLEX_LAYOUT
    attrs[DIGEST_ATTR] = array_digest(arr)
    ds = group.create_dataset(name, data=arr, compression=compression)
    for k, v in attrs.items():
        ds.attrs[k] = v
    return ds


def _get_dataset(group: h5py.Group, name: str) -> h5py.Dataset:
    path = _path_of(group)
    if name not in group:
        raise MissingDataError(path, f"required dataset {group.name.rstrip('/')}/{name} is missing")
    ds = group[name]
    if not isinstance(ds, h5py.Dataset):
        raise InvalidContentError(path, f"{ds.name} is a group, expected a dataset")
    return ds


def _dataset_units(ds: h5py.Dataset, path: str):
    if "units" not in ds.attrs:
        raise MissingDataError(path, f"dataset {ds.name} has no 'units' attribute")
    u = ds.attrs["units"]
    if isinstance(u, bytes):
        return u.decode()
    if isinstance(u, str):
        return u
    return np.vectorize(lambda x: x.decode() if isinstance(x, bytes) else str(x), otypes=[object])(
        np.asarray(u, dtype=object)
    )


def read_array(
    group: h5py.Group,
    name: str,
    *,
    ndim: int | None = None,
    shape: tuple[int | None, ...] | None = None,
    units=None,
    complex_: bool | None = None,
) -> np.ndarray:
    """Read an array written by :func:`write_array`, checking what the caller expects.

    Parameters
    ----------
    group : h5py.Group
        Parent group.
    name : str
        Dataset name.
    ndim : int, optional
        Required number of dimensions (of the logical, possibly complex, array).
    shape : tuple of (int or None), optional
        Required shape; ``None`` entries are free.
    units : str or array_like of str, optional
        Required units attribute (compared exactly).
    complex_ : bool, optional
        ``True``: must be complex; ``False``: must be real; ``None``: either.

    Returns
    -------
    ndarray
        The data (complex if stored complex), bitwise as written.

    Raises
    ------
    MissingDataError, ShapeMismatchError, InvalidContentError
    """
    path = _path_of(group)
    ds = _get_dataset(group, name)
    data = ds[()]
    if not isinstance(data, np.ndarray):
        data = np.asarray(data)
    if data.dtype.kind in "biufc":
        _verify(ds, f"dataset {ds.name}", ds.attrs.get(DIGEST_ATTR), array_digest(data))
    layout = ds.attrs.get("complex_layout")
    if isinstance(layout, bytes):
        layout = layout.decode()
    if layout is not None:
        if layout != COMPLEX_LAYOUT:
            raise InvalidContentError(path, f"{ds.name}: unknown complex_layout {layout!r}")
        if data.ndim < 1 or data.shape[-1] != 2 or data.dtype not in (np.float64, np.float32):
            raise ShapeMismatchError(
                path,
                f"{ds.name}: complex data needs a trailing real/imag axis of length 2 "
                f"(float), got shape {data.shape}, dtype {data.dtype}",
            )
        cdt = np.complex128 if data.dtype == np.float64 else np.complex64
        data = np.ascontiguousarray(data).view(cdt).reshape(data.shape[:-1])
    elif data.dtype.kind not in "biuf":
        raise InvalidContentError(path, f"{ds.name}: expected numeric data, got dtype {data.dtype}")
    if complex_ is True and data.dtype.kind != "c":
        raise InvalidContentError(path, f"{ds.name}: expected complex data, got {data.dtype}")
    if complex_ is False and data.dtype.kind == "c":
        raise InvalidContentError(path, f"{ds.name}: expected real data, got complex")
    _check_shape(path, ds.name, data.shape, ndim, shape)
    if units is not None:
        got = _dataset_units(ds, path)
        if not _units_equal(got, units):
            raise InvalidContentError(path, f"{ds.name}: units {_show(got)} found, expected {_show(units)}")
    elif "units" not in ds.attrs:
        raise MissingDataError(path, f"dataset {ds.name} has no 'units' attribute")
    return data


def read_units(group: h5py.Group, name: str):
    """The ``units`` attribute of dataset ``name`` (str or object array of str).

    Parameters
    ----------
    group : h5py.Group
        File or group holding the dataset.
    name : str
        Dataset name (path relative to ``group``).
    """
    ds = _get_dataset(group, name)
    return _dataset_units(ds, _path_of(group))


def _units_equal(got, want) -> bool:
    if isinstance(got, str) or isinstance(want, str):
        return isinstance(got, str) and isinstance(want, str) and got == want
    g, w = np.asarray(got, dtype=object), np.asarray(want, dtype=object)
    return g.shape == w.shape and bool(np.all(g == w))


def _show(u) -> str:
    return repr(u) if isinstance(u, str) else repr(np.asarray(u, dtype=object).tolist())


def _check_shape(path, dsname, got, ndim, shape):
    if ndim is not None and len(got) != ndim:
        raise ShapeMismatchError(path, f"{dsname}: expected {ndim} dimension(s), got shape {got}")
    if shape is not None:
        ok = len(got) == len(shape) and all(w is None or g == w for g, w in zip(got, shape, strict=False))
        if not ok:
            want = tuple("any" if w is None else w for w in shape)
            raise ShapeMismatchError(path, f"{dsname}: expected shape {want}, got {got}")


def write_strings(group: h5py.Group, name: str, values, *, units: str = "") -> h5py.Dataset:
    """Write a 1-D sequence of strings (UTF-8, variable length); ``units`` defaults to ``""``
    (labels are not physical quantities).

    Parameters
    ----------
    group : h5py.Group
        File or group to create the dataset in.
    name : str
        Dataset name.
    values : sequence of str
        The strings, stored as a dataset of shape ``(len(values),)``.
    units : str
        ``units`` attribute of the dataset.
    """
    vals = tuple(values)
    if not all(isinstance(s, str) for s in vals):
        raise TypeError(f"{name}: expected a sequence of strings, got {vals!r}")
    ds = group.create_dataset(name, data=np.array(vals, dtype=h5py.string_dtype("utf-8")), shape=(len(vals),))
    ds.attrs["units"] = units
    ds.attrs[DIGEST_ATTR] = strings_digest(vals)
    return ds


def read_strings(group: h5py.Group, name: str, *, length: int | None = None) -> tuple[str, ...]:
    """Read a 1-D string dataset written by :func:`write_strings` as a tuple of str.

    Parameters
    ----------
    group : h5py.Group
        File or group holding the dataset.
    name : str
        Dataset name.
    length : int, optional
        Required number of strings (ShapeMismatchError otherwise); None accepts any.
    """
    path = _path_of(group)
    ds = _get_dataset(group, name)
    if ds.dtype.kind != "O" or h5py.check_string_dtype(ds.dtype) is None:
        raise InvalidContentError(path, f"{ds.name}: expected strings, got dtype {ds.dtype}")
    _check_shape(path, ds.name, ds.shape, 1, None if length is None else (length,))
    values = tuple(str(s) for s in ds.asstr()[()])
    _verify(ds, f"dataset {ds.name}", ds.attrs.get(DIGEST_ATTR), strings_digest(values))
    return values


def write_json_attr(obj: h5py.HLObject, name: str, value) -> None:
    """Store a plain value as a JSON text attribute.

    Parameters
    ----------
    obj : h5py.File, h5py.Group or h5py.Dataset
        Object to carry the attribute.
    name : str
        Attribute name (also used in error messages).
    value : object
        Plain values, mappings, whirlrom dataclasses or ``None`` (see
        :mod:`whirlrom.io.plain_values`).

    Raises
    ------
    TypeError
        If ``value`` holds something that cannot be stored, naming its position.
    """
    text = dumps(value, name=name)
    obj.attrs[name] = text
    obj.attrs[f"{name}.{DIGEST_ATTR}"] = hashlib.sha256(text.encode("utf-8")).hexdigest()


def read_json_attr(obj: h5py.HLObject, name: str, *, required: bool = True, default=None):
    """Read an attribute written by :func:`write_json_attr` (decoded as in
    :func:`~whirlrom.io.plain_values.from_plain`).

    Parameters
    ----------
    obj : h5py.File, h5py.Group or h5py.Dataset
        Object carrying the attribute.
    name : str
        Attribute name.
    required : bool
        Raise MissingDataError if the attribute is absent (else return ``default``).
    default : object
        Value returned for an absent attribute when not ``required``.

    Raises
    ------
    MissingDataError
        If ``required`` and the attribute is absent.
    InvalidContentError
        Not valid JSON, or a dataclass record that cannot be recreated.
    """
    path = _path_of(obj)
    if name not in obj.attrs:
        if required:
            raise MissingDataError(path, f"attribute {name!r} of {obj.name} is missing")
        return default
    text = obj.attrs[name]
    if isinstance(text, bytes):
        text = text.decode("utf-8")
    if not isinstance(text, str):
        raise InvalidContentError(path, f"attribute {name!r} of {obj.name} must be JSON text, got {text!r}")
    _verify(obj, f"attribute {name!r} of {obj.name}", obj.attrs.get(f"{name}.{DIGEST_ATTR}"),
            hashlib.sha256(text.encode("utf-8")).hexdigest())
    try:
        return loads(text, name=name)
    except (ValueError, TypeError) as exc:
        raise InvalidContentError(path, f"attribute {name!r} of {obj.name}: {exc}") from exc
