"""A :class:`Case` from a resolved case dict (:mod:`dilaflow.case.validate`): Params,
Numerics, the grid, the bed and the initial fields (:mod:`dilaflow.case.fields1d`,
:mod:`dilaflow.case.fields2d`)."""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from dilaflow.case.boundary import side_entries
from dilaflow.case.fields1d import bed_profile, centres, initial_fields
from dilaflow.case.fields2d import build_grid_2d
from dilaflow.case.schema import SIDES
from dilaflow.errors import CaseError, CaseWarning, show
from dilaflow.model.params import LIMITS, VELOCITY_MODELS, VELOCITY_SIMPLIFIED, Params, \
    make_params


@dataclass(frozen=True)
class Numerics:
    """The resolved [numerics] of a case; a key the case's dimension does not use is None
    (the defaults are the schema's, case/schema.py NUMERICS)."""
    t_end: float
    times: np.ndarray          # output times (s), increasing, within [0, t_end]
    checkpoint_interval: float  # 0: no checkpoints (always 0 in 0D)
    cfl: float | None = None   # dimensions 1, 2
    order: int | None = None
    reconstruction: str | None = None  # muscl.RECONSTRUCTIONS
    source_passes: int | None = None   # coupled passes of the source step (shear_passes)
    splitting: str | None = None       # solvers/defaults.py SPLITTINGS_BOTH
    rtol: float | None = None  # dimension 0
    atol: float | None = None


@dataclass(frozen=True)
class Case:
    name: str
    dimension: int
    params: Params
    numerics: Numerics
    resolved: dict             # the resolved case, plain nested dict (TOML-ready)
    source: str                # the case file
    init: dict | None = None   # dimension 0: phi, h_m, h_f, v, u, u_f
    surface: str | None = None         # dimension 0: [initial] surface
    x: np.ndarray | None = None        # dimensions 1, 2: cell centres in x
    b: np.ndarray | None = None        # bed at cell centres: (nx,) in 1D, (ny, nx) in 2D
    fields: dict | None = None         # 1D: phi, h_m, h_f, v, u, u_f (nx,); 2D: the nine
                                       # solver2d fields phi, h_m, h_f, v_x, ..., u_f_y (ny, nx)
    bc: tuple = ()                     # 1D: (left, right); 2D: (left, right, bottom, top);
                                       # a side with values: a dict (case/boundary.py)
    y: np.ndarray | None = None        # dimension 2: cell centres in y
    crs_wkt: str | None = None         # dimension 2: CRS of a raster bed (WKT)
    output_path: str | None = None
    description: str = ""
    overrides: tuple = ()              # the --set overrides applied (recorded in history)


DRAG_KEYS = {"d": "d", "kc": "kc", "beta": "beta_const"}   # [physics.drag] key -> Params


def params_of(phys: dict, numerics: dict) -> Params:
    """Map the resolved [physics] table onto the flat Params record; the limit sets what
    its entry of ``model.params.LIMITS`` names (closure, K, rigid drag)."""
    p_eq, drag = phys["p_eq"], phys["drag"]
    values = dict(
        rho_s=phys["rho_s"], rho_f=phys["rho_f"], g=phys["g"], theta_deg=phys["theta_deg"],
        delta_deg=phys["delta_deg"], K=phys["K"], K_p=phys["K_p"], K_2=phys["K_2"],
        phi_stat=phys["phi_stat"], eta_f=phys.get("eta_f", 0.0), delta_c=phys["delta_c"],
        closure=phys["closure"], pressure_model=phys["pressure_model"],
        simplified=VELOCITY_MODELS[phys["velocity_model"]], peq_law=p_eq["law"],
        p_ref=p_eq["p_ref"], phi_ref=p_eq["phi_ref"],
        lam=p_eq.get("lambda", p_eq.get("exponent")), drag_law=drag["law"],
        k_visc=phys["bottom_viscous"], h_dry=numerics["h_dry"])
    # the keys of the other drag law are absent: make_params takes its DEFAULTS for them
    values.update({name: drag[key] for key, name in DRAG_KEYS.items() if key in drag})
    return make_params(**{**values, **LIMITS[phys["limit"]]})


def numerics_of(num: dict, output: dict) -> Numerics:
    if "output_times" in num:
        times = np.asarray(num["output_times"], dtype=float)
    else:
        times = np.linspace(0.0, num["t_end"], num["n_output"])
    used = {k: num[k] for k in ("cfl", "order", "reconstruction", "source_passes", "splitting",
                                "rtol", "atol") if k in num}
    return Numerics(t_end=num["t_end"], times=times,
                    checkpoint_interval=output.get("checkpoint_interval", 0.0), **used)


def build_case(resolved: dict, source: str = "<case>") -> Case:
    """A Case from a resolved dict (as returned by :func:`validate`)."""
    case, phys, output = resolved["case"], resolved["physics"], resolved.get("output", {})
    common = dict(name=case["name"], dimension=case["dimension"],
                  params=params_of(phys, resolved["numerics"]),
                  numerics=numerics_of(resolved["numerics"], output), resolved=resolved,
                  source=source, output_path=output.get("path"),
                  description=case.get("description", ""))
    simplified = VELOCITY_MODELS[phys["velocity_model"]] == VELOCITY_SIMPLIFIED
    if case["dimension"] == 0:
        init = {k: float(v) for k, v in resolved["initial"].items() if k != "surface"}
        if simplified:
            init["u_f"] = init["u"]
        return Case(init=init, surface=resolved["initial"]["surface"], **common)
    if case["dimension"] == 2:
        g = build_grid_2d(resolved, simplified)
        check_built(resolved, g.b, g.fields)
        bc = side_entries(resolved["domain"], resolved.get("boundary", {}), SIDES[2])
        return Case(x=g.x, y=g.y, b=g.b, fields=g.fields, bc=bc, crs_wkt=g.crs_wkt,
                    **common)
    dom = resolved["domain"]
    x = centres(dom["x_min"], dom["x_max"], dom["nx"])
    b = bed_profile(resolved["bed"], x)
    fields = initial_fields(resolved["initial"], x, b, simplified)
    check_built(resolved, b, fields)
    return Case(x=x, b=b, fields=fields, bc=side_entries(dom, resolved.get("boundary", {}),
                                                          SIDES[1]), **common)


BED_LIMIT = 1e5      # m: |b| beyond this loses the thickness (1e-8 m) in round-off


def case_notes(case: Case) -> list[str]:
    """Things a valid case does that may not be meant (the command line prints them)."""
    notes = []
    if case.dimension == 2 and case.resolved["bed"]["kind"] == "raster" and not case.crs_wkt:
        notes.append(f"bed.file = {show(case.resolved['bed']['file'])}: the raster has no "
                     "CRS; x and y are read as metres of a local frame and the output is "
                     "not georeferenced")
    return notes


def check_built(resolved: dict, b, fields: dict) -> None:
    """The built grid: a bed within +-BED_LIMIT, and some material to move (or a side with
    values: an inflow)."""
    bed = resolved.get("bed", {})
    worst = float(np.max(np.abs(b))) if np.all(np.isfinite(b)) else np.inf
    if worst > BED_LIMIT:
        key = "bed.offset" if bed.get("kind") == "raster" else "bed"
        raise CaseError(key, f"gives bed elevations up to {worst:.3g} m; the bed must lie "
                        f"within +-{BED_LIMIT:g} m (shift it with bed.offset)",
                        bed.get("offset", bed.get("kind")))
    h_dry = resolved["numerics"]["h_dry"]
    thickest = max(float(np.max(fields[name])) for name in ("h_m", "h_f") if name in fields)
    if thickest <= h_dry and not resolved.get("boundary"):      # no side lets any in
        warnings.warn(f"initial: every cell is dry (h_m and h_f <= numerics.h_dry = "
                      f"{h_dry:g} m): nothing will move; set a thickness, e.g. in an "
                      "[[initial.region]]", CaseWarning, stacklevel=3)

