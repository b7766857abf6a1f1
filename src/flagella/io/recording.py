"""The in-memory form of one recording: tracked midlines (or only a curvature kymograph).

Data conventions (written down once, used everywhere):

* ``midlines_um`` : ndarray, shape (T, N, 2), µm. Frame ``t``, point ``i`` (0 at the head
  end, increasing toward the tip), coordinates (x, y). NaN marks a point not tracked.
* ``curvature_per_um`` : ndarray, shape (T, M), 1/µm, positive for counter-clockwise bends.
* ``head_um`` : ndarray, shape (T, 2), µm, head (or tether) position per frame, optional.
* ``tether_um`` : ndarray, shape (2,), µm, the fixed point the cell rotates about, optional.
* ``fps`` : frames per second (Hz).
* ``z_um`` : ndarray, shape (T, N), µm, optional: the depth of each midline point along the
  optical axis (a 3D recording, e.g. multifocal imaging), NaN where not tracked or not
  trusted. The x-y midlines stay ``midlines_um`` (T, N, 2), so that every 2D analysis reads
  a 3D recording as its x-y projection; :attr:`Recording.positions_3d_um` stacks the two
  into (T, N, 3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.errors import InputError
from flagella.io.validate import COORDINATE_LIMIT_UM, CURVATURE_LIMIT_PER_UM

__all__ = ["Recording"]


@dataclass(frozen=True)
class Recording:
    """One recording, either as midlines or as a curvature kymograph.

    Parameters
    ----------
    fps : float or None
        Frame rate in frames per second (Hz). ``None`` when the source did not carry it.
    midlines_um : ndarray, shape (T, N, 2), µm, optional
        Tracked midlines, head first, NaN for untracked points.
    curvature_per_um : ndarray, shape (T, M), 1/µm, optional
        A curvature kymograph, used when no midlines are available.
    curvature_ds_um : float, optional
        Arclength spacing of ``curvature_per_um`` columns in µm (default 0.9 µm, the paper's).
    head_um : ndarray, shape (T, 2), µm, optional
        Head position per frame.
    tether_um : ndarray, shape (2,), µm, optional
        Tether point (the point the cell rotates about).
    source : str
        Where the data came from (file name), used in messages.
    meta : dict
        Anything else the reader found (pixel size, tracking quality, ...).
    z_um : ndarray, shape (T, N), µm, optional
        Depth of each midline point (the optical axis, z), aligned with ``midlines_um``;
        NaN where not tracked or not trusted. None for a 2D recording.
    """

    fps: float | None
    midlines_um: np.ndarray | None = None
    curvature_per_um: np.ndarray | None = None
    curvature_ds_um: float = 0.9
    head_um: np.ndarray | None = None
    tether_um: np.ndarray | None = None
    source: str = "<array>"
    meta: dict = field(default_factory=dict)
    z_um: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.midlines_um is None and self.curvature_per_um is None:
            raise InputError(f"{self.source}: neither midlines nor a curvature kymograph given")
        if self.midlines_um is not None:
            m = np.asarray(self.midlines_um, dtype=float)
            if m.ndim != 3 or m.shape[2] != 2:
                raise InputError(
                    f"{self.source}: midlines must have shape (frames, points, 2), got {m.shape}"
                )
            big = np.abs(np.nan_to_num(m, nan=0.0, posinf=np.inf, neginf=np.inf))
            if (big > COORDINATE_LIMIT_UM).any():
                t = int(np.argwhere(big > COORDINATE_LIMIT_UM)[0, 0])
                raise InputError(f"{self.source}: coordinate infinite or beyond "
                                 f"±{COORDINATE_LIMIT_UM:g} µm in frame {t}")

            if m.shape[0] > 1:
                d = m - m[:1]
                if np.isfinite(d).any() and np.all((d == 0) | np.isnan(d)):
                    raise InputError(f"{self.source}: the midlines do not change in time "
                                     "(every frame is the same shape): there is no beat")
            object.__setattr__(self, "midlines_um", m)
        if self.curvature_per_um is not None:
            c = np.asarray(self.curvature_per_um, dtype=float)
            if c.ndim != 2:
                raise InputError(
                    f"{self.source}: a curvature kymograph must have shape (frames, points), "
                    f"got {c.shape}"
                )
            if c.shape[1] < 2:
                raise InputError(
                    f"{self.source}: a curvature kymograph needs at least 2 columns (arclength "
                    f"points), got shape {c.shape}: with {c.shape[1]} the beat's phase along "
                    "s (wavenumber, φ) cannot be measured; is it the transpose or one "
                    "point's curvature?")
            if not np.isfinite(c).all():
                t = int(np.argwhere(~np.isfinite(c))[0, 0])
                raise InputError(
                    f"{self.source}: curvature kymograph has NaN or infinite values in frame {t};"
                    " fill or trim them first"
                )
            if (np.abs(c) > CURVATURE_LIMIT_PER_UM).any():
                t = int(np.argwhere(np.abs(c) > CURVATURE_LIMIT_PER_UM)[0, 0])
                raise InputError(
                    f"{self.source}: curvature {c[t][np.abs(c[t]) > CURVATURE_LIMIT_PER_UM][0]:.3g}"
                    f" 1/µm in frame {t} is beyond ±{CURVATURE_LIMIT_PER_UM:g} 1/µm (a bend "
                    "radius below 10 nm): not a curvature in 1/µm (wrong units or scale?)")
            if c.shape[0] > 1 and c.size and not np.ptp(c, axis=0).any():
                raise InputError(f"{self.source}: the curvature kymograph does not change in "
                                 "time (every column is constant): there is no beat")
            object.__setattr__(self, "curvature_per_um", c)
        if self.fps is not None and not (np.isfinite(self.fps) and self.fps > 0):
            raise InputError(f"{self.source}: fps must be a positive number, got {self.fps}")
        if not (np.isfinite(self.curvature_ds_um) and 1e-3 <= self.curvature_ds_um <= 1e3):
            raise InputError(f"{self.source}: the arclength spacing of the kymograph columns "
                             f"must lie between 0.001 and 1000 µm (--kymograph-ds-um), got "
                             f"{self.curvature_ds_um}")
        shapes = {"head_um": (self.n_frames, 2), "tether_um": (2,)}
        for name in ("head_um", "tether_um"):
            v = getattr(self, name)
            if v is not None:
                v = np.asarray(v)
                if np.iscomplexobj(v) or not (np.issubdtype(v.dtype, np.number)
                                              and v.dtype != bool):
                    raise InputError(f"{self.source}: {name} must be real numbers in µm, "
                                     f"got dtype {v.dtype}")
                v = v.astype(float)
                if v.shape != shapes[name]:
                    raise InputError(f"{self.source}: {name} must have shape {shapes[name]}, "
                                     f"got {v.shape}")
                big = np.abs(np.nan_to_num(v, nan=0.0, posinf=np.inf, neginf=np.inf))
                if (big > COORDINATE_LIMIT_UM).any():
                    raise InputError(f"{self.source}: {name} is infinite or beyond "
                                     f"±{COORDINATE_LIMIT_UM:g} µm")
                object.__setattr__(self, name, v)
        if self.z_um is not None:
            object.__setattr__(self, "z_um", self._checked_z(self.z_um))

    def _checked_z(self, z) -> np.ndarray:
        """``z_um`` as float (T, N) aligned with the midlines, or an InputError."""
        if self.midlines_um is None:
            raise InputError(f"{self.source}: z_um (depth) needs midlines (x, y) to go with it")
        z = np.asarray(z)
        if np.iscomplexobj(z) or not (np.issubdtype(z.dtype, np.number) and z.dtype != bool):
            raise InputError(f"{self.source}: z_um must be real numbers in µm, got dtype "
                             f"{z.dtype}")
        z = z.astype(float)
        if z.shape != self.midlines_um.shape[:2]:
            raise InputError(f"{self.source}: z_um must have shape (frames, points) = "
                             f"{self.midlines_um.shape[:2]} like the midlines, got {z.shape}")
        big = np.abs(np.nan_to_num(z, nan=0.0, posinf=np.inf, neginf=np.inf))
        if (big > COORDINATE_LIMIT_UM).any():
            t = int(np.argwhere(big > COORDINATE_LIMIT_UM)[0, 0])
            raise InputError(f"{self.source}: depth z infinite or beyond "
                             f"±{COORDINATE_LIMIT_UM:g} µm in frame {t}")
        return z

    @property
    def has_z(self) -> bool:
        """True for a 3D recording (midlines with a depth z per point)."""
        return self.z_um is not None

    @property
    def positions_3d_um(self) -> np.ndarray | None:
        """(T, N, 3) µm: x, y from ``midlines_um`` and z from ``z_um`` (None for 2D)."""
        if self.z_um is None:
            return None
        return np.concatenate([self.midlines_um, self.z_um[..., None]], axis=2)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        if self.midlines_um is not None:
            return int(self.midlines_um.shape[0])
        return int(self.curvature_per_um.shape[0])

    @property
    def has_positions(self) -> bool:
        """True when midlines (not only curvature) are available."""
        return self.midlines_um is not None

    def with_fps(self, fps: float | None) -> Recording:
        """Return a copy with ``fps`` replaced (when ``fps`` is not None)."""
        if fps is None:
            return self
        from dataclasses import replace

        if not (np.isfinite(fps) and fps > 0):
            raise InputError(f"--fps must be a positive frame rate in Hz, got {fps}")
        return replace(self, fps=float(fps))
