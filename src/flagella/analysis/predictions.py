"""Rotation predicted by resistive-force theory from an analysed recording (issues
"Theory" and 14): a stage of :func:`flagella.analysis.pipeline.analyze`, returned as a
typed :class:`Predictions` (it does not touch the summary).

Estimates (``predicted_rotation_hz``, Hz, counter-clockwise positive):

- ``balance_midlines``: the instantaneous torque balance on the tracked shapes (no model of
  the waveform); recommended whenever the recording has positions.
- ``balance_harmonics``: the same balance on shapes rebuilt from the beat-phase-locked bands
  0, 1, 2 (:mod:`flagella.analysis.attribution`): the two-harmonic model with the data's own
  C0(s), C1(s), C2(s), φ(s), each harmonic's own wavenumber, the junction angle (with
  positions) and the beat-to-beat modulation. No choice of s0 enters. Recommended for a
  kymograph without positions.
- ``exact_midlines``: exact RFT on the tracked shapes balanced against a straight rod (eq. S7).
- ``balance_k2``: the torque balance of C1, C2 at the reference s0 with the measured k2 and φ
  moved to s = 0 (for comparison; C1 and C2 still come from one s0).
- ``eq4``, ``corrected``, ``exact``, ``balance``, ``balance_median``: eq. S9's single-point
  forms from C1, C2, φ at the reference s0 with k2 = k. They are reported only where the data
  meet their assumptions (:func:`closed_form_applicability`: the second harmonic's wavelength
  equals the first's within its interval, and C1, C2 roughly constant along s); otherwise
  they are null and ``predicted_rotation_not_applicable`` gives the reason (with k2 = 2k, φ
  winds by k·L along the flagellum and its value at one s0, hence the sign of these forms,
  follows the choice of s0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Predictions", "balance_from_windows", "closed_form_applicability",
           "compute_predictions", "head_offset_um", "recommended_prediction"]

#: Largest ratio of the 90th to the 10th percentile of C1(s) and of C2(s) for eq. S9's
#: "constant amplitude along s".
AMPLITUDE_RANGE = 2.0
#: Largest relative difference of k2 from k1 for eq. S9's one wavenumber when λ1 lies
#: outside λ2's interval (φ then winds by at most 0.1·k1·L ≈ 0.6 rad along the flagellum).
K_TOLERANCE = 0.1
#: Relative disagreement of the two torque balances above which the harmonic model is
#: said not to describe the waveform.
BALANCE_DISAGREEMENT = 0.3
_CLOSED = ("eq4", "corrected", "exact", "balance", "balance_median")


@dataclass(frozen=True)
class Predictions:
    """Predicted rotation of an analysed recording.

    Attributes
    ----------
    rotation_hz : dict of str -> float or None
        Every estimate (module docstring), Hz.
    recommended : dict
        ``estimate``, ``rotation_hz``, ``why``.
    not_applicable : dict of str -> str
        Estimates left null, with the reason.
    warnings : list of str
    """

    rotation_hz: dict
    recommended: dict
    not_applicable: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)

    def summary_entries(self) -> dict:
        """The ``summary.json`` keys."""
        return {"predicted_rotation_hz": dict(self.rotation_hz),
                "predicted_rotation_recommended": dict(self.recommended),
                "predicted_rotation_not_applicable": dict(self.not_applicable)}


def head_offset_um(result) -> float:
    """Median distance from the tether to the first analysed point of an
    :class:`~flagella.analysis.pipeline.AnalysisResult`, µm (0 without positions).

    The flagellum of a tethered cell starts some µm from the pivot (the head and midpiece);
    that lever arm adds to both the active torque and the rotational drag.
    """
    return _head_offset(result.kymograph.points_um, result.tether_um)


def _head_offset(points_um: np.ndarray | None, tether_um: np.ndarray | None) -> float:
    if points_um is None or tether_um is None:
        return 0.0
    d = np.linalg.norm(points_um[:, 0] - np.asarray(tether_um, dtype=float), axis=1)
    return float(np.median(d))


def balance_from_windows(spectrogram, c0_windows_per_um: np.ndarray, *, wavelength_um: float,
                         length_um: float, drag, head_offset: float = 0.0) -> float:
    """Rotation (Hz) from the torque balance of each window's harmonics, averaged.

    Per window of the reference spectrogram: C1, C2, φ, ω0 of that window and C0 the mean
    curvature of the whole analysed flagellum over that window; the flagellum clamped
    ``head_offset`` µm from the tether. Ω is linear in C2 e^{iφ}; the balance of the median
    C2 at the mean φ is not the mean of the balance (⟨C2 sin φ⟩ ≠ C2 sin⟨φ⟩).
    """
    from flagella.theory.balance import torque_balance_harmonic_series

    sp = spectrogram
    return torque_balance_harmonic_series(
        c1_per_um=sp.c1, c2_per_um=sp.c2, phi_rad=sp.phase_rad, c0_per_um=c0_windows_per_um,
        beat_hz=sp.fundamental_hz, wavelength_um=wavelength_um, length_um=length_um,
        drag=drag, head_offset_um=head_offset)


def closed_form_applicability(profile, *, k1_per_um: float) -> str | None:
    """Why eq. S9's single-point forms do not apply to this beat, or None when they do.

    Assumptions checked: one wavenumber (λ2's interval contains λ1, or |k2/k1 − 1| ≤
    ``K_TOLERANCE``) and amplitudes roughly constant along s (the
    90th over the 10th percentile of C1(s) and of C2(s) ≤ ``AMPLITUDE_RANGE``).
    """
    if profile is None:
        return "no harmonic profile along s"
    lam1, lam2 = profile.wavelength1_um, profile.wavelength2_um
    if lam2 is None or lam1 is None:
        return "the second harmonic's wavelength is not measured (no phase slope along s)"
    ci = profile.wavelength2_ci95_um
    k2 = 2 * np.pi / lam2
    inside = ci is not None and ci[0] <= lam1 <= ci[1]
    if not inside and abs(k2 / k1_per_um - 1) > K_TOLERANCE:
        wind = abs(k2 - k1_per_um) * float(profile.s_um[-1] - profile.s_um[0])
        ci_txt = f", interval [{ci[0]:.1f}, {ci[1]:.1f}]" if ci is not None else ""
        return (f"the second harmonic has its own wavelength ({lam2:.1f} µm{ci_txt}) and "
                f"not the first's ({lam1:.1f} µm): eq. S9 assumes one wavenumber, so φ "
                f"winds by {wind:.1f} rad along the flagellum and its value at one s0 "
                "decides the sign")
    for name, a in (("C1", profile.c1_per_um), ("C2", profile.c2_per_um)):
        a = np.asarray(a, dtype=float)
        a = a[np.isfinite(a)]
        lo, hi = np.percentile(a, [10, 90]) if len(a) else (0.0, 0.0)
        if lo <= 0 or hi / lo > AMPLITUDE_RANGE:
            return (f"{name} is not constant along s ({lo:.3g} to {hi:.3g} 1/µm between its "
                    f"10th and 90th percentiles): eq. S9 assumes constant amplitudes")
    return None


def compute_predictions(
    *,
    c1_per_um: float,
    c2_per_um: float,
    phi_rad: float,
    wavelength_um: float | None,
    length_um: float,
    beat_hz: float,
    c0_per_um: float,
    drag,
    profile=None,
    k1_per_um: float,
    spectrogram=None,
    c0_windows_per_um: np.ndarray | None = None,
    points_um: np.ndarray | None = None,
    tether_um: np.ndarray | None = None,
    fps: float,
    balance_harmonics_hz: float | None = None,
    balance_midlines_hz: float | None = None,
    s0_um: float | None = None,
) -> Predictions | None:
    """Every rotation estimate of the recording, and the recommended one.

    Parameters
    ----------
    c1_per_um, c2_per_um, phi_rad : float
        C1, C2 (1/µm) and φ (rad) at the reference s0.
    wavelength_um : float or None
        λ of the fundamental, µm (None: no predictions).
    length_um : float
        Median tracked flagellar length, µm.
    beat_hz : float
        The beat rate (mean rate of the beat phase; the spectral peak when there is no
        beat phase), Hz.
    c0_per_um : float
        Mean curvature of the whole analysed flagellum, 1/µm.
    drag : Drag
    profile : HarmonicProfile, optional
        For the applicability of the closed forms.
    k1_per_um : float
        The fundamental's wavenumber, rad/µm.
    spectrogram : Spectrogram, optional
        The reference spectrogram (``balance``: per-window balance).
    c0_windows_per_um : ndarray, shape (K,), optional
        Mean curvature of the flagellum per window.
    points_um, tether_um : ndarray, optional
        Resampled midline points (T, N, 2) and tether (2,), µm: the shape balances.
    fps : float
        Frame rate, Hz.
    balance_harmonics_hz : float, optional
        The balance on the phase-locked bands 0–2 (computed by the attribution stage).
    balance_midlines_hz : float, optional
        The torque balance on the tracked shapes, averaged over the measured rotation's
        whole beats with its weights (computed once, by the analysis' shape-balance stage).
    s0_um : float, optional
        The column's arclength of C1, C2, φ, µm: ``balance_k2`` (the measured k2, φ moved
        to s = 0 as φ(s0) − (k2 − k1) s0, C1 and C2 at s0; for comparison, not recommended:
        C1 and C2 still come from one s0).
    """
    from flagella.theory import exact_rotation_from_midlines, predict_rotation

    if not wavelength_um:
        return None
    pred: dict = {}
    not_app: dict = {}
    reason = closed_form_applicability(profile, k1_per_um=k1_per_um)
    if reason is None:
        pred.update(predict_rotation(
            c1_per_um=c1_per_um, c2_per_um=c2_per_um, phi_rad=phi_rad,
            wavelength_um=wavelength_um, length_um=length_um, beat_hz=beat_hz,
            c0_per_um=c0_per_um, drag=drag))
        pred["balance_median"] = pred["balance"]
        if spectrogram is not None and c0_windows_per_um is not None:
            pred["balance"] = balance_from_windows(
                spectrogram, c0_windows_per_um, wavelength_um=wavelength_um,
                length_um=length_um, drag=drag,
                head_offset=_head_offset(points_um, tether_um))
    else:
        for key in _CLOSED:
            pred[key] = None
            not_app[key] = reason
    lam2 = getattr(profile, "wavelength2_um", None)
    if lam2 is not None and s0_um is not None:
        k2 = 2 * np.pi / lam2
        pred["balance_k2"] = predict_rotation(
            c1_per_um=c1_per_um, c2_per_um=c2_per_um,
            phi_rad=float(np.angle(np.exp(1j * (phi_rad - (k2 - k1_per_um) * s0_um)))),
            wavelength_um=wavelength_um, length_um=length_um, beat_hz=beat_hz,
            c0_per_um=c0_per_um, drag=drag, wavelength2_um=lam2)["balance"]
    pred["balance_harmonics"] = balance_harmonics_hz
    if balance_harmonics_hz is None:
        not_app["balance_harmonics"] = "fewer than three whole beats, or no beat phase"
    if points_um is not None and tether_um is not None:
        pred["exact_midlines"] = exact_rotation_from_midlines(
            points_um, fps=fps, beat_hz=beat_hz, tether_um=tether_um, drag=drag)
        pred["balance_midlines"] = balance_midlines_hz
    pred = {k: (float(v) if v is not None and np.isfinite(v) else None) for k, v in pred.items()}
    from flagella.analysis.caveats import balance_spread_warning

    rec, note = recommended_prediction(pred, profile)
    return Predictions(rotation_hz=pred, recommended=rec, not_applicable=not_app,
                       warnings=[n for n in (note, balance_spread_warning(pred)) if n])


def recommended_prediction(pred: dict, profile=None) -> tuple[dict, str | None]:
    """Which predicted rotation to trust, and a warning when the harmonic model fails.

    The torque balance on the tracked midlines (``balance_midlines``) assumes no model of
    the waveform, so it is recommended whenever the recording has positions; otherwise the
    balance of the two-harmonic model rebuilt from the phase-locked bands
    (``balance_harmonics``), whose inputs do not depend on a choice of s0. When both exist
    and differ by more than ``BALANCE_DISAGREEMENT`` (relative), the waveform is not two
    harmonics and a slow part: a warning says so.

    Returns
    -------
    recommended : dict
        ``estimate`` (key of ``pred``), ``rotation_hz``, ``why``.
    warning : str or None
    """
    bm, b = pred.get("balance_midlines"), pred.get("balance_harmonics")
    if bm is not None:
        rec = {"estimate": "balance_midlines", "rotation_hz": bm,
               "why": "instantaneous torque balance of resistive-force theory on the tracked "
                      "shapes: no model of the waveform"}
    else:
        rec = {"estimate": "balance_harmonics", "rotation_hz": b,
               "why": "instantaneous torque balance on the shapes rebuilt from the measured "
                      "slow part, first and second harmonic (bands locked to the beat "
                      "phase, each with its own wavelength); no positions for the shapes"}
    if bm is None or b is None:
        return rec, None
    scale = max(abs(b), abs(bm))
    if scale == 0 or abs(b - bm) <= BALANCE_DISAGREEMENT * scale:
        return rec, None
    c1 = ""
    if profile is not None and np.isfinite(profile.c1_per_um).any():
        c1 = (f"; C1 ranges from {np.nanmin(profile.c1_per_um):.3g} to "
              f"{np.nanmax(profile.c1_per_um):.3g} 1/µm along s")
    return rec, (f"the rotation predicted from the slow part and the first two harmonics "
                 f"({b:.3g} Hz) and from the tracked shapes ({bm:.3g} Hz) differ by more "
                 f"than {100 * BALANCE_DISAGREEMENT:.0f} %: higher harmonics or a part of the "
                 f"beat not locked to its phase turn the cell{c1}; the balance on the tracked "
                 "shapes is the one to trust")
