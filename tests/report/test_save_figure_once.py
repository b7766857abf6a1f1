"""``save_figure`` lays a figure out once and draws it once: the PNG must have the pixels
of matplotlib's own ``savefig`` (which lays it out during a first, silent draw)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from flagella.report.figures import save_figure  # noqa: E402


def _figure():
    """Constrained layout with what the report's figures use: shared axes, a colour bar
    for two axes, a legend outside the figure's axes, long tick labels, a title."""
    rng = np.random.default_rng(3)
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2), sharey=True, constrained_layout=True)
    im = axes[0].imshow(rng.normal(size=(20, 40)), aspect="auto", cmap="RdBu_r")
    axes[1].plot(np.linspace(0, 1, 50) * 1e-3, rng.normal(size=50), label="a trace")
    axes[0].set_ylabel("arclength s (µm)")
    axes[1].set_xlabel("time (s)")
    axes[1].set_title("second harmonic amplitude over time", fontsize=10)
    fig.colorbar(im, ax=axes, label="curvature (1/µm)")
    fig.legend(handles=axes[1].get_lines(), loc="outside lower left", frameon=False)
    return fig


def _pixels(path):
    return plt.imread(str(path))


@pytest.mark.parametrize("figure_format", ["png", "svg"])
def test_pixels_as_savefig_draws_them(tmp_path, figure_format):
    fig = _figure()
    fig.savefig(tmp_path / "plain.png", dpi=100, format="png")
    plt.close(fig)
    fig = _figure()
    paths = save_figure(fig, tmp_path / "once", figure_format=figure_format)
    # the layout engine is back: a later save is laid out again
    assert fig.get_layout_engine() is not None
    plt.close(fig)
    a, b = _pixels(tmp_path / "plain.png"), _pixels(paths[0])
    assert a.shape == b.shape
    assert np.array_equal(a, b)
    assert len(paths) == (1 if figure_format == "png" else 2)


def test_a_figure_without_an_engine_is_saved_as_is(tmp_path):
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [1, 0])
    fig.savefig(tmp_path / "plain.png", dpi=100, format="png")
    save_figure(fig, tmp_path / "once")
    plt.close(fig)
    assert np.array_equal(_pixels(tmp_path / "plain.png"), _pixels(tmp_path / "once.png"))


def test_drawn_once(tmp_path, monkeypatch):
    import matplotlib.figure

    draws = []
    draw = matplotlib.figure.Figure.draw
    monkeypatch.setattr(matplotlib.figure.Figure, "draw",
                        lambda self, renderer: draws.append(1) or draw(self, renderer))
    fig = _figure()
    save_figure(fig, tmp_path / "once")
    plt.close(fig)
    assert len(draws) == 1
