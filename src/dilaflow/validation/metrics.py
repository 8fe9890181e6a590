"""Comparison metrics between a digitized series and a model curve (plain SI arrays; the
definitions, the same for data and model: docs/validation.md, "Metrics")."""
from __future__ import annotations

import math

import numpy as np


def _as_curve(x, y, name="curve", x_max: float | None = None):
    """(x, y) as sorted float arrays, checked; only x <= x_max where that is given."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.shape != y.shape or x.size < 2:
        raise ValueError(f"{name}: need two 1-D arrays of equal length >= 2")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name}: non-finite values")
    if np.any(np.diff(x) < 0):
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
    if x_max is not None:
        keep = x <= x_max
        if not np.any(keep):
            raise ValueError(f"{name}: empty window")
        x, y = x[keep], y[keep]
    return x, y


def on_data(xd, yd, xm, ym):
    """Model values at the data abscissae covered by the model: (x, data, model)."""
    xd, yd = _as_curve(xd, yd, "data")
    xm, ym = _as_curve(xm, ym, "model")
    keep = (xd >= xm[0]) & (xd <= xm[-1])
    if not np.any(keep):
        raise ValueError("model and data do not overlap")
    return xd[keep], yd[keep], np.interp(xd[keep], xm, ym)


def rms_error(xd, yd, xm, ym) -> float:
    """Root mean square of model - data at the data abscissae."""
    _, d, m = on_data(xd, yd, xm, ym)
    return float(np.sqrt(np.mean((m - d) ** 2)))


def rel_error(model: float, data: float) -> float:
    """Signed relative error in percent, 100 (model - data) / |data| (nan if data = 0)."""
    if data == 0.0:
        return math.nan
    return 100.0 * (model - data) / abs(data)


def signed_peak(t, y, t_max: float | None = None):
    """(time, value) of the extremum of largest magnitude on [t0, t_max]."""
    t, y = _as_curve(t, y, x_max=t_max)
    i = int(np.argmax(np.abs(y)))
    return float(t[i]), float(y[i])


def first_crossing(t, y, level: float) -> float:
    """First time y reaches ``level`` from below (linear interpolation); nan if never."""
    t, y = _as_curve(t, y)
    if y[0] >= level:
        return float(t[0])
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return math.nan
    i = int(above[0])
    t0, t1, y0, y1 = t[i - 1], t[i], y[i - 1], y[i]
    return float(t0 + (level - y0) * (t1 - t0) / (y1 - y0))


def delay_time(t, v, frac: float = 0.5, t_max: float | None = None) -> float:
    """First time v reaches ``frac`` * max(v) over [t0, t_max] (the acceleration delay)."""
    if not 0.0 < frac < 1.0:
        raise ValueError("frac must be in (0, 1)")
    t, v = _as_curve(t, v, x_max=t_max)
    vmax = float(np.max(v))
    if vmax <= 0.0:
        return math.nan
    return first_crossing(t, v, frac * vmax)


def front_position(x, h, threshold: float) -> float:
    """Largest x (cell-centre abscissa, m) where the thickness h exceeds ``threshold``."""
    x = np.asarray(x, dtype=float)
    h = np.asarray(h, dtype=float)
    wet = np.nonzero(h > threshold)[0]
    if wet.size == 0:
        return math.nan
    i = int(wet[-1])
    if i + 1 < x.size and h[i] > h[i + 1]:   # sub-cell: linear between the last two nodes
        return float(x[i] + (h[i] - threshold) / (h[i] - h[i + 1]) * (x[i + 1] - x[i]))
    return float(x[i])


def profile_rms(xd, yd, xm, hm) -> float:
    """RMS of model - data free-surface height over the data's abscissae (model 0 beyond
    its grid)."""
    xd, yd = _as_curve(xd, yd, "profile")
    xm, hm = _as_curve(xm, hm, "model profile")
    m = np.interp(xd, xm, hm, left=hm[0], right=0.0)
    return float(np.sqrt(np.mean((m - yd) ** 2)))
