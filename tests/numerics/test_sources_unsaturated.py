"""The source step on unsaturated columns (h_f < 0, docs/model.md §11, docs/sources.md
"Unsaturated columns"): random states with h_f of both signs through one step."""
import numpy as np
from hypothesis import HealthCheck, given, settings, strategies as st

from dilaflow.model.params import make_params
from dilaflow.numerics.sources.lines import ST_SHEAR_PASSES
from dilaflow.numerics.sources.step import new_row_scratch, source_step, source_step1
from sources1d_helpers import variant, fill_periodic, to_conserved

NG = 2


def mixed_field(rng, N):
    """Random periodic-ready fields whose h_f takes both signs: wet cells, cells saturated
    to their surface (h_f = 0), unsaturated ones down to fully dry (h_f = -n)."""
    x = np.linspace(0, 2 * np.pi, N)
    phi = np.clip(rng.uniform(0.4, 0.65) + 0.05 * np.sin(x + rng.uniform(0, 6)), 0.05, 0.95)
    h = 10 ** rng.uniform(-2.5, -0.5) * (1 + 0.3 * np.sin(2 * x + rng.uniform(0, 6)) ** 2)
    n = (1 - phi) * h
    kind = rng.integers(0, 5, N)
    hf = np.where(kind == 0, 10 ** rng.uniform(-6, -1, N), 0.0)        # wet
    hf = np.where(kind == 2, -rng.uniform(0, 1, N) * n, hf)            # unsaturated
    hf = np.where(kind == 3, -n, hf)                                   # dry column
    hf = np.where(kind == 4, -1e-12 * n * rng.uniform(0, 1, N), hf)    # just below 0
    v = rng.uniform(-2, 2) + rng.uniform(-1, 1, N)
    u = v + rng.uniform(-1, 1, N) * 10 ** rng.uniform(-3, 0)
    uf = np.where(hf > 0, rng.uniform(-2, 2, N), u)                    # u_f := u, h_f <= 0
    return to_conserved(phi, h, hf, v, u, uf)


def momentum(U, P):
    return P.rho_s * U[3] + P.rho_f * (U[4] + U[5])


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), ldt=st.floats(-6, -1), flags=st.integers(0, 3),
       frictionless=st.booleans(), passes=st.sampled_from([1, 6]))
def test_random_states_of_both_signs(seed, ldt, flags, frictionless, passes):
    """One periodic source step from random states with h_f of both signs, every closure
    and model, simplified / rigid variants, dt in [1e-6, 0.1], one pass or up to 6 coupled
    passes (each pass restarts from the step's input state, all of its rows: in 1D a pass
    that kept the last pass's h_f u_f gave the fluid the exchange momentum once per pass,
    and an unsaturated column, whose pore momentum is n u + h_f u_f, a new velocity each
    pass): finite, admissible (m, n > 0,
    n_a = n + min(h_f, 0) >= 0), m exact per cell, the fluid n + h_f = n_a + max(h_f, 0)
    of the domain to round-off, the mixture momentum too where T = 0, and one pore velocity
    where h_f < 0 (rows n u and h_f u: U[4]/n = U[5]/h_f)."""
    rng = np.random.default_rng(seed)
    P = variant(rng, simplified=bool(flags & 1), rigid_drag=bool(flags & 2))
    if frictionless:
        P = P._replace(tan_delta=-1e12)                  # (tan delta_eff)_+ = 0: T = 0
    N = 16
    U = mixed_field(rng, N)
    b = 0.05 * rng.standard_normal() * np.sin(np.linspace(0, 2 * np.pi, N))
    fill_periodic(U, NG)
    I = slice(NG, N - NG)
    U0 = U.copy()
    diag = np.zeros((6, N))
    rest = np.zeros(N, dtype=np.int8)
    sc = new_row_scratch(N)
    sc[1][7][ST_SHEAR_PASSES] = passes
    source_step1(U, b, 0.05, 10 ** ldt, NG, P, diag, rest, sc)
    assert np.all(np.isfinite(U)) and np.all(np.isfinite(diag[:, I]))
    m, n, hf = U[0, I], U[1, I], U[2, I]
    assert np.all(m == U0[0, I]) and np.all(n > 0.0)
    assert np.all(n + np.minimum(hf, 0.0) >= 0.0)
    F0 = (U0[1, I] + U0[2, I]).sum()
    assert abs((n + hf).sum() - F0) <= 1e-13 * F0
    if frictionless:
        M0 = momentum(U0, P)[I]
        sc = np.abs(M0).sum() + P.rho_f * np.abs(U0[5, I]).sum() + 1e-300
        assert abs(momentum(U, P)[I].sum() - M0.sum()) <= 1e-12 * sc
    neg = hf < 0.0
    if np.any(neg):
        un, uh = U[4, I][neg] / n[neg], U[5, I][neg] / hf[neg]
        sc = np.abs(U[3, I] / m).max() + np.abs(un).max() + 1e-300
        assert np.all(np.abs(un - uh) <= 1e-12 * sc)


def test_dilating_column_draws_its_cover_then_lowers_its_water_table():
    """A dense, fast, strongly dilating layer with a thin cover of fluid: one step takes
    the whole cover and more (h_f < 0, the column turns unsaturated and is counted), keeps
    m exactly and n + h_f to round-off, and the pore fluid n_a = n + h_f is the fluid it
    had (n + h_f before)."""
    P = make_params(closure="C", K_p=1e-2, delta_deg=0.0)
    col = to_conserved(0.62, 0.1, 1e-6, 5.0, 5.0, 5.0)
    U = np.repeat(col[:, None], 5, axis=1)
    diag = np.zeros((6, 5))
    rest = np.zeros(5, dtype=np.int8)
    nturn = source_step(U, np.zeros(5), 0.05, 1e-2, NG, P, diag, rest)
    print("turned unsaturated: %d, h_f after = %g" % (nturn, U[2, NG]))
    assert nturn == 1 and U[2, NG] < 0.0
    assert U[1, NG] - col[1] > 1.5 * col[2]              # it took more than its cover
    assert U[0, NG] == col[0]
    assert abs(U[1, NG] + U[2, NG] - col[1] - col[2]) < 1e-16
    assert U[0, NG] / (U[0, NG] + U[1, NG]) < 0.62
    assert diag[1, NG] < 0.0                                       # suction
