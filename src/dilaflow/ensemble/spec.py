"""Ensemble files (docs/ensembles.md): read, validate, sample, and build every member's case
before anything runs; the first problem is one :class:`DilaflowError` line naming the
member and the key."""
from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dilaflow.case.keys import BOOLEAN, INTEGER, NAME, NUMBER, NUMBERS, OPTIONAL, REQUIRED, \
    STRING, STRINGS, Check, Key, as_table, check_kind, check_no_unknown, choice, ge, gt, \
    is_number, take_key, take_table
from dilaflow.case.load import apply_overrides, get_key, parse_override, read_toml, set_key, \
    split_key
from dilaflow.ensemble.member import case_of
from dilaflow.ensemble.sampling import design
from dilaflow.errors import CaseError, DilaflowError, show
from dilaflow.io.variables import MAX_FIELDS

SAMPLINGS = ("monte_carlo", "latin_hypercube", "sobol", "grid", "saltelli")
MEASURES_DOC = {
    "runout": "largest x reached by the mixture (h_m_max > keep.h_threshold), m",
    "reach_area": "2D: area where h_m_max > keep.h_threshold, m2",
    "p_e_base_peak": "largest p_e_base over the bed and the run, Pa",
    "p_e_base_low": "smallest p_e_base over the bed and the run, Pa",
    "phi_final": "h_m-weighted mean volume fraction at the last saved time",
    "h_m_peak": "largest h_m_max, m",
    "speed_peak": "largest speed_max, m s-1",
}

# The tables of an ensemble file, walked by dilaflow.case.keys as a case file's are
ENSEMBLE = {
    "name": Key(STRING, REQUIRED, NAME),        # default: the file's stem
    "base": Key(STRING),                         # the base case file, relative to this one
    "sampling": choice(*SAMPLINGS, default="latin_hypercube"),
    "members": Key(INTEGER, OPTIONAL),           # >= 1, required unless grid: load_ensemble
    "seed": Key(INTEGER, 0, ge(0)),
    "set": Key(STRINGS, []),                     # "section.key=value" of every member
}
TRUNCATION = {"low": Key(NUMBER, -np.inf), "high": Key(NUMBER, np.inf)}
DISTRIBUTIONS = {                                # the keys of each distribution
    "uniform": {"low": Key(NUMBER), "high": Key(NUMBER)},
    "normal": {"mean": Key(NUMBER), "std": Key(NUMBER, REQUIRED, gt(0)), **TRUNCATION},
    "lognormal": {"median": Key(NUMBER, REQUIRED, gt(0)), "sigma": Key(NUMBER, REQUIRED, gt(0)),
                  **TRUNCATION},
    "values": {"values": Key(NUMBERS)},
    "fixed": {"value": Key(NUMBER)},
}
PARAMETER = {"distribution": choice(*DISTRIBUTIONS), "op": choice("set", "scale", default="set"),
             "levels": Key(INTEGER, OPTIONAL, ge(1))}       # "keys": parse_parameter
PARAMETER_KEYS = ("keys", *PARAMETER, *{k for d in DISTRIBUTIONS.values() for k in d})
DEFAULT_H_THRESHOLD = 1e-4
KEEP = {"fields": Key(STRINGS, list(MAX_FIELDS)), "time_series": Key(BOOLEAN, False),
        "h_threshold": Key(NUMBER, DEFAULT_H_THRESHOLD, gt(0))}     # "points": parse_keep
REPORT = {"percentiles": Key(NUMBERS, [5.0, 50.0, 95.0],
                             Check(lambda v: 0 <= v <= 100, "must be in [0, 100]"))}
DEFAULT_REPORT = {"thresholds": {}, "percentiles": REPORT["percentiles"].default}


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


def parse_parameter(name: str, table) -> Parameter:
    key = f"parameters.{name}"
    check_no_unknown(key, as_table(key, table), PARAMETER_KEYS)
    keys = table.get("keys", [])
    keys = [keys] if isinstance(keys, str) else keys
    if not isinstance(keys, list) or not all(map(is_case_key, keys)):
        raise CaseError(f"{key}.keys", "must be a case key (section.key, array entries as "
                        "name[i]) or a list of them ([] for a dummy parameter that enters "
                        "nothing)", keys)
    dist = take_key(f"{key}.distribution", table, "distribution", PARAMETER["distribution"], {})
    spec = {**PARAMETER, **DISTRIBUTIONS[dist]}
    args = take_table(key, {k: v for k, v in table.items() if k in spec}, spec, {})
    del args["distribution"]
    op = args.pop("op")
    if "high" in args and args["high"] <= args["low"]:
        raise CaseError(f"{key}.high", f"must be > {key}.low" + (
            " (truncation)" if dist != "uniform" else ""), args["high"])
    if dist == "lognormal" and args["high"] <= 0:
        raise CaseError(f"{key}.high", "must be > 0 for a lognormal", args["high"])
    return Parameter(name=name, keys=tuple(keys), distribution=dist, op=op, args=args)


def is_case_key(key) -> bool:
    try:
        return isinstance(key, str) and bool(split_key(key))
    except ValueError:
        return False


# ------------------------------------------------------------------- loading
def load_ensemble(path, overrides=()) -> Ensemble:
    """Read, sample and validate an ensemble file; every member's case is built and checked."""
    source = str(path)
    try:
        raw = apply_overrides(read_toml(path), overrides)    # --set on the ensemble file
        check_no_unknown("", raw, ("ensemble", "parameters", "keep", "report"))
        if "ensemble" not in raw:
            raise CaseError("ensemble", "required table [ensemble] missing")
        ctx: dict = {}
        ens = take_table("ensemble", {"name": Path(path).stem, **as_table(
            "ensemble", raw["ensemble"])}, ENSEMBLE, ctx)
        n, sampling = ens.get("members"), ens["sampling"]
        if sampling != "grid" and (n is None or n < 1):
            given = () if n is None else (n,)          # a value to show, if any
            raise CaseError("ensemble.members", "required: an integer >= 1 (saltelli: the "
                            "number N of base samples, N (d + 2) runs)", *given)
        if sampling == "grid" and n is not None:
            raise CaseError("ensemble.members", 'not used with sampling = "grid" (the grid '
                            "of parameters.*.levels / values decides)", n)
        fixed = [parse_override(s, "ensemble.set") for s in ens["set"]]
        ptable = as_table("parameters", raw.get("parameters", {}))
        if not ptable:
            raise CaseError("parameters", "at least one [parameters.NAME] table is required")
        params = tuple(parse_parameter(k, v) for k, v in ptable.items())
        base = (Path(path).resolve().parent / ens["base"]).resolve()
        base_raw = read_toml(base)
        dimension = get_key(base_raw, "case.dimension")
        if dimension not in (1, 2):
            raise CaseError("ensemble.base", "ensembles need a 1D or 2D base case "
                            f"(case.dimension = 1 or 2; {ens['base']} has {show(dimension)})")
        keep = parse_keep(raw.get("keep", {}), dimension)
        report = parse_report(raw.get("report", {}))
    except CaseError as exc:
        raise EnsembleError(str(exc.with_source(source))) from None
    values = design(sampling, params, n or 0, ens["seed"])
    members = tuple(build_member(source, i, row, params, base_raw, fixed, base.parent)
                    for i, row in enumerate(values))
    digest = design_digest(base_raw, fixed, params, values, keep)
    return Ensemble(name=ens["name"], source=source, base=base, base_dir=base.parent,
                    sampling=sampling, seed=ens["seed"], n_base=n or len(values),
                    parameters=params, members=members, keep=keep, report=report,
                    dimension=int(dimension), digest=digest)


def parse_keep(table, dimension) -> dict:
    keep = take_table("keep", as_table("keep", table), KEEP, {}, children=("points",))
    want = 2 if dimension == 2 else 1
    keep["points"] = {}
    for k, v in as_table("keep.points", table.get("points", {})).items():
        vv = v if isinstance(v, list) else [v]
        if len(vv) != want or not all(map(is_number, vv)):
            raise CaseError(f"keep.points.{k}", "must be x (1D) or [x, y] (2D)", v)
        keep["points"][k] = [float(c) for c in vv]
    return keep


def parse_report(table) -> dict:
    report = take_table("report", as_table("report", table), REPORT, {},
                        children=("thresholds",))
    thresholds = as_table("report.thresholds", table.get("thresholds", {}))
    return {"thresholds": {k: check_kind(f"report.thresholds.{k}", v if isinstance(v, list)
                                         else [v], NUMBERS) for k, v in thresholds.items()},
            "percentiles": report["percentiles"]}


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
