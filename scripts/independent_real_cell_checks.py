# ruff: noqa: E702
"""Independent checks of the headline numbers on the shared real cell, with numpy/scipy only
(no flagella code): beat rate from zero up-crossings and the Hilbert phase of chord angles,
mean rotation over whole beats from the junction angle, and an RFT torque balance (no head,
ratio 1.81) written from scratch. Run: python scripts/independent_real_cell_checks.py
"""
import os
from pathlib import Path

import numpy as np
from scipy.signal import butter, filtfilt, hilbert

p = (Path(os.environ.get("FLAGELLA_DATA")
     or Path(__file__).resolve().parents[1] / ".." / "shared" / "data") / "human_tethered"
     / "Skeletonexpnt002Cell1_first_half" / "trajectory.xyz")
lines = open(p).read().split("\n")
frames = []; i = 0
while i < len(lines) and lines[i].strip():
    n = int(lines[i]); rows = lines[i + 2:i + 2 + n]
    frames.append([[float(v) for v in r.split()[1:3]] for r in rows]); i += 2 + n
X = np.array(frames)[:, :32]            # (T, 32, 2), first 32 always tracked
fps = 500.0; T = len(X); t = np.arange(T) / fps
# rotation: angle of the junction point about the tether (origin)
ang = np.unwrap(np.arctan2(X[:, 0, 1], X[:, 0, 0]))
print("frames", T, "rotation end-to-end Hz", (ang[-1] - ang[0]) / (2 * np.pi * t[-1]),
      "lsq slope Hz", np.polyfit(t, ang, 1)[0] / (2 * np.pi))
# beat: tangent angle of chord p20-p25 relative to the chord p0-p3 (head axis proxy)
def chord(a, b): d = X[:, b] - X[:, a]; return np.arctan2(d[:, 1], d[:, 0])
for a, b in [(10, 14), (20, 24), (26, 30)]:
    sig = np.unwrap(chord(a, b) - chord(0, 3))
    bb, aa = butter(3, [8 / (fps / 2), 30 / (fps / 2)], btype="band")
    y = filtfilt(bb, aa, sig - sig.mean())
    up = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    tu = t[up] - y[up] / (y[up + 1] - y[up]) / fps
    ph = np.unwrap(np.angle(hilbert(y)))
    print(f"chord {a}-{b}: zero-up rate {(len(tu)-1)/(tu[-1]-tu[0]):.3f} Hz; hilbert rate "
          f"{abs(ph[-50]-ph[50])/(2*np.pi*(t[-50]-t[50])):.3f} Hz; first/last-half rates",
          f"{len(tu[tu<t[-1]/2])/(t[-1]/2):.2f}", f"{len(tu[tu>=t[-1]/2])/(t[-1]/2):.2f}")
spec = np.abs(np.fft.rfft((chord(20,24)-chord(0,3)) * np.hanning(T)))**2
f = np.fft.rfftfreq(T, 1/fps); m = (f > 5) & (f < 40)
print("spectral peak Hz", f[m][np.argmax(spec[m])])

# --- independent RFT torque balance on the raw shapes (flagellum only, no head, ratio 1.81) ---
def balance(X, ratio=1.81, head_drag=0.0):
    angB = np.unwrap(np.arctan2(X[:, 0, 1], X[:, 0, 0]))
    c, s = np.cos(-angB), np.sin(-angB)
    B = np.stack([c[:, None] * X[..., 0] - s[:, None] * X[..., 1],
                  s[:, None] * X[..., 0] + c[:, None] * X[..., 1]], -1)    # body frame
    Ub = np.gradient(B, 1 / fps, axis=0)                                     # deformation velocity
    tan = np.gradient(B, axis=1); ds = np.linalg.norm(tan, axis=-1); tt = tan / ds[..., None]
    xpar = 1.0; xperp = ratio
    def force(U):
        up = (U * tt).sum(-1)[..., None] * tt
        return -(xpar * up + xperp * (U - up)) * ds[..., None]
    def torque(F): return (B[..., 0] * F[..., 1] - B[..., 1] * F[..., 0]).sum(1)
    Urot = np.stack([-B[..., 1], B[..., 0]], -1)                             # ẑ × r per unit Ω
    tau_def = torque(force(Ub)); tau_rot = torque(force(Urot))
    r0 = np.linalg.norm(B[:, 0], axis=-1)
    tau_rot = tau_rot - head_drag * r0**2
    return -tau_def / tau_rot   # Ω(t) rad/s
Om = balance(X)
print("balance on raw shapes (no head), mean of Ω(t):", Om.mean() / (2 * np.pi), "Hz;",
      "torque-weighted: see project")

# whole-beat rotation: mean angle over the first and the last beat (19.2 Hz)
P = int(round(fps / 19.2))
a0, a1 = ang[:P].mean(), ang[-P:].mean()
print("whole-beat (first/last beat means) Hz", (a1 - a0) / (2 * np.pi * (T - P) / fps))
for k in (1, 2, 3):
    print(f"  {k}-beat means Hz", (ang[-k*P:].mean() - ang[:k*P].mean()) / (2*np.pi*(T-k*P)/fps))

# balance (no head) averaged over whole beats between the first and last up-crossing
sig = np.unwrap(chord(20, 24) - chord(0, 3))
bb, aa = butter(3, [8 / (fps / 2), 30 / (fps / 2)], btype="band")
y = filtfilt(bb, aa, sig - sig.mean())
up = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
i0, i1 = up[0], up[-1]
print("balance (no head) over whole beats", Om[i0:i1].mean() / (2 * np.pi), "Hz over",
      len(up) - 1, "beats; all frames", Om.mean() / (2 * np.pi))

# the mean shape: mean tangent angle against the head axis (tether → first point) along the
# arclength from the first point, resampled at 0.9 µm; its slope is the mean curvature C0(s)
# (flagella's fit targets C0 at 9.9, 13.5, 17.1, 20.7, 24.3, 27.9 µm)
ds = 0.9; S = np.arange(0, 30, ds); prof = []
for r in np.array(frames):
    d = np.diff(r, axis=0); s = np.concatenate([[0], np.cumsum(np.hypot(*d.T))])
    if s[-1] < S[-1]:
        continue
    x, y2 = np.interp(S, s, r[:, 0]), np.interp(S, s, r[:, 1])
    prof.append(np.unwrap(np.arctan2(np.diff(y2), np.diff(x))) - np.arctan2(y2[0], x[0]))
c0 = np.gradient(np.mean(prof, axis=0), ds); Sm = S[:-1] + ds / 2
print("mean curvature C0(s), 1/µm (±1.8 µm):", {s0: round(float(c0[abs(Sm - s0) <= 1.8].mean()), 4)
                                               for s0 in (9.9, 13.5, 17.1, 20.7, 24.3, 27.9)})

# --- steering over time (issue 25): rotation per window of 3 beats, beats from the zero
# up-crossings of the band-passed chord angle (not flagella's beat phase), each window's Ω
# the difference of the mean angle over its last and its first beat over the time between
# their centres; the flagellum-mean curvature per window from the mean tangent-angle slope
tu = t[up] - y[up] / (y[up + 1] - y[up]) / fps  # fractional up-crossing times
beats = list(zip(tu[:-1], tu[1:], strict=True))
def beat_mean(a, b):
    m = (t >= a) & (t < b); return ang[m].mean(), t[m].mean()
win = []
for j in range(0, len(beats) - 3, 3):
    (a0, c0_) , (a1, c1_) = beat_mean(*beats[j]), beat_mean(*beats[j + 3])
    win.append(((c0_ + c1_) / 2, (a1 - a0) / (2 * np.pi * (c1_ - c0_))))
print("steering windows (3 beats): t, Ω (Hz):",
      [(round(float(a), 2), round(float(b), 3)) for a, b in win])
print("  s.d. of Ω over the windows (Hz):", round(float(np.std([b for _, b in win])), 4))
