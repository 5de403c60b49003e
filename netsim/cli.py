"""Command line: ``netsim run LAYOUT --scenario NAME --plot out.png --csv out.csv``.

A layout is a module name in the ``layouts`` package (``seed_rig``) or a path
to a ``.py`` file defining ``build()`` (and optionally ``SCENARIOS``).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import math
import pkgutil
import sys
from pathlib import Path

import numpy as np

from .errors import NetsimError
from .units import PSI, to_psig


def load_layout(ref: str):
    """Import a layout module by name (``layouts.<ref>``) or from a .py path."""
    path = Path(ref)
    if ref.endswith(".py"):
        if not path.is_file():
            raise NetsimError(f"layout file {ref!r} not found")
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)  # type: ignore[union-attr]
    else:
        try:
            mod = importlib.import_module(f"layouts.{ref}")
        except ModuleNotFoundError as exc:
            if exc.name != f"layouts.{ref}":
                raise
            raise NetsimError(f"no layout {ref!r}; available: {', '.join(available_layouts())}") from None
    if not callable(getattr(mod, "build", None)):
        raise NetsimError(f"layout {ref!r} defines no build() function")
    return mod


def available_layouts() -> list[str]:
    import layouts

    return sorted(m.name for m in pkgutil.iter_modules(layouts.__path__) if not m.name.startswith("_"))


def summarize(res, threshold_psig: float = 60.0) -> str:
    """Final pressures and the time each pressure first reaches ``threshold_psig``."""
    lines = [f"{res.network}: {len(res.time)} samples to t = {res.time[-1]:g} s "
             f"({res.stats.get('nfev', 0)} rhs calls, {res.stats.get('wall_time', 0.0) * 1e3:.1f} ms)"]
    lines.append(f"{'signal':<28}{'final [kPa]':>12}{'final [psig]':>14}{f't to {threshold_psig:g} psig [s]':>20}")
    for name in res.names:
        if res.units.get(name) != "Pa":
            continue
        y = res[name]
        if np.ptp(y) == 0.0 and name not in res.state_names:
            continue  # a fixed boundary
        level = threshold_psig * PSI + 101325.0
        t = res.crossing(name, level, "rising") if y[0] < level else float("nan")
        ts = "-" if math.isnan(t) else f"{t:.4f}"
        lines.append(f"{name:<28}{y[-1] / 1e3:>12.1f}{to_psig(y[-1]):>14.1f}{ts:>20}")
    return "\n".join(lines)


def _cmd_run(args) -> int:
    mod = load_layout(args.layout)
    scenarios = getattr(mod, "SCENARIOS", {})
    if args.scenario is not None:
        if args.scenario not in scenarios:
            raise NetsimError(f"layout {args.layout!r} has no scenario {args.scenario!r}; "
                              f"available: {', '.join(scenarios) or 'none'}")
        sc = scenarios[args.scenario]
    else:
        sc = {"build": {}, "t_end": 1.0, "inputs": {}}
    net = mod.build(**sc.get("build", {}))
    t_end = args.t_end if args.t_end is not None else sc.get("t_end", 1.0)
    res = net.simulate(t_end=t_end, output_step=args.output_step, inputs=sc.get("inputs") or None,
                       rtol=args.rtol)
    print(summarize(res))
    if args.csv:
        res.to_csv(args.csv)
        print(f"wrote {args.csv}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        names = [n for n in res.names if res.units.get(n) == "Pa" and np.ptp(res[n]) > 0]
        res.plot(names, path=args.plot, title=f"{net.name}: {args.scenario or 'default'}")
        print(f"wrote {args.plot}")
    return 0


def _cmd_list(args) -> int:
    for name in available_layouts():
        mod = load_layout(name)
        doc = (mod.__doc__ or "").strip().splitlines()[0] if mod.__doc__ else ""
        print(f"{name}: {doc}")
        for sc, d in getattr(mod, "SCENARIOS", {}).items():
            print(f"    --scenario {sc:<16} {d.get('description', '')}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="netsim", description="Simulate pneumatic brake networks.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a layout, print a summary, write a plot and CSV")
    run.add_argument("layout", help="layout module in 'layouts' (e.g. seed_rig) or path to a .py file with build()")
    run.add_argument("--scenario", help="named scenario of the layout (see 'netsim list')")
    run.add_argument("--plot", metavar="PNG", help="write a plot of the pressures")
    run.add_argument("--csv", metavar="CSV", help="write every signal to CSV")
    run.add_argument("--t-end", type=float, help="end time [s] (default: the scenario's)")
    run.add_argument("--output-step", type=float, default=1e-3, help="output step [s] (default 1e-3)")
    run.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    run.set_defaults(func=_cmd_run)
    ls = sub.add_parser("list", help="list layouts and their scenarios")
    ls.set_defaults(func=_cmd_list)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except NetsimError as exc:
        print(f"netsim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
