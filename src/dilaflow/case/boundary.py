"""The [boundary] table of a case file: the values of an inflow side and of an outflow side
with a prescribed depth, constant or a hydrograph (docs/case-format.md, "Boundary values").
validate_boundary checks it; side_entries turns it into the solvers' bc entries.
"""
from __future__ import annotations

from dilaflow.case import schema as S
from dilaflow.case.fields1d import check_phi
from dilaflow.case.keys import as_table, check_increasing, check_no_unknown, take_table
from dilaflow.errors import CaseError
from dilaflow.numerics.ghosts import BC_CODES, BC_INFLOW, BC_OUTFLOW
from dilaflow.solvers.record1d import SIDE_VALUES as VALUES


def validate_boundary(raw, dom: dict, sides: tuple, ctx: dict) -> dict:
    """The resolved [boundary] table ({side: {values, "hydrograph": {...}}}) of a domain
    whose sides are ``sides`` (left, right[, bottom, top]); CaseError on one line naming
    the key, the value and what is allowed."""
    table = as_table("boundary", raw if raw is not None else {})
    check_no_unknown("boundary", table, sides)
    out = {}
    for side in sides:
        kind = dom[f"bc_{side}"]
        if side not in table:
            if BC_CODES[kind] == BC_INFLOW:
                raise CaseError(f"domain.bc_{side}", f'"inflow" needs the table '
                                f"[boundary.{side}] (q_f, or q_m with phi)", kind)
            continue
        if BC_CODES[kind] not in (BC_INFLOW, BC_OUTFLOW):
            raise CaseError(f"boundary.{side}", f'only used with domain.bc_{side} = '
                            f'"inflow" or "outflow" (here {kind!r})')
        out[side] = validate_side(side, kind, table[side], ctx)
    return out


def validate_side(side: str, kind: str, raw, ctx: dict) -> dict:
    prefix = f"boundary.{side}"
    values = take_table(prefix, as_table(prefix, raw), S.BOUNDARY_SIDE, ctx,
                        children=("hydrograph",))
    if "hydrograph" in raw:
        hp = f"{prefix}.hydrograph"
        hyd = take_table(hp, as_table(hp, raw["hydrograph"]), S.HYDROGRAPH, ctx)
        t = hyd["t"]
        check_increasing(f"{hp}.t", t)
        for name in VALUES:
            if name not in hyd:
                continue
            if name in values:
                raise CaseError(f"{hp}.{name}", f"given twice: also as {prefix}.{name} "
                                "(give a number or a column, not both)", hyd[name])
            if len(hyd[name]) != len(t):
                raise CaseError(f"{hp}.{name}", f"has {len(hyd[name])} values, {hp}.t "
                                f"has {len(t)}", hyd[name])
        if len(hyd) == 1:
            raise CaseError(f"{hp}", "needs a column besides t (one of "
                            + ", ".join(VALUES) + ")")
        values["hydrograph"] = hyd
    given = set(values) | set(values.get("hydrograph", {}))
    key = lambda name: (f"{prefix}.hydrograph.{name}" if name in values.get("hydrograph", {})
                        else f"{prefix}.{name}")
    value = lambda name: values[name] if name in values else values["hydrograph"][name]
    inflow, outflow = BC_CODES[kind] == BC_INFLOW, BC_CODES[kind] == BC_OUTFLOW
    if inflow and not {"q_m", "q_f"} & given:
        raise CaseError(prefix, 'an "inflow" side needs q_f (fluid) and/or q_m (mixture, '
                        "with phi), m^2/s into the domain")
    if outflow:
        for name in ("q_m", "q_f"):
            if name in given:
                raise CaseError(key(name), 'only used on an "inflow" side (an "outflow" '
                                "side takes a prescribed depth h_m and/or h_f)", value(name))
        if not {"h_m", "h_f"} & given:
            raise CaseError(prefix, 'an "outflow" side with values needs h_f and/or h_m '
                            "(a prescribed depth, m)")
    for layer, q in (("h_m", "q_m"), ("h_f", "q_f")):
        if inflow and layer in given and q not in given:
            raise CaseError(key(layer), f"a prescribed inflow depth needs {q} on the side",
                            value(layer))
    mixture = [n for n in ("q_m", "h_m") if n in given]
    if mixture and "phi" not in given:
        raise CaseError(key(mixture[0]), "needs phi, the solid fraction of the mixture "
                        "at the side", value(mixture[0]))
    if "phi" in given:
        if not mixture:
            raise CaseError(key("phi"), "only used with q_m or h_m", value("phi"))
        check_phi(key("phi"), value("phi"), ctx["physics.limit"])
    if ctx.get("physics.rho_f") == 0:
        for name in ("q_f", "h_f"):
            if name in given:
                raise CaseError(key(name), "not used when physics.rho_f = 0 (no fluid "
                                "layer)", value(name))
    return values


def side_entries(dom: dict, boundary: dict, sides: tuple) -> tuple:
    """The solvers' bc entries: the type name, or for a side with values the dict
    {"type", values, "t"} (solvers/record1d.side_table)."""
    out = []
    for side in sides:
        values = dict(boundary.get(side, {}))
        hyd = values.pop("hydrograph", {})
        out.append({"type": dom[f"bc_{side}"], **values, **hyd} if side in boundary
                   else dom[f"bc_{side}"])
    return tuple(out)
