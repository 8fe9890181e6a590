"""The 2D grid: uniform cells with NG ghosts per side over the bed b(x, y), and its boundary
fill (docs/numerics2d.md)."""
from __future__ import annotations

import math

import numpy as np

from dilaflow.numerics.ghosts import BC_CODES, fill_scalar2d, fill_state2d
from dilaflow.solvers.record1d import Grid
from dilaflow.solvers.record2d import NG

SIDES = ("left", "right", "bottom", "top")


class Grid2D:
    """Uniform grid with NG ghosts per side; b (ghosted bed), btx (b~ = b - x tan theta of
    the rows, x-ghosts as record1d.Grid), bty (the same b~ with the y-ghosts of b), both
    (NY, NX)."""

    def __init__(self, P, x, y, b, bc):
        self.bc = _bc_tuple(bc)
        codes = [BC_CODES.get(s) for s in self.bc]
        if None in codes or any((self.bc[k] == "periodic") != (self.bc[k + 1] == "periodic")
                                for k in (0, 2)):
            raise ValueError(f"bc={bc!r}: each side 'wall'|'outflow'|'periodic' (periodic on "
                             "both sides of a direction)")
        self.codes = tuple(codes)
        b = np.asarray(b, dtype=float)
        self.gx = Grid(P, x, b[0], self.bc[:2])
        self.gy = Grid(P, y, b[:, 0], self.bc[2:])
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
            self.btx[NG + j] = Grid(P, x, b[j], self.bc[:2]).bt
        self.bty = self.b - (self.xg * math.tan(P.theta))[None, :]

    def fill(self, U, rest=None):
        fill_state2d(U, NG, *self.codes)
        if rest is not None:
            fill_scalar2d(rest, NG, *self.codes)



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
