"""``flagella track``: a microscopy recording in, sub-pixel midlines and QC images out."""

from __future__ import annotations

import argparse
from pathlib import Path

from flagella.cli._common import check_number_options, parse_xy
from flagella.errors import InputError
from flagella.workflow.tracking import read_tracking_params

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``track`` parser."""
    p = sub.add_parser(
        "track",
        help="track a tethered (or free-swimming) cell in a video: midlines, head, tether, "
        "quality flags",
        description="Track the flagellum and head of a tethered cell (or, with "
        "--free-swimmer, a freely swimming one) through a recording "
        "(TIFF/OME-TIFF stack, AVI/MP4/..., folder of numbered images, ND2) and write "
        "midlines.csv, tracking.nc, quality.csv, tracking_contact_sheet.png and "
        "tracking_overlay.gif into --out. Pixel size and frame rate come from the file's "
        "metadata unless given. Coordinates: x = column · pixel size and y up the displayed "
        "image, so rotation and curvature have the signs seen on the screen "
        "(counter-clockwise positive); --y-axis down keeps the image array's frame.",
    )
    p.add_argument("video", metavar="VIDEO", help="recording (file or folder of images)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--pixel-size-um", type=float, help="µm per pixel (overrides metadata)")
    p.add_argument("--fps", type=float, help="frames per second, Hz (overrides metadata)")
    p.add_argument("--invert", action="store_true",
                   help="dark cell on a bright background (phase contrast); default dark-field")
    p.add_argument("--head-side", choices=("left", "right", "top", "bottom"),
                   help="side of the image the head is on, if the head end is ambiguous")
    p.add_argument("--tether", help="tether point X,Y in µm, in the --y-axis frame "
                   "(default: least squares)")
    p.add_argument("--threshold", choices=("adaptive", "search"),
                   help="binarisation: noise-based hysteresis (default) or the paper's search")
    p.add_argument("--workers", type=int, help="worker processes (default: one per core, at "
                   "most 4; the midlines do not depend on it)")
    p.add_argument("--y-axis", choices=("up", "down"), default="up",
                   help="direction of y on the displayed image: up (default; rotation and "
                   "curvature as seen on the screen, y = (height − 1 − row) · pixel size) "
                   "or down (the image array's frame, y = row · pixel size: signs mirrored)")
    p.add_argument("--free-swimmer", action="store_true",
                   help="the cell swims freely: follow it across the field (frames where "
                   "another cell touches it are flagged), end its track where it leaves "
                   "the field (the reason in quality.csv and tracking_summary.json), no "
                   "tether")
    p.add_argument("--start", metavar="X,Y",
                   help="free swimmer: follow the cell whose head is nearest X,Y µm (in "
                   "the --y-axis frame) in the first frame (default: the only cell)")
    p.add_argument("--params", metavar="TOML",
                   help="TOML file with tracking parameters (top level or a [tracking] table)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)




def run(args) -> int:
    """Track, write the outputs, print a one-line summary; return 0."""
    from flagella.distributed import check_workers
    from flagella.io.validate import check_output_dir
    from flagella.workflow.progress import bars_wanted, printer
    from flagella.workflow.tracking import track

    check_number_options(args, positive=("pixel_size_um", "fps"))
    check_workers(args.workers)
    out = check_output_dir(args.out)
    if not Path(args.video).exists():
        raise InputError(f"{args.video}: no such file or folder")
    params = read_tracking_params(args.params) if args.params else None
    tether = parse_xy(args.tether, flag="--tether")
    start = parse_xy(args.start, flag="--start")
    if start is not None and not args.free_swimmer:
        from flagella.errors import ParameterError

        raise ParameterError("--start picks the free swimmer to follow: it needs "
                             "--free-swimmer")
    from flagella.cli._common import warn
    from flagella.workflow.inputs import metadata_conflicts, video_metadata

    own_fps, own_px = video_metadata(args.video)
    for note in metadata_conflicts(args.video, fps=args.fps, pixel_size_um=args.pixel_size_um,
                                   file_fps=own_fps, file_pixel_size_um=own_px):
        warn("track", note)
    bars = bars_wanted(quiet=args.quiet)
    printer("track", quiet=args.quiet or bars)(f"tracking {args.video}")
    # the process that draws the figures starts now: it imports its libraries on the other
    # core while this one starts the tracker
    from flagella.tracking.figure_process import start_figure_process

    with start_figure_process() as figures:
        result = track(args.video, pixel_size_um=args.pixel_size_um, fps=args.fps,
                       invert=args.invert, head_side=args.head_side, tether_um=tether,
                       threshold=args.threshold, workers=args.workers, y_axis=args.y_axis,
                       params=params, progress=bars, free_swimmer=args.free_swimmer,
                       start_um=start)
        paths = result.save(out, figure_process=figures)
    print(result.result.summary())
    print(f"outputs in {out}/ ({', '.join(p.name for p in paths.values())})")
    return 0
