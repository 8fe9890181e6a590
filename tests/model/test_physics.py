"""Unit tests of the pointwise physics (src/dilaflow/model) against hand formulas, mpmath
references, numerical integration and limits. Equation numbers are the paper's (docs/model.md).
"""
import math

import mpmath as mp
import numpy as np
import pytest
from scipy.integrate import quad

from dilaflow.model.params import make_params
from dilaflow.model import (closure_state, coulomb_threshold, drag_beta, energy,
                              excess_pressure_coeffs, p_eq_c, p_s_hydro, phi_eq_c_of_p,
                              shear_rate, skeleton_energy, tan_delta_eff)
from dilaflow.model.closures import _positive_root

BASE = dict(rho_s=2500.0, rho_f=1000.0, theta_deg=20.0, delta_deg=25.0, K=1.0, K_p=1e-3,
            K_2=0.5, phi_stat=0.60, eta_f=0.01, delta_c=2e-4, d=2e-4, p_ref=1000.0,
            phi_ref=0.58, lam=0.02)
G_N = 9.81 * math.cos(math.radians(20.0))


def params(**kw):
    d = dict(BASE)
    d.update(kw)
    return make_params(**d)


def kc(phi, eta=0.01, d=2e-4):
    """Kozeny-Carman by hand: 150 eta phi^2 / (d^2 (1 - phi))."""
    return 150.0 * eta * phi ** 2 / (d * d * (1.0 - phi))


def random_states(seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (rng.uniform(0.05, 0.95), 10 ** rng.uniform(-2, 0.3), rng.uniform(-3, 3),
               rng.normal(0, 0.01), rng.normal(0, 10 ** rng.uniform(-3, 1)), rng)


# ------------------------------------------------------------------------------------------
# small laws

def test_shear_rate_418():
    """(4.18) gamma_dot = |v| / h_m, exactly; 0 on dry cells."""
    P = params()
    assert shear_rate(-1.5, 0.3, P) == pytest.approx(5.0, rel=1e-15)
    assert shear_rate(2.0, 0.5 * P.h_dry, P) == 0.0


def test_p_s_hydro_454():
    """(4.54) p_s^hydro = (rho_s - rho_f) phi g cos(theta) h_m / 2 = 1500*0.5*9.2184*0.4/2."""
    P = params()
    assert p_s_hydro(0.5, 0.4, P) == pytest.approx(0.5 * 1500 * 0.5 * G_N * 0.4, rel=1e-14)


def test_kozeny_carman_value():
    """beta = 150 eta phi^2/(d^2(1-phi)): phi=0.5, eta=1e-3, d=1e-3 gives 75000 Pa s/m^2."""
    P = params(eta_f=1e-3, d=1e-3)
    assert drag_beta(0.5, P) == pytest.approx(75000.0, rel=1e-14)
    assert drag_beta(0.5, params(rho_f=0.0)) == 0.0                      # limit 4
    assert drag_beta(0.3, params(drag_law="constant", beta_const=7.0)) == 7.0


def test_tan_delta_eff_450_and_threshold():
    """(4.50) tan delta_eff = tan delta + tan psi; T = (tan delta_eff)_+ (p_s|b)_+."""
    P = params()
    td = math.tan(math.radians(25.0))
    assert tan_delta_eff(0.1, P) == pytest.approx(td + 0.1, rel=1e-15)
    assert coulomb_threshold(0.1, 200.0, P) == pytest.approx((td + 0.1) * 200.0, rel=1e-15)
    assert coulomb_threshold(-td - 0.2, 200.0, P) == 0.0   # loose state: no reversed friction
    assert coulomb_threshold(0.1, -5.0, P) == 0.0          # fluidized: p_s|b <= 0
    assert coulomb_threshold(-1.0, -5.0, P) == 0.0         # both negative: still 0, not > 0


def test_p_eq_c_laws_and_inverse():
    """Critical-state line and power law by hand; phi_eq_c_of_p inverts them and is clipped
    to [0, 1] [C] (p <= 0 gives 0)."""
    P = params()
    assert p_eq_c(0.60, P) == pytest.approx(1000.0 * math.exp(1.0), rel=1e-14)
    for phi in (0.3, 0.55, 0.6):
        assert phi_eq_c_of_p(p_eq_c(phi, P), P) == pytest.approx(phi, rel=1e-13)
    assert phi_eq_c_of_p(1e30, P) == 1.0
    assert phi_eq_c_of_p(1e-300, P) == 0.0
    assert phi_eq_c_of_p(-3.0, P) == 0.0
    Q = params(peq_law="power", p_ref=500.0, phi_ref=0.5, lam=3.0)
    assert p_eq_c(0.25, Q) == pytest.approx(500.0 / 8.0, rel=1e-14)
    assert p_eq_c(0.0, Q) == 0.0
    assert phi_eq_c_of_p(500.0 / 8.0, Q) == pytest.approx(0.25, rel=1e-13)


# ------------------------------------------------------------------------------------------
# skeleton energy: phi^2 e'(phi) = p_eq_c(phi), e(phi_ref) = 0

SKELETON_LAWS = [dict(), dict(peq_law="power", p_ref=500.0, phi_ref=0.5, lam=1.5),
                 dict(peq_law="power", p_ref=500.0, phi_ref=0.5, lam=1.0)]


@pytest.mark.parametrize("law", SKELETON_LAWS, ids=["critical_state", "power1.5", "power1"])
def test_skeleton_energy(law):
    """Central differences (step 1e-6): phi^2 e' = p_eq_c to 1e-7 relative; e(phi_ref) = 0;
    e equals the mpmath integral of p_eq_c/s^2 from phi_ref to 1e-12 relative."""
    P = params(**law)
    assert abs(skeleton_energy(P.phi_ref, P)) <= 1e-12 * P.p_ref
    for phi in (0.02, 0.2, 0.5, 0.58, 0.65, 0.8):
        dh = 1e-6
        de = (skeleton_energy(phi + dh, P) - skeleton_energy(phi - dh, P)) / (2 * dh)
        assert phi ** 2 * de == pytest.approx(p_eq_c(phi, P), rel=1e-7, abs=1e-9 * P.p_ref)
        mp.mp.dps = 30
        if P.peq_law == 0:
            f = lambda s: P.p_ref * mp.exp((s - P.phi_ref) / P.lam) / s ** 2
        else:
            f = lambda s: P.p_ref * (s / P.phi_ref) ** P.lam / s ** 2
        ref = float(mp.quad(f, [P.phi_ref, phi]))
        assert skeleton_energy(phi, P) == pytest.approx(ref, rel=1e-12, abs=1e-12 * P.p_ref)


# ------------------------------------------------------------------------------------------
# excess pore pressure (4.15)/(4.16) and solid pressures (4.48)

@pytest.mark.parametrize("pm", ["I", "II"])
def test_excess_pressure_vs_profile_integration(pm):
    """Basal and mean p^e from closure_state vs integrating the Darcy normal balance
    d_z p^e = -beta_D w, w = A - S zeta, p^e(h) = 0 numerically (scipy quad), 1e-10 relative;
    then (4.48): p_s = p_s^hydro - mean p^e, p_s|b = (rho_s-rho_f) phi g' h - p^e|b (1e-12)."""
    P = params(closure="C", pressure_model=pm)
    for phi, h, v, A, dq, _ in random_states(3, 20):
        Phi, _tp, peb, pem, ps, psb = closure_state(phi, h, v, A, dq, P)
        bD = kc(phi) / (1 - phi) ** 2
        Aw, S = (A, Phi + dq) if pm == "II" else (0.0, Phi)
        sc = bD * h * (abs(Aw) + abs(S) * h)
        pe = lambda z: quad(lambda s: bD * (Aw - S * s), z, h, epsabs=1e-14 * sc,
                            epsrel=1e-13)[0]
        ref_b = pe(0.0)
        ref_m = quad(pe, 0.0, h, epsabs=1e-14 * sc * h, epsrel=1e-13)[0] / h
        assert abs(peb - ref_b) <= 1e-10 * sc
        assert abs(pem - ref_m) <= 1e-10 * sc
        hyd = 0.5 * 1500.0 * phi * G_N * h
        assert abs(ps - (hyd - pem)) <= 1e-12 * (hyd + abs(pem))
        assert abs(psb - (2 * hyd - peb)) <= 1e-12 * (hyd + abs(peb))


def test_excess_pressure_coeffs_hand():
    """(4.16) coefficients by hand at phi=0.5, h=0.2, beta=4, A=0.3, divq=0.7:
    beta_D = 16; eb0 = 16(0.06 - 0.014) = 0.736, eb1 = -0.32, em0 = 16(0.03 - 0.028/3),
    em1 = -16*0.04/3. Model (I) drops A and divq."""
    P = params(pressure_model="II")
    eb0, eb1, em0, em1 = excess_pressure_coeffs(0.5, 0.2, 4.0, 0.3, 0.7, P)
    assert (eb0, eb1) == pytest.approx((0.736, -0.32), rel=1e-14)
    assert (em0, em1) == pytest.approx((16 * (0.03 - 0.028 / 3), -16 * 0.04 / 3), rel=1e-14)
    eb0, eb1, em0, em1 = excess_pressure_coeffs(0.5, 0.2, 4.0, 0.3, 0.7,
                                                params(pressure_model="I"))
    assert (eb0, em0) == (0.0, 0.0) and (eb1, em1) == pytest.approx((-0.32, -16 * 0.04 / 3))


def test_normal_darcy_dissipation_is_integral_of_w2():
    """D_n = beta_D int_0^h w^2 dzeta (Model II, w = A - S zeta; Model I, w = -Phi zeta)."""
    for pm in ("I", "II"):
        P = params(pressure_model=pm)
        phi, h, beta, Phi, A, dq = 0.4, 0.3, 2e5, -0.3, 0.02, 0.5
        bD = beta / 0.36
        Aw, S = (A, Phi + dq) if pm == "II" else (0.0, Phi)
        ref = bD * quad(lambda z: (Aw - S * z) ** 2, 0, h, epsrel=1e-14)[0]
        assert energy.normal_darcy_dissipation(phi, h, beta, Phi, A, dq, P) == \
            pytest.approx(ref, rel=1e-12)


def test_sign_of_pe_model_I_opposite_to_Phi():
    """[P] In Model (I), sign(p^e) = -sign(Phi) (pore-pressure feedback), at the base and mean."""
    P = params(closure="C", pressure_model="I")
    seen = set()
    for phi, h, v, A, dq, _ in random_states(5, 200):
        Phi, _tp, peb, pem, _ps, _psb = closure_state(phi, h, v, A, dq, P)
        if Phi != 0.0:
            assert peb * Phi < 0 and pem * Phi < 0
            seen.add(Phi > 0)
    assert seen == {True, False}


# ------------------------------------------------------------------------------------------
# closure (A) (4.52)

def _mp_a52(P, phi, h, v, A, dq, pm):
    """Reference (4.52): the implicit equation Phi = K gd (phi - phi_stat + K_2 eta_f gd / p),
    p = p_s|b(Phi), solved in 50-digit arithmetic (pressures rebuilt from the formulas)."""
    mp.mp.dps = 50
    phi, h, v, A, dq = map(mp.mpf, (phi, h, v, A, dq))
    gd = abs(v) / h
    beta = mp.mpf(P.kc) * P.eta_f * phi ** 2 / (mp.mpf(P.d) ** 2 * (1 - phi))
    if P.drag_law == 1:
        beta = mp.mpf(P.beta_const)
    bD = beta / (1 - phi) ** 2
    if pm == "I":
        A = dq = 0
    pb0 = (mp.mpf(P.rho_s) - P.rho_f) * phi * P.g_n * h - bD * (h * A - h * h * dq / 2)
    Cb = bD * h * h / 2
    K, kap = mp.mpf(P.K), mp.mpf(P.K_2) * P.eta_f * gd
    a, c = pb0 + Cb * K * gd * (phi - P.phi_stat), Cb * K * kap * gd
    p = (a + mp.sqrt(a * a + 4 * c)) / 2
    Phi = K * gd * (phi - P.phi_stat + kap / p)
    res = Phi - K * gd * (phi - P.phi_stat + kap / (pb0 + Cb * Phi))   # the original equation
    assert abs(res) < mp.mpf(10) ** -25 * (1 + abs(Phi))
    clipped = P.phi_stat - kap / p < 0
    return (K * gd * phi if clipped else Phi), float(K * gd * P.phi_stat), clipped


def test_a52_matches_implicit_equation():
    """(4.52) with p_s|b(Phi): the package's Phi equals the 50-digit root of the implicit
    equation to 1e-12 * K gd phi_stat (Models I and II, 400 random states and parameters)."""
    n_clip = 0
    for phi, h, v, A, dq, rng in random_states(11, 400):
        pm = "I" if rng.uniform() < 0.3 else "II"
        P = params(closure="A52", pressure_model=pm, eta_f=10 ** rng.uniform(-3, 0),
                   K=rng.uniform(0.1, 3), K_2=rng.uniform(0.1, 2), d=10 ** rng.uniform(-4, -2.5))
        Phi = closure_state(phi, h, v, A, dq, P)[0]
        ref, sc, clipped = _mp_a52(P, phi, h, v, A, dq, pm)
        n_clip += clipped
        assert abs(Phi - float(ref)) <= 1e-12 * sc, (Phi, ref)
    assert n_clip < 400


def test_a52_tiny_drag_no_cancellation():
    """beta = 1e-9 (C_b ~ 1e-11): Phi from p without forming (p - pb0)/C_b; agrees with the
    50-digit root to 1e-13 relative (the subtraction form loses ~all digits here)."""
    P = params(closure="A52", drag_law="constant", beta_const=1e-9)
    for phi, h, v, A, dq in ((0.55, 0.3, 1.0, 0.0, 0.4), (0.4, 1.0, -2.0, 0.0, -3.0)):
        Phi = closure_state(phi, h, v, A, dq, P)[0]
        ref, sc, clipped = _mp_a52(P, phi, h, v, A, dq, "II")
        assert not clipped
        assert Phi == pytest.approx(float(ref), rel=1e-13)


def test_a52_phi_eq_clipped_at_zero():
    """[C] When the root gives phi_eq = phi_stat - K_2 eta_f gd / p < 0, phi_eq is clipped to 0,
    so Phi = K gd phi exactly; and the clipped equation is satisfied (phi_eq(p_s|b) <= 0)."""
    P = params(closure="A52", eta_f=1.0, K_2=2.0, drag_law="constant", beta_const=1.0)
    phi, h, v = 0.3, 0.05, 10.0         # high shear rate, small pressure, weak feedback
    Phi, tp, _, _, _, psb = closure_state(phi, h, v, 0.0, 0.0, P)
    gd = v / h
    assert tp == pytest.approx(P.K * phi, rel=1e-15)
    assert Phi == pytest.approx(P.K * gd * phi, rel=1e-15)
    assert psb <= 0.0 or P.phi_stat - P.K_2 * P.eta_f * gd / psb <= 0.0
    # no rate dependence (K_2 eta_f = 0): phi_eq = phi_stat whatever the pressure
    Q = params(closure="A52", K_2=0.0)
    assert closure_state(0.3, 0.05, 3.0, 0.0, -50.0, Q)[1] == pytest.approx(0.3 - 0.6)


@pytest.mark.parametrize("a,c", [(1e8, 1e-8), (-1e8, 1e-8), (-1e150, 1e-150), (1e-150, 1e-200),
                                 (-1e-3, 1e10), (1e200, 1e300), (-1e200, 1e300), (0.0, 4.0),
                                 (-3.0, 1e-300)])
def test_positive_root_extreme(a, c):
    """Positive root of p^2 - a p - c = 0 vs the textbook formula in 1000-digit mpmath to
    4e-16 relative, for extreme a, c (no cancellation, no overflow of a^2)."""
    mp.mp.dps = 1000
    am, cm = mp.mpf(a), mp.mpf(c)
    ref = (am + mp.sqrt(am * am + 4 * cm)) / 2
    p = _positive_root(a, c)
    assert p > 0.0
    assert abs(p - float(ref)) <= 4e-16 * float(ref)
    mp.mp.dps = 15


def test_naive_root_would_fail():
    """Sensitivity of the test above: the textbook (a + sqrt(a^2 + 4c))/2 loses every digit
    at a = -1e8, c = 1e-8 (it returns 0), the package form does not."""
    a, c = -1e8, 1e-8
    naive = 0.5 * (a + math.sqrt(a * a + 4 * c))
    assert naive == 0.0
    assert _positive_root(a, c) == pytest.approx(1e-16, rel=1e-15)


# ------------------------------------------------------------------------------------------
# closure (A) (4.53)

def _phi_eq_53(P, gd, p):
    return P.phi_stat / (1 + mp.sqrt(P.eta_f * gd / (P.rho_s * gd ** 2 * P.delta_c ** 2
                                                     + max(p, 0))))


def test_a53_root_unique_bracketed_and_solved():
    """(4.53): f(Phi) = Phi - K gd (phi - phi_eq(p_s|b(Phi))) is strictly increasing on the
    bracket [K gd (phi - phi_stat), K gd phi] (200-point scan), changes sign once, and the
    package's Phi lies in the bracket and solves f = 0: |f| <= 1e-12 K gd phi_stat
    (50-digit evaluation), and it equals the 50-digit bisection root to 1e-12 K gd phi_stat."""
    mp.mp.dps = 50
    for phi, h, v, A, dq, rng in random_states(13, 60):
        P = params(closure="A53", eta_f=10 ** rng.uniform(-3, 0), delta_c=10 ** rng.uniform(-5, -3))
        Phi, tp, _peb, _pem, _ps, psb = closure_state(phi, h, v, A, dq, P)
        gd = abs(v) / h
        bD = kc(phi, P.eta_f) / (1 - phi) ** 2
        pb0 = 1500.0 * phi * G_N * h - bD * (h * A - 0.5 * h * h * dq)
        Cb = 0.5 * bD * h * h
        f = lambda F: F - P.K * gd * (phi - _phi_eq_53(P, gd, pb0 + Cb * F))
        lo, hi = P.K * gd * (phi - P.phi_stat), P.K * gd * phi
        sc = P.K * gd * P.phi_stat
        assert lo - 1e-14 * sc <= Phi <= hi + 1e-14 * sc
        grid = np.linspace(lo, hi, 200)
        fv = np.array([float(f(mp.mpf(g))) for g in grid])
        assert np.all(np.diff(fv) > 0)
        assert np.count_nonzero(np.diff(np.sign(fv))) <= 1
        # 50-digit bisection
        a, b = mp.mpf(lo), mp.mpf(hi)
        if f(a) >= 0:
            ref = a
        elif f(b) <= 0:
            ref = b
        else:
            for _ in range(180):
                mid = (a + b) / 2
                a, b = (mid, b) if f(mid) < 0 else (a, mid)
            ref = (a + b) / 2
        assert abs(Phi - float(ref)) <= 1e-12 * sc
        # residual at the package's Phi, for well-conditioned states (|f'| = O(1))
        slope = float((f(mp.mpf(Phi) * (1 + mp.mpf(10) ** -20) + mp.mpf(10) ** -30) - f(mp.mpf(Phi)))
                      / (mp.mpf(Phi) * mp.mpf(10) ** -20 + mp.mpf(10) ** -30))
        assert abs(float(f(mp.mpf(Phi)))) <= 1e-12 * sc * max(1.0, slope)


# ------------------------------------------------------------------------------------------
# closures (B) (4.54) and (C) (4.55)-(4.56)

def test_closure_B_454():
    """(B): tan psi = K (phi - phi_eq(p_s^hydro)), phi_eq = phi_ref + lambda ln(p/p_ref)."""
    P = params(closure="B", K=1.3)
    for phi, h, v, A, dq, _ in random_states(17, 50):
        Phi, tp = closure_state(phi, h, v, A, dq, P)[:2]
        hyd = 0.5 * 1500.0 * phi * G_N * h
        phieq = min(max(0.58 + 0.02 * math.log(hyd / 1000.0), 0.0), 1.0)
        assert tp == pytest.approx(1.3 * (phi - phieq), rel=1e-12, abs=1e-14)
        assert Phi == pytest.approx(abs(v) / h * tp, rel=1e-14, abs=1e-300)


@pytest.mark.parametrize("pm", ["I", "II"])
def test_closure_C_456_as_printed(pm):
    """(4.56) as printed (docs/model.md §3.3), with explicit div((1-phi)(u-v)) and (u-v).grad b:
    (1 + beta K_p gd h^2/(3(1-phi)^2)) Phi = K_p gd [p_eq - (rho_s-rho_f) phi g cos h / 2
        - beta/(1-phi) (h^2/(3(1-phi)) divq - (h/2)(u-v) b_x)]   (last line Model II only);
    1e-12 relative. Also tan psi = K_p (p_eq_c - p_s) = Phi/gd, i.e. (4.55)."""
    P = params(closure="C", pressure_model=pm, K_p=10 ** -2.5)
    rng = np.random.default_rng(19)
    for _ in range(50):
        phi, h, v = rng.uniform(0.1, 0.9), 10 ** rng.uniform(-2, 0), rng.uniform(-3, 3)
        u, bx, dq = v + rng.normal(0, 0.01), rng.normal(0, 0.2), rng.normal(0, 1)
        A = (1 - phi) * (u - v) * bx
        Phi, tp, _, _, ps, _ = closure_state(phi, h, v, A, dq, P)
        gd, beta, peq = abs(v) / h, kc(phi), 1000.0 * math.exp((phi - 0.58) / 0.02)
        rhs = peq - 0.5 * 1500.0 * phi * G_N * h
        if pm == "II":
            rhs -= beta / (1 - phi) * (h * h / (3 * (1 - phi)) * dq - 0.5 * h * (u - v) * bx)
        ref = P.K_p * gd * rhs / (1 + beta * P.K_p * gd * h * h / (3 * (1 - phi) ** 2))
        assert Phi == pytest.approx(ref, rel=1e-12, abs=1e-15 * P.K_p * gd * abs(peq))
        assert tp == pytest.approx(P.K_p * (peq - ps), rel=1e-10, abs=1e-12 * P.K_p * peq)


# ------------------------------------------------------------------------------------------
# limits

@pytest.mark.parametrize("closure", ["A52", "A53", "B", "C"])
def test_limit_no_dilatancy(closure):
    """K -> 0 ((A), (B)) or K_p -> 0 ((C)): Phi -> 0 and tan delta_eff -> tan delta
    (exactly at 0; linearly, |Phi| <= 1e-6 * gd scale at K = 1e-8)."""
    for kval in (0.0, 1e-8):
        P = params(closure=closure, K=kval, K_p=kval * 1e-3)
        for phi, h, v, A, dq, _ in random_states(23, 30):
            Phi, tp = closure_state(phi, h, v, A, dq, P)[:2]
            if kval == 0.0:
                assert Phi == 0.0 and tan_delta_eff(tp, P) == P.tan_delta
            else:   # tan psi = O(K): |K (phi - phi_eq)| <= K, |K_p (p_eq - p_s)| <= K_p (p_eq + |p_s|)
                ps = closure_state(phi, h, v, A, dq, P)[4]
                bound = kval if closure != "C" else P.K_p * (p_eq_c(phi, P) + abs(ps))
                assert abs(tp) <= 1.0001 * bound and abs(Phi) <= 1.0001 * bound * abs(v) / h


def test_limit_beta_zero():
    """beta -> 0: p^e -> 0 (exactly 0 at beta = 0; proportional to beta for small beta)."""
    for phi, h, v, A, dq, _ in random_states(29, 30):
        r0 = closure_state(phi, h, v, A, dq, params(closure="C", drag_law="constant",
                                                    beta_const=0.0))
        assert r0[2] == 0.0 and r0[3] == 0.0
        r1 = closure_state(phi, h, v, A, dq, params(closure="C", drag_law="constant",
                                                    beta_const=1e-6))
        assert abs(r1[2]) <= 1e-6 / (1 - phi) ** 2 * h * (abs(A) + h * (abs(r1[0]) + abs(dq)))


@pytest.mark.parametrize("closure", ["A52", "A53", "B", "C"])
def test_limit_dry_models_coincide(closure):
    """rho_f = 0 (limit 4): beta = 0, p^e = 0 exactly, and Models (I) and (II) return identical
    closure states and dissipation (bitwise), whatever the gradients."""
    PI = params(closure=closure, pressure_model="I", rho_f=0.0)
    PII = params(closure=closure, pressure_model="II", rho_f=0.0)
    for phi, h, v, A, dq, rng in random_states(31, 30):
        a = closure_state(phi, h, v, A, dq, PI)
        b = closure_state(phi, h, v, A, dq, PII)
        assert a == b and a[2] == 0.0 and a[3] == 0.0
        assert a[4] == pytest.approx(0.5 * 2500 * phi * G_N * h, rel=1e-14)   # p_s = p_s^hydro
        T = coulomb_threshold(a[1], a[5], PI)
        args = (phi, h, v, v, v, h * a[0], a[0], a[4], T, 0.0, A, dq)
        assert energy.dissipation(*args, PI) == energy.dissipation(*args, PII)


def test_energy_density_hand():
    """E at a state by hand (docs/model.md §8), closure (A) (no skeleton energy)."""
    P = params(closure="A52")
    phi, h, hf, v, u, uf, b, x = 0.5, 0.2, 0.3, 1.0, 2.0, -1.0, 0.1, 2.0
    m, n, eta = 0.1, 0.1, 0.6
    gs = 9.81 * math.sin(math.radians(20.0))
    ref = (0.5 * (2500 * m * v * v + 1000 * n * u * u + 1000 * hf * uf * uf)
           + 1500 * G_N * m * (b + h / 2) + 500 * G_N * (eta ** 2 - b ** 2)
           - (2500 * m + 1000 * n + 1000 * hf) * gs * x)
    assert energy.energy_density(phi, h, hf, v, u, uf, b, x, P) == pytest.approx(ref, rel=1e-14)
    Q = params(closure="C")
    assert energy.energy_density(phi, h, hf, v, u, uf, b, x, Q) == pytest.approx(
        ref + m * skeleton_energy(phi, Q), rel=1e-14)
