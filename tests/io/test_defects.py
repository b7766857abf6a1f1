"""Tracking defects of real midline tables, injected into a synthetic swimmer with a known
shape: each is found in the frames it was put in, and the cleaned frames match the truth."""

from __future__ import annotations

import numpy as np
import pytest

from flagella.errors import InputError
from flagella.io.defects import clean_midlines
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer

H = 0.5  # column spacing, µm


@pytest.fixture(scope="module")
def damaged():
    syn = free_swimmer(FreeSwimmer(path_radius_um=120.0, wobble_um=1.0, tilt_deg=15.0),
                       duration_s=0.6, point_spacing_um=H, noise_um=0.01, noise_z_um=0.02,
                       seed=1)
    true = syn.positions_true_um + [0.0, 0.0, 20.0]  # 20 µm deep
    obs = syn.recording.positions_3d_um.copy() + [0.0, 0.0, 20.0]
    n = obs.shape[1]
    rng = np.random.default_rng(5)
    frames = rng.choice(np.arange(10, obs.shape[0] - 10), size=40, replace=False)
    lost, spur, frag, rep = (sorted(frames[i::4].tolist()) for i in range(4))
    k = int(20 / H)  # the proximal 20 µm lost: the first column is a mid-flagellum point
    for t in lost:
        obs[t] = np.nan
        obs[t, : n - k] = true[t, k:]
    m = int(3 / H)  # a 3-µm spurious segment before the head, along the head's axis
    for t in spur:
        axis = true[t, 4] - true[t, 0]
        axis /= np.linalg.norm(axis)
        row = np.full_like(obs[t], np.nan)
        row[:m] = true[t, 0] - axis * H * np.arange(m, 0, -1)[:, None]
        row[m:] = true[t, : n - m]
        obs[t] = row
    for t in frag:  # a 12-µm gap, then a 1-µm fragment far off
        obs[t, 60:] = np.nan
        obs[t, 84:86] = true[t, 84:86] + 8.0
    for t in rep:  # the head point repeated in the next two columns
        obs[t, 1:3] = obs[t, 0]
        obs[t, 3:] = true[t, 1: n - 2]
    z_rough = rng.normal(0, 1.0, obs[:, :12, 2].shape)
    obs[:, :12, 2] += z_rough  # unreliable depth within 6 µm of the head
    zeros = [(int(t), 70) for t in rng.choice(np.arange(obs.shape[0]), 5, replace=False)]
    for t, j in zeros:
        obs[t, j, 2] = 0.0
    out, rep_ = clean_midlines(obs, syn.s_um, z_trusted_um=(2.0, 50.0))
    return dict(syn=syn, true=true, obs=obs, out=out, rep=rep_, lost=lost, spur=spur,
                frag=frag, repeated=rep, zeros=zeros)


def test_each_defect_is_found_where_it_was_put(damaged):
    r = damaged["rep"]
    assert r["proximal_lost"]["frames"] == damaged["lost"]
    assert r["spurious_head_segment"]["frames"] == damaged["spur"]
    assert r["distal_fragments"]["frames"] == damaged["frag"]
    assert r["repeated_head_point"]["frames"] == damaged["repeated"]
    assert r["proximal_lost"]["shift_um"] == pytest.approx([20.0] * len(damaged["lost"]),
                                                           abs=H)
    assert r["spurious_head_segment"]["length_um"] == pytest.approx(
        [3.0] * len(damaged["spur"]), abs=H)
    assert not r["unregistered_frames"]
    assert len(r["actions"]) >= 5


def test_cleaned_frames_match_the_truth_at_their_arclength(damaged):
    out, true = damaged["out"], damaged["true"]
    for t in damaged["lost"] + damaged["spur"] + damaged["repeated"]:
        ok = np.isfinite(out[t, :, :2]).all(axis=1)
        err = np.linalg.norm(out[t, ok, :2] - true[t, ok, :2], axis=1)
        assert ok.sum() > 40 and np.max(err) < 0.1, t  # registered to the column
    for t in damaged["lost"]:
        assert np.isnan(out[t, :39, 0]).all()  # the lost part stays untracked
    for t in damaged["frag"]:
        assert np.isnan(out[t, 60:]).all()  # the fragment is dropped, not bridged


def test_untrusted_depth_and_placeholders_become_nan_but_x_y_stay(damaged):
    out, r, s = damaged["out"], damaged["rep"], damaged["syn"].s_um
    lo, _ = r["z_trusted_um"]
    assert lo >= 6.0 - 1e-9  # the rough 6 µm near the head detected (given: from 2 µm)
    assert np.isnan(out[:, s < lo, 2]).all()
    assert np.isfinite(out[20, s < lo, :2]).all()
    assert r["z_placeholder_zeros"] == len(damaged["zeros"])
    for t, j in damaged["zeros"]:
        assert np.isnan(out[t, j, 2])


def test_clean_input_is_left_alone():
    syn = free_swimmer(duration_s=0.4, point_spacing_um=H, noise_um=0.01, seed=2)
    obs = syn.recording.positions_3d_um
    out, r = clean_midlines(obs, syn.s_um, z_trusted_um=(0.0, 100.0))
    assert not (r["proximal_lost"]["frames"] or r["spurious_head_segment"]["frames"]
                or r["distal_fragments"]["frames"] or r["unregistered_frames"])
    assert np.array_equal(out, obs, equal_nan=True)


def test_uneven_columns_are_refused():
    with pytest.raises(InputError, match="evenly spaced"):
        clean_midlines(np.zeros((3, 4, 3)), np.array([0, 1, 3, 4.0]))
