"""A second process that draws figures: the tracking's contact sheet (the overlay GIF is
drawn here), or a report's figures, shared between the two processes.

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

A batch (:meth:`FigureProcess.map`: a report's figures) sends its function and data once;
the two processes then take the next figure from a counter they share until none is left,
so that they finish together, and the caller receives every figure's result in order.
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


def _draw_images(job) -> tuple[bytes, bytes]:
    """The contact sheet and the overlay GIF drawn into memory: (PNG, GIF) bytes."""
    import io

    from flagella.tracking.figures import _contact_sheet, _overlay_gif, sheet_frames

    (inp,) = job
    n = len(sheet_frames(inp.recording.n_frames, inp.snapshots))
    png, gif = io.BytesIO(), io.BytesIO()
    _contact_sheet(inp, png, prepared=_PREPARED.pop(n, None))
    _overlay_gif(inp, gif)
    return png.getvalue(), gif.getvalue()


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


def _run_batch(conn, counter, fn, n, context) -> None:  # pragma: no cover - forked
    """Draw items ``fn(context, k)`` of a batch, taking the next ``k`` from the counter
    both processes share, until none is left; send back ``{k: result}``."""
    out = {}
    while (k := _take(counter)) < n:
        out[k] = fn(context, k)
    conn.send(("batch", out))


def _take(counter) -> int:
    with counter.get_lock():
        k = counter.value
        counter.value = k + 1
    return k


def _serve(conn, counter, warm: bool, first=None) -> None:  # pragma: no cover - forked
    """The drawing process: warm up (or run ``first``, the job it was forked with), then
    run each job sent until None (or EOF)."""
    if warm:
        try:
            _warm_up()
        except BaseException:  # noqa: BLE001 - the drawing itself will report it
            pass
    if first is not None:
        _run_job(conn, counter, first)
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        _run_job(conn, counter, job)


def _run_job(conn, counter, job) -> None:  # pragma: no cover - runs in the fork
    """Run one job (a batch, a drawing into memory or a contact sheet into its file) and
    send back its answer, or the exception it raised."""
    try:
        if job[0] == "batch":
            _run_batch(conn, counter, *job[1:])
        elif job[0] == "images":
            conn.send(_draw_images(job[1:]))
        else:
            _draw(job[1:])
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

    Two kinds of work:

    * the tracking's figures: :meth:`draw` hands it a result's contact sheet (the GIF is
      drawn here), :meth:`wait` waits for it;
    * a batch of figures both processes draw (a report's): :meth:`drawing_batch` forks
      the process with ``fn`` and its ``context``; both processes then take the next item
      from a counter they share (:meth:`take` here) until none is left, so that they end
      together whatever each figure costs; :meth:`finish_batch` returns every item's
      result.

    :meth:`close` (or ``with``) ends it.

    Parameters
    ----------
    warm_up : bool
        Rehearse the tracking's contact sheet and make its panels while idle (what
        ``flagella track`` draws at its end); False for a process that draws other
        figures.
    fork : bool
        False: no second process, everything drawn here (for a caller whose other core
        is busy drawing already, as ``analyze``'s while the report's figures are drawn).

    :meth:`drawing_images` and :meth:`drawing_batch` fork a process that starts on its
    work at once, with the data it draws inherited by the fork rather than sent through
    the pipe (the overlay GIF's 50 frames are 26 MB).
    """

    def __init__(self, *, warm_up: bool = True, fork: bool = True, _job=None) -> None:
        self.proc = None
        self.conn = None
        self._pending: str | None = None  # "sheet" or "images" handed over
        self._gif = None
        self._batch = None
        self._local = True
        self._next = 0
        self._counter = None
        if fork and _can_fork():
            ctx = mp.get_context("fork")
            self._counter = ctx.Value("q", 0)
            self.conn, child = ctx.Pipe(duplex=True)
            self.proc = ctx.Process(target=_serve,
                                    args=(child, self._counter, warm_up, _job),
                                    daemon=True, name="flagella-figures")
            self.proc.start()
            child.close()

    @classmethod
    def drawing_images(cls, result) -> FigureProcess | None:
        """A process forked now to draw ``result``'s contact sheet and overlay GIF into
        memory (as :meth:`draw_in_memory`, the data inherited, not sent);
        :meth:`drawn_images` returns them. None where this process cannot fork."""
        if not _can_fork():
            return None
        proc = cls(warm_up=False, _job=("images", FigureInput.of(result)))
        proc._pending = "images"
        return proc

    @classmethod
    def drawing_batch(cls, fn, n: int, context) -> FigureProcess:
        """A process forked now on a batch of ``n`` items ``fn(context, k)``, ``fn`` and
        ``context`` inherited by the fork (not sent); draw this process's share with
        :meth:`take`, then :meth:`finish_batch`. Where this process cannot fork, the whole
        batch is left to :meth:`take` here."""
        job = ("batch", fn, int(n), context)
        proc = cls(warm_up=False, _job=job if _can_fork() else None)
        proc._batch = job[1:]
        proc._local = not proc._alive()
        return proc

    def _alive(self) -> bool:
        return self.proc is not None and self.proc.is_alive()

    def draw(self, result, sheet: Path, gif: Path) -> None:
        """Draw ``result``'s contact sheet into ``sheet`` (there, or here at once) and its
        overlay into ``gif`` (here, in :meth:`wait`: PIL, a tenth of a second, so that
        both cores draw at the end)."""
        inp = FigureInput.of(result)
        if not self._alive():
            _draw((inp, str(sheet)))
            _draw_gif((inp, str(gif)))
            return
        self.conn.send(("sheet", FigureInput.of(result, sheet_only=True), str(sheet)))
        self._pending = "sheet"
        self._gif = (inp, str(gif))

    def draw_in_memory(self, result) -> bool:
        """Hand ``result``'s contact sheet and overlay GIF to the drawing process, to be
        drawn into memory while this process goes on (for a caller that does not know
        yet where they go: ``flagella analyze VIDEO`` analyses the recording meanwhile);
        :meth:`drawn_images` returns them. False (nothing handed over) where there is no
        drawing process or it is busy."""
        if not self._alive() or self._pending or self._batch is not None:
            return False
        self.conn.send(("images", FigureInput.of(result)))
        self._pending = "images"
        return True

    def drawn_images(self) -> tuple[bytes, bytes]:
        """The (PNG, GIF) bytes :meth:`draw_in_memory` handed over; raise what the
        drawing raised."""
        if self._pending != "images":
            raise RuntimeError("no images were handed to the drawing process")
        self._pending = None
        return self._receive()

    def wait(self) -> None:
        """Draw the overlay GIF here, then wait for the contact sheet :meth:`draw` handed
        over; raise what either drawing raised."""
        if self._pending != "sheet":
            return
        self._pending = None
        gif, self._gif = self._gif, None
        try:
            _draw_gif(gif)
        finally:
            self._receive()

    def _receive(self):
        """The drawing process's answer (raised here when it is an exception)."""
        try:
            msg = self.conn.recv()
        except (EOFError, OSError):
            msg = RuntimeError("the process drawing the figures died (exit code "
                               f"{self.proc.exitcode})")
        if isinstance(msg, BaseException):
            raise msg
        return msg

    # -------------------------------------------------------------- batches
    def take(self):
        """The indices of the current batch left for this process, one at a time (each
        item is drawn by exactly one of the two)."""
        n = self._batch[1]
        while True:
            if self._local:
                k, self._next = self._next, self._next + 1
            else:
                k = _take(self._counter)
            if k >= n:
                return
            yield k

    def finish_batch(self, mine: dict | None = None) -> dict:
        """Every item's result, ``{k: fn(context, k)}``: ``mine`` (those drawn here with
        :meth:`take`) and the drawing process's; raise what it raised."""
        out = dict(mine or {})
        try:
            if not self._local:
                _, theirs = self._receive()
                out.update(theirs)
        finally:
            self._batch = None
        return out

    def abort(self) -> None:
        """End the drawing process now, whatever it is drawing (after an error here: the
        files it was writing are left to the caller's staging folder to remove)."""
        if self.proc is None:
            return
        self.proc.terminate()
        self.proc.join(timeout=10)
        self.conn.close()
        self.proc = None
        self._pending = None
        self._batch = None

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
