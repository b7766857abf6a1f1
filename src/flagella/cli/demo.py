"""``flagella demo``: the main job on built-in synthetic data, with its report.

The demo renders a synthetic dark-field video of a tethered sperm (known beat, known
rotation), tracks it, analyses the tracked midlines like a real recording, adds the
theory's predictions, writes the report and prints the recovered values beside the truth.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from flagella.cli._common import progress_printer

__all__ = ["register", "run"]

#: Frame size of the demo video (H, W) in pixels at 0.34 µm per pixel (non-square).
DEMO_SHAPE = (288, 320)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` parser."""
    p = sub.add_parser(
        "demo",
        help="render, track and analyse a built-in synthetic tethered sperm; write a report",
        description="Renders a synthetic dark-field recording of a tethered sperm (500 "
        "frames/s, 0.34 µm/pixel, SNR ≈ 10) whose second harmonic waxes and wanes and whose "
        "rotation follows the torque balance of resistive-force theory; tracks it, analyses "
        "it like a real recording, writes the report, and compares the recovered values "
        "with the truth.",
    )
    p.add_argument("--out", default="flagella-demo", help="output folder (default flagella-demo)")
    p.add_argument("--duration-s", type=float, default=12.0, help="length of the recording, s")
    p.add_argument("--from-midlines", action="store_true",
                   help="skip the video: analyse the synthetic midlines directly (faster)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=run)


def _video(syn, path: Path, say) -> Path:
    import numpy as np

    from flagella.synthetic.microscope import default_origin_um, iter_render_frames, write_tiff

    origin = default_origin_um(syn.midlines_true_um, syn.head_um, DEMO_SHAPE,
                               pixel_size_um=0.34)
    n = len(syn.time_s)
    say(f"rendering {n} frames of {DEMO_SHAPE[1]}×{DEMO_SHAPE[0]} pixels (dark field, SNR 10)")
    frames = iter_render_frames(syn.midlines_true_um, syn.head_um, shape=DEMO_SHAPE,
                                pixel_size_um=0.34, origin_um=origin, seed=2)
    return write_tiff(path, frames, pixel_size_um=0.34, fps=500.0, shape=(n, *DEMO_SHAPE),
                      dtype=np.uint16)


def run(args) -> int:
    """Make the data, track, analyse, report, and compare with the truth."""
    import numpy as np

    from flagella.analysis.pipeline import analyze
    from flagella.analysis.predictions import add_predictions
    from flagella.io.midlines import write_midline_csv
    from flagella.io.outputs import staged_output_dir, write_analysis_outputs
    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.demo import demo_beat, demo_recording

    say = progress_printer("demo", quiet=args.quiet)
    out = Path(args.out)
    tracking = None
    if args.from_midlines:
        say(f"making {args.duration_s:g} s of synthetic midlines (500 frames/s)")
        syn = demo_recording(duration_s=args.duration_s)
        rec = syn.recording
        with staged_output_dir(out / "input") as stage:
            write_midline_csv(stage / "midlines.csv", rec.midlines_um, fps=rec.fps,
                              head_um=syn.head_um)
    else:
        from flagella.tracking import track_video, write_tracking_outputs

        syn = synthetic_recording(demo_beat(), duration_s=args.duration_s, fps=500.0,
                                  point_spacing_um=0.3, seed=1)
        (out / "input").mkdir(parents=True, exist_ok=True)
        video = _video(syn, out / "input" / "demo.tif", say)
        say(f"tracking {video}")
        tracking = track_video(video, progress=not args.quiet)
        rec = tracking.recording
    res = add_predictions(analyze(rec, progress=say))
    say("writing outputs and report")
    paths = write_analysis_outputs(res, out)
    if tracking is not None:
        write_tracking_outputs(tracking, out / "tracking")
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
    if tracking is not None:
        q = tracking.quality
        print(f"tracked {int(q['tracked'].sum())} of {len(q)} frames; tracking QC in "
              f"{out / 'tracking'}/")
    print("quantity               truth     measured")
    for k, (a, b) in truth.items():
        print(f"{k:<22} {a:9.4f} {b:9.4f}")
    print(f"R = {s['correlation']['R']:.3f} (the demo turns as resistive-force theory predicts)")
    pred = s["predicted_rotation_hz"]
    print(f"rotation predicted from the measured harmonics (Hz): torque balance on the shape "
          f"{pred['balance']:.3f}, on the tracked midlines "
          f"{pred.get('balance_midlines', float('nan')):.3f}; straight-rod balance (S7) "
          f"{pred['exact']:.3f}; corrected closed form {pred['corrected']:.3f}; eq. 4 as "
          f"printed {pred['eq4']:.3f}; measured mean {s['rotation_hz']['mean']:.3f}")
    print(f"report: {paths['report'].resolve()}")
    return 0
