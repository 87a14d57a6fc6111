"""Process time of one small run, warm JIT cache (issue #11): where the wall time of
`fem-ribbon run demos/elastica/elastica.toml --set mesh.elements=32 --set mesh.degree=3` goes,
with the outputs off (output.picture = false, output.xdmf = false) and with the picture and
the XDMF on, into benchmarks/results/process_time.json.

Two kinds of measurement, each repeated REPEATS times (the minimum is kept, and the load
average before each run is recorded: the machine may be shared):

- whole processes, timed from outside: the interpreter alone (`python -c pass`), `import
  mpi4py.MPI`, `import dolfinx`, and the command itself, outputs off and on;
- stages, timed inside one process (`--stages`, a child of this script): the imports one by
  one, then cli.main with timers wrapped around the functions of each stage (scene, units,
  Formulation, the JIT's signature / cache lookup / module load, dolfinx Form creation,
  solve, observables, summary, picture, XDMF).  A stage's "inclusive" time contains the stages
  called inside it; "exclusive" subtracts them.  The interpreter's start and exit are the
  process wall time minus the child's own clock.

`--before DIR` measures another checkout too (e.g. `git worktree add /tmp/before <commit>`),
with this script, run by run alternated with this one, stored as "before" beside "after"
(`--label`).  The JIT cache is the user's (warm: each tree runs once first).  Run from the
repository root: `python benchmarks/process_time.py --before /tmp/before`.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "process_time.json"
SCENE = "demos/elastica/elastica.toml"
SETS = ["mesh.elements=32", "mesh.degree=3"]
OFF = ["output.picture=false", "output.xdmf=false"]
REPEATS = 5

# (module, attribute path, stage): the functions timed in --stages (missing ones are skipped,
# so an older tree can be measured too)
STAGES = [
    ("fem_ribbon.scene", "load_scene", "scene parse + validation"),
    ("fem_ribbon.formulation", "scales_of", "units"),
    ("fem_ribbon.formulation", "nondimensional", "units"),
    ("fem_ribbon.formulation", "Formulation.__init__", "Formulation build (UFL forms)"),
    ("fem_ribbon.starts", "set_start", "start state"),
    ("fem_ribbon.solver", "NonlinearSolver.__init__", "NonlinearSolver set-up"),
    ("fem_ribbon.solver", "NonlinearSolver._nonzero_jacobian", "Jacobian pattern"),
    ("fem_ribbon.observables", "Sampler.__init__", "Sampler set-up"),
    ("fem_ribbon.results.fields", "OutputFields.__init__", "OutputFields set-up"),
    ("fem_ribbon.compat", "form", "dolfinx Form (compat.form)"),
    ("fem_ribbon.compat", "expression", "dolfinx Expression (compat.expression)"),
    ("fem_ribbon.compat", "function_space", "function space (compat)"),
    ("fem_ribbon.compat", "vector_function_space", "function space (compat)"),
    ("dolfinx.jit", "ffcx_jit", "jit: ffcx_jit"),
    ("ufl.form", "Form.signature", "jit: UFL form signature"),
    ("ufl.algorithms.signature", "compute_expression_signature", "jit: UFL expression signature"),
    ("ffcx.codegeneration.jit", "get_cached_module", "jit: cache lookup + cffi module load"),
    ("fem_ribbon.solver", "NonlinearSolver.solve", "solve (SNES)"),
    ("fem_ribbon.path_actions", "SceneActions.observe", "observables per step"),
    ("fem_ribbon.model_choice", "assess", "model_choice.assess"),
    ("fem_ribbon.simulation", "_summary", "summary dict"),
    ("fem_ribbon.results.summary", "write_summary", "summary.json"),
    ("fem_ribbon.results.plots", "write_table", "table.csv"),
    ("fem_ribbon.simulation", "picture", "picture"),
    ("fem_ribbon.results.render_process", "finish_pictures", "picture: wait for the renderer"),
    ("fem_ribbon.results.xdmf", "XDMFWriter.write", "XDMF write"),
    ("fem_ribbon.results.xdmf", "XDMFWriter.close", "XDMF write"),
    ("fem_ribbon.results.fields", "OutputFields.update", "output fields update"),
]
# imported one by one, in this order, before cli.main (each includes what it imports first)
IMPORTS = ["mpi4py.MPI", "numpy", "ufl", "petsc4py.PETSc", "dolfinx", "dolfinx.fem.petsc",
           "fem_ribbon.compat", "fem_ribbon.scene", "fem_ribbon.simulation"]
# optional heavy modules: which of them the run imported (lazy imports keep them out)
HEAVY = ["scipy", "scipy.special", "scipy.linalg", "matplotlib", "pyvista", "vtk", "pkg_resources"]


def _load():
    return list(os.getloadavg())


def _command(off):
    return ["-m", "fem_ribbon", "run", SCENE, "--out", "OUT"] + \
        [a for s in SETS + (OFF if off else []) for a in ("--set", s)]


def _env(tree, pyc=None):
    """The environment of a run of `tree`; `pyc`, a directory: bytecode cached there
    (PYTHONPYCACHEPREFIX), as an installed package has it, whatever PYTHONDONTWRITEBYTECODE
    this shell sets."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    if pyc is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pyc)
    return env


def _timed(tree, args, out=None, pyc=None):
    """One process from outside: (wall s, user s, sys s, load average before)."""
    load = _load()
    if out is not None:
        args = [str(out) if a == "OUT" else a for a in args]
    before = os.times()
    t0 = time.perf_counter()
    subprocess.run([sys.executable] + args, cwd=tree, env=_env(tree, pyc), check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = os.times()
    return {"wall_s": round(wall, 4), "user_s": round(after.children_user - before.children_user, 3),
            "sys_s": round(after.children_system - before.children_system, 3), "load_before": load}


def _energies(path):
    s = json.loads(Path(path).read_text())
    return [r["energy"] for r in s["observables"]]


def _stages_once(tree, off):
    """One --stages child: its stage record plus its process wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        rec = Path(tmp) / "stages.json"
        load = _load()
        t0 = time.perf_counter()
        subprocess.run([sys.executable, str(Path(__file__).resolve()), "--stages", str(rec),
                        "--out", str(Path(tmp) / "out")] + (["--off"] if off else []),
                       cwd=tree, env=_env(tree), check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        data = json.loads(rec.read_text())
        data["energies"] = _energies(Path(tmp) / "out" / "summary.json")
    data["process_wall_s"] = wall
    data["start_and_exit_s"] = wall - data["main_end_s"] + data["first_line_s"]
    data["load_before"] = load
    return data


FLOORS = {"python -c pass": ["-c", "pass"],
          "python -c 'import mpi4py.MPI'": ["-c", "import mpi4py.MPI"],
          "python -c 'import dolfinx'": ["-c", "import dolfinx"]}
RUNS = (("run, outputs off", True, False), ("run, picture + XDMF", False, False),
        ("run, outputs off, bytecode cached", True, True))


def measure(trees, repeats):
    """Every measurement of each tree {label: path}, the minimum of `repeats` runs each; the
    trees alternate run by run, so a change of the machine's load touches each alike."""
    trees = {label: Path(t).resolve() for label, t in trees.items()}
    recs = {label: {"tree": str(t), "repeats": repeats, "runs": {}} for label, t in trees.items()}
    with tempfile.TemporaryDirectory() as tmp:
        for label, tree in trees.items():  # fill the JIT cache and the bytecode caches
            pyc = Path(tmp) / f"pyc_{label}"
            _timed(tree, _command(False), Path(tmp) / "warm", pyc)
            _timed(tree, _command(True), Path(tmp) / "warm", pyc)
        for i in range(repeats):
            for label, tree in trees.items():
                runs = recs[label]["runs"]
                for name, args in FLOORS.items():
                    runs.setdefault(name, []).append(_timed(tree, args))
                for name, off, cached in RUNS:
                    out = Path(tmp) / f"{label}_{i}_{len(runs.get(name, []))}"
                    pyc = Path(tmp) / f"pyc_{label}" if cached else None
                    runs.setdefault(name, []).append(_timed(tree, _command(off), out, pyc))
                    if off:
                        recs[label].setdefault("energies", _energies(out / "summary.json"))
        for i in range(repeats):
            for label, tree in trees.items():
                for off, name in ((True, "stages, outputs off"), (False, "stages, picture + XDMF")):
                    recs[label].setdefault(name, []).append(_stages_once(tree, off))
    for rec in recs.values():
        rec["processes"] = {name: {"min_wall_s": min(r["wall_s"] for r in rs),
                                   "min_user_s": min(r["user_s"] for r in rs), "runs": rs}
                            for name, rs in rec.pop("runs").items()}
        for name in ("stages, outputs off", "stages, picture + XDMF"):
            rec[name] = _min_stages(rec[name])
    return recs


def _min_stages(samples):
    """Per stage the minimum over the samples (each stage on its own)."""
    out = {"process_wall_s": min(s["process_wall_s"] for s in samples),
           "start_and_exit_s": min(s["start_and_exit_s"] for s in samples),
           "load_before": [s["load_before"] for s in samples]}
    for key in ("imports", "stages"):
        names = list(samples[0][key])
        out[key] = {n: {k: round(min(s[key][n][k] for s in samples if n in s[key]), 4)
                        for k in samples[0][key][n]} for n in names}
    out["main_s"] = round(min(s["main_s"] for s in samples), 4)
    out["heavy_modules_imported"] = samples[0]["heavy_modules_imported"]
    out["energies_identical_across_runs"] = all(s["energies"] == samples[0]["energies"]
                                                for s in samples)
    return out


# -- the --stages child ---------------------------------------------------------------------
class _Clock:
    """Inclusive and exclusive time per stage, nested calls subtracted from their caller."""

    def __init__(self):
        self.stack, self.table = [], {}

    def wrap(self, fn, label):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            self.stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                inner = self.stack.pop()
                if self.stack:
                    self.stack[-1] += dt
                row = self.table.setdefault(label, {"inclusive_s": 0.0, "exclusive_s": 0.0,
                                                    "calls": 0})
                row["inclusive_s"] += dt
                row["exclusive_s"] += dt - inner
                row["calls"] += 1
        timed.__wrapped__ = fn
        return timed


def _patch(clock):
    import importlib
    for module, path, label in STAGES:
        try:
            owner = importlib.import_module(module)
            *parents, name = path.split(".")
            for p in parents:
                owner = getattr(owner, p)
            fn = getattr(owner, name)
        except (ImportError, AttributeError):
            continue
        setattr(owner, name, clock.wrap(fn, label))
        if module == "fem_ribbon.formulation" and name in ("scales_of", "nondimensional"):
            continue
        # a function imported by name elsewhere (from .x import f) is wrapped there too
        for mod in list(sys.modules.values()):
            if (getattr(mod, "__name__", "").startswith("fem_ribbon") and mod.__name__ != module
                    and getattr(mod, name, None) is fn):
                setattr(mod, name, getattr(owner, name))


def _child(record, out, off):
    first = time.perf_counter()
    t_process = _process_age()
    imports = {}
    import importlib
    try:  # the tree's MPI start-up, as its command line does it (if it has one)
        from fem_ribbon import startup
        t0 = time.perf_counter()
        startup.start_mpi()
        imports["startup.start_mpi()"] = {"s": time.perf_counter() - t0}
        t0 = time.perf_counter()
        startup.import_fenics()
        imports["startup.import_fenics()"] = {"s": time.perf_counter() - t0}
    except ImportError:
        pass
    for name in IMPORTS:
        t0 = time.perf_counter()
        importlib.import_module(name)
        imports[name] = {"s": time.perf_counter() - t0}
    clock = _Clock()
    _patch(clock)
    from fem_ribbon.cli import main
    args = [a for a in _command(off)[2:]]
    args = [str(out) if a == "OUT" else a for a in args]
    t0 = time.perf_counter()
    with open(os.devnull, "w") as devnull:
        stdout, sys.stdout = sys.stdout, devnull
        try:
            code = main(args)
        finally:
            sys.stdout = stdout
    end = time.perf_counter()
    if code != 0:
        raise SystemExit(f"the run failed: exit code {code}")
    stages = {k: {kk: round(vv, 5) if isinstance(vv, float) else vv for kk, vv in v.items()}
              for k, v in clock.table.items()}
    Path(record).write_text(json.dumps({
        "heavy_modules_imported": [m for m in HEAVY if m in sys.modules],
        "first_line_s": t_process, "imports": imports, "stages": stages,
        "main_s": end - t0, "main_end_s": t_process + (end - first)}))


def _process_age():
    """Seconds since this process started (its start time in /proc, against the uptime)."""
    try:
        ticks = os.sysconf("SC_CLK_TCK")
        start = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19]) / ticks
        return float(Path("/proc/uptime").read_text().split()[0]) - start
    except (OSError, ValueError, IndexError):
        return 0.0


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--tree", default=str(ROOT), help="checkout to measure (default: this one)")
    p.add_argument("--label", default="after", help="key of this measurement in the JSON")
    p.add_argument("--before", metavar="DIR",
                   help="also measure this checkout, alternated with --tree, as 'before'")
    p.add_argument("--repeats", type=int, default=REPEATS)
    p.add_argument("--stages", help=argparse.SUPPRESS)  # the child: write its record here
    p.add_argument("--out", help=argparse.SUPPRESS)
    p.add_argument("--off", action="store_true", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.stages:
        return _child(a.stages, a.out, a.off)
    data = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    data.update({"benchmark": "process_time (issue #11)",
                 "command": "fem-ribbon run " + SCENE + " " + " ".join(f"--set {s}" for s in SETS)
                            + " --out DIR [--set " + " --set ".join(OFF) + "]",
                 "machine": f"{os.cpu_count()} cpus, shared with other jobs (load averages "
                            "recorded per run)",
                 "python_env": {k: os.environ.get(k) for k in ("PYTHONDONTWRITEBYTECODE",)}})
    trees = {a.label: a.tree}
    if a.before:
        trees = {"before": a.before, a.label: a.tree}
    for label, rec in measure(trees, a.repeats).items():
        data[label] = rec
        _print(label, rec)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(data, indent=1))
    print(f"written {RESULTS}")


def _print(label, rec):
    for name, r in rec["processes"].items():
        print(f"{label}: {name:36s} min wall {r['min_wall_s']:.3f} s, user {r['min_user_s']:.3f} s")
    for key in ("stages, outputs off", "stages, picture + XDMF"):
        s = rec[key]
        print(f"{label}: {key}: process {s['process_wall_s']:.3f} s, start+exit "
              f"{s['start_and_exit_s']:.3f} s, main {s['main_s']:.3f} s")
        for n, v in s["imports"].items():
            print(f"    import {n:40s} {v['s']:.4f} s")
        for n, v in sorted(s["stages"].items(), key=lambda kv: -kv[1]["inclusive_s"]):
            print(f"    {n:44s} incl {v['inclusive_s']:.4f} excl {v['exclusive_s']:.4f} "
                  f"({v['calls']} calls)")


if __name__ == "__main__":
    main()
