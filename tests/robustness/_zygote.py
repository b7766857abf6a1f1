"""A warm parent for the fault tests: imports flagella once, then forks one child per request.

Protocol (one JSON object a line): the test writes ``{"argv": [...], "log": path}``; this
process forks a child that runs ``flagella.cli.main.main(argv)`` with stdout and stderr in
``log``, answers ``{"pid": PID}`` at once and ``{"exit": CODE}`` (negative: killed by that
signal) when the child ends. This process starts no thread, so forking it is safe, and each
child skips the seconds of imports a fresh ``python -m flagella`` would need.
"""

from __future__ import annotations

import json
import os
import sys


def _warm() -> None:
    """Import everything and run one small analysis (compiles and caches what it needs)."""
    import contextlib
    import io
    import tempfile
    import threading
    from pathlib import Path

    import flagella.fitting  # noqa: F401
    import flagella.simulation.sweep  # noqa: F401
    from flagella.cli.main import main
    from flagella.io.midlines import write_midline_csv
    from flagella.synthetic import SyntheticBeat, synthetic_recording

    with tempfile.TemporaryDirectory() as d:
        syn = synthetic_recording(SyntheticBeat(), duration_s=1.2, noise_um=0.01)
        p = write_midline_csv(Path(d) / "w.csv", syn.recording.midlines_um, fps=500,
                              head_um=syn.head_um)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            main(["analyze", str(p), "--out", str(Path(d) / "o"), "--quiet", "--no-theory"])
    if threading.active_count() != 1:  # forking is only safe without other threads
        raise RuntimeError(f"zygote has {threading.active_count()} threads")


def _child(req: dict) -> int:
    fd = os.open(req["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    from flagella.cli.main import main

    try:
        rc = main(req["argv"])
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # noqa: BLE001 - report, never return into the parent's loop
        import traceback

        traceback.print_exc()
        rc = 1
    sys.stdout.flush()
    sys.stderr.flush()
    return int(rc)


def serve() -> None:
    _warm()
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        pid = os.fork()
        if pid == 0:
            os._exit(_child(req))
        print(json.dumps({"pid": pid}), flush=True)
        _, status = os.waitpid(pid, 0)
        print(json.dumps({"exit": os.waitstatus_to_exitcode(status)}), flush=True)


if __name__ == "__main__":
    serve()
