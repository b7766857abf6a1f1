"""Before/after comparison around a stimulus (Fig. 3c,e–g): beat frequency, rotation and
second-harmonic intensity averaged over 0.5 s before and after."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from flagella.analysis.spectral import Spectrogram
from flagella.errors import ParameterError

__all__ = ["StimulusComparison", "compare_stimulus"]


@dataclass(frozen=True)
class StimulusComparison:
    """Mean ± s.d. of each quantity over ``window_s`` before and after the stimulus."""

    stimulus_time_s: float
    window_s: float
    before: dict
    after: dict

    def to_dict(self) -> dict:
        """Plain dict for summary.json."""
        return asdict(self)


def compare_stimulus(
    spec: Spectrogram,
    rotation_hz: np.ndarray | None,
    stimulus_time_s: float,
    *,
    window_s: float = 0.5,
    phi0_rad: float = 0.0,
) -> StimulusComparison:
    """Average beat rate (Hz; each window's refined fundamental, which demodulates the
    beat), rotation (Hz), C2 sin(φ+φ0) (1/µm) and C0 (1/µm) over the spectrogram windows
    centred within ``window_s`` before and after the stimulus.

    Raises
    ------
    ParameterError
        When either side has no window (stimulus too close to an end of the recording).
    """
    t = spec.time_s
    before = (t < stimulus_time_s) & (t >= stimulus_time_s - window_s)
    after = (t > stimulus_time_s) & (t <= stimulus_time_s + window_s)
    if not before.any() or not after.any():
        raise ParameterError(
            f"stimulus at {stimulus_time_s:g} s: need spectrogram windows within {window_s:g} s "
            f"on both sides (window centres span {t[0]:.2f}–{t[-1]:.2f} s)"
        )
    q = {
        "beat_frequency_hz": spec.fundamental_hz,
        "second_harmonic_intensity_per_um": spec.c2 * np.sin(spec.phase_rad + phi0_rad),
        "mean_curvature_per_um": spec.c0,
    }
    if rotation_hz is not None:
        q["rotation_hz"] = np.asarray(rotation_hz)

    def stats(mask: np.ndarray) -> dict:
        return {k: {"mean": float(np.mean(v[mask])), "std": float(np.std(v[mask]))}
                for k, v in q.items()}

    return StimulusComparison(float(stimulus_time_s), float(window_s), stats(before),
                              stats(after))
