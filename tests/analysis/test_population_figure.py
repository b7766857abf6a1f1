"""The population figure draws values that are all (nearly) equal."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from flagella.analysis.population import _population_figure, population_figure


def test_population_figure_with_values_one_ulp_apart(tmp_path):
    # numpy.histogram cannot make 5 bins of a range one ulp wide (ValueError before the fix)
    f_hz = [20.0, np.nextafter(20.0, 30.0), 20.0]
    t = pd.DataFrame({"status": ["ok"] * 3 + ["failed"], "R": [0.5] * 3 + [np.nan],
                      "c0_over_c2": [1.0] * 3 + [np.nan],
                      "beat_frequency_hz": f_hz + [np.nan], "rotation_hz": [0.1] * 3 + [np.nan]})
    fig = population_figure(t)
    by_label = {ax.get_xlabel(): ax for ax in fig.axes}
    for label, values in (("R", [0.5] * 3), ("|C0|/|C2|", [1.0] * 3), ("beat rate (Hz)", f_hz),
                          ("Ω (Hz)", [0.1] * 3)):
        ax = by_label[label]
        bars = ax.patches
        heights = np.array([b.get_height() for b in bars])
        assert heights.sum() == 3  # the three "ok" recordings, the failed one left out
        assert ax.get_ylabel() == "recordings"
        # every value lies in the (single) bin that holds all three: equal values, one bar
        (full,) = [b for b in bars if b.get_height() == 3]
        lo, hi = full.get_x(), full.get_x() + full.get_width()
        assert all(lo <= v <= hi for v in values), (label, lo, hi)
    plt.close(fig)
    _population_figure(t, tmp_path / "population.png")
    assert (tmp_path / "population.png").stat().st_size > 1000
