"""Sweeps, batches and fits on a Dask cluster started outside flagella (``--scheduler``).

The cluster is what a user starts by hand or a job queue starts (docs/cluster.md): a
``dask scheduler`` and two single-threaded ``dask worker`` processes, each in a folder of its
own, on free local ports, started here as subprocesses and stopped (by their ids) after
each test. Truth: the same command run on this machine without ``--scheduler`` gives the
same numbers, bit for bit (the computations are deterministic); a worker killed with SIGKILL
while it holds tasks (seen by the scheduler) costs nothing but time: the scheduler moves its
tasks to the worker left.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest

from flagella.cli.main import main

DASK = Path(sys.executable).with_name("dask")
START_TIMEOUT_S = 90.0


@dataclass
class Cluster:
    address: str
    scheduler: subprocess.Popen
    workers: dict[str, subprocess.Popen]
    logs: dict[str, Path]

    def log(self, name: str) -> str:
        return self.logs[name].read_text(encoding="utf-8", errors="replace")


def _start(args: list[str], folder: Path, name: str, logs: dict) -> subprocess.Popen:
    folder.mkdir(parents=True, exist_ok=True)
    logs[name] = folder / f"{name}.log"
    with open(logs[name], "wb") as log:
        return subprocess.Popen([str(DASK), *args], cwd=folder, stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def _wait(what: str, ok, procs, timeout_s: float = START_TIMEOUT_S):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if ok():
            return
        for p in procs:
            if p.poll() is not None:
                raise AssertionError(f"{what}: a process exited early (rc {p.returncode})")
        time.sleep(0.1)
    raise AssertionError(f"{what}: not within {timeout_s:g} s")


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:  # a worker still closing its comms
            p.kill()
            p.wait(timeout=10)


@pytest.fixture
def cluster(tmp_path):
    if not DASK.exists():
        pytest.skip(f"no dask command beside {sys.executable} (pip install distributed)")
    root = tmp_path / "cluster"
    logs: dict[str, Path] = {}
    info = root / "scheduler" / "scheduler.json"
    sched = _start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                    "--scheduler-file", str(info)], root / "scheduler", "scheduler", logs)
    procs = [sched]
    try:
        _wait("the scheduler file", lambda: info.is_file() and info.stat().st_size > 0, procs)
        address = json.loads(info.read_text())["address"]
        workers = {}
        for name in ("w1", "w2"):
            workers[name] = _start(["worker", address, "--name", name, "--nthreads", "1",
                                    "--no-nanny", "--no-dashboard", "--local-directory",
                                    str(root / name / "dask-scratch")], root / name, name,
                                   logs)
            procs.append(workers[name])
        _wait("two workers registered",
              lambda: logs["scheduler"].read_text().count("Register worker") >= 2, procs)
        yield Cluster(address, sched, workers, logs)
    finally:
        _stop(procs[::-1])


def _run(argv: list[str], log: Path, cwd: Path) -> subprocess.Popen:
    with open(log, "wb") as fh:
        return subprocess.Popen([sys.executable, "-m", "flagella", *map(str, argv)], cwd=cwd,
                                stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def _processing(address: str) -> dict[str, int]:
    """Tasks each worker (by name) holds now, as the scheduler sees it (a test's client;
    flagella's own client opens in flagella.distributed only)."""
    from dask.distributed import Client

    with Client(address, timeout="10s") as c:
        names = {a: w["name"] for a, w in c.scheduler_info()["workers"].items()}
        return {names.get(a, a): len(keys) for a, keys in c.processing().items()}


@pytest.mark.slow
def test_a_sweep_survives_a_killed_worker_and_equals_a_local_run(cluster, tmp_path):
    out = tmp_path / "on_cluster"
    argv = ["sweep", "fig4d", "--points", "3", "--beats", "150", "--no-progress"]
    proc = _run([*argv, "--out", out, "--scheduler", cluster.address], tmp_path / "sweep.log",
                tmp_path)
    done = lambda: sorted(out.glob("points/*.json")) if (out / "points").is_dir() else []  # noqa: E731
    try:
        _wait("the first finished point", lambda: len(done()) >= 1, [proc], timeout_s=300)
        held = _processing(cluster.address)
        assert held.get("w1", 0) >= 1, held  # the worker killed holds a task
        cluster.workers["w1"].send_signal(signal.SIGKILL)
        print(f"\nSIGKILL to worker w1 (pid {cluster.workers['w1'].pid}) with {len(done())} "
              f"of 6 points written; tasks held then: {held}")
        assert proc.wait(timeout=600) == 0, (tmp_path / "sweep.log").read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert cluster.workers["w1"].wait(timeout=10) == -signal.SIGKILL
    assert "Remove worker" in cluster.log("scheduler")
    print("scheduler:", *[ln for ln in cluster.log("scheduler").splitlines()
                          if "Remove worker" in ln or "Register worker" in ln], sep="\n  ")
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["n_computed_now"] == 6

    local = tmp_path / "local"
    assert main([*argv, "--out", str(local), "--workers", "1"]) == 0
    a, b = (pd.read_csv(d / "fig4d.csv").drop(columns="wall_time_s")  # the only clock
            .sort_values("point_id").reset_index(drop=True) for d in (out, local))
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    print(f"cluster and local tables equal: {len(a)} points, rotation_hz "
          f"{a['rotation_hz'].round(6).tolist()}")


def _cells(folder: Path) -> list[Path]:
    from flagella.io.midlines import write_midline_csv
    from flagella.synthetic import SyntheticBeat, synthetic_recording

    paths = []
    for i, rot in enumerate((0.3, -0.2)):
        syn = synthetic_recording(SyntheticBeat(rotation_hz=rot), duration_s=1.2,
                                  noise_um=0.01, seed=10 + i)
        paths.append(write_midline_csv(folder / f"cell{i}.csv", syn.recording.midlines_um,
                                       fps=500, head_um=syn.head_um))
    return paths


def _summaries(out: Path) -> dict[str, dict]:
    keep = ("fundamental_hz", "first_harmonic_amplitude_per_um", "mean_curvature_per_um",
            "rotation_hz")
    return {p.parent.name: {k: json.loads(p.read_text()).get(k) for k in keep}
            for p in sorted(out.glob("*/summary.json"))}


@pytest.mark.slow
def test_a_batch_on_the_cluster_equals_a_local_run(cluster, tmp_path, monkeypatch):
    """Relative paths, as a user types them: the workers run in folders of their own."""
    cells = [p.name for p in _cells(tmp_path)]
    monkeypatch.chdir(tmp_path)
    opts = ["--quiet", "--no-report", "--no-theory"]
    assert main(["analyze", *cells, "--out", "c", "--scheduler", cluster.address, *opts]) == 0
    assert main(["analyze", *cells, "--out", "l", "--workers", "1", *opts]) == 0
    on_cluster, local = _summaries(tmp_path / "c"), _summaries(tmp_path / "l")
    assert len(on_cluster) == 2 and on_cluster == local
    # the work ran on the cluster's workers (their logs name no error)
    assert "Traceback" not in cluster.log("w1") + cluster.log("w2")


@pytest.mark.slow
def test_a_fit_on_the_cluster_equals_a_local_run(cluster, tmp_path):
    """The smallest fit that runs its simulations on Dask (stage 1, two evaluations)."""
    cell = _cells(tmp_path)[0]
    opts = [str(cell), "--tether", "0,0", "--max-evaluations", "2", "--duration-s", "0.3",
            "--quiet", "--no-extensions", "--no-time-resolved", "--no-rotation"]
    assert main(["fit", *opts, "--out", str(tmp_path / "c"),
                 "--scheduler", cluster.address]) == 0
    assert main(["fit", *opts, "--out", str(tmp_path / "l"), "--workers", "1"]) == 0
    a, b = (json.loads((tmp_path / d / "fit.json").read_text()) for d in ("c", "l"))
    for key in ("params", "values", "targets", "achieved", "intervals"):
        assert a[key] == b[key], key
    clocks = ("wall_time_s", "total_wall_time_s")
    assert ({k: v for k, v in a["stage1"].items() if k not in clocks}
            == {k: v for k, v in b["stage1"].items() if k not in clocks})
    assert "Traceback" not in cluster.log("w1") + cluster.log("w2")
