"""The truths of issue 22 and how well `flagella.analyze` recovers them (the table in
docs/free_swimming.md). Run: python scripts/free_swimming_truths.py"""

from __future__ import annotations

import numpy as np

import flagella
from flagella.analysis.pipeline import analyze as in_plane
from flagella.io.recording import Recording
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer


def _row(name, truth, got):
    err = (got - truth) / abs(truth) if truth else got - truth
    kind = "rel" if truth else "abs"
    print(f"| {name} | {truth:.5g} | {got:.5g} | {err:+.2%} |" if kind == "rel"
          else f"| {name} | {truth:.5g} | {got:.5g} | {err:+.3g} (abs) |")


def main() -> None:
    print("| truth | value | recovered | error |\n|---|---|---|---|")
    cell = FreeSwimmer(rolling_hz=9.5, tilt_deg=20.0, path_radius_um=150.0, wobble_um=1.0)
    syn = free_swimmer(cell, duration_s=2.0, noise_um=0.02, noise_z_um=0.06,
                       tip_missing_max_points=4, seed=11)
    a = flagella.analyze(syn.recording)
    b, s, fs, td = cell.beat, a.summary, a.free_swimming, a.three_d
    print("| *rolling planar beat, 19.3 Hz, rolling 9.5 Hz, tilt 20°, circular path R = 150 "
          "µm, wobble 1 µm, noise 0.02/0.06 µm (x-y/z), up to 4 distal points missing* ||||")
    _row("beat frequency in the rolling frame (Hz)", b.beat_hz, s["beat_frequency_hz"])
    _row("rolling (Hz)", 9.5, td["rolling_hz"])
    _row("C1 in the beat plane (1/µm)", b.c1_per_um, s["first_harmonic_amplitude_per_um"])
    _row("C2 in the beat plane (1/µm)", b.c2_per_um, s["second_harmonic"]["amplitude_per_um"])
    _row("φ (rad)", b.phi_rad, s["second_harmonic"]["phase_rad"])
    _row("wavelength (µm)", b.wavelength_um, s["wavelength_um"])
    _row("path curvature (1/µm)", 1 / 150.0, fs["path_curvature_per_um"])
    _row("VAP (µm/s)", cell.speed_um_per_s, fs["vap_um_per_s"])
    _row("ALH (µm)", 2.0, fs["alh_um"])
    _row("BCF (Hz, 2 crossings per beat)", 2 * b.beat_hz, fs["bcf_hz"])
    xy = in_plane(Recording(fps=500, midlines_um=syn.recording.midlines_um),
                  predictions=False)
    f, p = xy.spectra["freq_hz"], xy.spectra["psd"][:, -1]
    top = sorted(f[np.argsort(p)[::-1][:2]])
    print(f"| x-y projection of the same cell: strongest curvature lines | f ± f_roll = 9.8, "
          f"28.8 | {top[0]:.1f}, {top[1]:.1f} | |")
    for tilt in (30.0, 50.0, 70.0):
        c = FreeSwimmer(tilt_deg=tilt)
        sy = free_swimmer(c, duration_s=1.5)
        aa = flagella.analyze(sy.recording)
        xy = in_plane(Recording(fps=500, midlines_um=sy.recording.midlines_um),
                      predictions=False).summary
        print(f"| *planar beat tilted {tilt:g}° (no rolling)* ||||")
        _row("  tilt (°)", tilt, aa.three_d["beat_plane_tilt_deg"])
        _row("  C1 in the beat plane", c.beat.c1_per_um, aa.first_harmonic_amplitude_per_um)
        _row("  C2 in the beat plane", c.beat.c2_per_um, aa.second_harmonic_amplitude_per_um)
        _row("  C1 seen from above (x-y)", c.beat.c1_per_um,
             xy["first_harmonic_amplitude_per_um"])
        _row("  C2 seen from above (x-y)", c.beat.c2_per_um,
             xy["second_harmonic"]["amplitude_per_um"])
    c = FreeSwimmer(out_of_plane_um=3.0)
    sy = free_swimmer(c, duration_s=1.0)
    aa = flagella.analyze(sy.recording)
    print("| *non-planar beat: out-of-plane wave 3 µm at the tip* ||||")
    _row("  out-of-plane r.m.s. (µm; vs the body plane)",
         float(np.sqrt(np.mean(sy.body_um[..., 2] ** 2))), aa.three_d["out_of_plane_rms_um"])
    _row("  C1 in the beat plane", c.beat.c1_per_um, aa.first_harmonic_amplitude_per_um)
    c = FreeSwimmer(path_radius_um=30.0, climb_um_per_s=30.0, speed_um_per_s=60.0)
    sy = free_swimmer(c, duration_s=2.0, seed=22)
    f2 = flagella.analyze(sy.recording).free_swimming
    print("| *helical path R = 30 µm, climbing 30 µm/s at 60 µm/s* ||||")
    _row("  3D path curvature (1/µm)", sy.truth["path_curvature_3d_per_um"],
         f2["path_curvature_3d_median_per_um"])
    _row("  path torsion (1/µm)", sy.truth["path_torsion_per_um"],
         f2["path_torsion_median_per_um"])


if __name__ == "__main__":
    main()
