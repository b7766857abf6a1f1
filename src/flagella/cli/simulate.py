"""``flagella simulate``: run the active-filament model and write its outputs.

Parameters come, in this order, from ``--preset`` (default: the paper's Fig. 4a), a TOML file
(``--config``; top-level FilamentParams keys, an optional ``[options]`` table) and
``--set name=value`` (repeatable). See :mod:`flagella.simulation.params` for the names.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from flagella.cli._common import out_folder
from flagella.errors import ParameterError, SimulationError
from flagella.workflow.cost import MAX_BEATS, MAX_FRAMES

__all__ = ["register", "run", "build_inputs"]


def register(subparsers) -> None:
    """Add the ``simulate`` parser."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate a tethered (or free-swimming) active elastic filament",
        description="Simulate the paper's active elastic filament (eq. 5, Supplementary "
                    "Notes) and write summary.json, midlines.csv, power.csv and figures.",
    )
    p.add_argument("--preset", default=None,
                   help="start from a parameter preset: fig4a (default), fig4b, suppfig7")
    p.add_argument("--config", type=Path, default=None, help="TOML file with parameters")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter or option (repeatable), e.g. --set T2=0.2; "
                   "a profile as in a TOML file, e.g. "
                   "--set 'static_curvature_per_um=[[0, 0.02], [40, 0]]'")
    p.add_argument("--duration-s", type=float, default=1.0,
                   help=f"simulated time in s (default 1.0; at most {MAX_BEATS} beats)")
    p.add_argument("--free", action="store_true", help="free swimmer (no tether)")
    p.add_argument("--fps", type=float, default=500.0,
                   help=f"frame rate of midlines.csv in Hz (default 500; at most {MAX_FRAMES} "
                   "frames in all)")
    p.add_argument("--integrator", choices=("fast", "reference"), default=None,
                   help="fast (overdamped BDF2, default) or reference (velocity-Verlet)")
    p.add_argument("--discretisation", choices=("converged", "paper"), default=None,
                   help="converged (inextensible filament, default) or paper (the "
                        "Supplementary Notes' bead chain, b = 1.8 µm)")
    p.add_argument("--hydrodynamics", choices=("rft", "stokeslet", "wall"), default=None,
                   help="drag of the converged model: rft (default), stokeslet (regularised "
                        "Stokeslets) or wall (with the wall height_um below; --set height_um=)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar or messages (as analyze and demo)")
    p.add_argument("--out", type=out_folder, required=True, help="output folder")
    p.set_defaults(func=run)


def build_inputs(args: argparse.Namespace):
    """(FilamentParams, SimOptions) from the parsed arguments (validated)."""
    from flagella.workflow.simulation import simulation_inputs

    return simulation_inputs(preset=args.preset, config=args.config, sets=args.sets,
                             discretisation=getattr(args, "discretisation", None),
                             integrator=args.integrator,
                             hydrodynamics=getattr(args, "hydrodynamics", None))


def _check_args(args) -> None:
    from flagella.io.validate import check_output_dir

    if args.config is not None and not args.config.is_file():
        raise ParameterError(f"--config {args.config}: " + (
            "is a folder, not a TOML file" if args.config.is_dir() else "no such file"))
    check_output_dir(args.out)


def run(args: argparse.Namespace) -> int:
    """Run the simulation; exit code 0, or raise a FlagellaError (exit 2)."""
    from flagella.workflow.progress import bars_wanted, printer
    from flagella.workflow.simulation import run as run_simulation

    _check_args(args)
    params, options = build_inputs(args)
    quiet = args.quiet or args.no_progress
    bars = bars_wanted(quiet=quiet)
    say = printer("simulate", quiet=quiet or bars)  # a line per stage where no bar is drawn
    out: Path = args.out
    say(f"{args.duration_s:g} s ({args.duration_s * params.beat_hz:.3g} beats), "
        f"{options.discretisation} discretisation")
    sim = run_simulation(params, options, duration_s=args.duration_s, fps=args.fps,
                         free=args.free, progress=bars, marker_dir=out)
    say("writing outputs")
    sim.save(out, figures=not args.no_figures)
    result = sim.result
    if not result.complete:
        raise SimulationError(
            f"{result.error}; the {result.frames_done} frames simulated so far are in {out} "
            "(summary.json says complete: false)"
        )
    s = result.summary()
    line = (f"simulated {s['simulated_beats']:.1f} beats in {s['wall_time_s']:.2f} s "
            f"({options.discretisation}): Ω = {s['rotation_hz']:.4g} Hz, ⟨C⟩ = "
            f"{s['mean_curvature_per_um']:.4g} 1/µm, P_g = {s['power_generated_fw']:.4g} fW, "
            f"P_d = {s['power_dissipated_fw']:.4g} fW")
    if args.free:
        line += (f", speed {s['speed_um_per_s']:.4g} µm/s, path curvature "
                 f"{s['path_curvature_per_um']:.4g} 1/µm")
    print(line + f" -> {out}", file=sys.stdout)
    return 0
