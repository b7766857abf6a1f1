"""The console script ends the process without the interpreter's teardown of its modules
(``cli.main.exit_now``), and yet as an exit must: main's exit code, every exit handler run,
the other threads' work finished, stdout complete."""

import subprocess
import sys


def _run(code: str, tmp_path):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)


def test_exit_handlers_threads_and_output_are_kept(tmp_path):
    code = f"""
import atexit, sys, threading, time
from pathlib import Path
atexit.register(lambda: Path({str(tmp_path / 'handler')!r}).write_text('ran'))
def late():
    time.sleep(0.3)
    Path({str(tmp_path / 'thread')!r}).write_text('done')
threading.Thread(target=late).start()
sys.stdout.write('x' * 100000)  # buffered, not flushed
from flagella.cli.main import exit_now
exit_now(7)
"""
    run = _run(code, tmp_path)
    assert run.returncode == 7
    assert len(run.stdout) == 100000
    assert (tmp_path / "handler").read_text() == "ran"
    assert (tmp_path / "thread").read_text() == "done"


def test_python_m_flagella_keeps_the_exit_codes(tmp_path):
    ok = subprocess.run([sys.executable, "-m", "flagella", "theory", "--c1", "0.2", "--c2",
                         "0.1", "--phi", "1", "--wavelength-um", "30", "--length-um", "50",
                         "--beat-hz", "20", "--json"], capture_output=True, text=True,
                        timeout=120)
    assert ok.returncode == 0 and "torque_exact_nN_um" in ok.stdout
    version = subprocess.run([sys.executable, "-m", "flagella", "--version"],
                             capture_output=True, text=True, timeout=120)
    assert version.returncode == 0 and version.stdout.strip()
    bad = subprocess.run([sys.executable, "-m", "flagella", "analyze",
                          str(tmp_path / "missing.csv"), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "missing.csv" in bad.stderr
    assert "Traceback" not in bad.stderr
