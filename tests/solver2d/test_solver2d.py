"""Tests of solver2d (docs/numerics2d.md): y-invariant runs equal solver1d, x <-> y and
the 8 square symmetries, lake at rest with grains at rest, Thacker's planar oscillation
(phi = 0 limit, convergence), conservation, positivity on random states."""
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from dilaflow.solvers import solver1d, solver2d
from dilaflow.model.params import make_params

VEC = ("v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")
FULL = dict(closure="C", pressure_model="II", theta_deg=10.0, delta_deg=20.0)


def centres(n, L, x0=0.0):
    return x0 + (np.arange(n) + 0.5) * L / n


def fields2d(shape, **kw):
    f = {k: np.zeros(shape) for k in ("phi", "h_m", "h_f") + VEC}
    f.update({k: np.broadcast_to(np.asarray(v, float), shape).copy() for k, v in kw.items()})
    return f


def rel(a, b):
    return float(np.nanmax(np.abs(a - b)) / max(np.nanmax(np.abs(b)), 1e-300))


def dam_break_1d(nx):
    x = centres(nx, 2.0)
    f = dict(phi=np.full(nx, 0.58), h_m=np.where(x < 0.8, 0.2, 0.02),
             h_f=np.where(x < 0.8, 0.05, 0.01), v=np.zeros(nx), u=np.zeros(nx),
             u_f=np.zeros(nx))
    return x, 0.05 * np.sin(3.0 * x), f


# ------------------------------------------------------------ y-invariant == 1D
VARIANTS = {"II-C": {}, "I-C": dict(pressure_model="I"), "II-A52": dict(closure="A52"),
            "II-A53": dict(closure="A53"), "I-B": dict(closure="B", pressure_model="I"),
            "no-closure": dict(closure="none"), "simplified": dict(simplified=True),
            "bottom-viscous": dict(k_visc=0.5), "rigid-drag": dict(rigid_drag=True)}


def y_invariant_runs(P, phi=None, dry=False, tol=1e-12, nx=60, **keywords):
    """The dam break of test_y_invariant_equals_1d in solver1d and, tiled over 4 rows, in
    solver2d (phi: a uniform phi instead of 0.58; dry: h_f = 0; nx cells; keywords: of
    both solvers). Asserts the same step count and settings, every field within tol
    relative of 1D (exactly 0 where 1D's is 0), the y-velocities exactly 0, the series per
    unit width within tol; returns the 1D run."""
    ny = 4
    x, b, f1 = dam_break_1d(nx)
    if phi is not None:
        f1["phi"][:] = phi
    if dry:
        f1["h_f"][:] = 0.0
    y = centres(ny, ny * 1.25 * (x[1] - x[0]))
    times = [0.05, 0.1]
    tile = lambda a: np.tile(a, (ny, 1))                               # noqa: E731
    f2 = fields2d((ny, nx), phi=tile(f1["phi"]), h_m=tile(f1["h_m"]), h_f=tile(f1["h_f"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", solver1d.HyperbolicityWarning)
        d1 = solver1d.solve(P, x, b, f1, bc=("wall", "outflow"), t_end=0.1, times=times,
                            cfl=0.45, **keywords)
        d2 = solver2d.solve(P, x, y, tile(b), f2, bc=("wall", "outflow", "wall", "wall"),
                            t_end=0.1, times=times, cfl=0.45, **keywords)
    for name in ("n_steps", "reconstruction", "limiter", "splitting", "order"):
        assert d1.attrs[name] == d2.attrs[name], name
    for n1, n2 in (("h_m", "h_m"), ("h_f", "h_f"), ("phi", "phi"), ("v", "v_x"),
                   ("u", "u_x"), ("u_f", "u_f_x"), ("p_e_base", "p_e_base"),
                   ("p_s_base", "p_s_base"), ("Phi", "Phi")):
        want = d1[n1].values[:, None, :]
        if np.any(want):
            assert rel(d2[n2].values, want) <= tol, n1
        else:
            assert np.all(d2[n2].values == 0.0), n1
    for n in ("v_y", "u_y", "u_f_y"):
        assert np.all(d2[n].values == 0.0)
    area = y.size * (y[1] - y[0])
    for s in ("energy", "solid_volume", "fluid_volume", "dissipation"):
        assert rel(d2[s].values / area, d1[s].values) <= tol, s
    return d1


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_y_invariant_equals_1d(variant):
    """Dam break over a wavy bed on a 10 deg slope, in each model variant (Model I / II,
    closures A52, A53, B, C and none, the simplified two-velocity model, bottom viscous
    friction, rigid drag); dy > dx so the 2D time step is the 1D one. Tolerance 1e-12
    relative (observed: 0, bit-identical, in every variant)."""
    y_invariant_runs(make_params(**{**FULL, **VARIANTS[variant]}))


def test_y_invariant_thickness_reconstruction_equals_1d():
    """The same with reconstruction="thickness" (16 x 4 cells): solver2d's stepper runs
    the reconstruction that solver1d does (tolerance 1e-12 relative), which is not the
    surfaces one (h_m differs from the 1D surfaces run by more than 1e-4 m)."""
    P = make_params(**FULL)
    d1 = y_invariant_runs(P, nx=16, reconstruction="thickness")
    assert d1.attrs["reconstruction"] == "thickness"
    x, b, f = dam_break_1d(16)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", solver1d.HyperbolicityWarning)
        surfaces = solver1d.solve(P, x, b, f, bc=("wall", "outflow"), t_end=0.1,
                                  times=[0.05, 0.1], cfl=0.45)
    assert surfaces.attrs["reconstruction"] == "surfaces"
    assert float(np.max(np.abs(d1.h_m.values - surfaces.h_m.values))) > 1e-4


# ------------------------------------------------------------ symmetries
def collapse(n, P, swap=False, t_end=0.08):
    """Cylindrical collapse centred in a closed square over a radial bump."""
    x = centres(n, 1.0, -0.5)
    X, Y = np.meshgrid(x, x)
    r = np.hypot(X, Y)
    b = 0.02 * np.cos(4.0 * r)
    f = fields2d((n, n), phi=0.56, h_m=np.where(r < 0.2, 0.1, 0.0) + 0.005 * X,
                 h_f=np.where(r < 0.3, 0.03, 0.01))
    f["h_m"] = np.maximum(f["h_m"], 0.0)
    if swap:
        f = {k: v.T.copy() for k, v in f.items()}
        f["v_x"], f["v_y"] = f["v_y"], f["v_x"]
        b = b.T.copy()
    return solver2d.solve(P, x, x, b, f, bc=("wall",) * 4, t_end=t_end, times=[t_end])


def test_swap_x_y_agrees():
    """Data swapped x <-> y (an x-asymmetric mass on a 0 deg bed): the runs agree to
    round-off (tolerance 1e-11 relative)."""
    P = make_params(**{**FULL, "theta_deg": 0.0})
    a = collapse(24, P)
    b = collapse(24, P, swap=True)
    for n, m in (("h_m", "h_m"), ("h_f", "h_f"), ("phi", "phi"), ("p_e_base", "p_e_base")):
        assert rel(b[m].values[0].T, a[n].values[0]) <= 1e-11, n
    assert rel(b["v_y"].values[0].T, a["v_x"].values[0]) <= 1e-11
    assert rel(b["u_x"].values[0].T, a["u_y"].values[0]) <= 1e-11


def test_radial_collapse_eight_symmetries():
    """A radially symmetric collapse stays invariant under the 8 symmetries of the square
    (tolerance 1e-11 relative on h_m, h_f, phi; |v| likewise)."""
    P = make_params(**{**FULL, "theta_deg": 0.0})
    x = centres(24, 1.0, -0.5)
    X, Y = np.meshgrid(x, x)
    r = np.hypot(X, Y)
    f = fields2d((24, 24), phi=0.56, h_m=np.where(r < 0.2, 0.1, 0.0),
                 h_f=np.where(r < 0.3, 0.03, 0.01))
    d = solver2d.solve(P, x, x, 0.02 * np.cos(4.0 * r), f, bc=("wall",) * 4, t_end=0.08,
                       times=[0.08])
    sp = np.hypot(d["v_x"].values[0], d["v_y"].values[0])
    for name, a in (("h_m", d["h_m"].values[0]), ("h_f", d["h_f"].values[0]),
                    ("phi", d["phi"].values[0]), ("speed", sp)):
        for k in range(4):
            for img in (np.rot90(a, k), np.rot90(a, k).T):
                assert rel(img, a) <= 1e-11, (name, k)
    assert np.max(sp) > 1e-2                          # it did move


# ------------------------------------------------------------ well-balance
def _bumpy(n):
    x = centres(n, 1.0)
    X, Y = np.meshgrid(x, x)
    return x, X, Y, 0.03 * np.sin(6.0 * X) * np.cos(5.0 * Y)


def _still(d, hm, hf, vel_tol):
    assert d.attrs["n_steps"] > 5
    for k in VEC:
        assert np.max(np.abs(d[k].values)) <= vel_tol, k
    assert rel(d["h_m"].values[0], hm) <= 1e-12 if np.any(hm) else np.all(d["h_m"] == 0)
    assert rel(d["h_f"].values[0], hf) <= 1e-12 if np.any(hf) else np.all(d["h_f"] == 0)


def test_lake_at_rest_bumpy_bed():
    """Flat free surface over a bumpy b(x, y) with a dry island corner: still to 1e-12."""
    P = make_params(closure="C")
    x, X, Y, b = _bumpy(20)
    hf = np.maximum(0.02 - b, 0.0)
    d = solver2d.solve(P, x, x, b, fields2d((20, 20), h_f=hf), bc=("wall",) * 4, t_end=0.1,
                       times=[0.1])
    _still(d, np.zeros_like(hf), hf, 1e-12)


def test_lake_at_rest_in_the_mixture_layer_with_an_emerged_island():
    """The lake of test_lake_at_rest_bumpy_bed held in h_m as a grain-free mixture (phi = 0,
    the paper's limit 1) instead of h_f: its shores (x- and y-faces, the island corner)
    push nothing across an emerged face (flux.mixture_share), still to 1e-12."""
    P = make_params(closure="C")
    x, X, Y, b = _bumpy(20)
    h = np.maximum(0.02 - b, 0.0)
    assert np.any(h == 0.0) and np.any(h > 0.0)
    d = solver2d.solve(P, x, x, b, fields2d((20, 20), phi=0.0, h_m=h), bc=("wall",) * 4,
                       t_end=0.1, times=[0.1])
    _still(d, h, np.zeros_like(h), 1e-12)


def _mound(P, submerged):
    """Smooth mound of grains (below the delta = 35 deg threshold) on a bumpy 8 deg bed,
    optionally under a fluid at rest (horizontal surface), as tests/test_solver1d."""
    x, X, Y, b = _bumpy(20)
    r = np.hypot(X - 0.5, Y - 0.5)
    hm = np.where(r < 0.3, 0.03 * np.cos(r * np.pi / 0.6) ** 2, 0.0)
    hf = (0.2 + (X - 0.5) * np.tan(P.theta) - b - hm) if submerged else 0.0 * X
    f = fields2d((20, 20), phi=0.6, h_m=hm, h_f=hf)
    d = solver2d.solve(P, x, x, b, f, bc=("wall",) * 4, t_end=0.2, times=[0.2])
    return d, hm, hf


def test_dry_mass_at_rest_bumpy_slope():
    P = make_params(rho_f=0.0, theta_deg=8.0, delta_deg=35.0, closure="A52", K=0.0,
                    eta_f=0.0, h_dry=1e-10)
    _still(*_mound(P, False), 1e-12)


def test_submerged_mass_at_rest_bumpy_slope():
    """Closure C, Model II, fluid at rest over the mound (as solver1d): the grains stay held
    (v == 0 exactly), |u|, |u_f| <= 1e-12 m/s, |p_e_base| <= 1e-9 Pa, h_m, h_f still to
    1e-12 (a lagged cross force of stage A built from the drag-relaxed q of the input grain
    velocity in held cells makes the pore fluid creep at 1e-6 m/s and fails it)."""
    P = make_params(theta_deg=8.0, delta_deg=35.0, closure="C", h_dry=1e-10)
    d, hm, hf = _mound(P, True)
    _still(d, hm, hf, 1e-12)
    assert np.all(d["v_x"].values == 0.0) and np.all(d["v_y"].values == 0.0)
    assert np.max(np.abs(d["p_e_base"].values)) <= 1e-9


def test_lake_at_rest_over_a_dem_with_grains_at_rest(tmp_path):
    """The bed read from a GeoTIFF (dilaflow.io.dem.read_bed: cropped, bilinear onto a grid
    whose cells do not line up with the pixels): a 4.6 deg slope with a hill that stands
    out of the lake as a dry island and +-2 mm of random roughness per pixel; a lake at rest
    (flat surface) over it, and under the lake a mound of grains below its Coulomb
    threshold (closure C, Model II). Everything stays still to round-off (as
    test_submerged_mass_at_rest_bumpy_slope), the grains held (v == 0 exactly)."""
    rasterio = pytest.importorskip("rasterio")
    from rasterio.crs import CRS
    from rasterio.transform import from_origin

    from dilaflow.io import dem
    X0, Y0, res, nxr, nyr = 1000.0, 2000.0, 0.04, 40, 35      # pixels over 1.6 x 1.4 m
    xc = X0 + res * (np.arange(nxr) + 0.5)
    yc = Y0 + nyr * res - res * (np.arange(nyr) + 0.5)       # row 0 at the top
    XR, YR = np.meshgrid(xc - X0, yc - Y0)
    rough = np.random.default_rng(7).uniform(-0.002, 0.002, XR.shape)
    z = 0.08 * XR + 0.12 * np.exp(-((XR - 1.0) ** 2 + (YR - 0.8) ** 2) / 0.02) + rough
    path = tmp_path / "bed.tif"
    with rasterio.open(path, "w", driver="GTiff", width=nxr, height=nyr, count=1,
                       dtype="float64", crs=CRS.from_epsg(32632),
                       transform=from_origin(X0, Y0 + nyr * res, res, res)) as dst:
        dst.write(z, 1)
    x, y = X0 + 0.1 + 0.05 * (np.arange(24) + 0.5), Y0 + 0.1 + 0.05 * (np.arange(20) + 0.5)
    b = dem.read_bed(path, x, y).b
    X, Y = np.meshgrid(x - X0, y - Y0)
    r = np.hypot(X - 0.45, Y - 0.55)
    hm = np.where(r < 0.25, 0.03 * np.cos(r * np.pi / 0.5) ** 2, 0.0)
    eta = 0.15
    hf = np.maximum(eta - b - hm, 0.0)
    assert np.any(b > eta) and np.all(hf[hm > 0] > 0.0)     # a dry island; grains under
    P = make_params(theta_deg=0.0, delta_deg=35.0, closure="C", pressure_model="II",
                    h_dry=1e-10)
    d = solver2d.solve(P, x, y, b, fields2d(b.shape, phi=0.6, h_m=hm, h_f=hf),
                       bc=("wall",) * 4, t_end=0.2, times=[0.2])
    _still(d, hm, hf, 1e-12)
    assert np.all(d["v_x"].values == 0.0) and np.all(d["v_y"].values == 0.0)
    assert np.max(np.abs(d["p_e_base"].values)) <= 1e-9


# ------------------------------------------------------------ Thacker (phi = 0 limit)
def thacker(X, Y, t, g, a=1.0, h0=0.1, eta=0.5):
    """Planar oscillation in a paraboloid (Thacker 1981): bed z = -h0 (1 - r^2/a^2)."""
    om = np.sqrt(2.0 * g * h0) / a
    z = -h0 * (1.0 - (X ** 2 + Y ** 2) / a ** 2)
    surf = eta * h0 / a ** 2 * (2.0 * X * np.cos(om * t) + 2.0 * Y * np.sin(om * t) - eta)
    h = np.maximum(surf - z, 0.0)
    return z, h, -eta * om * np.sin(om * t), eta * om * np.cos(om * t), om


def thacker_error(n, P):
    x = centres(n, 4.0, -2.0)
    X, Y = np.meshgrid(x, x)
    z, h, u, v, om = thacker(X, Y, 0.0, P.g)
    f = fields2d((n, n), h_f=h, u_f_x=np.where(h > 0, u, 0.0), u_f_y=np.where(h > 0, v, 0.0))
    T = 2.0 * np.pi / om
    d = solver2d.solve(P, x, x, z, f, bc=("wall",) * 4, t_end=T / 4, times=[T / 4])
    _, he, _, _, _ = thacker(X, Y, T / 4, P.g)
    return float(np.mean(np.abs(d["h_f"].values[0] - he)) * 16.0)


def test_thacker_planar_converges():
    """phi = 0, h_m = 0: shallow water of the upper layer; L1 error of h at T/4 decreases
    under refinement (observed rate printed; asserted > 0.5)."""
    P = make_params(closure="none", K=0.0, delta_deg=0.0, h_dry=1e-10)
    e = [thacker_error(n, P) for n in (32, 64)]
    rate = np.log2(e[0] / e[1])
    print(f"Thacker L1 errors {e}, rate {rate:.2f}")
    assert e[1] < e[0] and rate > 0.5 and e[1] < 5e-3


# ------------------------------------------------------------ conservation
def test_conservation_closed_domain():
    """Walls on all sides, full model: solid volume and h_m + h_f volume to 1e-12 rel."""
    P = make_params(**{**FULL, "theta_deg": 5.0})
    d = collapse(20, P, t_end=0.1)
    x = centres(20, 1.0, -0.5)
    X, Y = np.meshgrid(x, x)
    r = np.hypot(X, Y)
    hm0 = np.maximum(np.where(r < 0.2, 0.1, 0.0) + 0.005 * X, 0.0)
    hf0 = np.where(r < 0.3, 0.03, 0.01)
    a = (x[1] - x[0]) ** 2
    m0, v0 = np.sum(0.56 * hm0) * a, np.sum(hm0 + hf0) * a
    m1 = float(d["solid_volume"].values[0])
    v1 = m1 + float(d["fluid_volume"].values[0])          # integral of h_m + h_f
    assert abs(m1 - m0) <= 1e-12 * m0
    assert abs(v1 - v0) <= 1e-12 * v0


# ------------------------------------------------------------ random states
RANDOM_STATE = (st.integers(0, 2 ** 31 - 1), st.sampled_from(["A52", "B", "C"]),
                st.sampled_from(["I", "II"]))


@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(*RANDOM_STATE)
def test_random_states_stay_admissible(seed, closure, model):
    """20 steps from random admissible states (8 x 8, random bed, dry spots): no NaN,
    m, n >= 0 and the pore fluid n + min(h_f, 0) >= 0, phi in (0, 1) where the mixture is
    wet (12 states; the slow twin below: 100)."""
    random_state_run(seed, closure, model)


@pytest.mark.slow
@settings(max_examples=100, deadline=None, suppress_health_check=list(HealthCheck))
@given(*RANDOM_STATE)
def test_random_states_stay_admissible_many(seed, closure, model):
    random_state_run(seed, closure, model)


def random_state_run(seed, closure, model):
    rng = np.random.default_rng(seed)
    P = make_params(closure=closure, pressure_model=model,
                    theta_deg=float(rng.uniform(0, 30)), delta_deg=float(rng.uniform(15, 35)))
    n = 8
    x = centres(n, 0.4)
    hm = rng.uniform(0, 0.1, (n, n)) * (rng.uniform(size=(n, n)) > 0.2)
    f = fields2d((n, n), phi=rng.uniform(0.4, 0.65, (n, n)), h_m=hm,
                 h_f=rng.uniform(0, 0.05, (n, n)) * (rng.uniform(size=(n, n)) > 0.2))
    for k in VEC:
        f[k] = rng.uniform(-0.5, 0.5, (n, n))
    b = rng.uniform(0, 0.02, (n, n))
    U, t = solver2d.run_steps(P, x, x, b, f, bc=("wall", "outflow", "periodic", "periodic"),
                              nsteps=20)
    assert np.all(np.isfinite(U)) and t > 0
    assert np.all(U[:2] >= 0.0) and np.all(U[1] + np.minimum(U[2], 0.0) >= 0.0)
    h = U[0] + U[1]
    wet = h > 1e-6
    phi = U[0][wet] / h[wet]
    assert np.all((phi > 0.0) & (phi < 1.0))


# ------------------------------------------------------------ benchmark setups (bench/)
def _bench_fields(n, full, wet):
    """bench/problem.py + bench/ours_run.py on n x n: a 1 m column of radius 20 m in a
    100 m closed square, dry (or 0.1 m wet) around; full: phi = 0.58 under 5 cm of fluid."""
    x = centres(n, 100.0)
    X, Y = np.meshgrid(x, x)
    h = np.where((X - 50.0) ** 2 + (Y - 50.0) ** 2 <= 400.0, 1.0, 0.1 if wet else 0.0)
    if full:
        f = fields2d((n, n), phi=0.58, h_m=h, h_f=np.where(h > 0, 0.05, 0.0))
    else:
        f = fields2d((n, n), phi=0.0, h_m=h)
    return x, f


@pytest.mark.parametrize("full, wet", [(True, False), (False, True)])
def test_bench_setups_run_and_conserve(full, wet):
    """The two benchmark runs that failed at 256^2 (full model over a dry bed: 'positivity
    lost after halving 8 times'; phi = 0 wet variant: a broadcast ValueError), on 32^2 for
    25 steps at order 2: they run, h >= 0, solid and fluid volumes kept to 1e-12 rel."""
    P = (make_params(theta_deg=0.0, delta_deg=25.0, pressure_model="II", closure="C") if full
         else make_params(theta_deg=0.0, pressure_model="II", closure="C"))
    x, f = _bench_fields(32, full, wet)
    U, t = solver2d.run_steps(P, x, x, np.zeros((32, 32)), f, bc=("wall",) * 4, nsteps=25,
                              order=2)
    assert t > 0.5 and np.all(U[:3] >= 0.0)
    m0 = f["phi"] * f["h_m"]
    for got, want in ((U[0].sum(), m0.sum()), (U[1].sum() + U[2].sum(),
                                               (f["h_m"] - m0 + f["h_f"]).sum())):
        assert abs(got - want) <= 1e-12 * want
    assert np.max(np.abs(U[3:])) > 1e-2                      # it did move
