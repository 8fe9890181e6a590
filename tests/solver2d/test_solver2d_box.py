"""Stage A on the box of the cells it can change (lines.active_box) equals stage A on
the whole array bit for bit: a granular column (Model II + closure C, fluid layer, held
cells in the stick test) collapsing in the middle of a larger grid over a bumpy bed, next
to a grain-free layer that flows outside the box."""
import functools

import numpy as np
import pytest

from dilaflow.solvers import solver2d, stepper2d
from dilaflow.numerics.sources import lines
from dilaflow.model.params import make_params

# constants these tests were sized with (where they differ from model.params.DEFAULTS)
SIZED = dict(phi_stat=0.6, delta_c=1e-4, p_ref=1000.0, d=2e-4)

pytestmark = pytest.mark.filterwarnings("ignore::dilaflow.solvers.solver1d.HyperbolicityWarning")

NAMES = ("phi", "h_m", "h_f", "v_x", "v_y", "u_x", "u_y", "u_f_x", "u_f_y")


def column(nx=48, ny=40):
    x = (np.arange(nx) + 0.5) * 2.4 / nx
    y = (np.arange(ny) + 0.5) * 2.0 / ny
    X, Y = np.meshgrid(x, y)
    r = np.hypot(X - 1.1, Y - 0.95)
    f = {k: np.zeros((ny, nx)) for k in NAMES}
    water = (X > 2.0) & (Y > 1.5)                      # grain-free mixture layer: it
    f.update(phi=np.where(water, 0.0, 0.58),           # moves, but stage A leaves it be
             h_m=np.where(r < 0.3, 0.12, np.where(water, 0.05, 0.0)),
             h_f=np.where(r < 0.35, 0.03, 0.0))
    b = 0.02 * np.sin(5.0 * X) * np.cos(4.0 * Y) - 0.05 * X
    return x, y, b, f


def solve():
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    return solver2d.solve(P, *column(), bc=("wall",) * 4, t_end=0.25,
                          times=[0.125, 0.25], order=2)


def switched_scratch(monkeypatch, switches=0):
    """The line scratch of every solve that follows gets these switches of the
    active-region machinery (lines.LineScratch.st); returns the list of scratches made."""
    made = []

    class Switched(lines.LineScratch):
        def __init__(self, NY, NX):
            super().__init__(NY, NX)
            self.st[lines.ST_SWITCHES] = switches
            made.append(self)
    monkeypatch.setattr(stepper2d, "LineScratch", Switched)
    return made


@pytest.fixture(scope="module")
def column_run():
    """solve() with the default machinery (boxes, reused windows, groups of lines.GY
    lines), run once for the tests below that compare it with a switched one: the dataset
    and the line scratch of the run (nothing mutates either)."""
    with pytest.MonkeyPatch.context() as mp:
        made = switched_scratch(mp)
        ds = solve()
    return ds, made[-1]


def test_box_equals_whole_array(monkeypatch, column_run):
    a, scratch = column_run
    assert scratch.st[lines.ST_STAGE_A_BOXES] >= 10    # the box path did run
    switched_scratch(monkeypatch, lines.WHOLE_STAGE_A_BOX)
    c = solve()
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05    # the column moves
    assert float(np.nanmax(np.abs(a["u_x"].values[:, -5:, -5:]))) > 0.05   # so does the water
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def centred_column(nx=56, ny=48, ly=2.4):
    """A granular column under a fluid layer beside a grain-free puddle, all well inside
    the grid (the occupied box stays off the ghosts); ly: the grid's height (m)."""
    x = (np.arange(nx) + 0.5) * 2.8 / nx
    y = (np.arange(ny) + 0.5) * ly / ny
    X, Y = np.meshgrid(x, y)
    r = np.hypot(X - 1.3, Y - 1.2)
    puddle = np.hypot(X - 1.75, Y - 1.2) < 0.12
    f = {k: np.zeros((ny, nx)) for k in NAMES}
    f.update(phi=np.where(puddle, 0.0, 0.58),
             h_m=np.where(r < 0.3, 0.12, np.where(puddle, 0.04, 0.0)),
             h_f=np.where(r < 0.33, 0.03, 0.0))
    b = 0.02 * np.sin(5.0 * X) * np.cos(4.0 * Y) - 0.05 * X
    return x, y, b, f


def test_source_box_and_output_diag_equal_whole_array_every_step(monkeypatch):
    """step.source_step2d on the occupied box, with the diag rows other than p_e_base
    only on the steps that land on an output time and no diag in an attempt that a
    release redoes, gives the outputs (fields, diag rows, time series, maxima maps) of
    the passes over the whole array with the full diag every attempt, bit for bit."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    flags, skipped = [], []
    step = stepper2d.source_step2d

    def spy_step(*a):
        flags.append(a[11] if len(a) > 11 else True)
        skipped.append(step(*a))
        return skipped[-1]
    made = switched_scratch(monkeypatch)
    monkeypatch.setattr(stepper2d, "source_step2d", spy_step)
    run = dict(bc=("wall",) * 4, t_end=0.3, times=[0.1, 0.2, 0.3], order=2)
    a = solver2d.solve(P, *centred_column(), **run)
    assert made[-1].st[lines.ST_SOURCE_BOXES] > 40     # the box path did run
    assert flags.count(False) > 10 and flags.count(True) >= 3
    assert skipped.count(True) >= 5                    # attempts redone without a diag
    switched_scratch(monkeypatch, lines.WHOLE_SOURCE_BOX)
    monkeypatch.setattr(stepper2d, "source_step2d",
                        lambda *a: step(*(a[:11] if len(a) > 11 else a), True))
    c = solver2d.solve(P, *centred_column(), **run)
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05    # the column moves
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def test_source_box_shrinking_leaves_the_empty_state_behind(monkeypatch):
    """A mass removed from the grid leaves the box two source steps later; a step that
    lands on an output time (all diag rows) then gives, outside the box, the empty
    state's diag exactly as the whole-array passes do (no stale rows of the mass)."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    x, y, b, f = centred_column(72, 48)
    X = np.meshgrid(x, y)[0]
    second = (X > 2.0) & (X < 2.5) & (np.meshgrid(x, y)[1] > 0.9) & \
        (np.meshgrid(x, y)[1] < 1.5)                   # a second mass, removed later
    f["h_m"] = np.where(second, 0.08, f["h_m"])
    f["phi"] = np.where(second, 0.55, f["phi"])
    f["v_x"] = np.where(second, 0.3, 0.0)
    f["u_x"] = np.where(second, 0.2, 0.0)

    def run(whole):
        grid, st, U, rest, diag = solver2d._setup(P, x, y, b, f, ("wall",) * 4, 2, 0.25,
                                                  "minmod")
        if whole:
            st.ls.st[lines.ST_SWITCHES] = lines.WHOLE_SOURCE_BOX
        boxes = []
        for k, full in enumerate((False, False, False, False, True)):
            if k == 1:                                 # remove the second mass
                ng = solver2d.NG
                U[:, ng:-ng, ng:-ng][:, second] = 0.0
            st.full_diag = full
            st.sources(U, 2e-3, diag, rest)
            boxes.append(st.ls.done)
        return U, rest, diag, boxes
    Ub, rb, db, boxes = run(False)
    Uw, rw, dw, _ = run(True)
    ng = solver2d.NG
    ncol = 72 + 2 * ng
    assert boxes[1][3] > boxes[3][3] and boxes[3] != (0, 48 + 2 * ng, 0, ncol)  # it shrank
    assert np.array_equal(Ub, Uw) and np.array_equal(rb, rw)
    assert np.array_equal(db, dw)


REDO_RUN = dict(bc=("wall",) * 4, t_end=0.3, times=[0.15, 0.3])


@functools.lru_cache(maxsize=None)
def redo_run(order):
    """solver2d.solve on centred_column with release redos as they are, run once per order
    for the redo tests below (nothing mutates the result): the dataset, the boxes that
    stepper2d.changed_box returned (with the shape of U) and, for each source step of a
    redo that may replay the dilatancy, (cells replayed, cells with grains)."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    boxes, seen = [], []
    changed, step = stepper2d.changed_box, stepper2d.source_step2d

    def spy_box(a, b, ng, w):
        boxes.append((changed(a, b, ng, w), a.shape))
        return boxes[-1][0]

    def spy_step(*a):
        U, memo = a[0], a[13]
        if memo is not None and memo[2] == 2:          # a redo: replay allowed
            seen.append((int(memo[3].sum()), int(np.count_nonzero(U[0]))))
        return step(*a)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(stepper2d, "changed_box", spy_box)
        mp.setattr(stepper2d, "source_step2d", spy_step)
        ds = solver2d.solve(P, *centred_column(), order=order, **REDO_RUN)
    return ds, boxes, seen


@pytest.mark.parametrize("order", [1, 2])
def test_redo_transport_near_the_released_cells_equals_whole_grid(monkeypatch, order):
    """A release redo runs the transport only around the released cells and takes the
    kept attempt's output elsewhere (stepper2d.Stepper2D.redo_box): the outputs equal those
    of redos that transport the whole grid, bit for bit."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    a, boxes, _ = redo_run(order)
    ng = solver2d.NG
    partial = [b for b, s in boxes if b != (ng, s[0] - ng, ng, s[1] - ng)]
    assert len(partial) >= 10                          # local redos did run
    monkeypatch.setattr(stepper2d.Stepper2D, "redo_box", lambda self, dt, rest: self.whole)
    c = solver2d.solve(P, *centred_column(), order=order, **REDO_RUN)
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05    # the column moves
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def test_redo_replays_the_dilatancy_of_unchanged_cells(monkeypatch):
    """In a release redo, stages.dilatancy_stage replays the kept attempt's result in
    the cells whose inputs the redo's transport left bit for bit as they were: the
    outputs equal those of redos that recompute every cell, bit for bit."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    a, _, seen = redo_run(2)
    assert len(seen) >= 10
    assert sum(g - 5 * c > 0 for c, g in seen) >= 10   # most grain cells unchanged
    step = stepper2d.source_step2d

    def recompute(*a):
        return step(*a[:13], a[13] if a[13] is None else (*a[13][:2], 1, a[13][3]))
    monkeypatch.setattr(stepper2d, "source_step2d", recompute)
    c = solver2d.solve(P, *centred_column(), order=2, **REDO_RUN)
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


def test_line_windows_reused_within_a_source_step_equal_fresh_ones(monkeypatch,
                                                                 column_run):
    """A line solve reuses the window of the line's first solve in its source step
    (lines._line_window): the set of cells it can change only shrinks within a step,
    and a wider window gives the same solve. Finding every window again (a new stamp for
    each sweep) gives the same run bit for bit, and the reuse did happen."""
    a, ls = column_run
    last = ls.st[0]                                    # windows carry their step's stamp
    assert np.count_nonzero(ls.win[..., 2] == last) >= 10
    made = switched_scratch(monkeypatch, lines.FRESH_WINDOWS)
    c = solve()
    assert made[-1].st[lines.ST_FRESH] < -100          # fresh stamps were taken
    assert np.all(made[-1].win[..., 2] < 0)
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05    # the column moves
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


@pytest.mark.parametrize("case", ["column", "periodic"])
def test_lines_taken_in_groups_equal_one_at_a_time(monkeypatch, case, column_run):
    """The line passes take GY adjacent lines together (line_solve.lines, _group):
    gathered together (_build) and their tridiagonal systems eliminated together
    (coupling.thomas_lockstep, systems of different sizes). Groups of 3 and of 8
    lines give the run of one line at a time bit for bit, on the collapsing column
    (walls; windows inside the lines, groups cut short at their ends) and on a case
    periodic in y (cyclic lines, solved alone, beside x-lines that are not)."""
    import solver2d_ref_cases as rc

    def run(gy):
        monkeypatch.setattr(lines, "GY", gy)
        if case == "column":
            ds = column_run[0] if gy == 8 else solve()     # 8: the default, lines.GY
            return {k: ds[k].values for k in ds.variables}
        return {"U": rc.run("full_mixed")[0]}
    assert lines.GY == 8
    one = run(1)
    for gy in (3, 8):
        other = run(gy)
        for k in one:
            assert np.array_equal(one[k], other[k], equal_nan=True), (gy, k)
    if case == "column":                                   # the column moves in y
        assert float(np.nanmax(np.abs(one["v_y"]))) > 0.05
    else:                                                  # grains moving in y (U row 6)
        assert float(np.abs(one["U"][6]).max()) > 1e-4


def two_masses():
    """centred_column beside a second mass, and the cells (x > 1.95 m) that the test
    empties to remove it."""
    x, y, b, f = centred_column(72, 48)
    X, Y = np.meshgrid(x, y)
    second = (X > 2.0) & (X < 2.4) & (Y > 0.9) & (Y < 1.5)
    f["h_m"] = np.where(second, 0.08, f["h_m"])
    f["phi"] = np.where(second, 0.55, f["phi"])
    return x, y, b, f, X > 1.95


def test_transport_primitives_and_clean_up_on_the_occupied_box_equal_whole_array():
    """A transport of the whole grid computes the cell primitives only around the
    occupied cells and those of the previous step (Stepper2D.wbox) and cleans up only
    there, and the clean-up after the source step runs on its box: 28 steps equal those
    with primitives and clean-ups on the whole array, bit for bit, also when a mass is
    removed from the grid between two steps (its stale primitives must be overwritten)."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    x, y, b, f, removed = two_masses()
    ng = solver2d.NG

    def run(whole):
        grid, st, U, rest, diag = solver2d._setup(P, x, y, b, f, ("wall",) * 4, 2, 0.25,
                                                  "minmod")
        full = (0, grid.NY, 0, grid.NX)
        if whole:
            transport = st.transport

            def whole_transport(U, dt, rest):
                st.pbox = full                       # wbox := the whole array
                transport(U, dt, rest)
            st.transport = whole_transport
            st.interior = lambda box: st.whole
            st.stage_boxes = lambda sbox: None       # stages on the whole interior
        tol = 1e-12 * float(np.max(U[:3].sum(axis=0)))
        boxes = []
        for k in range(28):
            if k == 12:
                U[:, ng:-ng, ng:-ng][:, removed] = 0.0
            st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
            boxes.append((st.wbox, st.sbox))
        return U, rest, diag, boxes
    Ub, rb, db, boxes = run(False)
    Uw, rw, dw, _ = run(True)
    full = (0, 48 + 2 * ng, 0, 72 + 2 * ng)
    partial = sum(w != full for w, s in boxes[1:])
    assert boxes[0][0] == full and partial >= 18    # partial boxes (measured 19 of 27: the
    # loose second mass nears the east wall at step 4, and the stages of steps 4-11 read
    # ghosts, so they run on the whole interior until it is removed)
    assert boxes[12][0] != boxes[12][1]             # the removed mass's cells: in wbox
    assert np.count_nonzero(Ub[0]) > 100            # the column is still there
    assert np.array_equal(Ub, Uw) and np.array_equal(rb, rw) and np.array_equal(db, dw)


def test_saved_state_on_the_box_an_attempt_changes_equals_whole_array(monkeypatch):
    """Stepper2D.save keeps a step's start state only on the box of the cells that an
    attempt can change (ubox), and the restarts before release redos and the restores
    before halved steps copy it back there: the outputs equal those of saves and
    restarts of the whole array, bit for bit."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    calls = {"restart": 0, "restore": 0}           # with a partial ubox
    restore, restart = stepper2d.Stepper2D.restore, stepper2d.Stepper2D.restart

    def partial(st):
        return st.ubox != (0, st.Ub.shape[1], 0, st.Ub.shape[2])

    def counted(name, f):
        def spy(self, U):
            calls[name] += partial(self)
            f(self, U)
        return spy
    monkeypatch.setattr(stepper2d.Stepper2D, "restore", counted("restore", restore))
    monkeypatch.setattr(stepper2d.Stepper2D, "restart", counted("restart", restart))
    run = dict(bc=("wall",) * 4, t_end=0.2, times=[0.1, 0.2], order=2, cfl=0.9)
    a = solver2d.solve(P, *centred_column(80, 64), **run)
    # a restart restores; the other restores come before halved steps
    assert calls["restart"] >= 10 and calls["restore"] > calls["restart"]

    def whole(self, U):
        self.ubox = (0, U.shape[1], 0, U.shape[2])
        np.copyto(self.Ub, U)
    monkeypatch.setattr(stepper2d.Stepper2D, "save", whole)
    c = solver2d.solve(P, *centred_column(80, 64), **run)
    assert float(np.nanmax(np.hypot(a["v_x"], a["v_y"]))) > 0.05    # the column moves
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name


@pytest.mark.parametrize("order", [1, 2])
def test_transport_on_the_occupied_box_equals_whole_interior(order):
    """A transport whose stages stay off the ghosts runs its last stage on the occupied
    box (sbox) and stage 1 on it widened by the stencil (Stepper2D.stage_boxes), and
    computes the primitives only there. 32 steps of a collapsing column beside a second
    mass in other rows, removed after 10 steps (the column's upper half after 16), with
    stages on the whole interior in the
    first 2 steps and from step 24 on (whose primitives must then overwrite the
    removed mass's stale rows: Stepper2D.pbox), equal the steps with every stage,
    primitive and clean-up on the whole interior, bit for bit."""
    P = make_params(closure="C", pressure_model="II", theta_deg=5.0, delta_deg=22.0, **SIZED)
    x, y, b, f = centred_column(96, 120, 3.6)
    X, Y = np.meshgrid(x, y)
    second = (np.abs(X - 1.3) < 0.1) & (Y > 2.7) & (Y < 2.85)
    f["h_m"] = np.where(second, 0.005, f["h_m"])      # a thin grain-free layer: never
    f["phi"] = np.where(second, 0.0, f["phi"])        # at rest, so no redo rewrites it
    ng = solver2d.NG

    def run(whole):
        grid, st, U, rest, diag = solver2d._setup(P, x, y, b, f, ("wall",) * 4, order,
                                                  0.25, "minmod")
        full, boxes, paths = (0, grid.NY, 0, grid.NX), st.stage_boxes, []
        k = 0

        def spy(sbox):
            paths.append(None if whole or k < 2 or k >= 24 else boxes(sbox))
            return paths[-1]
        st.stage_boxes = spy
        if whole:
            transport = st.transport

            def whole_transport(U, dt, rest):
                st.pbox = full                       # primitives on the whole array
                transport(U, dt, rest)
            st.transport = whole_transport
            st.interior = lambda box: st.whole
        tol = 1e-12 * float(np.max(U[:3].sum(axis=0)))
        for k in range(32):
            if k in (10, 16):                    # the second mass, then the upper half
                U[:, ng:-ng, ng:-ng][:, Y > (2.3 if k == 10 else 1.25)] = 0.0   # of the
                                                 # column: stale U1, W, EXT next to sbox
            st.step(U, st.next_dt(U, 0.25), diag, rest, tol)
        return U, rest, diag, paths
    Ub, rb, db, paths = run(False)
    Uw, rw, dw, _ = run(True)
    assert sum(p is not None for p in paths) >= 22      # the box path did run
    assert np.count_nonzero(Ub[0]) > 100 and np.count_nonzero(Ub[1][-30:]) == 0
    assert np.array_equal(Ub, Uw) and np.array_equal(rb, rw) and np.array_equal(db, dw)


def test_transport_box_path_with_mass_leaving_through_an_outflow_side(monkeypatch):
    """A column sliding out through an outflow side: the transport runs on the occupied
    box while the mass keeps off the ghosts, on the whole interior once it reaches them,
    and the outputs equal those of a transport on the whole interior at every step, bit
    for bit (also in the ghosts' outflow copies, which the box path never reads)."""
    P = make_params(closure="C", pressure_model="II", theta_deg=25.0, delta_deg=22.0, **SIZED)
    x, y, b, f = centred_column(96, 64)
    for k in ("v_x", "u_x"):
        f[k] = np.where(f["h_m"] > 0.0, 2.0, 0.0)
    f["u_f_x"] = np.where(f["h_f"] > 0.0, 2.0, 0.0)
    run = dict(bc=("outflow", "outflow", "wall", "wall"), t_end=0.45, times=[0.225, 0.45],
               order=2)                 # the box path to t ~ 0.05, mass leaves from t ~ 0.33
    paths = []
    boxes = stepper2d.Stepper2D.stage_boxes

    def spy(self, sbox):
        paths.append(boxes(self, sbox))
        return paths[-1]
    monkeypatch.setattr(stepper2d.Stepper2D, "stage_boxes", spy)
    a = solver2d.solve(P, x, y, b, f, **run)
    monkeypatch.setattr(stepper2d.Stepper2D, "stage_boxes", lambda self, sbox: None)
    c = solver2d.solve(P, x, y, b, f, **run)
    assert sum(p is not None for p in paths) >= 20           # the box path ran,
    assert sum(p is None for p in paths) >= 20               # and the whole one
    m = a["h_m"].values
    assert np.nansum(m[-1]) < 0.98 * np.nansum(m[0])         # mass has left the grid
    for name in a.variables:
        assert np.array_equal(a[name].values, c[name].values, equal_nan=True), name
