"""The exception family of flagella.

Every error a user can cause is one of these, raised with a message that names the
file, frame, argument or parameter at fault and says what was expected. The command
line turns any :class:`FlagellaError` into a one-paragraph message and exit code 2.
"""

from __future__ import annotations

__all__ = [
    "FlagellaError",
    "InputError",
    "ParameterError",
    "TrackingError",
    "AnalysisError",
    "SimulationError",
]


class FlagellaError(Exception):
    """Base class of all errors flagella raises on purpose."""


class InputError(FlagellaError):
    """An input file or array cannot be used (unreadable, wrong columns, NaN, too short...)."""


class ParameterError(FlagellaError, ValueError):
    """A parameter is out of range, inconsistent with another one, or unknown."""


class TrackingError(FlagellaError):
    """A recording cannot be tracked (no cell, two cells, empty frames...)."""


class AnalysisError(FlagellaError):
    """A waveform analysis cannot produce a trustworthy result (e.g. beat not resolved)."""


class SimulationError(FlagellaError):
    """A simulation failed (blow-up, unstable step); the message gives the time of failure."""
