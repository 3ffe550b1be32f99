"""Models and caches shared by the sweeps of one case: the propeller model, identified spectra
and ROMs per rotor speed, and the parametric ROM over the rotor speed.

Parametric ROMs (``parametric=``)
---------------------------------
The ``rom`` method needs a ROM at every grid point and at every root-finding step. Instead of
identifying each of these speeds, the context builds one parametric model over the sweep's
range (:mod:`whirlrom.rational.parametric`, ``docs/parametric.md``):

- ``"similarity"``: rigid blades (massless or with mass): one identification, at the lowest
  speed of the range, and the exact similarity image of its ROM at any other speed;
- ``"interpolation"``: any other blade model (flap hinges with their spring): ROMs
  identified at node speeds (a node at ``Omega_k`` over ``Omega_k / Omega_min`` times the
  case's band, so that it serves every speed of the range in scaled frequency), the spectra
  interpolated in between by a rational function of the spring parameter, with an error
  estimate; nodes are added where the estimate exceeds ``parametric_tol``;
- ``"auto"`` (default): ``"similarity"`` where the similarity law holds (the blade model has no
  hinge spring or damper), else ``"interpolation"``; ``False``: identify every speed.

Flutter points found on a parametric model are confirmed by one identification at the located
speed (:func:`whirlrom.flutter_sweep`).
"""

from __future__ import annotations

import logging
import time
from collections import Counter

import numpy as np

from .. import _validation as v
from ..parallel import TaskFailure, run_tasks
from .case import WhirlCase

__all__ = ["SweepContext", "PARAMETRIC_KINDS", "parametric_kind", "shared_model"]

log = logging.getLogger(__name__)

# a node ROM is trusted 5 % beyond its identified band, so that the ROM identified at a flutter
# speed (the case's band) serves the speeds just below it as well
_NODE_TRUST = 1.05

PARAMETRIC_KINDS = ("auto", "similarity", "interpolation")
"""Values of ``SweepContext(parametric=...)`` besides ``False``."""


_MODELS: dict = {}


def shared_model(propeller, aero):
    """The process's :class:`~whirlrom.model.PropellerModel` of ``(propeller, aero)``: built
    once (the symbolic build takes a second for the flap model), shared by every context and
    study of the process. A model is a value (its caches hold immutable results), so sharing
    it changes nothing but the time.

    Parameters
    ----------
    propeller : Propeller
        The propeller.
    aero : AeroModel or str
        Its aerodynamic model.
    """
    from ..aero.strip import aero_model
    from ..model import PropellerModel

    key = (propeller, aero_model(aero))
    try:
        model = _MODELS.get(key)
    except TypeError:  # an unhashable (user-defined) model: no sharing
        return PropellerModel(propeller, aero)
    if model is None:
        if len(_MODELS) >= 4:
            _MODELS.pop(next(iter(_MODELS)))
        model = _MODELS[key] = PropellerModel(propeller, aero)
    return model


def parametric_kind(case: WhirlCase) -> str:
    """``"similarity"`` when the similarity law holds for the case's blades (rigid blades, or
    blades without any hinge spring or damper), else ``"interpolation"``.

    Parameters
    ----------
    case : WhirlCase
        The case.
    """
    from ..blades import RigidBlade

    blade = case.propeller.blade
    if isinstance(blade, RigidBlade):
        return "similarity"
    try:
        spring = float(case.propeller.hinge_stiffness)
    except (AttributeError, TypeError, ValueError):
        return "interpolation"
    damping = float(getattr(blade, "hinge_damping", 0.0) or 0.0)
    return "similarity" if spring == 0.0 and damping == 0.0 else "interpolation"


class SweepContext:
    """Models and caches shared by sweeps of one case (spectra and ROMs per rotor speed).

    Identification-based methods (``rom``, ``pk``, ``g``, ``cfrf``) share the pulse-identified
    spectra at a rotor speed; pass the same context to several :func:`flutter_sweep` calls to
    identify each point once. The ``rom`` method takes its ROMs from a parametric model over
    the rotor speed (module notes).

    Parameters
    ----------
    case : WhirlCase
        The case.
    parametric : {'auto', 'similarity', 'interpolation'} or False
        Where the ``rom`` method's ROMs come from (module notes); False: a ROM identified at
        every speed.
    parametric_tol : float
        Interpolation only: target of the error estimate (worst-entry relative error of the
        spectra over the band) at every speed the model is asked for.
    max_nodes : int
        Interpolation only: upper bound of the identified node speeds.
    cache_dir : str, os.PathLike or False, optional
        On-disk cache of the identified spectra and fitted ROMs (:mod:`whirlrom.cache`): a
        directory, None (default: ``WHIRLROM_CACHE`` if set) or False (off).
    """

    def __init__(
        self,
        case: WhirlCase,
        *,
        parametric="auto",
        parametric_tol: float = 1e-3,
        max_nodes: int = 12,
        cache_dir=None,
    ):
        if not isinstance(case, WhirlCase):
            raise TypeError(f"case must be a WhirlCase, got {type(case).__name__}")
        self.case = case
        if parametric is not False:
            parametric = v.choice("parametric", parametric, PARAMETRIC_KINDS)
            if parametric == "auto":
                parametric = parametric_kind(case)
        self.parametric = parametric or None
        self.parametric_tol = v.real_scalar("parametric_tol", parametric_tol, low=0.0, low_open=True)
        self.max_nodes = v.integer("max_nodes", max_nodes, low=2)
        from ..cache import result_cache

        self.cache_dir = cache_dir
        self._store = result_cache(cache_dir)
        self._model = None
        self._coupled = None
        self._spectra: dict[float, object] = {}
        self._roms: dict[float, object] = {}
        self._nodes: dict[float, object] = {}
        self._param = None
        self._param_range: tuple[float, float] | None = None
        self.timings: Counter = Counter()

    def __repr__(self) -> str:
        return f"SweepContext({self.case.name or 'case'}, parametric={self.parametric!r})"

    @property
    def model(self):
        """The case's :class:`~whirlrom.model.PropellerModel` (built once)."""

        if self._model is None:
            self._model = shared_model(self.case.propeller, self.case.aero)
        return self._model

    @property
    def coupled_model(self):
        """The case's coupled CasADi model (structure + propeller, built once; Floquet)."""
        from ..coupling.nonlinear import CoupledPropellerModel

        if self._coupled is None:
            self._coupled = CoupledPropellerModel(self.case.structure, self.model)
        return self._coupled

    def _excitation(self):
        from ..identification import Pulse

        return self.case.excitation if self.case.excitation is not None else Pulse(f_max_hz=self.case.band_hz)

    def spectra(self, rotor_speed: float):
        """Pulse-identified :class:`~whirlrom.TransferMatrix` at ``rotor_speed`` (cached).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s (the airspeed follows the case's advance ratio).
        """
        key = float(rotor_speed)
        if key not in self._spectra:
            from ..identification import identify

            t0 = time.perf_counter()
            self._spectra[key] = identify(
                self.model,
                self.case.operating_point(key),
                excitation=self._excitation(),
                dofs=self.case.dofs_to_identify,
                omega=self.case.omega,
                cache_dir=self.cache_dir,
            )
            self.timings["identification"] += time.perf_counter() - t0
        return self._spectra[key]

    def cached_speeds(self) -> list[float]:
        """Rotor speeds (rad/s) whose identified spectra are in the cache."""
        return list(self._spectra)

    def rom(self, rotor_speed: float):
        """ROM fitted to :meth:`spectra` at ``rotor_speed`` (cached): identified at that speed
        (the parametric model: :meth:`parametric_rom`).

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s.
        """
        key = float(rotor_speed)
        if key not in self._roms:
            tm = self.spectra(key)
            t0 = time.perf_counter()
            opts = dict(self.case.fit_options)
            self._roms[key] = self._fit(tm, opts, ("identified", key))
            self.timings["fit"] += time.perf_counter() - t0
        return self._roms[key]

    def confirming_rom(self, rotor_speed: float):
        """ROM of spectra identified at ``rotor_speed`` (the case's band), fitted with the order
        and, as the start, the poles of the parametric model's nearest node: the one
        identification that confirms a flutter point found on the parametric model.

        Parameters
        ----------
        rotor_speed : float
            rad/s.
        """
        nodes = getattr(self._param, "nodes", None) or (
            [self._param.reference] if self._param is not None else []
        )
        if not nodes:
            return self.rom(rotor_speed)
        om = float(rotor_speed)
        ref = min(nodes, key=lambda r: abs(np.log(r.operating_point.rotor_speed / om)))
        start = np.asarray(ref.poles) * (om / ref.operating_point.rotor_speed)
        return self.node_rom(om, 1.0, n_poles=int(ref.n_poles), initial_poles=start)

    def confirm(self, rotor_speed: float):
        """Identify at ``rotor_speed`` (:meth:`confirming_rom`) and update the parametric model
        with it: a similarity model is re-based on it, an interpolated one gains it as a node.
        Returns the confirming ROM.

        Parameters
        ----------
        rotor_speed : float
            rad/s.
        """
        from ..rational.parametric import SimilarityROM

        rom = self.confirming_rom(rotor_speed)
        t0 = time.perf_counter()
        if isinstance(self._param, SimilarityROM):
            self._param = SimilarityROM(rom)
        elif self._param is not None and not np.any(np.isclose(self._param.speeds, rotor_speed, rtol=1e-12)):
            self._param = self._param.with_nodes([rom])
        self.timings["parametric model"] += time.perf_counter() - t0
        return rom

    def _fit(self, tm, opts: dict, tag: tuple, stride: int = 1):
        """``fit_rom(tm, **opts)``, through the disk cache when there is one (key: the case's
        identification inputs, ``tag`` and the fit options); on every ``stride``-th sample,
        checked between (:func:`~whirlrom.rational.thinning.thinned_fit`)."""
        from ..rational import PropellerROM, fit_rom
        from ..rational.thinning import thinned_fit

        def compute():
            return thinned_fit(tm.take, tm.omega.size, stride, lambda t: fit_rom(t, **opts))

        if self._store is None:
            return compute()
        from ..cache import cache_key

        case = self.case
        key = cache_key(
            "rom",
            case.propeller,
            case.aero,
            case.density,
            case.advance_ratio,
            self._excitation(),
            case.dofs_to_identify,
            case.omega,
            tag,
            sorted(opts.items()),
            np.asarray(tm.omega),
            stride,
        )
        return self._store.get_or_compute(PropellerROM, "rom", key, compute)

    def parametric_rom(self, rotor_speed: float):
        """The ROM at ``rotor_speed`` that the ``rom`` sweep method uses: from the parametric
        model when there is one (module notes; built over the case's rotor speeds and
        ``rotor_speed`` if not prepared), else :meth:`rom`.

        Parameters
        ----------
        rotor_speed : float
            Rotor speed, rad/s.
        """
        if self.parametric is None:
            return self.rom(rotor_speed)
        om = float(rotor_speed)
        rng = self._param_range
        if self._param is None or not (rng[0] * (1 - 1e-12) <= om <= rng[1] * (1 + 1e-12)):
            speeds = list(self.case.rotor_speeds) + [om] + (list(rng) if rng else [])
            self.prepare(speeds)
        t0 = time.perf_counter()
        out = self._param.at(om)
        self.timings["parametric evaluation"] += time.perf_counter() - t0
        return out

    # ---- the parametric model ------------------------------------------------------------
    @property
    def parametric_model(self):
        """The parametric ROM (a :class:`~whirlrom.rational.parametric.SimilarityROM` or
        :class:`~whirlrom.rational.parametric.InterpolatedROM`), or None before
        :meth:`prepare`."""
        return self._param

    def node_rom(self, rotor_speed: float, band_factor: float = 1.0, *, n_poles=None, initial_poles=None):
        """ROM of spectra identified over ``band_factor`` times the case's band (a parametric
        model's node; cached).

        Parameters
        ----------
        rotor_speed : float
            rad/s.
        band_factor : float
            Band extension (>= 1).
        n_poles : int, optional
            Order of the fit (default: the case's fit options, usually ``'auto'``).
        initial_poles : array_like, optional
            Starting poles of vector fitting (1/s).
        """
        from ..identification import identify
        from .sweep_tasks import node_excitation, node_omega

        key = (
            float(rotor_speed),
            float(band_factor),
            n_poles,
            None if initial_poles is None else tuple(np.asarray(initial_poles, complex).tolist()),
        )
        rom = self._nodes.get(key)
        if rom is None:
            t0 = time.perf_counter()
            if band_factor == 1.0:
                tm = self.spectra(rotor_speed)
            else:
                tm = identify(
                    self.model,
                    self.case.operating_point(rotor_speed),
                    excitation=node_excitation(self.case, band_factor),
                    dofs=self.case.dofs_to_identify,
                    omega=node_omega(self.case, band_factor),
                    cache_dir=self.cache_dir,
                )
            self.timings["identification"] += time.perf_counter() - t0
            t0 = time.perf_counter()
            opts = dict(self.case.fit_options)
            opts.setdefault("rank_tol", 1e-8)  # the minimal-rank refit costs ten fits; nodes need none
            if n_poles is not None:
                opts["n_poles"] = int(n_poles)
                fit_opts = dict(opts.pop("fit_options", {}) or {})
                if initial_poles is not None:
                    fit_opts["initial_poles"] = np.asarray(initial_poles, complex)
                opts["fit_options"] = fit_opts
            from ..rational.thinning import sample_stride

            rom = self._fit(tm, opts, ("node",) + key, sample_stride(tm.omega, initial_poles))
            self.timings["fit"] += time.perf_counter() - t0
            self._nodes[key] = rom
        return rom

    def prepare(self, rotor_speeds, executor=None, *, progress: bool = False) -> None:
        """Build (or extend) the parametric model so that it serves ``rotor_speeds``.

        Parameters
        ----------
        rotor_speeds : array_like
            Speeds the model will be asked for, rad/s (> 0).
        executor : None, str or concurrent.futures.Executor
            Where the node identifications run (:mod:`whirlrom.parallel`).
        progress : bool
            Progress bar over the node identifications.
        """
        from ..rational.parametric import SimilarityROM, build_parametric_rom

        if self.parametric is None:
            return
        speeds = np.unique(np.asarray([float(x) for x in rotor_speeds if x is not None], float))
        if speeds.size == 0 or speeds[0] <= 0:
            raise ValueError(f"rotor_speeds must be positive (rad/s), got {speeds}")
        lo, hi = float(speeds[0]), float(speeds[-1])
        if self._param_range is not None:
            lo, hi = min(lo, self._param_range[0]), max(hi, self._param_range[1])
            if self._param is not None and (lo, hi) == self._param_range:
                return
        t0 = time.perf_counter()
        if self.parametric == "similarity":
            # the reference at the lowest speed keeps every scaled evaluation inside its band
            self._param = SimilarityROM(self.node_rom(lo, 1.0))
        else:
            existing = list(self._param.nodes) if self._param is not None else []

            def compute(new_speeds):
                return self._compute_nodes(new_speeds, existing, executor, progress)

            self._lo = lo
            self._param = build_parametric_rom(
                compute,
                np.concatenate([speeds, [lo, hi]]),
                tol=self.parametric_tol,
                omega=self.case.omega,
                band_factor=_NODE_TRUST,
                max_nodes=self.max_nodes,
                fit_options=dict(self.case.fit_options),
                nodes=existing,
            )
        self._param_range = (lo, hi)
        self.timings["parametric model"] += time.perf_counter() - t0
        log.info("parametric ROM (%s) over %.4g..%.4g rad/s: %r", self.parametric, lo, hi, self._param)

    def _compute_nodes(self, speeds, existing, executor, progress):
        """Node ROMs at ``speeds``; the order and starting poles of each come from the nearest
        node already known (the first ones: the case's order search), so that the result does
        not depend on where a node is computed."""
        from ..parallel import is_serial
        from .sweep_tasks import NodeTask, run_node_task

        tasks = []
        for om in speeds:
            ref = (
                min(existing, key=lambda r: abs(np.log(r.operating_point.rotor_speed / om)))
                if existing
                else None
            )
            n_poles = None if ref is None else int(ref.n_poles)
            start = (
                None
                if ref is None
                else tuple((np.asarray(ref.poles) * (om / ref.operating_point.rotor_speed)).tolist())
            )
            # the node's band reaches the target band of the lowest speed in scaled frequency
            factor = max(1.0, float(om) / self._lo)
            tasks.append(NodeTask(self.case, float(om), factor, n_poles, start))
        t0 = time.perf_counter()
        if is_serial(executor):
            results = [
                self.node_rom(t.rotor_speed, t.band_factor, n_poles=t.n_poles, initial_poles=t.initial_poles)
                for t in tasks
            ]
        else:
            results = run_tasks(
                run_node_task, tasks, executor, progress=progress, desc="parametric ROM nodes"
            )
        self.timings["node identification (wall)"] += time.perf_counter() - t0
        bad = [r for r in results if isinstance(r, TaskFailure)]
        if bad:
            raise RuntimeError(
                f"identification of a parametric ROM node failed: {bad[0].error} "
                f"(task {bad[0].task.rotor_speed:.6g} rad/s)"
            )
        existing.extend(results)
        return results
