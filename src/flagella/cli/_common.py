"""Small helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import math

from flagella.errors import ParameterError

__all__ = ["DefaultsHelpFormatter", "out_folder", "parse_xy", "progress_printer",
           "check_number_options", "check_parallel_options", "warn", "check_video_options",
           "check_parallel_companions"]


def warn(command: str, message: str) -> None:
    """``flagella COMMAND: warning: MESSAGE`` on stderr (an option that changes nothing)."""
    import sys

    print(f"flagella {command}: warning: {message}", file=sys.stderr, flush=True)


#: Options of analyze and fit that concern a video only (it is tracked first): name → flag.
VIDEO_OPTIONS = {"pixel_size_um": "--pixel-size-um", "invert": "--invert",
                 "y_axis": "--y-axis"}


def check_video_options(args, inputs) -> None:
    """Refuse a video-only option (``--pixel-size-um``, ``--invert``, ``--y-axis``) when no
    input is a video: it would change nothing, while the user expects it to.

    ``inputs``: the inputs with folders expanded. Options left unset (None, False) pass.
    """
    from flagella.workflow.inputs import is_video

    given = [flag for name, flag in VIDEO_OPTIONS.items()
             if getattr(args, name, None) not in (None, False)]
    if not given or any(is_video(p) for p in inputs):
        return
    shown = ", ".join(str(p) for p in inputs[:3]) + (" ..." if len(inputs) > 3 else "")
    raise ParameterError(
        f"{' and '.join(given)} appl{'ies' if len(given) == 1 else 'y'} to a video (which is "
        f"tracked first), and no input is one ({shown}); midline, XYZ and kymograph files are "
        "already in µm in the displayed frame: leave the option out")


def check_parallel_companions(args, command: str, *, batch: bool,
                              one_input_parallel: bool = False) -> None:
    """Warn about parallel options that change nothing: ``--workers`` beside ``--scheduler``
    (the scheduler's workers are used), ``--workers``/``--scheduler`` for one input (analysed
    in this process, unless ``one_input_parallel``: fit spreads one input's simulations),
    ``--recursive`` without a folder input.

    Warned, not refused: the results are those asked for, only the way they are computed is
    not the one the option names."""
    if getattr(args, "scheduler", None) and getattr(args, "workers", None) is not None:
        warn(command, f"--workers {args.workers} is not used with --scheduler (the "
                      "scheduler's own workers run the work)")
    if not batch and not one_input_parallel:
        for flag, v in (("--scheduler", getattr(args, "scheduler", None)),
                        ("--workers", getattr(args, "workers", None))):
            if v is not None:
                warn(command, f"{flag} {v} is not used: one input is analysed in this "
                              "process (it applies to several inputs or a folder)")
    if getattr(args, "recursive", False) and not batch:
        warn(command, "--recursive is not used: no input is a folder")


def out_folder(text: str):
    """argparse ``type`` of ``--out``: a Path, refusing an empty name (which would be '.')."""
    import argparse
    from pathlib import Path

    if not str(text).strip():
        raise argparse.ArgumentTypeError("is empty; give an output folder")
    return Path(text)


def parse_xy(text: str | None, *, flag: str) -> tuple[float, float] | None:
    """Parse ``"X,Y"`` (µm) or return None."""
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"{flag} expects two numbers 'X,Y' in µm, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ParameterError(f"{flag} expects two finite numbers 'X,Y' in µm, got {text!r}")
    return x, y


def parse_range_hz(text: str | None, *, flag: str) -> tuple[float, float] | None:
    """Parse ``"LO,HI"`` (Hz, 0 < LO < HI) or return None."""
    if text is None:
        return None
    try:
        lo, hi = (float(v) for v in str(text).split(","))
    except ValueError:
        lo = hi = math.nan
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ParameterError(f"{flag} expects two frequencies 'LO,HI' in Hz with 0 < LO < HI, "
                             f"e.g. 10,40; got {text!r}")
    return lo, hi


def check_number_options(args, *, positive=(), non_negative=(), finite=(), counts=()) -> None:
    """Refuse, before any work, option values that are not finite / positive / counts.

    Each name is an ``args`` attribute (``kymograph_ds_um`` for ``--kymograph-ds-um``);
    options left unset (None) are skipped; list values are checked element by element.
    """
    for kind, names in (("positive", positive), ("non_negative", non_negative),
                        ("finite", finite), ("count", counts)):
        for name in names:
            v = getattr(args, name, None)
            if v is None:
                continue
            flag = "--" + name.replace("_", "-")
            for x in (v if isinstance(v, list | tuple) else [v]):
                if kind == "count":
                    if isinstance(x, bool) or int(x) != x or x < 1:
                        raise ParameterError(f"{flag} must be a positive integer, got {x!r}")
                    continue
                ok = math.isfinite(x) and (kind == "finite" or x > 0
                                           or (kind == "non_negative" and x == 0))
                if not ok:
                    need = {"positive": "> 0", "non_negative": ">= 0", "finite": ""}[kind]
                    raise ParameterError(f"{flag} must be a finite number {need}, got {x!r}"
                                         .replace("number , got", "number, got"))


def check_parallel_options(args) -> None:
    """``--workers`` a positive integer and ``--scheduler`` reachable, before any work."""
    from flagella.distributed import check_scheduler, check_workers

    check_workers(getattr(args, "workers", None))
    if getattr(args, "scheduler", None):
        check_scheduler(args.scheduler)


def progress_printer(prefix: str, *, quiet: bool = False):
    """A callable printing ``prefix: step`` lines to stderr (nothing when quiet);
    :func:`flagella.workflow.progress.printer`."""
    from flagella.workflow.progress import printer

    return printer(prefix, quiet=quiet)


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """Adds ``(default: X)`` to an option's help unless the help already says its default or
    there is none to say (None, False, an empty list)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if ("default" in text or d is None or d is False or d == [] or d is argparse.SUPPRESS
                or not action.option_strings):
            return text
        return f"{text} (default: {d})"
