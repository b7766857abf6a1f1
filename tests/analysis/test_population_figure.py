"""The population figure draws values that are all (nearly) equal."""

import numpy as np
import pandas as pd

from flagella.analysis.population import _population_figure


def test_population_figure_with_values_one_ulp_apart(tmp_path):
    # numpy.histogram cannot make 5 bins of a range one ulp wide (ValueError before the fix)
    t = pd.DataFrame({"status": ["ok"] * 3, "R": [0.5] * 3, "c0_over_c2": [1.0] * 3,
                      "fundamental_hz": [20.0, np.nextafter(20.0, 30.0), 20.0],
                      "rotation_hz": [0.1] * 3})
    _population_figure(t, tmp_path / "population.png")
    assert (tmp_path / "population.png").stat().st_size > 1000
