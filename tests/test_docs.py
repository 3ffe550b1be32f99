"""Every public argument is documented (the docs stay honest), as python-control checks."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re

import pytest

MODULES = [
    "whirlrom", "whirlrom.model", "whirlrom.identification", "whirlrom.rational", "whirlrom.structure",
    "whirlrom.coupling", "whirlrom.solvers", "whirlrom.reference", "whirlrom.plotting", "whirlrom.io",
    "whirlrom.studies.sweep", "whirlrom.studies.figures", "whirlrom.studies.demo", "whirlrom.config",
    "whirlrom.solvers.floquet", "whirlrom.solvers.cfrf", "whirlrom.coupling.nonlinear", "whirlrom.blades",
    "whirlrom.aero", "whirlrom.model.mbc", "whirlrom.model.symbolic",
    "whirlrom.studies.maps", "whirlrom.studies.maps.batched", "whirlrom.studies.maps.boundary",
    "whirlrom.studies.maps.critical", "whirlrom.studies.maps.parameters", "whirlrom.studies.maps.points",
    "whirlrom.studies.maps.result", "whirlrom.studies.maps.tasks", "whirlrom.studies.maps.cli",
    "whirlrom.studies.map_figures",
]
SKIP_PARAMS = {"self", "cls", "args", "kwargs"}


def _public_objects():
    seen = set()
    for modname in MODULES:
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if obj is None or id(obj) in seen or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("whirlrom"):
                continue
            seen.add(id(obj))
            yield f"{modname}.{name}", obj


def _documented(doc: str, param: str) -> bool:
    # numpydoc "name : type" entries, also "a, b : type" lists, or ``name`` mentions
    return bool(re.search(rf"(^|[\s,(`*]){re.escape(param)}(\s*[,:]|``|\b)", doc or "", re.M))


def _callables(qualname, obj):
    if inspect.isfunction(obj):
        yield qualname, obj, inspect.getdoc(obj) or ""
        return
    doc = (inspect.getdoc(obj) or "") + "\n" + (inspect.getdoc(obj.__init__) or "")
    if dataclasses.is_dataclass(obj) or obj.__init__ is not object.__init__:
        yield qualname, obj, doc
    for name, member in vars(obj).items():
        if name.startswith("_"):
            continue
        if isinstance(member, (staticmethod, classmethod)):
            member = member.__func__
        if inspect.isfunction(member):
            yield f"{qualname}.{name}", member, inspect.getdoc(member) or ""


CASES = [c for q, o in _public_objects() for c in _callables(q, o)]


@pytest.mark.parametrize("qualname, func, doc", CASES, ids=[c[0] for c in CASES])
def test_public_arguments_are_documented(qualname, func, doc):
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        pytest.skip("no signature")
    params = [p for p in sig.parameters if p not in SKIP_PARAMS]
    if not params:
        return
    assert doc.strip(), f"{qualname} has arguments {params} but no docstring"
    missing = [p for p in params if not _documented(doc, p)]
    assert not missing, f"{qualname}: undocumented arguments {missing}"
