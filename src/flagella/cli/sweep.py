"""``flagella sweep {fig4c,fig4d,suppfig7}``: parameter sweeps on dask.distributed."""

from __future__ import annotations

import argparse
import sys

from flagella.cli._common import out_folder

__all__ = ["register", "run"]

#: Largest sweep accepted: points per swept axis, and simulated beats over all points.
MAX_POINTS = 400
MAX_POINT_BEATS = 200_000


def register(subparsers) -> None:
    """Add the ``sweep`` parser."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter sweep of the simulation (Fig. 4c, 4d, Suppl. Fig. 7)",
        description="Run a sweep of the active-filament simulation on dask.distributed "
                    "(a LocalCluster of processes unless --scheduler is given). Finished "
                    "points are kept in OUT/points/ and skipped when the sweep is rerun.",
    )
    p.add_argument("name", choices=("fig4c", "fig4d", "suppfig7"), help="which sweep")
    p.add_argument("--out", type=out_folder, required=True, help="output folder")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running dask scheduler (default: a LocalCluster)")
    p.add_argument("--points", type=int, default=None,
                   help="resolution N of the swept axis (default: fig4c 13, fig4d 16, "
                   f"suppfig7 8 (an N × N grid); 2 to {MAX_POINTS})")
    p.add_argument("--beats", type=int, default=30,
                   help=f"beats per point (default 30; at most {MAX_POINT_BEATS} beats in all)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: number of cores)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="change a base parameter or integrator option for every point")
    p.add_argument("--discretisation", choices=("converged", "paper"), default=None,
                   help="converged (default) or paper (the bead chain of the paper)")
    p.add_argument("--hydrodynamics", choices=("rft", "stokeslet", "wall"), default=None,
                   help="drag of the converged model (default rft; see simulate)")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bar (none is drawn when stderr is not a terminal)")
    p.set_defaults(func=run)


def _check_args(args) -> None:
    """--points, --beats, --workers, --scheduler and --out, before any work."""
    from flagella.cli._common import check_number_options, check_parallel_options
    from flagella.errors import ParameterError
    from flagella.io.validate import check_output_dir
    from flagella.simulation.sweep import sweep_spec

    check_number_options(args, counts=("beats",))
    if args.points is not None and not 2 <= args.points <= MAX_POINTS:
        raise ParameterError(f"--points must be between 2 and {MAX_POINTS}, got {args.points}")
    n = len(sweep_spec(args.name, points=args.points).points)
    if n * args.beats > MAX_POINT_BEATS:
        raise ParameterError(
            f"sweep {args.name} with --points {args.points} and --beats {args.beats} is {n} "
            f"points × {args.beats} beats = {n * args.beats} beats, more than the "
            f"{MAX_POINT_BEATS} allowed; use fewer --points or --beats")
    check_parallel_options(args)
    check_output_dir(args.out)
    from flagella.cli._common import check_parallel_companions

    check_parallel_companions(args, "sweep", batch=True)


def _check_point_cost(args, options, overrides) -> None:
    """Each point's integration cost bounded as one ``simulate`` run's (before any work)."""
    from flagella.simulation.sweep import sweep_spec
    from flagella.workflow.cost import check_simulation_cost as check_cost

    spec = sweep_spec(args.name, points=args.points, overrides=overrides or None)
    base = spec.base
    check_cost(base, args.beats / base.beat_hz, base.beat_hz, options)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; exit code 0, or raise a FlagellaError (exit 2)."""
    from flagella.simulation.params import FilamentParams, SimOptions, apply_overrides, parse_set
    from flagella.simulation.sweep import run_sweep
    from flagella.workflow.progress import bars_wanted
    from flagella.workflow.simulation import check_settings_apply

    _check_args(args)
    changes = parse_set(args.sets)
    base = SimOptions(discretisation=getattr(args, "discretisation", None) or "converged",
                      hydrodynamics=getattr(args, "hydrodynamics", None) or "rft")
    params, options = apply_overrides(FilamentParams(), base, changes)
    check_settings_apply(params, options)  # a setting the model would ignore, refused
    param_names = set(FilamentParams().to_dict())
    overrides = {k: v for k, v in changes.items() if k in param_names}
    _check_point_cost(args, options, overrides)
    table = run_sweep(args.name, args.out, scheduler=args.scheduler, points=args.points,
                      beats=args.beats, n_workers=args.workers, options=options,
                      overrides=overrides,
                      progress=bars_wanted(quiet=args.no_progress))
    n_ok = int(table["complete"].sum())
    print(f"sweep {args.name}: {n_ok}/{len(table)} points complete -> "
          f"{args.out / (args.name + '.csv')}, {args.out / (args.name + '.png')}",
          file=sys.stdout)
    if n_ok < len(table):
        first = table.loc[~table["complete"].astype(bool), "error"].iloc[0]
        print(f"  {len(table) - n_ok} point(s) failed, e.g.: {first}", file=sys.stderr)
    return 0
