"""``flagella fit``: fit the active-filament model to one recording or a population."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from flagella.cli._common import DefaultsHelpFormatter, parse_xy, progress_printer
from flagella.errors import ParameterError

__all__ = ["register", "run", "validate"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fit`` parser."""
    from flagella.fitting.parameters import OPTIONAL_PARAMETERS

    p = sub.add_parser(
        "fit",
        help="fit κ, T1, λ/L, the tip, T2, ψ of the filament model to the beat and rotation "
             "of one or many recordings",
        description="Analyses each INPUT (any format of `flagella analyze`), then fits the "
        "active elastic-filament model in two stages: (1) κ, T1, λ/L and the untracked tip "
        "against the principal modes and C1(s); (2) all of them with T2/T1 and ψ against "
        "the modes, C1(s), C2/C1(s), φ(s) and the rotation Ω (when the recording has "
        "positions). Writes fit.json (targets, achieved, 95 % intervals, pairs determined "
        "only together, conflicts, rotation budget), fit_params.toml, figures and "
        "fit_report.html. With several inputs each goes to OUT/<name>/, finished ones are "
        "not redone (resume after a kill), and OUT/population.csv/.png tabulate them.",
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT", nargs="+",
                   help="recording(s), or a folder of them")
    p.add_argument("--out", required=True,
                   help="output folder (several inputs: one sub-folder each)")
    p.add_argument("--fps", type=float, default=None,
                   help="frame rate (Hz), if the file lacks it (beside a file that says "
                   "another rate it is used, with a warning)")
    p.add_argument("--tether", default=None, help="tether point X,Y in µm (default: stored "
                   "or estimated by a circle fit)")
    p.add_argument("--start-um", type=float, default=None,
                   help="arclength from the tether to the first tracked point, µm, >= 0 "
                        "(default: measured; 7.2 for kymographs)")
    p.add_argument("--max-evaluations", type=int, default=150,
                   help="simulations allowed per stage (>= 1)")
    p.add_argument("--duration-s", type=float, default=1.0,
                   help="simulated time per evaluation, s (> 0)")
    p.add_argument("--max-tip-um", type=float, default=3.0,
                   help="the filament may extend this far beyond the tracked tip, µm (>= 0)")
    p.add_argument("--modes", type=int, default=2, choices=(2, 3),
                   help="principal modes compared (the third is often shaped by tracking "
                        "noise)")
    p.add_argument("--also", action="append", default=[], metavar="NAME",
                   choices=sorted(OPTIONAL_PARAMETERS),
                   help="fit this optional parameter too (repeatable): "
                        + ", ".join(sorted(OPTIONAL_PARAMETERS)))
    p.add_argument("--no-extensions", action="store_true",
                   help="fit the base model only (no static torque, junction angle or "
                        "amplitude-ramp candidates chosen by AIC): faster")
    p.add_argument("--no-time-resolved", action="store_true",
                   help="skip the time-resolved fit of T2(t), ψ(t) and the slow part per "
                        "window: faster")
    p.add_argument("--no-rotation", action="store_true",
                   help="stage 1 only: skip T2, ψ")
    p.add_argument("--flip-sign", action="store_true", help="negate a kymograph's curvature")
    p.add_argument("--kymograph-ds-um", type=float, default=None,
                   help="point spacing of a kymograph file, µm (> 0) (default: 0.9)")
    p.add_argument("--pixel-size-um", type=float, default=None, help="video: µm per pixel")
    p.add_argument("--invert", action="store_true", help="video: dark flagellum on bright")
    p.add_argument("--scheduler", default=None,
                   help="address of a running Dask scheduler (default: a local cluster)")
    p.add_argument("--workers", type=int, default=None,
                   help="local Dask workers (default: the number of cores; 1: no cluster, "
                        "evaluations in this process)")
    p.add_argument("--force", action="store_true",
                   help="refit recordings whose folder already holds a complete fit")
    p.add_argument("--frames", metavar="A:B", default=None,
                   help="fit only frames A to B-1 (numbered as in the file, from 0; half-open)")
    p.add_argument("--recursive", action="store_true",
                   help="a folder INPUT: also the inputs in its sub-folders")
    p.add_argument("--quiet", action="store_true", help="no progress messages or bars")
    p.add_argument("--hydrodynamics", choices=("rft", "stokeslet", "wall"), default=None,
                   help="drag of the fitted filament model (default rft; see simulate)")
    p.add_argument("--height-um", type=float, default=None,
                   help="with --hydrodynamics wall: beat-plane height above the wall, µm")
    p.set_defaults(func=run)


def validate(args) -> None:
    """Refuse option values that cannot work, naming the option (exit 2)."""
    from flagella.distributed import check_workers

    if args.max_evaluations < 1:
        raise ParameterError(f"--max-evaluations must be >= 1, got {args.max_evaluations}")
    for flag, v, lo, strict in (("--start-um", args.start_um, 0.0, False),
                                ("--duration-s", args.duration_s, 0.0, True),
                                ("--max-tip-um", args.max_tip_um, 0.0, False),
                                ("--kymograph-ds-um", args.kymograph_ds_um, 0.0, True),
                                ("--fps", args.fps, 0.0, True),
                                ("--pixel-size-um", args.pixel_size_um, 0.0, True)):
        if v is None:
            continue
        if not math.isfinite(v) or v < lo or (strict and v <= lo):
            raise ParameterError(f"{flag} must be a finite number {'>' if strict else '>='} "
                                 f"{lo:g}, got {v:g}")
    check_workers(args.workers)
    from flagella.io.validate import check_output_dir
    from flagella.workflow.inputs import parse_frames

    parse_frames(args.frames)
    check_output_dir(args.out)
    _check_companions(args)
    _sim_options(args)  # --hydrodynamics / --height-um checked before any work


def _check_companions(args) -> None:
    """Refuse an option whose companion is missing (it would be ignored: ``--height-um``
    without ``--hydrodynamics wall``, ``--also`` with ``--no-rotation``, a video's option for
    no video); warn about options that change only how the work runs."""
    from flagella.cli._common import check_parallel_companions, check_video_options, warn
    from flagella.fitting.parameters import OPTIONAL_PARAMETERS
    from flagella.workflow.inputs import expand_inputs, is_video

    if args.height_um is not None and args.hydrodynamics != "wall":
        raise ParameterError(
            f"--height-um {args.height_um:g}: the beat plane's height above a wall is used by "
            "--hydrodynamics wall only, and the fitted model's drag is "
            f"{args.hydrodynamics or 'rft (the default)'}; add --hydrodynamics wall, or leave "
            "--height-um out")
    stage2 = [n for n in args.also if OPTIONAL_PARAMETERS[n].stage == 2]
    if args.no_rotation and stage2:
        raise ParameterError(
            f"--also {' --also '.join(stage2)}: fitted in stage 2 (with T2 and ψ), which "
            "--no-rotation skips; leave out --no-rotation or the --also")
    inputs = expand_inputs(args.input, recursive=args.recursive, exclude=[args.out])
    check_video_options(args, inputs)
    batch = len(args.input) > 1 or any(Path(p).is_dir() and not is_video(p)
                                       for p in args.input)
    check_parallel_companions(args, "fit", batch=batch, one_input_parallel=True)
    if args.force and not batch:
        warn("fit", "--force is not needed: one input is always fitted afresh (--force "
                    "redoes the finished members of a batch)")


def _sim_options(args):
    """The simulation options of the fitted model (None: its default)."""
    if not getattr(args, "hydrodynamics", None):
        return None
    from flagella.simulation.params import SimOptions

    extra = {} if args.height_um is None else {"height_um": args.height_um}
    return SimOptions(error_estimate=False, hydrodynamics=args.hydrodynamics, **extra)


def _report(path: str, out: Path, f) -> None:
    """Print the fitted numbers of one recording."""
    fit = f.result
    p = fit.params
    iv = fit.intervals
    print(f"{Path(path).name}: kappa {p.kappa:.3g} [{iv['kappa']['low']:.3g}, "
          f"{iv['kappa']['high']:.3g}] nN·µm², T1 {p.T1:.3g} [{iv['T1']['low']:.3g}, "
          f"{iv['T1']['high']:.3g}] nN·µm, T2 {p.T2:.3g} nN·µm, psi {p.psi:.3g} rad, "
          f"lambda/L {p.wavelength_over_length:.3g}, L {p.length_um:.1f} µm")
    measured = fit.targets["rotation_hz"]
    print(f"  mode distance {fit.achieved['mode_distance']:.3f}; rotation model "
          f"{fit.achieved['rotation_hz']:.3f} Hz, measured "
          + (f"{measured:.3f} Hz" if measured is not None else
             "unavailable (no positions)"))
    for pr in fit.identifiability:
        print(f"  determined together: {pr['determined_combination']} = {pr['value']:.3g} "
              f"[{pr['low']:.3g}, {pr['high']:.3g}]")
    o = f.options
    if o is not None and o.hydrodynamics != "rft":
        print(f"  model drag: {o.hydrodynamics}"
              + (f", beat plane {o.height_um:g} µm above the wall"
                 if o.hydrodynamics == "wall" else ""))
    for w in fit.warnings:
        print(f"  warning: {w}")
    print(f"  results in {out}/ (fit.json, fit_params.toml, fit_report.html, figures)")


def fit_options(args) -> dict:
    """The keyword options of :func:`flagella.fit` from the parsed arguments."""
    from flagella.workflow.inputs import parse_frames
    from flagella.workflow.progress import bars_wanted

    return {"tether_um": parse_xy(args.tether, flag="--tether"), "start_um": args.start_um,
            "fit_rotation": not args.no_rotation, "max_evaluations": args.max_evaluations,
            "duration_s": args.duration_s, "max_tip_um": args.max_tip_um,
            "also": tuple(args.also), "n_modes": args.modes,
            "extensions": () if args.no_extensions else None,
            "time_resolved": not args.no_time_resolved,
            "progress_bars": bars_wanted(quiet=args.quiet), "frames": parse_frames(args.frames),
            "fps": args.fps, "pixel_size_um": args.pixel_size_um, "invert": args.invert,
            "flip_sign": args.flip_sign, "kymograph_ds_um": args.kymograph_ds_um,
            "options": _sim_options(args)}


def run(args) -> int:
    """Fit every input; with several, resume and write the population table. A batch member
    that fails is a failed row (as in ``flagella analyze``): the others are finished and the
    exit code is 2."""
    from flagella.workflow.fitting import fit_many
    from flagella.workflow.inputs import expand_inputs, is_video

    validate(args)
    inputs = expand_inputs(args.input, recursive=args.recursive, exclude=[args.out],
                           note=lambda m: print(f"flagella fit: note: {m}", file=sys.stderr))

    def kept(path, folder):
        print(f"{Path(path).name}: already fitted in {folder}/ (pass --force to redo)",
              file=sys.stderr)

    def failed(path, msg):
        print(f"flagella fit: error: {msg}", file=sys.stderr, flush=True)

    def warner(path):
        name = Path(path).name
        return lambda msg: print(f"WARNING: {name}: {msg}", file=sys.stderr, flush=True)

    batch = len(args.input) > 1 or any(Path(p).is_dir() and not is_video(p)
                                       for p in args.input)
    if batch and not args.quiet:
        print(f"flagella fit: {len(inputs)} input(s)", file=sys.stderr)
    done = fit_many(inputs, args.out, batch=batch, force=args.force, workers=args.workers,
                    scheduler=args.scheduler, on_done=_report, on_kept=kept,
                    on_failed=failed, warn_for=warner,
                    progress_for=lambda p: progress_printer(f"fit {Path(p).name}",
                                                            quiet=args.quiet),
                    **fit_options(args))
    if done["population"]:
        paths = done["population"]
        n, bad = len(done["rows"]), len(done["failed"])
        print(f"fitted {n - bad} of {n} recordings; population table {paths['csv']}, "
              f"{paths['figure']}")
    if done["failed"]:
        print(f"flagella fit: error: {len(done['failed'])} of {len(done['rows'])} recordings "
              f"failed (see the 'error' column of {Path(args.out) / 'population.csv'})",
              file=sys.stderr)
        return 2
    return 0
