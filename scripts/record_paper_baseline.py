"""Record the bead model's results (recorded once, on main at 75397f3, before the converged
model existed) into tests/simulation/data/paper_baseline.json; the paper-mode test compares
with them. Rerunning it on later code overwrites the truth: do not, unless on purpose."""
import json, hashlib
import numpy as np
from flagella.simulation import simulate, FilamentParams, SimOptions, preset
out = {}
def rec(name, res):
    o = res.observables
    out[name] = dict(rotation_hz=o.rotation_hz, mean_curvature_per_um=o.mean_curvature_per_um,
                     power_generated_fw=o.power_generated_fw, power_dissipated_fw=o.power_dissipated_fw,
                     speed_um_per_s=o.speed_um_per_s, path_curvature_per_um=o.path_curvature_per_um,
                     tip_last=res.beads_um[-1, -1].tolist(), n_beads=int(res.model.n))
P = preset("fig4a")
rec("fig4a_fast", simulate(P, duration_s=0.2))
rec("fig4a_fast_bond0.9", simulate(P.replace(bond_um=0.9), duration_s=0.2))
rec("fig4a_free", simulate(P, duration_s=0.3, free=True))
rec("fig4a_reference", simulate(P, duration_s=2/30, options=SimOptions(integrator="reference", transient_beats=1)))
json.dump(out, open("tests/simulation/data/paper_baseline.json", "w"), indent=1)
print(json.dumps(out, indent=1))
