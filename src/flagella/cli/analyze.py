"""``flagella analyze``: waveform analysis of tracked midlines, kymographs or videos."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from flagella.cli._common import (
    check_number_options,
    check_parallel_options,
    parse_range_hz,
    parse_xy,
)
from flagella.errors import InputError, ParameterError

__all__ = ["register", "run", "options_of", "check_options", "runs_batch"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` parser."""
    p = sub.add_parser(
        "analyze",
        help="analyse tracked midlines / a kymograph / a video; write summary, results, report",
        description="Waveform analysis of one or more recordings: curvature, spectra, "
        "spectrogram (C0, C1, C2, φ), shape modes, limit cycle, rotation Ω, correlation R, "
        "dissipated power. Inputs: midline CSV, XYZ text, .npy/.npz, a results file (.nc), "
        "or a video (TIFF stack, AVI/MP4, image folder), which is tracked first.",
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="input file(s), or a folder of them (a batch)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--fps", type=float, help="frame rate in frames/s (Hz), if the file lacks it "
                   "(beside a file that says another rate it is used, with a warning)")
    p.add_argument("--tether", help="tether point X,Y in µm (default: stored or estimated)")
    p.add_argument("--s0-um", type=float, nargs="+", help="arclengths for spectra (default 15 25)")
    p.add_argument("--reference-s0-um", type=float, help="arclength for φ0 and the summary (25)")
    p.add_argument("--ds-um", type=float, help="arclength resampling step, µm (0.9)")
    p.add_argument("--window-frames", type=int, help="spectrogram window W, frames (250)")
    p.add_argument("--hop-frames", type=int, help="spectrogram step, frames (30)")
    p.add_argument("--rotation-sigma-s", type=float, help="smoothing of the rotation angle, s (1)")
    p.add_argument("--harmonics-from", choices=("smoothed", "raw", "modes"),
                   help="curvature the harmonics are measured on (default smoothed; modes: "
                   "the paper's significant-mode reconstruction; see docs/analysis.md)")
    p.add_argument("--figure-format", choices=("png", "svg", "pdf"), default="png",
                   help="also write the report's figures as vector files with panel letters "
                   "(svg or pdf), for a paper")
    p.add_argument("--beat-range-hz", metavar="LO,HI",
                   help="fundamentals the species beats at, Hz (default 10,40: human sperm in a "
                   "low-viscosity medium); outside it a warning asks to check --fps")
    p.add_argument("--stimulus-s", type=float, help="stimulus time (s): before/after comparison")
    p.add_argument("--flip-sign", action="store_true",
                   help="negate a kymograph's curvature (for sources with the opposite sign)")
    p.add_argument("--kymograph-ds-um", type=float, default=None,
                   help="arclength spacing of kymograph columns, µm (0.9); a kymograph only")
    p.add_argument("--pixel-size-um", type=float, help="video: µm per pixel, if not in metadata")
    p.add_argument("--invert", action="store_true", help="video: dark flagellum on bright")
    p.add_argument("--y-axis", choices=("up", "down"), default=None,
                   help="video: direction of y on the displayed image; up (default): "
                   "rotation and curvature as seen on the screen; down: the image array's "
                   "frame (signs mirrored)")
    p.add_argument("--no-report", action="store_true", help="skip report.html and figures")
    p.add_argument("--no-theory", action="store_true", help="skip the theory predictions")
    p.add_argument("--free-swimmer", action="store_true",
                   help="the cell swims freely: analyse the beat although the head moves "
                   "(default: refuse midlines whose head is not tethered)")
    p.add_argument("--scheduler", help="several inputs: address of a Dask scheduler to use")
    p.add_argument("--workers", type=int,
                   help="several inputs: local Dask workers (default: the number of cores, "
                   "at most one per input)")
    p.add_argument("--frames", metavar="A:B",
                   help="analyse only frames A to B-1 (numbered as in the file, from 0; "
                   "half-open; either end may be left out: 100: or :5000)")
    p.add_argument("--recursive", action="store_true",
                   help="a folder INPUT: also the inputs in its sub-folders (default: only "
                   "those directly inside it)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=run)


def options_of(args) -> dict:
    """The keyword options of :func:`flagella.analyze` (and ``report``) from the parsed
    arguments; None where the user gave nothing (the library's defaults apply)."""
    from flagella.workflow.inputs import parse_frames

    return {
        "s0_um": args.s0_um, "reference_s0_um": args.reference_s0_um, "ds_um": args.ds_um,
        "window_frames": args.window_frames, "hop_frames": args.hop_frames,
        "rotation_sigma_s": args.rotation_sigma_s, "harmonics_from": args.harmonics_from,
        "beat_range_hz": parse_range_hz(args.beat_range_hz, flag="--beat-range-hz"),
        "fps": args.fps, "pixel_size_um": args.pixel_size_um, "invert": args.invert,
        "y_axis": args.y_axis or "up", "flip_sign": args.flip_sign,
        "kymograph_ds_um": args.kymograph_ds_um,
        "frames": parse_frames(args.frames),
        "tether_um": parse_xy(args.tether, flag="--tether"), "stimulus_s": args.stimulus_s,
        "free_swimmer": bool(args.free_swimmer), "theory": not args.no_theory,
        "report": not args.no_report, "figure_format": args.figure_format,
    }


def check_options(args) -> Path:
    """Every option and the output folder checked before any work; returns the folder.

    An option that needs a companion it lacks is refused (``--figure-format svg`` with
    ``--no-report``; a video's option when no input is a video) or, when it changes only how
    the work runs, warned about (``--workers``/``--scheduler`` for one input)."""
    from flagella.cli._common import check_parallel_companions, check_video_options
    from flagella.io.validate import check_output_dir
    from flagella.workflow.inputs import expand_inputs, is_video

    for flag, v in (("--ds-um", args.ds_um), ("--kymograph-ds-um", args.kymograph_ds_um)):
        if v is not None and math.isfinite(v) and v > 0 and not 1e-3 <= v <= 1e3:
            raise ParameterError(f"{flag} {v:g}: an arclength step must lie between 0.001 and "
                                 "1000 µm")
    check_number_options(args, positive=("fps", "ds_um", "rotation_sigma_s",
                                         "kymograph_ds_um", "pixel_size_um"),
                         non_negative=("s0_um", "reference_s0_um"), finite=("stimulus_s",),
                         counts=("window_frames", "hop_frames"))
    parse_xy(args.tether, flag="--tether")
    parse_range_hz(args.beat_range_hz, flag="--beat-range-hz")
    from flagella.workflow.inputs import parse_frames

    parse_frames(args.frames)
    if args.no_report and args.figure_format != "png":
        raise ParameterError(f"--figure-format {args.figure_format} writes the report's "
                             "figures as vector files, and --no-report skips the report: "
                             "leave one of them out")
    out = check_output_dir(args.out)
    batch = len(args.inputs) > 1 or any(Path(p).is_dir() and not is_video(p)
                                        for p in args.inputs)
    if batch:
        check_parallel_options(args)
    else:
        if not Path(args.inputs[0]).exists():
            raise InputError(f"{args.inputs[0]}: no such file or folder")
        from flagella.distributed import check_workers

        check_workers(args.workers)
    check_video_options(args, expand_inputs(args.inputs, recursive=args.recursive,
                                            exclude=[out]))
    check_parallel_companions(args, "analyze", batch=batch)
    return out


def _folders(args) -> list[str]:
    """The inputs that are folders of inputs (not a video's image folder, not SpermQ)."""
    from flagella.io.spermq import is_spermq_path
    from flagella.workflow.inputs import is_video

    return [p for p in args.inputs
            if Path(p).is_dir() and not is_video(p) and not is_spermq_path(p)]


def runs_batch(args) -> bool:
    """True when the inputs are a batch (several, or a folder of them), which runs on a
    Dask cluster; one input is analysed in this process."""
    return not (len(args.inputs) == 1 and not _folders(args))


#: What ``analyze`` of a video imports after tracking it (1.5 s): imported while the
#: frames are tracked in worker processes instead (start-up).
_AFTER_TRACKING = ("flagella.analysis.pipeline",)
_REPORT = ("matplotlib.pyplot", "flagella.report.figures")


def _preload_for_video(args) -> None:
    """A video input: the analysis and the report are imported while it is tracked, and
    its contact sheet and overlay GIF are drawn on the other core while it is analysed
    (by a process forked when the tracking ends)."""
    from flagella.workflow.inputs import is_video

    if is_video(args.inputs[0]):
        from flagella.tracking import draw_after_tracking, preload_while_tracking

        preload_while_tracking(*_AFTER_TRACKING, *(() if args.no_report else _REPORT))
        draw_after_tracking()


def run(args) -> int:
    """Run the analysis; print where the outputs are."""
    import sys

    from flagella.workflow.analysis import analyze_to_folder
    from flagella.workflow.batch import analyze_batch
    from flagella.workflow.inputs import expand_inputs

    out = check_options(args)
    options = options_of(args)
    folders = _folders(args)
    if len(args.inputs) == 1 and not folders:
        _preload_for_video(args)
        s = analyze_to_folder(args.inputs[0], out, {**options, "quiet": args.quiet})
        rot = s.get("rotation_hz")
        beat = s.get("beat_frequency_hz")
        print(f"analysed {args.inputs[0]}: "
              + (f"beat {beat:.2f} Hz (spectral peak {s['fundamental_hz']:.2f} Hz), "
                 if beat is not None else f"fundamental {s['fundamental_hz']:.2f} Hz, ")
              + f"C2 {s['second_harmonic']['amplitude_per_um']:.4f} 1/µm"
              + (f", rotation {rot['mean']:.3f} Hz" if rot else ""))
        print(f"results in {out}/ (summary.json, timeseries.csv, results.nc"
              + (")" if args.no_report else f", report.html); open {out / 'report.html'}"))
        return 0
    inputs = expand_inputs(args.inputs, recursive=args.recursive, exclude=[out],
                           note=lambda m: print(f"flagella analyze: note: {m}",
                                                file=sys.stderr))
    if folders and not args.quiet:
        print(f"flagella analyze: {len(inputs)} input(s) from {', '.join(folders)}",
              file=sys.stderr)
    table = analyze_batch(inputs, out, options=options, workers=args.workers,
                          scheduler=args.scheduler, quiet=args.quiet)
    failed = table[table["status"] != "ok"]
    cells = " and ".join(str(out / n) for n in ("cells.csv", "cells.xlsx")
                         if (out / n).is_file())
    print(f"analysed {len(table) - len(failed)} of {len(table)} recordings; population "
          f"table {out / 'population.csv'}"
          + (f", every cell's numbers in {cells}" if cells else ""))
    if len(failed):
        for name, err in zip(failed["recording"], failed["error"], strict=True):
            print(f"flagella analyze: error: {name}: {err}", file=sys.stderr)
        print(f"flagella analyze: error: {len(failed)} of {len(table)} recordings failed "
              f"(see the 'error' column of {out / 'population.csv'})", file=sys.stderr)
        return 2
    return 0
