"""Issue 24, failures that need real processes: two runs into one folder at once, and
Ctrl-C (SIGINT to the whole process group, as a terminal sends it) in the commands that run
a Dask cluster.

Decision for two runs into one folder: the second is refused (a lock held by the first,
``flagella.io.lock``), with a message naming the first; both "succeeding" meant files of
one replacing files of the other. The lock is the operating system's (``flock``) on the
folder itself: it dies with its process, is never left stale, and puts no file there.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and flock")

FLAGELLA = [sys.executable, "-m", "flagella"]


def _start(argv, cwd, *, stdout=subprocess.PIPE) -> subprocess.Popen:
    """``flagella ARGV`` in its own process group (as a shell job), text pipes."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([*FLAGELLA, *map(str, argv)], cwd=cwd, stdout=stdout,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, env=env)


class _Lines:
    """Collect a pipe's lines in a thread; wait for one that holds a word."""

    def __init__(self, pipe):
        self.lines: list[str] = []
        self._t = threading.Thread(target=self._read, args=(pipe,), daemon=True)
        self._t.start()

    def _read(self, pipe):
        for line in pipe:
            self.lines.append(line)

    def wait_for(self, word: str, proc, timeout: float = 120.0) -> None:
        t0 = time.monotonic()
        while not any(word in ln for ln in self.lines):
            if proc.poll() is not None or time.monotonic() - t0 > timeout:
                raise AssertionError(f"never saw {word!r}: {''.join(self.lines)}")
            time.sleep(0.05)

    def text(self) -> str:
        self._t.join(timeout=30)
        return "".join(self.lines)


def _wait_for_file(path: Path, proc, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, f"{path} never appeared"
        time.sleep(0.02)


# ---------------------------------------------------------------- two runs into one folder
def test_a_second_run_into_a_busy_folder_is_refused_and_the_first_finishes(small_cell_csv,
                                                                           tmp_path):
    """Two real processes: the first holds OUT's lock (it is stopped with SIGSTOP once it
    works, so that the overlap is certain); the second exits with 2 naming the first and
    writes nothing; the first then finishes with all its results."""
    out = tmp_path / "out"
    first = _start(["analyze", small_cell_csv, "--out", out, "--no-report"], tmp_path)
    lines = _Lines(first.stderr)
    lines.wait_for("cell.csv: curvature", first)  # its first progress line: the lock is held
    os.kill(first.pid, signal.SIGSTOP)
    try:
        second = subprocess.run([*FLAGELLA, "simulate", "--duration-s", "0.2", "--out",
                                 str(out), "--quiet"], capture_output=True, text=True,
                                timeout=120, cwd=tmp_path)
    finally:
        os.kill(first.pid, signal.SIGCONT)
    assert second.returncode == 2, second.stderr
    assert "is writing into this folder" in second.stderr
    if Path("/proc/locks").exists():  # Linux: the holder named
        assert f"process {first.pid}" in second.stderr
        assert "flagella analyze" in second.stderr
    assert "Traceback" not in second.stderr
    first.wait(timeout=300)
    err_1 = lines.text()
    first.stdout.close()
    first.stderr.close()
    assert first.returncode == 0, err_1
    for f in ("summary.json", "timeseries.csv", "results.nc"):
        assert (out / f).is_file()
    assert not (out / "midlines.csv").exists()  # nothing of the refused simulation
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no lock file


def test_a_lock_dies_with_its_process(small_cell_csv, tmp_path):
    """A run killed with SIGKILL (no clean-up at all) leaves no lock, nor any file of one,
    that blocks the next run."""
    out = tmp_path / "out"
    first = _start(["analyze", small_cell_csv, "--out", out, "--no-report"], tmp_path)
    lines = _Lines(first.stderr)
    lines.wait_for("cell.csv: curvature", first)
    first.kill()
    first.wait(timeout=60)
    lines.text()
    first.stdout.close()
    first.stderr.close()
    assert not [p for p in out.iterdir() if p.name.startswith(".flagella")]
    again = subprocess.run([*FLAGELLA, "analyze", str(small_cell_csv), "--out", str(out),
                            "--no-report", "--quiet"], capture_output=True, text=True,
                           timeout=300, cwd=tmp_path)
    assert again.returncode == 0, again.stderr


# ---------------------------------------------------------------------- Ctrl-C with Dask
def _interrupt(proc, lines: _Lines) -> tuple[int, list[str], str]:
    """SIGINT to the whole group, as a terminal's Ctrl-C; (exit code, the lines written
    after it, all of stderr)."""
    n = len(lines.lines)
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=90)
    except subprocess.TimeoutExpired:  # pragma: no cover - a hang is the failure
        os.killpg(proc.pid, signal.SIGKILL)
        raise
    text = lines.text()
    proc.stderr.close()
    return proc.returncode, [ln.rstrip("\n") for ln in lines.lines[n:]], text


def _check_one_line(rc: int, after: list[str], err: str, command: str) -> None:
    """Exit code 130; after the Ctrl-C only the command's ``interrupted`` line (and progress
    lines of work already done); no traceback, no log line of the cluster."""
    assert rc == 130, err
    for bad in ("Traceback", "KeyboardInterrupt", "Exception ignored", "distributed.",
                "ERROR"):
        assert bad not in err, err
    assert after and after[-1] == f"flagella {command}: interrupted", err
    progress = ("analyze ", "fit ", "[", "WARNING:")
    assert all(ln.startswith(progress) for ln in after[:-1]), after


@pytest.fixture
def batch_folder(small_cell_csv, tmp_path) -> Path:
    folder = tmp_path / "in"
    folder.mkdir()
    for k in range(4):
        shutil.copy(small_cell_csv, folder / f"cell{k}.csv")
    return folder


@pytest.mark.slow
@pytest.mark.parametrize("command", ["fit", "analyze", "sweep"])
def test_ctrl_c_with_dask_ends_with_one_line_and_exit_130(command, small_cell_csv,
                                                          batch_folder, tmp_path):
    """Ctrl-C used to print ~100 lines of worker tracebacks and an ERROR line."""
    out = tmp_path / "out"
    if command == "fit":
        argv = ["fit", small_cell_csv, "--out", out, "--workers", "2", "--max-evaluations",
                "40", "--duration-s", "0.5", "--no-time-resolved"]
        marker = "stage 1:"
    elif command == "analyze":
        argv = ["analyze", batch_folder, "--out", out, "--workers", "2"]
        marker = ": curvature"
    else:
        argv = ["sweep", "fig4c", "--out", out, "--workers", "2", "--points", "8",
                "--beats", "40"]
        marker = None
    proc = _start(argv, tmp_path, stdout=subprocess.DEVNULL)
    lines = _Lines(proc.stderr)
    if marker:
        lines.wait_for(marker, proc)
        time.sleep(1.0)  # the workers busy
    else:  # at once: the cluster is starting (its workers are importing)
        _wait_for_file(out / "sweep.json", proc)
    rc, after, err = _interrupt(proc, lines)
    _check_one_line(rc, after, err, command)
