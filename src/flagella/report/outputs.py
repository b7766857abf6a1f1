"""Write everything ``flagella analyze`` produces, all or nothing.

This sits in ``report`` (not ``io``) because the set holds the report and, for a video, the
tracking outputs: ``io`` lies below both (``docs/architecture.md``, "Layers").
"""

from __future__ import annotations

import os
from pathlib import Path

from flagella.io.atomic import write_json
from flagella.io.outputs import (
    ANALYSIS_FILES,
    staged_output_dir,
    steering_table,
    timeseries_table,
)
from flagella.io.results import write_results
from flagella.report.html import start_figures, write_report
from flagella.tracking.figure_process import FigureProcess
from flagella.tracking.outputs import write_tracking_outputs

__all__ = ["write_analysis_outputs"]


def write_analysis_outputs(result, out_dir: str | os.PathLike, *, report: bool = True,
                           tracking=None, figure_format: str = "png") -> dict:
    """Write summary.json, timeseries.csv, steering.csv (when there is steering over time),
    results.nc and (optionally) report.html.

    The files of an earlier analysis in ``out_dir`` that this one does not rewrite (a
    report.html after ``--no-report``, the tracking/ folder of a video) are removed.
    ``tracking`` (a tracking result, optional) is written to ``tracking/`` in the same set.
    ``figure_format`` "svg" or "pdf" adds vector figures with panel letters to the report.

    Returns
    -------
    dict of name -> Path (final locations).
    """
    out = Path(out_dir)
    with staged_output_dir(out, replaces=ANALYSIS_FILES) as stage:
        # the report's figures are drawn in a second process from now on, while the data
        # files are written here; then this process draws the figures left
        figures = start_figures(result, stage, figure_format=figure_format) if report else None
        try:
            if tracking is not None:
                # its contact sheet drawn here: the other core draws the report meanwhile
                write_tracking_outputs(tracking, stage / "tracking",
                                       figure_process=FigureProcess(fork=False)
                                       if figures is not None else None)
            write_json(stage / "summary.json", result.summary)
            timeseries_table(result).to_csv(stage / "timeseries.csv", index=False,
                                            float_format="%.6g")
            steer = steering_table(result)
            if steer is not None:
                steer.to_csv(stage / "steering.csv", index=False, float_format="%.6g")
            write_results(stage / "results.nc", result)
            if report:
                write_report(result, stage, figure_format=figure_format, figures=figures)
        except BaseException:
            if figures is not None:
                figures.abort()
            raise
        finally:
            if figures is not None:
                figures.close()
    paths = {"summary": out / "summary.json", "timeseries": out / "timeseries.csv",
             "results": out / "results.nc"}
    if steer is not None:
        paths["steering"] = out / "steering.csv"
    if report:
        paths["report"] = out / "report.html"
    return paths
