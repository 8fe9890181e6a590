"""Uniform layer (0D): the model without x-dependence, a system of ODEs in time for
y = [h_m, v, u, u_f, W, D] (docs/solver0d.md: the ODEs, h_f of either sign, the stick-slip
phases and events, the energy budget d_t E_0D = R).
"""
from __future__ import annotations


import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

from dilaflow.jit import kernel
from dilaflow.model import coulomb_threshold, drag_beta, tan_delta_eff
from dilaflow.model.closures import closure_state_s
from dilaflow.model.energy import dissipation_s, energy_density
from dilaflow.model.pressure import saturated_thickness
from dilaflow.solvers.defaults import DEFAULT_ATOL_0D, DEFAULT_RTOL_0D
from dilaflow.solvers.record0d import build_dataset

IH, IV, IU, IUF, IW, ID = range(6)      # state layout
_MAX_PHASES = 100_000


# ----------------------------------------------------------------------------- compiled RHS
@kernel
def _layer(y, c):
    """(phi, h_f, s, n_a, fs) of the state: solid fraction, signed h_f, saturated thickness,
    pore fluid present, driving force on the grains (its buoyancy acts over s). A column
    whose pore fluid is round-off of n + h_f (<= 1e-12 h_m) is dry: s = n_a = 0 exactly,
    so the drag has no fluid to act on (else the Jacobian of a 1e-18 m pore fluid stalls
    the integrator)."""
    m, H = c[0], c[1]
    h_m = y[IH]
    phi = m / h_m
    h_f = H - h_m
    s = saturated_thickness(phi, h_m, h_f)
    n_a = h_m - m + min(h_f, 0.0)
    if n_a <= 1e-12 * h_m:          # no pore fluid but round-off: a dry column (s = 0)
        s, n_a = 0.0, 0.0
    return phi, h_f, s, n_a, c[2] + c[4] * phi * (h_m - s)


@kernel
def _accel(m, h_m, h_f, n_a, v, u, u_f, V, fric, beta, s, fs, gf, wet, P):
    """(d_t v, d_t u, d_t u_f) from the momentum equations (docs/model.md §5, §11.4).

    fric: friction force on the grains (-T s - k v); fs: driving force on the grains
    (m rho_s g_t - rho_f g_n phi s s_eta); gf: fluid driving; wet = 0: unsaturated side
    (u_f = u, one fluid n_a, no exchange: the full and simplified models coincide).
    """
    rf = P.rho_f
    n = h_m - m
    hf = max(h_f, P.h_dry)
    if wet == 0:
        if P.rigid_drag == 1:
            a = (fs + fric + rf * n_a * gf) / (P.rho_s * m + rf * n_a)
            return a, a, a
        drag = beta * s * (u - v) if beta > 0.0 else 0.0
        du = gf - drag / (rf * n_a) if rf > 0.0 and n_a > 0.0 else gf
        return (fs + fric + drag) / (P.rho_s * m), du, du
    if P.rigid_drag == 1:                       # limit 3: u = v
        if P.simplified == 1:
            a = (fs + fric + rf * (n + h_f) * gf) / (P.rho_s * m + rf * (n + h_f))
            return a, a, a
        uI = u_f if V > 0.0 else v
        a = (fs + fric + rf * n * gf + rf * V * (uI - v)) / (P.rho_s * m + rf * n)
        return a, a, gf - V * (uI - u_f) / hf
    drag = beta * s * (u - v) if beta > 0.0 else 0.0
    dv = (fs + fric + drag) / (P.rho_s * m)
    if P.simplified == 1:                       # (4.33)-(4.34): N u, no exchange
        du = gf - drag / (rf * (n + h_f)) if rf > 0.0 else gf
        return dv, du, du
    uI = u_f if V > 0.0 else u
    du = gf + V * (uI - u) / n - (drag / (rf * n) if rf > 0.0 else 0.0)
    duf = gf - V * (uI - u_f) / hf
    return dv, du, duf


@kernel
def _power_drive(m, h_m, h_f, n_a, v, u, u_f, fs, gf, wet, P):
    """Power of the downslope driving forces (gravity along the slope + d_x eta)."""
    n = h_m - m
    if wet == 0:
        return fs * v + P.rho_f * n_a * gf * u
    if P.simplified == 1:
        return fs * v + P.rho_f * (n + h_f) * gf * u
    return fs * v + P.rho_f * gf * (n * u + h_f * u_f)


@kernel
def _rhs(y, sd, stuck, wet, c, P):
    """dy/dt; sd = direction of sliding (+-1); stuck = 1: v = 0, Phi = 0, grains at rest;
    wet = 1: the h_f > 0 equations, 0: the unsaturated ones (u_f = u).

    c = [m, H, fs at s = h_m, gf, buoyancy factor of the unsaturated part]."""
    m, gf = c[0], c[3]
    h_m = y[IH]
    v = 0.0 if stuck == 1 else y[IV]
    u, u_f = y[IU], y[IUF]
    if P.rigid_drag == 1:
        u = v
        if P.simplified == 1 or wet == 0:
            u_f = v
    elif P.simplified == 1 or wet == 0:
        u_f = u
    phi, h_f, s, n_a, fs = _layer(y, c)
    Phi, tan_psi, peb, pem, ps, psb = closure_state_s(phi, h_m, s, v, 0.0, 0.0, P)
    T = coulomb_threshold(tan_psi, psb, P)
    beta = drag_beta(phi, P)
    V = h_m * Phi
    fric = -sd * T - P.k_visc * v
    dv, du, duf = _accel(m, h_m, h_f, n_a, v, u, u_f, V, fric, beta, s, fs, gf, wet, P)
    # R with the work of the applied friction force (-sd T v rather than -T |v|)
    R = dissipation_s(phi, h_m, s, v, u, u_f, V, Phi, ps, T, beta, 0.0, 0.0, P) \
        + T * abs(v) - sd * T * v
    dy = np.empty(6)
    dy[IH] = V
    dy[IV] = dv
    dy[IU] = du
    dy[IUF] = duf
    dy[IW] = _power_drive(m, h_m, h_f, n_a, v, u, u_f, fs, gf, wet, P)
    dy[ID] = R
    if stuck == 1:
        dy[IH] = 0.0
        dy[IV] = 0.0
        if P.rigid_drag == 1:
            dy[IU] = 0.0
            if P.simplified == 1 or wet == 0:
                dy[IUF] = 0.0
    return dy


@kernel
def _jac(y, sd, stuck, wet, c, P):
    """Forward-difference Jacobian of _rhs; the columns of W and D are zero (no feedback)."""
    J = np.zeros((6, 6))
    f0 = _rhs(y, sd, stuck, wet, c, P)
    vs = max(abs(y[IV]), abs(y[IU]), abs(y[IUF]), 1e-8)
    for j in range(4):
        yj = y.copy()
        dj = 1.5e-8 * max(abs(y[j]), y[IH] if j == IH else vs)
        yj[j] += dj
        J[:, j] = (_rhs(yj, sd, stuck, wet, c, P) - f0) / dj
    return J


@kernel
def _stick_force(y, c, P):
    """Force on the grains at v = 0 without friction, and the static threshold T(v = 0)."""
    h_m = y[IH]
    phi, h_f, s, n_a, fs = _layer(y, c)
    if P.rigid_drag == 1:                       # the locked pore fluid pushes the grains
        F = fs + P.rho_f * (n_a + max(h_f, 0.0) * P.simplified) * c[3]
    else:
        F = fs + drag_beta(phi, P) * s * y[IU]
    Phi, tan_psi, peb, pem, ps, psb = closure_state_s(phi, h_m, s, 0.0, 0.0, 0.0, P)
    return F, coulomb_threshold(tan_psi, psb, P)


@kernel
def _dilatancy_volume_rate(y, c, P):
    """V = h_m Phi of the moving state (d_t h_f = -V): the side h_f leaves 0 to."""
    h_m = y[IH]
    phi, h_f, s, n_a, fs = _layer(y, c)
    return h_m * closure_state_s(phi, h_m, s, y[IV], 0.0, 0.0, P)[0]


# ----------------------------------------------------------------------------- phases
def _constants(P, init, surface):
    """c = [m, H, fs, gf, kb] and the initial state (consistent with rigid/simplified).

    fs is the driving force on the grains of a saturated column; an unsaturated one gets
    fs + kb phi (h_m - s) (its buoyancy acts over s only)."""
    if surface not in ("horizontal", "parallel"):
        raise ValueError(f"surface={surface!r}: allowed 'horizontal' or 'parallel'")
    h_m, phi, h_f = float(init["h_m"]), float(init["phi"]), float(init["h_f"])
    v, u, u_f = float(init["v"]), float(init["u"]), float(init["u_f"])
    m, n = phi * h_m, (1.0 - phi) * h_m
    if surface == "horizontal":                 # d_x eta = tan(theta): g_t - g_n tan = 0
        fs, gf, kb = (P.rho_s - P.rho_f) * P.g_t * m, 0.0, P.rho_f * P.g_t
    else:                                       # d_x eta = 0: free fall along the slope
        fs, gf, kb = P.rho_s * P.g_t * m, P.g_t, 0.0
    if h_f <= 0.0:                              # unsaturated: the fluid moves with u
        n, u_f = n + h_f, u
    elif P.simplified:                          # one fluid velocity: momentum-weighted
        u = u_f = (n * u + h_f * u_f) / (n + h_f) if n + h_f > 0 else u
    if P.rigid_drag:
        rf = P.rho_f
        v = u = (P.rho_s * m * v + rf * n * u) / (P.rho_s * m + rf * n)
        if P.simplified or h_f <= 0.0:
            u_f = u
    y0 = np.array([h_m, v, u, u_f, 0.0, 0.0])
    return np.array([m, h_m + h_f, fs, gf, kb]), y0


def _decide(y, c, P):
    """Phase starting from y: (stuck, s). Moving grains slide in their direction; grains at
    rest slide only if the force exceeds the static threshold (|tau| <= T at v = 0)."""
    if y[IV] != 0.0:
        return 0, float(np.sign(y[IV]))
    F, T0 = _stick_force(y, c, P)
    if abs(F) > T0:
        return 0, float(np.sign(F))
    return 1, 0.0


def _side(y, c, stuck, P):
    """1 (wet: h_f > 0 equations) or 0 (unsaturated, u_f = u) for a phase starting at y.
    At h_f = 0 the side is the one the dilatancy moves h_f to (d_t h_f = -V)."""
    h_f = c[1] - y[IH]
    if h_f != 0.0:
        return int(h_f > 0.0)
    if stuck:
        return 0
    return int(_dilatancy_volume_rate(y, c, P) < 0.0)


def _phase(y0, t0, t_end, stuck, s, wet, c, P, rtol, atol, progress):
    """Integrate one phase up to its terminal event or t_end; returns the OdeSolution, its
    end time and state, and which event ended it (None, "stick", "table")."""
    calls = [0]

    def f(t, y):
        calls[0] += 1
        if progress is not None and calls[0] % 500 == 0:
            progress(t)
        return _rhs(y, s, stuck, wet, c, P)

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

    # h_f crosses 0: the other side's equations. The threshold is offset by a few ulps of H
    # onto the other side, so that a phase starting at h_f = 0 (or held there) never ends at
    # once; the equations are continuous at h_f = 0.
    eps = 64.0 * np.finfo(float).eps * c[1]

    def table(t, y):
        return c[1] - y[IH] + (eps if wet else -eps)
    table.terminal, table.direction = True, (-1.0 if wet else 1.0)
    sol = solve_ivp(f, (t0, t_end), y0, method="Radau", rtol=rtol, atol=atol,
                    jac=lambda t, y: _jac(y, s, stuck, wet, c, P), dense_output=True,
                    events=[ev, table])
    if sol.status < 0:
        raise RuntimeError(f"0D integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
    if sol.status == 1:
        k = 0 if sol.t_events[0].size else 1
        return (sol.sol, float(sol.t_events[k][0]), sol.y_events[k][0].copy(),
                ("stick", "table")[k])
    return sol.sol, float(sol.t[-1]), sol.y[:, -1].copy(), None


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
    released = False
    for _ in range(_MAX_PHASES):
        if released:                             # the force just reached the threshold
            stuck, s = 0, float(np.sign(_stick_force(y, c, P)[0]))
        else:
            stuck, s = _decide(y, c, P)
        wet = _side(y, c, stuck, P)
        if not wet or P.simplified:
            y[IUF] = y[IU]                      # one fluid velocity on this side
        sol, t1, y1, event = _phase(y, t, t_end, stuck, s, wet, c, P, rtol, atol, progress)
        _fill(Y, times, t, t1, sol, y, stuck, P)
        flag[(times >= t) & (times <= t1)] = stuck
        if progress is not None:
            progress(t1)
        if t1 >= t_end:
            return Y, flag
        released = stuck == 1 and event == "stick"
        if stuck:
            y1[IH], y1[IV] = y[IH], 0.0
        elif event == "stick":
            y1[IV] = 0.0                         # the event: v reached 0
        else:
            y1[IH] = c[1]                        # the event: h_f reached 0
        if P.rigid_drag:
            y1[IU] = y1[IV]
            if P.simplified:
                y1[IUF] = y1[IV]
        y, t = y1, t1
    raise RuntimeError(f"0D solver: more than {_MAX_PHASES} stick-slip phases")


# ----------------------------------------------------------------------------- diagnostics
@kernel
def _diagnostics(Y, c, P):
    """Per output time: phi, h_f, s, u, u_f (as used), Phi, p_e|b, p_s|b, tan delta_eff,
    E_0D, R."""
    nt = Y.shape[1]
    out = np.empty((11, nt))
    for k in range(nt):
        y = Y[:, k]
        h_m, v, u, u_f = y[IH], y[IV], y[IU], y[IUF]
        phi, h_f, s, n_a, fs = _layer(y, c)
        if P.rigid_drag == 1:
            u = v
        if P.simplified == 1 or h_f <= 0.0:
            u_f = u
        Phi, tan_psi, peb, pem, ps, psb = closure_state_s(phi, h_m, s, v, 0.0, 0.0, P)
        T = coulomb_threshold(tan_psi, psb, P)
        beta = drag_beta(phi, P)
        E = energy_density(phi, h_m, h_f, v, u, u_f, 0.0, 0.0, P) - Y[IW, k]
        R = dissipation_s(phi, h_m, s, v, u, u_f, h_m * Phi, Phi, ps, T, beta, 0.0, 0.0, P)
        out[:, k] = (phi, h_f, s, u, u_f, Phi, peb, psb, tan_delta_eff(tan_psi, P), E, R)
    return out


def _dataset(times, Y, flag, c, P, surface):
    """Assemble the output Dataset (docs/architecture.md, "Output names") with units and
    long_name."""
    phi, h_f, s, u, u_f, Phi, peb, psb, tde, E, R = _diagnostics(Y, c, P)
    data = {"h_m": Y[IH], "h_f": h_f, "s": s,
            "water_table": np.where(h_f < 0.0, s, Y[IH] + h_f), "phi": phi,
            "v": Y[IV], "v_surface": 1.5 * Y[IV],
            "u": u, "u_f": u_f, "p_e_base": peb, "p_s_base": psb, "Phi": Phi,
            "tan_delta_eff": tde, "energy": E, "dissipation": R,
            "energy_dissipated": -Y[ID], "work_driving": Y[IW],
            "solid_volume": np.full(times.size, c[0]),
            "fluid_volume": (1.0 - phi) * Y[IH] + h_f, "stuck": flag}
    return build_dataset(times, data, surface)


def solve(P, init, *, t_end, times, surface="horizontal", rtol=DEFAULT_RTOL_0D,
          atol=DEFAULT_ATOL_0D, progress=None) -> xr.Dataset:
    """Uniform-layer solution at `times` (s, increasing, within [0, t_end]).

    init: dict with phi, h_m, h_f, v, u, u_f (SI; h_f < 0: an unsaturated column, whose
    pore fluid moves with u and u_f is not read). surface: "horizontal" (ambient fluid at
    rest, d_x eta = tan theta) or "parallel" (infinite slope, d_x eta = 0).
    """
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0 or np.any(np.diff(times) < 0) \
            or times[0] < 0 or times[-1] > t_end:
        raise ValueError("times must be a non-empty increasing array within [0, t_end]")
    if not (0.0 < init["phi"] < 1.0 and init["h_m"] > 0.0
            and init["h_f"] >= -(1.0 - init["phi"]) * init["h_m"]):
        raise ValueError(f"init needs 0 < phi < 1, h_m > 0, h_f >= -(1 - phi) h_m; got {init}")
    c, y0 = _constants(P, init, surface)
    Y, flag = _integrate(P, c, y0, float(t_end), times, rtol, atol, progress)
    return _dataset(times, Y, flag, c, P, surface)
