"""Independent estimates of the two shared 3D free swimmers' headline numbers, numpy only
(no flagella code, other methods), beside what ``flagella.analyze`` reports.

Methods (each different from the library's):

* own parser of the SpermQ-MF tables (decimal commas, Latin-1, empty cells); the head is
  the first column, frames whose first point jumps > 8 µm from the median track of its
  neighbours are left out (no re-registration), their positions interpolated in time;
* **beat frequency in the rolling frame and the rolling rate** from the x-y projection's
  spectrum alone: the tangent angle of the chord 15→25 µm relative to the chord 0→5 µm,
  whose spectrum has lines at f + f_roll and |f − f_roll| for a rolling cell (the issue's
  trap, used here as the measurement): f = mean of the two lines, |f_roll| = half their
  distance; a single line (no rolling) gives f;
* **rolling sign** from the bend direction: the 3D displacement of the 25-µm point from the
  line through the 12- and 18-µm points, its angle about the swimming direction as a
  director (unwrapped in 2θ), slope over the recording;
* **VCL, VSL, VAP**: VCL and VSL from the head track; VAP along a centred moving average
  of round(fps/f) frames (a boxcar in frames);
* **path curvature**: a least-squares circle (Kåsa) through the moving-average path, signed
  by the turning direction;
* **√(C1² + C2² + 2C0²)** against √(2⟨κ²⟩) of the 3D turning of 2-µm chords at s0 (no
  plane, no rolling; noise adds to it);
* **C1 and C2 in the beat plane**: each frame's plane from the cross product of two chords
  (14→26 and 20→34 µm) instead of principal components, the trusted points projected on
  it, the tangent angle's derivative along s at s0 (central differences of points 2 µm
  apart), amplitudes at f and 2f as √2 × the r.m.s. of the curvature band-passed to
  0.7–1.3 f and 1.4–2.6 f over the whole recording (no windows, no noise correction).

Run: python scripts/independent_free_swimming_checks.py
"""
# ruff: noqa: E702
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

DATA = Path(os.environ.get("FLAGELLA_DATA")
     or Path(__file__).resolve().parents[1] / ".." / "shared" / "data") / "free_swimming_3d"
CELLS = {"human": "human_SpermQ-MF_0.5s", "sea urchin": "sea_urchin_SpermQ-MF_first_second"}
FPS = 500.0


def load(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """(s (N,), xyz (T, N, 3)) from the three tables, NaN for empty cells."""
    out = []
    for ax in "XYZ":
        f = next(folder.glob(f"*_coord{ax}.txt"))
        lines = f.read_bytes().decode("latin-1").replace("\r", "").split("\n")
        s = np.array([float(v.replace(",", ".")) for v in lines[1].split("\t")[1:] if v])
        rows = [ln.split("\t") for ln in lines[2:] if ln.split("\t")[0].strip().isdigit()]
        a = np.full((len(rows), len(s)), np.nan)
        for t, r in enumerate(rows):
            for j, v in enumerate(r[1:len(s) + 1]):
                if v.strip():
                    a[t, j] = float(v.replace(",", "."))
        out.append(a)
    return s, np.stack(out, axis=-1)


def fill_time(a: np.ndarray) -> np.ndarray:
    """Linear interpolation of NaN along axis 0, column by column."""
    a = a.copy(); t = np.arange(len(a)); flat = a.reshape(len(a), -1)
    for j in range(flat.shape[1]):
        ok = np.isfinite(flat[:, j])
        if ok.sum() >= 2:
            flat[:, j] = np.interp(t, t[ok], flat[ok, j])
    return flat.reshape(a.shape)


def clean_head(xyz: np.ndarray) -> np.ndarray:
    """Frames whose first point jumps off the neighbours' median track are left out."""
    head = xyz[:, 0, :2]; t = np.arange(len(head))
    med = np.array([np.nanmedian(head[max(0, i - 4):i + 5], axis=0) for i in t])
    bad = np.linalg.norm(head - med, axis=1) > 8.0
    x = xyz.copy(); x[bad] = np.nan
    return x


def at(xyz: np.ndarray, s: np.ndarray, s0: float) -> np.ndarray:
    return xyz[:, int(np.argmin(np.abs(s - s0)))]


def spectral_lines(xyz, s):
    """The two strongest lines (Hz) of the x-y bend angle's spectrum (5–80 Hz)."""
    def ang(a, b):
        d = at(xyz, s, b)[:, :2] - at(xyz, s, a)[:, :2]; return np.arctan2(d[:, 1], d[:, 0])
    sig = np.unwrap(ang(15, 25) - ang(0, 5)); sig = sig - sig.mean()
    n = 16 * len(sig)
    p = np.abs(np.fft.rfft(sig * np.hanning(len(sig)), n)) ** 2
    f = np.fft.rfftfreq(n, 1 / FPS); m = (f > 5) & (f < 80)
    f, p = f[m], p[m]
    peaks = [i for i in range(1, len(p) - 1) if p[i] >= p[i - 1] and p[i] >= p[i + 1]]
    peaks = sorted(peaks, key=lambda i: -p[i])
    first = peaks[0]; second = next((i for i in peaks[1:] if abs(f[i] - f[first]) > 4), None)
    lines = [f[first]] + ([f[second]] if second is not None and p[second] > 0.3 * p[first]
                          else [])
    return sorted(lines), p


def rolling_sign(xyz, s):
    """Slope (Hz) of the bend direction's angle about the swimming direction."""
    p25, p12, p18 = at(xyz, s, 25), at(xyz, s, 12), at(xyz, s, 18)
    ax = p18 - p12; ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    d = p25 - p12; d = d - (d * ax).sum(1, keepdims=True) * ax
    fwd = -ax
    up = np.array([0, 0, 1.0]) - fwd[:, 2:3] * fwd; up /= np.linalg.norm(up, axis=1, keepdims=True)
    side = np.cross(fwd, up)
    th = np.arctan2((d * side).sum(1), (d * up).sum(1))
    th2 = np.unwrap(2 * th) / 2
    return np.polyfit(np.arange(len(th2)) / FPS, th2, 1)[0] / (2 * np.pi)


def casa_and_path(xyz, f_beat):
    head = xyz[:, 0, :2]
    n = int(round(FPS / f_beat)); k = np.ones(n) / n
    avg = np.stack([np.convolve(head[:, i], k, mode="valid") for i in range(2)], 1)
    h = head[n // 2: n // 2 + len(avg)]
    dur = (len(h) - 1) / FPS
    vcl = np.linalg.norm(np.diff(h, axis=0), axis=1).sum() / dur
    vap = np.linalg.norm(np.diff(avg, axis=0), axis=1).sum() / dur
    vsl = np.linalg.norm(h[-1] - h[0]) / dur
    a = np.column_stack([2 * avg, np.ones(len(avg))]); b = (avg ** 2).sum(1)
    cx, cy, c = np.linalg.lstsq(a, b, rcond=None)[0]
    r = np.sqrt(c + cx * cx + cy * cy)
    step = np.diff(avg[::n], axis=0)  # the sense of turning: the heading's net change
    sign = np.sign(np.unwrap(np.arctan2(step[:, 1], step[:, 0]))[-1]
                   - np.arctan2(step[0, 1], step[0, 0]))
    return {"vcl": vcl, "vap": vap, "vsl": vsl, "path_curvature": sign / r}


def harmonics(xyz, s, f_beat, s0, *, projection=False):
    """C1, C2 at s0 in each frame's plane (two-chord normal, chords where the depth is
    trusted on both cells: 14→26 and 20→34 µm), or in the x-y projection (a cell that does
    not roll and beats nearly in the x-y plane: the sea urchin, tilted ~10°, so the
    projection shortens its bends by < 2 %), one periodogram with the noise's power (from
    the gap between the harmonics) taken out."""
    if projection:
        xyz = np.concatenate([xyz[..., :2], np.zeros_like(xyz[..., :1])], axis=-1)
    n = np.cross(at(xyz, s, 26) - at(xyz, s, 14), at(xyz, s, 34) - at(xyz, s, 20))
    if projection:
        n = np.broadcast_to(np.array([0.0, 0.0, 1.0]), n.shape).copy()
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for i in range(1, len(n)):  # one side of the plane throughout
        if n[i] @ n[i - 1] < 0:
            n[i] = -n[i]
    e1 = at(xyz, s, 34) - at(xyz, s, 14); e1 = e1 - (e1 * n).sum(1, keepdims=True) * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(n, e1)
    def uv(q): return np.stack([(q * e1).sum(1), (q * e2).sum(1)], 1)
    a, b, c = uv(at(xyz, s, s0 - 2)), uv(at(xyz, s, s0)), uv(at(xyz, s, s0 + 2))
    t1, t2 = b - a, c - b
    dpsi = np.arctan2(t1[:, 0] * t2[:, 1] - t1[:, 1] * t2[:, 0], (t1 * t2).sum(1))
    curv = dpsi / 2.0  # rad per µm
    curv = curv - curv.mean()
    spec = np.fft.rfft(curv); f = np.fft.rfftfreq(len(curv), 1 / FPS)

    power = np.abs(spec) ** 2
    # the noise's power per frequency bin, from the gap between the harmonics (1.35–1.65 f)
    gap = (f > 1.35 * f_beat) & (f < 1.65 * f_beat)
    noise = float(np.median(power[gap])) if gap.any() else 0.0

    def amp(f0):  # √2 × the r.m.s. of the band 0.7–1.3 f0, the noise's power taken out
        sel = (f > 0.7 * f0) & (f < 1.3 * f0)
        p_band = max(float(power[sel].sum() - noise * sel.sum()), 0.0)
        # Parseval for rfft: mean square = 2 Σ|X|²/n² (no DC or Nyquist in the band)
        return float(np.sqrt(2 * 2 * p_band / len(curv) ** 2))
    return amp(f_beat), amp(2 * f_beat)


def curvature_3d_rms(xyz, s, s0):
    """√(2⟨κ²⟩) at s0 of the 3D turning angle of chords 2 µm long: no plane at all (so no
    rolling to undo); ≈ √(C1² + C2² + 2C0²) plus noise, an upper bound of C1."""
    a, b, c = at(xyz, s, s0 - 2), at(xyz, s, s0), at(xyz, s, s0 + 2)
    t1, t2 = b - a, c - b
    ang = np.arccos(np.clip((t1 * t2).sum(1) / np.linalg.norm(t1, axis=1)
                            / np.linalg.norm(t2, axis=1), -1, 1))
    return float(np.sqrt(2 * np.mean((ang / 2.0) ** 2)))


def estimates(name: str, s0: float) -> dict:
    s, xyz = load(DATA / CELLS[name])
    x = fill_time(clean_head(xyz))
    lines, _ = spectral_lines(x, s)
    f = float(np.mean(lines)); roll = (lines[-1] - lines[0]) / 2 if len(lines) > 1 else 0.0
    sign = rolling_sign(x, s)
    out = {"beat_hz": f, "lines_hz": lines, "rolling_hz": float(np.copysign(roll, sign)),
           "rolling_bend_direction_hz": float(sign)}
    out.update(casa_and_path(x, f))
    # a cell that rolls has no fixed plane: its own two-chord plane; one that does not:
    # the x-y projection (the two-chord plane of a nearly straight stretch flips)
    out["c1"], out["c2"] = harmonics(x, s, f, s0, projection=abs(out["rolling_hz"]) < 1.0)
    out["kappa_rms"] = curvature_3d_rms(x, s, s0)
    return out


def main() -> None:
    import flagella

    for name, folder in CELLS.items():
        a = flagella.analyze(DATA / folder, fps=FPS, window_frames=100, hop_frames=20)
        sm, fs, td = a.summary, a.free_swimming, a.three_d
        s0 = a.result.reference_s0_um
        e = estimates(name, s0)
        rows = [("beat frequency (rolling frame) Hz", sm["beat_frequency_hz"], e["beat_hz"]),
                ("VCL µm/s", fs["vcl_um_per_s"], e["vcl"]),
                ("VAP µm/s", fs["vap_um_per_s"], e["vap"]),
                ("VSL µm/s", fs["vsl_um_per_s"], e["vsl"]),
                ("path curvature 1/µm", fs["path_curvature_per_um"], e["path_curvature"]),
                ("rolling Hz", td["rolling_hz"], e["rolling_hz"]),
                (f"C1 at {s0:g} µm 1/µm", sm["first_harmonic_amplitude_per_um"], e["c1"]),
                (f"C2 at {s0:g} µm 1/µm", sm["second_harmonic"]["amplitude_per_um"], e["c2"]),
                ("√(C1²+C2²+2C0²) against √(2<κ²>) 3D",
                 float(np.sqrt(sm["first_harmonic_amplitude_per_um"] ** 2
                               + sm["second_harmonic"]["amplitude_per_um"] ** 2
                               + 2 * sm["c0_per_um"] ** 2)), e["kappa_rms"])]
        print(f"\n{name} ({folder}); x-y spectral lines {np.round(e['lines_hz'], 2)} Hz, "
              f"bend-direction rolling {e['rolling_bend_direction_hz']:+.2f} Hz")
        print(f"{'quantity':38s} {'flagella':>12s} {'independent':>12s}")
        for q, v, w in rows:
            print(f"{q:38s} {v if v is None else f'{v:12.4g}':>12} {w:12.4g}")


if __name__ == "__main__":
    main()
