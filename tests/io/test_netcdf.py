"""results.nc is written through h5netcdf directly (``flagella.io.netcdf``): the file must
be the one xarray's own ``to_netcdf(engine="h5netcdf")`` writes — read back identical, and
in the HDF5 file the same variables, dimensions, dtypes and attributes."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest
import xarray as xr

from flagella.io.netcdf import write_netcdf
from flagella.io.results import result_to_dataset, write_results


@pytest.fixture(scope="module")
def analysed(small_synthetic):
    from flagella.analysis.pipeline import analyze

    return analyze(small_synthetic.recording)


def _raw(path) -> dict:
    """Every HDF5 object's dtype, shape and attributes (dimension references by name)."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            attrs = {}
            for k, v in obj.attrs.items():
                if k in ("DIMENSION_LIST", "REFERENCE_LIST"):
                    continue  # object references: compared through the dimensions below
                attrs[k] = v.tolist() if isinstance(v, np.ndarray) else v
            dims = [f[ref[0]].name for ref in obj.attrs["DIMENSION_LIST"]] \
                if "DIMENSION_LIST" in obj.attrs else None
            out[name] = (str(obj.dtype), obj.shape, dims, attrs)
        f.visititems(visit)
        out["/"] = {k: v for k, v in f.attrs.items()}
    return out


def _same_raw(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for k in a:
        if k == "/":
            assert a[k].keys() == b[k].keys()
            continue
        da, sa, dims_a, attrs_a = a[k]
        db, sb, dims_b, attrs_b = b[k]
        assert (da, sa, dims_a) == (db, sb, dims_b), k
        assert attrs_a.keys() == attrs_b.keys(), k
        for name in attrs_a:
            x, y = attrs_a[name], attrs_b[name]
            assert np.array_equal(np.asarray(x), np.asarray(y), equal_nan=np.asarray(
                x).dtype.kind == "f"), (k, name, x, y)


def test_results_file_is_xarrays(analysed, tmp_path):
    write_results(tmp_path / "direct.nc", analysed)
    result_to_dataset(analysed).to_netcdf(tmp_path / "xarray.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "direct.nc", engine="h5netcdf") as a, \
            xr.open_dataset(tmp_path / "xarray.nc", engine="h5netcdf") as b:
        xr.testing.assert_identical(a.load(), b.load())
        assert list(a.coords) == list(b.coords)
        assert list(a.data_vars) == list(b.data_vars)
        for name in a.variables:
            assert a[name].dtype == b[name].dtype, name
    _same_raw(_raw(tmp_path / "direct.nc"), _raw(tmp_path / "xarray.nc"))


def test_a_coordinate_no_variable_shares_is_the_files(tmp_path):
    """A non-dimension coordinate on a dimension no data variable has is listed in the
    file's ``coordinates`` attribute, as xarray writes it (and reads it back as one)."""
    data = {"a": (("t",), np.arange(3.0), {"units": "s"}),
            "scalar": ((), 7, {})}
    coords = {"t_s": ("t", np.arange(3) / 2.0, {"units": "s"}),
              "lonely": ("q", np.array(["x", "y"]), {}),
              "q": ("q", np.array([1, 2]), {})}
    write_netcdf(tmp_path / "direct.nc", data, coords, {"note": "test"})
    xr.Dataset(data, coords=coords, attrs={"note": "test"}).to_netcdf(
        tmp_path / "xarray.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "direct.nc", engine="h5netcdf") as a, \
            xr.open_dataset(tmp_path / "xarray.nc", engine="h5netcdf") as b:
        xr.testing.assert_identical(a.load(), b.load())
    _same_raw(_raw(tmp_path / "direct.nc"), _raw(tmp_path / "xarray.nc"))


def test_inconsistent_dimensions_refused(tmp_path):
    with pytest.raises(ValueError, match="dimension 't' of length 4"):
        write_netcdf(tmp_path / "x.nc", {"a": ("t", np.zeros(3)), "b": ("t", np.zeros(4))},
                     {}, {})
    assert not list(tmp_path.iterdir())  # nothing left behind


def test_writing_results_loads_neither_xarray_writer_nor_dask(small_cell_csv, tmp_path):
    """The point of writing directly: no dask (and no distributed) in the process."""
    code = (
        "import sys\n"
        "from flagella.io.midlines import read_recording\n"
        "from flagella.analysis.pipeline import analyze\n"
        "from flagella.io.results import write_results\n"
        f"r = analyze(read_recording({str(small_cell_csv)!r}))\n"
        f"write_results({str(tmp_path / 'r.nc')!r}, r)\n"
        "print(sorted(m for m in ('dask', 'distributed') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    assert out == "[]"
