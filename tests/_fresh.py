"""Tests of the forked drawing process, where an earlier test in the same worker loaded GNU
OpenMP (reading a Photron file starts it), after which this process may not fork: the test
is run again in a fresh interpreter."""

from __future__ import annotations

import subprocess
import sys


def rerun_where_fork_is_unsafe(request) -> bool:
    """Run this test again in a fresh interpreter where this process may not fork.

    Returns
    -------
    bool
        True when it was run there (and passed: a failure there fails this test), False
        when this process may fork and the test goes on here.
    """
    from flagella.tracking.processes import fork_is_safe

    if fork_is_safe():
        return False
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:xdist",
                          "-p", "no:cacheprovider", request.node.nodeid],
                         cwd=request.config.rootpath, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    return True
