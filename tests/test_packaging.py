"""The package a user installs: its metadata and the extras its messages name.

The build itself (sdist + wheel with warnings as errors, ``twine check``, the wheel run from
a fresh venv outside the checkout) is ``.ci/check-package``, run by ``.ci/run``: it takes
about a minute and a half (the fresh venv's installs), too long for the test suite.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_license_is_an_spdx_expression_with_its_file():
    """setuptools deprecates the TOML-table form (builds stop after 2027-02-18)."""
    project = PYPROJECT["project"]
    assert project["license"] == "BSD-3-Clause"
    assert project["license-files"] == ["LICENSE"] and (ROOT / "LICENSE").is_file()
    setuptools_req = next(r for r in PYPROJECT["build-system"]["requires"]
                          if r.startswith("setuptools"))
    assert int(re.search(r">=(\d+)", setuptools_req).group(1)) >= 77  # PEP 639 support


def test_every_extra_a_message_names_exists():
    """``pip install 'flagella[X]'`` in a message must name an extra pyproject defines."""
    extras = set(PYPROJECT["project"]["optional-dependencies"])
    named = set()
    for f in (ROOT / "src" / "flagella").rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        named |= set(re.findall(r"flagella\[([a-z0-9_-]+)\]", text))
        named |= set(re.findall(r'extra="([a-z0-9_-]+)"', text))
    assert {"mraw", "cine", "czi", "lif", "nd2"} <= named
    assert named <= extras, sorted(named - extras)


def test_ci_runs_the_package_check():
    run = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "bash .ci/check-package" in run
    assert (ROOT / ".ci" / "check-package").is_file()
