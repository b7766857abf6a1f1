"""``flagella demo``: the main job on built-in synthetic data, with its report."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from flagella.cli._common import progress_printer

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` parser."""
    p = sub.add_parser(
        "demo",
        help="run the whole pipeline on a built-in synthetic tethered sperm and write a report",
        description="Makes a synthetic tethered-sperm recording with known harmonics and "
        "rotation, analyses it like a real one and writes the report; prints where it is and "
        "how the recovered values compare with the truth.",
    )
    p.add_argument("--out", default="flagella-demo", help="output folder (default flagella-demo)")
    p.add_argument("--duration-s", type=float, default=20.0, help="length of the recording, s")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=run)


def run(args) -> int:
    """Make the data, analyse, report, and compare with the truth."""
    import numpy as np

    from flagella.analysis.pipeline import analyze
    from flagella.io.midlines import write_midline_csv
    from flagella.io.outputs import staged_output_dir, write_analysis_outputs
    from flagella.synthetic.demo import demo_recording

    say = progress_printer("demo", quiet=args.quiet)
    out = Path(args.out)
    say(f"making a {args.duration_s:g}-s synthetic recording (500 frames/s)")
    syn = demo_recording(duration_s=args.duration_s)
    with staged_output_dir(out / "input") as stage:
        write_midline_csv(stage / "midlines.csv", syn.recording.midlines_um,
                          fps=syn.recording.fps, head_um=syn.head_um)
    res = analyze(syn.recording, progress=say)
    try:
        from flagella.analysis.predictions import add_predictions

        res = add_predictions(res)
    except ImportError:
        pass
    say("writing outputs and report")
    paths = write_analysis_outputs(res, out)
    s = res.summary
    sp = res.spectrograms[res.reference_s0_um]
    t = sp.time_s
    truth = {
        "fundamental_hz": (syn.beat.beat_hz, s["fundamental_hz"]),
        "C2_per_um (median)": (float(np.median(syn.beat.c2_per_um(t))),
                               s["second_harmonic"]["amplitude_per_um"]),
        "rotation_hz (mean)": (float(np.mean(syn.truth["rotation_hz"])),
                               s["rotation_hz"]["mean"]),
        "wavelength_um": (syn.beat.wavelength_um, s["wavelength_um"]),
    }
    (out / "truth.json").write_text(json.dumps({k: {"truth": a, "measured": b}
                                                for k, (a, b) in truth.items()}, indent=2))
    print("quantity               truth     measured")
    for k, (a, b) in truth.items():
        print(f"{k:<22} {a:9.4f} {b:9.4f}")
    print(f"R = {s['correlation']['R']:.3f} (the demo turns as resistive-force theory predicts)")
    pred = s.get("predicted_rotation_hz")
    if pred:
        print(f"rotation predicted from the measured harmonics (Hz): torque balance on the "
              f"shape {pred['balance']:.3f}, on the tracked midlines "
              f"{pred.get('balance_midlines', float('nan')):.3f}; straight-rod balance (S7) "
              f"{pred['exact']:.3f}; corrected closed form {pred['corrected']:.3f}; eq. 4 as "
              f"printed {pred['eq4']:.3f}; measured mean {s['rotation_hz']['mean']:.3f}")
    print(f"report: {paths['report'].resolve()}")
    return 0
