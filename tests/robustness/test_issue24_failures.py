"""Failures found by trying the tool as a user would (issue 24, section 2), one class each.

The rule behind every case: every input either gives its result or a one-paragraph refusal
naming it, before work where that can be known; nothing a user asked for is dropped
silently; nothing half-done claims to be done. Each test reproduces the failure the issue
names through the command line or the library, and then a neighbour of the same class.
"""

from __future__ import annotations

import pytest

import flagella
from flagella.errors import ParameterError


# ------------------------------------------------------------------------ frames= entry points
@pytest.mark.parametrize("frames, words", [
    ((900, 100), "the stop frame must be after the first"),
    ((600, 600), "the stop frame must be after the first"),
    ((1.5, 600), "whole frame number"),
    ((0, 600.5), "whole frame number"),
    ((-5, 600), "frame numbers are >= 0"),
    (("a", 600), "whole frame number"),
    ((True, 600), "whole frame number"),
    ((1, 2, 3), "expected a pair"),
    (7, "expected a pair"),
])
def test_every_frames_entry_refuses_a_range_that_is_not_one(small_cell_csv, small_synthetic,
                                                            frames, words):
    """``flagella.read(path, frames=(900, 100))`` returned an empty recording and
    ``frames=(1.5, 600)`` raised NumPy's TypeError; every ``frames=`` (read, analyze of a
    path and of a Recording, fit) now raises ParameterError naming the range."""
    rec = small_synthetic.recording
    calls = [lambda: flagella.read(small_cell_csv, frames=frames),
             lambda: flagella.analyze(small_cell_csv, frames=frames),
             lambda: flagella.analyze(rec, frames=frames),
             lambda: flagella.fit(rec, frames=frames, max_evaluations=1)]
    for call in calls:
        with pytest.raises(ParameterError, match=words):
            call()


def test_whole_float_frames_are_frame_numbers(small_cell_csv):
    """(100.0, 400.0) is frames 100 to 399, as (100, 400)."""
    a = flagella.read(small_cell_csv, frames=(100.0, 400.0))
    b = flagella.read(small_cell_csv, frames=(100, 400))
    assert a.n_frames == b.n_frames == 300
    assert a.meta["frames"] == [100, 400]
