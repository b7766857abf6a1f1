"""A second process that draws the tracking's contact sheet (the overlay GIF is drawn here).

The contact sheet (matplotlib) is drawn beside the writing of the data files, on the other
core, while this process writes them and then draws the overlay GIF (PIL, a tenth of a
second). Started early — :func:`start_figure_process` before the recording is tracked, as
``flagella track`` does — the process imports matplotlib and draws a small rehearsal sheet
into memory (a process's first drawing loads fonts and caches: it takes twice as long as
the next) while this one imports and starts the tracker, so that at the end only the
drawing is left; started by
:func:`flagella.tracking.outputs.write_tracking_outputs` itself it still draws beside the
data files. Where this process cannot fork (no ``fork`` start method, or a daemonic worker
process, which may not have children) the figures are drawn here, one after the other.

What the drawing needs travels through a pipe as :class:`FigureInput` (the recording, the
quality table, the snapshots, the summary line): the drawing process never loads the
tracker. An error there is raised by :meth:`FigureProcess.wait` in the caller.
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["FigureInput", "FigureProcess", "start_figure_process"]


@dataclass
class FigureInput:
    """What the contact sheet and the GIF draw: a :class:`TrackingResult`'s recording
    (midlines, head, tether, meta), quality columns ``tracked`` and ``reason`` (arrays),
    snapshots (frame → raw image) and :meth:`summary` line."""

    recording: object
    quality: object
    snapshots: dict = field(default_factory=dict, repr=False)
    summary_line: str = ""

    @classmethod
    def of(cls, result, *, sheet_only: bool = False) -> FigureInput:
        """The drawing's part of a tracking result (of its quality table the columns the
        contact sheet reads, as arrays: the drawing process need not import pandas);
        ``sheet_only``: of the snapshots only the contact sheet's frames (what the drawing
        process is sent: 12 frames, not the GIF's 50 more)."""
        from flagella.tracking.figures import sheet_frames

        q = result.quality
        table = {"tracked": np.asarray(q["tracked"], dtype=bool),
                 "reason": np.asarray(q["reason"], dtype=object)}
        snaps = result.snapshots
        if sheet_only:
            snaps = {t: snaps[t] for t in sheet_frames(result.recording.n_frames, snaps)}
        return cls(recording=result.recording, quality=table, snapshots=snaps,
                   summary_line=result.summary())

    def summary(self) -> str:
        """The result's one-line summary (the contact sheet's title)."""
        return self.summary_line


#: The drawing process's contact sheet made ahead, {panel count: (figure, axes)}.
_PREPARED: dict = {}


def _draw(job) -> None:
    from flagella.tracking.figures import _contact_sheet, sheet_frames

    inp, sheet = job
    n = len(sheet_frames(inp.recording.n_frames, inp.snapshots))
    _contact_sheet(inp, Path(sheet), prepared=_PREPARED.pop(n, None))


def _draw_gif(job) -> None:
    from flagella.tracking.figures import _overlay_gif

    inp, gif = job
    _overlay_gif(inp, Path(gif))


def _rehearsal_input() -> FigureInput:
    """A two-frame stand-in for a tracking result: drawing it once loads what the first
    drawing of a figure loads (fonts, glyph caches, the PNG writer)."""
    from types import SimpleNamespace

    mid = np.full((2, 5, 2), np.nan)
    mid[:, :, 0] = np.linspace(5.0, 15.0, 5)
    mid[:, :, 1] = 10.0
    rec = SimpleNamespace(n_frames=2, midlines_um=mid, head_um=mid[:, 0].copy(),
                          tether_um=np.array([4.0, 10.0]),
                          meta={"pixel_size_um": 1.0, "y_axis": "up"})
    frames = np.random.default_rng(0).random((2, 32, 32))
    return FigureInput(recording=rec, quality={"tracked": np.array([True, False]),
                                               "reason": np.array(["", "rehearsal"],
                                                                  dtype=object)},
                       snapshots={0: frames[0], 1: frames[1]}, summary_line="rehearsal")


def _warm_up() -> None:
    """Import what the drawing uses, draw a small contact sheet into memory (a process's
    first drawing takes about twice as long as the next) and make the usual 12-panel
    sheet's figure and panels (a third of the drawing), while the parent tracks."""
    import io

    from flagella.tracking.figures import contact_sheet_figure, sheet_axes

    fig = contact_sheet_figure(_rehearsal_input())
    fig.savefig(io.BytesIO(), format="png", pil_kwargs={"compress_level": 1})
    _PREPARED[12] = sheet_axes(12)


def _serve(conn) -> None:  # pragma: no cover - runs in the forked process
    """The drawing process: warm up, then draw each job sent until None (or EOF)."""
    try:
        _warm_up()
    except BaseException:  # noqa: BLE001 - the drawing itself will report it
        pass
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        try:
            _draw(job)
            conn.send(None)
        except BaseException as exc:  # noqa: BLE001 - sent to the parent, raised there
            try:
                conn.send(exc)
            except Exception:  # noqa: BLE001 - an exception that does not pickle
                conn.send(RuntimeError(f"{type(exc).__name__}: {exc}"))


def _can_fork() -> bool:
    return "fork" in mp.get_all_start_methods() and not mp.current_process().daemon


class FigureProcess:
    """The drawing process (or, where this process cannot fork, drawing in place).

    Use :meth:`draw` to hand it a result's figures, :meth:`wait` for them, :meth:`close`
    (or ``with``) to end it.
    """

    def __init__(self) -> None:
        self.proc = None
        self.conn = None
        self._pending = False
        self._gif = None
        if _can_fork():
            ctx = mp.get_context("fork")
            self.conn, child = ctx.Pipe(duplex=True)
            self.proc = ctx.Process(target=_serve, args=(child,), daemon=True,
                                    name="flagella-figures")
            self.proc.start()
            child.close()

    def draw(self, result, sheet: Path, gif: Path) -> None:
        """Draw ``result``'s contact sheet into ``sheet`` (there, or here at once) and its
        overlay into ``gif`` (here, in :meth:`wait`: PIL, a tenth of a second, so that
        both cores draw at the end)."""
        inp = FigureInput.of(result)
        if self.proc is None or not self.proc.is_alive():
            _draw((inp, str(sheet)))
            _draw_gif((inp, str(gif)))
            return
        self.conn.send((FigureInput.of(result, sheet_only=True), str(sheet)))
        self._pending = True
        self._gif = (inp, str(gif))

    def wait(self) -> None:
        """Draw the overlay GIF here, then wait for the contact sheet :meth:`draw` handed
        over; raise what either drawing raised."""
        if not self._pending:
            return
        self._pending = False
        gif, self._gif = self._gif, None
        try:
            _draw_gif(gif)
        finally:
            self._receive()

    def _receive(self) -> None:
        """The drawing process's answer: None, or the exception it raised (raised here)."""
        try:
            err = self.conn.recv()
        except (EOFError, OSError):
            err = RuntimeError("the process drawing the tracking figures died (exit code "
                               f"{self.proc.exitcode})")
        if err is not None:
            raise err

    def close(self) -> None:
        """End the drawing process."""
        if self.proc is None:
            return
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(timeout=10)
        if self.proc.is_alive():  # pragma: no cover - defensive
            self.proc.terminate()
        self.conn.close()
        self.proc = None

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def start_figure_process() -> FigureProcess:
    """Start the drawing process now (before tracking: it imports meanwhile)."""
    return FigureProcess()
