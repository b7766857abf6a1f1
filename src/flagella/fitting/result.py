"""The result of a fit (:class:`FitResult`) and the distance between two pairs of
principal modes it reports."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.errors import AnalysisError
from flagella.fitting.targets import WaveformTargets, align_modes, mode_distance_n

__all__ = ['FitResult', 'mode_distance', 'modes_on_range']


def modes_on_range(kymograph: np.ndarray, s_um: np.ndarray, lo: float, hi: float):
    """First two principal modes of the kymograph columns with lo ≤ s ≤ hi (µm)."""
    keep = (s_um >= lo - 1e-9) & (s_um <= hi + 1e-9)
    c = kymograph[:, keep]
    _, vec = np.linalg.eigh(c.T @ c / len(c))
    return vec[:, ::-1][:, :2], s_um[keep]


def mode_distance(
    modes_a: np.ndarray, s_a: np.ndarray, modes_b: np.ndarray, s_b: np.ndarray
) -> float:
    """Relative r.m.s. distance of two mode pairs after the best rotation/mirror.

    Parameters
    ----------
    modes_a, modes_b : ndarray, shape (M_a, 2), (M_b, 2)
        Γ1, Γ2 sampled at ``s_a``, ``s_b`` (µm, same origin); ``modes_b`` is interpolated
        onto ``s_a`` where the two overlap.
    """
    lo, hi = max(s_a[0], s_b[0]), min(s_a[-1], s_b[-1])
    keep = (s_a >= lo - 1e-9) & (s_a <= hi + 1e-9)
    if keep.sum() < 4:
        raise AnalysisError("the experimental and simulated flagella share < 4 points")
    a = modes_a[keep, :2] / np.linalg.norm(modes_a[keep, :2], axis=0)
    b = align_modes(a, s_a[keep], modes_b[:, :2], s_b)
    return mode_distance_n(a, b, 2)


@dataclass
class FitResult:
    """Fitted filament parameters, how well they reproduce the recording, and how sure.

    Attributes
    ----------
    params : FilamentParams
        The fitted model.
    start_um : float
        Arclength of the first tracked point from the tether, µm.
    targets, achieved : dict
        Measured and fitted-model values: ``rotation_hz``, ``mode_distance`` (achieved),
        ``c1_per_um``, ``c2_over_c1``, ``phi_rad`` at the reference s0, the profiles.
    values : dict
        Fitted parameters in natural units (``tip_um``, ``T2_over_T1`` included).
    intervals : dict
        name → {"value", "low", "high", "unit", "sd_z", "log"}; and ``method``.
    identifiability : list of dict
        Pairs determined only together.
    conflicts : list of dict
        Targets the model cannot meet together, with by how much.
    rotation_budget : dict
        Torque balance on measured vs simulated shapes; which part carries the residual.
    stage1, stage2 : dict
    model_selection : dict
        The information criterion over the candidate extensions and the chosen model.
    time_resolved : dict
        T2(t), ψ(t) per window and the model Ω(t) against the measured Ω(t) (empty when
        not run).
    final : dict
        The evaluation of the fitted model (modes, profiles, midlines).
    warnings : list of str
    """

    params: object
    start_um: float
    targets: dict
    achieved: dict
    values: dict
    intervals: dict
    identifiability: list
    conflicts: list
    rotation_budget: dict
    stage1: dict
    stage2: dict
    final: dict = field(repr=False)
    measured: WaveformTargets = field(repr=False)
    warnings: list = field(default_factory=list)
    model_selection: dict = field(default_factory=dict)
    time_resolved: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready summary (fit.json)."""
        return {"params": self.params.to_dict(), "start_um": self.start_um,
                "values": self.values, "targets": self.targets, "achieved": self.achieved,
                "intervals": self.intervals, "identifiability": self.identifiability,
                "conflicts": self.conflicts, "rotation_budget": self.rotation_budget,
                "stage1": self.stage1, "stage2": self.stage2,
                "model_selection": self.model_selection,
                "time_resolved": self.time_resolved, "warnings": self.warnings}
