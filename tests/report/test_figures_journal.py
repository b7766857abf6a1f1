"""Figures a journal accepts (issue 24, section 3): every figure of the demo, of the real
cell, of a fit and of a simulation, drawn and checked for overlapping or clipped text,
labels in words (no raw summary keys), legends off the data, no hidden reference line, and
no unexplained band or dashed line (``_figure_checks.figure_problems``).

The families are generic: every entry of :data:`flagella.report.figures.FIGURES`,
:data:`flagella.fitting.figures.FIT_FIGURES` (with the time-resolved figure) and
:data:`flagella.simulation.plots.SIM_FIGURES` is checked, those added later included.
One analysis (or fit, or run) per family, shared by its figures (module fixtures).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from _figure_checks import figure_problems  # noqa: E402

import flagella  # noqa: E402
from flagella.fitting.figures import FIT_FIGURES, fig_population  # noqa: E402
from flagella.fitting.timeresolved import fig_time_resolved  # noqa: E402
from flagella.report.figures import FIGURES, add_panel_letters, save_figure  # noqa: E402
from flagella.simulation.plots import SIM_FIGURES  # noqa: E402

REAL_CELL = Path("human_tethered") / "Skeletonexpnt002Cell1_first_half" / "trajectory.xyz"


def _check(fig, **kw) -> None:
    try:
        problems = figure_problems(fig, **kw)
    finally:
        plt.close(fig)
    assert not problems, "\n".join(problems)


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def demo():
    """The demo's synthetic cell (library, as ``flagella demo --from-midlines``), 6 s, with
    a stimulus at 3 s so that every figure of the report is drawn."""
    from flagella.synthetic.demo import demo_recording

    return flagella.analyze(demo_recording(duration_s=6.0).recording, stimulus_s=3.0)


@pytest.fixture(scope="module")
def real(shared_data):
    path = shared_data / REAL_CELL
    if not path.is_file():
        pytest.skip(f"{path} not found")
    return flagella.analyze(flagella.read(path, fps=500))


@pytest.fixture(scope="module")
def fitted(demo):
    """A tiny fit of the demo (two evaluations per stage): its figures, not its numbers."""
    return flagella.fit(demo, max_evaluations=2, duration_s=0.3, extensions=())


@pytest.fixture(scope="module")
def runs():
    return {"tethered": flagella.simulate(duration_s=0.5),
            "free": flagella.simulate(duration_s=0.5, free=True)}


# ----------------------------------------------------------------------- the analyses
@pytest.mark.parametrize("letters", [False, True], ids=["png", "vector"])
@pytest.mark.parametrize("stem, fn", [(s, f) for s, _, f in FIGURES], ids=[s for s, *_ in FIGURES])
def test_every_report_figure_of_the_demo(demo, stem, fn, letters):
    """As the report shows it, and as ``--figure-format svg/pdf`` writes it (with panel
    letters)."""
    fig = fn(demo.result)
    assert fig is not None, f"{stem}: the demo (positions, rotation, a stimulus) draws it"
    if letters:
        add_panel_letters(fig)
    _check(fig)


@pytest.mark.data
@pytest.mark.parametrize("stem, fn", [(s, f) for s, _, f in FIGURES], ids=[s for s, *_ in FIGURES])
def test_every_report_figure_of_the_real_cell(real, stem, fn):
    fig = fn(real.result)
    if fig is None:  # e.g. no stimulus
        pytest.skip(f"{stem}: not drawn for this recording")
    _check(fig)


def test_the_population_figure_of_a_batch(demo, real):
    from flagella.analysis.population import population_figure, population_table

    summaries = [demo.summary, real.summary, demo.summary]
    _check(population_figure(population_table(summaries, ["demo", "real", "demo 2"])),
           identifiers={"demo", "real", "demo 2"})


# --------------------------------------------------------------------------------- a fit
@pytest.mark.parametrize("stem, fn", [(s, f) for s, _, f in FIT_FIGURES]
                         + [("fit_time_resolved", fig_time_resolved)],
                         ids=[s for s, *_ in FIT_FIGURES] + ["fit_time_resolved"])
def test_every_figure_of_a_fit(fitted, stem, fn):
    fig = fn(fitted.analysis.result, fitted.result)
    assert fig is not None, f"{stem}: the demo's fit (with a rotation) draws it"
    _check(fig)


def test_the_population_of_many_fitted_cells(fitted):
    """Fourteen cells: their names never run into each other."""
    from flagella.fitting.outputs import population_row

    names = [f"cell {k}" for k in range(14)]
    rows = [population_row(n, fitted.to_dict()) for n in names]
    _check(fig_population(rows), identifiers=set(names))


def test_the_fit_report_is_in_words(fitted, tmp_path):
    """fit_report.html shows no raw keys (``c1_per_um``, ``junction_angle_rad``,
    ``lambda2``, ``c2_over_c1``): names in words with units; file names only in <code>."""
    fitted.save(tmp_path)
    page = (tmp_path / "fit_report.html").read_text(encoding="utf-8")
    body = page.split("<body>", 1)[1]
    body = re.sub(r"<code>.*?</code>", "", body, flags=re.S)
    body = re.sub(r'<(img|a)\b[^>]*>', "", body)
    text = re.sub(r"<[^>]+>", " ", body)
    raw = sorted(set(re.findall(r"\w+_\w+", text)) - {"analysis/report"})
    assert not raw, raw
    for words in ("beat frequency (Hz)", "rotation velocity Ω", "Drag of the fitted model"):
        assert words in text


# ------------------------------------------------------------------------- a simulation
@pytest.mark.parametrize("kind", ["tethered", "free"])
@pytest.mark.parametrize("stem, fn, applies", SIM_FIGURES, ids=[s for s, *_ in SIM_FIGURES])
def test_every_figure_of_a_simulation(runs, kind, stem, fn, applies):
    r = runs[kind].result
    if not applies(r):
        pytest.skip(f"{stem} does not apply to this run")
    _check(fn(r), tight=True)  # saved with bbox_inches="tight"


def test_simulate_writes_the_trajectory_figure_the_readme_promises(runs, tmp_path):
    """``trajectory.png`` for a tethered run too (it was written for free swimmers only)."""
    files = runs["tethered"].save(tmp_path)
    assert (tmp_path / "trajectory.png").is_file() and "fig_trajectory" in files


def test_the_beat_figure_gives_its_parameters_units(runs):
    fig = SIM_FIGURES[0][1](runs["tethered"].result)
    title = fig._suptitle.get_text()
    plt.close(fig)
    for want in ("nN·µm²", "T2 = ", "nN·µm, ψ = ", " rad", " Hz", " µm"):
        assert want in title, (want, title)


# ---------------------------------------------------------------- vector text stays text
def test_svg_and_pdf_keep_their_text_as_text(demo, tmp_path):
    """Labels stay editable text: SVG <text> elements (not glyph paths), PDF TrueType
    (Type 42) fonts (not Type 3 outlines)."""
    fig = FIGURES[1][2](demo.result)  # rotation.png
    svg = save_figure(fig, tmp_path / "rotation", figure_format="svg")[1].read_text()
    pdf = save_figure(fig, tmp_path / "rotation", figure_format="pdf")[1].read_bytes()
    plt.close(fig)
    assert "<text" in svg and "Rotation velocity about the tether" in svg
    assert b"/FontFile2" in pdf and b"/Type3" not in pdf
