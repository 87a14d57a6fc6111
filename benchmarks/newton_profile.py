"""Where a warm Newton solve spends its time (issue #11), for one or more source trees.

For each case (elastica P3 and P2 on 32 elements, the twisted strip, the Möbius demo scene)
a child process per tree runs the scene once (forms compiled, JIT cache warm) and then
`--repeat` times more with simulation.run(reuse=...) (no form built): the warm solve time
(summary wall_time_s.solve), the run's wall and CPU time, the Newton iterations, and from
PETSc's log the time and count of the residual and Jacobian evaluations, the LU
factorizations (symbolic and numeric), the triangular solves and the line search, with the
Jacobian's stored entries and MUMPS's factor entries; best of the repeats.  The trees run
alternately, case by case, so both see the same machine load (the 1-minute load average is
recorded with each measurement).  Then the process times of `python -c "import
fem_ribbon.simulation"` and of `fem-ribbon run demos/elastica/elastica.toml` with outputs off,
best of `--repeat`, alternately too.  Each tree is imported from its own folder (PYTHONPATH).

    .venv/bin/python benchmarks/newton_profile.py --tree before=/path/to/old/checkout \\
        --tree after=. [--repeat 3] [--cases elastica_P3,...] [--out FILE]
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASES = {  # name: (scene relative to the tree, overrides)
    "elastica_P3_32": ("demos/elastica/elastica.toml", ["mesh.elements=32", "mesh.degree=3"]),
    "elastica_P2_32": ("demos/elastica/elastica.toml", ["mesh.elements=32", "mesh.degree=2"]),
    "twisted_strip": ("demos/twisted_strip/twisted_strip.toml", []),
    "mobius_demo": ("fem_ribbon/scenes/mobius_band.toml", []),
}
EVENTS = ("SNESSolve", "SNESFunctionEval", "SNESJacobianEval", "SNESLineSearch", "PCSetUp",
          "MatLUFactorSym", "MatLUFactorNum", "MatSolve", "KSPSolve")
ELASTICA_CLI = ["run", "demos/elastica/elastica.toml", "--set", "output.picture=false",
                "--set", "output.xdmf=false"]


def load():
    """The 1-minute load average (the machine is shared: every time is under this load)."""
    return os.getloadavg()[0]


def child(case, repeat):
    """In the tree's process: the case's warm runs, as one JSON line on stdout."""
    from petsc4py import PETSc
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    path, overrides = CASES[case]
    scene = load_scene(path, overrides)
    quiet = lambda *a: None
    PETSc.Log.begin()
    t0 = time.perf_counter()
    sim = run(scene, None, report=quiet)
    first = time.perf_counter() - t0
    runs = []
    for _ in range(repeat):
        before = {e: PETSc.Log.Event(e).getPerfInfo() for e in EVENTS}
        t0, c0, l0 = time.perf_counter(), time.process_time(), load()
        again = run(scene, None, report=quiet, reuse=sim)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        events = {}
        for e in EVENTS:
            info = PETSc.Log.Event(e).getPerfInfo()
            events[e] = {"count": int(info["count"] - before[e]["count"]),
                         "time_s": info["time"] - before[e]["time"]}
        s = again.summary
        runs.append({"solve_s": s["wall_time_s"]["solve"], "run_wall_s": wall, "run_cpu_s": cpu,
                     "load_1min": l0, "newton_iterations": s["newton_iterations"],
                     "events": events})
        sim = again
    A = sim.solver.A
    try:
        factor = sim.solver.snes.getKSP().getPC().getFactorMatrix().getMumpsInfog(29)
    except PETSc.Error:
        factor = None
    best = min(runs, key=lambda r: r["solve_s"])
    s = sim.summary
    print(json.dumps({
        "case": case, "scene": path, "overrides": overrides, "dofs": s["dofs"],
        "quadrature_degree": sim.formulation.quadrature_degree,
        "jacobian_stored_entries": int(A.getInfo()["nz_used"]), "mumps_factor_entries": factor,
        "first_run_s": first, "best": best, "solve_s_all": [r["solve_s"] for r in runs],
        "energy": s["energy"], "converged": s["converged"],
        "last_observables": {k: v for k, v in s["observables"][-1].items()
                             if isinstance(v, float)}}))


def in_tree(tree, args, timeout=3600):
    """Run this script (or a command) with PYTHONPATH = tree, from the tree; (stdout, wall)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable] + args, cwd=tree, env=env, capture_output=True,
                       text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{args} in {tree} failed: {r.stderr[-2000:]}")
    return r.stdout, wall


def process_times(trees, repeat):
    """Best-of-`repeat` wall times of the import and of the elastica run, trees alternating."""
    out = {label: {"import_s": [], "elastica_run_s": [], "load_1min": []} for label in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeat):
            for label, tree in trees.items():
                out[label]["load_1min"].append(load())
                out[label]["import_s"].append(
                    in_tree(tree, ["-c", "import fem_ribbon.simulation"])[1])
                out[label]["elastica_run_s"].append(in_tree(
                    tree, ["-m", "fem_ribbon"] + ELASTICA_CLI + ["--out", str(Path(tmp) / label)])[1])
    for r in out.values():
        r["import_best_s"], r["elastica_run_best_s"] = min(r["import_s"]), min(r["elastica_run_s"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tree", action="append", default=[], metavar="LABEL=PATH",
                    help="a source tree to measure (default: after=this checkout)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--no-process", action="store_true", help="skip the process timings")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "newton_profile.json"))
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args.child, args.repeat)
    trees = dict(t.split("=", 1) for t in args.tree) or {"after": str(ROOT)}
    trees = {k: str(Path(v).resolve()) for k, v in trees.items()}
    record = {"benchmark": "newton_profile", "machine": platform.node(), "cpus": os.cpu_count(),
              "python": platform.python_version(), "trees": trees, "repeat": args.repeat,
              "load_at_start": list(os.getloadavg()), "cases": {}}
    script = str(Path(__file__).resolve())
    for case in args.cases.split(","):
        record["cases"][case] = {}
        for label, tree in trees.items():
            stdout, wall = in_tree(tree, [script, "--child", case, "--repeat", str(args.repeat)])
            row = json.loads(stdout.strip().splitlines()[-1])
            row["process_wall_s"] = wall
            record["cases"][case][label] = row
            b = row["best"]
            print(f"{case:15s} {label:7s} dofs {row['dofs']:5d}  warm solve {b['solve_s']:.3f} s "
                  f"(all {', '.join(f'{t:.3f}' for t in row['solve_s_all'])})  Newton "
                  f"{b['newton_iterations']}  LU {b['events']['MatLUFactorNum']['time_s']:.3f} s / "
                  f"{b['events']['MatLUFactorNum']['count']}  J "
                  f"{b['events']['SNESJacobianEval']['time_s']:.3f} s  load {b['load_1min']:.2f}",
                  flush=True)
    if not args.no_process:
        record["process"] = process_times(trees, args.repeat)
        for label, r in record["process"].items():
            print(f"process {label}: import {r['import_best_s']:.2f} s, elastica run (outputs "
                  f"off) {r['elastica_run_best_s']:.2f} s, load {r['load_1min']}", flush=True)
    record["load_at_end"] = list(os.getloadavg())
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(record, indent=2) + "\n")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
