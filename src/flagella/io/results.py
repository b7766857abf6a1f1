"""The project's results file: every array of an analysis with labelled dimensions and
units (an :class:`xarray.Dataset` written to NetCDF-4/HDF5 through h5netcdf).

Dimensions: ``frame`` (T), ``point`` (N raw points), ``xy`` (2), ``s`` (kymograph
arclength), ``s_points`` (resampled points), ``s0`` (spectrogram arclengths), ``window``
(K), ``freq`` (spectrogram frequencies), ``mode``, ``alpha`` (phase bins), ``chi``
(histogram bins), ``bound`` (low/high of a 95 % interval), ``n_modes`` (the estimator
stability). ``profile_*`` hold the harmonics along s (issue 8). Units are in each
variable's ``units`` attribute; the summary is stored as JSON in the ``summary_json``
attribute. The raw input (midlines or kymograph, fps, tether) is kept so that
``flagella analyze results.nc`` re-runs the analysis.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.atomic import _clean
from flagella.io.netcdf import write_netcdf
from flagella.io.recording import Recording

__all__ = ["result_to_dataset", "write_results", "read_results", "read_results_recording"]


def result_to_dataset(result):  # -> xr.Dataset
    """Convert an :class:`~flagella.analysis.pipeline.AnalysisResult` to an xarray Dataset."""
    import xarray as xr

    v, c, attrs = _result_parts(result)
    return xr.Dataset({k_: xr.Variable(*val) for k_, val in v.items()},
                      coords={k_: xr.Variable(*val) for k_, val in c.items()}, attrs=attrs)


def _result_parts(result) -> tuple[dict, dict, dict]:
    """What results.nc holds: ``(data_vars, coords, attrs)``, each variable as xarray's
    ``(dims, values, attrs)`` tuple."""
    r = result
    rec = r.recording
    k = r.kymograph
    fps = float(rec.fps)
    n_t = k.curvature_per_um.shape[0]
    v: dict = {}
    c: dict = {
        "time_s": ("frame", np.arange(n_t) / fps, {"units": "s"}),
        "s_um": ("s", k.s_um, {"units": "um", "long_name": "arclength from first tracked point"}),
    }
    v["curvature"] = (("frame", "s"), k.curvature_per_um,
                      {"units": "1/um", "long_name": "signed curvature, CCW positive"})
    if rec.has_positions:
        v["midlines_input"] = (("frame", "point", "xy"), rec.midlines_um,
                               {"units": "um", "long_name": "input midlines, head first"})
        v["midlines_resampled"] = (("frame", "s_points", "xy"), k.points_um, {"units": "um"})
        c["s_points_um"] = ("s_points", k.points_s_um, {"units": "um"})
        if rec.head_um is not None:
            v["head"] = (("frame", "xy"), rec.head_um, {"units": "um"})
    else:
        v["curvature_input"] = (("frame", "s"), rec.curvature_per_um, {"units": "1/um"})
    if r.tether_um is not None:
        v["tether"] = ("xy", r.tether_um, {"units": "um", "estimated": int(r.tether_estimated)})
    beat = getattr(r, "beat", None)
    if beat is not None:
        v["beat_phase"] = ("frame", beat.phase_rad, {"units": "rad",
                                                     "long_name": "unwrapped beat phase"})
        v["beat_frequency"] = ("frame", beat.frequency_hz, {
            "units": "Hz", "long_name": "instantaneous beat rate f(t), smoothed",
            "mean_hz": beat.beat_frequency_hz})
    if r.rotation_hz is not None:
        v["rotation_angle"] = ("frame", r.rotation_angle_rad, {"units": "rad"})
        v["rotation_velocity"] = ("frame", r.rotation_hz, {"units": "Hz",
                                                           "long_name": "CCW positive"})
    s0s = list(r.spectrograms)
    specs = [r.spectrograms[s0] for s0 in s0s]
    c["s0_um"] = ("s0", [sp.s0_um for sp in specs], {"units": "um"})
    c["window_time_s"] = ("window", specs[0].time_s, {"units": "s"})
    c["freq_hz"] = ("freq", specs[0].freq_hz, {"units": "Hz"})
    for name, unit in (("fundamental_hz", "Hz"), ("c0", "1/um"), ("c1", "1/um"),
                       ("c2", "1/um"), ("phase_rad", "rad"), ("phase_local_rad", "rad")):
        v[f"spec_{name}"] = (("s0", "window"), np.stack([getattr(sp, name) for sp in specs]),
                             {"units": unit})
    for name, unit in (("noise_power", "(1/um)^2"), ("c1_se", "1/um"), ("c2_se", "1/um"),
                       ("phase_se_rad", "rad")):
        if all(getattr(sp, name) is not None for sp in specs):
            v[f"spec_{name}"] = (("s0", "window"), np.stack([getattr(sp, name) for sp in specs]),
                                 {"units": unit, "long_name": "per-window standard error"
                                  if name != "noise_power" else "noise power at 2f"})
    pr = getattr(r, "profile", None)
    if pr is not None:
        c["bound"] = ("bound", ["low", "high"], {"long_name": "95 % interval bounds"})
        lam = {"wavelength1_um": pr.wavelength1_um, "wavelength2_um": pr.wavelength2_um}
        for name, unit in (("c0_per_um", "1/um"), ("c1_per_um", "1/um"), ("c2_per_um", "1/um"),
                           ("phi_rad", "rad"), ("noise_floor_per_um", "1/um")):
            v[f"profile_{name}"] = ("s", getattr(pr, name),
                                    {"units": unit, "long_name": f"{name} along s"})
        for name, unit in (("c0_ci95_per_um", "1/um"), ("c1_ci95_per_um", "1/um"),
                           ("c2_ci95_per_um", "1/um"), ("phi_ci95_rad", "rad")):
            v[f"profile_{name}"] = (("s", "bound"), getattr(pr, name), {"units": unit})
        v["profile_c2_resolved"] = ("s", pr.c2_resolved.astype("int8"),
                                    {"units": "1", "long_name": "C2 interval excludes 0"})
        v["profile_wavelengths"] = ((), 0, {
            **{k: (val if val is not None else np.nan) for k, val in lam.items()},
            "units": "um", "long_name": "each harmonic's wavelength from its phase slope"})
    st = getattr(r, "stability", None)
    if st:
        c["n_modes"] = ("n_modes", st["n_modes"], {"units": "1"})
        v["stability_c2_modes"] = ("n_modes", st["c2_modes_per_um"], {
            "units": "1/um", "c2_raw_per_um": st["c2_raw_per_um"],
            "c2_smoothed_per_um": st["c2_smoothed_per_um"],
            "long_name": "noise-corrected C2 at the reference s0 from the first n modes"})
    v["spectrogram_power"] = (("s0", "window", "freq"), np.stack([sp.power for sp in specs]),
                              {"units": "1", "long_name": "normalised to maximum"})
    c["psd_freq_hz"] = ("psd_freq", r.spectra["freq_hz"], {"units": "Hz"})
    v["psd"] = (("psd_freq", "s0"), r.spectra["psd"], {"units": "(1/um)^2/Hz"})
    if r.rotation_at_windows_hz is not None:
        v["rotation_at_windows"] = ("window", r.rotation_at_windows_hz, {"units": "Hz"})
    m = r.modes
    v["mode_shapes"] = (("s", "mode"), m.modes, {"units": "1", "long_name": "Gamma_n(s)"})
    v["mode_eigenvalues"] = ("mode", m.eigenvalues, {"units": "(1/um)^2"})
    v["mode_noise_mean"] = ("mode", m.noise_mean, {"units": "(1/um)^2"})
    v["mode_noise_std"] = ("mode", m.noise_std, {"units": "(1/um)^2"})
    v["mode_amplitudes"] = (("frame", "mode"), m.amplitudes, {"units": "1/um"})
    if r.limit_cycle is not None:
        lc = r.limit_cycle
        c["alpha_rad"] = ("alpha", lc.bin_centres_rad, {"units": "rad"})
        v["phase_velocity"] = ("alpha", lc.phase_velocity_hz, {"units": "Hz"})
        v["phase_velocity_std"] = ("alpha", lc.phase_velocity_std_hz, {"units": "Hz"})
        v["limit_cycle_hist"] = (("chi1", "chi2"), lc.hist, {"units": "um^2"})
        v["limit_cycle_phase"] = ("frame", lc.phase_rad, {"units": "rad"})
    if r.power is not None:
        pw = r.power
        v["power_dissipated"] = ("s_points", pw.total_fw_per_um, {"units": "fW/um"})
        v["power_dissipated_tangential"] = ("s_points", pw.tangential_fw_per_um,
                                            {"units": "fW/um"})
        v["power_dissipated_normal"] = ("s_points", pw.normal_fw_per_um, {"units": "fW/um"})
    from flagella._version import __version__

    attrs = {
        "fps": fps, "source": rec.source, "flagella_version": __version__,
        "summary_json": json.dumps(_clean(r.summary), default=float),
        "conventions": "um, s, nN; curvature 1/um CCW positive; frequencies Hz",
    }
    return v, c, attrs


def write_results(path: str | os.PathLike, result) -> Path:
    """Write an analysis result to ``path`` (``.nc``) atomically: the file
    ``result_to_dataset(result).to_netcdf(path, engine="h5netcdf")`` writes, through
    :func:`flagella.io.netcdf.write_netcdf` (without xarray's writer, which imports
    dask)."""
    v, c, attrs = _result_parts(result)
    return write_netcdf(path, v, c, attrs)


def read_results(path: str | os.PathLike):  # -> xr.Dataset
    """Open a results file as an xarray Dataset (loaded into memory)."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a readable flagella results file ({exc})") from None


def read_results_recording(path: str | os.PathLike) -> Recording:
    """The input recording stored in a results file (to re-run or re-plot an analysis)."""
    ds = read_results(path)
    fps = float(ds.attrs["fps"]) if "fps" in ds.attrs else None
    tether = ds["tether"].values if "tether" in ds else None
    if "midline_um" in ds and "tether_um" in ds:  # a tracking.nc of `flagella track`
        return Recording(fps=fps, midlines_um=ds["midline_um"].values,
                         head_um=ds["head_um"].values, tether_um=ds["tether_um"].values,
                         source=str(path))
    if "midlines_input" in ds:
        head = ds["head"].values if "head" in ds else None
        return Recording(fps=fps, midlines_um=ds["midlines_input"].values, head_um=head,
                         tether_um=tether, source=str(path))
    if "curvature_input" in ds:
        s = ds["s_um"].values
        ds_um = float(s[1] - s[0]) if len(s) > 1 else 0.9
        return Recording(fps=fps, curvature_per_um=ds["curvature_input"].values,
                         curvature_ds_um=ds_um, source=str(path))
    raise InputError(f"{path}: results file holds neither input midlines nor a kymograph")
