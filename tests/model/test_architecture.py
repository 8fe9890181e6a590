"""The recipe of docs/architecture.md ("How to add a closure / a pressure model") holds for
the existing variants, and the variant names and defaults are written once.

- Every place in src/ that names closure (B) (its code CLOSURE_B or its name "B") or
  pressure model (I) (MODEL_I, "I") lies in a file and function that the recipe names,
  and every place the recipe names exists.
- The case schema's choices are the keys of the table in model/params.py, its defaults
  are the table's, and a case file with only the required keys gives the Params of
  make_params with those keys.
- No variant name (closure, pressure model, p_eq law, drag law, velocity model, limit,
  splitting, limiter, reconstruction, boundary type) is written as a string in src/
  outside the file of its table; validation/ picks variants through the tables too (its
  names are checked against them).
"""
import ast
import re
import shutil
from pathlib import Path

import pytest

from dilaflow.case import build, schema as S, validate
from dilaflow.model import params as MP
from dilaflow.numerics import ghosts, splitting
from dilaflow.numerics.transport import muscl

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src" / "dilaflow"
DOC = ROOT / "docs" / "architecture.md"
TABLE = "model/params.py"
CASE_USERS = ("validation/",)      # pick variants by name, as a case file does


def recipe_places(title: str) -> set:
    """(file, function) pairs named in the recipe section ``### <title>``; (file, None)
    for a file named alone (its module-level tables)."""
    text = DOC.read_text()
    m = re.search(rf"^### {re.escape(title)}\n(.*?)(?=^##|\Z)", text, re.S | re.M)
    assert m, f"docs/architecture.md has no section '### {title}'"
    places = set()
    for ref in re.findall(r"`([\w/]+\.py)(?:::(\w+))?`", m.group(1)):
        places.add((ref[0], ref[1] or None))
    return places


def mentions(root: Path, code: str, name: str):
    """(file, top-level function or None, line) of every use of the code constant (a name
    or an attribute, imports aside) or of the name as a string in the .py files of root."""
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        tree = ast.parse(path.read_text())
        for top in tree.body:
            where = top.name if isinstance(top, (ast.FunctionDef, ast.ClassDef)) else None
            for node in ast.walk(top):
                hit = (isinstance(node, ast.Name) and node.id == code
                       or isinstance(node, ast.Attribute) and node.attr == code
                       or isinstance(node, ast.Constant) and node.value == name)
                if hit:
                    out.append((rel, where, node.lineno))
    return out


def strays(root: Path, title: str, code: str, name: str):
    allowed = recipe_places(title)
    return [(f, fn, line) for f, fn, line in mentions(root, code, name)
            if (f, fn) not in allowed and not f.startswith(CASE_USERS)]


VARIANTS = [("A closure", "CLOSURE_B", "B"), ("A pressure model", "MODEL_I", "I")]


@pytest.mark.parametrize("title,code,name", VARIANTS, ids=["closure B", "pressure model I"])
def test_variant_named_only_where_the_recipe_says(title, code, name):
    assert strays(SRC, title, code, name) == []
    found = {(f, fn) for f, fn, _ in mentions(SRC, code, name)}
    assert (TABLE, None) in found                     # the table defines it


@pytest.mark.parametrize("title", ["A closure", "A pressure model", "An unknown"])
def test_recipe_places_exist(title):
    places = recipe_places(title)
    assert places
    for f, fn in places:
        path = SRC / f
        assert path.is_file(), f
        if fn is not None:
            names = {n.name for n in ast.parse(path.read_text()).body
                     if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
            assert fn in names, f"{f}::{fn}"


def test_a_stray_mention_is_caught(tmp_path):
    """The check fails on a copy of src/ where a kernel of numerics/ names closure (B)."""
    root = tmp_path / "dilaflow"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__"))
    kernel = root / "numerics" / "sources" / "coupling.py"
    stray = "\n\ndef _stray(P):\n    return P.closure == CLOSURE_B\n"
    kernel.write_text(kernel.read_text() + stray)
    assert strays(root, "A closure", "CLOSURE_B", "B") == \
        [("numerics/sources/coupling.py", "_stray", len(kernel.read_text().splitlines()))]


def test_schema_choices_are_the_table():
    assert S.PHYSICS["closure"].choices == MP.CASE_CLOSURES
    assert set(MP.CASE_CLOSURES) == set(MP.CLOSURES) - {"none"}
    assert S.PHYSICS["pressure_model"].choices == tuple(MP.PRESSURE_MODELS)
    assert S.PHYSICS["velocity_model"].choices == tuple(MP.VELOCITY_MODELS)
    assert S.PHYSICS["limit"].choices == tuple(MP.LIMITS)
    assert S.P_EQ["law"].choices == tuple(MP.PEQ_LAWS)
    assert S.DRAG["law"].choices == tuple(MP.DRAG_LAWS)


SCHEMA_DEFAULTS = [  # (schema table, key, DEFAULTS key)
    (S.PHYSICS, "limit", "limit"), (S.PHYSICS, "g", "g"), (S.PHYSICS, "K", "K"),
    (S.PHYSICS, "K_p", "K_p"), (S.PHYSICS, "K_2", "K_2"), (S.PHYSICS, "phi_stat", "phi_stat"),
    (S.PHYSICS, "delta_c", "delta_c"), (S.PHYSICS, "bottom_viscous", "k_visc"),
    (S.PHYSICS, "pressure_model", "pressure_model"),
    (S.PHYSICS, "velocity_model", "velocity_model"), (S.P_EQ, "law", "peq_law"),
    (S.P_EQ, "p_ref", "p_ref"), (S.P_EQ, "phi_ref", "phi_ref"), (S.P_EQ, "lambda", "lam"),
    (S.P_EQ, "exponent", "exponent"), (S.DRAG, "law", "drag_law"), (S.DRAG, "d", "d"),
    (S.DRAG, "kc", "kc"), (S.NUMERICS, "h_dry", "h_dry")]


@pytest.mark.parametrize("table,key,dkey", SCHEMA_DEFAULTS, ids=[k for _, k, _ in SCHEMA_DEFAULTS])
def test_schema_defaults_are_the_table(table, key, dkey):
    assert table[key].default == MP.DEFAULTS[dkey]


@pytest.mark.parametrize("closure", MP.CASE_CLOSURES)
def test_case_file_and_make_params_run_the_same_physics(closure):
    """A case file that gives only the required keys builds the Params of make_params
    given those keys (every field, compared exactly)."""
    required = dict(rho_s=2600.0, rho_f=1050.0, eta_f=2e-3, theta_deg=12.0, delta_deg=27.0,
                    closure=closure)
    ctx = {"case.dimension": 1}
    phys = validate.validate_physics(dict(required), ctx)
    num = validate.validate_numerics({"t_end": 1.0}, ctx)
    assert build.params_of(phys, num) == MP.make_params(**required)


FAMILIES = {   # every table of variant names: the file that defines it, its names
    "model/params.py": (MP.CLOSURES, MP.PRESSURE_MODELS, MP.PEQ_LAWS, MP.DRAG_LAWS,
                        MP.VELOCITY_MODELS, MP.LIMITS),
    "numerics/splitting.py": (splitting.SPLITTINGS,),
    "numerics/transport/muscl.py": (muscl.LIMITERS, muscl.RECONSTRUCTIONS),
    "numerics/ghosts.py": (ghosts.BC_CODES,),
}
NAMES = {n for tables in FAMILIES.values() for table in tables for n in table}
WORDS = {"none", "full", "constant", "thickness"}   # also plain words: only where compared
KEPT = {("solvers/warm1d.py", "wall")}   # its owner's to change (the grid of compile_for)


def docstrings(tree) -> set:
    return {id(node.body[0].value) for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef))
            and node.body and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)}


def compared(tree) -> set:
    """The string constants that are an operand of a comparison (== x, in (x, y), ...)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            for side in (node.left, *node.comparators):
                items = side.elts if isinstance(side, (ast.Tuple, ast.List, ast.Set)) else [side]
                out.update(id(item) for item in items)
    return out


def name_literals(root: Path):
    """(file, line, name) of every string literal in the .py files of root that is a
    variant name, outside the files that define the tables, docstrings and the pieces of
    f-strings; a name that is also a plain word (WORDS) only where it is compared."""
    seen = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel in FAMILIES:
            continue
        tree = ast.parse(path.read_text())
        skip = docstrings(tree) | {id(v) for node in ast.walk(tree)
                                   if isinstance(node, ast.JoinedStr) for v in node.values}
        cmp = compared(tree)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and node.value in NAMES and id(node) not in skip
                    and (node.value not in WORDS or id(node) in cmp)
                    and (rel, node.value) not in KEPT):
                seen.append((rel, node.lineno, node.value))
    return seen


def test_variant_names_written_once():
    """No closure, pressure model, p_eq law, drag law, velocity model, limit, splitting,
    limiter, reconstruction or boundary type is written as a string outside its table."""
    assert name_literals(SRC) == []


def test_a_written_name_is_caught(tmp_path):
    """The check fails on a copy of src/ where a solver compares with a splitting's name."""
    root = tmp_path / "dilaflow"
    shutil.copytree(SRC, root, ignore=shutil.ignore_patterns("__pycache__"))
    solver = root / "solvers" / "solver1d.py"
    solver.write_text(solver.read_text() + '\n\ndef _stray(s):\n    return s == "lagged"\n')
    assert name_literals(root) == \
        [("solvers/solver1d.py", len(solver.read_text().splitlines()), "lagged")]


def test_validation_names_are_in_the_table():
    from dilaflow.validation import calibrate, constants
    table = dict(closure=MP.CLOSURES, pressure_model=MP.PRESSURE_MODELS,
                 velocity_model=MP.VELOCITY_MODELS)
    for key, names in constants.CHOICES.items():
        assert set(names) <= set(table[key]), key
    for key, name in calibrate.MODEL.items():
        assert name in table[key], key
