"""Test helper: re-seal a whirlrom file's checksums after a test changed its content on
purpose, so that the readers' other checks (shapes, units, values) are reached, as they are
for files written before checksums existed."""

from __future__ import annotations

import hashlib

import h5py

from whirlrom.io.datasets import DIGEST_ATTR, array_digest, strings_digest


def reseal(path, json_attrs=()) -> None:
    """Recompute every dataset's digest and those of the JSON attributes that have one (or
    whose names are in ``json_attrs``: attributes a test added), in place."""
    suffix = "." + DIGEST_ATTR

    def attrs(obj):
        names = {k[: -len(suffix)] for k in obj.attrs if k.endswith(suffix)} | set(json_attrs)
        for key in names & set(obj.attrs):
            val = obj.attrs[key]
            text = val.decode() if isinstance(val, bytes) else str(val)
            obj.attrs[key + suffix] = hashlib.sha256(text.encode()).hexdigest()

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            if h5py.check_string_dtype(obj.dtype) is not None:
                obj.attrs[DIGEST_ATTR] = strings_digest(tuple(str(s) for s in obj.asstr()[()]))
            else:
                obj.attrs[DIGEST_ATTR] = array_digest(obj[()])
        attrs(obj)

    with h5py.File(path, "r+") as f:
        attrs(f)
        f.visititems(visit)
