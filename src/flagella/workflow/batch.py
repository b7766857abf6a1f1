"""Many recordings analysed into one folder: robust, resumable, with population outputs.

* One input that cannot be read or analysed is a ``failed`` row of the population table
  (with its error message); the other inputs are finished.
* Each finished recording leaves ``OUT/NAME/batch.json`` with a key made of the input's
  absolute path, size, modification time and the analysis options; a rerun (after a kill,
  say) reuses every recording whose key still matches and redoes only the others.
* A folder of a recording that failed holds no earlier run's results; population files of an
  earlier run that this one does not rewrite are removed; leftovers of killed workers are
  swept at the end.
* ``workers=1`` (without ``scheduler``) runs the recordings one after the other in this
  process, without a Dask cluster.

Writes ``population.csv``/``.json``/``.png``, ``population_modes.png``, ``report.html``
(:mod:`flagella.analysis.population`) and the merged table ``cells.csv``/``cells.xlsx``
(:mod:`flagella.workflow.tables`). Folder names: :func:`flagella.workflow.naming.output_names`.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from flagella.errors import FlagellaError

__all__ = ["analyze_batch", "input_key", "finished_summary", "POPULATION_FILES",
           "RECORDING_FILES"]

#: Population-level files of a batch (removed when a run does not rewrite them).
POPULATION_FILES = ("population.csv", "population.json", "population.png",
                    "population_modes.png", "report.html", "cells.csv", "cells.xlsx")
#: What a recording's folder holds after a batch.
RECORDING_FILES = ("summary.json", "timeseries.csv", "results.nc", "report.html",
                   "figures/*", "tracking/*", "batch.json")
#: Options that do not change a recording's results (left out of the resume key).
_NOT_IN_KEY = {"quiet"}


def _say(quiet: bool, msg: str) -> None:
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def input_key(path: str | os.PathLike, options: Mapping) -> str:
    """Identity of one recording's analysis: input path, size, mtime and the options."""
    p = Path(path).absolute()
    try:
        st = p.stat()
        ident = [str(p), st.st_size, st.st_mtime_ns]
    except OSError:
        ident = [str(p), None, None]
    opts = {k: v for k, v in sorted(options.items()) if k not in _NOT_IN_KEY}
    blob = json.dumps({"input": ident, "options": opts}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()


def finished_summary(folder: Path, key: str) -> dict | None:
    """The summary of a recording finished with this key in ``folder``, or None."""
    try:
        done = json.loads((folder / "batch.json").read_text(encoding="utf-8"))
        if not isinstance(done, dict) or done.get("key") != key:
            return None
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        if not (folder / "results.nc").is_file() or not isinstance(summary, dict):
            return None
        return summary
    except (OSError, ValueError):
        return None


def _run_one(worker: Callable, path: str, out: str, options: Mapping, key: str) -> dict:
    """Analyse one input; every failure becomes ``{"error": message}``."""
    from flagella.io.atomic import write_json
    from flagella.io.outputs import remove_previous

    try:
        summary = worker(path, out, options)
        write_json(Path(out) / "batch.json", {"key": key, "input": str(Path(path).absolute())})
        return summary
    except FlagellaError as exc:
        msg = str(exc)
    except MemoryError:
        msg = f"{path}: out of memory"
    except Exception as exc:  # noqa: BLE001 - a batch must survive any one input
        msg = f"{path}: unexpected {exc.__class__.__name__}: {exc}"
    remove_previous(out, RECORDING_FILES)
    return {"error": msg}


#: Options that concern one kind of input only: a video's (it is tracked first), a
#: kymograph's; in a batch they apply to the inputs of that kind (refused when none is).
_VIDEO_ONLY = {"pixel_size_um": None, "invert": False, "y_axis": "up"}
_KYMOGRAPH_ONLY = {"flip_sign": False, "kymograph_ds_um": None}
#: Suffixes of files that always hold midlines (positions), never a kymograph.
_MIDLINE_SUFFIXES = (".csv", ".xyz", ".txt")


def options_for(path: str | os.PathLike, options: Mapping) -> dict:
    """The options of one batch member: a video's options left out for a file that is not a
    video, a kymograph's for a midline file (so that a folder of both kinds can be given
    ``--pixel-size-um`` for its videos)."""
    from flagella.workflow.inputs import is_video

    opts = dict(options)
    drop = {} if is_video(path) else dict(_VIDEO_ONLY)
    if Path(path).suffix.lower() in _MIDLINE_SUFFIXES:
        drop.update(_KYMOGRAPH_ONLY)
    for k, default in drop.items():
        if k in opts:
            opts[k] = default
    return opts


def _run_all(todo, results, worker, options, *, workers, scheduler, quiet) -> None:
    """Run ``todo`` (path, out, name, key) in this process or on Dask; fill ``results``."""

    def report(k: int, name: str) -> None:
        r = results[name]
        status = "failed: " + r["error"] if "error" in r else "done"
        _say(quiet, f"[{k}/{len(todo)}] {name}: {status}")

    if workers == 1 and not scheduler:
        for k, (p, o, name, key) in enumerate(todo, 1):
            results[name] = _run_one(worker, p, o, options_for(p, options), key)
            report(k, name)
        return
    from dask.distributed import as_completed

    from flagella.distributed import dask_client

    with dask_client(scheduler=scheduler, n_workers=workers, max_workers=len(todo)) as client:
        # absolute paths: a cluster's workers run in folders of their own (docs/cluster.md)
        futs = {client.submit(_run_one, worker, str(Path(p).absolute()),
                              str(Path(o).absolute()), options_for(p, options), key,
                              pure=False): name
                for p, o, name, key in todo}
        for k, fut in enumerate(as_completed(futs), 1):
            try:
                results[futs[fut]] = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker, say
                results[futs[fut]] = {"error": f"worker failed: {exc.__class__.__name__}: {exc}"}
            report(k, futs[fut])


def _population_outputs(out: Path, names, summaries, inputs, *, quiet: bool):
    """population.*, report.html, cells.csv/.xlsx; returns the population table.

    Each file is written on its own: one that cannot be (a figure of identical values, a
    writer that is not installed) is left out with a warning that says why, and the others
    are written. The population table is always written.
    """
    from flagella.analysis.population import population_table
    from flagella.io.atomic import atomic_path
    from flagella.io.outputs import remove_previous
    from flagella.workflow.tables import cells_table, write_cells

    warn = _warner(quiet)
    table = population_table(summaries, names)
    with atomic_path(out / "population.csv") as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    written = ["population.csv"]
    steps = [("population.json", lambda: _write_summary(out, table)),
             ("cells.csv", lambda: write_cells(cells_table(summaries, names, inputs), out,
                                               warn=warn))]
    ok = [n for n, sm in zip(names, summaries, strict=True) if "error" not in sm]
    (out / "population_modes.png").unlink(missing_ok=True)
    if ok:
        steps += [("population.png", lambda: _population_png(table, out)),
                  ("population_modes.png", lambda: _modes_png(out, names, summaries, ok)),
                  ("report.html", lambda: _population_report(table, out))]
    for name, step in steps:
        try:
            got = step()
        except (ValueError, FloatingPointError, OverflowError, ImportError, FlagellaError,
                KeyError, TypeError) as exc:
            warn(f"{name} not written ({exc.__class__.__name__}: {exc}); the other "
                 "population files are")
            continue
        if isinstance(got, list):  # the cells files written
            written += got
        elif got is not False:
            written.append(name)
    remove_previous(out, POPULATION_FILES, keep=written)
    return table


def _warner(quiet: bool):
    if quiet:
        return lambda m: None
    return lambda m: print(f"flagella analyze: warning: {m}", file=sys.stderr, flush=True)


def _write_summary(out: Path, table) -> dict:
    from flagella.analysis.population import population_summary
    from flagella.io.atomic import write_json

    pop = population_summary(table)
    write_json(out / "population.json", pop)
    return pop


def _population_png(table, out: Path) -> bool:
    from flagella.analysis.population import _population_figure

    _population_figure(table, out / "population.png")
    return True


def _modes_png(out: Path, names, summaries, ok) -> bool:
    """population_modes.png (two cells or more); False when not drawn."""
    from flagella.analysis.population import _mode_collapse_figure

    if len(ok) < 2:
        return False
    by_name = dict(zip(names, summaries, strict=True))
    _mode_collapse_figure([out / n / "results.nc" for n in ok], [by_name[n] for n in ok],
                          out / "population_modes.png")
    return (out / "population_modes.png").exists()


def _population_report(table, out: Path) -> bool:
    from flagella.analysis.population import population_summary
    from flagella.report.html import write_population_report

    write_population_report(table, population_summary(table), out)
    return True


def analyze_batch(inputs: Sequence[str | os.PathLike], out_dir: str | os.PathLike, *,
                  options: Mapping | None = None, workers: int | None = None,
                  scheduler: str | None = None, quiet: bool = False,
                  worker: Callable | None = None):
    """Analyse every input into ``out_dir/<name>/`` and write the population outputs.

    Parameters
    ----------
    inputs : sequence of paths
        Recordings (folders already expanded, :func:`flagella.workflow.inputs.expand_inputs`).
    out_dir : path
    options : mapping, optional
        Keyword options of :func:`flagella.workflow.analysis.analyze` plus ``report``; part
        of each recording's resume key.
    workers : int, optional
        Local Dask workers (default: the cores, at most one per input); 1 without
        ``scheduler``: one after the other in this process.
    scheduler : str, optional
        Address of a running Dask scheduler.
    quiet : bool
        No progress lines.
    worker : callable(path, out, options) -> summary dict, optional
        Analysis of one input (default :func:`~flagella.workflow.analysis.analyze_to_folder`).

    Returns
    -------
    pandas.DataFrame
        The population table (also ``population.csv``), one row per input, in input order,
        with ``status`` ``ok`` or ``failed`` and the ``error``.
    """
    from flagella.io.atomic import sweep_stale
    from flagella.workflow.analysis import analyze_to_folder
    from flagella.workflow.naming import output_names
    from flagella.workflow.tables import missing_excel_writer

    worker = worker or analyze_to_folder
    options = dict(options or {})
    missing = missing_excel_writer()
    if missing:  # told before the work, and again where the table is written
        _warner(quiet)(missing)
    run_opts = {**options, "quiet": quiet}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = output_names(inputs)
    results: dict[str, dict] = {}
    todo = []
    for p, name in zip(inputs, names, strict=True):
        key = input_key(p, options_for(p, options))
        prev = finished_summary(out / name, key)
        if prev is not None:
            results[name] = prev
            _say(quiet, f"{name}: finished in an earlier run, kept")
        else:
            todo.append((str(p), str(out / name), name, key))
    try:
        if todo:
            _run_all(todo, results, worker, run_opts, workers=workers, scheduler=scheduler,
                     quiet=quiet)
    finally:
        sweep_stale(out, recursive=True)
    return _population_outputs(out, names, [results[n] for n in names], inputs, quiet=quiet)
