"""The 2D grid: uniform cells with NG ghosts per side over the bed b(x, y), and its boundary
fill (docs/numerics2d.md)."""
from __future__ import annotations

import math

import numpy as np

from dilaflow.numerics.ghosts import BC_PERIODIC, fill_rest2d, fill_scalar2d, fill_sides2d
from dilaflow.solvers.record1d import SIDE_NAMES as SIDES, Grid, side_arrays, side_table
from dilaflow.solvers.record2d import NG


class Grid2D:
    """Uniform grid with NG ghosts per side; b (ghosted bed), btx (b~ = b - x tan theta of
    the rows, x-ghosts as record1d.Grid), bty (the same b~ with the y-ghosts of b), both
    (NY, NX)."""

    def __init__(self, P, x, y, b, bc):
        raw = _bc_tuple(bc)
        sides = [side_table(s, P, k) for k, s in enumerate(raw)]
        self.bc = tuple(s[0] for s in sides)
        periodic = [s[1] == BC_PERIODIC for s in sides]
        if any(periodic[k] != periodic[k + 1] for k in (0, 2)):
            raise ValueError(f"bc={bc!r}: each side 'wall'|'outflow'|'periodic'|'inflow' "
                             "(periodic on both sides of a direction)")
        self.codes = tuple(s[1] for s in sides)
        self.TT, self.TV, self.BV, self.bc_values = side_arrays(sides)
        b = np.asarray(b, dtype=float)
        self.gx = Grid(P, x, b[0], raw[:2])
        self.gy = Grid(P, y, b[:, 0], raw[2:])
        self.nx, self.ny, self.dx, self.dy = self.gx.nx, self.gy.nx, self.gx.dx, self.gy.dx
        if b.shape != (self.ny, self.nx):
            raise ValueError(f"b: shape {b.shape}, expected (ny, nx) = {(self.ny, self.nx)}")
        self.x, self.y, self.xg = self.gx.x, self.gy.x, self.gx.xg
        self.NX, self.NY = self.nx + 2 * NG, self.ny + 2 * NG
        self.b = np.zeros((self.NY, self.NX))
        self.b[NG:-NG, NG:-NG] = b
        fill_scalar2d(self.b, NG, *self.codes)
        self.btx = np.zeros((self.NY, self.NX))
        for j in range(self.ny):
            self.btx[NG + j] = Grid(P, x, b[j], raw[:2]).bt
        self.bty = self.b - (self.xg * math.tan(P.theta))[None, :]

    def fill(self, U, rest=None):
        fill_sides2d(U, NG, *self.codes, self.BV)
        if rest is not None:
            fill_rest2d(rest, NG, *self.codes)

    set_time = Grid.set_time      # the side values at time t (TT, TV, BV as Grid's)


def _bc_tuple(bc):
    if isinstance(bc, dict):
        unknown = set(bc) - set(SIDES)
        if unknown or len(bc) != 4:
            raise ValueError(f"bc={bc!r}: need the keys {SIDES}")
        return tuple(bc[s] for s in SIDES)
    bc = tuple(bc)
    if len(bc) != 4:
        raise ValueError(f"bc={bc!r}: need 4 sides (left, right, bottom, top)")
    return bc
