"""Test helpers around the 1D source step (numerics.sources.step): conversions
between primitive and conserved columns, periodic ghosts, and repeated source steps on a
uniform periodic column. Plain numpy: no compiled code lives outside src/ (a kernel here
would be cached without the stamp of the sources it calls, see dilaflow.jit)."""
import numpy as np

from dilaflow.model.params import make_params
from dilaflow.numerics.sources.step import NDIAG, source_step

# uniform layers (make_params keywords, 0D initial state, t_end) of the uniform-run tests
# (tests/numerics/test_sources.py, tests/solver1d/test_time_order.py)
DILATING = (dict(theta_deg=25.0, delta_deg=20.0, closure="C", pressure_model="II", d=1e-3),
            dict(phi=0.6, h_m=0.05, h_f=0.02, v=0.5, u=0.5, u_f=0.5), 0.5)   # slides on
STOPPING = (dict(theta_deg=10.0, delta_deg=30.0, closure="A52", pressure_model="I", d=1e-3),
            dict(phi=0.58, h_m=0.05, h_f=0.02, v=1.0, u=1.0, u_f=1.0), 1.5)  # stops in the run


def fill_periodic(U, ng):
    """Ghosts = copies of the opposite interior cells (periodic), rows 0..5."""
    N = U.shape[1]
    U[:6, :ng] = U[:6, N - 2 * ng:N - ng]
    U[:6, N - ng:] = U[:6, ng:2 * ng]


def uniform_source_run(col, dt, nsteps, P, accel, ncell=3, ng=2):
    """Repeated (gravity step, source_step) on a uniform periodic column.

    col: conserved state (6,) of the cell; accel: downslope acceleration added to every
    layer before each source step (g sin(theta) for the infinite slope "parallel" case).
    Returns (nsteps + 1, 6) conserved states and (nsteps + 1,) rest flags.
    """
    N = ncell + 2 * ng
    U = np.empty((6, N))
    U[:] = np.asarray(col, dtype=float)[:, None]
    b = np.zeros(N)
    diag = np.zeros((NDIAG, N))
    rest = np.zeros(N, dtype=np.int8)
    out = np.empty((nsteps + 1, 6))
    flags = np.zeros(nsteps + 1, dtype=np.int8)
    out[0] = U[:, ng]
    for k in range(nsteps):
        U[3:6] += accel * dt * U[0:3]
        source_step(U, b, 1.0, dt, ng, P, diag, rest)
        fill_periodic(U, ng)
        out[k + 1] = U[:, ng]
        flags[k + 1] = rest[ng]
    return out, flags


def to_conserved(phi, h_m, h_f, v, u, u_f):
    """Conserved column(s) (6, ...) from primitive values (numpy broadcasting)."""
    m = np.asarray(phi) * h_m
    n = (1.0 - np.asarray(phi)) * h_m
    return np.array([m, n, h_f * np.ones_like(m), m * v, n * u, h_f * u_f], dtype=float)


def from_conserved(U, h_dry=0.0):
    """(phi, h_m, h_f, v, u, u_f) from conserved rows (numpy, for tests and diagnostics)."""
    m, n, hf = U[0], U[1], U[2]
    h = m + n
    with np.errstate(divide="ignore", invalid="ignore"):
        phi = np.where(h > 0, m / h, 0.0)
        v = np.where(m > 0, U[3] / m, 0.0)
        u = np.where(n > 0, U[4] / n, v)
        uf = np.where(hf > h_dry, U[5] / hf, u)
    return phi, h, hf, v, u, uf


def variant(rng, **kw):
    """Params of a random variant (closure, pressure model, K, K_p, eta_f, d, slope)."""
    cl = ["A52", "A53", "B", "C", "none"][rng.integers(5)]
    return make_params(theta_deg=rng.uniform(0, 35), delta_deg=rng.uniform(10, 35),
                       closure=cl, pressure_model=["I", "II"][rng.integers(2)],
                       K=rng.uniform(0.1, 5), K_p=10 ** rng.uniform(-5, -2),
                       eta_f=10 ** rng.uniform(-3, 0), d=10 ** rng.uniform(-4, -2), **kw)
