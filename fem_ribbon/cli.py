"""Command line: `fem-ribbon run SCENE --out DIR [--set k=v ...] [-snes_* ...]`, `sweep`, `demo`,
`check`, `keys`; `fem-ribbon [SUBCOMMAND] --help` documents every option."""
import argparse
import json
import sys
import textwrap
from importlib import resources
from pathlib import Path

__all__ = ["main", "mobius_result", "DEMO_SCENES"]


def _split_petsc(argv):
    """Separate PETSc options (-snes_*, -ksp_*, -pc_*, -mat_*, or prefixed) from ours."""
    ours, petsc = [], {}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("-") and not a.startswith("--") and len(a) > 2:
            value = ""
            if i + 1 < len(argv) and not (argv[i + 1].startswith("-") and not _is_number(argv[i + 1])):
                value = argv[i + 1]
                i += 1
            petsc[a[1:]] = value
        else:
            ours.append(a)
        i += 1
    return ours, petsc


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


_PETSC_NOTE = ("PETSc options pass through under the scene's prefix (solver.prefix, default "
               "ribbon_): -ribbon_snes_monitor, -ribbon_ksp_type gmres; unprefixed ones "
               "(-snes_monitor) get the prefix. Precedence: defaults < the scene's "
               "solver.options < the command line.")
_SET_HELP = ("override a scene key (repeatable), e.g. --set mesh.elements=128 or "
             "--set 'solver.options={snes_rtol=1e-10}'; the value is TOML")
_MPI_NOTE = ("In parallel: mpirun -n 2 fem-ribbon run ... partitions the mesh; as root (Docker's "
             "default) add --allow-run-as-root, or set OMPI_ALLOW_RUN_AS_ROOT=1 and "
             "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1.")
# `fem-ribbon demo --scene NAME`: the embedded scene files (fem_ribbon/scenes, package data)
DEMO_SCENES = {"mobius": "mobius_band.toml", "helix": "helical_ribbon.toml"}
_FORMAT = argparse.RawDescriptionHelpFormatter  # keeps the examples' lines as written


def _text(*paragraphs):
    """Paragraphs for a description or epilog: prose wrapped, example lines ("  ...") kept."""
    out = []
    for para in paragraphs:
        lines = para.split("\n")
        out.append("\n".join(line if line.startswith("  ") else textwrap.fill(line, 79)
                             for line in lines))
    return "\n\n".join(out)


def _parser():
    """The fem-ribbon argument parser: every option and subcommand with its help."""
    p = argparse.ArgumentParser(
        prog="fem-ribbon", formatter_class=_FORMAT,
        description=_text("Equilibria of thin elastic ribbons and rods (Dias & Audoly's model) "
                          "with FEniCSx: solve a TOML scene file, validate it, or list its "
                          "keys."),
        epilog=_text("examples:\n"
                     "  fem-ribbon demo --out out/demo\n"
                     "  fem-ribbon run demos/elastica/elastica.toml --out out/elastica "
                     "--set mesh.elements=64\n"
                     "  fem-ribbon check demos/helix/helix.toml\n"
                     "  fem-ribbon keys > keys.md",
                     _PETSC_NOTE, _MPI_NOTE,
                     "fem-ribbon SUBCOMMAND --help documents each subcommand."))
    sub = p.add_subparsers(dest="command", required=True, metavar="SUBCOMMAND",
                           help="one of run, sweep, check, keys, demo")
    r = sub.add_parser(
        "run", formatter_class=_FORMAT,
        help="solve a scene file and write summary.json, XDMF and PNG",
        description=_text("Solve a scene file along its load path (or by arclength "
                          "continuation) and write summary.json, table.csv, ribbon.xdmf/.h5 "
                          "and ribbon.png into --out.",
                          "--set model=auto (or model = \"auto\" in the file) picks the "
                          "simplest model valid for the scene (planar, Sadowsky checked after the "
                          "solve, Wunderlich) and reports why, and what the other model would "
                          "change, in summary.json's model record.",
                          "Exit code 0: converged; 1: a step failed (what converged is kept, "
                          "the reason is in summary.json); 2: invalid scene."),
        epilog=_text("example:\n"
                     "  fem-ribbon run demos/elastica/elastica.toml --out out/elastica \\\n"
                     "      --set load.steps=24 -ribbon_snes_monitor",
                     _PETSC_NOTE, _MPI_NOTE))
    r.add_argument("scene", help="TOML scene file (fem-ribbon keys lists its keys)")
    r.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (created if missing)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    c = sub.add_parser(
        "check", formatter_class=_FORMAT,
        help="validate a scene and print it with every default resolved",
        description=_text("Validate a scene file (with any --set overrides) without solving "
                          "it, and print it as JSON with every default resolved (model = "
                          "\"auto\" resolved to a model, with model_choice saying why).",
                          "Exit code 2, naming the offending key on stderr, if it is "
                          "invalid."),
        epilog=_text("example:\n  fem-ribbon check demos/helix/helix.toml --set ribbon.width=0.1"))
    c.add_argument("scene", help="TOML scene file")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    w = sub.add_parser(
        "sweep", formatter_class=_FORMAT,
        help="solve the cartesian product of scene values over the MPI ranks",
        description=_text("Solve a scene for every combination of the --param values, cases "
                          "spread over the MPI ranks as they finish (mpi4py.futures), each "
                          "case on its own rank (or, with --ranks-per-case K, on a group of K "
                          "ranks that solves it together).  Each case is written atomically into "
                          "DIR/case_XXXX (failed.json for a failed one); rank 0 writes "
                          "sweep.csv, sweep.json and a plot.  A re-run with the same "
                          "arguments resumes.",
                          "Exit code 0: every case converged; 1: some failed; 2: invalid "
                          "input (checked for every case before any solve)."),
        epilog=_text("examples:\n"
                     "  mpirun -n 2 fem-ribbon sweep demos/elastica/elastica.toml \\\n"
                     "      --param ribbon.width=0.01:0.1:8 --out out/sweep\n"
                     "  mpirun -n 4 fem-ribbon sweep demos/elastica/elastica.toml \\\n"
                     "      --param ribbon.width=0.01:0.1:8 --out out/big --ranks-per-case 2 "
                     "--set mesh.elements=4096",
                     _PETSC_NOTE, _MPI_NOTE))
    w.add_argument("scene", help="TOML scene file")
    w.add_argument("--param", action="append", required=True, metavar="KEY=VALUES",
                   help="a swept key: start:stop:count (evenly spaced, ends included) or a "
                        "comma list, e.g. ribbon.width=0.01:0.4:32 or ribbon.poisson_ratio=0,0.5; "
                        "repeat for a product (the first varies fastest)")
    w.add_argument("--out", required=True, metavar="DIR",
                   help="output directory (case_XXXX/, sweep.csv, sweep.json); a re-run with "
                        "the same arguments resumes")
    w.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scene key for every case")
    w.add_argument("--chunk", type=int, default=None, metavar="K",
                   help="consecutive values of the first parameter solved in a row, each from "
                        "the start state of the one before (default 4; 1: every case cold)")
    w.add_argument("--cold", action="store_true", help="no warm starts inside a chunk")
    w.add_argument("--follow", action="store_true",
                   help="each case of a chunk starts from the equilibrium of the one before: "
                        "the branch continued along the first parameter (a scene without "
                        "load.ramp; use a large --chunk to follow the whole axis)")
    w.add_argument("--ranks-per-case", type=int, default=1, metavar="K",
                   help="MPI ranks that solve each case together, its mesh partitioned over "
                        "them (big cases): the ranks are split into groups of K, which take "
                        "chunks as they finish; K must divide the number of ranks (default 1: "
                        "every case on one rank)")
    w.add_argument("--plot", default="energy", metavar="NAME",
                   help="observable plotted against the first parameter (default: energy)")
    sub.add_parser(
        "keys", formatter_class=_FORMAT,
        help="print the table of scene keys (markdown, as in the README)",
        description=_text("Print the table of every scene key (default, valid range, unit, "
                          "meaning) as markdown, generated from the schema: the README's "
                          "table."),
        epilog=_text("example:\n  fem-ribbon keys > keys.md"))
    d = sub.add_parser(
        "demo", formatter_class=_FORMAT,
        help="the flagship demo: the elastic Möbius band at W/L = 1/30 (embedded scene)",
        description=_text("Solve an embedded flagship scene and write its outputs, as "
                          "fem-ribbon run does.  The default, mobius "
                          "(fem_ribbon/scenes/mobius_band.toml), is the elastic Möbius band "
                          "of Wunderlich's model at W/L = 1/30: a Ritz start relaxed to "
                          "equilibrium, its stability checked (a saddle is left along its "
                          "unstable mode); it prints U = 2E/(DW), Tw, Wr, Lk and the "
                          "stability, and pictures the band coloured by the surface energy "
                          "density across the width.  helix "
                          "(fem_ribbon/scenes/helical_ribbon.toml) is a Wunderlich ribbon "
                          "held in a helix by end loads."),
        epilog=_text("examples:\n"
                     "  fem-ribbon demo --out out/demo\n"
                     "  fem-ribbon demo --scene helix --out out/helix --set mesh.elements=64",
                     _PETSC_NOTE))
    d.add_argument("--scene", choices=sorted(DEMO_SCENES), default="mobius",
                   help="which embedded scene: mobius (the default) or helix")
    d.add_argument("--out", default="fem_ribbon_demo", metavar="DIR",
                   help="output directory (default: %(default)s)")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=_SET_HELP)
    return p


def main(argv=None):
    """Entry point of the fem-ribbon console script; returns the exit code."""
    argv = sys.argv[1:] if argv is None else argv
    ours, petsc = _split_petsc(argv)
    args = _parser().parse_args(ours)
    if args.command in ("run", "demo", "sweep"):  # before anything imports mpi4py.MPI or ufl
        from . import startup
        startup.start()
    from .scene import SceneError, load_scene, markdown_table
    if args.command == "keys":
        print(markdown_table(), end="")
        return 0
    if args.command in ("run", "demo", "sweep"):  # the library logs; the command prints it
        from . import logs
        logs.configure()
    if args.command == "sweep":
        return _sweep(args, petsc)
    try:
        if args.command == "demo":
            path = resources.files("fem_ribbon").joinpath("scenes", DEMO_SCENES[args.scene])
            with resources.as_file(path) as p:
                scene = load_scene(p, args.set)
        else:
            scene = load_scene(args.scene, args.set)
    except SceneError as e:
        print(f"fem-ribbon: invalid scene: {e}", file=sys.stderr)
        return 2
    if args.command == "check":
        print(json.dumps(scene.as_dict(), indent=2))
        return 0
    from .simulation import run
    from .solver import SolveFailure
    try:
        sim = run(scene, Path(args.out), petsc_options=petsc)
    except SolveFailure:
        return 1
    except SceneError as e:  # solver.options that PETSc refuses
        print(f"fem-ribbon: invalid scene: {e}", file=sys.stderr)
        return 2
    if args.command == "demo" and args.scene == "mobius" and sim.formulation.comm.rank == 0:
        print(mobius_result(sim.summary))
    return 0


def mobius_result(summary):
    """The demo's result block for a Möbius band: U, Tw, Wr, Lk, stability, Starostin & van der
    Heijden's 5.93 (demos/mobius/demo_mobius.py explains the comparison)."""
    import math
    r = summary["observables"][-1]
    U = r["energy_normalized"]
    lines = [f"The elastic Möbius band at W/L = {r['width_over_length']:.4f} "
             f"({summary['n_elements']} elements of degree {summary['degree']}):",
             f"  U = 2E/(DW) = {U:.5f}",
             f"  Tw = {r['twist']:.5f}, Wr = {r['writhe']:.5f}, Lk = Tw + Wr = "
             f"{r['linking_number']:.6f} (a band with one half-turn: 1/2)"]
    if "negative" in r:
        lowest = r["lowest_eigenvalues"][0] if r.get("lowest_eigenvalues") else float("nan")
        verdict = "stable" if r["negative"] == 0 else "unstable"
        lines.append(f"  stability: {r['negative']} negative eigenvalue(s) of the constrained "
                     f"Hessian, lowest {lowest:.3g} ({verdict})")
    lines += [f"  U/pi = {U / math.pi:.4f}; Starostin & van der Heijden (2007) give 5.93 at this "
              "width, in a normalization",
              "  we infer to differ from U by pi (from this agreement, not derived); U converges "
              "with the mesh",
              "  (order 4 with the bounded slope graded at the flat point, 2 with tanh on a "
              "uniform mesh):",
              "  demos/mobius and benchmarks/mobius_speed.py"]
    return "\n".join(lines)


def _sweep(args, petsc):
    """`fem-ribbon sweep`: 0 when every case converged, 1 when some failed, 2 for bad input."""
    from .scene import SceneError
    from .sweep import DEFAULT_CHUNK, run_sweep
    chunk = DEFAULT_CHUNK if args.chunk is None else args.chunk
    try:
        if chunk < 1:
            raise SceneError(f"--chunk {chunk}: must be an integer >= 1")
        rows = run_sweep(args.scene, args.param, Path(args.out), args.set, petsc, chunk=chunk,
                         warm=not args.cold, plot=args.plot, follow=args.follow,
                         ranks_per_case=args.ranks_per_case)
    except SceneError as e:
        from mpi4py import MPI
        if MPI.COMM_WORLD.rank == 0:
            print(f"fem-ribbon: invalid sweep: {e}", file=sys.stderr)
        return 2
    return 0 if all(r["status"] == "ok" for r in rows) else 1
