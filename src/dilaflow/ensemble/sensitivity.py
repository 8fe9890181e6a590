"""Global sensitivity: Sobol' indices from a Saltelli design (the design and the estimators:
docs/ensembles.md, "Sensitivity: Sobol' indices"), rank correlations otherwise."""
from __future__ import annotations

import numpy as np


def saltelli_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Stack A, B and AB_1..AB_d (each (N, d)) into the (N (d + 2), d) design."""
    n, d = a.shape
    blocks = [a, b]
    for i in range(d):
        ab = a.copy()
        ab[:, i] = b[:, i]
        blocks.append(ab)
    return np.vstack(blocks)


def sobol_indices(y: np.ndarray, d: int, n_boot: int = 200, seed: int = 0) -> dict:
    """First-order and total indices of each of the d parameters from outputs ``y`` in the
    order of :func:`saltelli_rows`. Base rows j with a NaN in any block are left out."""
    y = np.asarray(y, float)
    if y.size % (d + 2):
        raise ValueError(f"{y.size} outputs: not a Saltelli design of {d} parameters")
    n = y.size // (d + 2)
    blocks = y.reshape(d + 2, n)
    ok = np.all(np.isfinite(blocks), axis=0)
    blocks = blocks[:, ok]
    fa, fb, fab = blocks[0], blocks[1], blocks[2:]

    def estimate(idx):
        a, b, ab = fa[idx], fb[idx], fab[:, idx]
        var = np.var(np.concatenate([a, b]))
        if not var > 0:
            return np.zeros(d), np.zeros(d)
        s1 = np.mean(b * (ab - a), axis=1) / var
        st = 0.5 * np.mean((a - ab) ** 2, axis=1) / var
        return s1, st

    m = fa.size
    if m == 0:
        nan = np.full(d, np.nan)
        return {"S1": nan, "ST": nan, "S1_conf": nan, "ST_conf": nan, "n": 0}
    s1, st = estimate(np.arange(m))
    rng = np.random.default_rng(seed)
    boot = [estimate(rng.integers(0, m, m)) for _ in range(n_boot)]
    b1, bt = (np.array([b[k] for b in boot]) for k in (0, 1))
    s1_conf, st_conf = (0.5 * (np.percentile(b, 97.5, axis=0) - np.percentile(b, 2.5, axis=0))
                        for b in (b1, bt))
    return {"S1": s1, "ST": st, "S1_conf": s1_conf, "ST_conf": st_conf, "n": int(m)}


def rank_correlations(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman rank correlation of ``y`` (members,) with each column of ``x`` (members, d);
    NaN members are left out; a constant column gives NaN."""
    from scipy.stats import spearmanr
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(y) & np.all(np.isfinite(x), axis=1)
    out = np.full(x.shape[1], np.nan)
    for j in range(x.shape[1]):
        xj, yj = x[ok, j], y[ok]
        if xj.size > 2 and np.ptp(xj) > 0 and np.ptp(yj) > 0:
            out[j] = spearmanr(xj, yj).statistic
    return out
