"""``discretisation="paper"`` is today's bead model, bit for bit; the default is converged.

The truth is ``data/paper_baseline.json``, recorded by ``scripts/record_paper_baseline.py``
on main at 75397f3, before the converged model existed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from flagella.errors import ParameterError
from flagella.simulation import preset
from flagella.simulation.params import FilamentParams, SimOptions, load_config, parse_set
from flagella.simulation.run import simulate

BASE = json.loads((Path(__file__).parent / "data" / "paper_baseline.json").read_text())
P = preset("fig4a")
PAPER = SimOptions(discretisation="paper")
KEYS = ("rotation_hz", "mean_curvature_per_um", "power_generated_fw", "power_dissipated_fw",
        "speed_um_per_s", "path_curvature_per_um")


def _check(name, res):
    want = BASE[name]
    o = res.observables
    assert res.model.n == want["n_beads"]
    for k in KEYS:
        got, ref = getattr(o, k), want[k]
        if ref != ref:  # NaN (tethered: no speed)
            assert got != got
        else:
            assert got == pytest.approx(ref, rel=1e-9, abs=1e-15), k
    assert res.beads_um[-1, -1].tolist() == pytest.approx(want["tip_last"], rel=1e-9)
    assert res.summary()["discretisation"]["mode"] == "paper"


@pytest.mark.parametrize("name, change, free, duration", [
    ("fig4a_fast", {}, False, 0.2),
    ("fig4a_fast_bond0.9", {"bond_um": 0.9}, False, 0.2),
    ("fig4a_free", {}, True, 0.3),
])
def test_paper_mode_reproduces_the_recorded_bead_model(name, change, free, duration):
    _check(name, simulate(P.replace(**change), duration_s=duration, free=free, options=PAPER))


def test_paper_mode_reference_integrator_reproduces_the_record():
    opts = PAPER.replace(integrator="reference", transient_beats=1)
    _check("fig4a_reference", simulate(P, duration_s=2 / 30, options=opts))


def test_paper_mode_from_toml_and_set(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('preset = "fig4a"\n[options]\ndiscretisation = "paper"\n', encoding="utf-8")
    p, o = load_config(cfg)
    assert o.discretisation == "paper"
    assert parse_set(["discretisation=paper"]) == {"discretisation": "paper"}
    with pytest.raises(ParameterError, match="discretisation"):
        SimOptions(discretisation="beads")


def test_default_is_the_converged_model_and_says_so():
    r = simulate(P, duration_s=0.2, options=SimOptions(error_estimate=False))
    d = r.summary()["discretisation"]
    assert d["mode"] == "converged" and d["n_segments"] == 98
    assert r.model.n == 99


def test_bond_um_sets_the_converged_resolution():
    r = simulate(P.replace(bond_um=0.9), duration_s=0.2, options=SimOptions(error_estimate=False))
    assert r.summary()["discretisation"]["n_segments"] == round(41 / 0.9)


@pytest.mark.parametrize("opts", [SimOptions(n_segments=24, error_estimate=False), PAPER],
                         ids=["converged", "paper"])
def test_second_harmonic_wavelength_none_is_the_fundamental(opts):
    # unset k2 and k2 = k give the same run to the bit; another k2 changes the rotation
    a = simulate(P, duration_s=0.2, options=opts)
    b = simulate(P.replace(second_harmonic_wavelength_um=P.wavelength_um), duration_s=0.2,
                 options=opts)
    assert (a.beads_um == b.beads_um).all()
    c = simulate(P.replace(second_harmonic_wavelength_um=0.5 * P.wavelength_um),
                 duration_s=0.2, options=opts)
    assert abs(c.observables.rotation_hz - a.observables.rotation_hz) > 1e-3


def test_optional_parameters_validate():
    with pytest.raises(ParameterError, match="second_harmonic_wavelength_um"):
        FilamentParams(second_harmonic_wavelength_um=-1.0)
    with pytest.raises(ParameterError, match="head_drag_nNs_per_um"):
        FilamentParams(head_drag_nNs_per_um=-1.0)
