"""The sampling designs of an ensemble (docs/ensembles.md, "Sampling"): the inverse CDF of
each distribution, the grid levels, the unit points, the (members, parameters) matrix."""
from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from dilaflow.errors import DilaflowError

if TYPE_CHECKING:
    from dilaflow.ensemble.spec import Parameter


def quantile(p: Parameter, u: np.ndarray) -> np.ndarray:
    """The inverse CDF of ``p``'s distribution at ``u`` in [0, 1)."""
    from scipy import stats
    a = p.args
    u = np.asarray(u, float)
    if p.distribution == "uniform":
        return a["low"] + (a["high"] - a["low"]) * u
    if p.distribution == "fixed":
        return np.full_like(u, a["value"])
    if p.distribution == "values":
        vals = np.asarray(a["values"])
        return vals[np.minimum((u * len(vals)).astype(int), len(vals) - 1)]
    if p.distribution == "normal":
        dist, lo, hi = stats.norm(a["mean"], a["std"]), a["low"], a["high"]
    else:
        dist, lo, hi = stats.lognorm(a["sigma"], scale=a["median"]), max(a["low"], 0.0), \
            a["high"]
    c_lo, c_hi = dist.cdf(lo), dist.cdf(hi)
    if c_hi - c_lo <= 0:
        raise DilaflowError(f"parameters.{p.name}: the truncation [{lo:g}, {hi:g}] has "
                            "zero probability")
    return np.clip(dist.ppf(c_lo + (c_hi - c_lo) * u), lo, hi)


def grid_levels(p: Parameter) -> np.ndarray:
    a = p.args
    if p.distribution == "values":
        return np.asarray(a["values"])
    if p.distribution == "fixed":
        return np.asarray([a["value"]])
    n = a.get("levels")
    if n is None:
        raise DilaflowError(f"parameters.{p.name}.levels: required with ensemble.sampling "
                            f"= \"grid\" for a {p.distribution} distribution")
    if p.distribution == "uniform":
        return np.linspace(a["low"], a["high"], n) if n > 1 else \
            np.asarray([(a["low"] + a["high"]) / 2])
    return quantile(p, (np.arange(n) + 0.5) / n)


def unit_samples(sampling: str, n: int, d: int, seed: int) -> np.ndarray:
    """(n, d) points in [0, 1)^d for the random and quasi-random designs."""
    from scipy.stats import qmc
    if d == 0:
        return np.zeros((n, 0))
    if sampling == "monte_carlo":
        return np.random.default_rng(seed).random((n, d))
    if sampling == "latin_hypercube":
        return qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
    # sobol, saltelli: scrambled Sobol' points (a power of 2 keeps their balance)
    return qmc.Sobol(d=d, scramble=True, seed=np.random.default_rng(seed)).random(n)


def design(sampling: str, params, n: int, seed: int) -> np.ndarray:
    """The (members, parameters) matrix of sampled values."""
    d = len(params)
    if sampling == "grid":
        levels = [grid_levels(p) for p in params]
        return np.array(list(itertools.product(*levels)), float).reshape(-1, d)
    if sampling == "saltelli":
        from dilaflow.ensemble.sensitivity import saltelli_rows
        ab = unit_samples("sobol", n, 2 * d, seed)
        u = saltelli_rows(ab[:, :d], ab[:, d:])
    else:
        u = unit_samples(sampling, n, d, seed)
    cols = [quantile(p, u[:, j]) for j, p in enumerate(params)]
    return np.column_stack(cols) if cols else np.zeros((len(u), 0))

