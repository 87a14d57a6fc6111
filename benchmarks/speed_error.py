"""Speed against error (issue #11): the elastica, the helix, the twisted strip and the Möbius
band at W/L = 1/30, error against elements, degree, dofs and wall time.

For every case and discretisation (degree, and for the Möbius band a graded mesh) and mesh:
the run once in this process with the JIT cache warm (its JIT time is the cached one), then
again with simulation.run(reuse=...) (no form built or compiled: the warm solve time).  The
JIT time with an empty cache is measured for one discretisation per case (the scene's degree) in a child process with
XDG_CACHE_HOME set to an empty folder.  Errors: against the closed form (elastica elliptic
integrals along the whole path; helix centre-line), or, for the twisted strip's energy and the
Möbius band's U = 2E/(D W), against the Richardson extrapolation of the finest meshes of one
discretisation (stated as such in the output).  Independent reference solvers (scipy
solve_bvp) for the elastica (fem_ribbon.reference.pinned_elastica) and the twisted strip
(fem_ribbon.reference.wunderlich_bvp) are timed at several tolerances, their errors taken
against the same truth.  Also the process wall time of `fem-ribbon run` on the elastica with
and without outputs.  Writes benchmarks/results/speed_error.json, PNG plots and
docs/performance.md (--out-dir and --doc move them).

    .venv/bin/python benchmarks/speed_error.py [--quick] [--cases elastica,helix,...]
"""
import argparse
import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import MOBIUS_QUICK, MOBIUS_SCENE, MOBIUS_TANH  # noqa: E402

ELASTICA = ROOT / "demos" / "elastica" / "elastica.toml"
HELIX = ROOT / "fem_ribbon" / "scenes" / "helical_ribbon.toml"
TWISTED = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"
ELASTICA_Q = ("P_over_PE", "Delta_over_L", "deflection_over_L")
TARGETS = (1e-4, 1e-6, 1e-8)
PUBLISHED_MOBIUS_U_OVER_PI = 5.93  # Starostin & van der Heijden, W/L = 1/30 (their figure)
HALF_L = 3.141592653589793  # the Möbius band's flat point, S = L/2 with L = 2 pi


@dataclasses.dataclass
class Disc:
    """A discretisation choice: label, scene overrides, meshes (full and quick)."""
    label: str
    degree: int
    overrides: tuple
    meshes: tuple
    quick: tuple = ()


@dataclasses.dataclass
class Case:
    """A benchmark case: scene, discretisations, what is measured and against what truth."""
    name: str
    scene: Path
    base: tuple
    discs: tuple
    truth: str            # "closed form" or "richardson"
    quantity: str         # what the error measures
    reference_disc: str = ""  # the discretisation whose finest meshes give the Richardson value
    cold_disc: str = "P2"     # the one whose JIT is also timed with an empty cache (~1 min each)


CASES = {
    "elastica": Case(
        "elastica", ELASTICA, (),
        (Disc("P1", 1, (), (64, 128, 256)), Disc("P2", 2, (), (32, 64, 128)),
         Disc("P3", 3, (), (16, 32, 64), (16, 32)),
         # the planar reduction (x in the plane, one angle: fem_ribbon.planar) of the same scene
         Disc("planar P2", 2, ("model=planar",), (8, 16, 32)),
         Disc("planar P3", 3, ("model=planar",), (8, 16, 32))),
        "closed form", "max relative error of P/P_E, Delta/L, w_mid/L over the 12-step path "
        "(closed form at the computed end rotation)", cold_disc="P3"),
    "helix": Case(
        "helix", HELIX, (),
        (Disc("P1", 1, (), (16, 32, 64, 128), (16, 32, 64)),
         Disc("P2", 2, (), (8, 16, 32, 64), (8, 16, 32)),
         Disc("P3", 3, (), (4, 8, 16, 32))),
        "closed form", "max |x - x_helix| / L at 1001 stations"),
    "twisted_strip": Case(
        "twisted_strip", TWISTED, (),
        (Disc("P1", 1, (), (32, 64, 128, 256)), Disc("P2", 2, (), (16, 32, 64, 128)),
         Disc("P3", 3, (), (16, 32, 64, 128))),
        "richardson", "relative error of the energy E", "P3", "P3"),
    "mobius": Case(
        # P2 and P2 graded: the tanh slope (MOBIUS_TANH); the bounded route names its own keys
        "mobius", MOBIUS_SCENE, tuple(MOBIUS_QUICK + MOBIUS_TANH),
        # no P3: mesh.eta_slope = "tanh" needs degree <= 2; at P3 eta' crossed |eta' W| = 2
        # between the collocation points and U fell below the P2 limit (results/mobius_p3.md)
        (Disc("P2", 2, (), (64, 128, 256, 512)),
         Disc("P2 graded", 2, (f"mesh.refine_at={HALF_L}", "mesh.grading=2"), (32, 64, 128)),
         # the route of benchmarks/results/mobius_speed.md: the bounded slope (order 4 graded),
         # graded at the flat point, the start relaxed on 32 elements (mesh.sequence)
         Disc("P2 bounded graded seq", 2, ("mesh.eta_slope=bounded", "mesh.slope_bound=0.999999",
                                          f"mesh.refine_at={HALF_L}", "mesh.grading=2",
                                          "mesh.sequence=[32]"), (64, 128, 256))),
        "richardson", "relative error of U = 2E/(D W), relaxed from the Ritz start",
        "P2 bounded graded seq"),
}


def overrides(case, disc, n):
    return list(case.base) + list(disc.overrides) + [f"mesh.elements={n}",
                                                      f"mesh.degree={disc.degree}"]


def measure(case, sim):
    """(the error against a closed form, or the value to extrapolate) of a converged run."""
    s = sim.summary
    if case.name == "elastica":
        return max(abs(o[q] / o[q + "_exact"] - 1.0) for o in s["observables"] for q in ELASTICA_Q)
    if case.name == "helix":
        from fem_ribbon import exact
        S = np.linspace(0.0, 1.0, 1001)
        h = exact.ribbon_helix_wrench(3.0, 0.5, 1.0, 0.05)  # the scene's wrench comes from these
        x = exact.helix_frame(h["omega"], S)[0].T
        return float(np.max(np.abs(sim.sampler.at(S, names=("x", "q"))["x"] - x)))
    if case.name == "twisted_strip":
        return s["energy"]
    return s["energy_normalized"]


def solve_row(case, disc, n, keep=False):
    """One mesh: a fresh run (warm JIT cache) and a run reusing its forms; the row."""
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    from fem_ribbon.solver import SolveFailure
    scene = load_scene(case.scene, overrides(case, disc, n))
    row = {"case": case.name, "disc": disc.label, "degree": disc.degree, "elements": n}
    try:
        t0 = time.perf_counter()
        sim = run(scene, None)
        first = time.perf_counter() - t0
        t0 = time.perf_counter()
        again = run(scene, None, reuse=sim)
        warm = time.perf_counter() - t0
    except SolveFailure as failure:
        row.update(failed=str(failure)[:300], dofs=failure.simulation.summary["dofs"])
        print(f"{case.name} {disc.label} N={n}: FAILED {row['failed'][:100]}", flush=True)
        return row, None
    s, w = sim.summary, again.summary
    row.update(dofs=s["dofs"], value=measure(case, again),
               newton_iterations=w["newton_iterations"], jit_cached_s=s["wall_time_s"]["jit"],
               solve_first_s=s["wall_time_s"]["solve"], run_first_s=first,
               solve_s=w["wall_time_s"]["solve"], run_s=warm, reused=w["wall_time_s"]["jit"] == 0.0)
    print(f"{case.name} {disc.label} N={n} dofs={row['dofs']} value={row['value']:.10g} "
          f"solve={row['solve_s']:.3f}s run={warm:.3f}s jit(cached)={row['jit_cached_s']:.2f}s",
          flush=True)
    return row, (again if keep else None)


def richardson(rows):
    """Extrapolated value from the three finest converged meshes (ratio 2): (value, rate)."""
    good = sorted((r for r in rows if "value" in r), key=lambda r: r["elements"])[-3:]
    if len(good) < 3:
        return None, None
    v = [r["value"] for r in good]
    ratio = good[2]["elements"] / good[1]["elements"]
    rate = float(np.log(abs(v[1] - v[0]) / abs(v[2] - v[1])) / np.log(ratio))
    return float(v[2] + (v[2] - v[1]) / (ratio**rate - 1.0)), rate


def fitted_rate(rows):
    """-slope of log error against log N over the converged meshes (np.polyfit)."""
    good = [r for r in rows if r.get("error") and r["error"] > 0]
    if len(good) < 2:
        return None
    return float(-np.polyfit(np.log([r["elements"] for r in good]),
                             np.log([r["error"] for r in good]), 1)[0])


def cold_jit(case, disc, n):
    """JIT and process wall time of one run in a child process with an empty JIT cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, XDG_CACHE_HOME=cache, PYTHONPATH=str(ROOT))
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, __file__, "--probe", case.name, disc.label, str(n)],
                           env=env, capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t0
    if r.returncode != 0:
        return {"failed": r.stderr[-500:]}
    out = json.loads(r.stdout.strip().splitlines()[-1])
    out["process_wall_s"] = wall
    print(f"{case.name} {disc.label}: JIT with an empty cache {out['jit_s']:.1f} s "
          f"(process {wall:.1f} s)", flush=True)
    return out


def probe(name, label, n):
    """Child of cold_jit: one run, its JIT and solve times as a JSON line."""
    from fem_ribbon.scene import load_scene
    from fem_ribbon.simulation import run
    case = CASES[name]
    disc = next(d for d in case.discs if d.label == label)
    s = run(load_scene(case.scene, overrides(case, disc, n)), None).summary
    print(json.dumps({"jit_s": s["wall_time_s"]["jit"], "solve_s": s["wall_time_s"]["solve"],
                      "elements": n}))


# -- independent reference solvers -------------------------------------------------------

def elastica_bvp(tols):
    """solve_bvp along the same 12 shortenings: error against the closed form and time."""
    from fem_ribbon import exact
    from fem_ribbon.reference.pinned_elastica import pinned_path
    shortenings = [1.25 * i / 12 for i in range(1, 13)]
    rows = []
    for tol in tols:
        t0 = time.perf_counter()
        try:
            path = pinned_path(shortenings, tol)
        except RuntimeError as err:
            rows.append({"tol": tol, "failed": str(err)})
            continue
        dt = time.perf_counter() - t0
        err = max(abs(p[q] / exact.elastica_pinned(p["alpha"])[q] - 1.0)
                  for p in path for q in ELASTICA_Q)
        rows.append({"tol": tol, "error": err, "time_s": dt, "nodes": path[-1]["nodes"]})
        print(f"elastica solve_bvp tol={tol:g}: error {err:.2e}, {dt:.2f} s", flush=True)
    return rows


def twisted_bvp(sim, tols, reference):
    """solve_bvp on the Wunderlich equations from an FE guess: energy error and time."""
    from fem_ribbon.reference.compare import bvp_from_simulation
    rows = []
    for tol in tols:
        t0 = time.perf_counter()
        try:
            ref, _ = bvp_from_simulation(sim, tol)
        except RuntimeError as err:
            rows.append({"tol": tol, "failed": str(err)[:300]})
            continue
        dt = time.perf_counter() - t0
        rows.append({"tol": tol, "energy": ref.energy, "error": abs(ref.energy / reference - 1.0),
                     "time_s": dt, "nodes": ref.n_nodes})
        print(f"twisted strip solve_bvp tol={tol:g}: E={ref.energy:.12f} error "
              f"{rows[-1]['error']:.2e}, {dt:.2f} s", flush=True)
    return rows


# -- the CLI's process wall time -------------------------------------------------------

def cli_wall(elements, degree, repeats, sets=()):
    """Wall time of `fem-ribbon run` on the elastica (warm cache), outputs on and off; `sets`:
    the discretisation's own --set overrides (e.g. model=planar)."""
    out = {}
    for label, extra in (("with picture and XDMF", []),
                         ("outputs off", ["--set", "output.picture=false",
                                          "--set", "output.xdmf=false"])):
        walls = []
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as d:
                cmd = [sys.executable, "-m", "fem_ribbon", "run", str(ELASTICA), "--out", d,
                       "--set", f"mesh.elements={elements}", "--set", f"mesh.degree={degree}"]
                cmd += [a for s in sets for a in ("--set", s)]
                t0 = time.perf_counter()
                r = subprocess.run(cmd + extra, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                                   capture_output=True, text=True, cwd=ROOT)
                walls.append(time.perf_counter() - t0)
                if r.returncode != 0:
                    raise RuntimeError(f"fem-ribbon run failed: {r.stderr[-1000:]}")
                files = sorted(p.name for p in Path(d).iterdir())
        out[label] = {"wall_s": walls, "min_s": min(walls), "median_s": statistics.median(walls),
                      "files": files}
        print(f"fem-ribbon run elastica {elements} P{degree}, {label}: min {min(walls):.2f} s, "
              f"median {statistics.median(walls):.2f} s", flush=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import fem_ribbon.simulation"],
                   env=dict(os.environ, PYTHONPATH=str(ROOT)), check=True, cwd=ROOT)
    out["import_fem_ribbon_simulation_s"] = time.perf_counter() - t0
    out["elements"], out["degree"], out["sets"] = elements, degree, list(sets)
    return out


# -- the machine --------------------------------------------------------------------------

def machine():
    import dolfinx
    from petsc4py import PETSc
    model = next((l.split(":", 1)[1].strip() for l in subprocess.run(
        ["lscpu"], capture_output=True, text=True).stdout.splitlines()
        if l.startswith("Model name")), platform.processor())
    return {"cpu_model": model, "cores": os.cpu_count(), "load_average_start": os.getloadavg(),
            "node": platform.node(), "python": platform.python_version(),
            "dolfinx": dolfinx.__version__,
            "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
            "date": time.strftime("%Y-%m-%d %H:%M:%S %Z")}


# -- the whole benchmark ------------------------------------------------------------------

def run_case(case, quick, cold):
    """Every discretisation and mesh of one case, its errors, rates and reference solver."""
    rows, jit, kept = [], {}, {}
    for disc in case.discs:
        meshes = disc.quick if quick else disc.meshes
        if not meshes:
            continue
        if cold and disc.label == case.cold_disc:
            jit[disc.label] = cold_jit(case, disc, meshes[0])
        if not quick:  # fills the cache if the forms are new to it
            solve_row(case, disc, meshes[0])
        for n in meshes:
            keep = case.name == "twisted_strip" and disc.label == "P3" and n == meshes[0]
            row, sim = solve_row(case, disc, n, keep)
            rows.append(row)
            if sim is not None:
                kept["guess"] = sim
    record = {"quantity": case.quantity, "truth": case.truth, "rows": rows, "jit_empty_cache": jit}
    if case.truth == "richardson":
        extrap = {}
        for disc in case.discs:
            v, p = richardson([r for r in rows if r["disc"] == disc.label])
            if v is not None:
                extrap[disc.label] = {"value": v, "rate_of_differences": p}
        ref = extrap.get(case.reference_disc) or next(iter(extrap.values()), None)
        if ref is None:  # quick mode: the finest run stands in (stated)
            finest = max((r for r in rows if "value" in r), key=lambda r: r["dofs"])
            ref = {"value": finest["value"], "rate_of_differences": None, "finest_only": True}
        record["reference"] = dict(ref, source=f"Richardson extrapolation of the three finest "
                                   f"{case.reference_disc} meshes", all=extrap)
        for r in rows:
            if "value" in r:
                r["error"] = abs(r["value"] / ref["value"] - 1.0)
    else:
        for r in rows:
            if "value" in r:
                r["error"] = r["value"]
    record["fitted_rates"] = {d.label: fitted_rate([r for r in rows if r["disc"] == d.label
                                                    and r.get("error", 0) > 1e-12])
                              for d in case.discs}
    if case.name == "elastica":
        record["reference_solver"] = {
            "name": "scipy solve_bvp (fem_ribbon.reference.pinned_elastica), the same 12 "
                    "shortenings, each from the last", "rows": elastica_bvp(
                (1e-4, 1e-6) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8))}
    if case.name == "twisted_strip" and "guess" in kept and not quick:
        g = kept["guess"].summary
        record["reference_solver"] = {
            "name": "scipy solve_bvp (fem_ribbon.reference.wunderlich_bvp) from the FE state "
                    f"on {g['n_elements']} P{g['degree']} elements as the starting guess",
            "guess_solve_s": g["wall_time_s"]["solve"],
            "rows": twisted_bvp(kept["guess"], (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9),
                                record["reference"]["value"])}
    if case.name == "mobius":
        record["published_U_over_pi"] = PUBLISHED_MOBIUS_U_OVER_PI
        record["reference_U_over_pi"] = record["reference"]["value"] / np.pi
    return record


def fastest(rows, target, time_key):
    """The row with the smallest time whose error is at most `target`, or None."""
    ok = [r for r in rows if r.get("error") is not None and r["error"] <= target]
    return min(ok, key=lambda r: r[time_key]) if ok else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a smoke test: few meshes, no cold JIT, "
                    "no Möbius band, no CLI timing")
    ap.add_argument("--cases", default=None, help="comma list of " + ", ".join(CASES))
    ap.add_argument("--out-dir", default=str(ROOT / "benchmarks" / "results"))
    ap.add_argument("--doc", default=str(ROOT / "docs" / "performance.md"))
    ap.add_argument("--report-only", action="store_true",
                    help="only redraw the plots and the document from --out-dir's JSON")
    ap.add_argument("--probe", nargs=3, metavar=("CASE", "DISC", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.probe:
        return probe(args.probe[0], args.probe[1], int(args.probe[2]))
    if args.report_only:
        return report(json.loads((Path(args.out_dir) / "speed_error.json").read_text()),
                      Path(args.out_dir), Path(args.doc))
    from fem_ribbon import compat
    compat.quiet_jit_logs()
    names = args.cases.split(",") if args.cases else (
        ["elastica", "helix"] if args.quick else list(CASES))
    unknown = set(names) - set(CASES)
    if unknown:
        ap.error(f"--cases: unknown {sorted(unknown)}; valid: {', '.join(CASES)}")
    t_start = time.perf_counter()
    data = {"benchmark": "speed_error", "quick": args.quick, "machine": machine(), "cases": {}}
    for name in names:
        data["cases"][name] = run_case(CASES[name], args.quick, cold=not args.quick)
    if "elastica" in names and not args.quick:
        best = fastest(data["cases"]["elastica"]["rows"], 1e-7, "solve_s")
        if best is not None:
            disc = next(d for d in CASES["elastica"].discs if d.label == best["disc"])
            data["elastica_cli"] = cli_wall(best["elements"], best["degree"], repeats=3,
                                            sets=disc.overrides)
    data["machine"]["load_average_end"] = os.getloadavg()
    data["total_wall_s"] = time.perf_counter() - t_start
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "speed_error.json").write_text(json.dumps(data, indent=1))
    print("written", out / "speed_error.json")
    report(data, out, Path(args.doc))


def report(data, out, doc):
    """The plots into `out` and the document `doc` from the record."""
    from speed_error_report import plots, write_doc
    write_doc(data, plots(data, out), doc)
    print("written", doc)


if __name__ == "__main__":
    main()
