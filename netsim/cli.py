"""Command line: ``netsim run LAYOUT --scenario NAME --plot out.png --csv out.csv``,
``netsim fmu LAYOUT -o rig.fmu --inputs ... --outputs ...`` (:mod:`netsim.fmu`) and the others below.

A layout is a module name in the ``layouts`` package (``seed_rig``) or a path
to a ``.py`` file defining ``build()`` (and optionally ``SCENARIOS``).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np

from . import registry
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
        mod = registry.layout_module(ref)
        if mod is None:
            raise NetsimError(f"no layout {ref!r}; available: {', '.join(available_layouts()) or 'none'} (the "
                              f"'{registry.LAYOUTS_GROUP}' entry points of the installed packages, netsim.registry), "
                              "or give a layout file path.py")
    if not callable(getattr(mod, "build", None)):
        raise NetsimError(f"layout {ref!r} defines no build() function")
    return mod


def available_layouts() -> list[str]:
    """The installed layouts by name (:func:`netsim.registry.layout_names`)."""
    return registry.layout_names()


def _main_pressures(res) -> list[str]:
    """The components' own pressures ``<component>.p`` that vary (tanks,
    chambers, junctions), not line segments, valve cavities or fixed boundaries."""
    return [n for n in res.names if (n.endswith(".p") or n.endswith(".p_hold"))  # p_hold: spring-brake hold-offs
            and res.units.get(n) == "Pa" and np.ptp(res[n]) > 0]


def application_time(net, inputs, res) -> tuple[float, str]:
    """When the brake is applied in a run, and what says so: the first time the
    layout's brake control input (``net.meta["brake_control"]``) leaves its
    released value toward the applied one ([s], a description). A run without a
    brake control, or one whose brake is applied from the start, gives its
    start time."""
    t0 = float(res.time[0])
    ctrl = getattr(net, "meta", {}).get("brake_control") if net is not None else None
    if not ctrl or ctrl.get("input") not in res:
        return t0, "t = 0 (no brake control in the layout's meta)"
    name, released, applied = ctrl["input"], float(ctrl["released"]), float(ctrl["applied"])
    u = np.asarray(res[name], dtype=float)
    toward = np.sign(applied - released)
    moved = np.flatnonzero((u - released) * toward > 1e-9 * max(1.0, abs(applied - released)))
    if not moved.size:
        return float("nan"), f"{name} never applied"
    i = int(moved[0])
    if i == 0:
        return t0, f"{name} applied from the start"
    t_lo, t_hi = float(res.time[i - 1]), float(res.time[i])
    t = t_lo
    sig = (inputs or {}).get(name)
    if hasattr(sig, "breakpoints"):  # a signal knows its own switching times exactly
        bps = [b for b in sig.breakpoints(t_lo - 1e-12, t_hi + 1e-12)]
        if bps:
            t = float(bps[0])
    return t, f"{name} applied at t = {t:g} s"


def summarize(res, threshold_psig: float = 60.0, t_apply: float = 0.0, applied: str = "") -> str:
    """Final pressures, and the time each pressure first reaches ``threshold_psig``
    counted from the brake application ``t_apply`` [s]."""
    lines = [f"{res.network}: {len(res.time)} samples to t = {res.time[-1]:g} s "
             f"({res.stats.get('nfev', 0)} rhs calls, {res.stats.get('wall_time', 0.0) * 1e3:.1f} ms wall)"]
    if applied:
        lines.append(f"brake: {applied}; times below are from t = {t_apply:g} s")
    lines.append(f"{'signal':<28}{'final [kPa]':>12}{'final [psig]':>14}"
                 f"{f'to {threshold_psig:g} psig [s]':>20}")
    level = threshold_psig * PSI + 101325.0
    for name in _main_pressures(res):
        y = res[name]
        t = res.crossing(name, level, "rising")
        if not math.isnan(t) and not math.isnan(t_apply):
            t -= t_apply
        ts = "-" if math.isnan(t) else f"{t:.4f}"
        lines.append(f"{name:<28}{y[-1] / 1e3:>12.1f}{to_psig(y[-1]):>14.1f}{ts:>20}")
    return "\n".join(lines)


def _overrides(items) -> dict:
    """``--set key=value`` build overrides; numbers are parsed, booleans too."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise NetsimError(f"--set takes key=value, not {item!r}")
        k, v = item.split("=", 1)
        if v.lower() in ("true", "false"):
            out[k] = v.lower() == "true"
            continue
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v
    return out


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
    if "run" in sc or (args.scenario is None and scenarios and all("run" in d for d in scenarios.values())):
        # closed-loop scenarios (layouts.stopping): the layout's own run() drives its controllers
        if "run" not in sc:
            raise NetsimError(f"layout {args.layout!r} runs closed-loop scenarios only; pick one with "
                              f"--scenario ({', '.join(scenarios)})")
        kw = {**sc["run"], **_overrides(args.set)}
        if args.t_end is not None:
            kw["t_end"] = args.t_end
        report = mod.run(output_step=args.output_step, rtol=args.rtol, **kw)
        res = report.result
        t_apply = float(kw.get("t_apply", 0.1))
        print(summarize(res, t_apply=t_apply, applied=f"full application at t = {t_apply:g} s"))
        print(report.summary() if hasattr(report, "summary") else report)
    else:
        net = mod.build(**{**sc.get("build", {}), **_overrides(args.set)})
        t_end = args.t_end if args.t_end is not None else sc.get("t_end", 1.0)
        res = net.simulate(t_end=t_end, output_step=args.output_step, inputs=sc.get("inputs") or None,
                           rtol=args.rtol)
        t_apply, applied = application_time(net, sc.get("inputs"), res)
        print(summarize(res, t_apply=t_apply, applied=applied))
    if args.csv:
        res.to_csv(args.csv)
        print(f"wrote {args.csv}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        res.plot(_main_pressures(res), path=args.plot, title=f"{args.layout}: {args.scenario or 'default'}")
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


def _cmd_check(args) -> int:
    from . import standards

    mod = load_layout(args.layout)
    if args.standard in _SYSTEM_CHECKS:  # issue 16: the layout built with the system the check needs
        fn, takes_vehicle, build = _SYSTEM_CHECKS[args.standard]
        net = mod.build(**{**build(mod), **_overrides(args.set)})
        report = getattr(standards, fn)(net, **({"vehicle": args.vehicle} if takes_vehicle and args.vehicle else {}))
    else:
        net = mod.build(**_overrides(args.set))
        fn = {"fmvss121": standards.fmvss121, "ecer13": standards.ecer13}[args.standard]
        report = fn(net, vehicle=args.vehicle)
    print(report)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        report.plot(args.plot)
        print(f"wrote {args.plot}")
    if args.csv:
        report.to_dataframe().to_csv(args.csv, index=False)
        print(f"wrote {args.csv}")
    return 0 if report.passed else 1


def _breakaway_build(mod):
    """The layout's own build of its 'breakaway' scenario (the severed trailer supply hose)."""
    build = getattr(mod, "SCENARIOS", {}).get("breakaway", {}).get("build")
    if build is None:
        raise NetsimError(f"layout {mod.__name__!r} has no 'breakaway' scenario (a trailer supply line to sever)")
    return dict(build)


def _no_build(mod):
    return {}


_SYSTEM_CHECKS = {  # CLI name: (netsim.standards function, takes vehicle=, the layout's build overrides)
    # the layouts carry their parking and charging systems by default; --set parking=False leaves them out
    "fmvss121-parking": ("parking_brake", False, _no_build),                            # S5.6
    "fmvss121-breakaway": ("breakaway", False, _breakaway_build),                       # S5.8.1
    "compressor-build-up": ("compressor_build_up", True, _no_build),                    # S5.1.1, S5.1.1.1
    "low-pressure-warning": ("low_pressure_warning", False, _no_build),                 # S5.1.5
    "trailer-control-differential": ("trailer_control_differential", False, _no_build),  # S5.3.5
}


def _resolve_input(net, key: str) -> str:
    names = net.input_names
    if key in names:
        return key
    hits = [n for n in names if n.split(".", 1)[1] == key]
    if len(hits) == 1:
        return hits[0]
    raise NetsimError(f"--at {key!r}: not an input of {net.name!r}" + (f" (ambiguous: {hits})" if hits else
                      f"; inputs: {', '.join(names)}"))


def _unit(net, name: str) -> str:
    """The SI unit of a state, variable or input ``component.name`` ('' if unknown)."""
    comp, _, var = name.partition(".")
    try:
        c = net[comp]
    except Exception:  # noqa: BLE001 - an unknown name fails later with its own message
        return ""
    for spec in (*c.state_specs(), *c.variable_specs(), *type(c).inputs):
        if spec.name == var:
            return spec.unit
    return ""


def _fmt_quantity(value: float, unit: str, absolute: bool = False) -> str:
    """A value in SI with the field's unit beside: Pa with kPa and psi (a
    difference or gain) or psig (an ``absolute`` pressure)."""
    if unit == "Pa" and absolute:
        return f"{value:.6g} Pa ({value / 1e3:.4g} kPa, {to_psig(value):.4g} psig)"
    if unit == "Pa":
        return f"{value:.6g} Pa ({value / 1e3:.4g} kPa, {value / PSI:.4g} psi)"
    return f"{value:.6g} {unit}" if unit and unit != "-" else f"{value:.6g}"


def summarize_warnings(messages) -> list[str]:
    """LinearizationWarnings grouped by what they say, one line per kind:
    ``18 linearization warnings: one-sided slopes differ ... at 16 states (a, b, c, ... +13 more)``."""
    import re

    groups: dict[str, list[str]] = {}
    other = []
    for msg in messages:
        m = re.match(r"^[^:]+: (?:state|input) ([^:]+): (.*)$", str(msg))
        if m:
            groups.setdefault(m.group(2), []).append(m.group(1))
        else:
            other.append(str(msg))
    lines = []
    for reason, names in groups.items():
        shown = ", ".join(names[:3]) + (f", ... +{len(names) - 3} more" if len(names) > 3 else "")
        lines.append(f"{len(names)} x {reason} ({shown})")
    lines.extend(other)
    return lines


def _cmd_bode(args) -> int:
    import warnings

    from . import analysis

    mod = load_layout(args.layout)
    net = mod.build(**_overrides(args.set))
    inputs = {}
    for item in args.at or []:
        if "=" not in item:
            raise NetsimError(f"--at takes input=value, not {item!r}")
        k, v = item.split("=", 1)
        inputs[_resolve_input(net, k)] = float(v)
    u = _resolve_input(net, args.input)
    u_unit, y_unit = _unit(net, u) or "-", _unit(net, args.output) or "-"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        op = net.operating_point(inputs=inputs, branch=args.branch)
        lin = net.linearize([u], [args.output], at=op)
        dc = float(analysis.dc_gain(lin)[0, 0])
        try:
            bw = analysis.bandwidth(lin)
            bw_text = (f"{bw:.4g} rad/s ({bw / (2 * np.pi):.4g} Hz)" if np.isfinite(bw)
                       else "none below 1e6 rad/s")
        except Exception as exc:  # an integrator or zero DC gain has no bandwidth
            bw_text = f"n/a ({exc})"
    print(f"{net.name}: {u} [{u_unit}] -> {args.output} [{y_unit}] at "
          f"{', '.join(f'{k}={v:g}' for k, v in inputs.items()) or 'defaults'}")
    state = "converged" if op.converged else f"NOT converged: {op.message}"
    print(f"operating point: residual {op.residual:.3g} 1/s ({state}); "
          f"{args.output} = {_fmt_quantity(op[args.output], y_unit, absolute=True)}")
    if lin.branch:
        print(f"branch {lin.branch!r}: " + "; ".join(f"{k}: {v}" for k, v in lin.frozen.items()))
    per = "unit" if u_unit == "-" else u_unit
    print(f"DC gain {_fmt_quantity(dc, y_unit)} per {per} of {u}")
    print(f"bandwidth (-3 dB) {bw_text}")
    all_poles = analysis.dominant_poles(lin)
    zero = np.abs(all_poles) < 1e-6 * max(1.0, float(np.max(np.abs(all_poles)))) if all_poles.size else np.zeros(0, bool)
    poles = all_poles[~zero][: args.poles]
    if zero.any():
        print(f"{int(zero.sum())} poles at the origin (closed volumes, pistons held by friction)")
    unstable = all_poles[all_poles.real > 1e-9]
    if unstable.size:
        print("UNSTABLE poles [rad/s]: " + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in unstable))
    print("dominant poles [rad/s]: " + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" if abs(p.imag) > 0 else f"{p.real:.4g}"
                                                for p in poles))
    msgs = [w.message for w in caught]
    if msgs:
        lines = summarize_warnings(msgs)
        print(f"{len(msgs)} linearization warnings (netsim.LinearizationWarning; the model is still usable, "
              f"read docs/tutorials/linearization.md sec. 5):")
        for line in lines:
            print(f"  {line}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        lo, hi = analysis.meaningful_band(lin)
        analysis.bode(lin, omega=np.logspace(np.log10(lo), np.log10(hi), 500), path=args.plot,
                      title=f"{u} -> {args.output}", units=(u_unit, y_unit))
        print(f"wrote {args.plot} ({lo:.3g} to {hi:.3g} rad/s: above, the gain is 80 dB down, "
              f"finite-difference round-off)")
    return 0


def _column_unit(study, column: str) -> str:
    """The SI unit of a study table column: a metric's (``Metric.unit``, or its
    signal's for ``peak``/``final``) or a parameter's (``"component.param"``)."""
    from .component import _unit_of

    m = study.metrics.get(column)
    if m is not None:
        unit = getattr(m, "unit", "") or ""
        if not unit and getattr(m, "signal", None):
            unit = _unit(study.base, m.signal)
        return unit
    comp, _, par = column.partition(".")
    try:
        f = type(study.base[comp]).Params.model_fields.get(par)
    except Exception:  # noqa: BLE001 - a swap column ("relay"): no unit
        return ""
    return _unit_of(f).strip(" []")


def display_table(df, study):
    """The study table for a terminal: each numeric column headed with its unit,
    4-5 significant digits; pressures in kPa (absolute) with psig beside, masses
    of air in g. The CSV keeps the SI values at full precision."""
    import pandas as pd

    out = pd.DataFrame(index=df.index)
    for col in df.columns:
        unit = _column_unit(study, col) if col not in ("variant", "error") else ""
        v = df[col]
        if not pd.api.types.is_numeric_dtype(v) or pd.api.types.is_bool_dtype(v) or not unit:
            out[col if not unit else f"{col} [{unit}]"] = v.map(lambda x: f"{x:.5g}" if isinstance(x, float) else x) \
                if pd.api.types.is_float_dtype(v) else v
            continue
        if unit == "Pa":
            out[f"{col} [kPa]"] = v.map(lambda x: f"{x / 1e3:.1f}")
            out[f"{col} [psig]"] = v.map(lambda x: f"{to_psig(x):.1f}")
        elif unit == "kg":
            out[f"{col} [g]"] = v.map(lambda x: f"{x * 1e3:.2f}")
        elif unit == "m^2":
            out[f"{col} [mm^2]"] = v.map(lambda x: f"{x * 1e6:.4g}")
        else:
            out[f"{col} [{unit}]"] = v.map(lambda x: f"{x:.4g}")
    return out


def _cmd_sweep(args) -> int:
    """``netsim sweep study.yaml``: run a study file, print the table, write CSV and plot(s)."""
    import pandas as pd

    from .study_file import load_study

    study, opts = load_study(args.study)
    print(f"{study!r}; executor {args.executor or ('dask' if args.address else 'local')}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    csv = Path(args.csv) if args.csv else out / f"{opts['name']}.csv"
    if csv.exists() and not args.resume:
        csv.unlink()
    elif csv.exists():
        print(f"resuming from {csv}")
    # rows are appended to the CSV as they finish (a crash or Ctrl-C keeps them; --resume continues)
    df = study.run(executor=args.executor, address=args.address, workers=args.workers,
                   progress=not args.no_progress, path=csv)
    with pd.option_context("display.max_rows", 200, "display.max_columns", 50, "display.width", 160,
                           "display.max_colwidth", 60):
        print(display_table(df, study).to_string(index=False))
    failed = int((df["error"] != "").sum())
    print(f"{len(df)} variants, {failed} failed, {df.attrs['wall_time']:.2f} s wall; the CSV has SI units "
          f"(Pa absolute, kg, s, m^2) at full precision")
    print(f"wrote {csv}")
    import matplotlib

    matplotlib.use("Agg")
    if opts["plot"] is not None:
        png = Path(args.plot) if args.plot else out / f"{opts['name']}.png"
        study.plot(opts["plot"]["metric"], opts["plot"]["parameter"], path=png)
        print(f"wrote {png}")
    if opts["traces"]:
        png = out / f"{opts['name']}_traces.png"
        ok = [lb for lb, e in zip(df["variant"], df["error"]) if e == ""]
        study.plot_traces(opts["traces"], variants=ok, path=png)
        print(f"wrote {png}")
    return 0


def _cmd_fmu(args) -> int:
    from . import fmu

    if Path(args.layout).suffix in (".yaml", ".yml", ".json"):  # a network file (netsim.serialize)
        if args.set:
            raise NetsimError("--set applies to a layout's build(); a network file is used as written")
        from .serialize import load

        net = load(args.layout)
    else:
        net = load_layout(args.layout).build(**_overrides(args.set))
    path = fmu.export(net, args.output, inputs=args.inputs or [], outputs=args.outputs,
                      parameters=args.parameters or [], step=args.step, rtol=args.rtol, atol=args.atol,
                      method=args.method, stop_time=args.stop_time)
    print(f"wrote {path} (FMI 2.0 co-simulation, network {net.name!r}): inputs {', '.join(args.inputs or []) or 'none'}; "
          f"outputs {', '.join(args.outputs)}; parameters {', '.join(args.parameters or []) or 'none'}")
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
    run.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="build overrides of the layout")
    run.set_defaults(func=_cmd_run)
    ls = sub.add_parser("layouts", aliases=["list"], help="list layouts and their scenarios")
    ls.set_defaults(func=_cmd_list)
    ck = sub.add_parser("check", help="run a timing check on a layout (exit code 1 on a failure)")
    ck.add_argument("standard", choices=["fmvss121", "ecer13", *_SYSTEM_CHECKS])
    ck.add_argument("layout", help="layout module or .py file")
    ck.add_argument("--vehicle", choices=["truck", "bus", "tractor", "trailer"], help="override the vehicle class")
    ck.add_argument("--plot", metavar="PNG", help="write the report's plot")
    ck.add_argument("--csv", metavar="CSV", help="write the report table")
    ck.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="build overrides of the layout")
    ck.set_defaults(func=_cmd_check)
    bd = sub.add_parser("bode", help="linearize a layout and print DC gain, bandwidth and dominant poles")
    bd.add_argument("layout", help="layout module or .py file")
    bd.add_argument("--input", required=True, help="continuous input, component.input")
    bd.add_argument("--output", required=True, help="output signal, component.variable")
    bd.add_argument("--at", nargs="*", metavar="INPUT=VALUE",
                    help="constant inputs of the operating point (input names may omit the component if unique)")
    bd.add_argument("--branch", help="linearize one branch of the valves' non-smooth model, e.g. apply "
                                     "(the operating point is then the end of a slow application)")
    bd.add_argument("--poles", type=int, default=4, help="dominant poles to print (default 4)")
    bd.add_argument("--plot", metavar="PNG", help="write the Bode plot")
    bd.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="build overrides of the layout")
    bd.set_defaults(func=_cmd_bode)
    sw = sub.add_parser("sweep", help="run a study file (base, variants, scenario, metrics): table, CSV, plot")
    sw.add_argument("study", help="study file (.yaml, .yml or .json; see netsim.study_file)")
    sw.add_argument("--executor", choices=["local", "serial", "dask"],
                    help="local process pool (default), serial, or dask.distributed")
    sw.add_argument("--address", help="dask scheduler address, tcp://host:8786 (implies --executor dask)")
    sw.add_argument("--workers", type=int, help="processes / LocalCluster workers (default: all cores)")
    sw.add_argument("--out", default=".", help="directory for the CSV and plots (default: .)")
    sw.add_argument("--csv", metavar="CSV", help="table file (default: OUT/<study>.csv), written row by row")
    sw.add_argument("--resume", action="store_true",
                    help="keep the rows already in the CSV (same variants) and run only the others")
    sw.add_argument("--plot", metavar="PNG", help="metric plot (default: OUT/<study>.png)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)
    fm = sub.add_parser("fmu", help="export a layout or network file as an FMI 2.0 co-simulation FMU")
    fm.add_argument("layout", help="layout module, .py file with build(), or network file (.yaml, .yml, .json)")
    fm.add_argument("-o", "--output", required=True, metavar="FMU", help="the .fmu file to write")
    fm.add_argument("--inputs", nargs="*", metavar="NAME", help="network inputs, component.input (held over a step)")
    fm.add_argument("--outputs", nargs="+", required=True, metavar="NAME", help="states or output variables")
    fm.add_argument("--parameters", nargs="*", metavar="NAME",
                    help="numeric component parameters, component.parameter (settable before initialization)")
    fm.add_argument("--step", type=float, default=1e-3, help="default communication step [s] (default 1e-3)")
    fm.add_argument("--stop-time", type=float, help="stop time of the default experiment [s]")
    fm.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    fm.add_argument("--atol", type=float, default=1e-6, help="absolute tolerance per state scale (default 1e-6)")
    fm.add_argument("--method", default="CVODE", help="integrator, as simulate's method (default CVODE)")
    fm.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="build overrides of the layout")
    fm.set_defaults(func=_cmd_fmu)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except NetsimError as exc:
        print(f"netsim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
