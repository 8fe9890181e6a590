"""Validation of the gridded tables of a 2D case: [domain], [bed], [initial] with its
``[[initial.region]]`` shapes and ``[[initial.raster]]`` fields, raster paths made absolute
(docs/case-format.md, "dimension = 2"); the rasters are read when the case is built."""
from __future__ import annotations

from pathlib import Path

from dilaflow.case import schema as S
from dilaflow.case.keys import array_of_tables, as_table, take_key, take_table
from dilaflow.case.fields1d import check_field_values
from dilaflow.errors import CaseError, show
from dilaflow.model.params import VELOCITY_MODELS, VELOCITY_SIMPLIFIED
from dilaflow.numerics.ghosts import BC_CODES, BC_PERIODIC


def default_theta(raw: dict) -> dict:
    """A raster bed is a DEM: the reference plane is horizontal (theta = 0) unless the
    case sets physics.theta_deg (docs/dem.md). Returns ``raw`` with that default filled."""
    bed, phys = raw.get("bed", {}), raw.get("physics")
    kind = take_key("bed.kind", as_table("bed", bed), "kind", S.BED_2D["kind"], {})
    if kind == "raster" and isinstance(phys, dict) and "theta_deg" not in phys:
        raw = {**raw, "physics": {**phys, "theta_deg": 0.0}}
    return raw


def validate_grid_2d(tables: dict, out: dict, ctx: dict, base_dir: Path) -> None:
    """Fill out["domain"], out["bed"], out["initial"] from the raw tables."""
    dom = out["domain"] = take_table("domain", tables["domain"], S.DOMAIN_2D, ctx)
    check_domain(dom, ("x", "y"))
    bed = out["bed"] = take_table("bed", tables["bed"], S.BED_2D, ctx)
    if bed["kind"] == "raster":
        bed["file"] = raster_path("bed.file", bed["file"], base_dir)
    out["initial"] = validate_initial_2d(tables["initial"], dom, ctx, base_dir)


def check_domain(dom: dict, axes: tuple) -> None:
    """On each axis of a 1D or 2D [domain]: max > min, and periodic on both sides or none."""
    check_bounds("domain", dom, axes)
    for a, b in (("bc_left", "bc_right"), ("bc_bottom", "bc_top"))[:len(axes)]:
        periodic = {s: BC_CODES[dom[s]] == BC_PERIODIC for s in (a, b)}
        if periodic[a] != periodic[b]:
            other = b if periodic[a] else a
            both = "sides" if len(axes) == 1 else f"domain.{a} and domain.{b}"
            raise CaseError(f"domain.{other}", f'"periodic" must be set on both {both}',
                            dom[other])


def raster_path(key: str, name: str, base_dir: Path) -> str:
    """The absolute path of a raster file (relative: from the case file's folder)."""
    path = Path(name).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        raise CaseError(key, f"no such raster file (relative paths are read from the case "
                        f"file's folder {base_dir}); a GeoTIFF or ESRI ASCII grid is "
                        "allowed", name)
    return str(path.resolve())


def validate_initial_2d(table: dict, dom: dict, ctx: dict, base_dir: Path) -> dict:
    init = take_table("initial", table, S.INITIAL_2D, ctx, children=("region", "raster"))
    check_field_values("initial", init, ctx)
    if not any(name in init for name in ("h_f", "eta", "water_table")):
        init["h_f"] = 0.0
    rasters = array_of_tables("initial.raster", table.get("raster", []))
    init["raster"] = [validate_raster(i, r, ctx, base_dir) for i, r in enumerate(rasters)]
    regions = array_of_tables("initial.region", table.get("region", []))
    init["region"] = [validate_region(i, r, dom, ctx) for i, r in enumerate(regions)]
    for name in ("raster", "region"):
        if not init[name]:
            del init[name]
    return init


def validate_raster(i: int, raw, ctx: dict, base_dir: Path) -> dict:
    prefix = f"initial.raster[{i}]"
    ras = take_table(prefix, as_table(prefix, raw), S.RASTER_FIELD, ctx)
    if ras["field"].startswith("u_f") and (VELOCITY_MODELS[ctx["physics.velocity_model"]]
                                            == VELOCITY_SIMPLIFIED):
        raise CaseError(f"{prefix}.field", 'only used with physics.velocity_model = "full" '
                        "(simplified: u_f = u)", ras["field"])
    if ras["field"] in ("h_f", "eta", "water_table") and ctx["physics.rho_f"] == 0:
        raise CaseError(f"{prefix}.field", "not allowed when physics.rho_f = 0 (dry: no "
                        "fluid layer)", ras["field"])
    ras["file"] = raster_path(f"{prefix}.file", ras["file"], base_dir)
    return ras


def validate_region(i: int, raw, dom: dict, ctx: dict) -> dict:
    prefix = f"initial.region[{i}]"
    table = as_table(prefix, raw)
    ctx[S.REGION_KEY] = take_key(f"{prefix}.shape", table, "shape", S.REGION_2D["shape"],
                                   ctx)
    reg = take_table(prefix, table, S.REGION_2D, ctx)
    check_region_geometry(prefix, reg, dom)
    check_field_values(prefix, reg, ctx)
    if not any(name in reg for name in S.FIELDS_2D):
        raise CaseError(prefix, "sets no field; give at least one of " +
                        ", ".join(S.FIELDS_2D))
    return reg


def check_region_geometry(prefix: str, reg: dict, dom: dict) -> None:
    """Ordered bounds, >= 3 polygon vertices, and the shape's anchor points in the domain."""
    shape = reg["shape"]
    if shape == "rectangle":
        check_bounds(prefix, reg, ("x", "y"), dom)
    elif shape == "polygon":
        if len(reg["x"]) < 3:
            raise CaseError(f"{prefix}.x", "a polygon needs at least 3 vertices", reg["x"])
        if len(reg["y"]) != len(reg["x"]):
            raise CaseError(f"{prefix}.y", f"has {len(reg['y'])} values, {prefix}.x has "
                            f"{len(reg['x'])}", reg["y"])
        for axis in ("x", "y"):
            check_inside(f"{prefix}.{axis}", reg[axis], dom, axis)
    else:
        check_inside(f"{prefix}.center_x", reg["center_x"], dom, "x")
        check_inside(f"{prefix}.center_y", reg["center_y"], dom, "y")


def check_bounds(prefix: str, table: dict, axes: tuple, dom: dict | None = None) -> None:
    """On each axis, ``table``'s {axis}_min < {axis}_max, and (given ``dom``) both inside it."""
    for axis in axes:
        lo, hi = f"{axis}_min", f"{axis}_max"
        if table[hi] <= table[lo]:
            raise CaseError(f"{prefix}.{hi}", f"must be > {prefix}.{lo} = {show(table[lo])}",
                            table[hi])
        for end in (lo, hi) if dom is not None else ():
            check_inside(f"{prefix}.{end}", table[end], dom, axis)


def check_inside(key: str, value, dom: dict, axis: str) -> None:
    lo, hi = dom[f"{axis}_min"], dom[f"{axis}_max"]
    values = value if isinstance(value, list) else [value]
    if not all(lo <= v <= hi for v in values):
        every = " (every entry)" if isinstance(value, list) else ""
        raise CaseError(key, f"must lie in the domain: domain.{axis}_min = {show(lo)} <= "
                        f"{axis} <= domain.{axis}_max = {show(hi)}{every}", value)
