"""Output metadata table, annotate, atomic NetCDF writer, reader errors."""
import os
import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from dilaflow.io import output
from dilaflow.errors import OutputError
from dilaflow.io.output import read_dataset, write_netcdf
from dilaflow.io.variables import VARIABLES, annotate, metadata

ARCHITECTURE = Path(__file__).resolve().parents[2] / "docs" / "architecture.md"


def dataset_0d(n: int = 5) -> xr.Dataset:
    t = np.linspace(0.0, 1.0, n)
    return xr.Dataset({name: ("time", np.linspace(0.1, 0.2, n) + k)
                       for k, name in enumerate(["h_m", "h_f", "phi", "v", "energy"])},
                      coords={"time": t}, attrs={"title": "t", "flag": True, "none": None})


def test_every_output_name_of_the_architecture_has_units_and_long_name():
    text = ARCHITECTURE.read_text()
    section = text[text.index("## Output names"):]
    names = set(re.findall(r"`([A-Za-z_]+)`", section)) - {"units", "long_name"}
    assert {"h_m", "p_e_base", "energy", "time", "x"} <= names
    for name in names:
        attrs = metadata(name, 1)
        assert attrs["units"] and attrs["long_name"], name


def test_integrated_quantities_have_units_per_dimension():
    assert [metadata("energy", d)["units"] for d in (0, 1, 2)] == ["J m-2", "J m-1", "J"]
    assert metadata("solid_volume", 1)["units"] == "m2"
    assert metadata("time", 0) == {"long_name": "time", "units": "s", "standard_name": "time",
                                   "axis": "T"}


def test_vector_components_inherit_their_base_metadata():
    assert metadata("v_x", 2)["long_name"] == VARIABLES["v"].long_name + " (x component)"
    assert metadata("u_f_y", 2)["units"] == "m s-1"
    assert metadata("not_a_variable", 1) == {}


def test_annotate_fills_missing_attrs_and_keeps_given_ones():
    ds = dataset_0d()
    ds["h_m"].attrs["long_name"] = "my label"
    annotate(ds)
    assert ds["h_m"].attrs == {"long_name": "my label", "units": "m"}
    assert ds["energy"].attrs["units"] == "J m-2"       # no x: 0D units


def test_written_file_reopens_with_attrs(tmp_path):
    path = write_netcdf(dataset_0d(), tmp_path / "out.nc")
    with xr.open_dataset(path) as ds:
        assert ds["phi"].attrs["units"] == "1" and ds["v"].attrs["units"] == "m s-1"
        assert ds.attrs["title"] == "t" and ds.attrs["flag"] == 1 and "none" not in ds.attrs
        np.testing.assert_array_equal(ds["h_m"].values, dataset_0d()["h_m"].values)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc"]


def fail_midway(ds, path):
    Path(path).write_bytes(b"CDF\x01 partial")
    raise RuntimeError("disk on fire")


def test_failure_mid_write_leaves_no_file_and_no_temp_file(tmp_path, monkeypatch):
    monkeypatch.setattr(output, "_to_netcdf", fail_midway)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_netcdf(dataset_0d(), tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_previous_file_intact(tmp_path, monkeypatch):
    path = write_netcdf(dataset_0d(3), tmp_path / "out.nc")
    before = path.read_bytes()
    monkeypatch.setattr(output, "_to_netcdf", fail_midway)
    with pytest.raises(RuntimeError):
        write_netcdf(dataset_0d(7), path)
    assert path.read_bytes() == before and list(tmp_path.iterdir()) == [path]


def test_unserialisable_dataset_leaves_nothing(tmp_path):
    ds = dataset_0d()
    ds.attrs["bad"] = {"nested": "dict"}          # NetCDF cannot store a dict attribute
    with pytest.raises(Exception):
        write_netcdf(ds, tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_unwritable_paths_are_clear_errors(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        write_netcdf(dataset_0d(), tmp_path / "missing" / "out.nc")
    with pytest.raises(OutputError, match="is a directory"):
        write_netcdf(dataset_0d(), tmp_path)


def test_read_dataset_errors_name_the_file(tmp_path):
    with pytest.raises(OutputError, match="no such output file"):
        read_dataset(tmp_path / "nope.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(OutputError, match="not a readable NetCDF file"):
        read_dataset(junk)


def test_os_errors_while_writing_become_one_line_output_errors(tmp_path, monkeypatch):
    def refuse(ds, path):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(output, "_to_netcdf", refuse)
    with pytest.raises(OutputError, match=r"out.nc: cannot write \(Permission denied\)"):
        write_netcdf(dataset_0d(), tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_written_file_has_the_umask_permissions_not_mkstemps_0600(tmp_path):
    path = write_netcdf(dataset_0d(), tmp_path / "out.nc")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
