"""``flagella fit`` on several recordings: the population table, and a resume after a kill
(split from test_fit_closes_the_loop.py so that the test processes share the fit tests)."""

import json

import numpy as np
import pytest

from flagella.fitting import crop_from_arclength
from flagella.io.midlines import write_midline_csv
from flagella.simulation.params import FilamentParams
from flagella.simulation.run import simulate

TRUTH = FilamentParams(kappa=2.4, T1=0.8, T2=0.16, psi=1.2, beat_hz=24.0, length_um=44.3,
                       wavelength_over_length=0.7)


@pytest.fixture(scope="module")
def truth_run():
    return simulate(TRUTH, duration_s=2.1, fps=500)


def _main(argv):
    from flagella.cli.main import main

    return main(argv)


# the local cluster's scheduler still binds its HTTP routes to 8787 when it is free
# (flagella.distributed passes dashboard_address=None) and warns when another cluster has it
@pytest.mark.filterwarnings("ignore:Port 8787 is already in use:UserWarning")
def test_batch_writes_a_population_and_resumes_after_a_kill(truth_run, tmp_path, capsys):
    paths = []
    for i, (a, b) in enumerate(((0, 400), (400, 800))):
        mid = crop_from_arclength(truth_run.beads_um[50 + a:50 + b], 6.0, ds_um=0.9)
        paths.append(str(write_midline_csv(tmp_path / f"cell{i}.csv", mid, fps=500,
                                           head_um=np.zeros((b - a, 2)))))
    out = tmp_path / "pop"
    opts = ["--out", str(out), "--tether", "0,0", "--max-evaluations", "3",
            "--duration-s", "0.5", "--quiet", "--no-extensions", "--no-time-resolved"]
    assert _main(["fit", *paths, *opts, "--workers", "2"]) == 0  # on a local Dask cluster
    table = (out / "population.csv").read_text().splitlines()
    assert len(table) == 3 and table[0].startswith("name,")
    assert (out / "population.png").stat().st_size > 5000
    d = json.loads((out / "cell0" / "fit.json").read_text())
    assert {"targets", "achieved", "intervals", "conflicts"} <= set(d)
    assert {"rotation_hz", "mode_distance", "c1_per_um", "c2_over_c1", "phi_rad"} <= set(
        d["achieved"])
    # a kill while cell1 was being written: its folder is incomplete, cell0 is finished
    (out / "cell1" / "fit_report.html").unlink()
    before = (out / "cell0" / "fit.json").stat().st_mtime_ns
    capsys.readouterr()
    assert _main(["fit", *paths, *opts, "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "cell0.csv: already fitted" in err and "cell1.csv: already" not in err
    assert (out / "cell0" / "fit.json").stat().st_mtime_ns == before
    assert (out / "cell1" / "fit_report.html").is_file()
