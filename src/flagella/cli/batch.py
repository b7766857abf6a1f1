"""The batch driver of ``flagella analyze IN1 IN2 ...``: robust and resumable.

* One input that cannot be read or analysed is a ``failed`` row of the population table
  (with its error message); the other inputs are finished, and the command exits 2 at the
  end.
* Each finished recording leaves ``OUT/NAME/batch.json`` with a key made of the input's
  absolute path, size, modification time and the analysis options; a rerun (after a kill,
  say) reuses every recording whose key still matches and redoes only the others.
* A folder of a recording that failed now holds no earlier run's results; population files
  of an earlier run that this one does not rewrite are removed; leftovers of killed workers
  are swept at the end.
* ``--workers 1`` (without ``--scheduler``) runs the recordings one after the other in this
  process, without a Dask cluster.

The population statistics, figures and report are those of :mod:`flagella.analysis.population`.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from flagella.errors import FlagellaError
from flagella.io.atomic import atomic_path, write_json

__all__ = ["analyze_batch", "batch_names", "input_key"]

#: Options of ``analyze`` that do not change a recording's results.
_NOT_IN_KEY = {"inputs", "out", "quiet", "workers", "scheduler", "func", "command"}
#: Population-level files of a batch (removed when a run does not rewrite them).
POPULATION_FILES = ("population.csv", "population.json", "population.png",
                    "population_modes.png", "report.html")
#: What a recording's folder holds after a batch.
RECORDING_FILES = ("summary.json", "timeseries.csv", "results.nc", "report.html",
                   "figures/*", "tracking/*", "batch.json")


def _warn(quiet: bool, msg: str) -> None:
    print(f"flagella analyze: warning: {msg}", file=sys.stderr, flush=True)


def batch_names(inputs: Sequence[str | os.PathLike]) -> list[str]:
    """Unique folder names for the inputs (file stem; the parent folder's name for the
    generic stems ``curvature``/``midlines``; ``_2``, ``_3``... for repeats)."""
    names, seen = [], set()
    for p in inputs:
        p = Path(p)
        stem = p.stem if p.stem not in ("curvature", "midlines") else p.parent.name
        name, i = stem or "input", 1
        while name in seen:
            i += 1
            name = f"{stem}_{i}"
        seen.add(name)
        names.append(name)
    return names


def input_key(path: str | os.PathLike, args) -> str:
    """Identity of one recording's analysis: input path, size, mtime and the options."""
    p = Path(path).absolute()
    try:
        st = p.stat()
        ident = [str(p), st.st_size, st.st_mtime_ns]
    except OSError:
        ident = [str(p), None, None]
    opts = {k: v for k, v in sorted(vars(args).items()) if k not in _NOT_IN_KEY}
    blob = json.dumps({"input": ident, "options": opts}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()


def _finished(folder: Path, key: str) -> dict | None:
    """The summary of a finished recording with this key, or None."""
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


def _run_one(worker: Callable, path: str, out: str, args, key: str) -> dict:
    """Analyse one input; every failure becomes ``{"error": message}``."""
    from flagella.io.outputs import remove_previous

    try:
        summary = worker(path, out, args)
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


def analyze_batch(inputs: Sequence[str | os.PathLike], out_dir: str | os.PathLike, args, *,
                  worker: Callable):
    """Analyse every input into ``out_dir/<name>/`` and write the population outputs.

    Parameters
    ----------
    inputs : sequence of paths
    out_dir : path
    args : argparse.Namespace
        Options of ``flagella analyze`` (``scheduler``, ``workers``, ``quiet``...).
    worker : callable(path, out, args) -> summary dict
        Analysis of one input (run on the workers).

    Returns
    -------
    pandas.DataFrame
        The population table (also ``population.csv``), one row per input, in input order,
        with ``status`` ``ok`` or ``failed`` and the ``error``.
    """
    from flagella.analysis.population import (
        _mode_collapse_figure,
        _population_figure,
        population_summary,
        population_table,
    )
    from flagella.io.outputs import remove_previous, sweep_stale

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = batch_names(inputs)
    quiet = getattr(args, "quiet", False)
    results: dict[str, dict] = {}
    todo = []
    for p, name in zip(inputs, names, strict=True):
        key = input_key(p, args)
        prev = _finished(out / name, key)
        if prev is not None:
            results[name] = prev
            if not quiet:
                print(f"{name}: finished in an earlier run, kept", file=sys.stderr, flush=True)
        else:
            todo.append((str(p), str(out / name), name, key))

    def report(k: int, name: str) -> None:
        r = results[name]
        if not quiet:
            status = "failed: " + r["error"] if "error" in r else "done"
            print(f"[{k}/{len(todo)}] {name}: {status}", file=sys.stderr, flush=True)

    try:
        if todo and getattr(args, "workers", None) == 1 and not getattr(args, "scheduler", None):
            for k, (p, o, name, key) in enumerate(todo, 1):
                results[name] = _run_one(worker, p, o, args, key)
                report(k, name)
        elif todo:
            from dask.distributed import as_completed

            from flagella.distributed import dask_client

            with dask_client(scheduler=getattr(args, "scheduler", None),
                             n_workers=getattr(args, "workers", None),
                             max_workers=len(todo)) as client:
                futs = {client.submit(_run_one, worker, p, o, args, key, pure=False): name
                        for p, o, name, key in todo}
                for k, fut in enumerate(as_completed(futs), 1):
                    try:
                        results[futs[fut]] = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a lost worker, say
                        results[futs[fut]] = {"error": f"worker failed: "
                                              f"{exc.__class__.__name__}: {exc}"}
                    report(k, futs[fut])
    finally:
        sweep_stale(out, recursive=True)
    summaries = [results[n] for n in names]
    table = population_table(summaries, names)
    written = ["population.csv", "population.json"]
    with atomic_path(out / "population.csv") as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    pop = population_summary(table)
    write_json(out / "population.json", pop)
    ok = [n for n, sm in zip(names, summaries, strict=True) if "error" not in sm]
    (out / "population_modes.png").unlink(missing_ok=True)
    if ok:
        # a figure that cannot be drawn (e.g. identical values) must not lose the batch
        try:
            _population_figure(table, out / "population.png")
            written.append("population.png")
        except (ValueError, FloatingPointError, OverflowError) as exc:
            _warn(quiet, f"population.png not drawn ({exc})")
        if len(ok) >= 2:
            try:
                _mode_collapse_figure([out / n / "results.nc" for n in ok],
                                      [results[n] for n in ok], out / "population_modes.png")
            except (ValueError, FloatingPointError, FlagellaError) as exc:
                _warn(quiet, f"population_modes.png not drawn ({exc})")
            if (out / "population_modes.png").exists():
                written.append("population_modes.png")
        from flagella.report.html import write_population_report

        write_population_report(table, pop, out)
        written.append("report.html")
    remove_previous(out, POPULATION_FILES, keep=written)
    return table
