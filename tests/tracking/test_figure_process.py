"""The drawing process of the tracking figures: what it draws is what drawing in place
draws, byte for byte, with its panels made ahead and only the contact sheet's frames
sent to it."""

import multiprocessing as mp

import pytest
from tests._fresh import rerun_where_fork_is_unsafe

from flagella.tracking import figure_process as fp
from flagella.tracking import figures


def test_a_sheet_drawn_into_panels_made_ahead_is_the_same_image(default_tracked, tmp_path):
    result = default_tracked[0]
    inp = fp.FigureInput.of(result)
    n = len(figures.sheet_frames(result.recording.n_frames, result.snapshots))
    assert n == 12
    figures._contact_sheet(inp, tmp_path / "here.png")
    figures._contact_sheet(inp, tmp_path / "ahead.png", prepared=figures.sheet_axes(n))
    assert (tmp_path / "ahead.png").read_bytes() == (tmp_path / "here.png").read_bytes()


def test_the_drawing_process_draws_what_drawing_here_draws(default_tracked, tmp_path,
                                                           monkeypatch, request):
    if "fork" not in mp.get_all_start_methods():
        pytest.skip("the drawing process needs the fork start method")
    if rerun_where_fork_is_unsafe(request):
        return
    result = default_tracked[0]
    with fp.FigureProcess() as proc:
        assert proc.proc is not None
        proc.draw(result, tmp_path / "sheet.png", tmp_path / "overlay.gif")
        proc.wait()
    monkeypatch.setattr(fp, "_can_fork", lambda: False)
    here = fp.FigureProcess()
    assert here.proc is None
    here.draw(result, tmp_path / "sheet_here.png", tmp_path / "overlay_here.gif")
    here.wait()
    assert (tmp_path / "sheet.png").read_bytes() == (tmp_path / "sheet_here.png").read_bytes()
    assert (tmp_path / "overlay.gif").read_bytes() == \
        (tmp_path / "overlay_here.gif").read_bytes()


def test_only_the_sheets_frames_are_sent(default_tracked):
    result = default_tracked[0]
    assert len(result.snapshots) > 50  # the GIF's first 50 frames and the sheet's 12
    sent = fp.FigureInput.of(result, sheet_only=True)
    assert sorted(sent.snapshots) == figures.sheet_frames(result.recording.n_frames,
                                                          result.snapshots)
    assert len(sent.snapshots) == 12


def test_a_process_that_does_not_fork_draws_here(default_tracked, tmp_path):
    """``FigureProcess(fork=False)`` (``analyze``'s tracking figures, drawn while the other
    core draws the report): no second process, the same files."""
    result = default_tracked[0]
    here = fp.FigureProcess(fork=False)
    assert here.proc is None
    here.draw(result, tmp_path / "a.png", tmp_path / "a.gif")
    here.wait()
    figures._contact_sheet(fp.FigureInput.of(result), tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert (tmp_path / "a.gif").is_file()
