"""``flagella sweep {fig4c,fig4d,suppfig7}``: parameter sweeps on dask.distributed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register", "run"]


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
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="address of a running dask scheduler (default: a LocalCluster)")
    p.add_argument("--points", type=int, default=None,
                   help="resolution N of the swept axis (defaults: 13, 16, 8)")
    p.add_argument("--beats", type=int, default=30, help="beats per point (default 30)")
    p.add_argument("--workers", type=int, default=None,
                   help="LocalCluster workers (default: number of cores)")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="NAME=VALUE",
                   help="change a base parameter or integrator option for every point")
    p.add_argument("--discretisation", choices=("converged", "paper"), default=None,
                   help="converged (default) or paper (the bead chain of the paper)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep; exit code 0, or raise a FlagellaError (exit 2)."""
    from flagella.simulation.params import FilamentParams, SimOptions, apply_overrides, parse_set
    from flagella.simulation.sweep import run_sweep

    changes = parse_set(args.sets)
    base = SimOptions(discretisation=getattr(args, "discretisation", None) or "converged")
    _, options = apply_overrides(FilamentParams(), base, changes)
    param_names = set(FilamentParams().to_dict())
    overrides = {k: v for k, v in changes.items() if k in param_names}
    table = run_sweep(args.name, args.out, scheduler=args.scheduler, points=args.points,
                      beats=args.beats, n_workers=args.workers, options=options,
                      overrides=overrides, progress=not args.no_progress)
    n_ok = int(table["complete"].sum())
    print(f"sweep {args.name}: {n_ok}/{len(table)} points complete -> "
          f"{args.out / (args.name + '.csv')}, {args.out / (args.name + '.png')}",
          file=sys.stdout)
    if n_ok < len(table):
        first = table.loc[~table["complete"].astype(bool), "error"].iloc[0]
        print(f"  {len(table) - n_ok} point(s) failed, e.g.: {first}", file=sys.stderr)
    return 0
