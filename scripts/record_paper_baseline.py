"""Record the bead model's results into tests/simulation/data/paper_baseline.json.

The stored file was written on main at 75397f3, before the converged model existed (the
bead model was then the only one, run here without options); the paper-mode test compares
``discretisation="paper"`` with it. Rerunning this script now (it asks for the paper mode)
must reproduce the file; it overwrites the truth, so do not, unless on purpose.
"""

from __future__ import annotations

import json
import sys

from flagella.simulation import SimOptions, preset, simulate

PAPER = SimOptions(discretisation="paper")


def main() -> None:
    out = {}

    def rec(name, res):
        o = res.observables
        out[name] = dict(
            rotation_hz=o.rotation_hz, mean_curvature_per_um=o.mean_curvature_per_um,
            power_generated_fw=o.power_generated_fw, power_dissipated_fw=o.power_dissipated_fw,
            speed_um_per_s=o.speed_um_per_s, path_curvature_per_um=o.path_curvature_per_um,
            tip_last=res.beads_um[-1, -1].tolist(), n_beads=int(res.model.n))

    p = preset("fig4a")
    rec("fig4a_fast", simulate(p, duration_s=0.2, options=PAPER))
    rec("fig4a_fast_bond0.9", simulate(p.replace(bond_um=0.9), duration_s=0.2, options=PAPER))
    rec("fig4a_free", simulate(p, duration_s=0.3, free=True, options=PAPER))
    rec("fig4a_reference", simulate(p, duration_s=2 / 30, options=PAPER.replace(
        integrator="reference", transient_beats=1)))
    path = sys.argv[1] if len(sys.argv) > 1 else "tests/simulation/data/paper_baseline.json"
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
