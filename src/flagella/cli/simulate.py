"""``flagella simulate``: run the active-filament model and write its outputs.

Parameters come, in this order, from ``--preset`` (default: the paper's Fig. 4a), a TOML file
(``--config``; top-level FilamentParams keys, an optional ``[options]`` table) and
``--set name=value`` (repeatable). See :mod:`flagella.simulation.params` for the names.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from flagella.errors import SimulationError

__all__ = ["register", "run"]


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
                   help="override one parameter or option (repeatable), e.g. --set T2=0.2")
    p.add_argument("--duration-s", type=float, default=1.0,
                   help="simulated time in s (default 1.0)")
    p.add_argument("--free", action="store_true", help="free swimmer (no tether)")
    p.add_argument("--fps", type=float, default=500.0,
                   help="frame rate of midlines.csv in Hz (default 500)")
    p.add_argument("--integrator", choices=("fast", "reference"), default=None,
                   help="fast (overdamped BDF2, default) or reference (velocity-Verlet)")
    p.add_argument("--discretisation", choices=("converged", "paper"), default=None,
                   help="converged (inextensible filament, default) or paper (the "
                        "Supplementary Notes' bead chain, b = 1.8 µm)")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=run)


def build_inputs(args: argparse.Namespace):
    """(FilamentParams, SimOptions) from the parsed arguments (validated)."""
    from flagella.simulation.params import (
        FilamentParams,
        SimOptions,
        apply_overrides,
        load_config,
        parse_set,
        preset,
    )

    params = preset(args.preset) if args.preset else FilamentParams()
    options = SimOptions()
    if args.config is not None:
        params, options = load_config(args.config, params=params, options=options)
    if getattr(args, "discretisation", None):
        options = options.replace(discretisation=args.discretisation)
    if args.integrator:
        options = options.replace(integrator=args.integrator)
    params, options = apply_overrides(params, options, parse_set(args.sets))
    return params, options


def run(args: argparse.Namespace) -> int:
    """Run the simulation; exit code 0, or raise a FlagellaError (exit 2)."""
    from flagella.simulation.output import write_outputs, write_running_marker
    from flagella.simulation.run import run_simulation, time_grids

    params, options = build_inputs(args)
    time_grids(params, options, args.duration_s, args.fps)  # validate before writing
    out: Path = args.out
    write_running_marker(out, {"params": params.to_dict(), "duration_s": args.duration_s,
                               "free": bool(args.free)})
    try:
        result = run_simulation(params, duration_s=args.duration_s, fps=args.fps,
                                free=args.free, options=options,
                                progress=not args.no_progress)
    except KeyboardInterrupt:
        write_running_marker(out, {"status": "interrupted", "params": params.to_dict()})
        raise
    write_outputs(result, out, figures=not args.no_figures)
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
