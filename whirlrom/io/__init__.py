"""The project's HDF5 file layer: atomic writes, self-describing headers, typed load errors.

Every whirlrom file (transfer matrices, ROMs, sweep results) is an HDF5 file written through
:func:`write_file` and read through :func:`open_file`. The package is split by what each
module owns; every public name is importable from ``whirlrom.io`` itself.

Modules
-------
errors
    :class:`WhirlromFileError` and its subclasses (what is wrong with a file).
files
    The root header (:class:`FileHeader`: ``whirlrom_kind``, ``schema_version``,
    ``whirlrom_version``, ``created``), the atomic :func:`write_file` and the checked
    :func:`open_file`.
datasets
    Numeric arrays with units (complex ones as a trailing real/imaginary axis), string
    datasets, and JSON text attributes.
plain_values
    Plain-value (JSON) encoding of metadata, including frozen whirlrom dataclasses, and the
    read-only :class:`FrozenDict`.

The file format itself (layout, units, complex arrays, metadata) is described in
``docs/conventions.md#files``.
"""

from __future__ import annotations

from .datasets import COMPLEX_LAYOUT as COMPLEX_LAYOUT  # the complex-array layout tag
from .datasets import (
    read_array,
    read_json_attr,
    read_strings,
    read_units,
    write_array,
    write_json_attr,
    write_strings,
)
from .errors import (
    CorruptFileError,
    FileKindError,
    InvalidContentError,
    MissingDataError,
    SchemaVersionError,
    ShapeMismatchError,
    WhirlromFileError,
)
from .files import (
    ORPHAN_AGE_S,
    FileHeader,
    check_writable,
    open_file,
    read_header,
    remove_orphans,
    write_file,
    write_text,
)
from .files import _package_version as _package_version  # used by the file-writing classes
from .plain_values import (
    FrozenDict,
    dataclass_from_dict,
    dataclass_to_dict,
    dumps,
    freeze,
    from_plain,
    loads,
    to_plain,
)

__all__ = [
    "WhirlromFileError",
    "CorruptFileError",
    "FileKindError",
    "SchemaVersionError",
    "MissingDataError",
    "ShapeMismatchError",
    "InvalidContentError",
    "FileHeader",
    "FrozenDict",
    "write_file",
    "write_text",
    "check_writable",
    "remove_orphans",
    "ORPHAN_AGE_S",
    "open_file",
    "read_header",
    "write_array",
    "read_array",
    "read_units",
    "write_strings",
    "read_strings",
    "write_json_attr",
    "read_json_attr",
    "to_plain",
    "from_plain",
    "freeze",
    "dumps",
    "loads",
    "dataclass_to_dict",
    "dataclass_from_dict",
]
