"""``flagella fit``: fit the active-filament model to a recording."""

from __future__ import annotations

import argparse
from pathlib import Path

from flagella.cli._common import parse_xy, progress_printer

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``fit`` parser."""
    p = sub.add_parser(
        "fit",
        help="fit κ, T1, λ/L (modes) and T2, ψ (rotation) of the filament model to a recording",
        description="Analyses INPUT (any format of `flagella analyze`), then fits the active "
        "elastic-filament model: κ, T1, λ/L and the untracked tip length to the first two "
        "principal modes and the curvature amplitude, then T2 and ψ to the rotation velocity "
        "and the second-harmonic amplitude (Supplementary Notes; Suppl. Fig. 6).",
    )
    p.add_argument("input", metavar="INPUT")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--fps", type=float, help="frame rate (Hz), if the file lacks it")
    p.add_argument("--tether", help="tether point X,Y in µm")
    p.add_argument("--start-um", type=float,
                   help="arclength from the tether to the first tracked point, µm "
                        "(default: measured; 7.2 for kymographs)")
    p.add_argument("--max-evaluations", type=int, default=150,
                   help="simulations allowed in the first stage (150)")
    p.add_argument("--no-rotation", action="store_true", help="skip the T2, ψ stage")
    p.add_argument("--flip-sign", action="store_true", help="negate a kymograph's curvature")
    p.add_argument("--kymograph-ds-um", type=float, default=0.9)
    p.add_argument("--pixel-size-um", type=float, help="video: µm per pixel")
    p.add_argument("--invert", action="store_true", help="video: dark flagellum on bright")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args) -> int:
    """Analyse, fit, write fit.json, fit_params.toml, figures and simulated midlines."""
    import matplotlib.pyplot as plt

    from flagella.analysis.pipeline import analyze
    from flagella.cli.analyze import load_input
    from flagella.fitting import fit_model
    from flagella.fitting.figures import fig_fit_modes, fig_fit_rotation
    from flagella.io.atomic import atomic_path, write_json, write_text
    from flagella.io.outputs import staged_output_dir
    from flagella.simulation.params import params_to_toml

    say = progress_printer("fit", quiet=args.quiet)
    rec, _ = load_input(args.input, args, say)
    exp = analyze(rec, tether_um=parse_xy(args.tether, flag="--tether"), progress=say)
    fit = fit_model(exp, start_um=args.start_um, fit_rotation=not args.no_rotation,
                    max_evaluations=args.max_evaluations, progress=say)
    out = Path(args.out)
    with staged_output_dir(out) as st:
        write_json(st / "fit.json", fit.to_dict())
        write_text(st / "fit_params.toml", params_to_toml(fit.params))
        for name, fn in (("fit_modes", fig_fit_modes), ("fit_rotation", fig_fit_rotation)):
            fig = fn(exp, fit)
            if fig is not None:
                with atomic_path(st / f"{name}.png") as tmp:
                    fig.savefig(tmp, dpi=100)
                plt.close(fig)
    p = fit.params
    print(f"fitted: kappa {p.kappa:.3g} nN·µm², T1 {p.T1:.3g} nN·µm, T2 {p.T2:.3g} nN·µm, "
          f"psi {p.psi:.3g} rad, lambda/L {p.wavelength_over_length:.3g}, L {p.length_um:.1f} µm")
    measured = fit.targets["rotation_hz"]
    print(f"mode distance {fit.achieved['mode_distance']:.3f}; rotation model "
          f"{fit.achieved['rotation_hz']:.3f} Hz, measured "
          + (f"{measured:.3f} Hz" if measured is not None else
             "unavailable (no positions: T2 and ψ kept at their starting values)"))
    for w in fit.warnings:
        print(f"warning: {w}")
    print(f"results in {out}/ (fit.json, fit_params.toml for `flagella simulate --config`, "
          "fit_modes.png, fit_rotation.png)")
    return 0
