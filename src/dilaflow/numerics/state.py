"""The state layout as data: one entry per conserved unknown, in row order.

Each entry names the row of U, its conserved form, its boundary sign rule (the axis along
which it is a momentum component: its sign flips in the ghosts of a wall normal to that
axis, -1 for a volume, never flipped) and the output field it gives. The row constants and
the sign-rule arrays below are derived from the tables; kernels index U by them.
"""
import numpy as np

SCALAR = -1                  # sign rule of a volume: copied unchanged into every ghost

# (row name, conserved form, momentum along axis, output field)
STATE_1D = (
    ("m", "phi h_m", SCALAR, "phi"),
    ("n", "(1 - phi) h_m", SCALAR, "h_m"),
    ("h_f", "h_f", SCALAR, "h_f"),
    ("m_v", "phi h_m v", 0, "v"),
    ("n_u", "(1 - phi) h_m u", 0, "u"),
    ("h_f_u_f", "h_f u_f", 0, "u_f"),
)
STATE_2D = STATE_1D[:3] + tuple(
    (f"{name}_{c}", f"{form}_{c}", axis, f"{out}_{c}")
    for axis, c in enumerate("xy") for name, form, _, out in STATE_1D[3:])

ROWS_1D = {row[0]: k for k, row in enumerate(STATE_1D)}
ROWS_2D = {row[0]: k for k, row in enumerate(STATE_2D)}
NV_1D, NV_2D = len(STATE_1D), len(STATE_2D)

# sign rules as arrays (global arrays are compile-time constants in the kernels)
AXIS_1D = np.array([row[2] for row in STATE_1D], dtype=np.int64)
AXIS_2D = np.array([row[2] for row in STATE_2D], dtype=np.int64)

# Row names for the kernels (the tables' order): the volumes, and the momenta of velocity
# component a (x: a = 0, y: a = 1) at ROW_MV + COMP * a, ROW_NU + COMP * a, ROW_QF + COMP * a
ROW_M, ROW_N, ROW_HF = ROWS_1D["m"], ROWS_1D["n"], ROWS_1D["h_f"]
ROW_MV, ROW_NU, ROW_QF = ROWS_1D["m_v"], ROWS_1D["n_u"], ROWS_1D["h_f_u_f"]
COMP = ROWS_2D["m_v_y"] - ROWS_2D["m_v_x"]      # rows per velocity component
