"""The verdict of steering over time on cells whose driver is known (issue 25), with the
statistics of each driver: the truths of ``tests/analysis/test_steering.py`` (the body turns
at the torque balance of its own noise-free shapes; beat 19 -> 17 Hz; 0.05 µm noise).
Run: python scripts/steering_truths_table.py [duration_s]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "analysis"))

from test_steering import EXPECTED, _steering  # noqa: E402

duration = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
for name in EXPECTED:
    st = _steering(name, duration)
    print(f"truth {name}: verdict {st.driver} (expected {EXPECTED[name]}), "
          f"{st.windows.n_windows} windows; varies p = {st.chi2_p:.2g}")
    for key, s in st.stats.items():
        if s.r is None:
            continue
        part = "—" if s.partial_r is None else f"{s.partial_r:+.2f} (p {s.partial_p:.3f})"
        q2 = "—" if s.q2_blocked is None else f"{s.q2_blocked:+.2f}"
        print(f"    {key:28s} r {s.r:+.2f}  p {s.p_value:.3f}  blocked R² {q2}  partial {part}")
