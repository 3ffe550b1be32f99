"""The reference case end to end (``whirlrom demo``).

Exact and pulse-identified hub spectra, harmonic reference samples, Houbolt-Reed derivatives,
ROM fits, and rotor-speed sweeps for rigid and flap blades with every method; figures, HDF5
files and ``summary.json`` in the output folder. A stage that fails is reported in the
summary and the others still run. An interrupt (Ctrl-C) stops the demo: ``summary.json`` then
says ``"complete": false, "interrupted": true`` and names the stage, and the KeyboardInterrupt
is raised again. Every file is written whole (atomically) or not at all.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from .. import _interrupts
from ..io.files import write_text

__all__ = ["run_demo", "run_stages", "DemoTask", "DemoResult", "DEMO_METHODS"]

log = logging.getLogger(__name__)

DEMO_METHODS = ("exact", "floquet", "rom", "pk", "g", "cfrf", "houbolt_reed")


@dataclass
class DemoResult:
    """What the demo produced.

    Attributes
    ----------
    out_dir : Path
    summary : dict
        The content of ``summary.json``.
    files : list of Path
        Figures and data files written.
    """

    out_dir: Path
    summary: dict = field(default_factory=dict)
    files: list = field(default_factory=list)

    def summary_text(self) -> str:
        """The summary as plain text, what ``whirlrom demo`` prints and writes to ``summary.txt``.

        One line per blade variant with the identified (and ROM) spectra errors against the
        exact ones (max in-plane per-entry error, dimensionless), then per blade variant and
        method the flutter onset (rotor speed in rad/s and rpm, airspeed in m/s, frequency in
        Hz, critical mode) or why there is none, the failed stages, and the wall times in s.

        Returns
        -------
        str
            Several lines, without a trailing newline.
        """
        lines = ["whirlrom demo: reference case (3 blades, 8 strips, 23 Hz, 100 m/s, pitch/yaw pylon)"]
        for blade, s in self.summary.get("spectra", {}).items():
            errs = ", ".join(f"{k} {v:.1e}" for k, v in s.get("errors_vs_exact", {}).items())
            extra = f", ROM {s['rom_states']} states" if "rom_states" in s else ""
            lines.append(f"  spectra {blade:5s}: max in-plane error vs exact: {errs}{extra}")
        for blade, methods in self.summary.get("flutter", {}).items():
            lines.append(f"  flutter, {blade} blades:")
            for m, p in methods.items():
                if p is None:
                    lines.append(f"    {m:13s} no flutter in the sweep")
                elif "error" in p:
                    lines.append(f"    {m:13s} failed: {p['error']}")
                else:
                    lines.append(
                        f"    {m:13s} {p['rotor_speed_rad_s']:8.3f} rad/s ({p['rotor_speed_rpm']:6.1f} rpm)  "
                        f"V = {p['airspeed_m_s']:6.2f} m/s  f = {p['frequency_hz']:.4f} Hz  {p['mode']}"
                    )
        for k, msg in self.summary.get("errors", {}).items():
            lines.append(f"  stage {k} failed: {msg}")
        if self.summary.get("interrupted"):
            lines.append(f"  INTERRUPTED during stage {self.summary.get('interrupted_stage')}: the results "
                         "are incomplete")
        t = self.summary.get("timings_s", {})
        lines.append(
            f"  total {t.get('total', 0.0):.1f} s; stages: "
            + ", ".join(f"{k} {v:.1f} s" for k, v in t.items() if k != "total")
        )
        return "\n".join(lines)


def _flutter_entry(sweep) -> dict | None:
    p = sweep.onset
    if p is None:
        return None
    return {
        "rotor_speed_rad_s": p.rotor_speed,
        "rotor_speed_rpm": p.rotor_speed_rpm,
        "airspeed_m_s": p.airspeed,
        "frequency_hz": p.frequency_hz,
        "mode": p.mode,
    }


def _save_figure(fig, path: Path) -> None:
    # whole file or none: a temporary file renamed over the destination
    tmp = path.with_name(f".whirlrom-fig-{os.getpid()}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, dpi=120, format=path.suffix[1:])
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


_STAGES = (("spectra", "rigid"), ("spectra", "flap"), ("sweep", "rigid"), ("sweep", "flap"))
"""The stages in the order of a serial run."""

_WORKER_PLAN = ((("sweep", "flap"),), (("spectra", "rigid"), ("sweep", "rigid"), ("spectra", "flap")))
"""The stages of the two worker processes, the longest task first. Measured (full demo, two
cores): sweep flap 18.4 s against spectra rigid 3.4 s + sweep rigid 5.2 s + spectra flap
3.7 s; one worker per blade model would put 22.1 s on the flap worker."""


@dataclass(frozen=True)
class DemoTask:
    """Stages of the demo run in one process (a picklable task for :mod:`whirlrom.parallel`).

    Parameters
    ----------
    stages : tuple of (str, str)
        ``(kind, blade)`` pairs, kind ``"spectra"`` or ``"sweep"``, blade a reference blade
        variant, run in this order.
    out_dir : str
        Output folder.
    quick : bool
        Coarse sweeps and no harmonic samples.
    methods : tuple of str
        Sweep methods.
    progress : bool
        Progress bars inside the task (serial runs only).
    """

    stages: tuple
    out_dir: str
    quick: bool = False
    methods: tuple = DEMO_METHODS
    progress: bool = False


def _run_stage(kind: str, blade: str, task: DemoTask, part: dict) -> None:
    """Run one stage (``spectra`` or ``sweep``) of ``blade``: write its files and put its results
    into ``part`` (the keys of :func:`run_stages`'s result)."""
    import matplotlib

    matplotlib.use("Agg")
    from .figures import spectra_comparison, sweep_comparison

    out, methods = Path(task.out_dir), tuple(task.methods)
    if kind == "spectra":
        sc = spectra_comparison(blade, n_harmonic=0 if task.quick or blade == "rigid" else 8,
                                houbolt_reed=blade == "rigid")
        entry = {"errors_vs_exact": sc.errors, "timings_s": sc.timings}
        for name in ("pulse", "harmonic"):
            if name in sc.spectra:
                path = out / f"spectra_{blade}_{name}.h5"
                sc.spectra[name].save(path)
                part["files"].append(str(path))
        if sc.rom is not None:
            path = out / f"rom_{blade}.h5"
            sc.rom.save(path)
            part["files"].append(str(path))
            entry["rom_states"] = sc.rom.n_states
        fig_path = out / f"spectra_{blade}.png"
        _save_figure(sc.figure, fig_path)
        part["files"].append(str(fig_path))
        part["spectra"][blade] = entry
        return
    cmp_ = sweep_comparison(blade, methods, n_speeds=6 if task.quick else 12, progress=task.progress)
    flut = {}
    for m in methods:
        if m in cmp_.sweeps:
            sw = cmp_.sweeps[m]
            flut[m] = _flutter_entry(sw)
            path = out / f"sweep_{blade}_{m}.h5"
            sw.save(path)
            part["files"].append(str(path))
        else:
            flut[m] = {"error": cmp_.errors.get(m, "not run")}
    part["flutter"][blade] = flut
    part["sweep_timings_s"][blade] = cmp_.timings
    if cmp_.figure is not None:
        fig_path = out / f"sweep_{blade}.png"
        _save_figure(cmp_.figure, fig_path)
        part["files"].append(str(fig_path))


def _empty_part() -> dict:
    return {"spectra": {}, "flutter": {}, "sweep_timings_s": {}, "errors": {}, "timings_s": {}, "files": []}


def _guarded_stage(kind: str, blade: str, task: DemoTask, part: dict) -> None:
    """:func:`_run_stage` with a failure recorded in ``part["errors"]``; an interrupt (also one
    that compiled code turned into an error) raises KeyboardInterrupt."""
    stage = f"{kind} {blade}"
    t0 = time.perf_counter()
    try:
        _run_stage(kind, blade, task, part)
    except KeyboardInterrupt:
        part["timings_s"][stage] = time.perf_counter() - t0
        raise
    except Exception as exc:  # noqa: BLE001 - report and continue with the next stage
        part["timings_s"][stage] = time.perf_counter() - t0
        if _interrupts.interrupted():  # a SIGINT that compiled code turned into an error
            raise KeyboardInterrupt from exc
        log.error("demo stage %s failed:\n%s", stage, traceback.format_exc())
        part["errors"][stage] = f"{type(exc).__name__}: {exc}"
        return
    part["timings_s"][stage] = time.perf_counter() - t0
    _interrupts.raise_if_interrupted()  # a SIGINT that compiled code swallowed


def run_stages(task: DemoTask) -> dict:
    """Run the stages of ``task`` in this process: writes their files, returns their summary
    parts.

    Parameters
    ----------
    task : DemoTask
        What to run.

    Returns
    -------
    dict
        ``spectra`` and ``flutter`` (blade -> entry), ``sweep_timings_s`` (blade -> method ->
        s), ``errors`` (stage -> message), ``timings_s`` (stage -> s) and ``files`` (paths
        written).

    Raises
    ------
    KeyboardInterrupt
        On an interrupt (never reported as a failed stage).
    """
    part = _empty_part()
    with _interrupts.recording():
        for kind, blade in task.stages:
            _guarded_stage(kind, blade, task, part)
    return part


def run_demo(out_dir, quick: bool = False, progress: bool = True, methods=DEMO_METHODS,
             executor=None) -> DemoResult:
    """Run the reference case end to end and write the results to ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created).
    quick : bool
        Coarse sweeps (6 speeds) and no harmonic samples: a smoke test, not the reference run.
    progress : bool
        Progress bars and stage messages on stderr.
    methods : sequence of str
        Sweep methods.
    executor : None, 'auto', str or concurrent.futures.Executor
        Where the stages run (:mod:`whirlrom.parallel`). ``None`` (default): in this process,
        stage after stage (spectra rigid, spectra flap, sweep rigid, sweep flap); ``'auto'``
        (what ``whirlrom demo`` uses): two worker processes when the machine has at least two
        cores (the flap sweep in one, the other three stages in the other), else in this
        process; or any executor for those two tasks. The results are the same either way.

    Returns
    -------
    DemoResult

    Raises
    ------
    KeyboardInterrupt
        After writing the summary of an interrupted run (``complete`` false).
    """
    with _interrupts.recording():  # a SIGINT swallowed by compiled code still stops the demo
        return _run_demo(out_dir, quick, progress, tuple(methods), executor)


def _run_demo(out_dir, quick, progress, methods, executor) -> DemoResult:
    from ..parallel import TaskFailure, is_serial, run_tasks

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    res = DemoResult(out_dir=out)
    summary = res.summary
    summary.update({"case": "reference case (docs/conventions.md#reference-case)", "complete": False,
                    "interrupted": False, "spectra": {}, "flutter": {}, "errors": {}})
    timings: dict[str, float] = {}
    summary["timings_s"] = timings
    t_start = time.perf_counter()

    def write_summary():
        timings["total"] = time.perf_counter() - t_start
        write_text(out / "summary.json", json.dumps(summary, indent=2, default=str))
        write_text(out / "summary.txt", res.summary_text() + "\n")

    def merge(part):
        for key in ("spectra", "flutter", "sweep_timings_s"):
            for blade, entry in part[key].items():
                summary.setdefault(key, {})[blade] = entry
        summary["errors"].update(part["errors"])
        timings.update(part["timings_s"])
        res.files.extend(Path(f) for f in part["files"])

    def stop(stage):
        summary["interrupted"] = True
        summary["interrupted_stage"] = stage
        write_summary()

    if executor == "auto":
        executor = "processes" if (os.cpu_count() or 1) >= 2 else None
    serial = is_serial(executor)
    summary["_executor"] = "this process" if serial else "two worker processes"
    write_summary()  # a run that is killed leaves "complete": false
    if serial:
        from tqdm.auto import tqdm

        task = DemoTask(_STAGES, str(out), bool(quick), methods, progress)
        bar = tqdm(_STAGES, desc="whirlrom demo", unit="stage", disable=not progress)
        for kind, blade in bar:
            bar.set_postfix_str(f"{kind} {blade}")
            part = _empty_part()
            try:
                _guarded_stage(kind, blade, task, part)
            except KeyboardInterrupt:
                bar.close()
                merge(part)
                stop(f"{kind} {blade}")
                raise
            merge(part)
            write_summary()
        bar.close()
    else:
        tasks = [DemoTask(stages, str(out), bool(quick), methods, False) for stages in _WORKER_PLAN]
        try:
            parts = run_tasks(run_stages, tasks, executor, progress=progress, desc="whirlrom demo",
                              max_workers=len(tasks))
        except KeyboardInterrupt:
            stop("the stages in the worker processes")
            raise
        for task, part in zip(tasks, parts, strict=True):
            if isinstance(part, TaskFailure):
                summary["errors"][", ".join(f"{k} {b}" for k, b in task.stages)] = part.error
            else:
                merge(part)
        # the serial run's order (spectra, flutter: rigid before flap)
        for key in ("spectra", "flutter", "sweep_timings_s"):
            if key in summary:
                summary[key] = {b: summary[key][b] for b in ("rigid", "flap") if b in summary[key]}
    summary["complete"] = True
    write_summary()
    res.files += [out / "summary.json", out / "summary.txt"]
    return res
