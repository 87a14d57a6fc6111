"""Reference energy of the Möbius band at W/L = 1/30 (Wunderlich): U = 2E/(D W) in the mesh limit.

About 10 minutes.  Four mesh sequences of fem_ribbon/scenes/mobius_band.toml (P2, strain
penalty 10), each one run with mesh.sequence (fem_ribbon.sequence: the Ritz start relaxed on
the coarsest mesh, each doubled mesh solved by Newton from the previous equilibrium), so every
mesh's U is an equilibrium of that mesh:

- "tanh uniform even": eta_slope = "tanh", N = 32 ... 2048: the flat point on a vertex (the
  symmetric band: on a uniform mesh a saddle, one negative eigenvalue);
- "tanh uniform odd": N = 31 ... 2047: the flat point mid-element (the discrete minimum's
  position on a uniform mesh), so the saddle and the minimum each get their own limit;
- "bounded graded": eta_slope = "bounded" (eta' W = 2u, |u| <= 1 - 1e-8), mesh graded with
  power 2 towards the flat point S = L/2, N = 32 ... 512;
- "bounded uniform": the same slope on uniform meshes, N = 32 ... 512.

Per sequence: the rate p fitted (np.polyfit) to log |U(N) − U(N/2)| against log N over the
three finest differences, and two Richardson extrapolations with that p, from the finest pair
and from the next pair; their difference is that sequence's error bar.  The reference is the
extrapolation of the sequence with the smallest error bar; its stated error bar is the
largest distance between the extrapolations of the sequences (all four must agree).  Written
to benchmarks/results/mobius_reference.json.

    .venv/bin/python benchmarks/mobius_reference.py
"""
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import write_results  # noqa: E402

SCENE = ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml"
HALF_L = np.pi  # the flat point S = L/2 (L = 2 pi)
BOUNDED = ("mesh.eta_slope=bounded", "mesh.slope_bound=0.99999999")  # the box barely binds
GRADED = (f"mesh.refine_at={HALF_L}", "mesh.grading=2")
# the scene's own keys are the bounded graded route: every sequence names its slope and mesh
TANH, UNIFORM = ("mesh.eta_slope=tanh",), ("mesh.grading=1",)
QUIET = ("output.stability=false", "output.picture=false", "output.xdmf=false",
         'output.observables=["energy", "symmetry"]')
SEQUENCES = {
    "tanh uniform even": (TANH + UNIFORM, [32 * 2**k for k in range(7)]),
    "tanh uniform odd": (TANH + UNIFORM, [32 * 2**k - 1 for k in range(7)]),
    "bounded graded": (BOUNDED + GRADED, [32 * 2**k for k in range(5)]),
    "bounded uniform": (BOUNDED + UNIFORM, [32 * 2**k for k in range(5)]),
}


def solve_sequence(overrides, meshes):
    """U on every mesh of one sequence: one run on the finest, the others its mesh.sequence."""
    from fem_ribbon import logs
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    scene = load_scene(SCENE, list(QUIET) + list(overrides) + [
        f"mesh.elements={meshes[-1]}", f"mesh.sequence={list(meshes[:-1])}"])
    t0 = time.perf_counter()
    with logs.quiet():
        sim = run(scene, None)
    s = sim.summary
    stages = s["start"]["sequence"]
    rows = [{"elements": r["elements"], "energy_normalized": r["energy_normalized"],
             "newton_iterations": r["newton_iterations"], "relaxation_steps": r["relaxation_steps"]}
            for r in stages]
    obs = s["observables"][-1]
    rows.append({"elements": meshes[-1], "energy_normalized": s["energy_normalized"],
                 "start": s["start"]["relaxation"]["message"],  # its Newton solve is the start's
                 "relaxation_steps": s["start"]["relaxation"]["steps"],
                 "symmetry_misfit": obs.get("symmetry_misfit"),
                 "max_abs_eta_prime_w": obs.get("max_abs_eta_prime_w")})
    return rows, time.perf_counter() - t0


def richardson(rows):
    """The fitted rate and the extrapolations from the finest pair and from the pair below."""
    N = np.array([r["elements"] for r in rows], float)
    U = np.array([r["energy_normalized"] for r in rows])
    d = np.abs(np.diff(U))
    rate = float(-np.polyfit(np.log(N[-3:]), np.log(d[-3:]), 1)[0])
    extrapolate = lambda i: float(U[i] + (U[i] - U[i - 1]) / ((N[i] / N[i - 1]) ** rate - 1.0))
    fine, below = extrapolate(len(U) - 1), extrapolate(len(U) - 2)
    return {"rate": rate, "rates_of_differences": (-np.diff(np.log(d)) / np.diff(np.log(N[1:]))).tolist(),
            "extrapolated": fine, "extrapolated_from_pair_below": below,
            "error_bar": abs(fine - below)}


def main():
    from fem_ribbon import compat
    compat.quiet_jit_logs()
    record = {"width_over_length": 1.0 / 30.0, "scene": str(SCENE.relative_to(ROOT)),
              "sequences": {}}
    for name, (overrides, meshes) in SEQUENCES.items():
        rows, wall = solve_sequence(overrides, meshes)
        fit = richardson(rows)
        record["sequences"][name] = {"overrides": list(overrides), "rows": rows,
                                     "wall_time_s": wall, **fit}
        print(f"{name}: U = {[round(r['energy_normalized'], 9) for r in rows]}; rate "
              f"{fit['rate']:.2f}; U_inf {fit['extrapolated']:.9f} (pair below "
              f"{fit['extrapolated_from_pair_below']:.9f}); {wall:.0f} s", flush=True)
    seqs = record["sequences"]
    best = min(seqs, key=lambda k: seqs[k]["error_bar"])
    values = [v["extrapolated"] for v in seqs.values()]
    U_ref = seqs[best]["extrapolated"]
    spread = max(abs(v - U_ref) for v in values)
    bar = max(spread, seqs[best]["error_bar"])
    record["reference"] = {"energy_normalized": U_ref, "U_over_pi": U_ref / np.pi,
                           "from": best, "error_bar": bar, "relative_error_bar": bar / U_ref}
    print(f"reference U = {U_ref:.9f} (U/pi = {U_ref / np.pi:.8f}) from '{best}', error bar "
          f"{bar:.2e} ({bar / U_ref:.1e} relative: the largest distance of the four "
          "extrapolations)")
    write_results(ROOT / "benchmarks" / "results" / "mobius_reference.json", record)


if __name__ == "__main__":
    main()
