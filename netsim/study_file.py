"""Studies described in a YAML or JSON file (``netsim sweep study.yaml``).

::

    base: seed_rig                        # a layout of the 'layouts' package,
    # base: {layout: bobtail, build: {tank_pressure: 100 psig}}   # with build overrides,
    # base: {file: my_tractor.yaml}       # or a network file (netsim.load; relative to this file)
    scenario: full-apply                  # a named scenario of the layout, or
    # scenario: {t_end: 0.6, inputs: {mod.command: 1}}
    t_end: 0.3                            # optional: overrides the scenario's
    variants:
      grid: {mod.supply_area: [10 mm^2, 20 mm^2, 40 mm^2]}
      # samples: {n: 50, seed: 1, method: latin, ranges: {mod.supply_area: [10e-6, 40e-6]}, log: [mod.supply_area]}
      # list: [{mod.supply_area: 1e-5}, {mod: {type: Modulator, params: {supply_area: 3e-5, exhaust_area: 3e-5}}}]
      # named: {stock: {}, big: {mod.supply_area: 40 mm^2}}     # labelled variants
    metrics:
      t60: {time_to: {signal: chamber.p, level: 60 psig}}
      p_end: {final: chamber.p}
    plot: {metric: t60, parameter: mod.supply_area}   # optional; default: first metric vs first parameter
    traces: [chamber.p]                                # optional: also write overlaid traces of all variants

Inputs are numbers or signals ``{step: {t: 0.05, before: 0, after: 1}}``,
``{ramp: {t0:, t1:, start:, end:}}``, ``{schedule: [[t, value], ...]}``,
``{pulses: {period:, width:, ...}}``. Values may carry units as in network
files (``"20 mm^2"``, ``"60 psig"``). Like network files, a study file is
data: it is parsed safely, and names only layouts of the ``layouts`` package,
network files and registered component types, never code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .errors import InputError
from .serialize import (_QUANTITY, _UNITS, FileFormatError, _keys, _param_value, parse_quantity, read_data,
                        registered)

__all__ = ["load_study"]


def _number(v: Any, where: str) -> Any:
    """A number, or a ``"<number> <unit>"`` string in SI (any of the file units)."""
    if isinstance(v, str) and _QUANTITY.match(v):
        u = _QUANTITY.match(v).group(2).strip()
        if u not in _UNITS:
            raise FileFormatError(f"{where}: unknown unit {u!r} in {v!r}")
        return parse_quantity(v, _UNITS[u][0], where)
    return v


def _base(spec: Any, root: Path, where: str):
    from . import cli
    from .serialize import load

    if isinstance(spec, str):
        spec = {"layout": spec}
    _keys(spec, {"layout", "build", "file"}, set(), f"{where}: base")
    if ("layout" in spec) == ("file" in spec):
        raise FileFormatError(f"{where}: base needs one of 'layout' (a layout name) or 'file' (a network file)")
    if "file" in spec:
        if "build" in spec:
            raise FileFormatError(f"{where}: base: 'build' overrides apply to a layout, not to a file")
        p = Path(spec["file"])
        return load(p if p.is_absolute() else root / p), None
    name = spec["layout"]
    if not isinstance(name, str) or name.endswith(".py") or "/" in name or "." in name:
        raise FileFormatError(f"{where}: base layout must be the name of a layout in the 'layouts' package "
                              f"({', '.join(cli.available_layouts())}), not {name!r}")
    mod = cli.load_layout(name)
    build = {k: _number(v, f"{where}: base.build.{k}") for k, v in (spec.get("build") or {}).items()}
    return mod, build


def _signal(v: Any, where: str):
    from . import signals

    v = _number(v, where)
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    if not isinstance(v, dict) or len(v) != 1:
        raise FileFormatError(f"{where}: an input is a number or one of {{step|ramp|schedule|pulses: ...}}, not {v!r}")
    (kind, args), = v.items()
    classes = {"step": signals.Step, "ramp": signals.Ramp, "schedule": signals.Schedule, "pulses": signals.Pulses}
    if kind not in classes:
        raise FileFormatError(f"{where}: unknown signal {kind!r} (use {', '.join(classes)})")
    try:
        if kind == "schedule":
            return classes[kind]([[_number(x, where) for x in pt] for pt in args])
        if not isinstance(args, dict):
            raise FileFormatError(f"{where}: {kind} takes a mapping of its arguments")
        return classes[kind](**{k: _number(x, f"{where}.{k}") for k, x in args.items()})
    except TypeError as exc:
        raise FileFormatError(f"{where}: {kind}: {exc}") from None


def _metric(name: str, spec: Any, where: str):
    from . import metrics

    w = f"{where}: metrics.{name}"
    if not isinstance(spec, dict) or len(spec) != 1:
        raise FileFormatError(f"{w}: a metric is {{kind: arguments}}, e.g. {{time_to: {{signal: c.p, level: 60 psig}}}}")
    (kind, args), = spec.items()
    kinds = {"time_to": metrics.time_to, "release_time": metrics.release_time, "peak": metrics.peak,
             "final": metrics.final, "overshoot": metrics.overshoot, "push_rod_force": metrics.push_rod_force,
             "air_consumed": metrics.air_consumed, "timing": metrics.timing}
    if kind not in kinds:
        raise FileFormatError(f"{w}: unknown metric {kind!r} (known: {', '.join(kinds)})")
    if isinstance(args, str):
        args = {"chamber": args} if kind == "push_rod_force" else {"tanks": [args]} if kind == "air_consumed" \
            else {"signal": args}
    if not isinstance(args, dict):
        raise FileFormatError(f"{w}: arguments of {kind} must be a mapping")
    try:
        return kinds[kind](**{k: _number(v, f"{w}.{k}") for k, v in args.items()})
    except TypeError as exc:
        raise FileFormatError(f"{w}: {kind}: {exc}") from None


def _variant_value(net, key: str, value: Any, where: str):
    reg = registered()
    if "." not in key:  # a component swap {type: ..., params: {...}}
        _keys(value, {"type", "params"}, {"type"}, f"{where}: {key}")
        t = value["type"]
        if t not in reg:
            raise FileFormatError(f"{where}: {key}: unknown component type {t!r} (known: {', '.join(sorted(reg))})")
        cls = reg[t]
        params = {k: _param_value(cls, key, k, v, where) for k, v in (value.get("params") or {}).items()}
        return cls(key, **params)
    cname, pname = key.split(".", 1)
    if cname in net and isinstance(value, str):
        return _param_value(type(net[cname]), cname, pname, value, where)
    return value


def load_study(path):
    """Read a study file; returns ``(study, options)`` with ``options``: ``plot``, ``traces``, ``name``."""
    from .study import Study, grid, samples

    path = Path(path)
    d = read_data(path)
    where = str(path)
    _keys(d, {"base", "scenario", "t_end", "variants", "metrics", "plot", "traces", "simulate"},
          {"base", "metrics"}, where)
    base, build = _base(d["base"], path.parent, where)
    sc = d.get("scenario")
    inputs, t_end = {}, None
    if isinstance(sc, str):
        scen = getattr(base, "SCENARIOS", {}) if build is not None else {}
        if sc not in scen:
            raise FileFormatError(f"{where}: scenario {sc!r} is not a scenario of the base "
                                  f"(scenarios: {', '.join(scen) or 'none'})")
        other = set(scen[sc]) - {"build", "t_end", "inputs", "description"}
        if other:  # e.g. layouts.stopping's {"run": {...}}: controllers in the loop, not data a study file holds
            raise FileFormatError(
                f"{where}: scenario {sc!r} of the base is not a (build, t_end, inputs) scenario (it has "
                f"{', '.join(sorted(other))}); write scenario: {{t_end: ..., inputs: {{...}}}}, or run it from "
                f"Python with netsim.Study(..., controllers=...)")
        build = {**scen[sc].get("build", {}), **build}
        inputs, t_end = dict(scen[sc].get("inputs") or {}), scen[sc].get("t_end")
    elif isinstance(sc, dict):
        _keys(sc, {"t_end", "inputs"}, set(), f"{where}: scenario")
        inputs = {k: _signal(v, f"{where}: scenario.inputs.{k}") for k, v in (sc.get("inputs") or {}).items()}
        t_end = sc.get("t_end")
    elif sc is not None:
        raise FileFormatError(f"{where}: scenario must be a scenario name or {{t_end:, inputs:}}")
    net = base.build(**build) if build is not None else base
    if "t_end" in d:
        t_end = _number(d["t_end"], f"{where}: t_end")
    if t_end is None:
        raise FileFormatError(f"{where}: give t_end (or a named scenario that has one)")
    v = d.get("variants")
    if v is None:
        variants = [{}]
    else:
        if not isinstance(v, dict) or len(v) != 1:
            raise FileFormatError(f"{where}: variants is one of {{grid: ...}}, {{samples: ...}}, {{list: [...]}}, "
                                  f"{{named: {{label: ...}}}}")
        (kind, args), = v.items()
        if kind == "grid":
            if not isinstance(args, dict):
                raise FileFormatError(f"{where}: variants.grid is a mapping 'component.parameter': [values]")
            variants = grid({k: [_variant_value(net, k, x, f"{where}: variants.grid.{k}") for x in
                                 (vals if isinstance(vals, list) else [vals])] for k, vals in args.items()})
        elif kind == "samples":
            _keys(args, {"n", "seed", "method", "ranges", "choices", "log"}, {"n"}, f"{where}: variants.samples")
            ranges: dict[str, Any] = {}
            for k, r in (args.get("ranges") or {}).items():
                if not (isinstance(r, list) and len(r) == 2):
                    raise FileFormatError(f"{where}: variants.samples.ranges.{k} must be [low, high]")
                ranges[k] = tuple(float(_variant_value(net, k, x, where)) for x in r)
            for k, c in (args.get("choices") or {}).items():
                ranges[k] = [_variant_value(net, k, x, where) for x in c]
            try:
                variants = samples(ranges, n=args["n"], seed=args.get("seed", 0), method=args.get("method", "random"),
                                   log=args.get("log") or ())
            except InputError as exc:
                raise FileFormatError(f"{where}: {exc}") from None
        elif kind == "list":
            if not isinstance(args, list) or not all(isinstance(x, dict) for x in args):
                raise FileFormatError(f"{where}: variants.list is a list of mappings")
            variants = [{k: _variant_value(net, k, x, f"{where}: variants.list[{i}]") for k, x in item.items()}
                        for i, item in enumerate(args)]
        elif kind == "named":
            if not isinstance(args, dict) or not all(isinstance(x, dict) for x in args.values()):
                raise FileFormatError(f"{where}: variants.named is a mapping label: {{variant}}")
            variants = {lb: {k: _variant_value(net, k, x, f"{where}: variants.named.{lb}") for k, x in item.items()}
                        for lb, item in args.items()}
        else:
            raise FileFormatError(f"{where}: unknown variants kind {kind!r} (grid, samples, list, named)")
    ms = d["metrics"]
    if not isinstance(ms, dict) or not ms:
        raise FileFormatError(f"{where}: metrics is a non-empty mapping name: {{kind: arguments}}")
    metrics = {k: _metric(k, m, where) for k, m in ms.items()}
    sim = d.get("simulate") or {}
    if not isinstance(sim, dict):
        raise FileFormatError(f"{where}: simulate is a mapping of simulate() keywords (output_step, rtol, atol)")
    study = Study(base=net, variants=variants, t_end=t_end, inputs=inputs, metrics=metrics, **sim)
    plot = d.get("plot")
    params = [k for s in study.specs for k in s]
    if plot is None and params:
        plot = {"metric": next(iter(metrics)), "parameter": params[0]}
    if plot is not None:
        _keys(plot, {"metric", "parameter"}, {"metric", "parameter"}, f"{where}: plot")
    traces = d.get("traces")
    if traces is not None and not (isinstance(traces, list) and all(isinstance(s, str) for s in traces)):
        raise FileFormatError(f"{where}: traces is a list of signal names")
    return study, {"plot": plot, "traces": traces, "name": path.stem}
