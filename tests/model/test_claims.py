"""The paper's energy claims (docs/model.md §8, docs/energy.md §2-§4), evaluated with the package's own
closure code (closure_state, coulomb_threshold, drag_beta) and energy.dissipation.

(b) Model (II) + (C): R <= 0 for every admissible state, friction and fluidized regimes.
(c) (A) (4.52), (A) (4.53), (B): explicit admissible states with R > 0 (docs/energy.md §3, the table),
    which need x-gradients: R <= 0 in a uniform layer and in the dry limit for every closure.
    Model (I) + (C) is not fully dissipative (docs/energy.md §2 item 3).
"""
import math

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.model import closure_state, coulomb_threshold, drag_beta
from dilaflow.model import energy

# docs/energy.md §3 parameters (SI)
TABLE_PARAMS = dict(rho_s=2500.0, rho_f=1000.0, theta_deg=20.0, delta_deg=25.0, K=1.0,
                    K_p=1e-3, K_2=0.5, phi_stat=0.60, eta_f=0.01, delta_c=2e-4, d=2e-4,
                    drag_law="kozeny_carman", peq_law="critical_state", p_ref=1000.0,
                    phi_ref=0.58, lam=0.02)


def evaluate(P, phi, h, v, u, uf, divq, h_x=0.0, b_x=0.0, T_override=None):
    """R and its terms at one state, from the package only.

    In 1D: q = (1 - phi)(u - v), A = q b_x, V = h Phi + d_x(h q) = h Phi + h divq + q h_x.
    """
    q = (1.0 - phi) * (u - v)
    A = q * b_x
    Phi, tan_psi, p_e_b, p_e_m, p_s, p_s_b = closure_state(phi, h, v, A, divq, P)
    beta = drag_beta(phi, P)
    T = coulomb_threshold(tan_psi, p_s_b, P) if T_override is None else T_override(tan_psi, p_s_b)
    V = h * Phi + h * divq + q * h_x
    R = energy.dissipation(phi, h, v, u, uf, V, Phi, p_s, T, beta, A, divq, P)
    terms = dict(
        dil=energy.dilatancy_power(phi, h, Phi, p_s, P),
        coulomb=-T * abs(v),
        drag=-beta * h * (u - v) ** 2,
        Dn=-energy.normal_darcy_dissipation(phi, h, beta, Phi, A, divq, P),
        XI=energy.model_i_remainder(phi, h, beta, Phi, A, divq, P),
        exch=-0.5 * P.rho_f * abs(V) * (u - uf) ** 2 if P.simplified == 0 else 0.0,
        visc=-P.k_visc * v * v)
    return dict(R=R, terms=terms, Phi=Phi, tan_psi=tan_psi, p_s=p_s, p_s_b=p_s_b, T=T,
                scale=sum(abs(t) for t in terms.values()))


def random_params(rng, **fixed):
    kw = dict(rho_s=rng.uniform(1500, 3000), rho_f=rng.uniform(500, 1200),
              theta_deg=rng.uniform(0, 35), delta_deg=rng.uniform(5, 40),
              K=rng.uniform(0.1, 3.0), K_p=10 ** rng.uniform(-5, -1), K_2=rng.uniform(0.1, 2),
              phi_stat=rng.uniform(0.5, 0.65), eta_f=10 ** rng.uniform(-3, 0),
              delta_c=10 ** rng.uniform(-5, -3), d=10 ** rng.uniform(-4, -2.5),
              p_ref=10 ** rng.uniform(1, 4), phi_ref=rng.uniform(0.5, 0.62),
              lam=rng.uniform(0.01, 0.05))
    kw.update(fixed)
    return make_params(**kw)


def random_state(rng, gradients=True):
    v = rng.uniform(-3, 3)
    u = v + rng.normal(0, 10 ** rng.uniform(-4, -1))
    st = dict(phi=rng.uniform(0.05, 0.95), h=10 ** rng.uniform(-2, 0.3), v=v, u=u,
              uf=rng.uniform(-3, 3), divq=0.0, h_x=0.0, b_x=0.0)
    if gradients:
        st.update(divq=rng.normal(0, 10 ** rng.uniform(-3, 1)), h_x=rng.normal(0, 0.3),
                  b_x=rng.normal(0, 0.3))
    return st


# ------------------------------------------------------------------------------------------
# (b) Model II + (C) is fully dissipative

@pytest.mark.parametrize("simplified", [False, True])
def test_model_II_closure_C_dissipative(simplified):
    """R <= 1e-12 * sum|terms| and every term <= 0 (same tolerance) over random admissible
    states (10^4 full model, 3000 simplified); both regimes must occur (>= 100 states each)."""
    rng = np.random.default_rng(20160801 + simplified)
    n = 3000 if simplified else 10_000
    friction = fluidized = 0
    for _ in range(n):
        P = random_params(rng, closure="C", pressure_model="II", simplified=simplified,
                          k_visc=rng.choice([0.0, 0.5]))
        st = random_state(rng)
        if simplified:
            st["uf"] = st["u"]
        r = evaluate(P, **st)
        tol = 1e-12 * r["scale"]
        for name, t in r["terms"].items():
            if name != "XI":
                assert t <= tol, (name, t, st)
        assert r["terms"]["XI"] == 0.0
        assert r["R"] <= tol, (r, st)
        if r["p_s_b"] <= 0.0:
            fluidized += 1
        elif r["T"] > 0.0:
            friction += 1
    assert friction >= 100 and fluidized >= 100, (friction, fluidized)


def test_clip_of_tan_delta_eff_is_needed():
    """Without the clip (tan delta_eff)_+ (T = tan delta_eff (p_s|b)_+), Model II + (C) has
    states with R > 0: the clip is what makes (b) hold (docs/energy.md §2 item 1)."""
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(4000):
        P = random_params(rng, closure="C", pressure_model="II", K_p=10 ** rng.uniform(-2, 0))
        st = random_state(rng)
        r = evaluate(P, **st, T_override=lambda tp, psb: (P.tan_delta + tp) * max(psb, 0.0))
        if r["R"] > 1e-9 * r["scale"]:
            assert P.tan_delta + r["tan_psi"] < 0.0      # only loose states can do it
            found += 1
    assert found > 0


# ------------------------------------------------------------------------------------------
# (c) explicit states with R > 0 (docs/energy.md §3 and §2 item 3)

def _close(value, printed):
    """value agrees with the printed decimal string to 0.6 units of its last digit."""
    s = printed.replace("−", "-")
    if "e" in s:
        mant, ex = s.split("e")
        dec = len(mant.split(".")[1]) if "." in mant else 0
        unit = 10.0 ** (int(ex) - dec)
    else:
        unit = 10.0 ** -(len(s.split(".")[1]) if "." in s else 0)
    return abs(value - float(s)) <= 0.6 * unit


# model, closure, phi, h_m, v, u, u_f, d_x q, d_x h_m, d_x b ;  Phi, p_s, p_s|b, R ; main terms
TABLE = [
    ("II", "A52", 0.50, 0.5, 2, 2, 2, 0.2, 0, 0, "-0.200", "-576", "0.40", "56.9",
     dict(dil="57.7", coulomb="-0.33", Dn="-0.42")),
    ("II", "A53", 0.50, 0.5, 0.5, 0.5, 0.5, 0.05, 0, 0, "-0.050", "-575", "1.23", "13.8",
     dict(dil="14.5", coulomb="-0.26", Dn="-0.42")),
    ("II", "A52", 0.45, 0.14, 1.2, 1.198, 0.94, 1.27, -0.034, 0.1, "-1.27", "-242", "30.0",
     "23.8", dict(dil="43.2", coulomb="-11.4", drag="-7.7")),
    ("II", "B", 0.54, 0.1, 1, 1, 1, 0.2, 0, 0, "-0.203", "-731", "-910", "17.3",
     dict(dil="17.6", Dn="-0.33")),
    ("I", "A52", 0.56, 0.1, 0.1, 0.1, 0.1, 0.5, 0, 0, "-1.1e-3", "-129", "0.13", "25.8",
     dict(XI="25.8")),
    ("I", "B", 0.56, 0.1, 0.1, 0.1, 0.1, 0.5, 0, 0, "-1.0e-3", "-83", "68.7", "20.3",
     dict(XI="23.5", coulomb="-3.2")),
]


@pytest.mark.parametrize("row", TABLE, ids=[f"{r[0]}-{r[1]}-phi{r[2]}" for r in TABLE])
def test_energy_table_rows(row):
    """docs/energy.md §3: R > 0, tan delta_eff > 0, and Phi, p_s, p_s|b, R and the main terms equal
    the table to its printed precision (0.6 units of the last printed digit)."""
    pm, cl, phi, h, v, u, uf, dq, hx, bx, Phi_s, ps_s, psb_s, R_s, main = row
    # floats, as the solvers pass them (an int would compile a signature for this test only)
    phi, h, v, u, uf, dq, hx, bx = map(float, (phi, h, v, u, uf, dq, hx, bx))
    P = make_params(closure=cl, pressure_model=pm, **TABLE_PARAMS)
    r = evaluate(P, phi, h, v, u, uf, dq, h_x=hx, b_x=bx)
    assert r["R"] > 0.0
    assert P.tan_delta + r["tan_psi"] > 0.0
    for val, s in ((r["Phi"], Phi_s), (r["p_s"], ps_s), (r["p_s_b"], psb_s), (r["R"], R_s)):
        assert _close(val, s), (val, s)
    for name, s in main.items():
        assert _close(r["terms"][name], s), (name, r["terms"][name], s)
    if cl == "B":
        assert (r["p_s_b"] <= 0.0) == (psb_s.startswith("-"))   # fluidized row has T = 0


def test_model_I_closure_C_counterexample():
    """docs/energy.md §2 item 3: Model (I) + (C) at phi = 0.5, h_m = 0.5, v = u = u_f = 0.05,
    d_x q = 0.5 gives R = +406 W/m^2 with X_I = +427 (to 1 W/m^2), the dilatancy term itself
    being <= 0 as (C) demands."""
    P = make_params(closure="C", pressure_model="I", **TABLE_PARAMS)
    r = evaluate(P, 0.50, 0.5, 0.05, 0.05, 0.05, 0.5)
    assert r["R"] > 0.0
    assert abs(r["R"] - 406.0) <= 1.0
    assert abs(r["terms"]["XI"] - 427.0) <= 1.0
    assert r["terms"]["dil"] <= 0.0


@pytest.mark.parametrize("closure", ["A52", "B"])
def test_random_sampling_finds_R_positive_for_A_and_B(closure):
    """Random Model II states with gradients: R > 0 occurs under (A) (4.52) and (B) (R has no
    sign), while the same sampler never finds it under (C) (test above)."""
    rng = np.random.default_rng(11)
    found = 0
    for _ in range(3000):
        P = random_params(rng, closure=closure, pressure_model="II")
        r = evaluate(P, **random_state(rng))
        found += r["R"] > 1e-9 * r["scale"]
    assert found > 0


# ------------------------------------------------------------------------------------------
# R <= 0 for every closure in a uniform layer and in the dry limit

CLOSURES = ["A52", "A53", "B", "C"]


@pytest.mark.parametrize("pm", ["I", "II"])
@pytest.mark.parametrize("closure", CLOSURES)
def test_uniform_layer_dissipative(closure, pm):
    """No x-gradients (d_x q = q d_x b = 0, V = h_m Phi), u != v, u_f arbitrary: R <= 1e-12
    sum|terms| over 1500 random states per closure and model (the 0D reduction)."""
    rng = np.random.default_rng(CLOSURES.index(closure) * 10 + len(pm))
    for _ in range(1500):
        P = random_params(rng, closure=closure, pressure_model=pm)
        r = evaluate(P, **random_state(rng, gradients=False))
        assert r["R"] <= 1e-12 * r["scale"], r


@pytest.mark.parametrize("closure", CLOSURES)
def test_dry_limit_dissipative_and_models_coincide(closure):
    """rho_f = 0 (limit 4): beta = 0, p^e = 0, R <= 1e-12 sum|terms| with gradients, for every
    closure; Models (I) and (II) give the same Phi, p_s and R (to 1e-12 relative)."""
    rng = np.random.default_rng(100 + CLOSURES.index(closure))
    for _ in range(1500):
        seed = int(rng.integers(2 ** 31))
        st = random_state(rng)
        out = {}
        for pm in ("I", "II"):
            P = random_params(np.random.default_rng(seed), closure=closure, pressure_model=pm,
                              rho_f=0.0)
            out[pm] = r = evaluate(P, **st)
            assert r["R"] <= 1e-12 * r["scale"], r
        for key in ("Phi", "p_s", "p_s_b", "R"):
            a, b = out["I"][key], out["II"][key]
            assert abs(a - b) <= 1e-12 * (abs(a) + abs(b)) + 1e-300, (key, a, b)
