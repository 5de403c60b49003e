"""Plots of studies: a metric against a parameter, overlaid time traces of variants."""

from __future__ import annotations

import numpy as np

from .errors import InputError

__all__ = ["plot_metric", "plot_traces"]

# SI unit -> (display unit, factor), as Result.plot
_DISPLAY = {"Pa": ("kPa", 1e-3), "m": ("mm", 1e3), "kg/s": ("g/s", 1e3), "kg": ("g", 1e3)}


def _axes(ax, path, figsize=(7, 4)):
    import matplotlib

    if path is not None and ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    return ax.figure, ax


def plot_metric(table, metric: str, parameter: str, ax=None, path=None, title=None, by: str | None = None):
    """``metric`` against ``parameter`` from a study table (one line per value of ``by``).

    Rows with an error are marked ``x`` on the axis' bottom edge; rows whose
    metric is NaN (e.g. a pressure never reached) are left out and counted in the legend.
    """
    for col in (metric, parameter) + ((by,) if by else ()):
        if col not in table.columns:
            raise InputError(f"plot_metric: no column {col!r} in the table (columns: {', '.join(table.columns)})")
    fig, ax = _axes(ax, path)
    groups = [(None, table)] if by is None else list(table.groupby(by, sort=False))
    for key, sub in groups:
        ok = sub[sub["error"] == ""] if "error" in sub else sub
        x = ok[parameter].to_numpy()
        y = ok[metric].astype(float).to_numpy()
        try:
            order = np.argsort(x.astype(float))
            categorical = False
        except (TypeError, ValueError):  # categorical parameter (variant labels, swapped components)
            order = np.arange(len(x))
            categorical = True
        x, y = x[order], y[order]
        keep = np.isfinite(y)
        nan = int((~keep).sum())
        label = "" if key is None else f"{by} = {key}"
        if nan:
            label += f" ({nan} not reached)"
        if categorical:
            bars = ax.bar([str(v) for v in x[keep]], y[keep], label=label or None, alpha=0.8)
            ax.bar_label(bars, fmt="%.4g", fontsize="small")
            lo, hi = float(np.min(y[keep])), float(np.max(y[keep]))
            if lo > 0 and hi > lo:  # zoom on the differences, the axis says where it starts
                ax.set_ylim(max(0.0, lo - 0.6 * (hi - lo)), hi + 0.4 * (hi - lo))
        else:
            ax.plot(x[keep], y[keep], "o-", label=label or None)
        if "error" in sub:
            bad = sub[sub["error"] != ""]
            if len(bad):
                ax.plot(bad[parameter], np.full(len(bad), ax.get_ylim()[0]), "rx", clip_on=False,
                        label=f"failed ({len(bad)})")
    ax.set_xlabel(parameter)
    unit = table.attrs.get("units", {}).get(metric, "")
    ax.set_ylabel(f"{metric} [{unit}]" if unit and unit not in ("-", "pass") and "[" not in metric else metric)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small")
    ax.set_title(title or f"{metric} vs {parameter}")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_traces(results: dict, signals, ax=None, path=None, title=None):
    """Overlay ``signals`` of several results ``{label: Result}`` against time (display units)."""
    if isinstance(signals, str):
        signals = [signals]
    signals = list(signals)
    if not results:
        raise InputError("plot_traces: no results")
    units = {next(iter(results.values())).units.get(s, "") for s in signals}
    if len(units) > 1:
        raise InputError(f"plot_traces: signals of different units {sorted(units)}; plot them separately")
    unit = units.pop()
    disp, k = _DISPLAY.get(unit, (unit, 1.0))
    fig, ax = _axes(ax, path, figsize=(8, 4.5))
    import matplotlib.pyplot as plt

    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = ["-", "--", ":", "-."]
    for i, (label, res) in enumerate(results.items()):
        for j, s in enumerate(signals):
            y = res[s]
            if not np.all(np.isfinite(y)):
                raise InputError(f"plot_traces: {s} of variant {label!r} is not finite")
            name = f"{label}" if len(signals) == 1 else f"{label}: {s}"
            ax.plot(res.time, y * k, styles[j % len(styles)], color=colors[i % len(colors)], label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{signals[0] if len(signals) == 1 else 'signal'} [{disp}]" if disp else "")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small", ncol=1 + (len(results) * len(signals) > 8))
    ax.set_title(title or ", ".join(signals))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig

