"""The overcurved narrow annulus in Sadowsky's limit on the generatrix angle (issue #12):
the solves started from the first-order k = 2 ring (fem_ribbon.overcurved) at alpha = −C a²,
and the check of the angle formulation against the slope one on a non-helical twisted strip.
benchmarks/results/annulus_overcurved.md (section 4) says what they show.
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/annulus_overcurved_angle.py
"""
import json
from pathlib import Path

import numpy as np

from common import write_results
from fem_ribbon import logs
from fem_ribbon.overcurved import first_order, lobe_count, set_first_order_state
from fem_ribbon.scene import read_scene_file, scene_from_dict
from fem_ribbon.simulation import run

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def ring(a, elements=48):
    """One Newton solve at alpha = −C a² from the first-order ring of amplitude a."""
    d = read_scene_file(ROOT / "demos" / "annulus" / "annulus_overcurved.toml")
    L, W, D = (d["ribbon"][k] for k in ("length", "width", "bending_modulus"))
    d["mesh"]["elements"] = elements
    sol = first_order(2, amplitude=a)
    alpha = -sol["C"] * a ** 2
    d["ribbon"]["geodesic_curvature"] = (2 * np.pi - alpha) / L
    d.pop("load"), d.pop("continuation")
    sim = run(scene_from_dict(d), None, initial=lambda fm: set_first_order_state(fm, 2, a) and {})
    v = sim.sampler.at(np.linspace(0, L, 960, endpoint=False),
                       names=("x", "q", "omega", "theta", "mu", "M"))
    kK = 2 * np.pi / L * D * W
    E, E1 = sim.summary["energy"], sol["r"] * kK * alpha
    th = v["theta"][:, 0]
    return {"a": a, "elements": elements, "alpha": alpha, "C": sol["C"],
            "converged": sim.summary["converged"], "energy": E, "energy_first_order": E1,
            "max_omega1_L": float(np.max(np.abs(v["omega"][:, 0])) * L),
            "M2_over_kappa_K": float(np.mean(v["M"][:, 1]) / kK),
            "mu_sign_changes": int(np.count_nonzero(np.diff(np.sign(v["mu"][:, 0])))),
            "theta_winding_over_pi": float((th[-1] - th[0]) / np.pi),
            "lobes": lobe_count(v["x"])[0], "negative": sim.summary["stability"]["negative"]}


def strip(elements):
    """Sadowsky's twisted strip off the helix (end moved): E with eta and with theta."""
    d = read_scene_file(ROOT / "demos" / "twisted_strip" / "twisted_strip.toml")
    d["model"] = "sadowsky"
    d["start"]["eta"] = d["end"]["eta"] = "natural"
    u = np.array(d["end"]["displacement"])
    d["load"] = {"steps": 4, "ramp": [{"parameter": "end.displacement", "start": list(u),
                                       "stop": list(u + np.array([0.1, 0.05, 0.0]))}]}
    d["mesh"].update(degree=2, elements=elements)
    out = {"elements": elements}
    for var in ("slope", "angle"):
        d["mesh"]["eta_variable"] = var
        out[var] = run(scene_from_dict(d), None).summary["energy"]
    out["relative_difference"] = out["angle"] / out["slope"] - 1
    return out


def main():
    logs.quiet()
    data = {"twisted_strip": [strip(n) for n in (16, 32, 64)],
            "rings": [ring(a) for a in (0.25, 0.5, 1.0, 2.0, 4.0)]
            + [ring(1.0, 96), ring(1.0, 192), ring(0.25, 96)]}
    for row in data["twisted_strip"] + data["rings"]:
        print(json.dumps(row))
    write_results(HERE / "results" / "annulus_overcurved_angle.json", data)


if __name__ == "__main__":
    main()
