"""``flagella theory``: torque and rotation velocity of a two-harmonic beat.

For the head-clamped small-curvature waveform
C(s,t) = C0 + C1 cos(ks − 2πF t) + C2 cos(ks − 4πF t + φ), k = 2π/λ, prints the
exact RFT torque and rotation velocity beside the paper's closed forms (as printed)
and the corrected ones. ``--json`` prints one JSON object instead of a table.
"""

from __future__ import annotations

import argparse
import json
import math

from flagella.errors import ParameterError

__all__ = ["register", "run"]

_UNITS = (("_nN_um", "nN·µm"), ("_hz", "Hz"), ("_per_um2", "nN·s/µm²"), ("_per_um", "1/µm"),
          ("_um", "µm"), ("_rad", "rad"))


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``theory`` sub-command."""
    p = subparsers.add_parser(
        "theory",
        help="exact and closed-form RFT torque / rotation velocity of a two-harmonic beat",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--c1", type=float, required=True, metavar="C1",
                   help="first-harmonic curvature amplitude, 1/µm")
    p.add_argument("--c2", type=float, required=True, metavar="C2",
                   help="second-harmonic curvature amplitude, 1/µm")
    p.add_argument("--phi", type=float, required=True, metavar="PHI",
                   help="second-harmonic phase φ, rad")
    p.add_argument("--wavelength-um", type=float, required=True, metavar="LAMBDA",
                   help="wavelength λ, µm")
    p.add_argument("--length-um", type=float, required=True, metavar="L",
                   help="flagellar length L, µm")
    p.add_argument("--beat-hz", type=float, required=True, metavar="F",
                   help="fundamental beat frequency, Hz")
    p.add_argument("--c0", type=float, default=0.0, metavar="C0",
                   help="mean curvature, 1/µm (default 0)")
    p.add_argument("--drag-ratio", type=float, default=1.81, metavar="R",
                   help="ξ⊥/ξ∥ (default 1.81)")
    p.add_argument("--xi-par", type=float, default=0.69, metavar="XI",
                   help="tangential drag ξ∥ in fN·s/µm² (default 0.69)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--output", metavar="PATH", default=None,
                   help="also write the JSON object to PATH (atomically)")
    p.set_defaults(func=run)
    return p


def _check(flag: str, value: float, *, positive: bool) -> float:
    if not math.isfinite(value):
        raise ParameterError(f"{flag} must be a finite number, got {value}")
    if positive and value <= 0:
        raise ParameterError(f"{flag} must be > 0, got {value}")
    return value


def _unit(key: str) -> str:
    for token, unit in _UNITS:
        if token in key:
            return unit
    return ""


def run(args: argparse.Namespace) -> int:
    """Compute and print; returns the exit code."""
    from flagella.theory.drag import Drag
    from flagella.theory.predict import theory_table

    for flag, attr, positive in (
        ("--c1", "c1", False), ("--c2", "c2", False), ("--phi", "phi", False),
        ("--c0", "c0", False), ("--wavelength-um", "wavelength_um", True),
        ("--length-um", "length_um", True), ("--beat-hz", "beat_hz", True),
        ("--drag-ratio", "drag_ratio", True), ("--xi-par", "xi_par", True),
    ):
        _check(flag, getattr(args, attr), positive=positive)
    drag = Drag.from_fN(args.xi_par, args.drag_ratio)
    table = theory_table(c1_per_um=args.c1, c2_per_um=args.c2, phi_rad=args.phi,
                         wavelength_um=args.wavelength_um, length_um=args.length_um,
                         beat_hz=args.beat_hz, c0_per_um=args.c0, drag=drag)
    if args.output:
        from flagella.io.atomic import write_json

        write_json(args.output, table)
    if args.json:
        print(json.dumps(table, allow_nan=False))
        return 0
    width = max(len(k) for k in table)
    print("flagella theory: head-clamped beat C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ)")
    for key, value in table.items():
        print(f"  {key:<{width}}  {value: .6g} {_unit(key)}".rstrip())
    return 0
