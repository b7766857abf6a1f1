"""``flagella demo``: the main job on built-in synthetic data, with its report.

The demo renders a synthetic dark-field video of a tethered sperm (known beat, known
rotation), tracks it, analyses the tracked midlines like a real recording, adds the
theory's predictions, writes the report and prints the recovered values beside the truth.

The video (1.1 GB for the default 12 s) is rendered into a temporary folder beside
``--out`` and removed as soon as it is tracked, unless ``--keep-video`` asks for it
(``DIR/input/demo.tif``). At the end the demo lists every file it wrote with its size.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

from flagella.cli._common import progress_printer

#: Longest demo recording, s (the video costs about 92 MB per second of recording).
MAX_DURATION_S = 600.0

__all__ = ["register", "run"]

#: Frame size of the demo video (H, W) in pixels at 0.34 µm per pixel (non-square).
DEMO_SHAPE = (288, 320)
_FPS = 500.0


def video_bytes(duration_s: float) -> int:
    """Size in bytes of the demo's 16-bit video of ``duration_s`` seconds (pixel data)."""
    return int(round(duration_s * _FPS)) * DEMO_SHAPE[0] * DEMO_SHAPE[1] * 2


def human_size(n_bytes: float) -> str:
    """``1234567`` → ``'1.2 MB'`` (decimal units)."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n_bytes < 1000 or unit == "TB":
            return f"{n_bytes:.0f} {unit}" if unit == "B" else f"{n_bytes:.1f} {unit}"
        n_bytes /= 1000.0
    return f"{n_bytes:.1f} TB"  # pragma: no cover


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` parser."""
    p = sub.add_parser(
        "demo",
        help="render, track and analyse a built-in synthetic tethered sperm; write a report",
        description="Renders a synthetic dark-field recording of a tethered sperm (500 "
        "frames/s, 0.34 µm/pixel, SNR ≈ 10) whose second harmonic waxes and wanes and whose "
        "rotation follows the torque balance of resistive-force theory; tracks it, analyses "
        "it like a real recording, writes the report, and compares the recovered values "
        "with the truth. The video is rendered into a temporary folder beside --out and "
        "removed once tracked (--keep-video keeps it); at the end the demo lists every file "
        "it wrote with its size.",
    )
    p.add_argument("--out", default="flagella-demo", help="output folder (default flagella-demo)")
    p.add_argument("--duration-s", type=float, default=12.0,
                   help=f"length of the recording, s (default 12; at most {MAX_DURATION_S:g})")
    p.add_argument("--from-midlines", action="store_true",
                   help="skip the video: analyse the synthetic midlines directly (faster)")
    p.add_argument("--keep-video", action="store_true",
                   help="keep the rendered video as DIR/input/demo.tif (16-bit TIFF, about "
                   "92 MB per second of recording; by default it is rendered into a "
                   "temporary folder and removed once tracked)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=run)


def _video(syn, path: Path, say, *, progress: bool) -> Path:
    import numpy as np

    from flagella.synthetic.microscope import default_origin_um, iter_render_frames, write_tiff

    origin = default_origin_um(syn.midlines_true_um, syn.head_um, DEMO_SHAPE,
                               pixel_size_um=0.34)
    n = len(syn.time_s)
    say(f"rendering {n} frames of {DEMO_SHAPE[1]}×{DEMO_SHAPE[0]} pixels (dark field, SNR 10) "
        f"into {path} ({human_size(video_bytes(n / _FPS))})")
    frames = iter_render_frames(syn.midlines_true_um, syn.head_um, shape=DEMO_SHAPE,
                                pixel_size_um=0.34, origin_um=origin, seed=2)
    if progress:
        frames = _with_progress(frames, n)
    return write_tiff(path, frames, pixel_size_um=0.34, fps=_FPS, shape=(n, *DEMO_SHAPE),
                      dtype=np.uint16)


def _with_progress(chunks, n_frames: int):
    """Pass chunks of frames through, advancing a progress bar on stderr."""
    from tqdm import tqdm

    with tqdm(total=n_frames, desc="rendering demo video", unit="frame", file=sys.stderr,
              leave=False) as bar:
        for chunk in chunks:
            yield chunk
            bar.update(len(chunk))


def _track_demo_video(syn, out: Path, *, keep: bool, say, quiet: bool):
    """Render, track; the video kept in ``out/input`` or removed afterwards."""
    from dataclasses import replace

    from flagella.tracking import track_video
    from flagella.workflow.progress import bars_wanted

    bars = bars_wanted(quiet=quiet)  # a bar only on a terminal; the say() lines otherwise
    if keep:
        (out / "input").mkdir(parents=True, exist_ok=True)
        video = _video(syn, out / "input" / "demo.tif", say, progress=bars)
        say(f"tracking {video}")
        return track_video(video, progress=bars)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.demo-video-", dir=out.parent))
    try:
        video = _video(syn, tmp / "demo.tif", say, progress=bars)
        say(f"tracking {video}")
        result = track_video(video, progress=bars)
        # the file is gone once tracked: name the recording for what it was
        name = "flagella demo: synthetic video (not kept; --keep-video keeps it)"
        result.recording = replace(result.recording, source=name,
                                   meta={**result.recording.meta, "source": name})
        result.source_name = name
        return result
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        say(f"removed the temporary video {tmp / 'demo.tif'} (--keep-video keeps it)")


def written_files(out: Path) -> list[tuple[Path, int]]:
    """Every visible file under ``out`` with its size in bytes, sorted by path."""
    files = [f for f in out.rglob("*") if f.is_file()
             and not any(part.startswith(".") for part in f.relative_to(out).parts)]
    return [(f, f.stat().st_size) for f in sorted(files)]


def _print_written(out: Path) -> None:
    files = written_files(out)
    total = sum(size for _, size in files)
    print(f"wrote {len(files)} files, {human_size(total)}, into {out}/:")
    for f, size in files:
        print(f"  {str(f.relative_to(out)):<44} {human_size(size):>9}")


def run(args) -> int:
    """Make the data, track, analyse, report, and compare with the truth."""
    import numpy as np

    from flagella.errors import ParameterError
    from flagella.io.midlines import write_midline_csv
    from flagella.io.outputs import staged_output_dir
    from flagella.io.validate import check_output_dir
    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.demo import demo_beat, demo_recording
    from flagella.workflow.analysis import analyze

    d = args.duration_s
    if not (math.isfinite(d) and 0 < d <= MAX_DURATION_S):
        raise ParameterError(f"--duration-s must be a number of seconds in (0, "
                             f"{MAX_DURATION_S:g}], got {d!r}")
    if args.keep_video and args.from_midlines:
        raise ParameterError("--keep-video keeps the rendered video, and --from-midlines "
                             "renders none (it analyses the synthetic midlines directly); "
                             "leave one of them out")
    out = check_output_dir(args.out)
    say = progress_printer("demo", quiet=args.quiet)
    tracking = None
    if args.from_midlines:
        say(f"making {args.duration_s:g} s of synthetic midlines (500 frames/s)")
        syn = demo_recording(duration_s=args.duration_s)
        rec = syn.recording
        with staged_output_dir(out / "input") as stage:
            write_midline_csv(stage / "midlines.csv", rec.midlines_um, fps=rec.fps,
                              head_um=syn.head_um)
    else:
        syn = synthetic_recording(demo_beat(), duration_s=args.duration_s, fps=_FPS,
                                  point_spacing_um=0.3, seed=1)
        tracking = _track_demo_video(syn, out, keep=args.keep_video, say=say,
                                     quiet=args.quiet)
        rec = tracking
    # the library's analysis, as `flagella analyze` runs it (a tracking keeps its QC, which
    # the analysis writes into tracking/ so that the report links it)
    analysis = analyze(rec, progress=say, warn=_warning)
    res = analysis.result
    say("writing outputs and report")
    paths = analysis.save(out)
    s = res.summary
    sp = res.spectrograms[res.reference_s0_um]
    t = sp.time_s
    truth = {
        # the beat rate (mean rate of the beat phase), not the spectral peak fundamental_hz
        "beat_frequency_hz": (syn.beat.beat_hz, s["beat_frequency_hz"]),
        # the recording's C2 is the RMS of the windows' amplitudes (docs/analysis.md)
        "C2_per_um (rms)": (float(np.sqrt(np.mean(syn.beat.c2_per_um(t) ** 2))),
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
    cor = s["correlation"]
    sig = (f"p = {cor['p_value']:.3g} against surrogate second-harmonic series"
           if cor.get("p_value") is not None else "significance not testable")
    print(f"R = {cor['R']:.3f} (eq. 6), centred correlation {cor.get('R_centred') or 0:.3f}, "
          f"{sig} (the demo turns as resistive-force theory predicts)")
    pred = s["predicted_rotation_hz"]
    print(f"rotation predicted from the measured harmonics (Hz): torque balance on the shape "
          f"{pred['balance']:.3f}, on the tracked midlines "
          f"{pred.get('balance_midlines', float('nan')):.3f}; straight-rod balance (S7) "
          f"{pred['exact']:.3f}; corrected closed form {pred['corrected']:.3f}; eq. 4 as "
          f"printed {pred['eq4']:.3f}; measured mean {s['rotation_hz']['mean']:.3f}")
    if s.get("steering"):  # the demo's rotation follows its second-harmonic intensity
        print(f"steering over time (truth: second harmonic): {s['steering']['summary']}")
    _print_written(out)
    print(f"report: {paths['report'].resolve()}")
    return 0


def _warning(msg: str) -> None:
    """A warning of the analysis on stderr, as ``flagella analyze`` prints it."""
    import sys

    print(f"WARNING: {msg}", file=sys.stderr, flush=True)
