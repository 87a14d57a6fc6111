"""Issue #11: the planar reduction (model = "planar") against the 3D rod and Wunderlich's ribbon
on the elastica (demos/elastica/elastica.toml), at the same error.

For each model, the coarsest mesh (degree 3) whose max relative error along the whole path
against the closed form (P/P_E, Δ/L, w_mid/L at the computed end rotation, as tests/test_elastica)
is at most TARGET; then, on that mesh and on the demo's own 32 elements:

- warm: after a first run in this process (`simulation.run`, outputs off), the fastest of
  REPEATS runs' wall time (Formulation built again, forms from the JIT cache) with its Newton
  solve time, and the fastest of REPEATS runs reusing a formulation (`run(..., reuse=)`: no
  form built, as a sweep's next case);
- process: the whole `fem-ribbon run` command with outputs off (xdmf, picture, plots), run
  once to fill the JIT cache and then REPEATS times; the fastest.

The rod is the scene `auto` used to pick (B1 = D W, B2 = D W (L/W)², C = 2 D W): the ribbon's
own discrete equilibrium here (tests/test_model_choice).  Prints the figures and writes
benchmarks/results/planar_speed.json, with the machine's load (the 2 cores are shared).

    PYTHONPATH=$PWD python benchmarks/planar_speed.py [--quick]
"""
import copy
import json
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from common import write_results  # noqa: E402

SCENE = ROOT / "demos" / "elastica" / "elastica.toml"
TARGET = 1e-6
MESHES = (8, 12, 16, 24, 32, 48)
MODELS = ("planar", "rod", "wunderlich")
REPEATS = 3
QUANTITIES = ("P_over_PE", "Delta_over_L", "deflection_over_L")
OFF = {"xdmf": False, "picture": False, "plots": []}


def scene_dict(model, n):
    """The elastica demo's scene file as a dict, for `model` on n elements, outputs off."""
    from fem_ribbon.scene import scene_from_dict
    d = tomllib.loads(SCENE.read_text())
    d["mesh"] = dict(d["mesh"], elements=n)
    d["output"] = dict(d["output"], **OFF)
    if model == "wunderlich":
        return d
    planar = scene_from_dict(dict(copy.deepcopy(d), model="planar")).as_dict()
    return dict(planar, model=model)  # the rod: the same [rod] table, B1 = D W


def solve(model, n, reuse=None):
    """({max relative error along the path, wall time [s], solve time [s], dofs, Newton
    iterations, energy}, the Simulation); `reuse`: a previous Simulation whose formulation,
    solver and sampler the run retargets (simulation.run)."""
    from fem_ribbon import logs
    from fem_ribbon.scene import scene_from_dict
    from fem_ribbon.simulation import run
    scene = scene_from_dict(scene_dict(model, n))
    t0 = time.perf_counter()
    with logs.quiet():
        sim = run(scene, None, reuse=reuse)
    wall = time.perf_counter() - t0
    s = sim.summary
    err = max(abs(o[q] / o[q + "_exact"] - 1.0) for o in s["observables"] for q in QUANTITIES)
    return {"error": err, "wall_s": wall, "solve_s": s["wall_time_s"]["solve"],
            "dofs": s["dofs"], "newton_iterations": s["newton_iterations"],
            "energy": s["energy"]}, sim


def warm(model, n, repeats):
    """The fastest of `repeats` runs after a first in this process (each a new formulation,
    its forms from the JIT cache), and the fastest of `repeats` runs reusing a formulation
    (no form built: a sweep's next case).  The fastest: the 2 cores are shared."""
    first, sim = solve(model, n)
    fresh = min((solve(model, n)[0] for _ in range(repeats)), key=lambda r: r["wall_s"])
    reused = min((solve(model, n, reuse=sim)[0] for _ in range(repeats)),
                 key=lambda r: r["wall_s"])
    fresh["reused_wall_s"], fresh["reused_solve_s"] = reused["wall_s"], reused["solve_s"]
    return fresh


def overrides(model, n):
    """The `--set` overrides of `fem-ribbon run` on the demo file for scene_dict(model, n)."""
    out = [f"model={model}", f"mesh.elements={n}", "output.xdmf=false", "output.picture=false",
           "output.plots=[]"]
    if model == "rod":
        rod = scene_dict(model, n)["rod"]
        out += [f"rod.bending_stiffness={list(rod['bending_stiffness'])!r}",
                f"rod.twisting_stiffness={rod['twisting_stiffness']!r}"]
    return out


def process_time(model, n, repeats):
    """Fastest wall time [s] of the whole `fem-ribbon run` (the first run fills the cache)."""
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "fem_ribbon", "run", str(SCENE), "--out", tmp]
        for o in overrides(model, n):
            cmd += ["--set", o]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        for i in range(repeats + 1):
            t0 = time.perf_counter()
            r = subprocess.run(cmd, env=env, capture_output=True, text=True)
            if r.returncode != 0:
                raise RuntimeError(r.stdout[-2000:] + r.stderr[-2000:])
            if i:
                times.append(time.perf_counter() - t0)
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    return min(times), summary["energy"]


def main(quick=False):
    repeats = 1 if quick else REPEATS
    meshes = MESHES[:4] if quick else MESHES
    load = os.getloadavg()
    rows, chosen = {}, {}
    for model in MODELS:
        rows[model] = []
        for n in meshes:
            r = dict(solve(model, n)[0], elements=n)
            rows[model].append(r)
            print(f"{model:10s} N = {n:3d}: error {r['error']:.3e}, {r['dofs']} dofs")
            if r["error"] <= TARGET:
                chosen[model] = n
                break
    out = {"target_error": TARGET, "degree": 3, "scene": str(SCENE.relative_to(ROOT)),
           "load_average_before": load, "cpus": os.cpu_count(), "meshes": rows, "runs": {}}
    for label, mesh_of in (("same_error", chosen), ("demo_mesh_32", {m: 32 for m in MODELS})):
        runs = {}
        for model in MODELS:
            n = mesh_of.get(model)
            if n is None:
                continue
            w = warm(model, n, repeats)
            w["process_s"], energy = process_time(model, n, repeats)
            # the command ran the same scene as this process
            assert abs(energy / w["energy"] - 1.0) < 1e-9, (model, energy, w["energy"])
            w["elements"] = n
            runs[model] = w
        base = runs.get("planar")
        for model, w in runs.items():
            if base:
                w["speedup_warm_wall"] = w["wall_s"] / base["wall_s"]
                w["speedup_solve"] = w["solve_s"] / base["solve_s"]
                w["speedup_process"] = w["process_s"] / base["process_s"]
                w["speedup_reused_wall"] = w["reused_wall_s"] / base["reused_wall_s"]
            print(f"[{label}] {model:10s} N = {w['elements']:3d}: error {w['error']:.2e}, "
                  f"warm run {w['wall_s']:.3f} s (solve {w['solve_s']:.3f} s), process "
                  f"{w['process_s']:.2f} s, reused {w['reused_wall_s']:.3f} s; "
                  f"x{w.get('speedup_warm_wall', 1):.2f} warm, "
                  f"x{w.get('speedup_reused_wall', 1):.2f} reused, "
                  f"x{w.get('speedup_solve', 1):.2f} solve, x{w.get('speedup_process', 1):.2f} "
                  "process against planar")
        out["runs"][label] = runs
    out["load_average_after"] = os.getloadavg()
    write_results(HERE / "results" / "planar_speed.json", out)
    return out


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
