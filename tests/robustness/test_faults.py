"""Fault tests: SIGTERM and SIGKILL during ``analyze`` (one input and a batch), ``simulate``,
``sweep`` and ``fit``, then a rerun: nothing stale is left, a batch or sweep resumes, and the
results equal those of an uninterrupted run.

Each interrupted run is a separate process (forked from a warm parent, ``_zygote.py``, that
has imported flagella once), signalled as soon as it is in the middle of its work (its staging
folder, running marker or first finished item exists). Reruns run in this process.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from flagella.cli.main import main
from flagella.io.midlines import write_midline_csv
from flagella.synthetic import SyntheticBeat, synthetic_recording

pytestmark = pytest.mark.slow
SRC = Path(__file__).resolve().parents[2] / "src"
SIGNALS = [signal.SIGTERM, signal.SIGKILL]


class _Run:
    """One interrupted command: a child process forked by the warm ``_zygote``."""

    def __init__(self, zygote: subprocess.Popen, argv: list, log: Path) -> None:
        self.zygote, self.log = zygote, log
        zygote.stdin.write(json.dumps({"argv": [str(a) for a in argv], "log": str(log)})
                           + "\n")
        zygote.stdin.flush()
        self.pid = json.loads(zygote.stdout.readline())["pid"]
        self.returncode = None

    def poll(self):
        if self.returncode is None:
            r, _, _ = select.select([self.zygote.stdout], [], [], 0)
            if r:
                self.returncode = json.loads(self.zygote.stdout.readline())["exit"]
        return self.returncode

    def send_signal(self, sig: int) -> None:
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, sig)

    def wait(self, timeout_s: float) -> int:
        t0 = time.monotonic()
        while self.poll() is None:
            if time.monotonic() - t0 > timeout_s:  # pragma: no cover
                self.send_signal(signal.SIGKILL)
                t0 = time.monotonic() + 1e9
            time.sleep(0.01)
        return self.returncode

    def output(self) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""


@pytest.fixture(scope="module")
def zygote():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")])
    proc = subprocess.Popen([sys.executable, str(Path(__file__).with_name("_zygote.py"))],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, text=True)
    assert json.loads(proc.stdout.readline())["ready"]
    yield proc
    proc.stdin.close()
    proc.wait(timeout=30)
    proc.stdout.close()


def _interrupt(run: _Run, sig: int, ready, *, timeout_s: float = 90) -> int:
    """Send ``sig`` to the run once ``ready()`` is true; return its exit code."""
    t0 = time.monotonic()
    while not ready():
        if run.poll() is not None:
            pytest.fail(f"finished (exit {run.returncode}) before it could be interrupted: "
                        f"{run.output()[-1500:]}")
        if time.monotonic() - t0 > timeout_s:
            run.send_signal(signal.SIGKILL)
            run.wait(30)
            pytest.fail("never reached the point to interrupt")
        time.sleep(0.005)
    run.send_signal(sig)
    rc = run.wait(60)
    if sig == signal.SIGTERM:
        assert "Traceback" not in run.output(), run.output()
    return rc


def _check_exit(rc: int, sig: int) -> None:
    assert rc == (143 if sig == signal.SIGTERM else -signal.SIGKILL), rc


def _hidden_leftovers(root: Path) -> list[str]:
    return sorted(p.relative_to(root).as_posix() for p in root.rglob(".*")
                  if ".staging-" in p.name or ".tmp-" in p.name)


@pytest.fixture(scope="module")
def scheduler():
    """A scheduler with one in-process worker thread (the sweeps' compute runs here)."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      dashboard_address=":0", scheduler_port=0) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    d = tmp_path_factory.mktemp("cell")
    syn = synthetic_recording(SyntheticBeat(rotation_hz=-0.15), duration_s=1.2, noise_um=0.01)
    return write_midline_csv(d / "cell.csv", syn.recording.midlines_um, fps=500,
                             head_um=syn.head_um)


@pytest.fixture(scope="module")
def reference(cell, tmp_path_factory):
    """The uninterrupted analysis of ``cell``."""
    out = tmp_path_factory.mktemp("ref") / "out"
    assert main(["analyze", str(cell), "--out", str(out), "--quiet", "--no-theory",
                 "--no-report"]) == 0
    return json.loads((out / "summary.json").read_text())


KEYS = ("fundamental_hz", "first_harmonic_amplitude_per_um", "mean_curvature_per_um")


@pytest.mark.parametrize("sig", SIGNALS, ids=["SIGTERM", "SIGKILL"])
def test_analyze_one_input(sig, zygote, cell, reference, tmp_path, capsys):
    out = tmp_path / "out"
    proc = _Run(zygote, ["analyze", cell, "--out", out, "--quiet", "--no-theory",
                         "--no-report"], tmp_path / "log")
    rc = _interrupt(proc, sig, lambda: any(tmp_path.glob(".out.staging-*")))
    _check_exit(rc, sig)
    if sig == signal.SIGTERM:  # cleaned up on the way out
        assert _hidden_leftovers(tmp_path) == []
    assert not (out / "summary.json").exists()  # all or nothing
    assert main(["analyze", str(cell), "--out", str(out), "--quiet", "--no-theory",
                 "--no-report"]) == 0
    capsys.readouterr()
    assert _hidden_leftovers(tmp_path) == []  # a killed run's staging swept
    s = json.loads((out / "summary.json").read_text())
    for k in KEYS:
        assert s[k] == reference[k]
    assert s["rotation_hz"]["mean"] == reference["rotation_hz"]["mean"]


@pytest.mark.parametrize("sig", SIGNALS, ids=["SIGTERM", "SIGKILL"])
def test_analyze_batch_resumes(sig, zygote, cell, reference, tmp_path, capsys):
    inputs = []
    for name in ("a", "b", "c", "d"):
        p = tmp_path / "in" / f"{name}.csv"
        p.parent.mkdir(exist_ok=True)
        p.write_bytes(cell.read_bytes())
        inputs.append(p)
    out = tmp_path / "pop"
    argv = ["analyze", *inputs, "--out", out, "--no-theory", "--no-report", "--workers", "1"]
    proc = _Run(zygote, argv, tmp_path / "log")
    rc = _interrupt(proc, sig, lambda: (out / "a" / "batch.json").exists())
    _check_exit(rc, sig)
    first = (out / "a" / "summary.json").stat().st_mtime_ns
    assert main([str(a) for a in argv]) == 0
    err = capsys.readouterr().err
    assert "a: finished in an earlier run, kept" in err
    assert (out / "a" / "summary.json").stat().st_mtime_ns == first  # not redone
    assert _hidden_leftovers(tmp_path) == []
    table = pd.read_csv(out / "population.csv")
    assert list(table["recording"]) == ["a", "b", "c", "d"]
    assert (table["status"] == "ok").all()
    np.testing.assert_allclose(table["fundamental_hz"], reference["fundamental_hz"], rtol=1e-5)
    np.testing.assert_allclose(table["rotation_hz"], reference["rotation_hz"]["mean"],
                               rtol=1e-5)


def test_a_batch_survives_an_unreadable_recording(cell, reference, tmp_path, capsys):
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"PK\x03\x04 not a zip")
    out = tmp_path / "pop"
    rc = main(["analyze", str(cell), str(bad), "--out", str(out), "--no-theory", "--no-report",
               "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and "1 of 2 recordings failed" in err and "broken.npz" in err
    table = pd.read_csv(out / "population.csv").set_index("recording")
    assert table.loc["broken", "status"] == "failed"
    assert "broken.npz" in table.loc["broken", "error"]
    assert table.loc["cell", "fundamental_hz"] == pytest.approx(reference["fundamental_hz"],
                                                                rel=1e-5)


SIM = ["--no-progress", "--no-figures", "--set", "transient_beats=2"]


@pytest.mark.parametrize("sig", SIGNALS, ids=["SIGTERM", "SIGKILL"])
def test_simulate_over_an_earlier_run(sig, zygote, tmp_path, capsys):
    out = tmp_path / "sim"
    short = ["simulate", "--duration-s", "0.3", "--out", str(out), *SIM]
    assert main(short) == 0
    first = (out / "midlines.csv").read_text()
    proc = _Run(zygote, ["simulate", "--duration-s", "300", "--fps", "20", "--out", out,
                         *SIM], tmp_path / "log")

    def running():
        try:
            return json.loads((out / "summary.json").read_text()).get("status") == "running"
        except (OSError, ValueError):
            return False

    _check_exit(_interrupt(proc, sig, running), sig)
    left = sorted(p.name for p in out.iterdir())
    assert left == ["summary.json"], left  # never the old run's files beside the marker
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False
    if sig == signal.SIGTERM:
        assert s["status"] == "interrupted"
    assert main(short) == 0
    capsys.readouterr()
    assert (out / "midlines.csv").read_text() == first  # equal to the uninterrupted run
    assert _hidden_leftovers(tmp_path) == []


def _point_files(out):
    """The sweep's finished point files (not the hidden temporary files of a write)."""
    return sorted(p for p in (out / "points").glob("*.json") if not p.name.startswith("."))


@pytest.mark.parametrize("sig", SIGNALS, ids=["SIGTERM", "SIGKILL"])
def test_sweep_resumes(sig, zygote, scheduler, tmp_path, capsys):
    from flagella.simulation.params import SimOptions
    from flagella.simulation.sweep import _point_id, run_point, sweep_spec

    out = tmp_path / "sw"
    argv = ["sweep", "fig4d", "--points", "3", "--beats", "150", "--scheduler", scheduler,
            "--out", out, "--no-progress"]
    proc = _Run(zygote, argv, tmp_path / "log")
    _check_exit(_interrupt(proc, sig, lambda: bool(_point_files(out))), sig)
    # finished points only: a kill during a write leaves a hidden ".<id>.json.tmp-…" file,
    # which the resume ignores (and which "*.json" also matches)
    done = {p.name for p in _point_files(out)}
    assert 0 < len(done) < 6
    assert main([str(a) for a in argv]) == 0
    capsys.readouterr()
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["n_resumed"] >= len(done) and meta["n_computed_now"] <= 6 - len(done)
    assert _hidden_leftovers(tmp_path) == []
    # equal to an uninterrupted computation of every point
    spec = sweep_spec("fig4d", points=3)
    opts = SimOptions()
    od = {k: getattr(opts, k) for k in opts.__dataclass_fields__}
    table = pd.read_csv(out / "fig4d.csv").set_index("point_id")
    for ch in spec.points[:2]:
        prm = spec.base.replace(**ch).to_dict()
        row = run_point(prm, 150, od)
        assert table.loc[_point_id(prm, 150, od), "rotation_hz"] == pytest.approx(
            row["rotation_hz"], rel=1e-9)
    if sig == signal.SIGKILL:  # damaged point files are recomputed, not a traceback
        files = _point_files(out)
        files[0].write_text("{}")
        files[1].write_text("[1, 2]")
        assert main([str(a) for a in argv]) == 0
        capsys.readouterr()
        meta = json.loads((out / "sweep.json").read_text())
        assert meta["n_computed_now"] == 2 and meta["n_resumed"] == 4
        again = pd.read_csv(out / "fig4d.csv").set_index("point_id")
        pd.testing.assert_series_equal(again["rotation_hz"], table["rotation_hz"])


@pytest.mark.parametrize("sig", SIGNALS, ids=["SIGTERM", "SIGKILL"])
def test_fit_leaves_nothing_half_written(sig, zygote, cell, tmp_path):
    out = tmp_path / "fit"
    proc = _Run(zygote, ["fit", cell, "--out", out, "--max-evaluations", "4",
                                 "--no-extensions", "--no-time-resolved"], tmp_path / "log")

    def fitting():  # a few progress lines: it has read the input and is at work
        return proc.output().count("\n") >= 3

    _check_exit(_interrupt(proc, sig, fitting), sig)
    assert not out.exists() or not any(out.iterdir())
    if sig == signal.SIGTERM:
        assert _hidden_leftovers(tmp_path) == []
