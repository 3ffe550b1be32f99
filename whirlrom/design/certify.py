"""Certified stable regions of structural parameters: Lyapunov LMIs on the ROM-coupled model.

At one operating point the coupled state matrix ``S`` is affine in the structure's stiffnesses
and viscous dampers (they enter ``K_eff`` and ``D_eff`` linearly, ``M_eff`` does not depend on
them, and the feed-through elimination keeps ``S`` affine; ``docs/design.md#certified-stable-regions``).
For a box of such parameters, with normalised coordinates ``theta in [0, 1]^m``,
``S(theta) = A_0 + sum_i theta_i A_i`` lies in the convex hull of the vertex matrices.

*Common quadratic Lyapunov function* (Boyd et al. 1994, ch. 5): ``P > 0`` with

    A_v^T P + P A_v + 2 alpha P < 0   at every vertex v

certifies every design in the box with decay rate ``alpha`` (``Re lambda <= -alpha``). With the
damping-cone region of Chilali & Gahinet (1996), ``zeta >= zeta_min`` (half-angle ``t``,
``cos t = zeta_min``), also

    [[sin t (A^T P + P A), cos t (A^T P - P A)], [cos t (P A - A^T P), sin t (A^T P + P A)]] < 0.

*Affine parameter-dependent Lyapunov function* (Gahinet, Apkarian & Chilali 1996):
``P(theta) = P_0 + sum_i theta_i P_i``; the conditions above at the vertices with ``P_v`` plus
multi-convexity along each axis, ``A_i^T P_i + P_i A_i >= 0`` (and the cone block of
``(A_i, P_i)``), certify the whole box. A common ``P`` can only follow a lightly damped mode
whose frequency moves by less than about twice its decay rate across the box (for one
oscillator, ``Delta omega < 2 (sigma - alpha)``), so boxes spanning a hertz in a pylon
frequency need the parameter-dependent form.

Numerics. The states ``(q, q', x)`` have very different scales (rad, rad/s, the ROM's own
states) and the spectrum spans lightly damped whirl modes (decay ~0.1 1/s) and fast
aerodynamic lags (~500 1/s). The LMIs are therefore solved in the real modal coordinates of
the box centre, ``z = T w`` (well scaled: at the centre ``P = I`` gives ``A^T + A = 2 Re lambda``
per mode, so the solver only has to follow the vertex deviations), and the certificate is
mapped back, ``P = T^-T P_w T^-1``, and *verified in the original coordinates by eigenvalues*,
independently of the SDP solver's accuracy: only a verified certificate is reported.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .. import _validation as v
from .._threads import blas_confined
from ..coupling.coupled_system import CoupledSystem
from ..structure.parameters import parameter
from .lyapunov import _LMI, _real_modal_transform, _sym, _verify

__all__ = [
    "BoxCertificate",
    "SampledBox",
    "VertexSet",
    "certify_box",
    "largest_certified_box",
    "sample_box",
    "vertex_set",
]

logger = logging.getLogger(__name__)

_BOX_KINDS = ("stiffness", "damping", "frequency")


@dataclass(frozen=True, eq=False)
class VertexSet:
    """Vertex state matrices of a parameter box at one operating point.

    Parameters
    ----------
    names : tuple of str
        Box parameters (stiffnesses, dampers or uncoupled frequencies).
    lower, upper : ndarray, shape (m,)
        Box bounds, in the parameters' units.
    rotor_speed : float
        rad/s.
    values : ndarray, shape (2^m, m)
        Parameter values at each vertex (``itertools.product`` order of (lower, upper)).
    theta : ndarray, shape (2^m, m)
        Normalised affine coordinates of the vertices (0 or 1).
    A : ndarray, shape (2^m, N, N)
        Coupled state matrices ``S`` (states ``(q, q', x)`` of :class:`CoupledSystem`).
    affinity_error : float
        ``max |S(centre) - mean_v S_v| / max |S|`` (round-off for an affine parametrisation).
    state_labels : tuple of str
        Names of the ``N`` states.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    rotor_speed: float
    values: np.ndarray
    theta: np.ndarray
    A: np.ndarray
    affinity_error: float
    state_labels: tuple[str, ...]

    def __post_init__(self):
        for name in ("lower", "upper", "values", "theta", "A"):
            object.__setattr__(self, name, v.frozen_array(getattr(self, name)))

    @property
    def slopes(self) -> np.ndarray:
        """``A_i = S(e_i) - S(0)`` of the affine parametrisation, shape (m, N, N)."""
        base = self.A[0]
        out = []
        for i in range(len(self.names)):
            e = np.zeros(len(self.names))
            e[i] = 1.0
            j = int(np.flatnonzero(np.all(self.theta == e, axis=1))[0])
            out.append(self.A[j] - base)
        return v.frozen_array(np.array(out))


def _box(structure, box: Mapping, propeller):
    if not isinstance(box, Mapping) or not box:
        raise ValueError(
            "box must map at least one parameter name to (lower, upper), e.g. "
            "{'pitch_frequency_hz': (6.5, 7.5), 'yaw_frequency_hz': (6.5, 7.5)}"
        )
    names, lo, hi = [], [], []
    for name, bounds in box.items():
        p = parameter(structure, name)
        if p.kind not in _BOX_KINDS:
            raise ValueError(
                f"box parameter {name!r} ({p.kind}) does not enter the coupled state matrix affinely; "
                "boxes take stiffnesses, viscous dampers or uncoupled frequencies (stiffness "
                "boxes in frequency units)"
            )
        try:
            a, b = bounds
        except (TypeError, ValueError):
            raise ValueError(f"box[{name!r}] must be (lower, upper), got {bounds!r}") from None
        a = p.check(a, f"box[{name!r}] lower bound")
        b = p.check(b, f"box[{name!r}] upper bound")
        if not b > a:
            raise ValueError(f"box[{name!r}]: empty box, lower {a!r} must be < upper {b!r} {p.units}")
        names.append(name)
        lo.append(a)
        hi.append(b)
    from .variables import _check_conflicts

    _check_conflicts(structure, names)
    return tuple(names), np.array(lo), np.array(hi)


def _hub_at(case, hub, rotor_speed, context):
    if hub is not None:
        return hub
    from ..studies.sweep import SweepContext

    ctx = context if context is not None else SweepContext(case)
    return ctx.rom(rotor_speed)


def vertex_set(case, box: Mapping, *, rotor_speed: float | None = None, hub=None, context=None) -> VertexSet:
    """The coupled state matrices at the vertices of a parameter box.

    Parameters
    ----------
    case : WhirlCase
        The case (structure, propeller, constant-advance line).
    box : mapping
        ``{name: (lower, upper)}`` of stiffnesses, viscous dampers or uncoupled frequencies
        (e.g. ``pitch_frequency_hz``; a frequency box is a stiffness box, ``K = I (2 pi f)^2``).
    rotor_speed : float, optional
        Rotor speed of the operating point, rad/s (default: the case's nominal rotor speed).
    hub : HubStateSpace or object with ``hub_state_space()``, optional
        Hub model at that speed (default: the case's identified ROM there, ``context.rom``).
    context : SweepContext, optional
        Shares identified spectra and ROMs.

    Returns
    -------
    VertexSet

    Raises
    ------
    ValueError
        Unknown or non-affine parameters, empty bounds, or a state matrix that is not affine
        in the box parameters (checked at the box centre).
    """
    om = _speed(case, rotor_speed)
    names, lo, hi = _box(case.structure, box, case.propeller)
    hubm = _hub_at(case, hub, om, context)
    op = case.operating_point(om)
    params = [parameter(case.structure, n) for n in names]

    def matrix(vals):
        st = case.structure
        for p, x in zip(params, vals, strict=True):
            st = p.apply(st, x, case.propeller)
        return CoupledSystem(st, hubm, op)

    theta = np.array(list(itertools.product((0.0, 1.0), repeat=len(names))))
    values = np.where(theta > 0, hi, lo)
    systems = [matrix(x) for x in values]
    A = np.array([np.asarray(cs.state_matrix) for cs in systems])
    # the centre of the affine coordinates (for a frequency: the mean stiffness)
    centre = []
    for p, a, b in zip(params, lo, hi, strict=True):
        if p.kind == "frequency":
            centre.append(math.sqrt(0.5 * (a**2 + b**2)))
        else:
            centre.append(0.5 * (a + b))
    Ac = np.asarray(matrix(centre).state_matrix)
    err = float(np.max(np.abs(Ac - A.mean(axis=0))) / max(np.max(np.abs(A)), 1e-300))
    if err > 1e-9:
        raise ValueError(
            f"the coupled state matrix is not affine in {names} (centre deviates by {err:.2e} of "
            "max|S|): the certificate would not cover the box"
        )
    return VertexSet(
        names=names,
        lower=lo,
        upper=hi,
        rotor_speed=om,
        values=values,
        theta=theta,
        A=A,
        affinity_error=err,
        state_labels=systems[0].state_labels,
    )


def _speed(case, rotor_speed):
    if rotor_speed is None:
        rotor_speed = case.nominal_rotor_speed
        if rotor_speed is None:
            raise ValueError("rotor_speed (rad/s) is required: the case has no nominal_rotor_speed")
    return v.real_scalar("rotor_speed", rotor_speed, low=0.0, low_open=True)


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class BoxCertificate:
    """A (verified) Lyapunov certificate of a parameter box, or why there is none.

    Parameters
    ----------
    vertices : VertexSet
        The box and its vertex state matrices.
    certified : bool
        Whether every design in the box is certified.
    status : str
        ``'certified'``, ``'not certified'`` (no certificate found: the box may be too large
        for the Lyapunov form), ``'unstable'`` (a vertex design is unstable) or
        ``'infeasible'`` (a vertex design violates the asked damping cone).
    message : str
        Explanation.
    lyapunov : str
        ``'common'`` (one ``P``) or ``'affine'`` (``P(theta)`` affine in the box coordinates).
    decay_rate : float
        Certified decay rate ``alpha`` (``Re lambda <= -alpha`` everywhere in the box), 1/s;
        NaN when not certified.
    min_damping_ratio : float or None
        Certified damping-cone bound ``zeta_min``, if asked for.
    P : ndarray or None, shape (2^m, N, N)
        Lyapunov matrices at the vertices (equal for ``'common'``), original coordinates
        ``(q, q', x)``.
    checks : mapping
        Eigenvalue verification in the original coordinates: ``P_min_eig``,
        ``decay_max_eig`` (and ``cone_max_eig``), ``curvature_min_eig``,
        ``curvature_allowance`` (affine form).
    vertex_decay : ndarray, shape (2^m,)
        True decay rate ``-max Re lambda`` of each vertex design, 1/s (an upper bound of any
        certificate).
    solver : str
        SDP solver of the final certificate.
    n_lmi_states : int
        Size of the LMI (states of the coupled system).
    bisections : int
        LMI solves of the bisection.
    timings : mapping
        Seconds per stage.
    """

    vertices: VertexSet
    certified: bool
    status: str
    message: str
    lyapunov: str
    decay_rate: float
    min_damping_ratio: float | None
    P: np.ndarray | None
    checks: Mapping
    vertex_decay: np.ndarray
    solver: str = ""
    n_lmi_states: int = 0
    bisections: int = 0
    timings: Mapping = field(default_factory=dict)

    def __post_init__(self):
        from ..io import FrozenDict

        if self.P is not None:
            object.__setattr__(self, "P", v.frozen_array(self.P))
        object.__setattr__(self, "vertex_decay", v.frozen_array(self.vertex_decay))
        object.__setattr__(self, "checks", FrozenDict({k: float(x) for k, x in dict(self.checks).items()}))
        object.__setattr__(self, "timings", FrozenDict({k: float(x) for k, x in dict(self.timings).items()}))

    @property
    def P_centre(self) -> np.ndarray | None:
        """Lyapunov matrix at the centre of the box coordinates (the mean of the vertex
        matrices: exact for the affine form), (N, N)."""
        return None if self.P is None else v.frozen_array(self.P.mean(axis=0))

    def to_json_dict(self) -> dict:
        """The certificate in the project's JSON layout::

            {"rotor_speed", "box": {name: [lo, hi]}, "decay_rate", "P": [[...]],
             "vertices": [{name: value, ..., "A": [[...]]}, ...], ...}

        ``P`` is the common Lyapunov matrix (``'common'``) or the value at the box centre
        (``'affine'``; then every vertex also carries its own ``"P"``, and ``"lyapunov"``
        says how to check it). Extra keys: ``lyapunov``, ``certified``, ``status``,
        ``min_damping_ratio``, ``vertex_decay``, ``checks``, ``states``.
        """
        vs = self.vertices
        out = {
            "rotor_speed": vs.rotor_speed,
            "box": {n: [float(a), float(b)] for n, a, b in zip(vs.names, vs.lower, vs.upper, strict=True)},
            "decay_rate": self.decay_rate if self.certified else None,
            "P": None
            if self.P is None
            else (self.P[0] if self.lyapunov == "common" else self.P_centre).tolist(),
            "vertices": [],
            "lyapunov": self.lyapunov,
            "check": _CHECK_TEXT[self.lyapunov],
            "certified": self.certified,
            "status": self.status,
            "min_damping_ratio": self.min_damping_ratio,
            "vertex_decay": [float(x) for x in self.vertex_decay],
            "checks": dict(self.checks),
            "states": list(vs.state_labels),
        }
        for k in range(vs.A.shape[0]):
            entry = {n: float(x) for n, x in zip(vs.names, vs.values[k], strict=True)}
            entry["A"] = vs.A[k].tolist()
            if self.P is not None and self.lyapunov == "affine":
                entry["P"] = self.P[k].tolist()
            out["vertices"].append(entry)
        return out


_CHECK_TEXT = {
    "common": "P > 0 and A^T P + P A + 2 decay_rate P < 0 at every vertex",
    "affine": (
        "every vertex: its P > 0 and A^T P + P A + 2 decay_rate P < 0; multi-convexity along each "
        "box axis i: with A_i, P_i the differences between the vertex at theta = e_i and the one at "
        "theta = 0, A_i^T P_i + P_i A_i >= 0"
    ),
}


@dataclass(frozen=True, eq=False)
class SampledBox:
    """Dense sampling of a parameter box (the truth a certificate is compared with).

    Parameters
    ----------
    names : tuple of str
        Box parameters.
    grids : tuple of ndarray
        Sample values of each parameter.
    abscissa : ndarray
        ``max Re lambda`` of each sampled design (grid shape), 1/s.
    min_damping : ndarray
        Least damping ratio of each sampled design (grid shape).
    """

    names: tuple[str, ...]
    grids: tuple
    abscissa: np.ndarray
    min_damping: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "grids", tuple(v.frozen_array(g) for g in self.grids))
        object.__setattr__(self, "abscissa", v.frozen_array(self.abscissa))
        object.__setattr__(self, "min_damping", v.frozen_array(self.min_damping))

    @property
    def decay_rate(self) -> float:
        """Sampled decay rate ``min(-max Re lambda)`` over the box, 1/s."""
        return float(-np.max(self.abscissa))

    @property
    def damping_ratio(self) -> float:
        """Least damping ratio over the samples."""
        return float(np.min(self.min_damping))

    @property
    def worst(self) -> dict:
        """Parameter values of the least-decaying sample."""
        idx = np.unravel_index(int(np.argmax(self.abscissa)), self.abscissa.shape)
        return {n: float(g[i]) for n, g, i in zip(self.names, self.grids, idx, strict=True)}


@blas_confined
def sample_box(
    case, box: Mapping, *, n: int = 21, rotor_speed: float | None = None, hub=None, context=None
) -> SampledBox:
    """Spectral abscissa and least damping ratio on a dense grid of a parameter box.

    Parameters
    ----------
    case : WhirlCase
        The case.
    box : mapping
        ``{name: (lower, upper)}`` (as :func:`vertex_set`; any structural parameter).
    n : int
        Samples per parameter (>= 2), end points included.
    rotor_speed : float, optional
        rad/s (default: the case's nominal rotor speed).
    hub : HubStateSpace or object with ``hub_state_space()``, optional
        Hub model (default: the case's ROM at that speed).
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    """
    from .._eigen import damping_ratio

    om = _speed(case, rotor_speed)
    n = v.integer("n", n, low=2)
    hubm = _hub_at(case, hub, om, context)
    op = case.operating_point(om)
    names = tuple(box)
    params = [parameter(case.structure, nm) for nm in names]
    grids = []
    for nm, p in zip(names, params, strict=True):
        a, b = box[nm]
        grids.append(np.linspace(p.check(a), p.check(b), n))
    shape = tuple(g.size for g in grids)
    absc = np.empty(shape)
    zmin = np.empty(shape)
    for idx in itertools.product(*(range(s) for s in shape)):
        st = case.structure
        for p, g, i in zip(params, grids, idx, strict=True):
            st = p.apply(st, g[i], case.propeller)
        lam = np.linalg.eigvals(np.asarray(CoupledSystem(st, hubm, op).state_matrix))
        absc[idx] = float(np.max(lam.real))
        zmin[idx] = float(np.min(damping_ratio(lam)))
    return SampledBox(names=names, grids=tuple(grids), abscissa=absc, min_damping=zmin)


@blas_confined
def certify_box(
    case,
    box: Mapping,
    *,
    rotor_speed: float | None = None,
    hub=None,
    context=None,
    lyapunov: str = "common",
    decay_rate: float | None = None,
    min_damping_ratio: float | None = None,
    solver: str = "auto",
    rtol: float = 1e-3,
    max_bisections: int = 30,
) -> BoxCertificate:
    """Certify every design in a box of stiffnesses (or dampers) at one operating point.

    Parameters
    ----------
    case : WhirlCase
        The case.
    box : mapping
        ``{name: (lower, upper)}`` of stiffnesses, viscous dampers or uncoupled frequencies,
        e.g. ``{"pitch_frequency_hz": (6.5, 7.5), "yaw_frequency_hz": (6.5, 7.5)}``.
    rotor_speed : float, optional
        rad/s (default: the case's nominal rotor speed).
    hub : HubStateSpace or object with ``hub_state_space()``, optional
        Hub model at that speed (default: the case's ROM there).
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    lyapunov : {'common', 'affine'}
        One quadratic Lyapunov function for the box, or one affine in the box coordinates
        with multi-convexity (module notes).
    decay_rate : float, optional
        Decay rate ``alpha`` to certify (1/s, >= 0); None: the largest one, by bisection.
    min_damping_ratio : float, optional
        Also certify the damping cone ``zeta >= min_damping_ratio`` (Chilali & Gahinet).
    solver : {'auto', 'CLARABEL', 'SCS'}
        SDP solver tried first (the other is the fallback); ``'auto'``: Clarabel for small
        LMIs, SCS for larger ones.
    rtol : float
        Relative resolution of the bisection on ``alpha`` (of the vertices' true decay).
    max_bisections : int
        Bisection steps at most.

    Returns
    -------
    BoxCertificate
        ``status`` ``'unstable'`` when a vertex design is unstable (no certificate can exist),
        ``'not certified'`` when no (verified) certificate was found.
    """
    t0 = time.perf_counter()
    v.choice("lyapunov", lyapunov, ("common", "affine"))
    v.choice("solver", solver, ("auto", "CLARABEL", "SCS"))
    om = _speed(case, rotor_speed)
    hubm = _hub_at(case, hub, om, context)
    vs = vertex_set(case, box, rotor_speed=om, hub=hubm)
    zeta = None
    if min_damping_ratio is not None:
        zeta = v.real_scalar("min_damping_ratio", min_damping_ratio, low=0.0, high=1.0, high_open=True)
    lam_v = [np.linalg.eigvals(A) for A in vs.A]
    vdecay = np.array([-float(np.max(lam.real)) for lam in lam_v])
    from .._eigen import damping_ratio

    vzeta = min(float(np.min(damping_ratio(lam))) for lam in lam_v)

    def result(
        certified, status, message, alpha=math.nan, P=None, checks=None, solver_name="", steps=0, nr=0
    ):
        return BoxCertificate(
            vertices=vs,
            certified=certified,
            status=status,
            message=message,
            lyapunov=lyapunov,
            decay_rate=alpha,
            min_damping_ratio=zeta,
            P=P,
            checks=checks or {},
            vertex_decay=vdecay,
            solver=solver_name,
            n_lmi_states=nr,
            bisections=steps,
            timings={"total": time.perf_counter() - t0},
        )

    worst = int(np.argmin(vdecay))
    if vdecay[worst] <= 0:
        where = ", ".join(f"{n} = {x:.6g}" for n, x in zip(vs.names, vs.values[worst], strict=True))
        return result(
            False,
            "unstable",
            f"the design at the vertex {where} is unstable (max Re lambda = "
            f"{-vdecay[worst]:.4g} 1/s): no certificate can exist for this box",
        )
    if zeta is not None and vzeta <= zeta:
        return result(
            False,
            "infeasible",
            f"a vertex design has damping ratio {vzeta:.4g} <= min_damping_ratio "
            f"{zeta:.4g}: no certificate of the damping cone can exist",
        )
    T = _real_modal_transform(vs.A.mean(axis=0))
    Tinv = np.linalg.inv(T)
    lmi = _LMI(np.einsum("ij,vjk,kl->vil", Tinv, vs.A, T), vs.theta, zeta, lyapunov, solver)
    n_states = vs.A.shape[1]
    steps = 0

    def attempt(alpha):
        nonlocal steps
        steps += 1
        P_scaled, name = lmi.solve(alpha)
        if P_scaled is None:
            return None, name, None
        P_full = np.array([_sym(Tinv.T @ P @ Tinv) for P in P_scaled])
        ok, checks = _verify(vs.A, vs.theta, P_full, alpha, zeta)
        logger.info("alpha %.6g: solver %s, verified %s", alpha, name, ok)
        if not ok:
            return None, f"{name}: the solution failed the eigenvalue verification", checks
        return P_full, name, checks

    alpha_hi = float(vdecay.min())
    if decay_rate is not None:
        alpha = v.real_scalar("decay_rate", decay_rate, low=0.0)
        if alpha >= alpha_hi:
            return result(
                False,
                "not certified",
                f"decay_rate {alpha:.6g} 1/s is not below the slowest vertex decay {alpha_hi:.6g} 1/s",
                nr=n_states,
            )
        P, name, checks = attempt(alpha)
        if P is None:
            return result(
                False,
                "not certified",
                f"no verified {lyapunov} Lyapunov certificate at decay rate {alpha:.6g} 1/s ({name}); the "
                + (
                    "Lyapunov form may be too conservative for this box: shrink it or use lyapunov='affine'"
                    if lyapunov == "common"
                    else "box may be too large or the decay rate too close to the vertices'"
                ),
                steps=steps,
                nr=n_states,
            )
        return result(True, "certified", "certified", alpha, P, checks, name, steps, n_states)
    P, name, checks = attempt(0.0)
    if P is None:
        return result(
            False,
            "not certified",
            f"no verified {lyapunov} Lyapunov certificate even at decay rate 0 ({name}); every vertex "
            f"is stable (slowest decay {alpha_hi:.4g} 1/s), so the Lyapunov form is too conservative "
            "for this box: shrink it or use lyapunov='affine'",
            steps=steps,
            nr=n_states,
        )
    lo, hi = 0.0, alpha_hi
    best = (0.0, P, name, checks)
    for _ in range(v.integer("max_bisections", max_bisections, low=1)):
        if hi - lo <= v.real_scalar("rtol", rtol, low=0.0, low_open=True) * alpha_hi:
            break
        mid = 0.5 * (lo + hi)
        P, name, checks = attempt(mid)
        if P is None:
            hi = mid
        else:
            lo = mid
            best = (mid, P, name, checks)
    alpha, P, name, checks = best
    return result(
        True,
        "certified",
        f"certified decay rate {alpha:.6g} 1/s (slowest vertex {alpha_hi:.6g} 1/s)",
        alpha,
        P,
        checks,
        name,
        steps,
        n_states,
    )


@blas_confined
def largest_certified_box(
    case,
    centre: Mapping,
    half_widths: Mapping,
    *,
    decay_rate: float = 0.0,
    min_damping_ratio: float | None = None,
    lyapunov: str = "affine",
    rotor_speed: float | None = None,
    hub=None,
    context=None,
    solver: str = "auto",
    rtol: float = 1e-2,
    max_scale: float = 64.0,
    max_bisections: int = 20,
):
    """The largest box ``centre +- t half_widths`` certified with decay rate ``decay_rate``.

    Parameters
    ----------
    case : WhirlCase
        The case.
    centre : mapping
        Design at the centre, ``{name: value}``.
    half_widths : mapping
        Shape of the box, ``{name: half width}`` (same names, > 0).
    decay_rate : float
        Decay rate to certify, 1/s (>= 0).
    min_damping_ratio : float, optional
        Also certify the damping cone.
    lyapunov : {'common', 'affine'}
        Lyapunov form.
    rotor_speed : float, optional
        rad/s (default: the case's nominal rotor speed).
    hub : HubStateSpace or object with ``hub_state_space()``, optional
        Hub model (default: the case's ROM at that speed).
    context : SweepContext, optional
        Shares identified spectra and ROMs.
    solver : {'auto', 'CLARABEL', 'SCS'}
        SDP solver tried first.
    rtol : float
        Relative resolution of the scale ``t``.
    max_scale : float
        Largest scale tried.
    max_bisections : int
        Bisection steps at most.

    Returns
    -------
    tuple (float, BoxCertificate)
        The scale ``t`` and the certificate of that box.

    Raises
    ------
    ValueError
        The centre design is unstable (or does not reach ``decay_rate``): no box around it
        can be certified.
    """
    from .._eigen import damping_ratio

    om = _speed(case, rotor_speed)
    hubm = _hub_at(case, hub, om, context)
    if set(centre) != set(half_widths):
        raise ValueError(
            f"centre and half_widths must name the same parameters, got {sorted(centre)} and "
            f"{sorted(half_widths)}"
        )
    names = list(centre)
    c = np.array([parameter(case.structure, n).check(centre[n], f"centre[{n!r}]") for n in names])
    w = np.array(
        [v.real_scalar(f"half_widths[{n!r}]", half_widths[n], low=0.0, low_open=True) for n in names]
    )
    st = case.structure
    for n, x in zip(names, c, strict=True):
        st = parameter(case.structure, n).apply(st, x, case.propeller)
    lam = np.asarray(CoupledSystem(st, hubm, case.operating_point(om)).eigenvalues)
    alpha = v.real_scalar("decay_rate", decay_rate, low=0.0)
    if -float(np.max(lam.real)) <= alpha:
        raise ValueError(
            f"the centre design {dict(zip(names, c.tolist(), strict=True))} has max Re lambda = "
            f"{float(np.max(lam.real)):.4g} 1/s: it is unstable (or decays slower than {alpha:.4g} 1/s), "
            "so no box around it can be certified"
        )
    if min_damping_ratio is not None and float(np.min(damping_ratio(lam))) <= min_damping_ratio:
        raise ValueError(
            f"the centre design has damping ratio {float(np.min(damping_ratio(lam))):.4g} <= "
            f"min_damping_ratio {min_damping_ratio}: no box around it can be certified"
        )
    lows = [parameter(case.structure, n).low for n in names]

    def box_at(t):
        out = {}
        for n, ci, wi, low in zip(names, c, w, lows, strict=True):
            a = ci - t * wi
            if low is not None:
                a = max(a, low + 1e-12 * max(abs(ci), 1.0))
            out[n] = (a, ci + t * wi)
        return out

    def cert(t):
        return certify_box(
            case,
            box_at(t),
            rotor_speed=om,
            hub=hubm,
            lyapunov=lyapunov,
            decay_rate=alpha,
            min_damping_ratio=min_damping_ratio,
            solver=solver,
        )

    t = 1.0 / 16.0
    res = cert(t)
    while not res.certified:
        t /= 2.0
        if t < 1e-6:
            raise ValueError(
                f"no box around the centre could be certified, even at scale {t:.1e} of half_widths "
                f"({res.message})"
            )
        res = cert(t)
    lo, best, hi = t, res, None
    while hi is None and 2.0 * lo <= max_scale:
        res = cert(2.0 * lo)
        if res.certified:
            lo, best = 2.0 * lo, res
        else:
            hi = 2.0 * lo
    if hi is None:
        return lo, best
    for _ in range(v.integer("max_bisections", max_bisections, low=1)):
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi)
        res = cert(mid)
        if res.certified:
            lo, best = mid, res
        else:
            hi = mid
    return lo, best
