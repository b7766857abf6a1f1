"""The ``flagella`` command: parses options and calls :mod:`flagella.workflow` (the library
the Python API also uses); maps FlagellaError to exit code 2.

Each sub-command lives in its own module ``flagella.cli.<name>`` with two functions,
``register(subparsers)`` (adds its parser and sets ``func``) and ``run(args) -> int``.
Any :class:`~flagella.errors.FlagellaError` becomes a one-paragraph message on stderr
and exit code 2; no traceback reaches the user for bad input. SIGTERM is turned into
:class:`Terminated` (a KeyboardInterrupt) so that staging folders and clusters are cleaned
up on the way out; the exit code is then 143 (130 for Ctrl-C). A command with ``--out``
holds that folder's lock (:mod:`flagella.io.lock`) while it runs: a second run into the
same folder is refused.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading

from flagella import __version__
from flagella.errors import FlagellaError

__all__ = ["main", "console", "build_parser", "COMMANDS", "Terminated"]

#: Sub-command modules, in the order ``flagella --help`` lists them.
COMMANDS = ("demo", "analyze", "track", "theory", "simulate", "sweep", "fit")


#: Commands of pure arithmetic on the options, where a NumPy overflow is a bad input.
_STRICT_FLOATS = ("theory",)


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM."""


def _on_sigterm(signum, frame):  # pragma: no cover - exercised by the fault tests
    raise Terminated()


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors exit with code 2 and a clear message, suggesting
    the nearest option or command for a typo (``--fsp`` → ``--fps``)."""

    def error(self, message: str) -> None:  # pragma: no cover - argparse path
        from flagella.cli._suggest import hint_for_choice

        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}{hint_for_choice(message)}\n")

    def parse_args(self, args=None, namespace=None):
        """As argparse's, with unknown arguments named beside the nearest known options."""
        from flagella.cli._suggest import hint_for_unknown

        argv = list(sys.argv[1:] if args is None else args)
        ns, extras = self.parse_known_args(argv, namespace)
        if extras:
            sub = getattr(self, "_commands", {}).get(getattr(ns, "command", None), self)
            sub.error(f"unrecognized arguments: {' '.join(extras)}"
                      + hint_for_unknown(extras, argv, sub))
        return ns


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every available sub-command."""
    parser = _Parser(
        prog="flagella",
        description="Tracking, waveform analysis, theory and simulation of beating flagella.",
    )
    parser.add_argument("--version", action="version", version=f"flagella {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    parser._commands = sub.choices  # name -> sub-command parser, for the typo hints
    for name in COMMANDS:
        modname = f"flagella.cli.{name}"
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name == modname:  # command not built yet in this tree
                continue
            raise
        mod.register(sub)
    return parser


def _extreme_options(args) -> str:
    """The numeric options of ``args`` far from a physical range (else all of them)."""
    import math

    nums = {k: v for k, v in vars(args).items()
            if isinstance(v, int | float) and not isinstance(v, bool)}
    far = {k: v for k, v in nums.items()
           if not math.isfinite(v) or abs(v) > 1e6 or (v != 0 and abs(v) < 1e-6)}
    pick = far or nums
    return ", ".join(f"--{k.replace('_', '-')} {v:g}" for k, v in pick.items()) or "these inputs"


#: Commands that may start a local Dask cluster (Ctrl-C there: :mod:`flagella.cli._interrupt`).
_DASK_COMMANDS = ("analyze", "fit", "sweep")


def _interrupts(args):
    """Quiet Ctrl-C for the commands that run a Dask cluster (else nothing; ``analyze`` of
    one input runs none: importing dask for it took 0.2 s)."""
    import contextlib

    if args.command not in _DASK_COMMANDS:
        return contextlib.nullcontext()
    if args.command == "analyze":
        from flagella.cli.analyze import runs_batch

        if not runs_batch(args):
            return contextlib.nullcontext()
    from flagella.cli._interrupt import quiet_interrupts

    return quiet_interrupts()


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:  # Ctrl-C while the commands are imported
        print("flagella: interrupted", file=sys.stderr)
        return 130
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        from flagella.io.lock import output_lock

        # one run at a time per output folder: a second run into it is refused (exit 2)
        with output_lock(getattr(args, "out", None)), _interrupts(args):
            if args.command in _STRICT_FLOATS:
                import numpy as np

                with np.errstate(over="raise", divide="raise", invalid="raise"):
                    return int(args.func(args) or 0)
            return int(args.func(args) or 0)
    except FlagellaError as exc:
        print(f"flagella {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:  # an optional package missing (or broken) at run time
        name = getattr(exc, "name", None) or "a package"
        print(f"flagella {args.command}: error: this needs the package {name}, which cannot "
              f"be imported ({exc}); install it (pip install {name}) and run again",
              file=sys.stderr)
        return 2
    except MemoryError:
        print(f"flagella {args.command}: error: out of memory; the input or the options ask "
              "for more than this machine holds", file=sys.stderr)
        return 2
    except (OverflowError, FloatingPointError) as exc:
        print(f"flagella {args.command}: error: the computation overflows ({exc}) with "
              f"{_extreme_options(args)}; give values in a physical range", file=sys.stderr)
        return 2
    except OSError as exc:
        where = exc.filename if exc.filename is not None else "a file"
        print(f"flagella {args.command}: error: {where}: {exc.strerror or exc}",
              file=sys.stderr)
        return 2
    except Terminated:
        print(f"flagella {args.command}: terminated (SIGTERM); nothing half-written was left",
              file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"flagella {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def console() -> None:
    """The ``flagella`` console script and ``python -m flagella``: :func:`main`, then the
    process ends at once with its exit code (:func:`exit_now`)."""
    exit_now(main())


def exit_now(code: int) -> None:
    """End the process with ``code`` once everything an exit must do is done: the other
    non-daemon threads joined, the exit handlers run (:mod:`atexit`: multiprocessing's
    children, logging, Dask, ``weakref.finalize``), stdout and stderr flushed. What is
    skipped is the interpreter's teardown of every module loaded, which writes nothing and
    took 0.3–0.7 s after a tracking or an analysis (numba's compiled code, SciPy,
    matplotlib, xarray) on one core. Every output is closed and in place when
    :func:`main` returns (written to a staging name, moved in)."""
    import atexit
    import os

    here = threading.current_thread()
    for t in threading.enumerate():
        if t is not here and not t.daemon:
            t.join()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing left to write
            pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    console()
