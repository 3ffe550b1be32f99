"""The ``whirlrom map`` command: a stability map of a TOML definition."""

from __future__ import annotations

from pathlib import Path

__all__ = ["run_map"]


def run_map(config, output, *, plot=None, progress: bool = True) -> int:
    """Compute the map of ``config``, save it to ``output`` and optionally draw it.

    Parameters
    ----------
    config : str or os.PathLike
        TOML file with the reference case and a ``[map]`` table (see :mod:`whirlrom.config`).
    output : str or os.PathLike
        HDF5 file of the :class:`~whirlrom.studies.maps.StabilityMap`.
    plot : str or os.PathLike, optional
        Figure file (any matplotlib format).
    progress : bool
        Progress bars.

    Returns
    -------
    int
        Exit status (0).
    """
    from ...config import load_map_config
    from .compute import stability_map

    cfg = load_map_config(config)
    case = cfg.case()
    kw = {"bracket": cfg.bracket} if cfg.bracket is not None else {}
    m = stability_map(case, method=cfg.method, parameters=cfg.parameters(), options=cfg.options or None,
                      rtol=cfg.rtol, progress=progress, **kw)
    m.save(output)
    print(m.summary())
    print(f"written to {Path(output).resolve()}")
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        from ..map_figures import plot_stability_map

        fig = plot_stability_map(m, title=case.name)
        fig.savefig(plot, dpi=150)
        print(f"figure: {Path(plot).resolve()}")
    return 0
