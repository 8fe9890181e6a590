"""The benchmark problem, shared by our solver and clawpack (numpy only: runs in both venvs).

Dam break over a partly dry bed: a column of water (h = H0) in a disc of radius R0 at the
centre of a square L x L, flat bed b = 0, walls all round; outside the disc the bed is dry
(h = 0) or, in the fully wet variant, covered by h = H_WET. Final time T_END: the front has
travelled about 2 sqrt(g H0) T_END = 16 m, well inside the walls (no reflection).
"""
import numpy as np

G = 9.81
L, H0, R0, H_WET, T_END = 100.0, 1.0, 20.0, 0.1, 2.5
SIZES = (256, 512, 1024)


def grid(n: int):
    """Cell centres (x, y) of n x n uniform cells on [0, L]^2, and the cell size."""
    dx = L / n
    c = dx * (np.arange(n) + 0.5)
    return c, c.copy(), dx


def initial_depth(n: int, wet: bool) -> np.ndarray:
    """h (ny, nx): H0 in the disc, 0 (dry) or H_WET (wet variant) outside."""
    x, y, _ = grid(n)
    X, Y = np.meshgrid(x, y)
    inside = (X - L / 2) ** 2 + (Y - L / 2) ** 2 <= R0 ** 2
    return np.where(inside, H0, H_WET if wet else 0.0)


def initial_volume(n: int, wet: bool) -> float:
    return float(initial_depth(n, wet).sum() * grid(n)[2] ** 2)
