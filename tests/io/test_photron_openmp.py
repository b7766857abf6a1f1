"""Reading a Photron file starts GNU OpenMP in the process (pyMRAW's parallel numba kernels,
under numba's default threading layer), after which a forked child may be killed: the
tracker then starts its workers by spawn, and the figures are drawn in place
(``tracking.processes.fork_is_safe``). Checked in a fresh interpreter with numba's default
layer; the rest of the suite runs with the workqueue layer (``tests/conftest.py``), so that
its processes stay forkable whatever ran before in them.

Truth: the same file tracked with forked workers in this process (no OpenMP here) writes
the same ``midlines.csv``, byte for byte.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from camera_files import write_mraw_12bit

from flagella.cli.main import main

FPS, PIXEL_UM, SHAPE, N = 500, 0.5, (128, 128), 300

_CHILD = """
import sys
import pyMRAW  # noqa: F401 - GNU OpenMP starts here
from flagella.tracking.processes import fork_is_safe
if fork_is_safe():
    sys.exit("GNU OpenMP did not start: this test does not test what it should")
from flagella.cli.main import main
sys.exit(main(["track", sys.argv[1], "--out", sys.argv[2], "--pixel-size-um", "0.5",
               "--workers", "2", "--quiet"]))
"""


def test_a_photron_file_tracked_after_openmp_started_gives_the_same_midlines(tmp_path):
    pytest.importorskip("pyMRAW", reason="needs the [mraw] extra (pip install 'flagella[mraw]')")
    from flagella.synthetic import SyntheticBeat, synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, render_frames

    syn = synthetic_recording(SyntheticBeat(length_um=25.0, wavelength_um=30.0),
                              duration_s=N / FPS, fps=FPS, point_spacing_um=0.3, seed=5)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, SHAPE,
                               pixel_size_um=PIXEL_UM)
    frames = render_frames(syn.midlines_true_um, syn.head_um, shape=SHAPE,
                           pixel_size_um=PIXEL_UM, origin_um=origin, seed=6) >> 4
    cih = write_mraw_12bit(tmp_path / "cell.cih", frames, fps=FPS)
    assert main(["track", str(cih), "--out", str(tmp_path / "here"), "--pixel-size-um",
                 "0.5", "--workers", "2", "--quiet"]) == 0
    env = {**os.environ, "NUMBA_THREADING_LAYER": "default"}
    run = subprocess.run([sys.executable, "-c", _CHILD, str(cih), str(tmp_path / "there")],
                         env=env, capture_output=True, text=True, timeout=300,
                         cwd=Path(__file__).parent)
    assert run.returncode == 0, run.stderr[-3000:]
    here = (tmp_path / "here" / "midlines.csv").read_bytes()
    assert (tmp_path / "there" / "midlines.csv").read_bytes() == here
    assert (tmp_path / "there" / "tracking_contact_sheet.png").is_file()
