"""Reading a whirlrom TOML file into a run definition (propeller, structure, sweep, map).

The document is first checked against the schema (:mod:`whirlrom.config.schema`, all tables
and keys, see ``docs/configuration.md``), then turned into whirlrom objects; every error names
the file, the line and the key. Nothing is computed here: the command line reads the whole
file before any work starts.
"""

from __future__ import annotations

import contextlib
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import reference as ref
from ..aero.strip import AeroModel, aero_model
from ..propeller import OperatingPoint, Propeller
from .errors import ConfigError
from .validate import Section, Source, validate_document

__all__ = ["RunConfig", "SweepConfig", "load_config", "parse_config"]


@dataclass(frozen=True)
class SweepConfig:
    """The ``[sweep]`` table.

    Parameters
    ----------
    methods : tuple of str
        Sweep methods (``method`` or ``methods``).
    rotor_speeds : tuple of float
        Rotor speeds, rad/s, increasing.
    find_flutter : bool
        Locate flutter points by root finding.
    flutter_rtol : float or None
        Relative tolerance of the flutter rotor speed (None: the method's).
    """

    methods: tuple[str, ...]
    rotor_speeds: tuple[float, ...]
    find_flutter: bool = True
    flutter_rtol: float | None = None


@dataclass(frozen=True)
class RunConfig:
    """A propeller, an operating point and the models, as read from a file.

    Parameters
    ----------
    propeller : Propeller
        The propeller (``[propeller]`` or the reference case).
    operating_point : OperatingPoint
        Flight condition (airspeed m/s, rotor speed rad/s, density kg/m^3).
    aero : AeroModel or str
        Strip aerodynamics (``[model] aero``); stored as the model object.
    structure : Pylon2DOF or ModalStructure, optional
        ``[structure]`` (or the reference pylon with ``reference = ...``).
    sweep : SweepConfig, optional
        ``[sweep]`` (the reference sweep grid with ``reference = ...`` and no ``[sweep]``).
    map : object, optional
        The checked ``[map]`` table (:class:`~whirlrom.config.MapConfig` once read).
    band_hz : float
        Identified band 0..band_hz, Hz (``[model]``).
    n_frequencies : int
        Spectrum samples in the band.
    fit_tol : float
        Target relative error of ROM fits.
    reference : str, optional
        Reference blade variant when the file names the reference case.
    source : str
        The file read (``''`` when built in code).
    tables : tuple of str
        The tables the file gives (``'structure'``, ``'sweep'``, ...).
    """

    propeller: Propeller
    operating_point: OperatingPoint
    aero: AeroModel | str = "wagner"
    structure: object = None
    sweep: SweepConfig | None = None
    map: object = None
    band_hz: float = ref.BAND_HZ
    n_frequencies: int = ref.N_FREQUENCIES
    fit_tol: float = 1e-5
    reference: str | None = None
    source: str = ""
    tables: tuple[str, ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "aero", aero_model(self.aero))

    @property
    def advance_ratio(self) -> float:
        """``V / (Omega R)`` of the operating point (held along sweeps and maps)."""
        op = self.operating_point
        if op.rotor_speed <= 0 or op.airspeed <= 0:
            raise ConfigError(
                f"[operating_point]: sweeps and maps hold the advance ratio V / (Omega R), which needs "
                f"airspeed > 0 and a rotor speed > 0; got airspeed = {op.airspeed:g} m/s, rotor speed = "
                f"{op.rotor_speed:g} rad/s", path=self.source or None, key="operating_point")
        return op.airspeed / (op.rotor_speed * self.propeller.tip_radius)

    @property
    def name(self) -> str:
        """Case name: the reference's, or the file's stem."""
        if self.reference is not None:
            return ref.case(self.reference, self.aero, self.propeller.incidence_deg).name
        return Path(self.source).stem if self.source else "case"

    def case(self, rotor_speeds=None):
        """The :class:`~whirlrom.studies.case.WhirlCase` of this file.

        Parameters
        ----------
        rotor_speeds : sequence of float, optional
            Sweep grid, rad/s (default: ``[sweep]``'s, or the reference grid).

        Raises
        ------
        ConfigError
            Without a structure (a propeller of its own and no ``[structure]``).
        """
        from ..studies.case import WhirlCase

        if self.structure is None:
            raise ConfigError("a sweep or map needs a [structure] table (kind = \"pylon\" or \"modal\")",
                              path=self.source or None, key="structure")
        if rotor_speeds is None:
            rotor_speeds = self.sweep.rotor_speeds if self.sweep is not None else ()
        return WhirlCase(
            propeller=self.propeller,
            structure=self.structure,
            aero=self.aero,
            advance_ratio=self.advance_ratio,
            density=self.operating_point.density,
            rotor_speeds=tuple(rotor_speeds),
            band_hz=self.band_hz,
            n_frequencies=self.n_frequencies,
            fit_options={"tol": self.fit_tol},
            name=self.name,
            nominal_rotor_speed=self.operating_point.rotor_speed,
        )


# ---------------------------------------------------------------------------------------------
# building objects from checked tables
# ---------------------------------------------------------------------------------------------
class _Builder:
    """Turns checked sections into objects; constructor errors are placed at the key they name."""

    def __init__(self, src: Source, sections: dict[str, Section], directory: Path):
        self.src = src
        self.sections = sections
        self.directory = directory

    def section(self, path: str) -> Section | None:
        return self.sections.get(path)

    @contextlib.contextmanager
    def building(self, table: str, aliases: dict[str, str] | None = None, via_file: str | None = None):
        """Constructor errors (ValueError/TypeError naming a parameter) as ConfigErrors at the
        key of ``table`` they name (``aliases``: constructor name -> key); ``via_file``: the
        values came from this file of the table's ``file`` key."""
        try:
            yield
        except ConfigError:
            raise
        except (ValueError, TypeError) as exc:
            msg = str(exc)
            sec = self.sections.get(table)
            names = [k.name for k in sec.table.keys_of(sec.variant)] if sec is not None else []
            mapping = {n: n for n in names}
            mapping.update(aliases or {})
            hit = None
            best = len(msg) + 1
            for word, key in mapping.items():
                m = re.search(rf"(?<![A-Za-z_]){re.escape(word)}(?![A-Za-z_])", msg)
                if m and m.start() < best:
                    best, hit = m.start(), key
            base = tuple(table.split(".")) if table else ()
            is_type = isinstance(exc, TypeError)
            if via_file is not None:
                what = f"array {hit!r} of {via_file!r}" if hit else repr(via_file)
                raise self.src.error(base + ("file",), f"{what}: {msg}", is_type=is_type,
                                     table_path=table) from None
            path = base + ((hit,) if hit else ())
            raise self.src.error(path, msg, is_type=is_type, table_path=table,
                                 name_key=hit is not None and not msg.startswith(hit)) from None

    # ---- propeller -----------------------------------------------------------------------
    def blade(self):
        from ..blades import BLADE_KINDS

        sec = self.section("propeller.blade")
        if sec is None:
            return BLADE_KINDS["rigid"]()
        kind = sec.variant.name
        with self.building("propeller.blade"):
            return BLADE_KINDS[kind](**{k: v for k, v in sec.values.items() if k != "kind"})

    def propeller(self) -> Propeller:
        sec = self.section("propeller")
        kw = {k: v for k, v in sec.values.items()}
        if "incidence_deg" in kw:
            kw["incidence"] = math.radians(kw.pop("incidence_deg"))
        if "pitch_deg" in kw:
            kw["pitch"] = tuple(math.radians(x) for x in kw.pop("pitch_deg"))
        kw["blade"] = self.blade()
        with self.building("propeller", {"incidence": "incidence_deg", "pitch": "pitch_deg"}):
            return Propeller(**kw)

    # ---- operating point -----------------------------------------------------------------
    def operating_point(self, prop: Propeller, reference: str | None) -> OperatingPoint:
        sec = self.section("operating_point") or Section(table=_table("operating_point"))
        om = sec.get("rotor_speed")
        if "rpm" in sec:
            om = sec.get("rpm") * math.pi / 30.0
        density = sec.value("density")
        if reference is None:
            missing = [k for k, have in (("airspeed", "airspeed" in sec),
                                         ("rpm or rotor_speed", om is not None)) if not have]
            if missing:
                raise self.src.error(("operating_point",), f"missing {' and '.join(missing)}: a propeller of "
                                     "its own needs its flight condition", table_path="operating_point")
            with self.building("operating_point"):
                return OperatingPoint(airspeed=sec.get("airspeed"), rotor_speed=om, density=density)
        nominal = ref.operating_point(density=density)
        if om is None:
            om, on_line = nominal.rotor_speed, nominal.airspeed
        else:  # without an airspeed the reference stays on its constant-advance-ratio line
            on_line = ref.ADVANCE_RATIO * om * ref.TIP_RADIUS
        airspeed = sec.get("airspeed", on_line)
        with self.building("operating_point"):
            return OperatingPoint(airspeed=airspeed, rotor_speed=om, density=density)

    # ---- structure -----------------------------------------------------------------------
    def structure(self, prop: Propeller, reference: str | None):
        sec = self.section("structure")
        if sec is None:
            return ref.pylon(reference) if reference is not None else None
        if sec.variant.name == "pylon":
            return self.pylon(sec, prop)
        return self.modal(sec)

    def pylon(self, sec: Section, prop: Propeller):
        from ..structure import Pylon2DOF

        a = sec.get("pivot_distance")
        share = prop.blades_mass * a**2 + prop.polar_inertia / 2.0 if prop.has_mass else 0.0
        kw = {k: sec.value(k) for k in ("pivot_distance", "inertia_pitch", "inertia_yaw", "damping_pitch",
                                         "damping_yaw", "structural_damping")}
        for axis in ("pitch", "yaw"):
            if f"{axis}_frequency_hz" in sec:
                f = sec.get(f"{axis}_frequency_hz")
                kw[f"stiffness_{axis}"] = (kw[f"inertia_{axis}"] + share) * (2.0 * math.pi * f) ** 2
            else:
                kw[f"stiffness_{axis}"] = sec.get(f"stiffness_{axis}")
        if "polar_inertia" in sec:
            kw["polar_inertia"] = sec.get("polar_inertia")
        elif not prop.has_mass:
            raise self.src.error(("structure",), "missing required key 'polar_inertia': with massless "
                                 "blades the structure carries the rotor's polar inertia J_p (kg m^2; "
                                 "its gyroscopic coupling shapes whirl flutter); give polar_inertia = 0.0 "
                                 "explicitly for none", table_path="structure")
        else:
            kw["polar_inertia"] = 0.0
        with self.building("structure"):
            return Pylon2DOF(**kw)

    def modal(self, sec: Section):
        from ..structure import ModalStructure

        names = ("mass", "stiffness", "damping", "gyro", "hub_shapes", "dofs")
        arrays = {k: sec.get(k) for k in names if k in sec}
        if "file" in sec:
            arrays.update(self._modal_file(sec.get("file")))
        n = len(arrays["mass"])
        D = arrays.get("damping", np.zeros((n, n)))
        dofs = arrays.get("dofs")
        aliases = {"M": "mass", "K": "stiffness", "D": "damping", "Phi_hub": "hub_shapes", "gyro": "gyro",
                   "dofs": "dofs"}
        with self.building("structure", aliases, via_file=sec.get("file")):
            gyro = arrays.get("gyro")
            return ModalStructure(np.asarray(arrays["mass"], float), np.asarray(D, float),
                                  np.asarray(arrays["stiffness"], float),
                                  np.asarray(arrays["hub_shapes"], float),
                                  gyro=None if gyro is None else np.asarray(gyro, float),
                                  dofs=None if dofs is None else tuple(str(d) for d in dofs),
                                  structural_damping=sec.value("structural_damping"))

    def _modal_file(self, name: str) -> dict:
        path = Path(name)
        if not path.is_absolute():
            path = self.directory / path
        where = ("structure", "file")
        if path.suffix != ".npz":
            raise self.src.error(where, f"must name a NumPy .npz file, got {name!r}")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: np.array(data[k]) for k in data.files}
        except FileNotFoundError:
            raise self.src.error(where, f"file {str(path)!r} not found") from None
        except (OSError, ValueError) as exc:
            raise self.src.error(where, f"cannot read {str(path)!r} as a NumPy .npz file: {exc}") from None
        valid = ("mass", "stiffness", "damping", "gyro", "hub_shapes", "dofs")
        unknown = sorted(set(arrays) - set(valid))
        if unknown:
            raise self.src.error(where, f"{str(path)!r}: unknown array {unknown[0]!r}; valid arrays: "
                                 f"{', '.join(valid)}")
        missing = [k for k in ("mass", "stiffness", "hub_shapes") if k not in arrays]
        if missing:
            raise self.src.error(where, f"{str(path)!r}: missing array {missing[0]!r} (needs mass, "
                                 "stiffness, hub_shapes; optional damping, gyro, dofs)")
        for k, arr in arrays.items():
            if k != "dofs" and np.iscomplexobj(arr):
                raise self.src.error(where, f"{str(path)!r}: array {k!r} is complex; a structure's matrices "
                                     "are real", is_type=True)
        return arrays

    # ---- sweep ---------------------------------------------------------------------------
    def sweep(self, reference: str | None) -> SweepConfig | None:
        sec = self.section("sweep")
        if sec is None:
            return None
        methods = sec.get("methods") or (sec.get("method", "rom"),)
        if "rpm" in sec:
            speeds = tuple(x * math.pi / 30.0 for x in sec.get("rpm"))
        elif "rotor_speeds" in sec:
            speeds = sec.get("rotor_speeds")
        elif reference is not None:
            speeds = ref.case(reference).rotor_speeds
        else:
            raise self.src.error(("sweep",), "missing key: give rpm = [...] or rotor_speeds = [...] (a "
                                 "list or { start, stop, num })", table_path="sweep")
        return SweepConfig(methods=tuple(methods), rotor_speeds=tuple(speeds),
                           find_flutter=sec.value("find_flutter"), flutter_rtol=sec.get("flutter_rtol"))


def _table(path: str):
    from .schema import table

    return table(path)


def _decode_error(exc: tomllib.TOMLDecodeError, name: str) -> ConfigError:
    msg = str(exc)
    m = re.search(r"line (\d+)", msg)
    return ConfigError(f"not valid TOML: {msg}", path=name, line=int(m.group(1)) if m else None)


def parse_config(text: str, source: str = "<string>", *, directory=None) -> RunConfig:
    """Check and read a TOML document (see ``docs/configuration.md``).

    Parameters
    ----------
    text : str
        The document.
    source : str
        Its name in messages (a file path).
    directory : str or os.PathLike, optional
        Where relative file names (``[structure] file``) are looked up (default: the
        directory of ``source``, or the working directory).

    Returns
    -------
    RunConfig

    Raises
    ------
    ConfigError
        Invalid TOML, an unknown table or key, a missing key, a bad value; the message starts
        with ``<file>:<line>:`` and names the table and key.
    ConfigTypeError
        A value of the wrong type (also a TypeError).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _decode_error(exc, source) from None
    src = Source(text, source)
    sections = validate_document(data, src)
    directory = Path(directory) if directory is not None else Path(source).parent
    b = _Builder(src, sections, directory)
    top = sections[""]
    reference = top.get("reference")
    if reference is not None:
        for t in ("propeller",):
            if t in sections or "propeller.blade" in sections:
                raise src.error((t,), "reference = ... names the reference propeller; remove [propeller] "
                                "(or remove reference to describe a propeller of its own)", table_path=t)
        with b.building(""):
            prop = ref.propeller(reference, incidence_deg=top.value("incidence_deg"))
    else:
        if "incidence_deg" in top:
            raise src.error(("incidence_deg",), "applies to reference = ... only; give [propeller] "
                            "incidence_deg instead", table_path="")
        if "propeller" not in sections:
            raise ConfigError("needs a [propeller] table (a propeller of its own) or reference = "
                              "\"rigid\" | \"rigid-mass\" | \"flap\" (the reference case)", path=source)
        prop = b.propeller()
    op = b.operating_point(prop, reference)
    model = sections.get("model") or Section(table=_table("model"))
    structure = b.structure(prop, reference)
    sweep = b.sweep(reference)
    cfg = RunConfig(
        propeller=prop,
        operating_point=op,
        aero=model.value("aero"),
        structure=structure,
        sweep=sweep,
        band_hz=model.value("band_hz"),
        n_frequencies=model.value("n_frequencies"),
        fit_tol=model.value("fit_tol"),
        reference=reference,
        source=source,
        tables=tuple(p for p in sections if p),
    )
    if (sweep is not None or "map" in sections) and structure is None:
        table_name = "sweep" if sweep is not None else "map"
        raise src.error((table_name,), "needs a [structure] table (kind = \"pylon\" or \"modal\"): the "
                        "structure the propeller is coupled with", table_path=table_name)
    if (sweep is not None or "map" in sections) and not (op.airspeed > 0 and op.rotor_speed > 0):
        given = sections.get("operating_point") or ()
        bad = "airspeed" if not op.airspeed > 0 else ("rpm" if "rpm" in given else "rotor_speed")
        raise src.error(("operating_point", bad), "sweeps and maps hold the advance ratio V / (Omega R) of "
                        "the operating point, which needs airspeed > 0 and a rotor speed > 0; got "
                        f"airspeed = {op.airspeed:g} m/s, rotor speed = {op.rotor_speed:g} rad/s",
                        table_path="operating_point")
    if "map" in sections:
        from dataclasses import replace

        from .maps import build_map

        opsec = sections.get("operating_point")
        given = {}
        if opsec is not None:
            if "rpm" in opsec or "rotor_speed" in opsec:
                given["rotor_speed"] = op.rotor_speed
            for k in ("airspeed", "density"):
                if k in opsec:
                    given[k] = getattr(op, k)
        with b.building("map"):
            map_cfg = build_map(sections["map"], src, cfg.case(), given)
        cfg = replace(cfg, map=replace(map_cfg, run=cfg))
    return cfg


def load_config(path) -> RunConfig:
    """Read a TOML run definition (see ``docs/configuration.md``); errors name the file, the
    line and the key.

    Parameters
    ----------
    path : str or os.PathLike
        TOML file: ``[propeller]`` (and ``[operating_point]``) or ``reference = "<blade>"``;
        optionally ``[model]``, ``[structure]``, ``[sweep]``, ``[map]``.

    Returns
    -------
    RunConfig

    Raises
    ------
    ConfigError
        An unreadable file, invalid TOML, unknown tables or keys, missing keys, invalid values
        (a ValueError).
    ConfigTypeError
        A value of the wrong type (a ConfigError and a TypeError).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not a UTF-8 text file ({exc.reason} at byte {exc.start})",
                          path=str(path)) from None
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", path=str(path)) from None
    return parse_config(text, str(path), directory=path.parent)
