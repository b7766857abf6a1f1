"""Write everything ``flagella analyze`` produces, all or nothing.

Files are first written into a staging folder beside the output folder and moved into
place only when all of them are complete, so an error never leaves a half-written set.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from flagella.io.atomic import write_json

__all__ = ["staged_output_dir", "write_analysis_outputs", "timeseries_table"]


@contextlib.contextmanager
def staged_output_dir(out_dir: str | os.PathLike) -> Iterator[Path]:
    """Yield a staging folder; on success move its contents into ``out_dir``.

    Existing files in ``out_dir`` that are not rewritten are kept; rewritten ones are
    replaced file by file with ``os.replace``. On an exception nothing in ``out_dir``
    changes.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.staging-", dir=out.parent))
    try:
        yield stage
        out.mkdir(parents=True, exist_ok=True)
        for src in sorted(stage.rglob("*")):
            dst = out / src.relative_to(stage)
            if src.is_dir():
                dst.mkdir(parents=True, exist_ok=True)
            else:
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def timeseries_table(result):  # -> pandas.DataFrame
    """Per-window quantities: time_s, fundamental, rotation and harmonics at every s0."""
    import pandas as pd

    specs = result.spectrograms
    ref = specs[result.reference_s0_um]
    cols: dict = {"time_s": ref.time_s, "fundamental_hz": ref.fundamental_hz}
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


def write_analysis_outputs(result, out_dir: str | os.PathLike, *, report: bool = True) -> dict:
    """Write summary.json, timeseries.csv, results.nc and (optionally) report.html.

    Returns
    -------
    dict of name -> Path (final locations).
    """
    from flagella.io.results import write_results

    out = Path(out_dir)
    with staged_output_dir(out) as stage:
        write_json(stage / "summary.json", result.summary)
        timeseries_table(result).to_csv(stage / "timeseries.csv", index=False,
                                        float_format="%.6g")
        write_results(stage / "results.nc", result)
        if report:
            from flagella.report.html import write_report

            write_report(result, stage)
    paths = {"summary": out / "summary.json", "timeseries": out / "timeseries.csv",
             "results": out / "results.nc"}
    if report:
        paths["report"] = out / "report.html"
    return paths
