"""The HLL speed pair of the mixture rows (flux.mixture_speeds, docs/numerics.md §4): its
limits, its bounds, and that interface_flux diffuses the mixture rows with it and the upper
fluid's rows with the external pair."""
import math

import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.numerics.transport.flux import interface_flux, mixture_speeds

P = make_params(rho_s=2500.0, rho_f=1000.0, h_dry=1e-10)
G, R = P.g_n, P.rho_f / P.rho_s


def celerity(hm, hf, phi, s=None):
    lo, hi = mixture_speeds(hm, hf, hm if s is None else s, phi, 0.0, G, R)
    assert lo == -hi
    return hi


def test_limits_of_the_pair():
    """phi = 0 (limit 1, the mixture is fluid): the external celerity; phi = 1 (limit 2,
    two-layer): the grains' own sqrt((1 - r) g' h_m); unsaturated with saturated thickness
    s: sqrt(g' (h_m - r s^2/h_m)), continuous at s = h_m; dry limit r = 0: sqrt(g' h_m); no
    mixture: (0, 0)."""
    hm, hf = 0.01, 0.2
    assert celerity(hm, hf, 0.0) == pytest.approx(math.sqrt(G * (hm + hf)), rel=1e-15)
    assert celerity(hm, hf, 1.0) == pytest.approx(math.sqrt((1 - R) * G * hm), rel=1e-15)
    assert celerity(hm, 0.0, 0.6, s=0.0) == pytest.approx(math.sqrt(G * hm), rel=1e-15)
    assert celerity(hm, 0.0, 1.0, s=0.5 * hm) == pytest.approx(
        math.sqrt(G * (1 - 0.25 * R) * hm), rel=1e-15)
    assert celerity(hm, 0.0, 0.6, s=hm * (1 - 1e-9)) == pytest.approx(
        celerity(hm, 0.0, 0.6), rel=1e-8)
    assert mixture_speeds(hm, 0.0, hm, 0.6, 0.3, G, 0.0) == pytest.approx(
        (0.3 - math.sqrt(G * hm), 0.3 + math.sqrt(G * hm)), rel=1e-15)
    assert mixture_speeds(0.0, hf, 0.0, 0.6, 0.3, G, R) == (0.0, 0.0)
    # grains under fluid (phi = 0.6, w = 0.4 r / (0.6 + 0.4 r) = 0.21): between both
    w = 0.4 * R / (0.6 + 0.4 * R)
    cs, ce = math.sqrt((1 - R) * G * hm), math.sqrt(G * (hm + hf))
    assert celerity(hm, hf, 0.6) == pytest.approx(cs + w * (ce - cs), rel=1e-15)


@pytest.mark.parametrize("seed", range(3))
def test_pair_bounds_v_and_lies_inside_the_external_pair(seed):
    """v - c_e <= v - c_x <= v <= v + c_x <= v + c_e, c_x non-decreasing as phi falls."""
    rng = np.random.default_rng(seed)
    for _ in range(200):
        hm, hf, v = rng.uniform(1e-6, 1.0), rng.uniform(0.0, 1.0), rng.normal(0.0, 1.0)
        ce = math.sqrt(G * (hm + hf))
        c = [mixture_speeds(hm, hf, hm, phi, v, G, R)[1] - v for phi in (1.0, 0.6, 0.1, 0.0)]
        lo, hi = mixture_speeds(hm, hf, hm, 0.6, v, G, R)
        assert v - ce - 1e-15 <= lo <= v <= hi <= v + ce + 1e-15
        assert all(a <= b + 1e-15 for a, b in zip(c, c[1:]))


def face(phi, hm, hf):
    """interface_flux of a column at rest (h_m, h_f above, flat bed) beside a cell with the
    same fluid surface and no mixture: (F_m, F_n, F_hf)."""
    e = hm + hf
    f = interface_flux(0.0, hm, e, phi, 0.0, 0.0, 0.0, 0.0, 0.0, e, phi, 0.0, 0.0, 0.0,
                       False, False, True, P)
    return f[0], f[1], f[2]


@pytest.mark.parametrize("phi", [0.0, 0.55, 1.0])
def test_interface_diffuses_the_mixture_rows_at_their_pair(phi):
    """At rest beside an empty mixture cell under one fluid surface the mass fluxes are the
    HLL diffusion alone: F_m = c_x m / 2, F_n = c_x n / 2 with the mixture pair (with the
    external pair c_e they would be 2.7 times larger at phi = 0.55); the upper fluid's
    reconstructed states are equal, so its flux is 0."""
    hm, hf = 0.01, 0.2
    Fm, Fn, Fh = face(phi, hm, hf)
    c = celerity(hm, hf, phi)
    assert Fm == pytest.approx(0.5 * c * phi * hm, rel=1e-13, abs=1e-300)
    assert Fn == pytest.approx(0.5 * c * (1 - phi) * hm, rel=1e-13, abs=1e-300)
    assert Fh == 0.0          # both sides reconstruct to max(0, eta~ - zeta*) = h_f
    if phi == 0.55:      # c_x = 0.54 m/s against c_e = 1.44 m/s
        assert c < 0.4 * math.sqrt(G * (hm + hf))
