"""The synthetic microscope draws what it is told: geometry, brightness, noise, files."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile
from scipy import ndimage as ndi
from scipy.special import erf

from flagella.errors import ParameterError
from flagella.synthetic import synthetic_recording
from flagella.synthetic.microscope import (
    default_origin_um,
    iter_render_frames,
    render_frames,
    write_tiff,
)

P = 0.34


def _straight(length=30.0, y=20.0, x0=10.0):
    s = np.arange(0, length + 1e-9, 0.3)
    mid = np.stack([x0 + s, np.full_like(s, y)], axis=1)[None]
    head = np.array([[x0 - 2.5, y]])
    return mid, head


@pytest.mark.parametrize("y_axis", ["up", "down"])
def test_geometry_ridge_on_the_midline_and_head_centred(y_axis):
    mid, head = _straight()
    h = 120
    fr = render_frames(mid, head, pixel_size_um=P, shape=(h, 150), origin_um=(0.0, 0.0),
                       snr=np.inf, background_level=0.0, background_unevenness=0.0,
                       bit_depth=16, y_axis=y_axis)[0].astype(float)
    # y of each row's centre: up the displayed image (row 0 at the top) from the bottom
    # row, or down it from the top row (the image array's own frame)
    y_of_row = (h - 1 - np.arange(h)) * P if y_axis == "up" else np.arange(h) * P
    # across the flagellum (columns in the middle of it) the profile peaks at y = 20 µm
    cols = np.arange(int(15 / P), int(35 / P))
    prof = fr[:, cols].mean(axis=1)
    near = np.abs(y_of_row - 20.0) < 1.5
    y_centroid = (prof[near] * y_of_row[near]).sum() / prof[near].sum()
    assert y_centroid == pytest.approx(20.0, abs=0.01)
    # the head: intensity centroid of its region at the given centre
    xx = np.broadcast_to(np.arange(150) * P, (h, 150))
    yy = np.broadcast_to(y_of_row[:, None], (h, 150))
    box = (np.abs(xx - head[0, 0]) < 2.2) & (np.abs(yy - head[0, 1]) < 2.5)
    w = fr * box
    assert (w * yy).sum() / w.sum() == pytest.approx(head[0, 1], abs=0.01)


def test_contrast_snr_and_taper():
    mid, head = _straight()
    kw = dict(pixel_size_um=P, shape=(120, 150), origin_um=(0.0, 0.0), y_axis="down",
              background_unevenness=0.0, contrast=0.2, background_level=0.1,
              flagellum_width_um=(0.8, 0.25), psf_sigma_um=0.3)
    clean = render_frames(mid, head, snr=np.inf, **kw)[0].astype(float) / 65535
    row = int(round(20.0 / P))
    col_neck = int(round(11.0 / P))
    col_tip = int(round(38.0 / P))
    # a ribbon of width w blurred by the PSF and the pixel (σ² = 0.3² + p²/12) peaks at
    # ρ erf(w / (2√2 σ)); the contrast is set at the neck width
    sig = np.hypot(0.3, P / np.sqrt(12))
    y_row = row * P
    off = np.exp(-((y_row - 20.0) ** 2) / (2 * (sig**2 + 0.8**2 / 12)))  # row not centred
    w_neck = 0.8 + (0.25 - 0.8) * ((col_neck * P - 10.0) / 30.0)
    expect = 0.2 * erf(w_neck / (2 * np.sqrt(2) * sig)) / erf(0.8 / (2 * np.sqrt(2) * sig))
    assert clean[row, col_neck] - 0.1 == pytest.approx(expect * off, rel=0.03)
    w_tip = 0.8 + (0.25 - 0.8) * ((col_tip * P - 10.0) / 30.0)
    expect = 0.2 * erf(w_tip / (2 * np.sqrt(2) * sig)) / erf(0.8 / (2 * np.sqrt(2) * sig))
    assert clean[row, col_tip] - 0.1 == pytest.approx(expect * off, rel=0.05)
    noisy = render_frames(mid, head, snr=10.0, seed=5, **kw)[0].astype(float) / 65535
    bg_noise = np.std((noisy - clean)[80:, :])
    assert 0.2 / bg_noise == pytest.approx(10.0, rel=0.05)
    # shot noise: brighter pixels are noisier
    assert np.std((noisy - clean)[row - 1:row + 2, col_neck:col_tip]) > bg_noise


def test_bit_depth_invert_shape_and_seed():
    syn = synthetic_recording(duration_s=0.01, point_spacing_um=0.3)
    for bits, dtype, top in ((8, np.uint8, 255), (12, np.uint16, 4095), (16, np.uint16, 65535)):
        fr = render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232), bit_depth=bits)
        assert fr.shape == (5, 200, 232) and fr.dtype == dtype and fr.max() <= top
    a = render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232), seed=3)
    b = render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232), seed=3)
    np.testing.assert_array_equal(a, b)
    chunks = list(iter_render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232),
                                     seed=3, chunk_frames=2))
    assert [len(c) for c in chunks] == [2, 2, 1]
    np.testing.assert_array_equal(np.concatenate(chunks), a)
    inv = render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232), invert=True,
                        snr=np.inf, background_unevenness=0.0)[0].astype(float)
    o = default_origin_um(syn.midlines_true_um, syn.head_um, (200, 232))
    hc, hy = np.round((syn.head_um[0] - o) / P).astype(int)
    hr = 199 - hy  # y up the displayed image: row = H - 1 - y / pixel
    # a dark head (2.5 × the flagellar contrast 0.2) on a bright background
    assert np.median(inv) - inv[hr, hc] == pytest.approx(0.5 * 65535, rel=0.05)


def test_uneven_background_and_debris_are_static():
    syn = synthetic_recording(duration_s=0.02, point_spacing_um=0.3)
    fr = render_frames(syn.midlines_true_um, syn.head_um, shape=(200, 232), snr=np.inf,
                       background_unevenness=0.4, n_debris=5).astype(float)
    diff = np.abs(fr[0] - fr[-1])
    moving = ndi.binary_dilation(diff > 50, iterations=3)
    # outside the moving cell the frames are identical (static background and debris), up to
    # one count where the far tail of the cell's blur rounds differently
    assert moving.mean() < 0.2
    np.testing.assert_allclose(fr[0][~moving], fr[-1][~moving], rtol=0, atol=1)
    assert np.count_nonzero(fr[0][~moving] != fr[-1][~moving]) < 10
    lo, hi = np.percentile(fr[0][~moving], [2, 98])
    assert hi / lo > 1.3  # uneven


def test_write_tiff_metadata_read_by_tifffile(tmp_path):
    fr = (np.arange(3 * 40 * 56).reshape(3, 40, 56) % 4000).astype(np.uint16)
    p = write_tiff(tmp_path / "a.tif", fr, pixel_size_um=P, fps=500.0)
    with tifffile.TiffFile(p) as t:
        assert t.is_imagej
        assert t.imagej_metadata["finterval"] == pytest.approx(0.002)
        assert t.imagej_metadata["unit"] == "um"
        num, den = t.pages[0].tags["XResolution"].value
        assert den / num == pytest.approx(P, rel=1e-6)
        np.testing.assert_array_equal(t.asarray(), fr)
    p = write_tiff(tmp_path / "a.ome.tif", fr, pixel_size_um=P, fps=250.0, ome=True)
    with tifffile.TiffFile(p) as t:
        assert t.is_ome
        assert 'PhysicalSizeX="0.34"' in t.ome_metadata
        assert 'TimeIncrement="0.004"' in t.ome_metadata
    # streaming from the generator
    syn = synthetic_recording(duration_s=0.01, point_spacing_um=0.3)
    gen = iter_render_frames(syn.midlines_true_um, syn.head_um, shape=(64, 80), chunk_frames=2)
    p = write_tiff(tmp_path / "s.tif", gen, pixel_size_um=P, fps=500.0, shape=(5, 64, 80),
                   dtype=np.uint16)
    assert tifffile.imread(p).shape == (5, 64, 80)


def test_renderer_validates():
    mid, head = _straight()
    with pytest.raises(ParameterError, match="bit_depth"):
        render_frames(mid, head, bit_depth=10)
    with pytest.raises(ParameterError, match="snr"):
        render_frames(mid, head, snr=0)
    with pytest.raises(ParameterError, match="pixel_size_um"):
        render_frames(mid, head, pixel_size_um=-1)


@pytest.mark.parametrize("options", [{}, {"invert": True}, {"flicker": 0.05},
                                     {"snr": float("inf")}, {"bit_depth": 8},
                                     {"bit_depth": 12, "n_debris": 3},
                                     {"contrast": 0.9, "background_level": 0.5}])
def test_compiled_exposure_equals_the_numpy_reference(options, monkeypatch):
    """The camera's compiled noise and quantisation give the NumPy transcription's frames
    to the bit (the same random numbers, float32 throughout)."""
    import flagella.synthetic.microscope as mic
    from flagella.synthetic import synthetic_recording

    syn = synthetic_recording(duration_s=0.02, point_spacing_um=0.3, seed=4)
    got = mic.render_frames(syn.midlines_true_um, syn.head_um, shape=(64, 80), seed=9,
                            **options)
    monkeypatch.setattr(mic, "_expose", mic._expose_reference)
    ref = mic.render_frames(syn.midlines_true_um, syn.head_um, shape=(64, 80), seed=9,
                            **options)
    assert got.dtype == ref.dtype
    np.testing.assert_array_equal(got, ref)
