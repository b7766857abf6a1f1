"""``flagella.predict_rotation``: the rotation a two-harmonic beat drives (``flagella theory``)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["RotationPrediction", "predict_rotation", "RECOMMENDED"]

#: The estimates recommended: {quantity: table key}.
RECOMMENDED = {"rotation": "rotation_hz_balance", "torque": "torque_exact_nN_um"}


@dataclass(frozen=True)
class RotationPrediction:
    """Torques and rotation velocities of one head-clamped beat (``flagella theory``), or
    the rotation predictions of an analysis.

    Attributes
    ----------
    table : dict
        Every estimate (torques nN·µm, rotation velocities Hz, counter-clockwise positive)
        and the inputs, keys as ``flagella theory --json`` prints them (with ``recommended``);
        from an analysis, ``rotation_hz_<estimate>`` for each of its
        ``predicted_rotation_hz`` (null where it does not apply).
    not_applicable : dict
        Estimates that do not apply to the analysed beat, with the reason (from an
        analysis; empty for a prescribed beat).
    """

    table: dict
    not_applicable: dict = field(default_factory=dict)

    @property
    def recommended(self) -> dict:
        """{quantity: table key} of the recommended estimates (``why`` when known)."""
        return dict(self.table.get("recommended", RECOMMENDED))

    @property
    def rotation_hz(self) -> float:
        """The recommended Ω, Hz: for a prescribed beat the instantaneous torque balance on
        its shape; for an analysis, the analysis' own recommendation
        (``predicted_rotation_recommended``: the balance on the tracked shapes when it has
        positions)."""
        return float(self.table[self.recommended["rotation"]])

    @property
    def torque_nN_um(self) -> float | None:  # noqa: N802 - unit in the name
        """The recommended torque: the exact resistive-force torque, nN·µm (period mean);
        None for the predictions of an analysis (no torque is predicted there)."""
        key = self.recommended.get("torque")
        return None if key is None else float(self.table[key])

    def to_dict(self) -> dict:
        """The JSON object ``flagella theory --json`` prints."""
        return dict(self.table)

    def to_dataframe(self):
        """One row per estimate: ``key``, ``value``, ``unit``, ``recommended`` (bool)."""
        import pandas as pd

        rec = set(self.recommended.values())
        return pd.DataFrame([{"key": k, "value": v, "unit": unit_of(k), "recommended": k in rec,
                              "not_applicable": self.not_applicable.get(k)}
                             for k, v in self.table.items() if k != "recommended"])

    def to_dataset(self):
        """The estimates as scalar variables of an :class:`xarray.Dataset` (``units`` attrs)."""
        import xarray as xr

        return xr.Dataset({k: ((), float(v), {"units": unit_of(k)})
                           for k, v in self.table.items() if k != "recommended"},
                          attrs={f"recommended_{q}": k for q, k in RECOMMENDED.items()})

    def save(self, out_dir: str | os.PathLike) -> Path:
        """Write ``out_dir/theory.json``: the same bytes as
        ``flagella theory ... --output out_dir/theory.json``."""
        from flagella.io.atomic import write_json

        return write_json(Path(out_dir) / "theory.json", self.table)


_UNITS = (("_nN_um", "nN·µm"), ("_hz", "Hz"), ("_fNs_per_um2", "fN·s/µm²"),
          ("_nNs_per_um2", "nN·s/µm²"), ("_per_um", "1/µm"), ("_um", "µm"), ("_rad", "rad"))


def unit_of(key: str) -> str:
    """The unit a table key names (``rotation_hz_exact`` → Hz); empty when dimensionless."""
    for token, unit in _UNITS:
        if token in key:
            return unit
    return ""


def predict_rotation(analysis=None, *, c1_per_um: float | None = None,
                     c2_per_um: float | None = None, phi_rad: float | None = None,
                     wavelength_um: float | None = None, length_um: float | None = None,
                     beat_hz: float | None = None, c0_per_um: float = 0.0,
                     drag_ratio: float | None = None,
                     xi_par_fNs_per_um2: float | None = None,  # noqa: N803
                     ) -> RotationPrediction:
    """Torque and rotation velocity of C = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ).

    Parameters
    ----------
    analysis : Analysis, optional
        Alone: the analysis' own rotation predictions (``predicted_rotation_hz``), its
        recommended estimate as ``rotation_hz`` (the balance on the tracked shapes when it
        has positions), and why the others do not apply (``not_applicable``): one answer
        whichever way it is asked. With keywords: the two-harmonic beat of the analysis —
        C1, C2, φ (reference arclength), λ, the median tracked length L, the beat rate
        (``beat_frequency_hz``), C0 (mean over the analysed flagellum) and the drag — the
        keywords overriding them (what if C2 were twice as large?).
    c1_per_um, c2_per_um : float
        Harmonic amplitudes, 1/µm.
    phi_rad : float
        Second-harmonic phase φ, rad.
    wavelength_um, length_um : float
        Wavelength λ and flagellar length L, µm.
    beat_hz : float
        Fundamental beat frequency, Hz.
    c0_per_um : float
        Mean curvature, 1/µm.
    drag_ratio : float, optional
        ξ⊥/ξ∥ (default 1.81, or the analysis').
    xi_par_fNs_per_um2 : float, optional
        Tangential drag ξ∥, fN·s/µm² (default 0.69, or the analysis').

    Returns
    -------
    RotationPrediction
        ``rotation_hz`` (recommended: the instantaneous torque balance), ``torque_nN_um``,
        and every closed form as printed and corrected in ``table``.
    """
    from flagella.errors import ParameterError

    overrides = (c1_per_um, c2_per_um, phi_rad, wavelength_um, length_um, beat_hz,
                 drag_ratio, xi_par_fNs_per_um2)
    if analysis is not None and all(v is None for v in overrides) and c0_per_um == 0.0:
        return _of_analysis(analysis)
    from flagella.theory.drag import Drag
    from flagella.theory.predict import theory_table

    given = {"c1_per_um": c1_per_um, "c2_per_um": c2_per_um, "phi_rad": phi_rad,
             "wavelength_um": wavelength_um, "length_um": length_um, "beat_hz": beat_hz}
    if analysis is not None:
        s = analysis.summary
        from_analysis = {"c1_per_um": s["first_harmonic_amplitude_per_um"],
                         "c2_per_um": s["second_harmonic"]["amplitude_per_um"],
                         "phi_rad": s["second_harmonic"]["phase_rad"],
                         "wavelength_um": s["wavelength_um"],
                         "length_um": s["flagellum_length_um"],
                         # the beat rate (mean rate of the beat phase), as the analysis'
                         # own predictions; the spectral peak when no beat phase was found
                         "beat_hz": s.get("beat_frequency_hz") or s["fundamental_hz"]}
        given = {k: (from_analysis[k] if v is None else v) for k, v in given.items()}
        c0_per_um = s["mean_curvature_flagellum_per_um"] if c0_per_um == 0.0 else c0_per_um
        p = analysis.result.params
        drag_ratio = p.drag_ratio if drag_ratio is None else drag_ratio
        if xi_par_fNs_per_um2 is None:
            xi_par_fNs_per_um2 = p.xi_par * 1e6
    missing = [k for k, v in given.items() if v is None]
    if missing:
        raise ParameterError(f"predict_rotation: give {', '.join(missing)} (or an analysis)")
    drag = Drag.from_fN(0.69 if xi_par_fNs_per_um2 is None else xi_par_fNs_per_um2,
                        1.81 if drag_ratio is None else drag_ratio)
    raw = theory_table(c0_per_um=c0_per_um, drag=drag, **given)
    table = {}
    for key, value in raw.items():
        if key == "xi_par_nNs_per_um2":
            table["xi_par_fNs_per_um2"] = value * 1e6
        table[key] = value
    table["recommended"] = dict(RECOMMENDED)
    return RotationPrediction(table)


def _of_analysis(analysis) -> RotationPrediction:
    """The rotation predictions of an analysis, its recommendation first."""
    from flagella.errors import ParameterError

    s = analysis.summary
    pred = s.get("predicted_rotation_hz")
    rec = s.get("predicted_rotation_recommended") or {}
    if not pred or rec.get("estimate") is None:
        raise ParameterError(
            f"{s.get('source', 'the analysis')}: no rotation predictions (the analysis ran "
            "without its theory stage, or the beat has no wavelength); give the beat "
            "(c1_per_um, c2_per_um, phi_rad, wavelength_um, length_um, beat_hz) instead")
    table = {f"rotation_hz_{k}": v for k, v in pred.items()}
    table["recommended"] = {"rotation": f"rotation_hz_{rec['estimate']}",
                            "why": rec.get("why", "")}
    reasons = {f"rotation_hz_{k}": v
               for k, v in (s.get("predicted_rotation_not_applicable") or {}).items()}
    return RotationPrediction(table, not_applicable=reasons)
