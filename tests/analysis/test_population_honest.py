"""Issue 25, item 5: a population says nothing a single cell cannot show, pools R only over
cells where it is a correlation, and labels its rows in words."""

import math

from flagella.analysis.population import label_of, population_summary, population_table


def _summary(beat, rotation, r, r_centred, r_const, driver):
    return {
        "beat_frequency_hz": beat, "fundamental_hz": beat + 1.0, "wavelength_um": 40.0,
        "tracked_length_um": 30.0, "first_harmonic_amplitude_per_um": 0.1,
        "second_harmonic": {"amplitude_per_um": 0.03, "phase_rad": 1.0,
                            "ci95_per_um": [0.02, 0.04], "noise_floor_per_um": 0.002,
                            "resolved": True, "phase_ci95_rad": [0.8, 1.2],
                            "wavelength_um": 20.0},
        "mean_curvature_per_um": 0.01, "c0_over_c2": 0.3,
        "rotation_hz": {"mean": rotation, "ci95": [rotation - 0.01, rotation + 0.01]},
        "correlation": {"R": r, "R_centred": r_centred, "R_constant_rotation": r_const,
                        "R_mean_curvature": 0.1, "R_ci95": None},
        "first_harmonic_ci95_per_um": [0.09, 0.11], "first_harmonic_wavelength_um": 40.0,
        "modes": {"n_significant": 2, "variance_fraction": [0.6, 0.3, 0.1]},
        "steering": {"driver": driver}, "warnings": [],
    }


def test_one_cell_has_no_spread():
    pop = population_summary(population_table([_summary(19.0, -0.2, 0.9, 0.8, 0.5,
                                                        "none")], ["a"]))
    assert pop["beat_frequency_hz"] == {"mean": 19.0, "std": None, "n": 1}


def test_R_is_pooled_only_where_it_is_a_correlation():
    sums = [_summary(19.0, -0.2, 0.9, 0.85, 0.5, "mean_curvature"),  # a correlation
            _summary(20.0, -0.3, 0.7, 0.6, 0.4, "second_harmonic"),   # a correlation
            _summary(18.0, -0.1, 0.95, 0.04, 0.95, "undetermined")]   # the means alone
    table = population_table(sums, ["a", "b", "c"])
    assert list(table["R_is_correlation"]) == [True, True, False]
    pop = population_summary(table)
    assert pop["R"]["n"] == 2 and pop["R"]["n_left_out"] == 1
    assert math.isclose(pop["R"]["mean"], 0.8)
    assert pop["R_is_correlation"]["fraction"] == 2 / 3
    assert pop["steering"] == {"mean_curvature": 1, "second_harmonic": 1, "undetermined": 1}
    # the beat rate, not the spectral peak, is the population's beat
    assert math.isclose(pop["beat_frequency_hz"]["mean"], 19.0)


def test_every_row_label_is_words():
    table = population_table([_summary(19.0, -0.2, 0.9, 0.8, 0.5, "none")], ["a"])
    for col in table.columns:
        if col in ("recording", "status", "error", "warnings"):
            continue
        assert "_" not in label_of(col), col
