"""The files write_tracking_outputs leaves, read back with independent readers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from flagella.io.midlines import read_recording
from flagella.tracking import write_tracking_outputs


@pytest.mark.slow
def test_outputs_round_trip(default_tracked, tmp_path):
    result, _ = default_tracked
    paths = write_tracking_outputs(result, tmp_path / "out")
    for key in ("midlines", "netcdf", "quality", "contact_sheet", "overlay"):
        assert paths[key].exists() and paths[key].stat().st_size > 0, key
    rec = result.recording
    back = read_recording(paths["midlines"])
    assert back.fps == rec.fps
    n = back.midlines_um.shape[1]
    np.testing.assert_allclose(back.midlines_um, rec.midlines_um[:, :n], atol=1e-6)
    np.testing.assert_allclose(back.head_um, rec.head_um, atol=1e-6, equal_nan=True)
    with xr.open_dataset(paths["netcdf"], engine="h5netcdf") as ds:
        assert ds["midline_um"].dims == ("frame", "point", "xy")
        assert ds["midline_um"].attrs["units"] == "um"
        np.testing.assert_allclose(ds["midline_um"].values, rec.midlines_um, equal_nan=True)
        np.testing.assert_allclose(ds["tether_um"].values, rec.tether_um)
        assert ds.attrs["fps"] == rec.fps
    q = pd.read_csv(paths["quality"], keep_default_na=False)
    assert list(q.columns[:5]) == ["frame", "tracked", "reason", "tracked_length_um",
                                   "threshold"]
    assert len(q) == rec.n_frames
    # the images are real PNG / GIF files
    assert paths["contact_sheet"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert paths["overlay"].read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    # nothing half-written is left behind
    assert not [f for f in (tmp_path / "out").iterdir() if f.name.startswith(".")]


def test_contact_sheet_has_a_legend_a_scale_bar_and_lines_on_the_cell(default_tracked):
    from flagella.tracking.outputs import contact_sheet_figure

    result, _ = default_tracked
    fig = contact_sheet_figure(result)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0].startswith("tracked midline") and labels[1] == "head centre"
    assert labels[2].startswith("tether point")
    for ax in fig.axes:
        bars = [ln for ln in ax.get_lines() if ln.get_label().startswith("_scale bar")]
        assert len(bars) == 1
        x = bars[0].get_xdata()
        stated = float(bars[0].get_label().split()[2])  # µm
        assert f"{stated:g} µm" in [t.get_text() for t in ax.texts]
        # the bar's length in image pixels × the file's pixel size (0.34 µm) = its label
        assert (x[1] - x[0]) * 0.34 == pytest.approx(stated, rel=1e-9)
        # the midline drawn over the displayed frame lies on the bright flagellum
        t = int(ax.get_title().split()[1])
        img = result.snapshots[t].astype(float)
        mid = ax.get_lines()[0]
        cols = np.round(mid.get_xdata()).astype(int)
        rows = np.round(mid.get_ydata()).astype(int)
        # (measured 22–26 noise σ; the mirror image of the line, 0.5–8)
        assert img[rows, cols].mean() - np.median(img) > 12 * result.background.noise_sigma


def test_a_failure_drawing_the_figures_is_raised_not_lost(default_tracked, tmp_path,
                                                          monkeypatch):
    """The figures are drawn in a second process while the data files are written: an
    error there reaches the caller (and no half-written image is left)."""
    import flagella.tracking.figures as figures

    def broken(result, path, **kw):
        raise ValueError("no figure today")

    monkeypatch.setattr(figures, "_contact_sheet", broken)
    with pytest.raises(ValueError, match="no figure today"):
        write_tracking_outputs(default_tracked[0], tmp_path / "out")
    assert not (tmp_path / "out" / "tracking_contact_sheet.png").exists()
    assert not [f for f in (tmp_path / "out").iterdir() if f.name.startswith(".")]


def test_netcdf_written_directly_equals_xarrays_file(default_tracked, tmp_path):
    """tracking.nc is written through h5netcdf (no xarray import): read back it is the
    dataset xarray's own to_netcdf writes, variables, coordinates, attributes and all."""
    from flagella.tracking.outputs import tracking_dataset, write_tracking_netcdf

    result, _ = default_tracked
    write_tracking_netcdf(result, tmp_path / "direct.nc")
    tracking_dataset(result).to_netcdf(tmp_path / "xarray.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "direct.nc", engine="h5netcdf") as a, \
            xr.open_dataset(tmp_path / "xarray.nc", engine="h5netcdf") as b:
        xr.testing.assert_identical(a.load(), b.load())
        assert a["reason"].dtype == b["reason"].dtype
        assert list(a.coords) == list(b.coords)
