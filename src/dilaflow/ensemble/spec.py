"""Ensemble files: read, validate, sample, and build every member's case before anything runs.

An ensemble file (TOML, docs/ensembles.md) names a base case, the fixed overrides of every
member, the uncertain parameters (a distribution each, applied to one or more case keys),
the sampling design and its seed, and what each member keeps. :func:`load_ensemble` checks
the file, draws the members (the same file gives the same members, bit for bit, on any
machine: the draws depend on the seed and the file only) and builds and validates every
member's case; the first problem is one :class:`DilaflowError` line naming the member and
the key.

Case keys (:mod:`dilaflow.ensemble.keys`) are the dotted keys of ``--set``, with ``[i]`` to
index an array of tables: ``physics.K``, ``initial.phi``, ``initial.region[0].h_m``; the
designs are drawn by :mod:`dilaflow.ensemble.sampling`.
"""
from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dilaflow.case.keys import NAME_PATTERN, is_number
from dilaflow.case.load import read_toml
from dilaflow.ensemble.member import case_of
from dilaflow.ensemble.keys import get_key, parse_assignment, set_key, split_key
from dilaflow.ensemble.sampling import design
from dilaflow.errors import CaseError, DilaflowError, show

SAMPLINGS = ("monte_carlo", "latin_hypercube", "sobol", "grid", "saltelli")
DISTRIBUTIONS = ("uniform", "normal", "lognormal", "values", "fixed")
OPS = ("set", "scale")
DEFAULT_FIELDS = ("h_m_max", "speed_max", "p_e_base_max", "p_e_base_min", "arrival_time")
MEASURES_DOC = {
    "runout": "largest x reached by the mixture (h_m_max > keep.h_threshold), m",
    "reach_area": "2D: area where h_m_max > keep.h_threshold, m2",
    "p_e_base_peak": "largest p_e_base over the bed and the run, Pa",
    "p_e_base_low": "smallest p_e_base over the bed and the run, Pa",
    "phi_final": "h_m-weighted mean volume fraction at the last saved time",
    "h_m_peak": "largest h_m_max, m",
    "speed_peak": "largest speed_max, m s-1",
}
ENSEMBLE_KEYS = ("name", "base", "members", "sampling", "seed", "set")
PARAMETER_KEYS = ("keys", "distribution", "op", "low", "high", "mean", "std", "median",
                  "sigma", "values", "value", "levels")
KEEP_KEYS = ("fields", "time_series", "h_threshold", "points")
REPORT_KEYS = ("thresholds", "percentiles")


@dataclass(frozen=True)
class Parameter:
    name: str
    keys: tuple            # case keys the sample is applied to (none: a dummy parameter)
    distribution: str
    op: str = "set"        # "set": the key takes the sample; "scale": base value x sample
    args: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Member:
    index: int
    values: dict           # parameter name -> sampled value (float)
    raw: dict              # the member's raw case dict (base + fixed sets + samples)

    @property
    def name(self) -> str:
        return f"m{self.index:05d}"

    def describe(self) -> str:
        return ", ".join(f"{k} = {v:.6g}" for k, v in self.values.items())


@dataclass(frozen=True)
class Ensemble:
    name: str
    source: str
    base: Path
    base_dir: Path
    sampling: str
    seed: int
    n_base: int            # members asked for (saltelli: base samples N; grid: product)
    parameters: tuple
    members: tuple
    keep: dict
    report: dict
    dimension: int
    digest: str            # sha256 of the design: decides whether a folder can be resumed


# --------------------------------------------------------------- file checks
class EnsembleError(DilaflowError):
    pass


def fail(source: str, key: str, message: str, value=None) -> EnsembleError:
    head = key if value is None else f"{key} = {show(value, 6)}"
    return EnsembleError(f"{source}: {head}: {message}")


def number(source, key, table, name, default=None, positive=False):
    if name not in table:
        if default is None:
            raise fail(source, f"{key}.{name}", "required key missing (a number)")
        return default
    v = table[name]
    if not is_number(v) or not np.isfinite(v):
        raise fail(source, f"{key}.{name}", "must be a finite number", v)
    if positive and v <= 0:
        raise fail(source, f"{key}.{name}", "must be > 0", v)
    return float(v)


def unknown(source, prefix, table, known):
    for name in table:
        if name not in known:
            raise fail(source, f"{prefix}.{name}", "unknown key; allowed: " + ", ".join(known))


def parse_parameter(source: str, name: str, table) -> Parameter:
    key = f"parameters.{name}"
    if not isinstance(table, dict):
        raise fail(source, key, "must be a table", table)
    unknown(source, key, table, PARAMETER_KEYS)
    keys = table.get("keys", [])
    keys = [keys] if isinstance(keys, str) else keys
    if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
        raise fail(source, f"{key}.keys", "must be a case key or a list of them "
                   "([] for a dummy parameter that enters nothing)", keys)
    for k in keys:
        try:
            split_key(k)
        except ValueError:
            raise fail(source, f"{key}.keys", "not a case key (section.key, "
                       "array entries as name[i])", k) from None
    dist = table.get("distribution")
    if dist not in DISTRIBUTIONS:
        raise fail(source, f"{key}.distribution", "must be one of " +
                   ", ".join(show(d) for d in DISTRIBUTIONS), dist)
    op = table.get("op", "set")
    if op not in OPS:
        raise fail(source, f"{key}.op", 'must be "set" or "scale"', op)
    args: dict = {}
    if dist == "uniform":
        args["low"] = number(source, key, table, "low")
        args["high"] = number(source, key, table, "high")
        if args["high"] <= args["low"]:
            raise fail(source, f"{key}.high", f"must be > {key}.low", args["high"])
    elif dist in ("normal", "lognormal"):
        if dist == "normal":
            args["mean"] = number(source, key, table, "mean")
            args["std"] = number(source, key, table, "std", positive=True)
        else:
            args["median"] = number(source, key, table, "median", positive=True)
            args["sigma"] = number(source, key, table, "sigma", positive=True)
        args["low"] = number(source, key, table, "low", -np.inf)
        args["high"] = number(source, key, table, "high", np.inf)
        if args["high"] <= args["low"]:
            raise fail(source, f"{key}.high", f"must be > {key}.low (truncation)",
                       args["high"])
        if dist == "lognormal" and args["high"] <= 0:
            raise fail(source, f"{key}.high", "must be > 0 for a lognormal", args["high"])
    elif dist == "values":
        vals = table.get("values")
        if not isinstance(vals, list) or not vals or not all(map(is_number, vals)):
            raise fail(source, f"{key}.values", "must be a non-empty list of numbers", vals)
        args["values"] = [float(v) for v in vals]
    else:
        args["value"] = number(source, key, table, "value")
    if "levels" in table:
        lv = table["levels"]
        if isinstance(lv, bool) or not isinstance(lv, int) or lv < 1:
            raise fail(source, f"{key}.levels", "must be an integer >= 1", lv)
        args["levels"] = lv
    return Parameter(name=name, keys=tuple(keys), distribution=dist, op=op, args=args)


# ------------------------------------------------------------------- loading
def load_ensemble(path, overrides=()) -> Ensemble:
    """Read, sample and validate an ensemble file; every member's case is built and checked."""
    source = str(path)
    raw = read_toml(path)
    for text in overrides:                           # --set on the ensemble file itself
        key, value = parse_assignment(text)
        set_key(raw, key, value)
    unknown(source, "", raw, ("ensemble", "parameters", "keep", "report"))
    ens = raw.get("ensemble")
    if not isinstance(ens, dict):
        raise fail(source, "ensemble", "required table [ensemble] missing")
    unknown(source, "ensemble", ens, ENSEMBLE_KEYS)
    name = ens.get("name", Path(path).stem)
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise fail(source, "ensemble.name", "must be letters, digits, _ . -", name)
    if not isinstance(ens.get("base"), str):
        raise fail(source, "ensemble.base", "required: the base case file (path relative to "
                   "the ensemble file)", ens.get("base"))
    here = Path(path).resolve().parent
    base = (here / ens["base"]).resolve()
    sampling = ens.get("sampling", "latin_hypercube")
    if sampling not in SAMPLINGS:
        raise fail(source, "ensemble.sampling", "must be one of " +
                   ", ".join(show(s) for s in SAMPLINGS), sampling)
    seed = ens.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(source, "ensemble.seed", "must be an integer >= 0", seed)
    n = ens.get("members")
    if sampling != "grid":
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise fail(source, "ensemble.members", "required: an integer >= 1 (saltelli: the "
                       "number N of base samples, N (d + 2) runs)", n)
    elif n is not None:
        raise fail(source, "ensemble.members", 'not used with sampling = "grid" (the grid '
                   "of parameters.*.levels / values decides)", n)
    fixed = ens.get("set", [])
    if not isinstance(fixed, list) or not all(isinstance(s, str) for s in fixed):
        raise fail(source, "ensemble.set", 'must be a list of "section.key=value" strings',
                   fixed)
    fixed = [parse_assignment(s) for s in fixed]
    ptable = raw.get("parameters", {})
    if not isinstance(ptable, dict) or not ptable:
        raise fail(source, "parameters", "at least one [parameters.NAME] table is required")
    params = tuple(parse_parameter(source, k, v) for k, v in ptable.items())
    base_raw = read_toml(base)
    dimension = base_raw.get("case", {}).get("dimension") if isinstance(
        base_raw.get("case"), dict) else None
    if dimension not in (1, 2):
        raise fail(source, "ensemble.base", "ensembles need a 1D or 2D base case "
                   f"(case.dimension = 1 or 2; {ens['base']} has {show(dimension)})")
    keep = parse_keep(source, raw.get("keep", {}), dimension)
    report = parse_report(source, raw.get("report", {}))
    values = design(sampling, params, n or 0, seed)
    members = tuple(build_member(source, i, row, params, base_raw, fixed, base.parent)
                    for i, row in enumerate(values))
    digest = design_digest(base_raw, fixed, params, values, keep)
    return Ensemble(name=name, source=source, base=base, base_dir=base.parent,
                    sampling=sampling, seed=seed, n_base=n or len(values),
                    parameters=params, members=members, keep=keep, report=report,
                    dimension=int(dimension), digest=digest)


def parse_keep(source: str, table, dimension) -> dict:
    if not isinstance(table, dict):
        raise fail(source, "keep", "must be a table", table)
    unknown(source, "keep", table, KEEP_KEYS)
    fields = table.get("fields", list(DEFAULT_FIELDS))
    if not isinstance(fields, list) or not all(isinstance(f, str) for f in fields):
        raise fail(source, "keep.fields", "must be a list of variable names", fields)
    ts = table.get("time_series", False)
    if not isinstance(ts, bool):
        raise fail(source, "keep.time_series", "must be true or false", ts)
    thr = number(source, "keep", table, "h_threshold", 1e-4, positive=True)
    points = table.get("points", {})
    if not isinstance(points, dict):
        raise fail(source, "keep.points", "must be a table NAME = x (1D) or NAME = [x, y] "
                   "(2D)", points)
    pts = {}
    for k, v in points.items():
        want = 2 if dimension == 2 else 1
        vv = v if isinstance(v, list) else [v]
        if len(vv) != want or not all(map(is_number, vv)):
            raise fail(source, f"keep.points.{k}", "must be x (1D) or [x, y] (2D)", v)
        pts[k] = [float(c) for c in vv]
    return {"fields": fields, "time_series": ts, "h_threshold": thr, "points": pts}


def parse_report(source: str, table) -> dict:
    if not isinstance(table, dict):
        raise fail(source, "report", "must be a table", table)
    unknown(source, "report", table, REPORT_KEYS)
    thr = table.get("thresholds", {})
    if not isinstance(thr, dict):
        raise fail(source, "report.thresholds", "must be a table VARIABLE = [values]", thr)
    out = {}
    for k, v in thr.items():
        vv = v if isinstance(v, list) else [v]
        if not vv or not all(map(is_number, vv)):
            raise fail(source, f"report.thresholds.{k}", "must be a list of numbers", v)
        out[k] = [float(c) for c in vv]
    pct = table.get("percentiles", [5.0, 50.0, 95.0])
    if (not isinstance(pct, list) or not pct or
            not all(isinstance(c, (int, float)) and 0 <= c <= 100 for c in pct)):
        raise fail(source, "report.percentiles", "must be a list of numbers in [0, 100]", pct)
    return {"thresholds": out, "percentiles": [float(c) for c in pct]}


def member_raw(base_raw: dict, fixed, params, row) -> dict:
    raw = copy.deepcopy(base_raw)
    for key, value in fixed:
        set_key(raw, key, value)
    for p, v in zip(params, row):
        for key in p.keys:
            if p.op == "scale":
                old = get_key(raw, key)
                if not is_number(old):
                    raise CaseError(key, 'op = "scale" needs a number in the base case', old)
                set_key(raw, key, float(old) * float(v))
            else:
                set_key(raw, key, float(v))
    return raw


def build_member(source: str, i: int, row, params, base_raw, fixed, base_dir) -> Member:
    values = {p.name: float(v) for p, v in zip(params, row)}
    member = Member(index=i, values=values, raw={})
    try:
        raw = member_raw(base_raw, fixed, params, row)
        case_of(raw, base_dir, f"{source}[{member.name}]")
    except DilaflowError as exc:
        raise EnsembleError(f"{source}: member {i} ({member.describe()}): {exc}") from None
    return Member(index=i, values=values, raw=raw)


def design_digest(base_raw, fixed, params, values, keep) -> str:
    blob = json.dumps({"base": base_raw, "fixed": fixed, "keep": keep,
                       "params": [(p.name, p.keys, p.distribution, p.op, p.args)
                                  for p in params],
                       "values": np.asarray(values, float).tolist()},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()


def member_digest(member: Member) -> str:
    return hashlib.sha256(json.dumps(member.raw, sort_keys=True, default=str)
                          .encode()).hexdigest()[:16]
