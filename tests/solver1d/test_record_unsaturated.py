"""The 1D and 2D outputs of a state with h_f of both signs (docs/model.md §11): s and
water_table equal the formulas of §11.1, h_f keeps its sign. Built with the record
functions from hand-made states U (no time step is taken)."""
import numpy as np
import pytest

from dilaflow.model.params import make_params
from dilaflow.model.pressure import saturated_thickness
from dilaflow.solvers import grid2d, record1d, record2d, solver1d

P = make_params(rho_s=2500.0, rho_f=1000.0, theta_deg=10.0)
PHI = np.array([0.6, 0.55, 0.5, 0.6, 0.58, 0.0, 0.0, 0.62])
H_M = np.array([0.1, 0.2, 0.05, 0.3, 0.1, 0.0, 0.0, 0.2])
# saturated with fluid above, saturated to the top, unsaturated, fully dry column,
# round-off short of dry, a lake without grains, a bare bed, just unsaturated
H_F = np.array([0.05, 0.0, -0.01, -0.4 * 0.3, -0.42 * 0.1 * (1 - 1e-12), 0.3, 0.0, -1e-9])


def formulas(phi, h_m, h_f, b):
    """§11.1 cell by cell with the model's pointwise rule (pressure.saturated_thickness)."""
    s = np.array([saturated_thickness(*c) for c in zip(phi.ravel(), h_m.ravel(),
                                                       h_f.ravel())]).reshape(h_m.shape)
    eta = np.where(h_f >= 0.0, b + h_m + h_f, b + s)
    return s, eta


def state_rows(phi, h_m, h_f, v):
    m = phi * h_m
    n = h_m - m
    return [m, n, h_f, m * v, n * v, h_f * v]


def test_saturation_fields_are_the_pointwise_rule():
    b = np.linspace(0.0, 0.7, H_M.size)
    s, eta = record1d.saturation_fields(H_M, H_F, PHI, b)
    s_ref, eta_ref = formulas(PHI, H_M, H_F, b)
    np.testing.assert_array_equal(s, s_ref)
    np.testing.assert_array_equal(eta, eta_ref)
    assert s[3] == 0.0 and eta[3] == b[3]               # the dry column: table at the bed
    assert eta[5] == b[5] + 0.3 and s[5] == 0.0         # a lake over a bare bed
    assert (eta[H_F < 0] < (b + H_M)[H_F < 0]).all()    # inside the grains


def output_1d():
    x = 0.1 * (np.arange(H_M.size) + 0.5)
    b = 0.05 * np.sin(x)
    grid = record1d.Grid(P, x, b, ("wall", "outflow"))
    U = np.zeros((6, grid.N))
    U[:, record1d.NG:-record1d.NG] = state_rows(PHI, H_M, H_F, 0.3)
    grid.fill(U)
    rec = record1d.new_record(U, np.zeros(grid.N, np.int8), np.zeros((6, grid.N)), 1,
                              grid.nx, np.inf)
    rec.update(tol=np.float64(0.0), h_thr=np.float64(1e-5))
    solver1d._Run(P, grid, None, rec, [0.0], 0.0, 0.45, None, None).record_output()
    return record1d.build_dataset(rec, grid, [0.0], {}), b


def test_1d_output_has_s_and_the_water_table():
    ds, b = output_1d()
    s_ref, eta_ref = formulas(ds.phi.values[0], H_M, H_F, b)
    np.testing.assert_array_equal(ds.h_f.values[0], H_F)            # the sign is kept
    np.testing.assert_array_equal(ds.s.values[0], s_ref)
    np.testing.assert_array_equal(ds.water_table.values[0], eta_ref)
    assert ds.s.dims == ds.water_table.dims == ("time", "x")
    for name in ("s", "water_table"):
        assert ds[name].attrs["units"] == "m" and ds[name].attrs["long_name"]
    assert "water table" in ds.water_table.attrs["long_name"]


def test_1d_checkpoint_record_does_not_hold_them():
    """s and water_table are derived when the dataset is built: the run record (what a
    checkpoint saves) keeps its fields, so a restart file of another version still fits."""
    rec = record1d.new_record(np.zeros((6, 8)), np.zeros(8, np.int8), np.zeros((6, 8)), 3,
                              4, np.inf)
    assert rec["fields"].shape == (3, len(record1d.FIELD_NAMES), 4)
    assert "s" not in record1d.FIELD_NAMES and "water_table" not in record1d.FIELD_NAMES


def test_2d_output_has_s_and_the_water_table():
    ny, nx = 4, H_M.size
    x, y = 0.1 * (np.arange(nx) + 0.5), 0.2 * (np.arange(ny) + 0.5)
    X, Y = np.meshgrid(x, y)
    b = 0.1 * X - 0.03 * Y
    phi, h_m = np.tile(PHI, (ny, 1)), np.tile(H_M, (ny, 1))
    h_f = np.tile(H_F, (ny, 1)) * np.linspace(1.0, 0.5, ny)[:, None]   # still admissible
    grid = grid2d.Grid2D(P, x, y, b, ("wall", "outflow", "wall", "wall"))
    fields = {"phi": phi, "h_m": h_m, "h_f": np.abs(h_f), "v_x": 0.2, "v_y": 0.1,
              "u_x": 0.2, "u_y": 0.1, "u_f_x": 0.0, "u_f_y": 0.0}
    U = record2d.initial_state(grid, fields)             # h_f >= 0 there: set the sign here
    U[2, record2d.NG:-record2d.NG, record2d.NG:-record2d.NG] = h_f
    grid.fill(U)
    diag = np.zeros((6, grid.NY, grid.NX))
    rec = record2d.new_record(U, np.zeros(U.shape[1:], np.int8), diag, 1, grid, P)
    record2d.record_output(rec, grid, P, np.zeros((9, ny, nx)))
    ds = record2d.build_dataset(rec, grid, [0.0], {})
    s_ref, eta_ref = formulas(ds.phi.values[0], h_m, h_f, b)
    np.testing.assert_array_equal(ds.h_f.values[0], h_f)
    np.testing.assert_array_equal(ds.s.values[0], s_ref)
    np.testing.assert_array_equal(ds.water_table.values[0], eta_ref)
    assert ds.s.dims == ds.water_table.dims == ("time", "y", "x")
    assert ds.water_table.attrs["units"] == "m"


@pytest.mark.parametrize("bad", ["sign", "frame"])
def test_a_wrong_rule_is_caught(bad, monkeypatch):
    """The checks above fail for a water table that ignores the sign of h_f or is written
    above the bed instead of in the frame of b."""
    true = record1d.saturation_fields

    def wrong(h_m, h_f, phi, b):
        s, eta = true(h_m, h_f, phi, b)
        return (s, b + h_m + h_f) if bad == "sign" else (s, eta - b)
    monkeypatch.setattr(record1d, "saturation_fields", wrong)
    with pytest.raises(AssertionError):
        test_1d_output_has_s_and_the_water_table()
