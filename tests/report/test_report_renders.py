"""The demo's report opens in a real browser and shows its images."""

import shutil
import subprocess

import pytest

from flagella.cli.main import main


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        p = shutil.which(name)
        if p:
            return p
    return None


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--out", str(out), "--duration-s", "4", "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_demo_recovers_its_truth(demo_dir):
    import json

    truth = json.loads((demo_dir / "truth.json").read_text())
    for k, v in truth.items():
        assert v["measured"] == pytest.approx(v["truth"], rel=0.05), k


@pytest.mark.slow
def test_report_renders_in_headless_chromium_with_all_images(demo_dir, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium not installed (.ci/run installs it with apt-get)")
    report = demo_dir / "report.html"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
           "--allow-file-access-from-files", "--virtual-time-budget=5000", "--dump-dom",
           report.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120).stdout
    assert "<h1>" in dom and "Summary" in dom
    import re

    srcs = re.findall(r"<img src=\"([^\"]+)\"", dom)
    assert len(srcs) >= 10
    for src in srcs:  # every image the browser was asked to show exists and is a PNG
        assert (demo_dir / src).read_bytes()[:4] == b"\x89PNG"
    shot = tmp_path / "shot.png"
    cmd_shot = cmd[:-2] + [f"--screenshot={shot}", "--window-size=1200,3000", report.as_uri()]
    subprocess.run(cmd_shot, capture_output=True, timeout=120)
    assert shot.exists() and shot.stat().st_size > 20000
    # the screenshot is not blank: figures put many distinct colours on the page
    import numpy as np
    from PIL import Image

    im = np.asarray(Image.open(shot).convert("RGB"))
    assert len(np.unique(im.reshape(-1, 3), axis=0)) > 200


def test_demo_report_links_and_shows_its_tracking_quality_control(demo_dir):
    """Issue 18 item 9: the report links the contact sheet and the overlay GIF it sits
    beside, and shows the contact sheet."""
    page = (demo_dir / "report.html").read_text()
    for f in ("tracking/tracking_contact_sheet.png", "tracking/tracking_overlay.gif",
              "tracking/quality.csv"):
        assert (demo_dir / f).is_file(), f
        assert f"href='{f}'" in page, f
    assert "<img src='tracking/tracking_contact_sheet.png'" in page
