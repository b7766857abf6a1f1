"""The files write_tracking_outputs leaves, read back with independent readers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from flagella.io.midlines import read_recording
from flagella.tracking import write_tracking_outputs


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
