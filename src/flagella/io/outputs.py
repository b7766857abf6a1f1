"""Staged output folders: a set of files written all or nothing.

Files are first written into a staging folder beside the output folder and moved into
place only when all of them are complete, so an error never leaves a half-written set.
Staging folders are named ``.OUT.staging-PID-HOST-XXXX`` (PID the writing process, HOST a tag
of its machine); the next run removes those of processes of this machine that no longer exist
(:func:`flagella.io.atomic.sweep_stale`), and the command line turns SIGTERM into an
exception so that a terminated run removes its own. What ``flagella analyze`` writes into
such a folder is :func:`flagella.report.outputs.write_analysis_outputs` (it needs tracking
and report, which lie above ``io``).
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np

from flagella.io.atomic import STAGE_TAG, owner_tag, sweep_stale

__all__ = ["staged_output_dir", "sweep_stale", "remove_previous", "timeseries_table",
           "ANALYSIS_FILES", "steering_table"]

#: What one ``analyze`` run owns in its output folder (patterns relative to it).
ANALYSIS_FILES = ("summary.json", "timeseries.csv", "steering.csv", "results.nc",
                  "report.html", "figures/*", "tracking/*")


def remove_previous(out_dir: str | os.PathLike, patterns: Iterable[str], *,
                    keep: Iterable[str] = ()) -> list[Path]:
    """Remove the files of an earlier run: those under ``out_dir`` matching ``patterns``
    (relative glob patterns, e.g. ``"figures/*"``) except the relative paths in ``keep``.

    Used so that one folder never holds two runs' files side by side.
    """
    out = Path(out_dir)
    if not out.is_dir():
        return []
    keep = {str(k) for k in keep}
    pats = tuple(patterns)
    removed = []
    for f in sorted(out.rglob("*")):
        if f.is_dir():
            continue
        rel = f.relative_to(out).as_posix()
        if rel in keep or not any(fnmatch.fnmatch(rel, p) for p in pats):
            continue
        f.unlink(missing_ok=True)
        removed.append(f)
    for d in sorted((d for d in out.rglob("*") if d.is_dir()), reverse=True):
        with contextlib.suppress(OSError):
            if not any(d.iterdir()):
                d.rmdir()
    return removed


@contextlib.contextmanager
def staged_output_dir(out_dir: str | os.PathLike, *,
                      replaces: Iterable[str] | None = None) -> Iterator[Path]:
    """Yield a staging folder; on success move its contents into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Final folder (created when missing).
    replaces : iterable of str, optional
        Patterns (relative to ``out_dir``) of an earlier run's files: those not rewritten
        by this run are removed on success, so that the folder holds one run's files only.
        Default: existing files that are not rewritten are kept.

    Rewritten files are replaced file by file with ``os.replace``. On an exception (SIGTERM
    included, see :mod:`flagella.cli.main`) nothing in ``out_dir`` changes and the staging
    folder is removed; leftovers of killed processes are removed on the next call.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    sweep_stale(out.parent)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}{STAGE_TAG}{owner_tag()}-",
                                  dir=out.parent))
    try:
        yield stage
        with _signals_deferred():  # the move is not interrupted half-way by SIGTERM/Ctrl-C
            out.mkdir(parents=True, exist_ok=True)
            written = {src.relative_to(stage).as_posix() for src in stage.rglob("*")
                       if not src.is_dir()}
            if replaces is not None:
                remove_previous(out, replaces, keep=written)
            for src in sorted(stage.rglob("*")):
                dst = out / src.relative_to(stage)
                if src.is_dir():
                    dst.mkdir(parents=True, exist_ok=True)
                else:
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(src, dst)
    finally:
        with _signals_deferred():
            shutil.rmtree(stage, ignore_errors=True)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGTERM and SIGINT until the block is done (they are delivered right after)."""
    import signal
    import threading

    sigs = {signal.SIGTERM, signal.SIGINT}
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def steering_table(result):  # -> pandas.DataFrame or None
    """Per window of whole beats of steering over time (``result.steering``): its span and
    beat rate, the measured Ω (Hz) with its standard error, Ω per beat, each driver (a
    complex driver as its real and imaginary part, a slow driver as its level and rate) and
    each driver's least-squares fit as Ω (Hz); None without steering."""
    import pandas as pd

    st = getattr(result, "steering", None)
    if st is None:
        return None
    w = st.windows
    span = w.span_s
    cols: dict = {"time_s": w.time_s, "start_s": span[:, 0], "end_s": span[:, 1],
                  "beat_hz": w.beat_hz, "rotation_hz": st.rotation_hz,
                  "rotation_se_hz": st.rotation_se_hz, "rotation_per_beat": st.response}
    for name, x in st.drivers.items():
        x = np.asarray(x)
        if np.iscomplexobj(x):
            cols[f"{name}_re"], cols[f"{name}_im"] = x.real, x.imag
        elif x.ndim == 2:
            cols[name], cols[f"{name}_rate_per_s"] = x[:, 0], x[:, 1]
        else:
            cols[name] = x
        cols[f"{name}_fit_hz"] = st.fitted_hz(name)
    return pd.DataFrame(cols)


def timeseries_table(result):  # -> pandas.DataFrame
    """Per-window quantities: time_s, fundamental, rotation and harmonics at every s0."""
    import pandas as pd

    specs = result.spectrograms
    ref = specs[result.reference_s0_um]
    cols: dict = {"time_s": ref.time_s, "fundamental_hz": ref.fundamental_hz}
    beat = getattr(result, "beat", None)
    if beat is not None:  # f(t) averaged over each window (= fundamental_hz, its demodulator)
        cols["beat_frequency_hz"] = ref.fundamental_hz
    if result.rotation_at_windows_hz is not None:
        cols["rotation_hz"] = result.rotation_at_windows_hz
        cols["rotation_over_beat"] = result.rotation_at_windows_hz / ref.fundamental_hz
    phi0 = result.correlation.phi0_rad if result.correlation is not None else np.nan
    for s0, sp in specs.items():
        tag = f"s{s0:g}um"
        cols[f"fundamental_hz_{tag}"] = sp.fundamental_hz
        cols[f"c0_per_um_{tag}"] = sp.c0
        cols[f"c1_per_um_{tag}"] = sp.c1
        cols[f"c2_per_um_{tag}"] = sp.c2
        cols[f"phase_rad_{tag}"] = sp.phase_rad
        cols[f"phase_local_rad_{tag}"] = sp.phase_local_rad
        for name, col in (("c1_se", "c1_se_per_um"), ("c2_se", "c2_se_per_um"),
                          ("phase_se_rad", "phase_se_rad")):  # per-window standard errors
            if getattr(sp, name, None) is not None:
                cols[f"{col}_{tag}"] = getattr(sp, name)
        cols[f"second_harmonic_intensity_per_um_{tag}"] = sp.c2 * np.sin(sp.phase_rad + phi0)
    return pd.DataFrame(cols)
