"""The report's figures drawn by two processes sharing the list are the figures drawn by
one: the same files, byte for byte, the same page; a figure that fails reaches the caller
and leaves no drawing process behind."""

import multiprocessing as mp

import pytest
from tests._fresh import rerun_where_fork_is_unsafe

from flagella.report import html
from flagella.report.html import write_report
from flagella.tracking import figure_process as fp


@pytest.fixture(scope="module")
def result():
    import flagella
    from flagella.synthetic.demo import demo_recording

    return flagella.analyze(demo_recording(duration_s=3.0).recording, stimulus_s=1.5).result


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_two_processes_draw_what_one_draws(result, tmp_path, monkeypatch, request):
    if "fork" not in mp.get_all_start_methods():
        pytest.skip("the second drawing process needs the fork start method")
    if rerun_where_fork_is_unsafe(request):
        return
    shared = []
    real_map = fp.FigureProcess.finish_batch

    def spy(self, mine=None):  # who drew what: both processes must have drawn
        out = real_map(self, mine)
        shared.append((len(mine or {}), len(out)))
        return out

    monkeypatch.setattr(fp.FigureProcess, "finish_batch", spy)
    write_report(result, tmp_path / "two")
    assert shared and 0 < shared[0][0] < shared[0][1]
    monkeypatch.setattr(fp, "_can_fork", lambda: False)
    write_report(result, tmp_path / "one")
    two, one = _files(tmp_path / "two"), _files(tmp_path / "one")
    assert sorted(two) == sorted(one)
    assert len([f for f in one if f.startswith("figures/")]) >= 15
    for name in one:
        assert two[name] == one[name], name


def test_a_figure_that_fails_is_raised_and_ends_the_drawing(result, tmp_path, monkeypatch):
    from flagella.report import figures

    def broken(res):
        raise ValueError("no figure today")

    stem, caption, _ = figures.FIGURES[-1]
    monkeypatch.setattr(figures, "FIGURES", [*figures.FIGURES[:-1], (stem, caption, broken)])
    started = []
    real = html.start_figures
    monkeypatch.setattr(html, "start_figures",
                        lambda *a, **k: started.append(real(*a, **k)) or started[-1])
    with pytest.raises(ValueError, match="no figure today"):
        write_report(result, tmp_path / "r")
    assert started and started[0].proc is None  # closed, or ended


def test_drawn_slowest_first_shown_in_order(result, tmp_path):
    """Every figure is drawn once, the named slow ones first; the page shows them in
    FIGURES' order whatever order they were drawn in."""
    import re

    from flagella.report import figures

    order = html.draw_order()
    assert sorted(order) == list(range(len(figures.FIGURES)))
    stems = [f[0] for f in figures.FIGURES]
    assert set(html._SLOWEST_FIRST) <= set(stems)  # a renamed figure is not dropped
    assert [stems[k] for k in order[:len(html._SLOWEST_FIRST)]] == list(html._SLOWEST_FIRST)
    page = write_report(result, tmp_path / "r").read_text()
    shown = re.findall(r"src='figures/([a-z0-9_]+)\.png'", page)
    assert len(shown) >= 15
    assert shown == [s for s in stems if s in shown]
