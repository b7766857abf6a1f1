"""Run every benchmark: ``python benchmarks/run.py [name ...] [--against COMMIT]``.

Each ``bench_<name>.py`` has a ``main()`` that prints its lines (throughputs, ratios to the
issue targets) and returns a dict. Timings on a shared or busy machine are noisy.

``--against COMMIT`` runs each benchmark twice, back to back, in fresh processes: first on
COMMIT's code (a temporary ``git worktree`` of it, its ``src`` first on ``PYTHONPATH``),
then on this tree's, both with *this* tree's benchmark scripts (so that both are measured
the same way), and prints every number of both beside their ratio (this tree / COMMIT).
A benchmark that fails on COMMIT (an API it lacks) is reported as such. ``--repeat N``
alternates the two N times and keeps each number's best (the smallest for times, memory
and errors, the largest for rates). ``--json FILE`` writes the returned dicts.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: Name endings of numbers that are better when smaller (times, memory, errors).
_SMALLER_IS_BETTER = ("_s", "_mb", "rms_um", "error", "_gb")


def _run_here(names: list[str]) -> dict:
    out = {}
    for name in names:
        path = HERE / f"bench_{name}.py"
        spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        print(f"== {name} ==", flush=True)
        out[name] = mod.main()
    return out


def _flatten(d, prefix: str = "") -> dict[str, float]:
    """Numbers of nested dicts as ``{"a.b.c": value}`` (other leaves left out)."""
    flat: dict[str, float] = {}
    if isinstance(d, dict):
        for k, v in d.items():
            flat.update(_flatten(v, f"{prefix}{k}."))
    elif isinstance(d, int | float) and not isinstance(d, bool) and math.isfinite(d):
        flat[prefix[:-1]] = float(d)
    return flat


def _smaller_is_better(key: str) -> bool:
    leaf = key.rsplit(".", 1)[-1]
    if "fps" in leaf or "per_" in leaf or "_over_" in leaf:
        return False  # rates and ratios to a baseline
    return leaf.endswith(_SMALLER_IS_BETTER)


def _best(a: float | None, b: float, key: str) -> float:
    if a is None:
        return b
    return min(a, b) if _smaller_is_better(key) else max(a, b)


def _one(name: str, src: Path, log_dir: Path, tag: str) -> dict | None:
    """Run ``bench_<name>`` in a fresh process on the code in ``src``; its dict or None."""
    env = {**os.environ, "PYTHONPATH": str(src) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    js = log_dir / f"{name}-{tag}.json"
    print(f"== {name} on {tag} ==", flush=True)
    r = subprocess.run([sys.executable, str(HERE / "run.py"), name, "--json", str(js)],
                       env=env, cwd=str(ROOT))
    if r.returncode != 0 or not js.exists():
        print(f"   {name} failed on {tag} (exit code {r.returncode})", flush=True)
        return None
    return json.loads(js.read_text())[name]


def _table(name: str, base: dict | None, cur: dict | None, commit: str) -> list[str]:
    lines = [f"-- {name}: this tree / {commit} (both measured back to back in this run) --"]
    if base is None or cur is None:
        lines.append(f"   not compared: it failed on {'the base' if base is None else 'this tree'}")
        return lines
    fb, fc = _flatten(base), _flatten(cur)
    width = max((len(k) for k in fc), default=10)
    lines.append(f"   {'number':{width}s} {commit:>12s} {'this tree':>12s} {'ratio':>8s}")
    for k in fc:
        b, c = fb.get(k), fc[k]
        if b is None:
            lines.append(f"   {k:{width}s} {'-':>12s} {c:12.5g} {'new':>8s}")
            continue
        ratio = c / b if b else float("inf") if c else 1.0
        better = ""
        if b and c and abs(ratio - 1) > 0.1:  # beyond a shared machine's usual noise
            up = (ratio < 1) if _smaller_is_better(k) else (ratio > 1)
            better = "  better" if up else "  worse"
        lines.append(f"   {k:{width}s} {b:12.5g} {c:12.5g} {ratio:8.3f}{better}")
    return lines


def _against(names: list[str], commit: str, repeat: int) -> dict:
    sha = subprocess.run(["git", "rev-parse", "--short", commit], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory(prefix="flagella-against-") as tmp:
        wt = Path(tmp) / f"base-{sha}"
        subprocess.run(["git", "worktree", "add", "--detach", str(wt), sha], cwd=ROOT,
                       check=True, capture_output=True)
        try:
            results = {}
            report = []
            for name in names:
                best: dict[str, dict | None] = {"base": None, "this": None}
                failed = {"base": False, "this": False}
                for _ in range(repeat):
                    for tag, src in (("base", wt / "src"), ("this", ROOT / "src")):
                        if failed[tag]:
                            continue
                        got = _one(name, src, Path(tmp), f"{tag}-{sha}" if tag == "base"
                                   else tag)
                        if got is None:
                            failed[tag] = True
                            best[tag] = None
                            continue
                        best[tag] = got if best[tag] is None else _merge(best[tag], got)
                results[name] = {"base": best["base"], "this": best["this"]}
                report += _table(name, best["base"], best["this"], sha)
            print("\n".join(report), flush=True)
            return results
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(wt)], cwd=ROOT,
                           capture_output=True)


def _merge(a: dict, b: dict) -> dict:
    """Each number's best of two runs' dicts (same structure)."""
    out = {}
    for k, v in b.items():
        if isinstance(v, dict) and isinstance(a.get(k), dict):
            out[k] = _merge(a[k], v)
        elif isinstance(v, int | float) and not isinstance(v, bool) and \
                isinstance(a.get(k), int | float):
            out[k] = _best(float(a[k]), float(v), k)
        else:
            out[k] = v
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="benchmarks (default: all bench_*.py)")
    ap.add_argument("--against", metavar="COMMIT",
                    help="also run each on COMMIT's code, back to back, and print ratios")
    ap.add_argument("--repeat", type=int, default=1, help="with --against: alternations")
    ap.add_argument("--json", metavar="FILE", help="write the returned dicts here")
    args = ap.parse_args(argv)
    names = args.names or sorted(p.stem[len("bench_"):] for p in HERE.glob("bench_*.py"))
    out = (_against(names, args.against, max(1, args.repeat)) if args.against
           else _run_here(names))
    if args.json:
        Path(args.json).write_text(json.dumps(out, default=float, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
