"""Benchmark of tracking a video end to end (issue 23, "Faster than the camera").

Targets, on the 2-core machine, in the same run: ``flagella track VIDEO`` of a 512 × 512,
2,000-frame dark-field recording at >= 500 frames/s and at least the speed of a naive
per-frame scikit-image skeletonizer (``benchmarks/naive_skeletonizer.py``; aim: twice
it); ``flagella analyze VIDEO`` (tracking, analysis, report) at >= 300 frames/s; the
accuracy unchanged; memory flat in the video's length.

The recording is rendered by :mod:`flagella.synthetic.microscope` (the tethered cell of
:func:`flagella.synthetic.synthetic_recording`, SNR 10, uneven background) into an ImageJ
TIFF, cached in ``$FLAGELLA_BENCH_CACHE`` (default: the system's temporary folder) by its
frame count and the renderer's source, so that repeated runs and ``run.py --against``
track the same file. The package's bytecode is written first (``compileall``, as an installed
wheel has it: this machine sets ``PYTHONDONTWRITEBYTECODE``, so an editable checkout would
otherwise compile its source in every command). Every command is run as a fresh process,
timed from its start to its exit (wall; CPU of the process and its children), one after
the other in this run; then run once more for its peak memory, summed over the process
and its children, sampled every 50 ms, as PSS — shared pages split between the processes
sharing them — and RSS (not in the timed runs: the sampling itself takes a core's
seventh):

* ``naive``: ``python benchmarks/naive_skeletonizer.py VIDEO --out D``;
* ``track``: ``python -m flagella track VIDEO --out D --quiet`` (its defaults);
* ``analyze``: ``python -m flagella analyze VIDEO --out D --quiet``.

Accuracy of ``track`` (and of the naive baseline) against the renderer's truth: the r.m.s.
distance of the tracked points to the true midline (every 10th frame), the mean tracked
length and the frames tracked. ``profile_tracking.py`` then gives the stages (one worker,
in one process) and ``flagella track --help`` the process start-up.

Environment: ``FLAGELLA_BENCH_FRAMES`` (2000), ``FLAGELLA_BENCH_REPEAT`` (1: runs of each
command, the fastest reported), ``FLAGELLA_BENCH_LONG=20000``: also track a recording of
that many frames and print its peak memory beside the 2,000-frame one's (10 GB of TIFF
for 20,000 frames; rendering takes minutes). The machine may be shared: compare the ratios
of one run, and CPU times, rather than wall times of different runs.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

HERE = Path(__file__).resolve().parent
PIXEL_UM = 0.34
FPS = 500.0
SHAPE = (512, 512)


# --------------------------------------------------------------------------- the video
def _render(path: Path, n_frames: int) -> None:
    import numpy as np

    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, iter_render_frames, write_tiff

    syn = synthetic_recording(duration_s=n_frames / FPS, fps=FPS, point_spacing_um=0.3, seed=0)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, SHAPE,
                               pixel_size_um=PIXEL_UM)
    frames = iter_render_frames(syn.midlines_true_um, syn.head_um, shape=SHAPE,
                                pixel_size_um=PIXEL_UM, origin_um=origin, seed=1,
                                chunk_frames=64)
    write_tiff(path, frames, pixel_size_um=PIXEL_UM, fps=FPS, shape=(n_frames, *SHAPE),
               dtype=np.uint16)
    np.savez(str(path) + ".truth.npz", midlines_um=syn.midlines_true_um, origin_um=origin)


def _renderer_key() -> str:
    import flagella.synthetic.microscope as mic
    import flagella.synthetic.waveforms as wav

    src = inspect.getsource(mic) + inspect.getsource(wav)
    return hashlib.sha1(src.encode()).hexdigest()[:10]


#: This checkout's package: the benchmark's own machinery (rendering the recording,
#: measuring the accuracy against its truth) runs on it whatever tree is under test.
OWN_SRC = HERE.parent / "src"


def _own(*args: str) -> str:
    """Run this script's helper (``--recording N``, ``--accuracy ...``) in a process whose
    ``flagella`` is this checkout's (``run.py --against`` puts the other tree's ``src``
    first on ``PYTHONPATH``): every tree tracks the same file, rendered by the same code,
    and is measured by the same code. Returns its last line of output."""
    env = {**os.environ,
           "PYTHONPATH": str(OWN_SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    r = subprocess.run([sys.executable, str(Path(__file__).resolve()), *args], env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"bench_tracking {' '.join(args)} failed:\n{r.stderr[-3000:]}")
    if r.stderr.strip():
        print(r.stderr.strip(), flush=True)
    return r.stdout.strip().splitlines()[-1]


def recording(n_frames: int) -> Path:
    """The cached rendered recording of ``n_frames`` frames (rendered when missing, by
    this checkout's renderer)."""
    return Path(_own("--recording", str(n_frames)))


def _recording_here(n_frames: int) -> Path:
    cache = Path(os.environ.get("FLAGELLA_BENCH_CACHE", tempfile.gettempdir()))
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"flagella-bench-{n_frames}-{_renderer_key()}.tif"
    if not (path.exists() and Path(str(path) + ".truth.npz").exists()):
        t0 = time.perf_counter()
        _render(path, n_frames)
        print(f"rendered {n_frames} frames {SHAPE[0]}x{SHAPE[1]} 16-bit in "
              f"{time.perf_counter() - t0:.0f} s: {path}", flush=True)
    return path


# --------------------------------------------------------------------------- measuring
def _tree_memory(proc) -> tuple[int, int]:
    """(RSS, PSS) bytes summed over ``proc`` and its children: RSS counts the pages that
    forked workers share with their parent once per process, PSS splits them."""
    import psutil

    try:
        procs = [proc, *proc.children(recursive=True)]
    except psutil.Error:
        return 0, 0
    rss = pss = 0
    for p in procs:
        try:
            info = p.memory_full_info()
            rss += info.rss
            pss += getattr(info, "pss", info.rss)
        except psutil.Error:
            pass
    return rss, pss


def run_timed(cmd: list[str], *, env: dict | None = None, memory: bool = False) -> dict:
    """Run ``cmd``; wall s, CPU s (it and its children), stdout, and with ``memory`` its
    peak summed RSS and PSS (MB; else NaN). The memory is sampled every 50 ms from
    ``/proc``: the kernel walks every page of every process for PSS, about 1 CPU-s in a
    7-s ``analyze`` of five processes on this 2-core machine, so a timed run is not
    sampled (the sampling slowed ``analyze`` by ~0.4 s, best of four alternated runs 5.54
    against 5.91 s, and the multi-process commands more than the naive baseline's one
    process)."""
    import psutil

    t0 = time.perf_counter()
    before = os.times()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    peak = peak_pss = 0
    if memory:
        ps = psutil.Process(p.pid)
        while p.poll() is None:
            rss, pss = _tree_memory(ps)
            peak, peak_pss = max(peak, rss), max(peak_pss, pss)
            time.sleep(0.05)
    out, err = p.communicate()
    wall = time.perf_counter() - t0
    after = os.times()
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{err.decode()[-3000:]}")
    cpu = (after.children_user - before.children_user
           + after.children_system - before.children_system)
    nan = float("nan")
    return {"wall_s": wall, "cpu_s": cpu,
            "peak_rss_mb": peak / 2**20 if memory else nan,
            "peak_pss_mb": peak_pss / 2**20 if memory else nan, "stdout": out.decode()}


def _rms_error(mid_um, truth_um, origin, step=10) -> float:
    """r.m.s. distance (µm) of tracked points to the true midline, every ``step`` frames
    (the truth extended straight 3 µm before its first point, where the neck is)."""
    import numpy as np

    from flagella.synthetic.tracking_errors import distances_to_truth

    d = np.concatenate(distances_to_truth(mid_um + origin, truth_um,
                                          frames=range(0, mid_um.shape[0], step)))
    return float(np.sqrt(np.mean(d**2)))


def _read_midline_csv(path: Path):
    import numpy as np
    import pandas as pd

    df = pd.read_csv(path, comment="#")
    n_t = int(df["frame"].max()) + 1
    n_p = int(df["point"].max()) + 1
    mid = np.full((n_t, n_p, 2), np.nan)
    mid[df["frame"].to_numpy(), df["point"].to_numpy()] = df[["x_um", "y_um"]].to_numpy()
    return mid


def accuracy(mid_um, video: Path) -> dict:
    """r.m.s. error (µm), frames tracked, mean tracked length (µm) of midlines."""
    import numpy as np

    truth = np.load(str(video) + ".truth.npz")
    ok = np.isfinite(mid_um).all(axis=2)
    seg = np.hypot(*np.diff(mid_um, axis=1).transpose(2, 0, 1))
    length = np.nansum(np.where(ok[:, 1:] & ok[:, :-1], seg, np.nan), axis=1)
    tracked = ok.sum(axis=1) >= 2
    n = min(len(mid_um), len(truth["midlines_um"]))
    return {"rms_um": _rms_error(mid_um[:n], truth["midlines_um"][:n], truth["origin_um"]),
            "frames_tracked": int(tracked.sum()),
            "mean_length_um": float(np.mean(length[tracked])) if tracked.any() else 0.0}


# --------------------------------------------------------------------------- the runs
def _commands(video: Path, out: Path) -> dict[str, list[str]]:
    py = sys.executable
    return {
        "naive": [py, str(HERE / "naive_skeletonizer.py"), str(video), "--out",
                  str(out / "naive")],
        "track": [py, "-m", "flagella", "track", str(video), "--out", str(out / "track"),
                  "--quiet"],
        "analyze": [py, "-m", "flagella", "analyze", str(video), "--out",
                    str(out / "analyze"), "--quiet"],
    }


def _line(name: str, r: dict, n: int) -> str:
    return (f"{name:8s} {r['wall_s']:6.2f} s wall = {n / r['wall_s']:6.0f} frames/s, "
            f"{r['cpu_s']:6.2f} CPU-s = {n / max(r['cpu_s'], 1e-9):6.0f} frames per CPU-s, "
            f"peak memory {r['peak_pss_mb']:5.0f} MB PSS ({r['peak_rss_mb']:5.0f} MB RSS)")


def _compile_bytecode() -> Path:
    """Write the bytecode (``__pycache__``) of the ``flagella`` under test, as ``pip
    install`` does when it installs the wheel, and as Python does on a first run. Where
    ``PYTHONDONTWRITEBYTECODE`` is set (this machine sets it), an editable checkout has
    none, and every command compiled the package's 40,000 lines again (~1 CPU-s)."""
    py = sys.executable
    pkg = subprocess.run([py, "-c", "import flagella, os; print(os.path.dirname("
                          "flagella.__file__))"], check=True, capture_output=True,
                         text=True).stdout.strip()
    subprocess.run([py, "-m", "compileall", "-q", pkg], check=True)
    return Path(pkg)


def _warm_up(tmp: Path) -> None:
    """Write the package's bytecode and compile (and cache) the numba kernels of the code under
    test on a short video."""
    print(f"bytecode of {_compile_bytecode()} written (as an installed wheel has it)",
          flush=True)
    short = recording(200)
    subprocess.run(_commands(short, tmp / "warm")["track"], check=True,
                   stdout=subprocess.DEVNULL)


def end_to_end(video: Path, n: int, tmp: Path, repeat: int) -> dict:

    cmds = _commands(video, tmp)
    best: dict[str, dict] = {}
    for _ in range(repeat):
        for name, cmd in cmds.items():
            shutil.rmtree(tmp / name, ignore_errors=True)
            r = run_timed(cmd)
            if name not in best or r["wall_s"] < best[name]["wall_s"]:
                best[name] = r
    for name, cmd in cmds.items():  # the peak memory: a run of its own, sampled
        shutil.rmtree(tmp / name, ignore_errors=True)
        m = run_timed(cmd, memory=True)
        best[name].update(peak_rss_mb=m["peak_rss_mb"], peak_pss_mb=m["peak_pss_mb"])
    out: dict = {}
    for name, r in best.items():
        print(_line(name, r, n), flush=True)
        out[name] = {"wall_s": r["wall_s"], "cpu_s": r["cpu_s"], "fps": n / r["wall_s"],
                     "fps_per_cpu_s": n / max(r["cpu_s"], 1e-9),
                     "peak_rss_mb": r["peak_rss_mb"], "peak_pss_mb": r["peak_pss_mb"]}
    acc_t = json.loads(_own("--accuracy", "csv", str(tmp / "track" / "midlines.csv"),
                            str(video)))
    acc_n = json.loads(_own("--accuracy", "npz", str(tmp / "naive" / "midlines.npz"),
                            str(video)))
    out["track"].update(acc_t)
    out["naive"].update(acc_n)
    for name, a in (("track", acc_t), ("naive", acc_n)):
        print(f"accuracy {name:6s} midline r.m.s. error {a['rms_um']:.4f} um (target <= 0.1), "
              f"{a['frames_tracked']}/{n} frames tracked, mean tracked length "
              f"{a['mean_length_um']:.2f} um", flush=True)
    ratio = out["track"]["fps"] / out["naive"]["fps"]
    out["track_over_naive"] = ratio
    out["track_over_naive_cpu"] = out["track"]["fps_per_cpu_s"] / out["naive"]["fps_per_cpu_s"]
    print(f"track / naive: {ratio:.2f}x wall (target >= 1, aim 2), "
          f"{out['track_over_naive_cpu']:.2f}x per CPU-second; track "
          f"{out['track']['fps']:.0f} frames/s (target >= 500), analyze "
          f"{out['analyze']['fps']:.0f} frames/s (target >= 300)", flush=True)
    return out


def stages(video: Path) -> dict:
    py = sys.executable
    r = run_timed([py, str(HERE / "profile_tracking.py"), str(video)])
    prof = json.loads(r["stdout"].strip().splitlines()[-1])
    start = run_timed([py, "-m", "flagella", "track", "--help"])
    st = {"startup": {"wall_s": start["wall_s"], "cpu_s": start["cpu_s"]}, **prof["stages"]}
    total = sum(v["cpu_s"] for v in st.values())
    print("stages (one worker, one process; CPU-s, wall s):", flush=True)
    for k, v in st.items():
        print(f"  {k:12s} {v['cpu_s']:6.2f} CPU-s {v['wall_s']:6.2f} s "
              f"({100 * v['cpu_s'] / total:4.1f} %)", flush=True)
    return st


def main() -> dict:
    n = int(os.environ.get("FLAGELLA_BENCH_FRAMES", "2000"))
    repeat = int(os.environ.get("FLAGELLA_BENCH_REPEAT", "1"))
    video = recording(n)
    out: dict = {"n_frames": n, "shape": list(SHAPE)}
    with tempfile.TemporaryDirectory(prefix="flagella-bench-") as d:
        tmp = Path(d)
        _warm_up(tmp)
        out.update(end_to_end(video, n, tmp, repeat))
        out["stages"] = stages(video)
        long_n = int(os.environ.get("FLAGELLA_BENCH_LONG", "0"))
        if long_n:
            long_video = recording(long_n)
            r = run_timed(_commands(long_video, tmp)["track"], memory=True)
            print(_line(f"track {long_n}", r, long_n), flush=True)
            print(f"peak memory (PSS / RSS summed over the processes): "
                  f"{out['track']['peak_pss_mb']:.0f} / {out['track']['peak_rss_mb']:.0f} MB "
                  f"for {n} frames, {r['peak_pss_mb']:.0f} / {r['peak_rss_mb']:.0f} MB for "
                  f"{long_n} frames", flush=True)
            out["long"] = {"n_frames": long_n, "wall_s": r["wall_s"], "cpu_s": r["cpu_s"],
                           "fps": long_n / r["wall_s"], "peak_rss_mb": r["peak_rss_mb"],
                           "peak_pss_mb": r["peak_pss_mb"]}
    return out


def _helper(argv: list[str]) -> None:
    """``--recording N``: print the recording's path (rendered when missing);
    ``--accuracy csv|npz MIDLINES VIDEO``: print the accuracy of those midlines (JSON)."""
    import numpy as np

    if argv[0] == "--recording":
        print(_recording_here(int(argv[1])))
        return
    kind, midlines, video = argv[1:4]
    mid = (_read_midline_csv(Path(midlines)) if kind == "csv"
           else np.load(midlines)["midlines_um"])
    print(json.dumps(accuracy(mid, Path(video))))


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] in ("--recording", "--accuracy"):
        _helper(sys.argv[1:])
    else:
        main()
