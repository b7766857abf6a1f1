"""A second process that draws the tracking's contact sheet and overlay GIF.

The drawing (matplotlib, PIL) runs beside the writing of the data files, on the other
core. Started early — :func:`start_figure_process` before the recording is tracked, as
``flagella track`` does — the process imports matplotlib while this one imports and
starts the tracker, so that at the end only the drawing is left; started by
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
    def of(cls, result) -> FigureInput:
        """The drawing's part of a tracking result (of its quality table the columns the
        contact sheet reads, as arrays: the drawing process need not import pandas)."""
        q = result.quality
        table = {"tracked": np.asarray(q["tracked"], dtype=bool),
                 "reason": np.asarray(q["reason"], dtype=object)}
        return cls(recording=result.recording, quality=table, snapshots=result.snapshots,
                   summary_line=result.summary())

    def summary(self) -> str:
        """The result's one-line summary (the contact sheet's title)."""
        return self.summary_line


def _draw(job) -> None:
    from flagella.tracking.figures import _contact_sheet, _overlay_gif

    inp, sheet, gif = job
    _contact_sheet(inp, Path(sheet))
    _overlay_gif(inp, Path(gif))


def _warm_up() -> None:
    """Import what the drawing uses (while the parent tracks)."""
    from matplotlib import patheffects  # noqa: F401
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    from matplotlib.figure import Figure  # noqa: F401
    from matplotlib.lines import Line2D  # noqa: F401
    from PIL import Image, ImageDraw  # noqa: F401

    import flagella.tracking.figures  # noqa: F401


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
    from flagella.tracking.processes import fork_is_safe

    return fork_is_safe() and not mp.current_process().daemon


class FigureProcess:
    """The drawing process (or, where this process cannot fork, drawing in place).

    Use :meth:`draw` to hand it a result's figures, :meth:`wait` for them, :meth:`close`
    (or ``with``) to end it.
    """

    def __init__(self) -> None:
        self.proc = None
        self.conn = None
        self._pending = False
        if _can_fork():
            ctx = mp.get_context("fork")
            self.conn, child = ctx.Pipe(duplex=True)
            self.proc = ctx.Process(target=_serve, args=(child,), daemon=True,
                                    name="flagella-figures")
            self.proc.start()
            child.close()

    def draw(self, result, sheet: Path, gif: Path) -> None:
        """Draw ``result``'s contact sheet into ``sheet`` and overlay into ``gif`` (there,
        or here at once)."""
        job = (FigureInput.of(result), str(sheet), str(gif))
        if self.proc is None or not self.proc.is_alive():
            _draw(job)
            return
        self.conn.send(job)
        self._pending = True

    def wait(self) -> None:
        """Wait for the figures :meth:`draw` handed over; raise what the drawing raised."""
        if not self._pending:
            return
        self._pending = False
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
