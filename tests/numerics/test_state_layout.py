"""The state layout table (numerics/state.py) against the physics it encodes: at a wall the
ghost cell is the mirror image of the interior cell, volumes equal and the velocity
component normal to the wall reversed (free slip); the tangential one is kept. The ghosts
are filled by the solvers' fills (fill_sides, fill_sides2d: sides without values, the
argument types of record1d.Grid.fill and grid2d.Grid2D.fill, so that the kernels `make
warm` compiled are loaded, not compiled again). Outside the table no code indexes a state
array by a row number written as a literal."""
import re
from pathlib import Path

import numpy as np

import dilaflow
from dilaflow.numerics.ghosts import BC_PERIODIC, BC_WALL, NO_VALUES, fill_sides, fill_sides2d
from dilaflow.numerics.state import NV_1D, NV_2D, ROWS_1D, ROWS_2D, STATE_1D, STATE_2D
from dilaflow.solvers.record1d import FIELD_NAMES

NG = 2


def velocities(U, rows, suffix=""):
    """v, u, u_f of every cell, from the rows named in the table."""
    return [U[rows[mom + suffix]] / U[rows[vol]]
            for mom, vol in (("m_v", "m"), ("n_u", "n"), ("h_f_u_f", "h_f"))]


def test_table_gives_the_output_fields():
    assert NV_1D == 6 and NV_2D == 9
    assert {row[3] for row in STATE_1D} <= set(FIELD_NAMES)
    assert [row[0] for row in STATE_2D[3:6]] == [row[0] + "_x" for row in STATE_1D[3:]]


def test_wall_ghost_mirrors_the_velocity_1d():
    rng = np.random.default_rng(3)
    U = rng.uniform(0.1, 1.0, (NV_1D, 10))
    U[3:] -= 0.5
    fill_sides(U, NG, BC_WALL, BC_PERIODIC, NO_VALUES[:2])
    for r in ("m", "n", "h_f"):                           # volumes mirrored unchanged
        assert np.array_equal(U[ROWS_1D[r], [1, 0]], U[ROWS_1D[r], [2, 3]])
    for w in velocities(U, ROWS_1D):                      # velocities reversed
        assert np.array_equal(w[[1, 0]], -w[[2, 3]])
        assert np.array_equal(w[-2:], w[2:4])             # periodic side: copied


def test_wall_ghost_reverses_only_the_normal_velocity_2d():
    rng = np.random.default_rng(4)
    U = rng.uniform(0.1, 1.0, (NV_2D, 8, 9))
    U[3:] -= 0.5
    fill_sides2d(U, NG, BC_WALL, BC_WALL, BC_WALL, BC_WALL, NO_VALUES)
    j = 4                                                   # an interior row: x-wall ghosts
    for wx, wy in zip(velocities(U, ROWS_2D, "_x"), velocities(U, ROWS_2D, "_y")):
        assert np.array_equal(wx[j, [1, 0]], -wx[j, [2, 3]])
        assert np.array_equal(wy[j, [1, 0]], wy[j, [2, 3]])
        i = 4                                               # an interior column: y-walls
        assert np.array_equal(wy[[1, 0], i], -wy[[2, 3], i])
        assert np.array_equal(wx[[1, 0], i], wx[[2, 3], i])
    for r in ("m", "n", "h_f"):
        assert np.array_equal(U[ROWS_2D[r], j, [1, 0]], U[ROWS_2D[r], j, [2, 3]])


SRC = Path(dilaflow.__file__).resolve().parent
# a state array (U, U0, Ug, W, ...) indexed by a row number written as a literal
LITERAL_ROW = re.compile(r"\b[UW][A-Za-z0-9_]*\[\s*\d")


def literal_rows(root):
    """(file, line) of every literal row index of a state array in the .py files of root
    outside the layout table (numerics/state.py)."""
    return [(f.relative_to(root).as_posix(), k + 1)
            for f in sorted(root.rglob("*.py")) if f.relative_to(root).as_posix()
            != "numerics/state.py"
            for k, line in enumerate(f.read_text().splitlines()) if LITERAL_ROW.search(line)]


def test_no_literal_state_row_outside_the_table():
    assert literal_rows(SRC) == []


def test_a_literal_state_row_is_caught(tmp_path):
    (tmp_path / "numerics").mkdir()
    (tmp_path / "numerics" / "state.py").write_text("U[3, i] = 0.0\n")    # the table's own
    (tmp_path / "k.py").write_text("a = U[ROW_M, i]\nb = Ug[3, j, i]\nc = W[ 0]\n")
    assert literal_rows(tmp_path) == [("k.py", 2), ("k.py", 3)]
