"""The flagship Möbius band before and after its switch to the accurate route (issue #10, #11).

The scene of `fem-ribbon demo` (fem_ribbon/scenes/mobius_band.toml) and the full demo
(demos/mobius/demo_mobius.py: both width scenes, stability at every step) on each route:
U's error at W/L = 1/30 against the mesh limit of benchmarks/results/mobius_reference.json,
the solve time and the whole run in one warm process (stability on, no files), the process
wall and CPU time of `fem-ribbon demo` and of the full demo, serially and on 2 MPI ranks,
whose printed bands must agree.  The routes are override lists on the scenes as they are now,
so "before" (the tanh slope on a uniform mesh, no sequence) is measured by the same code.
The machine is shared: every time is stated with the load average around it.

    .venv/bin/python benchmarks/mobius_flagship_route.py [--repeat 3] [--no-full]
"""
import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "fem_ribbon" / "scenes" / "mobius_band.toml"
DEMO = ROOT / "demos" / "mobius" / "demo_mobius.py"
REFERENCE = ROOT / "benchmarks" / "results" / "mobius_reference.json"
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
# the scenes' old discretisation, whatever the files say now
BEFORE = ["mesh.eta_slope=tanh", "mesh.grading=1", "mesh.sequence=[]"]
ROUTES = {  # label: overrides of fem_ribbon/scenes/mobius_band.toml
    "tanh uniform 64 (before)": BEFORE + ["mesh.elements=64"],
    "bounded uniform 64": ["mesh.grading=1", "mesh.sequence=[]", "mesh.elements=64"],
    "bounded graded 64": ["mesh.sequence=[]", "mesh.elements=64"],  # no sequence: relaxed on 64
    "bounded graded 64, sequence [32]": ["mesh.elements=64"],
    "bounded graded 128, sequence [32] (the scene)": [],
}
CLI_ROUTES = ("tanh uniform 64 (before)", "bounded graded 64, sequence [32]",
              "bounded graded 128, sequence [32] (the scene)")  # timed as processes too
FULL = {"tanh uniform 64 (before)": BEFORE, "bounded graded 64 (the scenes)": []}
PROBE = """
import json, sys, time
from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
scene = load_scene(sys.argv[1], json.loads(sys.argv[2]))
with logs.quiet():
    run(scene, None)  # the JIT cache filled, the process warm
    t0 = time.perf_counter()
    sim = run(scene, None)
    wall = time.perf_counter() - t0
s, r = sim.summary, sim.summary["observables"][-1]
print(json.dumps({"U": s["energy_normalized"], "solve_s": s["wall_time_s"]["solve"],
                  "run_s": wall, "dofs": s["dofs"], "negative": r.get("negative"),
                  "lowest_eigenvalue": r.get("lowest_eigenvalues", [None])[0],
                  "saddles_left": len(s["start"].get("saddles_left", [])),
                  "max_abs_eta_prime_w": r["max_abs_eta_prime_w"]}))
"""


def child(cmd, env=None):
    """(completed process, wall s, CPU s of it and its children, load before, load after)."""
    load0, cpu0 = os.getloadavg()[0], resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=dict(os.environ, PYTHONPATH=str(ROOT), **MPI_ENV, **(env or {})),
                       capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:6])}... failed: {r.stderr[-2000:]}")
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    return r, wall, cpu, load0, os.getloadavg()[0]


def mpi(ranks, cmd):
    return cmd if ranks == 1 else ["mpirun", "-n", str(ranks), "--oversubscribe"] + cmd


def in_process(overrides):
    """One warm run in a fresh process: U, solve and run time, the stability record."""
    r, *_ = child([sys.executable, "-c", PROBE, str(SCENE), json.dumps(overrides)])
    return json.loads(r.stdout.strip().splitlines()[-1])


def demo_block(stdout):
    """The result block `fem-ribbon demo` prints (U, Tw/Wr/Lk, stability)."""
    lines = stdout.splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("The elastic Möbius band"))
    return lines[start:start + 4]


def cli_demo(overrides, ranks):
    """One `fem-ribbon demo` process: wall, CPU, loads, the result block."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "fem_ribbon", "demo", "--out", out]
        cmd += [a for o in overrides for a in ("--set", o)]
        r, wall, cpu, l0, l1 = child(mpi(ranks, cmd))
    return {"wall_s": wall, "cpu_s": cpu, "load_before": l0, "load_after": l1,
            "block": demo_block(r.stdout)}


def full_demo(overrides, ranks):
    """One run of demos/mobius/demo_mobius.py: wall, CPU, loads, its table's first columns."""
    with tempfile.TemporaryDirectory() as out:
        r, wall, cpu, l0, l1 = child(mpi(ranks, [sys.executable, str(DEMO)] + overrides),
                                     {"FEM_RIBBON_DEMO_OUT": out})
    lines = r.stdout.splitlines()
    start = next(i for i, l in enumerate(lines) if l.lstrip().startswith("W/L"))
    table = [l.split()[:5] + l.split()[8:10] for l in lines[start + 1:]
             if l[:1] == " " and l.split()[0][0] == "0"]
    at = next(l for l in lines if l.startswith("W/L = 0.0333"))
    return {"wall_s": wall, "cpu_s": cpu, "load_before": l0, "load_after": l1,
            "bands": len(table), "table": table, "at_1_30": at,
            "saddles_left": r.stdout.count("left the saddle")}


def summarise(runs):
    walls, cpus = [r["wall_s"] for r in runs], [r["cpu_s"] for r in runs]
    return {"wall_min_s": min(walls), "wall_median_s": statistics.median(walls),
            "cpu_min_s": min(cpus), "cpu_median_s": statistics.median(cpus)}


def write_md(data, path):
    """A short table of the record: errors, in-process and process times, the full demo."""
    ref = data["reference_U"]
    lines = ["# The flagship Möbius band: before and after the accurate route", "",
             f"`benchmarks/mobius_flagship_route.py` ({Path(path).with_suffix('.json').name}), "
             f"{data['machine']['date']}, {data['machine']['cores']} cores, load average "
             f"{data['machine']['load_average_start'][0]:.1f} at the start and "
             f"{data['machine']['load_average_end'][0]:.1f} at the end: the machine was shared "
             "with other jobs, so every time is under that load (CPU times are the steadier "
             "measure; an MPI run's CPU includes its ranks' polling).  Reference "
             f"U = {ref['energy_normalized']:.7f} ± {ref['error_bar']:.1e} "
             "(benchmarks/results/mobius_reference.json).", "",
             "| route | elements | U | error | solve [s] | run [s] | negative | lowest eigenvalue "
             "| demo serial wall / CPU [s] | demo 2 ranks wall [s] | same block serial/MPI |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, rec in data["routes"].items():
        r, cli = rec["in_process"], rec["cli"]
        serial = (f"{cli['summary_1']['wall_min_s']:.1f} / {cli['summary_1']['cpu_min_s']:.2f}"
                  if "summary_1" in cli else "–")
        mpi = f"{cli['summary_2']['wall_min_s']:.1f}" if "summary_2" in cli else "–"
        same = cli.get("same_block_serial_and_mpi", "–")
        lines.append(f"| {label} | {r['dofs']} dofs | {r['U']:.7f} | {r['error']:.1e} | "
                     f"{r['solve_s']:.2f} | {r['run_s']:.2f} | {r['negative']} | "
                     f"{r['lowest_eigenvalue']:.2e} | {serial} | {mpi} | {same} |")
    lines += ["", "solve: wall_time_s.solve of the summary (relaxation, sequence, Newton); run: "
              "the whole simulation.run in a warm process (stability included, no files); demo: "
              "the `fem-ribbon demo` process with these --set overrides (minimum over the "
              "repeats)."]
    if data["full_demo"]:
        lines += ["", "The full demo (demos/mobius/demo_mobius.py: both width scenes, stability "
                  "at every step):", "", "| route | serial wall / CPU [s] | 2 ranks wall [s] | "
                  "bands | saddles left | same bands serial/MPI | at W/L = 1/30 |",
                  "|---|---|---|---|---|---|---|"]
        for label, rec in data["full_demo"].items():
            one, two = rec["1"], rec["2"]
            lines.append(f"| {label} | {one['wall_s']:.1f} / {one['cpu_s']:.1f} | "
                         f"{two['wall_s']:.1f} | {one['bands']} | {one['saddles_left']} | "
                         f"{rec['same_bands_serial_and_mpi']} | {one['at_1_30']} |")
    if data.get("notes"):
        lines += ["", "Notes:", ""] + [f"- {n}" for n in data["notes"]]
    Path(path).write_text("\n".join(lines) + "\n")
    print("written", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-full", action="store_true", help="skip the full demo")
    ap.add_argument("--out", default=str(ROOT / "benchmarks/results/mobius_flagship_route.json"))
    ap.add_argument("--report-only", action="store_true", help="only write the .md from --out")
    args = ap.parse_args()
    if args.report_only:
        return write_md(json.loads(Path(args.out).read_text()), Path(args.out).with_suffix(".md"))
    U_ref = json.loads(REFERENCE.read_text())["reference"]
    data = {"benchmark": "mobius_flagship_route", "scene": str(SCENE.relative_to(ROOT)),
            "reference_U": U_ref, "routes": {}, "full_demo": {},
            "machine": {"node": platform.node(), "cores": os.cpu_count(),
                        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
                        "load_average_start": os.getloadavg()}}
    out = Path(args.out)
    save = lambda: out.write_text(json.dumps(data, indent=1))  # after every measurement
    for label, over in ROUTES.items():
        rec = in_process(over)
        rec["error"] = abs(rec["U"] / U_ref["energy_normalized"] - 1.0)
        data["routes"][label] = {"overrides": over, "in_process": rec,
                                 "cli": {"1": [], "2": []}}
        print(f"{label}: U = {rec['U']:.8f}, error {rec['error']:.2e}, solve "
              f"{rec['solve_s']:.2f} s, run {rec['run_s']:.2f} s, negative {rec['negative']}, "
              f"lowest {rec['lowest_eigenvalue']:.3g}", flush=True)
        save()
    for _ in range(args.repeat):  # the routes alternate, so a load change hits them alike
        for label in CLI_ROUTES:
            for ranks in (1, 2):
                run = cli_demo(ROUTES[label], ranks)
                data["routes"][label]["cli"][str(ranks)].append(run)
                print(f"{label}, {ranks} rank(s): wall {run['wall_s']:.2f} s, CPU "
                      f"{run['cpu_s']:.2f} s (load {run['load_before']:.2f})", flush=True)
                save()
    for label in CLI_ROUTES:
        rec = data["routes"][label]
        for ranks in ("1", "2"):
            rec["cli"][f"summary_{ranks}"] = summarise(rec["cli"][ranks])
        blocks = [r["block"] for k in ("1", "2") for r in rec["cli"][k]]
        rec["cli"]["same_block_serial_and_mpi"] = all(b == blocks[0] for b in blocks)
    if not args.no_full:
        for label, over in FULL.items():
            runs = {str(n): full_demo(over, n) for n in (1, 2)}
            runs["same_bands_serial_and_mpi"] = runs["1"]["table"] == runs["2"]["table"]
            data["full_demo"][label] = dict(runs, overrides=over)
            save()
            print(f"full demo, {label}: serial {runs['1']['wall_s']:.1f} s, MPI "
                  f"{runs['2']['wall_s']:.1f} s, same bands {runs['same_bands_serial_and_mpi']}"
                  f"; {runs['1']['at_1_30']}", flush=True)
    data["machine"]["load_average_end"] = os.getloadavg()
    save()
    print("written", out)
    write_md(data, out.with_suffix(".md"))


if __name__ == "__main__":
    main()
