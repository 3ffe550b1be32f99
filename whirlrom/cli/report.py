"""``whirlrom report``: a readable summary of any whirlrom result file.

Every file starts with the same header (kind, schema version, writing version, creation
time). Known kinds are loaded through their class (so a damaged file is reported as such) and
summarised with their key numbers; files of other kinds list their datasets with shapes and
units.
"""

from __future__ import annotations

import math

import numpy as np

from .commands import usage

__all__ = ["report", "describe_file"]


def _header_lines(h) -> list[str]:
    return [
        f"file:      {h.path}",
        f"kind:      {h.kind} (schema {h.schema_version})",
        f"written:   by whirlrom {h.whirlrom_version or '(unknown)'}, {h.created or '(time unknown)'}",
    ]


def _op(op) -> str:
    if op is None:
        return "(none recorded)"
    return (f"{op.rotor_speed:.6g} rad/s ({op.rotor_speed * 30 / math.pi:.6g} rpm), "
            f"V = {op.airspeed:.6g} m/s, rho = {op.density:.6g} kg/m^3")


def _transfer_matrix(path) -> list[str]:
    from ..transfer_matrix import TransferMatrix

    tm = TransferMatrix.load(path)
    prov = tm.provenance
    lo, hi = (w / (2 * math.pi) for w in tm.band)
    out = [
        f"spectra:   H[{tm.n_freq}, {tm.n_outputs}, {tm.n_inputs}], outputs {', '.join(tm.outputs)}, "
        f"inputs {', '.join(tm.inputs)}",
        f"band:      {lo:.6g}..{hi:.6g} Hz, s = {tm.abscissa:g} + i omega",
        f"operating point: {_op(tm.operating_point)}",
    ]
    method = prov.get("method")
    if method is not None:
        bits = [str(method)]
        for key in ("blade_model", "aero"):
            if prov.get(key) is not None:
                bits.append(f"{key.replace('_', ' ')} {prov[key]}")
        out.append("provenance: " + ", ".join(bits))
    diag = prov.get("diagnostics") or {}
    if diag:
        keys = [(k, diag[k]) for k in ("n_simulations", "wall_time_s", "slowest_decay_rate") if k in diag]
        out.append("diagnostics: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                               for k, v in keys))
    peak = np.abs(tm.H).max(axis=0)
    i, j = np.unravel_index(int(np.argmax(peak)), peak.shape)
    unit = tm.unit(tm.outputs[i], tm.inputs[j])
    out.append(f"peak entry: |{tm.outputs[i]}/{tm.inputs[j]}| = {peak[i, j]:.4g} {unit}")
    return out


def _rom(path) -> list[str]:
    from ..rational import PropellerROM

    rom = PropellerROM.load(path)
    return rom.fit_report().splitlines()


def _sweep(path) -> list[str]:
    from ..studies.sweep import FlutterSweep

    sw = FlutterSweep.load(path)
    om = sw.rotor_speeds
    out = [
        f"method:    {sw.method}, case {sw.case_name or '(unnamed)'}",
        f"speeds:    {om.size} rotor speeds {om[0]:.6g}..{om[-1]:.6g} rad/s "
        f"({om[0] * 30 / math.pi:.6g}..{om[-1] * 30 / math.pi:.6g} rpm), airspeed {sw.airspeeds[0]:.5g}.."
        f"{sw.airspeeds[-1]:.5g} m/s",
        f"modes:     {', '.join(sw.labels)}",
    ]
    if not sw.flutter_points:
        out.append("flutter:   no damping zero crossing in the sweep")
    for p in sw.flutter_points:
        kind = "onset" if p.onset else "restabilisation"
        out.append(f"flutter:   {kind} of {p.mode} at {p.rotor_speed:.8g} rad/s "
                   f"({p.rotor_speed_rpm:.6g} rpm), "
                   f"V = {p.airspeed:.6g} m/s, f = {p.frequency_hz:.6g} Hz")
    zeta = sw.damping_ratio
    if np.isfinite(zeta).any():
        k = np.unravel_index(int(np.nanargmin(zeta)), zeta.shape)
        out.append(f"least damping: {zeta[k]:.4g} ({sw.labels[k[1]]} at {om[k[0]]:.6g} rad/s)")
    if sw.failures:
        out.append(f"failures:  {len(sw.failures)} (first at {sw.failures[0][0]:.6g} rad/s: "
                   f"{sw.failures[0][1]})")
    if sw.timings:
        out.append("timings:   " + ", ".join(f"{k} {v:.3g} s" for k, v in sw.timings.items()))
    return out


def _stability_map(path) -> list[str]:
    from ..studies.maps import StabilityMap

    return StabilityMap.load(path).summary().splitlines()


def _generic(path) -> list[str]:
    import h5py

    out = ["datasets:"]
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                units = obj.attrs.get("units", "")
                if isinstance(units, bytes):
                    units = units.decode()
                extra = f", units {units}" if units else ""
                out.append(f"  {name}: shape {obj.shape}, {obj.dtype}{extra}")
        f.visititems(visit)
    return out


_KINDS = {
    "TransferMatrix": _transfer_matrix,
    "PropellerROM": _rom,
    "FlutterSweep": _sweep,
    "StabilityMap": _stability_map,
}


def describe_file(path) -> str:
    """The summary ``whirlrom report`` prints for one file.

    Parameters
    ----------
    path : str or os.PathLike
        A whirlrom HDF5 file.

    Returns
    -------
    str

    Raises
    ------
    whirlrom.io.WhirlromFileError
        Not a whirlrom file, or damaged.
    """
    from ..io import read_header

    h = read_header(path)
    body = _KINDS.get(h.kind, _generic)
    try:
        lines = body(path)
    except ImportError:  # a kind whose class this installation does not have
        lines = _generic(path)
    return "\n".join(_header_lines(h) + lines)


def report(args) -> int:
    """``whirlrom report``: print the summary of each file.

    Parameters
    ----------
    args : argparse.Namespace
        ``files``.
    """
    with usage():
        texts = [describe_file(p) for p in args.files]
    print("\n\n".join(texts))
    return 0
