"""``import flagella``: cheap (nothing scientific imported until a name is used), the six
pipeline names and their result types, options checked by name."""

import subprocess
import sys

import numpy as np
import pytest

import flagella


def test_import_flagella_imports_nothing_heavy():
    code = ("import sys, flagella; heavy = [m for m in ('numpy', 'scipy', 'xarray', 'pandas', "
            "'matplotlib', 'numba', 'dask', 'importlib.metadata') if m in sys.modules]; "
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == ""


def test_the_pipeline_names_and_their_results():
    for name in ("read", "track", "analyze", "simulate", "fit", "predict_rotation"):
        assert callable(getattr(flagella, name)) and name in flagella.__all__
    for cls in ("Tracking", "Analysis", "Simulation", "Fit", "RotationPrediction"):
        c = getattr(flagella, cls)
        for method in ("to_dataset", "to_dataframe", "save"):
            assert callable(getattr(c, method)), (cls, method)
    assert flagella.__version__
    with pytest.raises(AttributeError, match="no attribute 'analyse'"):
        flagella.analyse  # noqa: B018


def test_an_unknown_analysis_option_names_the_nearest(tmp_path):
    from flagella.io.recording import Recording

    rec = Recording(fps=500.0, curvature_per_um=np.random.default_rng(0).normal(size=(600, 10)))
    with pytest.raises(flagella.ParameterError, match="did you mean 's0_um'"):
        flagella.analyze(rec, s0um=(15,))


def test_predict_rotation_from_numbers_needs_them_all():
    with pytest.raises(flagella.ParameterError, match="give .*beat_hz"):
        flagella.predict_rotation(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0,
                                  wavelength_um=45.0, length_um=40.0)


def test_the_version_is_the_installed_metadata():
    """``flagella.__version__`` (a constant in ``_version.py``) is what the installed
    distribution says (pyproject reads it from there): the two cannot drift apart."""
    from importlib.metadata import version

    import flagella

    assert flagella.__version__ == version("flagella")
