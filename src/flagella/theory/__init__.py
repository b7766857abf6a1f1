"""Resistive-force theory of the paper, with an exact numerical check.

* :mod:`~flagella.theory.rft` — exact RFT over one beat period for a curvature wave
  C(s,t) with the head clamped, a graph y(x,t), and (:mod:`~flagella.theory.midlines`)
  sampled midlines.
* :mod:`~flagella.theory.closed_forms` — the paper's formulas as printed (eqs. 3, 4,
  S4–S8, S13–S16).
* :mod:`~flagella.theory.corrected` — the same results derived again; they agree with
  the exact RFT to O(amplitude²).
* :mod:`~flagella.theory.predict` — rotation velocity predicted from fitted harmonics.
* :mod:`~flagella.theory.balance` — rotation from the instantaneous torque balance on the
  actual shape, Ω(t) = T(t)/D(t) (eq. S7's straight rod replaced; checked against the
  filament simulation).

Units: µm, s, nN (torque nN·µm, drag nN·s/µm²); frequencies in Hz at the surface,
rotation velocities in Hz, counter-clockwise positive. ω0 = 2π·beat_hz inside formulas.
"""

from __future__ import annotations

from flagella.theory.balance import (
    BalanceResult,
    torque_balance_midlines,
    torque_balance_small_curvature,
)
from flagella.theory.drag import Drag
from flagella.theory.midlines import MidlineRFTResult, exact_rotation_from_midlines, rft_midlines
from flagella.theory.predict import predict_rotation, theory_table
from flagella.theory.rft import (
    RFTResult,
    rft_curvature,
    rft_force,
    rft_graph,
    rft_small_amplitude,
    rft_small_curvature,
    rod_rotation_hz,
    small_curvature_tangent_angle,
)

__all__ = [
    "BalanceResult",
    "torque_balance_midlines",
    "torque_balance_small_curvature",
    "Drag",
    "MidlineRFTResult",
    "RFTResult",
    "exact_rotation_from_midlines",
    "predict_rotation",
    "rft_curvature",
    "rft_force",
    "rft_graph",
    "rft_midlines",
    "rft_small_amplitude",
    "rft_small_curvature",
    "rod_rotation_hz",
    "small_curvature_tangent_angle",
    "theory_table",
]
