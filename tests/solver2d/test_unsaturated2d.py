"""The 2D source step on unsaturated columns (h_f < 0, docs/model.md §11, docs/sources.md
"Unsaturated columns"): random 2D states with h_f of both signs through one step (the
y-invariant uniform runs equal to 1D: tests/solver1d/test_unsaturated1d.py)."""
import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

from dilaflow.model.params import make_params
from dilaflow.numerics.sources.cells import new_scratch
from dilaflow.numerics.sources.lines import LineScratch
from dilaflow.numerics.sources.step import NDIAG, source_step2d

NG = 2


def periodic(A):
    """Ghosts of A (rows, NY, NX) = the opposite interior cells, both directions."""
    A[:, :NG] = A[:, -2 * NG:-NG]
    A[:, -NG:] = A[:, NG:2 * NG]
    A[:, :, :NG] = A[:, :, -2 * NG:-NG]
    A[:, :, -NG:] = A[:, :, NG:2 * NG]


def mixed_state(rng, ny, nx):
    """Random 2D state whose h_f takes both signs: wet cells, cells saturated to their
    surface, unsaturated ones down to fully dry (h_f = -n)."""
    shape = (ny, nx)
    phi = rng.uniform(0.4, 0.65, shape)
    h = 10 ** rng.uniform(-2.5, -0.5) * rng.uniform(0.7, 1.3, shape)
    n = (1 - phi) * h
    kind = rng.integers(0, 4, shape)
    hf = np.where(kind == 0, 10 ** rng.uniform(-6, -1, shape), 0.0)
    hf = np.where(kind == 2, -rng.uniform(0, 1, shape) * n, hf)
    hf = np.where(kind == 3, -n, hf)
    U = np.zeros((9, ny, nx))
    U[0], U[1], U[2] = phi * h, n, hf
    for a in range(2):
        v = rng.uniform(-1, 1) + rng.uniform(-0.5, 0.5, shape)
        u = v + rng.uniform(-0.5, 0.5, shape) * 10 ** rng.uniform(-3, 0)
        uf = np.where(hf > 0, rng.uniform(-1, 1, shape), u)        # u_f := u where h_f <= 0
        U[3 + 3 * a], U[4 + 3 * a], U[5 + 3 * a] = phi * h * v, n * u, hf * uf
    return U


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), ldt=st.floats(-5, -1.5),
       closure=st.sampled_from(["A52", "B", "C"]), model=st.sampled_from(["I", "II"]))
def test_random_2d_states_of_both_signs(seed, ldt, closure, model):
    """One periodic 2D source step (8 x 8, bumpy bed) from random states with h_f of both
    signs: finite, m exact, n > 0, n_a = n + min(h_f, 0) >= 0, the fluid n + h_f of the
    domain to round-off, one pore velocity where h_f < 0 (U[n u]/n = U[h_f u_f]/h_f)."""
    rng = np.random.default_rng(seed)
    P = make_params(closure=closure, pressure_model=model,
                    theta_deg=float(rng.uniform(0, 30)), delta_deg=float(rng.uniform(15, 35)))
    ny = nx = 8
    NY, NX = ny + 2 * NG, nx + 2 * NG
    U = np.zeros((9, NY, NX))
    U[:, NG:-NG, NG:-NG] = mixed_state(rng, ny, nx)
    periodic(U)
    b = np.zeros((1, NY, NX))
    b[0, NG:-NG, NG:-NG] = rng.uniform(0, 0.01, (ny, nx))
    periodic(b)
    U0 = U.copy()
    diag = np.zeros((NDIAG, NY, NX))
    rest = np.zeros((NY, NX), dtype=np.int8)
    source_step2d(U, b[0], 0.05, 0.05, 10 ** ldt, NG, P, diag, rest, new_scratch(NY, NX),
                  LineScratch(NY, NX))
    I = (slice(NG, -NG), slice(NG, -NG))
    m, n, hf = U[0][I], U[1][I], U[2][I]
    assert np.all(np.isfinite(U)) and np.all(np.isfinite(diag[:, NG:-NG, NG:-NG]))
    assert np.all(m == U0[0][I]) and np.all(n > 0.0)
    assert np.all(n + np.minimum(hf, 0.0) >= 0.0)
    F0 = (U0[1][I] + U0[2][I]).sum()
    assert abs((n + hf).sum() - F0) <= 1e-13 * F0
    neg = hf < 0.0
    for a in range(2):
        if np.any(neg):
            un = U[4 + 3 * a][I][neg] / n[neg]
            uh = U[5 + 3 * a][I][neg] / hf[neg]
            sc = np.abs(U[3 + 3 * a][I] / m).max() + np.abs(un).max() + 1e-300
            assert np.all(np.abs(un - uh) <= 1e-12 * sc)
