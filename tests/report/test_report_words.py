"""Issue 18 items 1, 6 and the figure formats: the report of the shared real cell reads like
a methods section (no internal names; R not presented as a correlation where it is not),
the theory figure marks the recommended prediction and an off-scale closed form, and the
figures can be written as SVG/PDF with panel letters."""

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))

from flagella.report.figures import add_panel_letters, fig_theory, save_figure  # noqa: E402
from flagella.report.html import write_report  # noqa: E402


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    from _real_cell import real_cell

    res = real_cell()
    out = tmp_path_factory.mktemp("real")
    page = write_report(res, out, figure_format="svg").read_text()
    return res, out, page


def test_real_cell_report_names_no_internals_and_qualifies_R(real):
    res, _, page = real
    for internal in ("balance_midlines", "balance_median", "(issue", "trust ", "rotation_hz",
                     "tether_um"):
        assert internal not in page.split("<h2>Warnings</h2>")[0], internal
    assert "not a correlation on this recording" in page
    assert "centred correlation of Ω/ω0 with C2 sin(φ + φ0)" in page
    # the recommended mean rotation and the line fit, with the definition in words
    rot = res.summary["rotation_hz"]
    assert f"{rot['mean']:.4g} Hz" in page and "whole beats" in page
    assert "straight-line fit" in page
    assert "<td>—</td>" not in page  # no empty rows


def test_theory_figure_greens_only_the_recommended_and_marks_off_scale(real):
    from dataclasses import replace

    res, _, _ = real
    # the case: the corrected closed form at −4.27 Hz beside the others. On this cell
    # eq. S9 no longer applies (its own k2), so the value is put back to test the drawing
    pred = {**res.summary["predicted_rotation_hz"], "corrected": -4.27}
    res = replace(res, summary={**res.summary, "predicted_rotation_hz": pred})
    fig = fig_theory(res)
    ax = fig.axes[0]
    greens = [p for p in ax.patches if np.allclose(p.get_facecolor()[:3],
                                                    (0x2c / 255, 0xa0 / 255, 0x2c / 255))]
    assert len(greens) == 1
    labels = [t.get_text() for t in ax.get_yticklabels()]
    assert sum("recommended" in t for t in labels) == 1
    lo, hi = ax.get_xlim()
    assert hi < 1.0 and lo > -1.0  # not squashed by the −4.27 Hz closed form
    assert any("off scale" in t.get_text() for t in ax.texts)
    assert len(labels) == 1 + sum(v is not None for v in pred.values())
    plt.close(fig)


def test_vector_figures_with_panel_letters(real, tmp_path):
    _, out, page = real
    svgs = sorted((out / "figures").glob("*.svg"))
    assert len(svgs) >= 10 and all(p.with_suffix(".png").is_file() for p in svgs)
    assert "<svg" in svgs[0].read_text()[:2000]
    assert "figures/correlation.svg" in page
    fig, axes = plt.subplots(1, 2)
    add_panel_letters(fig)
    assert [t.get_text() for ax in axes for t in ax.texts] == ["a", "b"]
    paths = save_figure(fig, tmp_path / "x", figure_format="pdf")
    assert paths[1].read_bytes()[:4] == b"%PDF"
    from flagella.errors import ParameterError

    with pytest.raises(ParameterError, match="svg"):
        save_figure(fig, tmp_path / "y", figure_format="jpeg")
    plt.close(fig)


def test_every_prediction_has_words_in_the_report_and_a_label_in_the_figure():
    # the theory figure showed the raw key "balance_k2" before it had a label
    from flagella.analysis.predictions import compute_predictions
    from flagella.report.figures import _PRED_LABELS
    from flagella.report.html import PREDICTION_WORDS
    from flagella.theory.drag import DEFAULT_DRAG

    pred = compute_predictions(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0, wavelength_um=45.0,
                               length_um=40.0, beat_hz=20.0, c0_per_um=0.0, drag=DEFAULT_DRAG,
                               k1_per_um=2 * 3.14159 / 45, fps=500.0)
    keys = set(pred.rotation_hz)
    assert keys <= set(PREDICTION_WORDS), keys
    # every estimate the report has words for is labelled in the figure (balance_k2 included)
    assert set(PREDICTION_WORDS) <= set(_PRED_LABELS), set(PREDICTION_WORDS) - set(_PRED_LABELS)
