"""Uniform layer (0D): the model without x-dependence is a system of ODEs in time.

State (docs/model.md §2-§5 with every x-derivative zero except d_x eta = s_eta):

    y = [h_m, v, u, u_f, W, D]

    m = phi h_m = const,  phi = m / h_m,  h_f = H - h_m  (H = h_m + h_f const)      mass, §2
    d_t h_m = h_m Phi = V,  d_t phi = -phi Phi (4.6),  d_t h_f = -V
    rho_s m d_t v  = m (rho_s g_t - rho_f g_n s_eta) - T sgn(v) - k v + beta h_m (u - v)   §5
    rho_f n d_t u  = rho_f V (u_I - u) + rho_f n g_f - beta h_m (u - v)
    rho_f h_f d_t u_f = -rho_f V (u_I - u_f) + rho_f h_f g_f,   g_f = g_t - g_n s_eta
    u_I = u_f if V > 0 else u (upwind)
    d_t W = driving power,  d_t D = R (model.energy.dissipation)

The 0D energy E_0D = kinetic + normal potential + skeleton energy - W satisfies
d_t E_0D = R exactly (docs/solver0d.md).  Sliding phases (v of fixed sign s) are
integrated with a stiff implicit solver (Radau) and stop at v = 0; stuck phases keep
v = 0 exactly, h_m and phi frozen (gamma_dot = 0 => Phi = 0), and stop when the force
on the grains exceeds the static threshold T(v = 0).
"""
from __future__ import annotations


import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

from dilaflow.jit import kernel
from dilaflow.model import closure_state, coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.energy import dissipation, energy_density

IH, IV, IU, IUF, IW, ID = range(6)      # state layout
_MAX_PHASES = 100_000


# ----------------------------------------------------------------------------- compiled RHS
@kernel
def _accel(m, h_m, h_f, v, u, u_f, V, fric, beta, fs, gf, P):
    """(d_t v, d_t u, d_t u_f) from the momentum equations (docs/model.md §5, full and simplified).

    fric: friction force on the grains (-T s - k v); fs: driving force on the grains
    per unit solid mass times m, i.e. m (rho_s g_t - rho_f g_n s_eta); gf: fluid driving.
    """
    rf = P.rho_f
    n = h_m - m
    hf = max(h_f, P.h_dry)
    if P.rigid_drag == 1:                       # limit 3: u = v
        if P.simplified == 1:
            a = (fs + fric + rf * (n + h_f) * gf) / (P.rho_s * m + rf * (n + h_f))
            return a, a, a
        uI = u_f if V > 0.0 else v
        a = (fs + fric + rf * n * gf + rf * V * (uI - v)) / (P.rho_s * m + rf * n)
        return a, a, gf - V * (uI - u_f) / hf
    drag = beta * h_m * (u - v) if beta > 0.0 else 0.0
    dv = (fs + fric + drag) / (P.rho_s * m)
    if P.simplified == 1:                       # (4.33)-(4.34): N u, no exchange
        du = gf - drag / (rf * (n + h_f)) if rf > 0.0 else gf
        return dv, du, du
    uI = u_f if V > 0.0 else u
    du = gf + V * (uI - u) / n - (drag / (rf * n) if rf > 0.0 else 0.0)
    duf = gf - V * (uI - u_f) / hf
    return dv, du, duf


@kernel
def _power_drive(m, h_m, h_f, v, u, u_f, fs, gf, P):
    """Power of the downslope driving forces (gravity along the slope + d_x eta)."""
    n = h_m - m
    if P.simplified == 1:
        return fs * v + P.rho_f * (n + h_f) * gf * u
    return fs * v + P.rho_f * gf * (n * u + h_f * u_f)


@kernel
def _rhs(y, s, stuck, c, P):
    """dy/dt; s = direction of sliding (+-1); stuck = 1: v = 0, Phi = 0, grains at rest.

    c = [m, H, fs, gf]."""
    m, H, fs, gf = c[0], c[1], c[2], c[3]
    h_m = y[IH]
    v = 0.0 if stuck == 1 else y[IV]
    u, u_f = y[IU], y[IUF]
    if P.rigid_drag == 1:
        u = v
        if P.simplified == 1:
            u_f = v
    elif P.simplified == 1:
        u_f = u
    phi = m / h_m
    h_f = H - h_m
    Phi, tan_psi, peb, pem, ps, psb = closure_state(phi, h_m, v, 0.0, 0.0, P)
    T = coulomb_threshold(tan_psi, psb, P)
    beta = drag_beta(phi, P)
    V = h_m * Phi
    fric = -s * T - P.k_visc * v
    dv, du, duf = _accel(m, h_m, h_f, v, u, u_f, V, fric, beta, fs, gf, P)
    # R with the work of the applied friction force (-s T v rather than -T |v|)
    R = dissipation(phi, h_m, v, u, u_f, V, Phi, ps, T, beta, 0.0, 0.0, P) \
        + T * abs(v) - s * T * v
    dy = np.empty(6)
    dy[IH] = V
    dy[IV] = dv
    dy[IU] = du
    dy[IUF] = duf
    dy[IW] = _power_drive(m, h_m, h_f, v, u, u_f, fs, gf, P)
    dy[ID] = R
    if stuck == 1:
        dy[IH] = 0.0
        dy[IV] = 0.0
        if P.rigid_drag == 1:
            dy[IU] = 0.0
            if P.simplified == 1:
                dy[IUF] = 0.0
    return dy


@kernel
def _jac(y, s, stuck, c, P):
    """Forward-difference Jacobian of _rhs; the columns of W and D are zero (no feedback)."""
    J = np.zeros((6, 6))
    f0 = _rhs(y, s, stuck, c, P)
    vs = max(abs(y[IV]), abs(y[IU]), abs(y[IUF]), 1e-8)
    for j in range(4):
        yj = y.copy()
        dj = 1.5e-8 * max(abs(y[j]), y[IH] if j == IH else vs)
        yj[j] += dj
        J[:, j] = (_rhs(yj, s, stuck, c, P) - f0) / dj
    return J


@kernel
def _stick_force(y, c, P):
    """Force on the grains at v = 0 without friction, and the static threshold T(v = 0)."""
    m, H, fs, gf = c[0], c[1], c[2], c[3]
    h_m = y[IH]
    phi = m / h_m
    n = h_m - m
    if P.rigid_drag == 1:                       # the locked pore fluid pushes the grains
        F = fs + P.rho_f * (n + (H - h_m) * P.simplified) * gf
    else:
        F = fs + drag_beta(phi, P) * h_m * y[IU]
    Phi, tan_psi, peb, pem, ps, psb = closure_state(phi, h_m, 0.0, 0.0, 0.0, P)
    return F, coulomb_threshold(tan_psi, psb, P)


# ----------------------------------------------------------------------------- phases
def _constants(P, init, surface):
    """c = [m, H, fs, gf] and the initial state (consistent with rigid/simplified)."""
    if surface not in ("horizontal", "parallel"):
        raise ValueError(f"surface={surface!r}: allowed 'horizontal' or 'parallel'")
    h_m, phi, h_f = float(init["h_m"]), float(init["phi"]), float(init["h_f"])
    v, u, u_f = float(init["v"]), float(init["u"]), float(init["u_f"])
    m, n = phi * h_m, (1.0 - phi) * h_m
    if surface == "horizontal":                 # d_x eta = tan(theta): g_t - g_n tan = 0
        fs, gf = (P.rho_s - P.rho_f) * P.g_t * m, 0.0
    else:                                       # d_x eta = 0: free fall along the slope
        fs, gf = P.rho_s * P.g_t * m, P.g_t
    if P.simplified:                            # one fluid velocity: momentum-weighted
        u = u_f = (n * u + h_f * u_f) / (n + h_f) if n + h_f > 0 else u
    if P.rigid_drag:
        rf = P.rho_f
        v = u = (P.rho_s * m * v + rf * n * u) / (P.rho_s * m + rf * n)
        if P.simplified:
            u_f = u
    y0 = np.array([h_m, v, u, u_f, 0.0, 0.0])
    return np.array([m, h_m + h_f, fs, gf]), y0


def _decide(y, c, P):
    """Phase starting from y: (stuck, s). Moving grains slide in their direction; grains at
    rest slide only if the force exceeds the static threshold (|tau| <= T at v = 0)."""
    if y[IV] != 0.0:
        return 0, float(np.sign(y[IV]))
    F, T0 = _stick_force(y, c, P)
    if abs(F) > T0:
        return 0, float(np.sign(F))
    return 1, 0.0


def _phase(y0, t0, t_end, stuck, s, c, P, rtol, atol, progress):
    """Integrate one phase up to its terminal event or t_end; returns the OdeSolution and end."""
    calls = [0]

    def f(t, y):
        calls[0] += 1
        if progress is not None and calls[0] % 500 == 0:
            progress(t)
        return _rhs(y, s, stuck, c, P)

    if stuck:
        def ev(t, y):
            F, T0 = _stick_force(y, c, P)
            return abs(F) - T0
        ev.direction = 1.0
    else:
        def ev(t, y):
            return s * y[IV]
        ev.direction = -1.0
    ev.terminal = True

    def dry(t, y):                              # the paper's model needs h_f > 0
        return c[1] - y[IH] - P.h_dry
    dry.terminal, dry.direction = True, -1.0
    sol = solve_ivp(f, (t0, t_end), y0, method="Radau", rtol=rtol, atol=atol,
                    jac=lambda t, y: _jac(y, s, stuck, c, P), dense_output=True,
                    events=[ev, dry])
    if sol.status < 0:
        raise RuntimeError(f"0D integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
    if sol.t_events[1].size:
        raise RuntimeError(f"0D: the upper fluid layer is exhausted (h_f -> 0) at t = "
                           f"{sol.t_events[1][0]:.6g} s; the model assumes h_f > 0")
    if sol.status == 1:
        return sol.sol, float(sol.t_events[0][0]), sol.y_events[0][0].copy()
    return sol.sol, float(sol.t[-1]), sol.y[:, -1].copy()


def _fill(Y, times, lo, hi, sol, y0, stuck, P):
    """Write the states at output times in [lo, hi] from a phase's dense output."""
    sel = (times >= lo) & (times <= hi)
    if not sel.any():
        return
    Y[:, sel] = sol(times[sel])
    if stuck:                                   # exact rest: v = 0, h_m (hence phi) frozen
        Y[IH, sel] = y0[IH]
        Y[IV, sel] = 0.0
        if P.rigid_drag:
            Y[IU, sel] = 0.0
            if P.simplified:
                Y[IUF, sel] = 0.0


def _integrate(P, c, y0, t_end, times, rtol, atol, progress):
    """All phases from 0 to t_end; returns the states at `times` and the stuck flag."""
    Y = np.empty((6, times.size))
    flag = np.zeros(times.size, dtype=np.int8)
    y, t = y0.copy(), 0.0
    for _ in range(_MAX_PHASES):
        stuck, s = _decide(y, c, P)
        sol, t1, y1 = _phase(y, t, t_end, stuck, s, c, P, rtol, atol, progress)
        _fill(Y, times, t, t1, sol, y, stuck, P)
        flag[(times >= t) & (times <= t1)] = stuck
        if progress is not None:
            progress(t1)
        if t1 >= t_end:
            return Y, flag
        if stuck:
            y1[IH], y1[IV] = y[IH], 0.0
        else:
            y1[IV] = 0.0                         # the event: v reached 0
        if P.rigid_drag:
            y1[IU] = y1[IV]
            if P.simplified:
                y1[IUF] = y1[IV]
        y, t = y1, t1
    raise RuntimeError(f"0D solver: more than {_MAX_PHASES} stick-slip phases")


# ----------------------------------------------------------------------------- diagnostics
@kernel
def _diagnostics(Y, c, P):
    """Per output time: phi, h_f, u, u_f (as used), Phi, p_e|b, p_s|b, tan delta_eff, E_0D, R."""
    m, H = c[0], c[1]
    nt = Y.shape[1]
    out = np.empty((10, nt))
    for k in range(nt):
        h_m, v, u, u_f = Y[IH, k], Y[IV, k], Y[IU, k], Y[IUF, k]
        if P.rigid_drag == 1:
            u = v
        if P.simplified == 1:
            u_f = u
        phi, h_f = m / h_m, H - h_m
        Phi, tan_psi, peb, pem, ps, psb = closure_state(phi, h_m, v, 0.0, 0.0, P)
        T = coulomb_threshold(tan_psi, psb, P)
        beta = drag_beta(phi, P)
        E = energy_density(phi, h_m, h_f, v, u, u_f, 0.0, 0.0, P) - Y[IW, k]
        R = dissipation(phi, h_m, v, u, u_f, h_m * Phi, Phi, ps, T, beta, 0.0, 0.0, P)
        out[:, k] = (phi, h_f, u, u_f, Phi, peb, psb, tan_delta_eff(tan_psi, P), E, R)
    return out


_META = {   # name: (units, long_name)
    "h_m": ("m", "mixture layer thickness"),
    "h_f": ("m", "upper fluid layer thickness"),
    "phi": ("1", "depth-averaged solid volume fraction"),
    "v": ("m s-1", "depth-averaged solid velocity"),
    "v_surface": ("m s-1", "surface velocity of the grains, 1.5 v (semi-parabolic profile)"),
    "u": ("m s-1", "pore fluid velocity in the mixture"),
    "u_f": ("m s-1", "upper fluid layer velocity"),
    "p_e_base": ("Pa", "excess pore pressure at the base"),
    "p_s_base": ("Pa", "solid pressure at the base"),
    "Phi": ("s-1", "dilatancy rate (4.51)"),
    "tan_delta_eff": ("1", "effective friction coefficient tan delta + tan psi (4.50)"),
    "energy": ("J m-2", "0D energy E_0D = kinetic + normal potential + skeleton - work_driving"),
    "dissipation": ("W m-2", "dissipation rate R (<= 0)"),
    "energy_dissipated": ("J m-2", "energy dissipated since t = 0, -int_0^t R dt (>= 0)"),
    "work_driving": ("J m-2", "work of the downslope driving forces since t = 0"),
    "solid_volume": ("m", "solid volume per unit bed area, phi h_m"),
    "fluid_volume": ("m", "fluid volume per unit bed area, (1 - phi) h_m + h_f"),
    "stuck": ("1", "1 while the grains are at rest (stuck phase), else 0"),
}


def _dataset(times, Y, flag, c, P, surface):
    """Assemble the output Dataset (architecture.md output names) with units/long_name."""
    phi, h_f, u, u_f, Phi, peb, psb, tde, E, R = _diagnostics(Y, c, P)
    data = {"h_m": Y[IH], "h_f": h_f, "phi": phi, "v": Y[IV], "v_surface": 1.5 * Y[IV],
            "u": u, "u_f": u_f, "p_e_base": peb, "p_s_base": psb, "Phi": Phi,
            "tan_delta_eff": tde, "energy": E, "dissipation": R,
            "energy_dissipated": -Y[ID], "work_driving": Y[IW],
            "solid_volume": np.full(times.size, c[0]),
            "fluid_volume": (1.0 - phi) * Y[IH] + h_f, "stuck": flag}
    ds = xr.Dataset({k: ("time", np.asarray(a)) for k, a in data.items()},
                    coords={"time": ("time", times, {"units": "s", "long_name": "time"})})
    for k, (un, ln) in _META.items():
        ds[k].attrs.update(units=un, long_name=ln)
    ds.attrs.update(solver="dilaflow.solvers.solver0d", dimension=0, surface=surface,
                    integrator="scipy Radau with stick-slip events")
    return ds


def solve(P, init, *, t_end, times, surface="horizontal", rtol=1e-8, atol=1e-12,
          progress=None) -> xr.Dataset:
    """Uniform-layer solution at `times` (s, increasing, within [0, t_end]).

    init: dict with phi, h_m, h_f, v, u, u_f (SI). surface: "horizontal" (ambient fluid at
    rest, d_x eta = tan theta) or "parallel" (infinite slope, d_x eta = 0).
    """
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or np.any(np.diff(times) < 0) \
            or times[0] < 0 or times[-1] > t_end:
        raise ValueError("times must be a non-empty increasing array within [0, t_end]")
    if not (0.0 < init["phi"] < 1.0 and init["h_m"] > 0.0 and init["h_f"] >= 0.0):
        raise ValueError(f"init needs 0 < phi < 1, h_m > 0, h_f >= 0; got {init}")
    c, y0 = _constants(P, init, surface)
    Y, flag = _integrate(P, c, y0, float(t_end), times, rtol, atol, progress)
    return _dataset(times, Y, flag, c, P, surface)
