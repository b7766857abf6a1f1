"""Leftovers of killed runs are recognised by their owner (process id and machine) and swept;
nothing of a live process, another machine or the user is touched."""

from __future__ import annotations

import os
import subprocess
import sys

from flagella.io.atomic import owner_tag, write_text
from flagella.io.outputs import remove_previous, staged_output_dir, sweep_stale


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_only_a_dead_local_process_leftovers_are_swept(tmp_path):
    host = owner_tag().split("-")[1]
    dead = _dead_pid()
    gone = [tmp_path / f".out.staging-{dead}-{host}-abc",
            tmp_path / f".a.json.tmp-{dead}-{host}-x.json"]
    kept = [tmp_path / f".out.staging-{os.getpid()}-{host}-abc",  # alive: this process
            tmp_path / f".out.staging-{dead}-0000beef-abc",  # another machine, recent
            tmp_path / ".hidden-user-folder", tmp_path / "out.staging-1-x"]
    for p in gone[:1] + kept[:2] + kept[2:3]:
        p.mkdir()
    gone[1].write_text("{")
    kept[3].write_text("user file")
    removed = sweep_stale(tmp_path)
    assert sorted(removed) == sorted(gone)
    assert all(p.exists() for p in kept)


def test_staging_sweeps_a_killed_runs_folder_and_replaces_an_earlier_run(tmp_path):
    host = owner_tag().split("-")[1]
    stale = tmp_path / f".out.staging-{_dead_pid()}-{host}-zz"
    stale.mkdir()
    (stale / "summary.json").write_text("{}")
    out = tmp_path / "out"
    with staged_output_dir(out) as st:
        write_text(st / "summary.json", "1")
        write_text(st / "report.html", "old report")
    with staged_output_dir(out, replaces=("summary.json", "report.html")) as st:
        write_text(st / "summary.json", "2")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "2"


def test_remove_previous_keeps_what_is_not_the_runs(tmp_path):
    (tmp_path / "figures").mkdir()
    for name in ("figures/a.png", "notes.txt", "summary.json"):
        (tmp_path / name).write_text("x")
    removed = remove_previous(tmp_path, ("figures/*", "summary.json"), keep={"summary.json"})
    assert [p.name for p in removed] == ["a.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "summary.json"]
