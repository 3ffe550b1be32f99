"""Plain-value (JSON) encoding of metadata: provenance, settings, operating points, propellers.

Allowed values: ``None``, bool, int, float (NaN and inf allowed, written as Python's JSON
does), str, complex, sequences (read back as tuples), mappings with string keys (read back as
:class:`FrozenDict`), small numpy arrays (read back as nested tuples), and frozen dataclasses
defined in whirlrom (read back as the same class, see :func:`dataclass_to_dict`). Floats
survive exactly (shortest round-trip ``repr``). Complex numbers and dataclasses are tagged
objects (``{"__complex__": [re, im]}``, ``{"__dataclass__": "module:QualName", "fields": ...}``);
those two keys are therefore reserved in user mappings.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import numbers
from collections.abc import Mapping

import numpy as np

__all__ = [
    "FrozenDict",
    "to_plain",
    "from_plain",
    "freeze",
    "dumps",
    "loads",
    "dataclass_to_dict",
    "dataclass_from_dict",
]

_DATACLASS_TAG = "__dataclass__"
_COMPLEX_TAG = "__complex__"
_RESERVED_KEYS = (_DATACLASS_TAG, _COMPLEX_TAG)
_ALLOWED_MODULE_ROOT = "whirlrom"


class FrozenDict(Mapping):
    """Read-only, hashable, picklable mapping (used for provenance and settings).

    Compares equal to any mapping with equal items (including a plain ``dict``).
    :meth:`thaw` returns an ordinary, mutable deep copy (dicts and lists).

    Parameters
    ----------
    *args : mapping or iterable of (key, value) pairs, optional
        As for :class:`dict`.
    **kwargs : object
        As for :class:`dict`: more items, by keyword.
    """

    __slots__ = ("_d", "_hash")

    def __init__(self, *args, **kwargs):
        object.__setattr__(self, "_d", dict(*args, **kwargs))
        object.__setattr__(self, "_hash", None)

    def __getitem__(self, key):
        return self._d[key]

    def __iter__(self):
        return iter(self._d)

    def __len__(self):
        return len(self._d)

    def __setattr__(self, name, value):
        raise AttributeError("FrozenDict is read-only")

    def __hash__(self):
        if self._hash is None:
            object.__setattr__(self, "_hash", hash(frozenset(self._d.items())))
        return self._hash

    def __repr__(self):
        return f"FrozenDict({self._d!r})"

    def __reduce__(self):
        return (FrozenDict, (self._d,))

    def thaw(self) -> dict:
        """Mutable deep copy: FrozenDict -> dict, tuple -> list (dataclasses kept)."""
        return _thaw(self)


def _thaw(obj):
    if isinstance(obj, Mapping):
        return {k: _thaw(v) for k, v in obj.items()}
    if isinstance(obj, tuple):
        return [_thaw(v) for v in obj]
    return obj


def to_plain(obj, *, name: str = "value"):
    """Encode ``obj`` as a JSON-compatible tree (see the module docstring for what is allowed).

    Parameters
    ----------
    obj : object
        Plain value, sequence, mapping with str keys, numpy scalar/array, or a frozen
        whirlrom dataclass (nested allowed).
    name : str
        Name used in error messages (e.g. ``"provenance"``); nested positions are appended.

    Raises
    ------
    TypeError
        For unsupported types, non-string keys, reserved keys, or non-whirlrom / non-frozen
        dataclasses, naming the position in the tree.
    """
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, numbers.Integral):
        return int(obj)
    if isinstance(obj, numbers.Real):
        return float(obj)
    if isinstance(obj, numbers.Complex):
        c = complex(obj)
        return {_COMPLEX_TAG: [c.real, c.imag]}
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclass_to_dict(obj, name=name)
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"{name}: keys must be strings, got {k!r} ({type(k).__name__})")
            if k in _RESERVED_KEYS:
                raise TypeError(f"{name}: key {k!r} is reserved by the whirlrom file format")
            out[k] = to_plain(v, name=f"{name}[{k!r}]")
        return out
    if isinstance(obj, np.ndarray):
        return to_plain(obj.tolist(), name=name)
    if isinstance(obj, tuple | list):
        return [to_plain(v, name=f"{name}[{i}]") for i, v in enumerate(obj)]
    raise TypeError(
        f"{name}: cannot store {type(obj).__name__} {obj!r}; allowed are None, bool, int, float, "
        "complex, str, sequences, mappings with str keys, numpy arrays and frozen whirlrom "
        "dataclasses"
    )


def from_plain(tree, *, name: str = "value"):
    """Decode a tree made by :func:`to_plain`: lists -> tuples, objects -> :class:`FrozenDict`,
    tagged objects -> complex numbers or whirlrom dataclasses.

    Parameters
    ----------
    tree : object
        JSON-compatible tree (``None``, bool, int, float, str, lists, dicts with str keys).
    name : str
        Name used in error messages (e.g. ``"provenance"``); nested positions are appended.

    Raises
    ------
    ValueError
        For malformed tags or dataclass tags outside whirlrom.
    """
    if isinstance(tree, list):
        return tuple(from_plain(v, name=f"{name}[{i}]") for i, v in enumerate(tree))
    if isinstance(tree, dict):
        if _DATACLASS_TAG in tree:
            return dataclass_from_dict(tree, name=name)
        if _COMPLEX_TAG in tree:
            parts = tree[_COMPLEX_TAG]
            if len(tree) != 1 or not isinstance(parts, list) or len(parts) != 2:
                raise ValueError(f"{name}: malformed complex number {tree!r}")
            return complex(float(parts[0]), float(parts[1]))
        return FrozenDict({k: from_plain(v, name=f"{name}[{k!r}]") for k, v in tree.items()})
    return tree


def freeze(obj, *, name: str = "value"):
    """Normalise ``obj`` exactly as a save/load cycle would (``loads(dumps(obj))``).

    Objects that keep metadata call this in their constructor, so that what they hold equals
    what a reloaded file gives.

    Parameters
    ----------
    obj : object
        Any value :func:`to_plain` accepts.
    name : str
        Name used in error messages.
    """
    return loads(dumps(obj, name=name), name=name)


def dumps(obj, *, name: str = "value") -> str:
    """JSON text of ``obj`` (see :func:`to_plain`); keys keep their insertion order.

    Parameters
    ----------
    obj : object
        Any value :func:`to_plain` accepts.
    name : str
        Name used in error messages.
    """
    return json.dumps(to_plain(obj, name=name), allow_nan=True, ensure_ascii=False)


def loads(text: str, *, name: str = "value"):
    """Inverse of :func:`dumps`: decode JSON text with :func:`from_plain`.

    Parameters
    ----------
    text : str
        JSON text written by :func:`dumps`.
    name : str
        Name used in error messages.
    """
    return from_plain(json.loads(text), name=name)


def dataclass_to_dict(obj, *, name: str = "value") -> dict:
    """Tagged dict of a frozen whirlrom dataclass: ``{"__dataclass__": "module:QualName",
    "fields": {...}}``; only fields with ``init=True`` are stored (the others are derived).

    Parameters
    ----------
    obj : dataclass instance
        Frozen dataclass defined in a ``whirlrom`` module, whose field values are plain
        values (see :func:`to_plain`).
    name : str
        Name used in error messages.
    """
    cls = type(obj)
    if not (dataclasses.is_dataclass(obj) and not isinstance(obj, type)):
        raise TypeError(f"{name}: expected a dataclass instance, got {cls.__name__}")
    if not _is_whirlrom_module(cls.__module__):
        raise TypeError(
            f"{name}: only whirlrom's own dataclasses can be stored, got {cls.__module__}.{cls.__qualname__}"
        )
    if not cls.__dataclass_params__.frozen:
        raise TypeError(f"{name}: dataclass {cls.__qualname__} must be frozen to be stored")
    fields = {
        f.name: to_plain(getattr(obj, f.name), name=f"{name}.{f.name}")
        for f in dataclasses.fields(obj)
        if f.init
    }
    return {_DATACLASS_TAG: f"{cls.__module__}:{cls.__qualname__}", "fields": fields}


def dataclass_from_dict(d: Mapping, *, name: str = "value"):
    """Recreate the dataclass described by :func:`dataclass_to_dict` (its constructor runs,
    so the values are validated again).

    Parameters
    ----------
    d : mapping
        Tagged record ``{"__dataclass__": "module:QualName", "fields": {...}}``; the field
        values are decoded with :func:`from_plain`.
    name : str
        Name used in error messages.

    Raises
    ------
    ValueError
        If the tag is malformed, names a class outside whirlrom, or the class is not a
        dataclass; or if the constructor rejects the stored values.
    """
    tag = d.get(_DATACLASS_TAG)
    fields = d.get("fields")
    if not isinstance(tag, str) or ":" not in tag or not isinstance(fields, Mapping):
        raise ValueError(f"{name}: malformed dataclass record {dict(d)!r}")
    module_name, qualname = tag.split(":", 1)
    if not _is_whirlrom_module(module_name):
        raise ValueError(
            f"{name}: refusing to create {tag!r}: only classes of the whirlrom package are loaded"
        )
    parts = qualname.split(".")
    if any(not p.isidentifier() or p.startswith("_") for p in parts):
        raise ValueError(f"{name}: invalid class name {qualname!r} in {tag!r}")
    try:
        cls = importlib.import_module(module_name)
        for p in parts:
            cls = getattr(cls, p)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"{name}: class {tag!r} not found in this whirlrom ({exc})") from exc
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        raise ValueError(f"{name}: {tag!r} is not a dataclass")
    kwargs = {k: from_plain(v, name=f"{name}.{k}") for k, v in fields.items()}
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: cannot recreate {tag!r} from {dict(fields)!r}: {exc}") from exc


def _is_whirlrom_module(module: str) -> bool:
    return module == _ALLOWED_MODULE_ROOT or module.startswith(_ALLOWED_MODULE_ROOT + ".")
