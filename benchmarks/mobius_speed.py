"""Möbius band at W/L = 1/30 from the Ritz start: error of U = 2E/(D W) against solve time, per route.

About 10 minutes.  Routes (fem_ribbon/scenes/mobius_band.toml, P2, strain penalty 10): the
slope strategy (mesh.eta_slope "tanh", or "bounded" with mesh.slope_bound =
1 − 1e-6: Newton needs fewer iterations than at the reference's 1 − 1e-8, and the last route
measures what the looser box changes in U), the mesh (uniform, or graded with power 2 towards the flat point S = L/2; every route names both, whatever the scene's keys) and the
start (the Ritz start relaxed on the mesh itself, or mesh.sequence: relaxed on 32 elements,
then Newton on each finer mesh from the previous equilibrium).  Every run is timed warm: the
same scene is run once (forms built and compiled, JIT disk cache warm) and again with
simulation.run(reuse=...); the second run's summary wall_time_s.solve (every SNES solve,
relaxation and the sequence's stages and interpolations included) is the time reported.  The
error is against benchmarks/results/mobius_reference.json (run benchmarks/mobius_reference.py
first).  For the fastest route reaching 1e-6 the constrained Hessian's lowest eigenvalues say
whether its band is a local minimum.  The machine is shared: times are under its load
(recorded).  Written to benchmarks/results/mobius_speed.json.

    .venv/bin/python benchmarks/mobius_speed.py
"""
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import write_results  # noqa: E402
from mobius_reference import BOUNDED as TIGHT, GRADED, QUIET, SCENE, TANH, UNIFORM  # noqa: E402

BOUNDED = ("mesh.eta_slope=bounded", "mesh.slope_bound=0.999999")

TARGET = 1e-6
doubling = lambda n: [32 * 2**k for k in range(20) if 32 * 2**k < n]
ROUTES = [  # label, overrides, meshes, the sequence of a mesh
    ("tanh uniform, relax", TANH + UNIFORM, (64, 128, 256), lambda n: []),
    ("tanh uniform, sequence 32, 64, ...", TANH + UNIFORM, (256, 512, 1024), doubling),
    ("tanh graded, relax", TANH + GRADED, (32, 64, 128), lambda n: []),
    ("bounded uniform, sequence 32, 64, ...", BOUNDED + UNIFORM, (128, 256, 512), doubling),
    ("bounded graded, relax", BOUNDED + GRADED, (32, 64, 128), lambda n: []),
    ("bounded graded, sequence 32, 64, ...", BOUNDED + GRADED, (64, 128, 256), doubling),
    ("bounded graded, sequence 32", BOUNDED + GRADED, (128, 256), lambda n: [32]),
    ("bounded (1 - 1e-8) graded, sequence 32, 64, ...", TIGHT + GRADED, (128,), doubling),
]


def timed(overrides, n, sequence):
    """The warm run of one mesh: its row, and the Simulation."""
    from fem_ribbon import logs
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    scene = load_scene(SCENE, list(QUIET) + list(overrides) + [
        f"mesh.elements={n}", f"mesh.sequence={sequence}"])
    with logs.quiet():
        first = run(scene, None)
        t0 = time.perf_counter()
        sim = run(scene, None, reuse=first)
    s = sim.summary
    return {"elements": n, "sequence": sequence, "dofs": s["dofs"],
            "energy_normalized": s["energy_normalized"],
            "solve_s": s["wall_time_s"]["solve"], "sequence_s": s["wall_time_s"].get("sequence", 0.0),
            "run_s": time.perf_counter() - t0, "first_solve_s": first.summary["wall_time_s"]["solve"],
            "relaxation_steps": s["start"]["relaxation"]["steps"],
            "newton_final": s["newton_iterations"],
            "stages": [{k: r[k] for k in ("elements", "relaxation_steps", "newton_iterations",
                                          "solve_s")} for r in s["start"].get("sequence", ())]}, sim


def reference():
    """The reference record and U of benchmarks/results/mobius_reference.json, or (without it)
    PROVISIONAL: the extrapolation of the uniform tanh meshes 32 ... 2048 (rate 2)."""
    path = ROOT / "benchmarks" / "results" / "mobius_reference.json"
    if path.exists():
        ref = json.loads(path.read_text())["reference"]
        return ref, ref["energy_normalized"]
    return {"provisional": "tanh uniform even, 32 ... 2048", "energy_normalized": PROVISIONAL}, PROVISIONAL


PROVISIONAL = 18.629634288


def main():
    from fem_ribbon import compat
    from fem_ribbon.stability import constrained_hessian_eigenvalues, stability_record
    compat.quiet_jit_logs()
    ref, U_ref = reference()
    record = {"width_over_length": 1.0 / 30.0, "target": TARGET, "reference": ref,
              "load_average_start": os.getloadavg(), "cpus": os.cpu_count(), "routes": []}
    best = None
    for label, overrides, meshes, sequence in ROUTES:
        rows = []
        for n in meshes:
            row, sim = timed(overrides, n, sequence(n))
            row["error"] = abs(row["energy_normalized"] / U_ref - 1.0)
            rows.append(row)
            print(f"{label:40s} N = {n:5d}: U = {row['energy_normalized']:.9f}, error "
                  f"{row['error']:.2e}, solve {row['solve_s']:.2f} s (sequence "
                  f"{row['sequence_s']:.2f} s; first run {row['first_solve_s']:.2f} s)", flush=True)
            if row["error"] <= TARGET and (best is None or row["solve_s"] < best[1]["solve_s"]):
                ev = np.asarray(constrained_hessian_eigenvalues(sim.solver))
                best = (label, dict(row), stability_record(ev))
        errs = [r["error"] for r in rows]
        rate = float(-np.polyfit(np.log(meshes), np.log(errs), 1)[0]) if len(rows) > 2 else None
        record["routes"].append({"route": label, "overrides": list(overrides), "rows": rows,
                                 "fitted_rate": rate})
    record["load_average_end"] = os.getloadavg()
    ref, U_ref = reference()  # written meanwhile by mobius_reference.py, if it was running
    record["reference"] = ref
    for route in record["routes"]:
        for row in route["rows"]:
            row["error"] = abs(row["energy_normalized"] / U_ref - 1.0)
    if best:
        best[1]["error"] = abs(best[1]["energy_normalized"] / U_ref - 1.0)
    if best:
        record["fastest_to_target"] = {"route": best[0], **best[1], "stability": best[2]}
        print(f"fastest to {TARGET:g}: {best[0]}, N = {best[1]['elements']}: solve "
              f"{best[1]['solve_s']:.2f} s, error {best[1]['error']:.1e}; constrained Hessian: "
              f"{best[2]['negative']} negative eigenvalues (lowest {best[2]['lowest_eigenvalues'][0]:.2e})")
    else:
        record["fastest_to_target"] = None
        print(f"no route reached {TARGET:g}")
    print(f"load average {record['load_average_start']} -> {record['load_average_end']} "
          f"on {record['cpus']} cores (shared machine)")
    write_results(ROOT / "benchmarks" / "results" / "mobius_speed.json", record)


if __name__ == "__main__":
    main()
