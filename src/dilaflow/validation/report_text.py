"""The text of report.md from the results of :func:`dilaflow.validation.runner.validate`."""
from __future__ import annotations

import math

from dilaflow.validation import data as D, pailha, rondon
from dilaflow.validation.report import fmt, md_table

# verdict thresholds (stated in the report)
DELAY_OK = (0.5, 2.0)       # delay ratio model/data
RUNOUT_OK = 25.0            # |runout error| %
PEAK_OK = 50.0              # |peak p_e error| %


def _sign(s: int) -> str:
    return {1: "+", -1: "-", 0: "0"}[int(s)]


def verdict(checks) -> str:
    """"ok", or "MISSED: " and the names of the failed checks (``(passed, name)`` pairs)."""
    missed = [name for passed, name in checks if not passed]
    return "MISSED: " + ", ".join(missed) if missed else "ok"


def pailha_verdict(r: dict) -> str:
    return verdict([
        (r["sign_model"] == r["sign_data"], "early sign of p_e"),
        (math.copysign(1, r["peak_p_model"]) == math.copysign(1, r["peak_p_data"]),
         "sign of peak p_e"),
        (DELAY_OK[0] <= r["delay_ratio"] <= DELAY_OK[1], "delay"),
        (abs(r["peak_p_err_pct"]) <= PEAK_OK, "peak p_e")])


def rondon_verdict(r: dict) -> str:
    want = 1 if r["kind"] == "loose" else -1
    return verdict([(want * r["early_p_mean"] > 0, "sign of early p_e"),
                    (abs(r["runout_err_pct"]) <= RUNOUT_OK, "runout"),
                    (abs(r["peak_p_err_pct"]) <= PEAK_OK, "peak p_e")])


def calibration_section(consts: dict) -> str:
    cal, c, m = consts["calibration"], consts["constants"], consts["model"]
    rows = [[k, c[k], "calibrated"] for k in ("delta_deg", "K", "K_2", "phi_stat", "b_visc")]
    rows.append(["kc", c["kc"], "fixed (Kozeny-Carman)"])
    txt = ["## Calibration (done once, not rerun by `validate`)", "",
           f"* calibrated on: **{cal.get('case')}**; nothing from Rondon et al.",
           f"* objective: {cal.get('objective')}; start {fmt(cal.get('objective_start'))}"
           f" -> **{fmt(cal.get('objective_value'))}** ({cal.get('evaluations')} evaluations,"
           f" {cal.get('method')})",
           f"* model: closure {m['closure']}, pressure model {m['pressure_model']}, "
           f"velocity model {m['velocity_model']}, drag Kozeny-Carman",
           "* predictions (constants held fixed): every other Pailha phi0, both Rondon columns",
           "* source: `src/dilaflow/validation/calibrated.toml`, produced by "
           "`python -m dilaflow.validation.calibrate`", "",
           md_table(["constant", "value", "status"], [[a, b, s] for a, b, s in rows], 5)]
    return "\n".join(txt)


def pailha_setup(s: dict) -> str:
    """The set-up sentence of the Pailha section, from data.PAILHA_SETUP."""
    return (f"Setup from the data README: d = {s['d'] * 1e6:g} um, rho_s = {s['rho_s']:g} "
            f"kg/m3, h_m = {s['h_m'] * 1e3:g} mm, rho_f = {s['rho_f']:g} kg/m3, eta_f = "
            f"{s['eta_f']:.4f} Pa s, theta = {s['theta_deg']:g} deg")


def rondon_setup(s: dict, cases: dict) -> str:
    """The set-up sentence of the Rondon section, from data.RONDON_SETUP, RONDON_CASES."""
    columns = "; ".join(f"{kind} H0 = {c['H0'] * 100:g} cm, phi0 = {c['phi0']:.2f}"
                        for kind, c in cases.items())
    return (f"Setup from the data README: d = {s['d'] * 1e6:g} um, rho_s = {s['rho_s']:g}, "
            f"rho_f = {s['rho_f']:g}, eta_f = {s['eta_f']:.4f} Pa s, column L0 = "
            f"{s['L0'] * 100:g} cm at the back wall; {columns}")


def pailha_section(rows: list[dict]) -> str:
    head = ["phi0", "role", "delay data (s)", "delay model (s)", "ratio m/d",
            "RMS v (mm/s)", "RMS v / max v", "peak p_e data (Pa)", "peak p_e model (Pa)",
            "err (Pa)", "err (%)", "early sign d/m", "RMS p_e (Pa)", "verdict"]
    body = [[r["phi0"], r["role"], r["delay_data"], r["delay_model"], r["delay_ratio"],
             r["rms_v"] * 1e3, r["rms_v"] / r["vmax_data"], r["peak_p_data"],
             r["peak_p_model"], r["peak_p_err"], r["peak_p_err_pct"],
             f"{_sign(r['sign_data'])} / {_sign(r['sign_model'])}", r["rms_p"],
             pailha_verdict(r)] for r in rows]
    figs = "\n".join(f"![phi0 = {r['phi0']:.3f}](figures/{r['figure']})" for r in rows)
    return "\n".join([
        "## Uniform underwater avalanche (Pailha, Nicolas & Pouliquen 2008), 0D", "",
        pailha_setup(D.PAILHA_SETUP) + ", fluid at rest (`surface=\"horizontal\"`), v = 0 at "
        "t = 0.",
        "Model surface velocity `v_surface = 1.5 v` (solver0d, semi-parabolic profile). "
        f"Delay: first time v_surface reaches {pailha.DELAY_FRAC:g} x its maximum over the "
        "velocity record's window (same rule for data and model). Early sign: sign of the "
        f"mean p_e_base over the first {pailha.EARLY_FRAC:g} of the record (model sampled at "
        "the data times). Peak: the extremum of largest magnitude.", "",
        md_table(head, body), "", "![delay](figures/pailha_delay.png)", "", figs, ""])


def rondon_section(rows: list[dict], note: str) -> str:
    out = ["## Granular column collapse in a viscous fluid (Rondon et al. 2011), 1D", ""]
    if note:
        out += [f"**FAILED / not run: {note}.**", ""]
    if not rows:
        return "\n".join(out)
    out += [
        rondon_setup(D.RONDON_SETUP, D.RONDON_CASES) + ". Choices: fluid free surface at "
        f"{rondon.ETA0:g} m, tank "
        f"length {rondon.X_MAX:g} m (walls), front = last x with h_m > {rondon.FRONT_H * 1e3:g}"
        f" mm, pressure read at x = {rondon.X_PROBE * 100:g} cm, pressure time origin as "
        "stored (undocumented). Runout = final front - L0 (data: last FRONT sample; model: "
        "last output time). The FRONT records run 1-4 cm ahead of the profile tips (README).",
        ""]
    head = ["case", "nx", "t_end (s)", "front RMS (cm)", "front at t_last: data / model (cm)",
            "err (cm)", "err (%)", "runout data (cm)", "runout model (cm)", "err (cm)",
            "err (%)", "peak p_e data (Pa)", "peak p_e model (Pa)", "err (Pa)", "err (%)",
            "early p_e mean, t<3 s (Pa)", "RMS p_e (Pa)", "verdict"]
    body = [[r["kind"], r["nx"], r["t_end"], r["front_rms"] * 100,
             f"{fmt(r['front_last_data'] * 100)} / {fmt(r['front_last_model'] * 100)}",
             r["front_last_err"] * 100, r["front_last_err_pct"], r["runout_data"] * 100,
             r["runout_model"] * 100, r["runout_err"] * 100, r["runout_err_pct"],
             r["peak_p_data"], r["peak_p_model"], r["peak_p_err"], r["peak_p_err_pct"],
             r["early_p_mean"], r["rms_p"], rondon_verdict(r)] for r in rows]
    out += [md_table(head, body), ""]
    out += ["The probe reads one point; the extremum of the model's p_e_base anywhere under the "
            "initial column (0 <= x < L0, any time) shows where the excess pressure is:", "",
            md_table(["case", "extremum (Pa)", "at x (cm)", "at t (s)",
                      f"extremum for t <= {rondon.EARLY_T:g} s (Pa)"],
                     [[r["kind"], r["peak_p_footprint"], r["x_peak_p_footprint"] * 100,
                       r["t_peak_p_footprint"], r["early_p_footprint"]] for r in rows]), ""]
    if len(rows) == 2:
        rl, rd = rows
        out += [f"Runout ratio loose/dense: data {fmt(rl['runout_data'] / rd['runout_data'])}, "
                f"model {fmt(rl['runout_model'] / rd['runout_model'])}.", ""]
    prow = [[r["kind"], t, v * 1e3] for r in rows for t, v in r["profile_rms"].items()]
    out += ["Free-surface profile RMS error (model h_m vs digitized surface, model 0 beyond "
            "its front):", "", md_table(["case", "t (s)", "RMS (mm)"], prow), ""]
    out += [f"![{r['kind']}](figures/{r['figure']})" for r in rows] + [""]
    return "\n".join(out)


def headline(res: dict) -> str:
    rows = []
    for r in res["pailha"]:
        rows.append([f"Pailha {r['phi0']:.3f} ({r['role']})",
                     f"delay ratio {fmt(r['delay_ratio'])}",
                     f"peak p_e {fmt(r['peak_p_model'])} vs {fmt(r['peak_p_data'])} Pa",
                     pailha_verdict(r)])
    for r in res["rondon"]:
        rows.append([f"Rondon {r['kind']} (prediction)",
                     f"runout {fmt(r['runout_model'] * 100)} vs {fmt(r['runout_data'] * 100)} cm"
                     f" ({fmt(r['runout_err_pct'])} %)",
                     f"peak p_e {fmt(r['peak_p_model'])} vs {fmt(r['peak_p_data'])} Pa",
                     rondon_verdict(r)])
    return "## Headline\n\n" + md_table(["case", "kinematics", "pressure", "verdict"], rows)


def report_markdown(res: dict) -> str:
    from dilaflow.validation.runner import environment
    mode = "--quick (coarse grids, shorter runs)" if res["quick"] else "full resolution"
    parts = ["# dilaflow validation against laboratory experiments", "",
             f"Produced by `dilaflow validate{' --quick' if res['quick'] else ''}` ({mode}); "
             f"{environment()}; {res['seconds']:.0f} s of computation. Data read from the "
             "laboratory data folder ($DILAFLOW_DATA, else shared/data beside the checkout; "
             "SedFoam digitization, see its README). Verdict thresholds: "
             f"delay ratio in [{DELAY_OK[0]:g}, {DELAY_OK[1]:g}], |runout err| <= "
             f"{RUNOUT_OK:g} %, |peak p_e err| <= {PEAK_OK:g} %, and the data's sign of p_e.",
             "", headline(res), "", calibration_section(res["consts"]), "",
             pailha_section(res["pailha"]), "",
             rondon_section(res["rondon"], res["rondon_note"])]
    return "\n".join(parts) + "\n"
