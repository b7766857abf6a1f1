"""One merged table of every cell's numbers: ``cells.csv`` and ``cells.xlsx`` of a batch."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

__all__ = ["flatten_summary", "cells_table", "write_cells", "missing_excel_writer",
           "CELLS_FILES"]

#: Files :func:`write_cells` writes.
CELLS_FILES = ("cells.csv", "cells.xlsx")
#: Summary keys that are not headline numbers of a cell (arrays, options, prose).
_SKIP = {"params", "harmonics_along_s", "mean_curvature_profile_per_um", "intervals",
         "warnings", "unavailable", "definition", "note", "statement", "files", "signs",
         "coordinates"}


def _leaf(v) -> bool:
    return v is None or isinstance(v, bool | int | float | str)


def flatten_summary(summary: Mapping, prefix: str = "") -> dict:
    """The scalar numbers of a ``summary.json`` as one flat dict.

    Nested keys are joined with ``.`` (``second_harmonic.amplitude_per_um``); an interval
    ``[low, high]`` (a two-number list) gives ``KEY.low`` and ``KEY.high``; other lists,
    options and prose are left out. Key names keep the summary's units (``_hz``,
    ``_per_um``, ``_rad``, ``_um``; no suffix: dimensionless or a count). Keys added to the
    summary later appear without any change here.
    """
    out: dict = {}
    for k, v in summary.items():
        if k in _SKIP:
            continue
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten_summary(v, prefix=name + "."))
        elif isinstance(v, list | tuple):
            if len(v) == 2 and all(isinstance(x, int | float) and not isinstance(x, bool)
                                   or x is None for x in v):
                out[f"{name}.low"], out[f"{name}.high"] = v
        elif _leaf(v):
            out[name] = v
    return out


def cells_table(summaries: Sequence[Mapping], names: Sequence[str],
                inputs: Sequence[str | os.PathLike]):
    """One row per recording: ``recording``, ``input``, ``status`` (ok/failed), ``error``,
    ``n_warnings``, ``warnings`` (joined by `` | ``), then every flattened number
    (:func:`flatten_summary`), columns in order of first appearance."""
    import pandas as pd

    rows = []
    for s, name, path in zip(summaries, names, inputs, strict=True):
        failed = set(s) == {"error"}
        warns = list(s.get("warnings", [])) if not failed else []
        row = {"recording": name, "input": str(path), "status": "failed" if failed else "ok",
               "error": s.get("error") if failed else None, "n_warnings": len(warns),
               "warnings": " | ".join(warns)}
        if not failed:
            row.update({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                        for k, v in flatten_summary(s).items()})
        rows.append(row)
    return pd.DataFrame(rows)


def missing_excel_writer() -> str | None:
    """None when ``cells.xlsx`` can be written; else what to install (openpyxl, the writer
    pandas uses, is a dependency that an installation without its dependencies may lack)."""
    import importlib.util

    if importlib.util.find_spec("openpyxl") is None:
        return ("cells.xlsx is not written: the package openpyxl is not installed (pip "
                "install openpyxl); cells.csv holds the same table")
    return None


def write_cells(table, out_dir: str | os.PathLike, *, warn=None) -> list[str]:
    """Write ``cells.csv`` and ``cells.xlsx`` (sheet ``cells``) atomically; returns the
    names written.

    Without openpyxl ``cells.xlsx`` is left out and ``warn`` (a callable) is told what to
    install; ``cells.csv`` is written in any case."""
    from flagella.io.atomic import atomic_path

    out = Path(out_dir)
    with atomic_path(out / "cells.csv") as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    missing = missing_excel_writer()
    if missing is None:
        try:
            with atomic_path(out / "cells.xlsx") as tmp:
                table.to_excel(tmp, index=False, sheet_name="cells", engine="openpyxl")
        except ImportError as exc:  # found but broken (a missing dependency of its own)
            missing = (f"cells.xlsx is not written: openpyxl cannot be imported ({exc}); "
                       "reinstall it (pip install --force-reinstall openpyxl)")
    if missing is not None:
        (warn or (lambda msg: None))(missing)
        return ["cells.csv"]
    return list(CELLS_FILES)
