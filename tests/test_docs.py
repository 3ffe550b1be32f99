"""The public API is documented: numpydoc's own validator on every public object.

Public objects are the functions and classes named in the ``__all__`` of every module of the
package, and the public methods (also class and static methods, and those inherited from
whirlrom base classes) of the public classes. Each is checked with
:func:`numpydoc.validate.validate` for

- GL08: no docstring;
- PR01: a parameter of the signature without a ``name : type`` entry;
- PR02: an entry for a parameter the signature does not have;
- PR04: an entry without a type (``name`` alone instead of ``name : type``).

Two rules follow numpydoc's conventions for classes. A class whose docstring has no
``Parameters`` section is checked through its ``__init__`` docstring (the first one defined
in whirlrom along the MRO). The constructor of a dataclass is generated from its fields, so
for a dataclass a field documented under ``Attributes`` (``name : type``) counts as documented;
PR02 still looks at the ``Parameters`` section only. Protocols have no constructor to check.

``ALLOWED`` lists the findings of the code as it stands, per object; it may only shrink
(:func:`test_allowed_findings_still_exist` fails on an entry that is fixed).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re
import typing
import warnings
from pathlib import Path

import pytest
from numpydoc.docscrape import get_doc_object
from numpydoc.validate import validate

import whirlrom

CODES = ("GL08", "PR01", "PR02", "PR04")

ALLOWED: dict[str, set[str]] = {
    # object -> codes still failing; it may only shrink (empty: none allowed)
}


def _modules():
    yield whirlrom
    for info in pkgutil.walk_packages(whirlrom.__path__, "whirlrom."):
        yield importlib.import_module(info.name)


def _public_objects() -> dict[str, object]:
    found: dict[str, object] = {}
    ids = set()
    for mod in _modules():
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name, None)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("whirlrom") or id(obj) in ids:
                continue
            ids.add(id(obj))
            qual = f"{obj.__module__}.{obj.__qualname__}"
            found[qual] = obj
            if inspect.isclass(obj):
                found.update(_public_methods(qual, obj))
    return found


def _public_methods(qual: str, cls: type) -> dict[str, object]:
    out, seen = {}, set()
    for klass in inspect.getmro(cls):
        if not klass.__module__.startswith("whirlrom"):
            continue
        for name, member in vars(klass).items():
            if name.startswith("_") or name in seen:
                continue
            seen.add(name)
            func = member.__func__ if isinstance(member, staticmethod | classmethod) else member
            if inspect.isfunction(func):
                out[f"{qual}.{name}"] = func
    return out


def _is_protocol(cls) -> bool:
    return bool(getattr(cls, "_is_protocol", False)) and typing.Protocol in cls.__mro__


def _init_with_docstring(cls):
    for klass in inspect.getmro(cls):
        init = vars(klass).get("__init__")
        if init is not None and klass.__module__.startswith("whirlrom") and init.__doc__:
            return init
    return None


def _entries(doc, section: str) -> dict[str, str]:
    return {n.strip(): t for names, t, _ in doc[section] for n in names.split(",")}


def findings(obj) -> list[tuple[str, str]]:
    """(code, message) of the checked codes for one object (rules of the module notes)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns about sections it does not know
        doc = get_doc_object(obj)
        if inspect.isclass(obj):
            if _is_protocol(obj):
                return [(c, m) for c, m in validate(doc)["errors"] if c == "GL08"]
            init = _init_with_docstring(obj)
            if not doc["Parameters"] and init is not None and not dataclasses.is_dataclass(obj):
                errs = validate(doc)["errors"]
                gl08 = [(c, m) for c, m in errs if c == "GL08"]
                return gl08 + [(c, m) for c, m in validate(get_doc_object(init))["errors"]
                               if c in CODES and c != "GL08"]
        errs = [(c, m) for c, m in validate(doc)["errors"] if c in CODES]
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        attrs = {n for n, t in _entries(doc, "Attributes").items() if t}
        documented = set(_entries(doc, "Parameters")) | attrs
        fields = [f.name for f in dataclasses.fields(obj) if f.init]
        missing = [f for f in fields if f not in documented]
        errs = [(c, m) for c, m in errs if c != "PR01"]
        if missing:
            errs.append(("PR01", f"Parameters {missing} not documented (Parameters or Attributes)"))
    return errs


OBJECTS = _public_objects()


def _all_findings() -> dict[str, set[str]]:
    out = {}
    for qual, obj in OBJECTS.items():
        codes = {c for c, _ in findings(obj)}
        if codes:
            out[qual] = codes
    return out


@pytest.fixture(scope="module")
def all_findings():
    return _all_findings()


def test_the_public_api_is_found():
    # the walk sees the package's main entry points (guards against an empty check)
    for name in ("whirlrom.identification.identify.identify", "whirlrom.rational.rom.fit_rom",
                 "whirlrom.coupling.coupled_system.CoupledSystem", "whirlrom.io.files.write_file",
                 "whirlrom.transfer_matrix.TransferMatrix.relative_error"):
        assert name in OBJECTS
    assert len(OBJECTS) > 250


def test_public_api_is_documented(all_findings):
    new = {q: sorted(c - ALLOWED.get(q, set())) for q, c in all_findings.items()}
    new = {q: c for q, c in new.items() if c}
    lines = []
    for q in sorted(new):
        msgs = [m for c, m in findings(OBJECTS[q]) if c in new[q]]
        lines.append(f"{q}: {'; '.join(msgs)}")
    assert not new, f"{len(new)} public objects with numpydoc findings:\n" + "\n".join(lines)


def test_allowed_findings_still_exist(all_findings):
    fixed = {q: sorted(c - all_findings.get(q, set())) for q, c in ALLOWED.items()}
    fixed = {q: c for q, c in fixed.items() if c}
    assert not fixed, f"fixed, remove from ALLOWED (it may only shrink): {fixed}"


def _sample_function(a, b, *, c=1):
    """Example.

    Parameters
    ----------
    a : int
        Documented.
    b
        Entry without a type.
    d : int
        No such parameter.
    """


def test_the_checker_sees_each_code():
    # guard against a checker that passes everything: each planted defect is reported
    codes = {c for c, _ in findings(_sample_function)}
    assert {"PR01", "PR02", "PR04"} <= codes

    def undocumented(x):
        pass

    assert "GL08" in {c for c, _ in findings(undocumented)}


# ---- the project's own documentation (docs/): links and citations resolve -------------------
ROOT = Path(whirlrom.__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _anchor(heading: str) -> str:
    # GitHub's rule: lower case, punctuation dropped (word characters, spaces and hyphens
    # kept), spaces to hyphens
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    return {_anchor(h) for h in re.findall(r"^#+\s+(.+)$", text, flags=re.M)}


def _check_target(page: str, anchor: str | None, where: str) -> str | None:
    target = DOCS / page
    if not target.is_file():
        return f"{where}: no page docs/{page}"
    if anchor and anchor not in _anchors(target):
        return f"{where}: docs/{page} has no section #{anchor}"
    return None


def test_docs_links_resolve():
    pages = sorted(DOCS.glob("*.md"))
    assert {p.name for p in pages} >= {"index.md", "conventions.md", "identification.md", "rational.md",
                                       "coupling.md", "solvers.md", "verification.md"}
    bad = []
    for page in pages:
        for target, anchor in re.findall(r"\]\(([\w\-]+\.md)?(?:#([\w\-]+))?\)", page.read_text("utf-8")):
            bad.append(_check_target(target or page.name, anchor or None, page.name))
    bad = [b for b in bad if b]
    assert not bad, "\n".join(bad)


def test_code_citations_of_docs_resolve():
    # the package and the tests cite the docs as ``docs/<page>.md#<section>``
    files = [*(ROOT / "whirlrom").rglob("*.py"), *(ROOT / "tests").rglob("*.py"), ROOT / "README.md"]
    bad, n = [], 0
    for f in files:
        for page, anchor in re.findall(r"docs/([\w\-]+\.md)(?:#([\w\-]+))?", f.read_text("utf-8")):
            n += 1
            bad.append(_check_target(page, anchor or None, str(f.relative_to(ROOT))))
    bad = [b for b in bad if b]
    assert n > 0 and not bad, "\n".join(bad)


def test_docs_stand_alone():
    # the documentation is the project's own: it does not send readers to developer notes
    # outside the repository
    for page in DOCS.glob("*.md"):
        text = page.read_text("utf-8")
        assert "DESIGN.md" not in text and "METHODS.md" not in text, page.name
