"""The package's import graph follows the pipeline: no module imports from a higher layer.

Every module of ``whirlrom`` is parsed with :mod:`ast` (nothing is imported), and every
``import`` / ``from ... import`` statement is resolved, wherever it stands: at module level,
inside functions and methods, under ``if TYPE_CHECKING``, absolute or relative. An import
``a -> b`` is allowed when ``b``'s layer is the same as or lower than ``a``'s, and the pair is
not one of the :data:`INDEPENDENT` stages. ``docs/architecture.md`` explains the layers.

Adding a module: a file inside an existing subpackage takes the subpackage's layer; a new
top-level module or subpackage must be added to :data:`LAYERS` (the test says so).
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import numpy as np

import whirlrom

PACKAGE_DIR = Path(whirlrom.__file__).resolve().parent

LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    # lowest first; a module is in the layer of its longest matching prefix
    ("base", ("whirlrom._validation", "whirlrom._eigen", "whirlrom._threads", "whirlrom._version",
              "whirlrom._interrupts",
              "whirlrom.warnings", "whirlrom.labels", "whirlrom.io", "whirlrom.cache", "whirlrom.parallel")),
    ("parameters", ("whirlrom.propeller", "whirlrom.aero", "whirlrom.blades")),
    ("hub models", ("whirlrom.hub_model", "whirlrom.modes", "whirlrom.transfer_matrix")),
    ("model", ("whirlrom.model",)),
    ("identification", ("whirlrom.identification",)),
    ("rational", ("whirlrom.rational",)),
    ("structure", ("whirlrom.structure",)),
    ("coupling", ("whirlrom.coupling",)),
    ("solvers", ("whirlrom.solvers", "whirlrom.suppression")),
    ("studies", ("whirlrom.studies", "whirlrom.reference", "whirlrom.config", "whirlrom.plotting",
                 "whirlrom.design")),
    ("top", ("whirlrom.cli", "whirlrom")),
)
"""The layers, low to high: base helpers; parameters (values describing a propeller and its
aerodynamics); hub models and containers (labelled LTI models, modes, sampled spectra); the
CasADi propeller model; identification; rational fitting; structures; coupling; solvers;
studies with the reference case, configuration files, plots and design (sensitivities, margin
optimisation, certified regions: they run sweeps and build on every layer below); the command
line and the package namespace."""

INDEPENDENT: frozenset[tuple[str, str]] = frozenset({
    # (importer, imported): stages that sit above one another in the table but are separate
    # branches of the pipeline, so neither may import the other
    ("rational", "identification"),  # a fit works on any spectra, however obtained
    ("rational", "model"),
    ("structure", "model"),  # a structure knows hub motion, not the propeller
    ("structure", "identification"),
    ("structure", "rational"),
})

MAX_MODULE_LINES = 900
"""A module longer than this holds more than one job (split it by responsibility)."""

PENDING_SPLITS: frozenset[str] = frozenset({
    # modules over MAX_MODULE_LINES whose split is scheduled on another branch; only shrinks
})

PENDING_MOVES: frozenset[tuple[str, str]] = frozenset({
    # Known violations whose fix is in flight on another branch (importer, imported module).
    # The lead empties this list when the branches are merged; it must only shrink.
})


def _module_files() -> dict[str, Path]:
    mods = {}
    for path in sorted(PACKAGE_DIR.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


MODULES = _module_files()


def layer_of(module: str) -> int | None:
    """Index in :data:`LAYERS` of ``module`` (longest prefix match), None if unclassified."""
    best, best_len = None, -1
    for k, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best_len:
                best, best_len = k, len(p)
    return best


def imports_of(module: str, source: str, *, is_package: bool = False) -> list[tuple[int, str]]:
    """``(line, imported whirlrom module)`` for every import statement in ``source``.

    ``module`` is the dotted name of the module the source belongs to (relative imports are
    resolved against it; ``is_package`` for an ``__init__.py``). ``from pkg import name``
    counts as importing ``pkg.name`` when that is a module, else ``pkg`` itself (so
    ``from .. import reference`` is an import of ``whirlrom.reference``).
    """
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "whirlrom"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_package else module.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "whirlrom":
                continue
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.append((node.lineno, sub if sub in MODULES else target))
    return sorted(found)


def import_edges() -> list[tuple[str, int, str]]:
    return [
        (m, line, t)
        for m, p in MODULES.items()
        for line, t in imports_of(m, p.read_text(encoding="utf-8"), is_package=p.name == "__init__.py")
        if t != m
    ]


def violations(edges) -> list[tuple[str, int, str, str]]:
    """(importer, line, imported, reason) for every edge the layering forbids."""
    out = []
    for a, line, b in edges:
        la, lb = layer_of(a), layer_of(b)
        if la is None or lb is None:
            continue  # reported by test_every_module_has_a_layer
        na, nb = LAYERS[la][0], LAYERS[lb][0]
        if lb > la:
            out.append((a, line, b, f"layer {na!r} imports the higher layer {nb!r}"))
        elif (na, nb) in INDEPENDENT:
            out.append((a, line, b, f"{na!r} and {nb!r} are independent stages"))
    return out


def _where(module: str, line: int) -> str:
    return f"{MODULES[module].relative_to(PACKAGE_DIR.parent)}:{line}"


def test_every_module_has_a_layer():
    missing = [m for m in MODULES if layer_of(m) is None]
    assert not missing, f"modules without a layer (add them to LAYERS in {__file__}): {missing}"


def test_imports_follow_the_layers():
    found = violations(import_edges())
    bad = [v for v in found if (v[0], v[2]) not in PENDING_MOVES]
    lines = [f"{_where(a, line)}: {a} imports {b} ({why})" for a, line, b, why in bad]
    assert not bad, "imports against the layering:\n" + "\n".join(lines)


def test_modules_have_one_job_by_size():
    sizes = {m: len(p.read_text(encoding="utf-8").splitlines()) for m, p in MODULES.items()}
    long = {m: n for m, n in sizes.items() if n > MAX_MODULE_LINES}
    assert set(long) - PENDING_SPLITS == set(), f"modules over {MAX_MODULE_LINES} lines: {long}"
    stale = sorted(PENDING_SPLITS - set(long))
    assert not stale, f"remove these split modules from PENDING_SPLITS: {stale}"


def test_pending_moves_are_still_pending():
    # an entry whose violation is gone must leave the allow-list (it may only shrink)
    still = {(a, b) for a, _, b, _ in violations(import_edges())}
    stale = sorted(PENDING_MOVES - still)
    assert not stale, f"remove these fixed entries from PENDING_MOVES: {stale}"


def test_resolver_sees_every_kind_of_import():
    # the checker must not be blind: relative, absolute, nested in functions and classes,
    # under TYPE_CHECKING, and "from package import module"
    src = textwrap.dedent("""
        from __future__ import annotations
        import numpy as np
        from typing import TYPE_CHECKING
        from .. import reference
        from ..studies.sweep import flutter_sweep
        import whirlrom.plotting
        from . import pk
        from .pk import pk_solve
        if TYPE_CHECKING:
            import whirlrom
        def f():
            from ..cli import main
            class C:
                def g(self):
                    from whirlrom.coupling import CoupledSystem
    """)
    got = imports_of("whirlrom.solvers.example", src)
    assert got == [(5, "whirlrom.reference"), (6, "whirlrom.studies.sweep"), (7, "whirlrom.plotting"),
                   (8, "whirlrom.solvers.pk"), (9, "whirlrom.solvers.pk"), (11, "whirlrom"),
                   (13, "whirlrom.cli"), (16, "whirlrom.coupling")]
    bad = violations([("whirlrom.solvers.example", line, t) for line, t in got])
    assert [(line, b) for _, line, b, _ in bad] == [
        (5, "whirlrom.reference"), (6, "whirlrom.studies.sweep"), (7, "whirlrom.plotting"),
        (11, "whirlrom"), (13, "whirlrom.cli")]
    # relative imports from a package's __init__ resolve against the package itself
    assert imports_of("whirlrom.rational", "from .rom import fit_rom\nfrom .. import io\n",
                      is_package=True) == [(1, "whirlrom.rational.rom"), (2, "whirlrom.io")]


def test_independent_stages_are_caught():
    edges = [("whirlrom.rational.rom", 7, "whirlrom.identification.pulse"),
             ("whirlrom.rational.rom", 8, "whirlrom.labels"),
             ("whirlrom.coupling.coupled_system", 9, "whirlrom.rational")]
    assert [(a, b) for a, _, b, _ in violations(edges)] == [
        ("whirlrom.rational.rom", "whirlrom.identification.pulse")]


def subpackage_graph() -> dict[str, set[str]]:
    """Imports between the top-level parts of the package (modules and subpackages)."""
    def part(m):
        return m.split(".")[1] if "." in m else "whirlrom"

    graph: dict[str, set[str]] = {}
    for a, _, b in import_edges():
        if part(a) != part(b):
            graph.setdefault(part(a), set()).add(part(b))
    return graph


def test_default_identification_grid_is_the_reference_grid():
    # identification owns its default grid (the pulse band), no longer read from the
    # reference case: both must still give exactly the same samples
    from whirlrom import reference
    from whirlrom.identification import Harmonic, Pulse
    from whirlrom.identification.identify import _default_omega

    want = reference.case("rigid").omega
    np.testing.assert_array_equal(_default_omega(Pulse()), want)
    np.testing.assert_array_equal(_default_omega(Harmonic()), want)
    assert want.shape == (reference.N_FREQUENCIES,) and want[-1] == 2 * np.pi * reference.BAND_HZ


def test_symmetry_rule_keeps_its_old_import_path():
    # moved from identification.pulse to the labels; the old names are the same objects
    from whirlrom import labels
    from whirlrom.identification import pulse

    assert pulse.vanishes_by_symmetry is labels.vanishes_by_symmetry
    assert pulse.entry_scales is labels.entry_scales


if __name__ == "__main__":  # print the import graph between the parts of the package, by layer
    g = subpackage_graph()
    order = sorted(g, key=lambda p: (layer_of("whirlrom" if p == "whirlrom" else f"whirlrom.{p}"), p))
    for p in order:
        lay = LAYERS[layer_of("whirlrom" if p == "whirlrom" else f"whirlrom.{p}")][0]
        print(f"{p:16s} [{lay}] -> {', '.join(sorted(g[p]))}")
