"""Parameters, presets, TOML configuration and --set parsing of the simulation."""

from __future__ import annotations

import math

import pytest

from flagella.errors import ParameterError
from flagella.simulation.model import build_model
from flagella.simulation.params import (
    PRESETS,
    FilamentParams,
    SimOptions,
    apply_overrides,
    load_config,
    params_to_toml,
    parse_set,
    preset,
)
from flagella.simulation.reference import stable_step
from flagella.simulation.run import time_grids


def test_defaults_are_the_papers_fig4a_values():
    p = FilamentParams()
    assert p == preset("fig4a")
    assert (p.kappa, p.T1, p.psi, p.beat_hz, p.length_um) == (1.9, 0.65, 2.26, 30.0, 41.0)
    assert p.T2 == pytest.approx(0.15 * 0.65, rel=1e-12)
    assert p.wavelength_over_length == 0.65 and p.drag_ratio == 1.81
    # unit conversions at the boundary: fS s/µm² -> nN s/µm², pg -> nN s²/µm
    assert p.xi_par_nN == pytest.approx(6.9e-7, rel=1e-12)
    assert p.xi_perp_nN == pytest.approx(1.81 * 6.9e-7, rel=1e-12)
    assert p.bead_mass == pytest.approx(1.1e-11, rel=1e-12)
    # 41 µm at b = 1.8 µm: 23 bonds, 24 beads, exact length kept
    assert p.n_beads == 24
    assert p.rest_bond_um * p.n_bonds == pytest.approx(41.0, rel=1e-12)


def test_suppfig7_preset_values():
    p = preset("suppfig7")
    assert (p.beat_hz, p.kappa, p.wavelength_over_length, p.T1) == (28.0, 2.3, 0.6, 1.38)
    assert set(PRESETS) >= {"fig4a", "fig4b", "suppfig7"}


@pytest.mark.parametrize(
    "change, name",
    [
        ({"kappa": -1.0}, "kappa"),
        ({"bond_stiffness": -10.0}, "bond_stiffness"),
        ({"tether_stiffness": 0.0}, "tether_stiffness"),
        ({"wavelength_over_length": 0.0}, "wavelength_over_length"),
        ({"beat_hz": -30.0}, "beat_hz"),
        ({"inactive_um": 41.0}, "inactive_um"),
        ({"inactive_um": -1.0}, "inactive_um"),
        ({"xi_par": math.nan}, "xi_par"),
        ({"T1": True}, "T1"),
        ({"bond_um": 30.0}, "bond"),
        ({"head_drag_ratio": -1.0}, "head_drag_ratio"),
    ],
)
def test_non_physical_parameters_are_rejected_by_name(change, name):
    with pytest.raises(ParameterError, match=name):
        FilamentParams(**change)


@pytest.mark.parametrize(
    "change, name",
    [
        ({"steps_per_beat": 5}, "steps_per_beat"),
        ({"integrator": "rk4"}, "integrator"),
        ({"ramp_beats": 4.0}, "ramp_beats"),
        ({"max_step_s": -1.0}, "max_step_s"),
        ({"fast_stepper": "euler"}, "fast_stepper"),
    ],
)
def test_bad_options_are_rejected_by_name(change, name):
    with pytest.raises(ParameterError, match=name):
        SimOptions(**change)


def test_an_unstable_verlet_step_is_refused():
    model = build_model(FilamentParams())
    h = stable_step(model)
    assert 0 < h < 1.1e-6  # 0.9 x 2/omega_max for 11 pg beads and 10 nN/µm bonds
    with pytest.raises(ParameterError, match="max_step_s"):
        stable_step(model, 2.0 * h / 0.9)


def test_too_short_a_run_is_refused():
    with pytest.raises(ParameterError, match="duration_s"):
        time_grids(FilamentParams(), SimOptions(), 0.1, 500.0)


def test_toml_round_trip(tmp_path):
    p = FilamentParams(T2=0.2, psi=1.0, length_um=45.0)
    o = SimOptions(discretisation="paper", integrator="reference", steps_per_beat=300)
    path = tmp_path / "run.toml"
    path.write_text(params_to_toml(p, o), encoding="utf-8")
    p2, o2 = load_config(path)
    assert p2 == p and o2 == o


def test_toml_preset_key_and_unknown_keys(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('preset = "suppfig7"\nT2 = 0.1\n', encoding="utf-8")
    p, _ = load_config(path)
    assert p.kappa == 2.3 and p.T2 == 0.1
    path.write_text("kapa = 2.0\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="kapa"):
        load_config(path)
    path.write_text("[options]\nsteps = 3\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="options.steps"):
        load_config(path)
    path.write_text("kappa = -2.0\n", encoding="utf-8")
    with pytest.raises(ParameterError, match="kappa"):
        load_config(path)


def test_set_parsing():
    d = parse_set(["T2=0.2", "discretisation=paper", "integrator=reference",
                   "steps_per_beat=400"])
    p, o = apply_overrides(FilamentParams(), SimOptions(), d)
    assert p.T2 == 0.2 and o.integrator == "reference" and o.steps_per_beat == 400
    with pytest.raises(ParameterError, match="unknown parameter 'T3'"):
        parse_set(["T3=1"])
    with pytest.raises(ParameterError, match="needs a number"):
        parse_set(["kappa=stiff"])
    with pytest.raises(ParameterError, match="name=value"):
        parse_set(["kappa"])
