"""The Möbius band's width branch by pseudo-arclength continuation, towards W/L = 1/√3.

demos/mobius/mobius.toml (Wunderlich, L = 2π, one half-turn, eta_slope = tanh, strain
penalty 10) is relaxed at W/L = 1/30 from its Ritz start, then continued in ribbon.width by
fem_ribbon.continuation (t = the load fraction of the scene's width ramp, W/L = 1/30 at t = 0
and 1/√3 at t = 1), driven from here so that the stability check (the dense constrained
Hessian, <= DENSE_DOFS dofs) can be skipped on the finer meshes and done at chosen points.
The arclength metric is continuation's "primal" one: in the default mean over all dofs the
multipliers (R, M, lam), which scale with the stiffness D W, took nearly all of each step.

Per mesh (N elements of degree 2, uniform or graded towards the flat point S = L/2 by
mesh.grading): at every branch point W/L, U = 2E/(D W), Tw, Lk, the negative count of the
constrained Hessian (where computed), the striction margin min(1 − |eta' W|/2) and the S/L of
the element where it is smallest, max |s| (eta' W = 2 tanh s), min |q|² between nodes, the
unresolved rotation, the Newton iterations and the step; why the branch stopped; JIT, relaxation
and continuation times.  The meshes are compared at common widths (U and Tw interpolated along
each branch in W/L by a cubic spline in the branch's arclength order).

Printed and written to benchmarks/results/mobius_width_branch.json.

    .venv/bin/python benchmarks/mobius_width_branch.py [N:grading[:stability],...]

stability: `all` (every point, dense), `none`, or a number k (every k-th point and the last);
with `all` a change of the count between two points is located as a bifurcation, with k it is
only seen in the table.  On a dense mesh the relaxed start is left along its unstable mode if it
is a saddle (the symmetric band with its flat point on a vertex can be one), as the demo does.
Default: 64 elements (stability every 4th point), 128 uniform and graded (1.5), 256 graded.
A branch stops at t = 1 (W/L = 1/√3), below ds_min, or where the striction margin falls below
MARGIN_FLOOR.
"""
import sys
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

import dolfinx.mesh

from common import MOBIUS_SCENE, MOBIUS_TANH, write_results
from fem_ribbon import compat, logs
from fem_ribbon.continuation import Continuation, ContinuationSettings
from fem_ribbon.formulation import Formulation
from fem_ribbon.observables import Sampler, observe
from fem_ribbon.problem import Problem
from fem_ribbon.relaxation import relax
from fem_ribbon.scene import load_scene, ramp_values
from fem_ribbon.solver import NonlinearSolver
from fem_ribbon.stability import DENSE_DOFS, leave_saddles, stability_record
from fem_ribbon.starts import set_start

ROOT = Path(__file__).resolve().parents[1]
L = 2.0 * np.pi
LIMIT = 1.0 / np.sqrt(3.0)
DEFAULT = "64:1:4,128:1:none,128:1.5:none,256:1.5:none"
SETTINGS = dict(ds=0.05, ds_min=1e-5, ds_max=1.0, max_points=80, t_min=-0.01, t_max=1.0,
                max_newton=12, metric="primal")
# the branch is stopped where 1 − |eta' W|/2 < MARGIN_FLOOR: there s ≈ 17 and 1 − tanh s is
# within a few eps of 0, so double precision no longer tells the slope from the edge
MARGIN_FLOOR = 1e-14
SCALED_ATOL = 2e-8  # the scene's snes_atol, scaled by (L/N)/h_min on graded meshes


def scene_of(n, grading):
    """The Möbius scene on n elements, graded towards S = L/2 by `grading` (1: uniform)."""
    over = [f"mesh.elements={n}", "output.stability=false", "output.xdmf=false",
            "output.picture=false", "output.snapshots=[]", "output.plots=[]"]
    if grading != 1.0:
        # the residual's round-off floor grows like 1/h_min (mobius_sadowsky.py)
        h_min = 0.5 * (1.0 / (n // 2)) ** grading
        over += [f"mesh.refine_at={0.5 * L!r}", f"mesh.grading={grading}",
                 f"solver.options.snes_atol={SCALED_ATOL * (1.0 / n) / h_min:.3g}"]
    return load_scene(MOBIUS_SCENE, MOBIUS_TANH + over)


class MarginProbe:
    """Where along the band (S/L of the element) the striction margin is smallest."""

    def __init__(self, fm, solver):
        self.solver = solver
        mesh = fm.mesh
        self.cells = np.arange(mesh.topology.index_map(1).size_local, dtype=np.int32)
        self.mid = dolfinx.mesh.compute_midpoints(mesh, 1, self.cells)[:, 0] / fm.length

    def __call__(self):
        vals = self.solver._domain_expr.eval(self.cells)
        per_cell = vals.min(axis=1)
        i = int(np.argmin(per_cell))
        return float(per_cell[i]), float(self.mid[i])


class SelectiveContinuation(Continuation):
    """A Continuation whose stability check runs at every `every`-th point only (0: never);
    elsewhere the point's negative count is -1 (not computed)."""

    def __init__(self, *args, every=1, **kw):
        super().__init__(*args, **kw)
        self.every = every
        self.t0 = time.perf_counter()
        self.floor_reached = False

    def _record(self, branch, t_tan, iterations, ds, kind="regular"):
        i = len(branch.points)
        if self.every and (i % self.every == 0 or kind != "regular"):
            return super()._record(branch, t_tan, iterations, ds, kind)
        from fem_ribbon.continuation import BranchPoint
        return BranchPoint(branch.number, i, self.p.t, self.energy(), iterations, ds, t_tan,
                           -1, [], kind, self.observe())

    def _inspect(self, branch):
        a, pt = branch.points[-2], branch.points[-1]
        if a.negative >= 0 and pt.negative >= 0:
            super()._inspect(branch)
        elif a.tangent_t * pt.tangent_t < 0.0:  # a fold is located without the counts
            self._add_special(branch, self.locate_fold(branch))
            self.p.set_parameter(pt.t)
            self.p.set_state(branch.states[-1])
        o = pt.observables
        print(f"    W/L {o['width_over_length']:.6f} U {o['energy_normalized']:.6f} Tw "
              f"{o['twist']:.6f} margin {o['striction_margin']:.2e} at S/L "
              f"{o['margin_at_S_over_L']:.4f} max|s| {o['max_abs_s']:.2f} min|q|² "
              f"{o['min_quaternion_norm']:.5f} tau_t {pt.tangent_t:.3e} "
              f"[{time.perf_counter() - self.t0:.0f} s]", flush=True)
        if o["striction_margin"] < MARGIN_FLOOR:
            self.s.max_points = len(branch.points)  # ends the loop of follow()
            self.floor_reached = True

    def spectrum_here(self):
        """The negative count at the current state (the dense check)."""
        values, _ = self.spectrum()
        return stability_record(values)


def run_branch(n, grading, stability):
    """Relax the band on this mesh at W/L = 1/30 and continue it in the width."""
    compat.quiet_jit_logs()
    t0 = time.perf_counter()
    scene = scene_of(n, grading)
    fm = Formulation(scene, MPI.COMM_WORLD)
    set_start(fm)
    solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options)
    sampler = Sampler(fm)
    dofs = fm.W.dofmap.index_map.size_global * fm.W.dofmap.index_map_bs
    t_setup = time.perf_counter() - t0
    fm.set_boundary_values(ramp_values(fm.scene, 0.0))
    t1 = time.perf_counter()
    with logs.quiet():
        relaxation = relax(fm, solver, sampler.potential)
    left = []
    dense = dofs <= DENSE_DOFS
    every = {"all": 1, "none": 0}.get(stability)
    every = int(stability) if every is None else every
    if not dense:
        every = 0
    if dense and every:
        # the symmetric band (flat point on a vertex) may be a discrete saddle: leave it
        with logs.quiet():
            left, _ = leave_saddles(solver, sampler.potential)
    t_relax = time.perf_counter() - t1
    probe = MarginProbe(fm, solver)

    def observables():
        obs = observe(sampler, ["linking"], fm.scene)
        margin, where = probe()
        return {"width_over_length": float(fm.c["ribbon.width"].value) / fm.length,
                "energy_normalized": 2.0 * sampler.energy() / sampler.stiffness(),
                "twist": obs["twist"], "linking_number": obs["linking_number"],
                "striction_margin": margin, "margin_at_S_over_L": where,
                "max_abs_s": float(np.max(np.abs(fm.u.x.array[fm.space.dofs("s")]))),
                "min_quaternion_norm": sampler.min_quaternion_norm(),
                "unresolved_rotation": sampler.unresolved_rotation()}

    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    ok, *_ = solver.solve()
    settings = ContinuationSettings(**SETTINGS, locate=bool(every))
    cont = SelectiveContinuation(problem, settings, observe=observables, energy=sampler.energy,
                                 every=every)
    t2 = time.perf_counter()
    with logs.capture() as log:  # and printed by the console (logs.configure in __main__)
        branches = cont.run()
    t_cont = time.perf_counter() - t2
    main = branches[0]
    if cont.floor_reached:
        main.stop_reason = (f"the striction margin fell below {MARGIN_FLOOR:g} at t = "
                            f"{main.points[-1].t:.8g}")
    rows = [dict(index=p.index, t=p.t, negative=p.negative, newton=p.iterations, ds=p.ds,
                 tangent_t=p.tangent_t, kind=p.kind,
                 lowest_eigenvalues=p.eigenvalues[:3], **p.observables) for p in main.points]
    # the last point's negative count, if not yet computed (the dense check, where it fits)
    if dense and rows and rows[-1]["negative"] < 0:
        problem.set_parameter(main.points[-1].t)
        problem.set_state(main.states[-1])
        rec = cont.spectrum_here()
        rows[-1].update(negative=rec["negative"], lowest_eigenvalues=rec["lowest_eigenvalues"][:3])
    specials = [dict(kind=sp.kind, t=sp.t, width_over_length=float(
                        ramp_values(fm.scene, sp.t)["ribbon.width"]) / fm.length,
                     negative_before=sp.negative_before, negative_after=sp.negative_after)
                for sp in cont.specials]
    return {"elements": n, "grading": grading, "dofs": dofs, "stability_every": every,
            "relaxation": {"converged": relaxation.converged, "steps": relaxation.steps},
            "saddles_left": [{k: d[k] for k in ("eigenvalue", "escaped") if k in d} for d in left],
            "stop_reason": main.stop_reason, "specials": specials,
            "reached_width_over_length": max(r["width_over_length"] for r in rows),
            "wall_time_s": {"setup_jit": t_setup, "relax": t_relax, "continuation": t_cont,
                            "solve": solver.solve_time},
            "points": rows, "log_tail": log[-12:]}


def print_table(run):
    """The branch table of one mesh."""
    print(f"\nN = {run['elements']}, grading {run['grading']}, {run['dofs']} dofs: reached W/L = "
          f"{run['reached_width_over_length']:.5f}; stopped: {run['stop_reason']}")
    print("   W/L        U           Tw       neg  margin     at S/L  max|s|  min|q|²  unres.rot")
    for r in run["points"]:
        neg = "-" if r["negative"] < 0 else str(r["negative"])
        print(f"{r['width_over_length']:.5f} {r['energy_normalized']:12.6f} {r['twist']:10.6f} "
              f"{neg:>4s} {r['striction_margin']:9.2e} {r['margin_at_S_over_L']:7.4f} "
              f"{r['max_abs_s']:6.2f} {r['min_quaternion_norm']:8.5f} "
              f"{r['unresolved_rotation']:9.2e}")


COMPARE = [1.0 / 30.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.5, 0.52, 0.53, 0.54, 0.55]


def at_widths(run, widths=COMPARE):
    """U and Tw at the given W/L, by cubic splines along the branch (where W/L increases)."""
    from scipy.interpolate import CubicSpline
    w = np.array([r["width_over_length"] for r in run["points"]])
    keep = np.concatenate([[True], np.diff(w) > 0]).cumprod().astype(bool)  # up to a fold
    w = w[keep]
    out = {}
    for name in ("energy_normalized", "twist"):
        v = np.array([r[name] for r in run["points"]])[keep]
        spline = CubicSpline(w, v)
        out[name] = [float(spline(x)) if w[0] <= x <= w[-1] else None for x in widths]
    return out


def compare(runs):
    """The meshes side by side at COMPARE widths, and their differences."""
    table = {f"{r['elements']}:{r['grading']}": at_widths(r) for r in runs}
    print("\nW/L      " + "".join(f"{k:>24s}" for k in table))
    for i, x in enumerate(COMPARE):
        cells = []
        for k, v in table.items():
            U, T = v["energy_normalized"][i], v["twist"][i]
            cells.append("                     -  " if U is None else f"{U:12.6f} {T:10.6f} ")
        print(f"{x:.4f} " + "".join(cells))
    # the relative difference of the last two meshes: the digits the finer one has
    a, b = list(table.values())[-2:]
    rel = {name: [abs(u - v) / abs(v) if u is not None and v is not None else None
                  for u, v in zip(a[name], b[name])] for name in a}
    print("relative difference of the last two meshes:")
    for i, x in enumerate(COMPARE):
        if rel["twist"][i] is not None:
            print(f"  W/L {x:.4f}: U {rel['energy_normalized'][i]:.1e}, Tw {rel['twist'][i]:.1e}")
    return {"widths": COMPARE, "meshes": table, "relative_difference_last_two": rel}


if __name__ == "__main__":
    logs.configure()
    spec = sys.argv[1] if len(sys.argv) > 1 else DEFAULT
    runs = []
    for item in spec.split(","):
        parts = item.split(":")
        n, g = int(parts[0]), float(parts[1]) if len(parts) > 1 else 1.0
        st = parts[2] if len(parts) > 2 else "all"
        runs.append(run_branch(n, g, st))
        print_table(runs[-1])
    comparison = compare(runs)
    write_results(ROOT / "benchmarks" / "results" / "mobius_width_branch.json",
                  {"scene": str(MOBIUS_SCENE.relative_to(ROOT)), "settings": SETTINGS,
                   "margin_floor": MARGIN_FLOOR, "runs": runs, "comparison": comparison})
