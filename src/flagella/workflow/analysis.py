"""``flagella.analyze``: the waveform analysis with the summary ``flagella analyze`` writes.

:func:`flagella.analysis.pipeline.analyze` computes; this module adds what a user of either
the CLI or the library gets on top of it, in this order: the cost and arclength checks
before any work, the result checks (not a beat, arclengths not used, not tethered) and the
``checks`` block, the theory's predictions (``predicted_rotation_hz``), the coordinate frame
of a tracked video, the trimmed frames. :meth:`Analysis.save` writes what the CLI writes.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

__all__ = ["Analysis", "analyze", "analysis_params", "analyze_to_folder"]

#: Keyword options of :func:`analyze` that are fields of AnalysisParams.
_PARAM_FIELDS = ("s0_um", "reference_s0_um", "ds_um", "window_frames", "hop_frames",
                 "rotation_sigma_s", "harmonics_from", "beat_range_hz")
#: Keyword options of :func:`flagella.workflow.inputs.load` (reading, tracking, trimming).
_READ_FIELDS = ("fps", "pixel_size_um", "invert", "y_axis", "flip_sign", "kymograph_ds_um",
                "frames")


@dataclass(frozen=True)
class Analysis:
    """The analysis of one recording, as ``flagella analyze`` writes it.

    Attributes
    ----------
    result : flagella.analysis.pipeline.AnalysisResult
        Every array (kymograph 1/µm, spectrograms, modes, limit cycle, rotation angle rad and
        Ω(t) Hz, ...) and ``summary``.
    tracking : flagella.tracking.TrackingResult or None
        The tracking of a video input (written to ``tracking/`` by :meth:`save`).

    The headline numbers are properties (units in their names); :attr:`summary` holds every
    key ``summary.json`` has, including ones added after this class was written.
    """

    result: object
    tracking: object | None = field(default=None, repr=False)

    # -- the mapping -------------------------------------------------------------------------
    @property
    def summary(self) -> dict:
        """The dict written to ``summary.json`` (JSON-ready; units in the key names)."""
        return self.result.summary

    @property
    def recording(self):
        """The analysed :class:`~flagella.io.recording.Recording` (after trimming)."""
        return self.result.recording

    @property
    def warnings(self) -> list[str]:
        """Every warning of the analysis, the checks and the theory (``summary['warnings']``)."""
        return list(self.summary.get("warnings", []))

    # -- headline numbers --------------------------------------------------------------------
    @property
    def beat_frequency_hz(self) -> float | None:
        """The beat rate, Hz: the mean rate of the beat phase (beats per second), the
        number to use wherever a beat rate is meant; None when no regular beat was found."""
        v = self.summary.get("beat_frequency_hz")
        return None if v is None else float(v)

    @property
    def fundamental_hz(self) -> float:
        """The highest peak of the curvature's spectrum, Hz: the beat rate only when the beat
        is not frequency-modulated (a side band otherwise); see :attr:`beat_frequency_hz`."""
        return float(self.summary["fundamental_hz"])

    @property
    def steering_driver(self) -> str | None:
        """What steers the cell over time (``summary["steering"]["driver"]``): one of
        mean_curvature, junction_angle, second_harmonic, none, undetermined; None without a
        measured rotation."""
        st = self.summary.get("steering")
        return None if not st else st["driver"]

    @property
    def first_harmonic_amplitude_per_um(self) -> float:
        """C1 at the reference arclength, 1/µm."""
        return float(self.summary["first_harmonic_amplitude_per_um"])

    @property
    def second_harmonic_amplitude_per_um(self) -> float:
        """C2 at the reference arclength (noise-corrected), 1/µm."""
        return float(self.summary["second_harmonic"]["amplitude_per_um"])

    @property
    def second_harmonic_phase_rad(self) -> float:
        """φ, the second harmonic's phase at the reference arclength, rad."""
        return float(self.summary["second_harmonic"]["phase_rad"])

    @property
    def mean_curvature_per_um(self) -> float:
        """C0 at the reference arclength, 1/µm (counter-clockwise positive)."""
        return float(self.summary["mean_curvature_per_um"])

    @property
    def wavelength_um(self) -> float | None:
        """Wavelength 2π/|k| of the fundamental, µm (None when k = 0)."""
        return self.summary.get("wavelength_um")

    @property
    def rotation_hz(self) -> float | None:
        """Mean rotation velocity Ω about the tether, Hz, counter-clockwise positive; None when
        not measured (no positions, or the tether could not be estimated)."""
        rot = self.summary.get("rotation_hz")
        return None if not rot else float(rot["mean"])

    @property
    def correlation_R(self) -> float | None:  # noqa: N802 - the paper's symbol
        """R of eq. 6 (cosine similarity of Ω/ω0 and C2 sin(φ + φ0)); None when not measured."""
        corr = self.summary.get("correlation")
        return None if not corr else corr.get("R")

    @property
    def free_swimming(self) -> dict | None:
        """The ``free_swimming`` block (CASA, path curvature, theory), None for a tethered
        cell."""
        return self.summary.get("free_swimming")

    @property
    def three_d(self) -> dict | None:
        """The ``three_d`` block (rolling, beat-plane tilt, torsion), None for 2D."""
        return self.summary.get("three_d")

    @property
    def predicted_rotation_hz(self) -> dict | None:
        """The theory's rotation predictions, Hz (None with ``theory=False``)."""
        return self.summary.get("predicted_rotation_hz")

    # -- conversions -------------------------------------------------------------------------
    def to_dataset(self):
        """Every array as an :class:`xarray.Dataset` with labelled dimensions and units in the
        attributes (the content of ``results.nc``)."""
        from flagella.io.results import result_to_dataset

        return result_to_dataset(self.result)

    def to_dataframe(self):
        """The per-window table (``timeseries.csv``) as a :class:`pandas.DataFrame`: time_s,
        fundamental, rotation and the harmonics at every s0 (units in the column names)."""
        from flagella.io.outputs import timeseries_table

        return timeseries_table(self.result)

    def save(self, out_dir: str | os.PathLike, *, report: bool = True,
             figure_format: str = "png") -> dict:
        """Write exactly what ``flagella analyze INPUT --out out_dir`` writes.

        ``summary.json``, ``timeseries.csv``, ``results.nc``, ``report.html`` and its
        figures (unless ``report`` is False, as ``--no-report``), and ``tracking/`` for a
        video; staged, moved in when complete, an earlier run's other files removed.
        ``figure_format`` "svg" or "pdf" (``--figure-format``) adds each figure as a vector
        file with panel letters.

        Returns
        -------
        dict of str to Path
        """
        from flagella.report.outputs import write_analysis_outputs

        return write_analysis_outputs(self.result, out_dir, report=report,
                                      tracking=self.tracking, figure_format=figure_format)


def _as_number(name: str, v):
    """Options as the command line gives them (floats; counts as int), so that ``s0_um=(15,
    25)`` and ``--s0-um 15 25`` write the same summary."""
    if name in ("s0_um", "beat_range_hz"):
        return tuple(float(x) for x in (v if isinstance(v, list | tuple) else [v]))
    if name in ("window_frames", "hop_frames"):
        return int(v) if not isinstance(v, bool) and float(v) == int(v) else v
    if name == "harmonics_from":
        return v
    return float(v)


def analysis_params(*, params=None, **options):
    """AnalysisParams from keyword options (None = the paper's default); ``s0_um`` alone
    sets ``reference_s0_um`` to its largest value."""
    from flagella.analysis.params import AnalysisParams

    kw = {k: _as_number(k, v) for k, v in options.items()
          if k in _PARAM_FIELDS and v is not None}
    if "s0_um" in kw:
        kw.setdefault("reference_s0_um", max(kw["s0_um"]))
    if params is not None:
        return replace(params, **kw) if kw else params
    return AnalysisParams(**kw)


def _checked(res, *, s0_um, reference_s0_um, free_swimmer: bool, warn):
    """Refuse a result that is not a beat / used other arclengths; the ``checks`` block."""
    from flagella.analysis.checks import beat_prominence, check_result, head_excursion_um

    notes = check_result(res, s0_um=s0_um, reference_s0_um=reference_s0_um,
                         tethered=not free_swimmer)
    summary = dict(res.summary)
    r = head_excursion_um(res)
    summary["checks"] = {
        "beat_prominence": beat_prominence(res),
        "first_point_to_tether_um": r,
        # unknown (None) without a tether distance: no midlines or no tether point
        "tethered": None if r is None else not (free_swimmer and notes),
        "beat_in_species_range": (summary.get("beat_range_hz") or {}).get("in_range"),
    }
    if notes:
        summary["warnings"] = [*summary.get("warnings", []), *notes]
        for n in notes:
            warn(n)
    return replace(res, summary=summary)


def _tracked(recording):
    """``(recording, tracking)``: a Tracking (or the tracker's TrackingResult) gives its
    recording and itself; anything else is returned with no tracking."""
    from flagella.tracking import TrackingResult
    from flagella.workflow.tracking import Tracking

    if isinstance(recording, Tracking):
        recording = recording.result
    if isinstance(recording, TrackingResult):
        return recording.recording, recording
    return recording, None


def _with_context(res, tracking):
    """The coordinate frame of a tracked video, the trimmed frames."""
    extra = {}
    frames = res.recording.meta.get("frames")
    if tracking is not None:
        meta = tracking.recording.meta
        extra["coordinates"] = {k: meta.get(k) for k in ("y_axis", "coordinates", "signs")}
    if frames is not None:
        extra["frames"] = {"first": frames[0], "stop": frames[1],
                           "note": "frames as numbered in the input file, half-open [first, "
                                   "stop)"}
    return replace(res, summary={**res.summary, **extra}) if extra else res


def analyze(recording, *, params=None, tether_um=None, stimulus_s: float | None = None,
            free_swimmer: bool = False, theory: bool = True,
            progress: Callable[[str], None] | None = None,
            warn: Callable[[str], None] | None = None, progress_bars: bool = False,
            **options) -> Analysis:
    """The waveform analysis of one recording, with the summary ``flagella analyze`` writes.

    Parameters
    ----------
    recording : Recording, Tracking or path-like
        A :class:`~flagella.io.recording.Recording` (from :func:`flagella.read`), a
        :class:`~flagella.workflow.tracking.Tracking` (from :func:`flagella.track`; its
        tracking is kept for :meth:`Analysis.save`, as for a video path), or any input path
        ``flagella analyze`` accepts (read with the reading options below; a video is
        tracked and its tracking kept).
    params : AnalysisParams, optional
        Base parameters (paper defaults); the keyword options below override them.
    tether_um : (float, float), optional
        Tether point, µm (default: stored in the file, or estimated by a circle fit).
    stimulus_s : float, optional
        Stimulus time, s: adds a before/after comparison (Fig. 3e–g).
    free_swimmer : bool
        Analyse the beat although the head moves (else such midlines are refused), and add
        the ``free_swimming`` block (path, CASA, path curvature, theory;
        docs/free_swimming.md). A 3D recording (``Recording.z_um``) is analysed in its beat
        plane (the ``three_d`` block) and counts as a free swimmer when its head travels.
    theory : bool
        Add the theory's rotation predictions (``predicted_rotation_hz``).
    progress : callable, optional
        Called with a short message before each step.
    warn : callable, optional
        Called once with each warning of the summary's ``warnings`` (the reading, the
        analysis, the checks, the theory): ``flagella analyze`` prints them on stderr, so
        that a frame rate that puts the beat outside the species' range is seen on the
        console, not only in ``summary.json``.
    progress_bars : bool
        Draw the tracking's progress bar (a video input) on stderr.
    **options
        Analysis options (each None = default): ``s0_um`` (sequence, µm), ``reference_s0_um``
        (µm), ``ds_um`` (µm), ``window_frames``, ``hop_frames`` (frames),
        ``rotation_sigma_s`` (s), ``harmonics_from`` ({"smoothed", "raw", "modes"});
        reading options (path input): ``fps`` (Hz), ``pixel_size_um``, ``invert``,
        ``y_axis``, ``flip_sign``, ``kymograph_ds_um`` (µm); ``frames`` ((A, B) or "A:B",
        half-open, as numbered in the file), for a Recording too.

    Returns
    -------
    Analysis

    Raises
    ------
    InputError, ParameterError, AnalysisError
        Unreadable input, options that cannot work for this recording (refused before the
        analysis where that can be known), a result that is not a beat.
    """
    from flagella.workflow.cost import check_analysis_cost, check_arclengths
    from flagella.workflow.free_swimmer import add_free_swimming, in_plane_recording

    _check_option_names(options)
    say = progress or (lambda msg: None)
    warn = warn or (lambda msg: None)
    rec, tracking = _recording_of(recording, options, say=say, progress_bars=progress_bars,
                                  free_swimmer=free_swimmer)
    # imported after a video is tracked: meanwhile, where the CLI asked for it
    # (tracking.preload_while_tracking), in a thread while the workers track
    from flagella.analysis.pipeline import analyze as run_pipeline

    p = analysis_params(params=params, **options)
    s0, ref = options.get("s0_um"), options.get("reference_s0_um")
    s0 = None if s0 is None else list(_as_number("s0_um", s0))
    ref = None if ref is None else float(ref)
    tether_um = _tether_of(rec, tether_um)
    stimulus_s = None if stimulus_s is None else float(stimulus_s)
    if rec.has_z:
        say("3D: beat plane")
    plane, geom = in_plane_recording(rec, p)  # issue 22: a 3D cell's beat plane
    check_arclengths(plane, s0_um=s0, reference_s0_um=ref, ds_um=p.ds_um)
    check_analysis_cost(plane, p, sigma_given=options.get("rotation_sigma_s") is not None)
    res = run_pipeline(plane, p, tether_um=tether_um, stimulus_time_s=stimulus_s,
                       progress=say, predictions=theory)
    quiet = lambda msg: None  # noqa: E731 - every summary warning is printed once, below
    res = _checked(res, s0_um=s0, reference_s0_um=ref,
                   free_swimmer=free_swimmer or geom is not None, warn=quiet)
    if free_swimmer or geom is not None:
        say("free swimming")
        res = add_free_swimming(res, rec, geom, free_swimmer=free_swimmer, theory=theory,
                                warn=quiet)
    res = _with_read_warnings(_with_context(_with_defects(res, rec), tracking), rec)
    for n in dict.fromkeys(res.summary.get("warnings", [])):  # each once, on the console too
        warn(n)
    return Analysis(result=res, tracking=tracking)


def _check_option_names(options) -> None:
    """Refuse an option ``analyze`` does not know, naming the nearest one."""
    unknown = set(options) - set(_PARAM_FIELDS) - set(_READ_FIELDS)
    if unknown:
        import difflib

        from flagella.errors import ParameterError

        name = sorted(unknown)[0]
        near = difflib.get_close_matches(name, [*_PARAM_FIELDS, *_READ_FIELDS], n=1)
        raise ParameterError(f"analyze: unknown option {name!r}"
                             + (f"; did you mean {near[0]!r}?" if near else ""))


def _recording_of(recording, options, *, say, progress_bars: bool, free_swimmer: bool):
    """The recording to analyse and its tracking (None unless a video or a Tracking): a
    Recording with ``fps`` and ``frames`` applied (a conflicting frame rate noted), or an
    input path read (a video tracked) with the reading options."""
    from flagella.io.recording import Recording
    from flagella.workflow.inputs import load, metadata_conflicts, parse_frames, trim_frames

    frames = options.get("frames")
    if isinstance(frames, str):
        frames = parse_frames(frames)
    recording, tracking = _tracked(recording)
    if not isinstance(recording, Recording):
        read_kw = {k: options[k] for k in _READ_FIELDS if options.get(k) is not None}
        read_kw["frames"] = frames
        return load(recording, progress=say, progress_bars=progress_bars,
                    free_swimmer=free_swimmer, **read_kw)
    if options.get("fps") is not None:
        notes = metadata_conflicts(recording.source, fps=options["fps"],
                                   file_fps=recording.fps)
        recording = recording.with_fps(options["fps"])
        if notes:
            recording = replace(recording, meta={
                **recording.meta, "warnings": [*recording.meta.get("warnings", []), *notes]})
    return trim_frames(recording, frames), tracking


def _tether_of(rec, tether_um):
    """The tether point given (µm, as floats), refused for a kymograph; None if not given."""
    if tether_um is None:
        return None
    if not rec.has_positions:
        from flagella.errors import ParameterError

        raise ParameterError(f"{rec.source}: a tether point (--tether) applies to midlines "
                             "(positions); this recording is a curvature kymograph, which "
                             "has no positions to turn about it: leave it out")
    return (float(tether_um[0]), float(tether_um[1]))


def _with_defects(res, rec):
    """The summary with what the reader found in the input and did about it."""
    if not rec.meta.get("defects"):
        return res
    d = {k: v for k, v in rec.meta["defects"].items() if k != "z_roughness_per_bin_um"}
    return replace(res, summary={**res.summary, "input_defects": d})


def _with_read_warnings(res, rec):
    """The summary's warnings with the reader's first (each once)."""
    read_notes = [n for n in rec.meta.get("warnings", [])
                  if n not in res.summary.get("warnings", [])]
    if not read_notes:
        return res
    return replace(res, summary={**res.summary,
                                 "warnings": [*read_notes, *res.summary.get("warnings", [])]})


def analyze_to_folder(path: str | os.PathLike, out: str | os.PathLike,
                      options: Mapping) -> dict:
    """Analyse one input into ``out`` as ``flagella analyze`` does; returns its summary.

    ``options``: the keyword options of :func:`analyze` plus ``report`` (bool), ``quiet``
    (bool) and ``figure_format`` ("png", "svg" or "pdf"). Used by batches (picklable).
    """
    from flagella.io.names import display_name
    from flagella.workflow.progress import bars_wanted, printer

    opts = dict(options)
    report = opts.pop("report", True)
    quiet = opts.pop("quiet", False)
    figure_format = opts.pop("figure_format", None) or "png"
    name = display_name(path)
    say = printer(f"analyze {name}", quiet=quiet)

    def warn(msg: str) -> None:  # named, for the lines of a batch's inputs interleave
        _stderr_warning(msg if msg.startswith((str(path), name)) else f"{name}: {msg}")
    a = analyze(Path(path), progress=say, warn=warn, progress_bars=bars_wanted(quiet=quiet),
                **opts)
    say("writing outputs" + ("" if not report else " and report"))
    a.save(out, report=report, figure_format=figure_format)
    return a.summary


def _stderr_warning(msg: str) -> None:
    from flagella.workflow.progress import write_line

    write_line(f"WARNING: {msg}")
