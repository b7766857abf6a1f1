"""The napari reader's functions on the files users drop on it (no viewer needed, so these
run without napari): every recording format, an XYZ midline file, and damaged outputs.

Truth: a tracking written by ``flagella track`` from a rendered recording, then damaged the
way copies are (cut short, a JSON summary half-written); camera files written as in
``test_camera_formats.py``; an XYZ file written here by hand.
"""

from __future__ import annotations

import numpy as np
import pytest
from camera_files import write_cine, write_czi, write_lif, write_mraw_12bit

from flagella.cli.main import main
from flagella.napari._reader import _read_midlines, get_reader, read_tracking, read_video


@pytest.fixture(scope="module")
def tracking(tmp_path_factory):
    from flagella.synthetic import SyntheticBeat, synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, render_frames, write_tiff

    syn = synthetic_recording(SyntheticBeat(length_um=25.0, wavelength_um=30.0),
                              duration_s=0.16, fps=500, point_spacing_um=0.3, seed=2)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, (128, 128),
                               pixel_size_um=0.5)
    frames = render_frames(syn.midlines_true_um, syn.head_um, shape=(128, 128),
                           pixel_size_um=0.5, origin_um=origin, seed=3)
    d = tmp_path_factory.mktemp("napari_files")
    write_tiff(d / "cell.tif", frames, pixel_size_um=0.5, fps=500.0)
    assert main(["track", str(d / "cell.tif"), "--out", str(d / "tracked"), "--quiet"]) == 0
    return d / "tracked"


def _copy(folder, tmp_path):
    import shutil

    return shutil.copytree(folder, tmp_path / "copy")


def test_a_truncated_tracking_nc_names_the_file(tracking, tmp_path):
    folder = _copy(tracking, tmp_path)
    nc = folder / "tracking.nc"
    nc.write_bytes(nc.read_bytes()[: nc.stat().st_size // 2])
    for dropped in (nc, folder):  # the file or its folder
        assert get_reader(str(dropped)) is read_tracking
        with pytest.raises(OSError) as err:
            read_tracking(str(dropped))
        msg = str(err.value)
        assert str(nc) in msg and "truncated" in msg and "flagella track" in msg


def test_a_tracking_nc_that_is_not_hdf5_names_the_file(tracking, tmp_path):
    folder = _copy(tracking, tmp_path)
    (folder / "tracking.nc").write_text("not a netCDF file")
    with pytest.raises(OSError, match=r"tracking\.nc: the tracking cannot be read: the file "
                                      r"is not a readable HDF5"):
        read_tracking(str(folder))


def test_a_damaged_summary_names_the_folder(tracking, tmp_path):
    folder = _copy(tracking, tmp_path)
    (folder / "tracking_summary.json").write_text('{"source": ')
    with pytest.raises(OSError) as err:
        read_tracking(str(folder))
    assert str(folder) in str(err.value) and "JSONDecodeError" in str(err.value)


def test_the_intact_tracking_still_opens(tracking):
    kinds = {kind for _, _, kind in read_tracking(str(tracking))}
    assert {"image", "shapes", "points"} <= kinds


def test_an_xyz_midline_file_opens(tmp_path):
    mid = np.array([[[1.0, 2.0], [3.0, 4.5], [5.0, 7.0]],
                    [[1.5, 2.0], [3.5, 4.0], [6.0, 6.5]]])
    lines = []
    for t, frame in enumerate(mid):
        lines += [str(len(frame)), f"frame {t}"]
        lines += [f"P{i} {x} {y} 0" for i, (x, y) in enumerate(frame)]
    p = tmp_path / "cell.xyz"
    p.write_text("\n".join(lines) + "\n")
    assert get_reader(str(p)) is _read_midlines
    shapes = next(d for d, kw, kind in _read_midlines(str(p)) if kind == "shapes")
    assert len(shapes) == 2
    # the layers are in µm with y up the screen: (row, column) = (−y, x), frame first
    np.testing.assert_allclose(shapes[1][:, 1:], np.column_stack([-mid[1, :, 1], mid[1, :, 0]]))
    np.testing.assert_allclose(shapes[1][:, 0], 1)


@pytest.mark.parametrize("kind", ["cih", "mraw", "cine", "czi", "lif"])
def test_every_camera_format_opens_as_a_lazy_recording(tmp_path, kind):
    need = {"cih": "pyMRAW", "mraw": "pyMRAW", "cine": "pycine", "czi": "czifile",
            "lif": "readlif"}[kind]
    extra = {"pyMRAW": "mraw", "pycine": "cine", "czifile": "czi", "readlif": "lif"}[need]
    pytest.importorskip(need, reason=f"needs the [{extra}] extra "
                                     f"(pip install 'flagella[{extra}]')")
    frames = np.random.default_rng(4).integers(0, 4096, size=(6, 16, 24)).astype(np.uint16)
    if kind in ("cih", "mraw"):
        write_mraw_12bit(tmp_path / "rec.cih", frames, fps=2000)
    elif kind == "cine":
        write_cine(tmp_path / "rec.cine", frames, fps=2000, real_bpp=12)
    elif kind == "czi":
        write_czi(tmp_path / "rec.czi", frames, pixel_size_um=0.3,
                  timestamps_s=np.arange(6) / 2000)
    else:
        write_lif(tmp_path / "rec.lif", frames, pixel_size_um=0.3, fps=2000.0, bits=12)
    p = tmp_path / f"rec.{kind}"
    assert get_reader(str(p)) is read_video
    (data, kw, layer), = read_video(str(p))
    assert layer == "image" and data.shape == frames.shape
    assert kw["metadata"]["fps"] == pytest.approx(2000.0)
    np.testing.assert_array_equal(np.asarray(data[4]), frames[4])


def test_the_manifest_offers_every_suffix_the_reader_opens():
    """napari offers the plugin only for the manifest's patterns (npe2 reads them)."""
    from pathlib import Path

    import yaml

    import flagella.napari
    from flagella.io.video import IMAGE_SUFFIXES, VIDEO_SUFFIXES

    manifest = yaml.safe_load((Path(flagella.napari.__file__).parent / "napari.yaml")
                              .read_text(encoding="utf-8"))
    patterns = set(manifest["contributions"]["readers"][0]["filename_patterns"])
    wanted = {f"*{s}" for s in (*VIDEO_SUFFIXES, *IMAGE_SUFFIXES, ".nc", ".h5", ".csv", ".xyz")}
    assert wanted <= patterns, sorted(wanted - patterns)
