"""``flagella.fit``: the filament model fitted to a recording (``flagella fit``), one or many."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Fit", "fit", "fit_many", "FIT_OPTIONS"]

#: Keyword options of :func:`fit` passed to :func:`flagella.fitting.fit_model`.
FIT_OPTIONS = ("start_um", "fit_rotation", "max_evaluations", "duration_s", "max_tip_um",
               "also", "n_modes", "extensions", "time_resolved")


@dataclass(frozen=True)
class Fit:
    """A fit of the active-filament model to one recording.

    Attributes
    ----------
    analysis : Analysis
        The recording's analysis the fit targets (written to ``analysis/`` by :meth:`save`).
    result : flagella.fitting.FitResult
        Fitted parameters, targets and what the model achieves, intervals, pairs determined
        only together, conflicts, rotation budget.
    options : SimOptions or None
        The simulation options of the fitted model (None: the fit's default, RFT drag);
        ``fit.json`` records its drag (``model``).
    """

    analysis: object
    result: object
    options: object = None

    @property
    def summary(self) -> dict:
        """The content of ``fit.json`` (as :attr:`Analysis.summary` is ``summary.json``):
        parameters, targets and what was achieved, intervals, conflicts, warnings."""
        return self.to_dict()

    @property
    def params(self):
        """The fitted :class:`~flagella.simulation.params.FilamentParams` (feed them to
        :func:`flagella.simulate`)."""
        return self.result.params

    @property
    def kappa(self) -> float:
        """Bending rigidity κ, nN·µm²."""
        return float(self.result.params.kappa)

    @property
    def T1(self) -> float:  # noqa: N802 - the paper's symbol
        """Amplitude of the fundamental's active moment T1, nN·µm."""
        return float(self.result.params.T1)

    @property
    def T2(self) -> float:  # noqa: N802 - the paper's symbol
        """Amplitude of the second harmonic's active moment T2, nN·µm."""
        return float(self.result.params.T2)

    @property
    def psi(self) -> float:
        """Phase ψ of the second harmonic's active moment, rad."""
        return float(self.result.params.psi)

    @property
    def wavelength_over_length(self) -> float:
        """λ/L of the active moment (dimensionless)."""
        return float(self.result.params.wavelength_over_length)

    @property
    def intervals(self) -> dict:
        """name → ``{"value", "low", "high", "unit", ...}``: 95 % intervals (and ``method``)."""
        return self.result.intervals

    @property
    def targets(self) -> dict:
        """What the recording shows (``rotation_hz``, ``c1_per_um``, ``c2_over_c1``, ...)."""
        return self.result.targets

    @property
    def achieved(self) -> dict:
        """What the fitted model reaches (same keys, and ``mode_distance``)."""
        return self.result.achieved

    @property
    def identifiability(self) -> list:
        """Pairs of parameters determined only together, with the combination that is."""
        return self.result.identifiability

    @property
    def conflicts(self) -> list:
        """Targets the model cannot meet together, and by how much."""
        return self.result.conflicts

    @property
    def warnings(self) -> list[str]:
        """The fit's warnings."""
        return list(self.result.warnings)

    def to_dict(self) -> dict:
        """The content of ``fit.json`` (without its ``files`` list)."""
        from flagella.fitting.outputs import model_record

        d = self.result.to_dict()
        d["source"] = self.analysis.recording.source
        d["model"] = model_record(self.options)
        return d

    def to_dataframe(self):
        """One row per fitted parameter: ``parameter``, ``value``, ``low``, ``high`` (95 %),
        ``unit``."""
        import pandas as pd

        rows = [{"parameter": k, "value": v.get("value"), "low": v.get("low"),
                 "high": v.get("high"), "unit": v.get("unit")}
                for k, v in self.intervals.items() if isinstance(v, dict)]
        return pd.DataFrame(rows)

    def to_dataset(self):
        """The fitted parameters as scalar variables of an :class:`xarray.Dataset`, each with
        ``units``, ``ci95_low`` and ``ci95_high`` attributes."""
        import xarray as xr

        data = {}
        for k, v in self.intervals.items():
            if isinstance(v, dict):
                data[k] = ((), float(v["value"]), {"units": v.get("unit", ""),
                                                   "ci95_low": float(v["low"]),
                                                   "ci95_high": float(v["high"])})
        return xr.Dataset(data, attrs={"source": str(self.analysis.recording.source),
                                       "interval_method": str(self.intervals.get("method", ""))})

    def save(self, out_dir: str | os.PathLike) -> dict:
        """Write exactly what ``flagella fit INPUT --out out_dir`` writes: ``fit.json``,
        ``fit_params.toml``, the figures, ``fit_report.html`` and the recording's analysis in
        ``analysis/``. Returns the ``fit.json`` dict."""
        from flagella.fitting.outputs import write_fit_outputs

        return write_fit_outputs(self.analysis.result, self.result, out_dir,
                                 model_options=self.options)


def _analysis_for_fit(recording, *, tether_um, progress, frames, read_kw, warn=None):
    """The analysis ``flagella fit`` targets: :func:`flagella.analyze` with its defaults (the
    same summary ``flagella analyze`` writes for the input)."""
    from flagella.workflow.analysis import Analysis, analyze

    if isinstance(recording, Analysis):
        return recording
    return analyze(recording, tether_um=tether_um, progress=progress, frames=frames,
                   warn=warn, **read_kw)


def fit(recording, *, tether_um=None, start_um: float | None = None,
        fit_rotation: bool = True, max_evaluations: int = 150, duration_s: float = 1.0,
        max_tip_um: float = 3.0, also: Sequence[str] = (), n_modes: int = 2,
        extensions: Sequence[str] | None = None, time_resolved: bool = True,
        workers: int | None = 1, scheduler: str | None = None, client=None,
        progress: Callable[[str], None] | None = None, progress_bars: bool = False,
        frames=None, options=None, warn: Callable[[str], None] | None = None,
        **read_options) -> Fit:
    """Fit the active-filament model to the beat and rotation of a recording.

    Parameters
    ----------
    recording : Analysis, Recording or path-like
        An :class:`~flagella.workflow.analysis.Analysis` to target, or a recording (or any
        input path ``flagella analyze`` accepts), analysed as ``flagella fit`` does.
    tether_um : (float, float), optional
        Tether point, µm (default: stored or estimated).
    start_um : float, optional
        Arclength from the tether to the first tracked point, µm (default: measured; 7.2
        for kymographs).
    fit_rotation : bool
        Stage 2 (T2, ψ against C2/C1(s), φ(s) and Ω); False: stage 1 only.
    max_evaluations : int
        Simulations allowed per stage.
    duration_s : float
        Simulated time per evaluation, s.
    max_tip_um : float
        How far the filament may extend beyond the tracked tip, µm.
    also : sequence of str
        Optional parameters fitted too (``second_harmonic_wavelength_um``,
        ``head_drag_ratio``).
    n_modes : int
        Principal modes compared (2 or 3).
    extensions : sequence of str, optional
        Candidate model extensions chosen by AIC (default None: all of them; ``()``: the
        base model only).
    time_resolved : bool
        Also fit T2(t), ψ(t) and the slow part per window (needs a measured rotation).
    workers, scheduler, client
        Where model evaluations run: ``workers=1`` (default) in this process; otherwise a
        local Dask cluster of ``workers`` (None: the cores) or the scheduler at
        ``scheduler``; or an open ``client``.
    progress : callable, optional
        Called with a short message before each step.
    progress_bars : bool
        A tqdm bar per stage on stderr.
    frames : (int, int) or "A:B", optional
        Keep frames A to B - 1 (as numbered in the file) before the analysis.
    options : SimOptions, optional
        Simulation options of the fitted model (e.g. ``hydrodynamics``); default the
        fit's own (no error companion, RFT).
    warn : callable, optional
        Called with each warning of the recording's analysis (as ``flagella analyze``
        prints them).
    **read_options
        ``fps``, ``pixel_size_um``, ``invert``, ``y_axis``, ``flip_sign``,
        ``kymograph_ds_um`` (:func:`flagella.read`).

    Returns
    -------
    Fit
    """
    from flagella.distributed import dask_client
    from flagella.fitting import fit_model
    from flagella.workflow.inputs import check_frames

    frames = check_frames(frames)
    exp = _analysis_for_fit(recording, tether_um=tether_um, progress=progress, frames=frames,
                            warn=warn,
                            read_kw={k: v for k, v in read_options.items() if v is not None})
    use_dask = client is None and (scheduler is not None or workers != 1)
    ctx = dask_client(scheduler=scheduler, n_workers=workers) if use_dask else nullcontext(client)
    with ctx as cl:
        res = fit_model(exp.result, start_um=start_um, fit_rotation=fit_rotation,
                        max_evaluations=max_evaluations, duration_s=duration_s,
                        max_tip_um=max_tip_um, also=tuple(also), n_modes=n_modes,
                        extensions=None if extensions is None else tuple(extensions),
                        time_resolved=time_resolved, client=cl,
                        progress=progress, progress_bars=progress_bars, options=options)
    return Fit(analysis=exp, result=res, options=options)


#: What a fit's folder holds (removed when a batch member fails: no earlier run's results
#: beside a failed row).
FIT_FILES = ("fit.json", "fit_params.toml", "fit_report.html", "*.png", "analysis/*")


def _fit_one(path, folder, *, client, say, warn, options):
    """Fit one input into ``folder``: ``(Fit, fit.json dict)``."""
    f = fit(path, client=client, progress=say, warn=warn, **options)
    return f, f.save(folder)


def _failure(path, exc: BaseException) -> str:
    """The one-paragraph message of a batch member that failed."""
    from flagella.errors import FlagellaError

    if isinstance(exc, FlagellaError):
        return str(exc)
    if isinstance(exc, MemoryError):
        return f"{path}: out of memory"
    return f"{path}: unexpected {exc.__class__.__name__}: {exc}"


def fit_many(inputs: Sequence[str | os.PathLike], out_dir: str | os.PathLike, *,
             batch: bool | None = None, force: bool = False, workers: int | None = None,
             scheduler: str | None = None,
             on_done: Callable | None = None, on_kept: Callable | None = None,
             on_failed: Callable | None = None,
             progress_for: Callable[[str], Callable] | None = None,
             warn_for: Callable[[str], Callable] | None = None, **options) -> dict:
    """Fit every input into ``out_dir`` (one input, unless ``batch``) or ``out_dir/<name>/``
    (several, names by :func:`~flagella.workflow.naming.output_names`), resuming: a folder
    whose ``fit.json`` lists only files that exist is kept unless ``force``. Several inputs also get
    ``population.csv``/``.json``/``.png``.

    A batch behaves as ``flagella analyze``'s: an input that cannot be read, analysed or
    fitted is a ``failed`` row of the population table (``status``, ``error``), its folder
    holds no earlier run's results, and the other inputs are finished. One input (not a
    batch) raises its error.

    ``on_done(path, folder, Fit)``, ``on_kept(path, folder)`` and ``on_failed(path, message)``
    are called per input; ``progress_for(path)`` and ``warn_for(path)`` give the progress
    and warning callables of one input. Other options: those of :func:`fit`. Returns
    ``{"rows": [...], "population": paths or None, "failed": [(name, message), ...]}``.
    """
    from flagella.distributed import dask_client
    from flagella.fitting.outputs import is_complete, population_row, write_population
    from flagella.io.outputs import remove_previous
    from flagella.workflow.naming import output_names

    out = Path(out_dir)
    batch = len(inputs) > 1 if batch is None else batch
    rows, failed = [], []
    use_dask = scheduler is not None or workers != 1
    ctx = dask_client(scheduler=scheduler, n_workers=workers) if use_dask else nullcontext(None)
    with ctx as client:
        for path, name in zip(inputs, output_names(inputs), strict=True):
            folder = out / name if batch else out
            if batch and not force and is_complete(folder):
                if on_kept:
                    on_kept(path, folder)
                d = json.loads((folder / "fit.json").read_text())
                rows.append({**population_row(name, d), "status": "ok", "error": None})
                continue
            say = progress_for(path) if progress_for else None
            warn = warn_for(path) if warn_for else None
            try:
                f, d = _fit_one(path, folder, client=client, say=say, warn=warn,
                                options=options)
            except Exception as exc:  # noqa: BLE001 - a batch must survive any one input
                if not batch:
                    raise
                msg = _failure(path, exc)
                remove_previous(folder, FIT_FILES)
                failed.append((name, msg))
                rows.append({"name": name, "source": str(path), "status": "failed",
                             "error": msg})
                if on_failed:
                    on_failed(path, msg)
                continue
            if on_done:
                on_done(path, folder, f)
            rows.append({**population_row(name, d), "status": "ok", "error": None})
    return {"rows": rows, "population": write_population(rows, out) if batch else None,
            "failed": failed}
