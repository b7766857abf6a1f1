"""Issue 18 item 5: a population of the shared kymographs (500 frames/s, sign flipped) says
that they are exactly rank 2, warns when the torque-balance predictions disagree, and gives
statistics of quantities (not of interval bounds), circular for phases."""

from functools import lru_cache

import numpy as np
import pandas as pd
import pytest

from _data import data_dir
from flagella.analysis.population import (
    circular_statistics,
    population_summary,
    population_table,
)

CELLS = ("Skeletonexpnt004Cell1", "Skeletonexpnt006Cell1", "Skeletonexpnt006Cell2Small")


@lru_cache(maxsize=1)
def _kymographs():
    from flagella.analysis.pipeline import analyze
    from flagella.io.recording import Recording

    out = []
    for cell in CELLS:
        p = data_dir() / "human_tethered" / cell / "curvature.npy"
        if not p.is_file():
            pytest.skip(f"shared kymograph not found: {p}")
        c = -np.load(p)  # the source's sign is opposite to ours (--flip-sign)
        rec = Recording(fps=500.0, curvature_per_um=c, source=str(p))
        out.append(analyze(rec).summary)
    return out


def test_rank_two_kymographs_carry_a_caveat():
    sums = _kymographs()
    for s in sums:
        v = s["modes"]["variance_fraction"]
        assert 1 - sum(v[:2]) < 1e-9  # the data README: each array is exactly rank 2
        assert any("exactly rank 2" in w for w in s["warnings"])
    pop = population_summary(population_table(sums, list(CELLS)))
    assert any("3 of 3 inputs" in c and "rank 2" in c for c in pop["caveats"])


def test_disagreeing_torque_balances_are_warned_about():
    from flagella.analysis.caveats import balance_spread_warning

    # the numbers (expnt004 before the closed forms were marked not applicable)
    assert "median second harmonic" in balance_spread_warning(
        {"balance": -0.033, "balance_median": -0.226})
    assert balance_spread_warning({"balance": 0.0353, "balance_median": 0.0364}) is None
    assert balance_spread_warning({"balance": None, "balance_median": -0.2}) is None
    for s in _kymographs():
        p = s["predicted_rotation_hz"]
        b, bm = p["balance"], p["balance_median"]
        apart = (b is not None and bm is not None
                 and (abs(b - bm) > 0.3 * max(abs(b), abs(bm)) or np.sign(b) != np.sign(bm)))
        warned = any("median second harmonic at its mean phase" in w for w in s["warnings"])
        assert warned == apart, (b, bm)
        if b is None:  # eq. S9 does not apply: said, with the reason
            assert "balance" in s["predicted_rotation_not_applicable"]


def test_population_statistics_are_of_quantities_and_circular_for_phases():
    sums = _kymographs()
    table = population_table(sums, list(CELLS))
    pop = population_summary(table)
    assert not [k for k in pop if "_ci95_" in k]  # no statistics of interval bounds
    assert "phi_ci95_low_rad" in table  # ... which the table keeps per recording
    phi = table["phi_rad"].to_numpy(dtype=float)
    z = np.mean(np.exp(1j * phi))  # independent: the definition
    assert pop["phi_rad"]["circular_mean_rad"] == pytest.approx(np.angle(z))
    assert pop["phi_rad"]["resultant_length"] == pytest.approx(abs(z))
    assert "warnings" in table and all(isinstance(w, str) for w in table["warnings"])


def test_circular_statistics_of_angles_across_the_cut():
    st = circular_statistics(np.array([np.pi - 0.1, -np.pi + 0.1]))
    assert abs(abs(st["mean"]) - np.pi) < 1e-12 and st["resultant_length"] == pytest.approx(
        np.cos(0.1))
    assert circular_statistics(np.array([0.0, np.pi / 2, np.pi, -np.pi / 2]))[
        "resultant_length"] == pytest.approx(0, abs=1e-12)


def test_yes_no_columns_give_a_fraction():
    t = pd.DataFrame({"recording": ["a", "b", "c"], "status": ["ok"] * 3, "error": [""] * 3,
                      "c2_resolved": [True, False, True]})
    assert population_summary(t)["c2_resolved"] == {"fraction": pytest.approx(2 / 3), "n": 3}


def test_a_kymograph_does_not_assert_a_tethered_cell(tmp_path):
    import json

    from flagella.cli.main import main
    from flagella.synthetic import SyntheticBeat, curvature_wave

    s = np.arange(1, 40) * 0.9
    np.save(tmp_path / "k.npy", curvature_wave(s, np.arange(1500) / 500, SyntheticBeat()))
    assert main(["analyze", str(tmp_path / "k.npy"), "--fps", "500", "--out",
                 str(tmp_path / "o"), "--no-report", "--quiet"]) == 0
    checks = json.loads((tmp_path / "o" / "summary.json").read_text())["checks"]
    assert checks["first_point_to_tether_um"] is None
    assert checks["tethered"] is None
    assert checks["beat_in_species_range"] is True
