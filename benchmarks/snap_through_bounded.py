"""Benchmark (issue #10, benchmark 3): the lateral snap-through's emanating branch.

The main branch (d increasing from the arch, Delta/L = 0.2) is followed by pseudo-arclength
continuation until `--after` points past its first located bifurcation (or `--main-points`);
then the branch of that bifurcation (Continuation.switch, along its critical mode) is followed
for `--branch-points` points, its folds and count changes located.  Wunderlich runs with
mesh.eta_slope = "bounded" (the fan |eta' W| -> 2 as an active bound, fan_bound.md); Sadowsky
with mesh.strain_penalty = 1; the rod as it is.  Each point: d/L, the energy, the lateral end
force R_y [B/L^2], the negative count, the lowest eigenvalues, max |eta' W|, the active dofs.
With `--symmetric N`, the mirror-symmetric (S-shaped) family is followed too: from the
emanating branch's fold at its mirror state (the pitchfork d*, Continuation.switch_to_symmetric:
from that fold if located, else from the equilibrium just past it), up to N points towards
larger d (branch 3, to 2 `--after` points past its first fold) and N towards smaller d (branch
4, from branch 3's first point: through d*, located there as a bifurcation, down to d = 0).
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/snap_through_bounded.py \
        --case wunderlich --width 0.1 --elements 96 [--out benchmarks/results/snap_bounded_runs/x.json]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from common import run_or_stop, second_stage
from fem_ribbon import logs

DELTA = 0.2
SCENE = {"rod": "snap_through_rod.toml", "sadowsky": "snap_through_sadowsky.toml",
         "wunderlich": "snap_through_wunderlich.toml"}


def scenes(case, elements, width, bound, refine_at=None, grading=1.0):
    """Stage 1 and stage 2 scenes of one case, and d_max (t = 1); refine_at (S/L, one value or
    a list) and grading (its power) grade the mesh (mesh.refine_at, mesh.grading)."""
    from snap_through import SCENES, stages
    overrides = {"mesh.elements": elements}
    if refine_at is not None and grading != 1.0:
        # the scene's length is L = 1 (snap_through_*.toml), so S/L is S
        overrides.update({"mesh.refine_at": (refine_at[0] if len(refine_at) == 1
                                             else list(refine_at)),
                          "mesh.grading": grading})
    if case == "wunderlich":
        overrides.update({"ribbon.width": width, "mesh.eta_slope": "bounded",
                          "mesh.slope_bound": bound})
    elif case == "sadowsky":
        overrides["mesh.strain_penalty"] = 1.0
    d_max = round(0.95 * np.sqrt(1.0 - (1.0 - DELTA) ** 2), 3)  # short of the chord limit
    short, second = stages(SCENES / SCENE[case], overrides, DELTA, d_max, 10)
    return short, second, d_max


def continuation_class(after, stop_at_mirror=True):
    """Continuation whose main branch stops `after` points past its first located bifurcation
    and whose emanating branch stops `after` points past its mirror-symmetric state."""
    from fem_ribbon.continuation import Continuation

    class Capped(Continuation):
        def _inspect(self, branch):
            super()._inspect(branch)
            if branch.number == 1 and not getattr(self, "_capped", False) and any(
                    sp.kind == "bifurcation" and sp.mode is not None for sp in branch.specials):
                self._capped = True
                self.s.max_points = min(self.s.max_points, len(branch.points) + after)
            # the emanating branch past the mirror-symmetric state (z_mid changed sign): the
            # rest is the mirror image of what was followed
            z = [p.observables.get("z_mid") for p in branch.points]
            if (branch.number == 2 and stop_at_mirror and not getattr(self, "_mirrored", False)
                    and None not in z and z[0] * z[-1] < 0.0):
                self._mirrored = True
                self.s.max_points = min(self.s.max_points, len(branch.points) + after)
            # the S family upwards: a few points past its first fold (it comes back unstable)
            if (branch.number == 3 and not getattr(self, "_folded", False)
                    and any(sp.kind == "fold" for sp in branch.specials)):
                self._folded = True
                self.s.max_points = min(self.s.max_points, len(branch.points) + 2 * after)
    return Capped


def mirror_fold(cont):
    """The emanating branch's fold at its mirror state: the fold of branch 2 whose two points
    have z_mid of opposite signs, else its fold of largest d; None if it has none."""
    if len(cont.branches) < 2:
        return None
    branch = cont.branches[1]
    folds = [sp for sp in branch.specials if sp.kind == "fold"]
    z = [p.observables.get("z_mid") for p in branch.points]
    for sp in folds:
        i, j = sp.between
        if None not in (z[i], z[j]) and z[i] * z[j] <= 0.0:
            return sp
    return max(folds, key=lambda sp: sp.t, default=None)


def symmetric_family(cont, pitchfork, points):
    """The S family through the pitchfork: up in d from it (switch_to_symmetric), then down
    from that branch's first point, so that the down branch crosses d* as a located
    bifurcation."""
    from fem_ribbon.continuation import Branch
    up = cont.switch_to_symmetric(pitchfork, 1)
    if not up.points:
        cont.switch_to_symmetric(pitchfork, -1)
        return
    cont.p.set_parameter(up.points[0].t)
    cont.p.set_state(up.states[0])
    cont.s.max_points = points
    down = Branch(len(cont.branches) + 1, origin=pitchfork)
    cont.branches.append(down)
    tau_u, tau_t = up.tangents[0]
    back = tau_u.copy()
    back.scale(-1.0)
    cont.follow(down, back, -tau_t, start_kind="switch")
    back.destroy()


def point_row(p, scale):
    return {"branch": p.branch, "index": p.index, "t": p.t, "d_over_L": p.t * scale,
            "tangent_t": p.tangent_t, "ds": p.ds, "newton": p.iterations,
            "negative": p.negative, "near_zero": p.near_zero, "energy": p.energy,
            "lowest_eigenvalues": p.eigenvalues[:4], "kind": p.kind, **p.observables}


def branch_record(cont, head, scale, lines, t0):
    """The run's record: head, every point, the specials, the branches' ends, the failed steps
    logged and the wall time since t0 (d in L through scale)."""
    points = [point_row(p, scale) for b in cont.branches for p in b.points]
    specials = [{"kind": sp.kind, "branch": sp.branch, "d_over_L": sp.t * scale,
                 "error": sp.t_error * scale, "negative_before": sp.negative_before,
                 "negative_after": sp.negative_after, "between": list(sp.between),
                 "located": sp.state is not None,
                 "lowest_eigenvalues": (sp.point.eigenvalues[:3] if sp.point else None),
                 "end_force_y": (sp.point.observables.get("end_force_y") if sp.point else None)}
                for sp in cont.specials]
    return {**head, "points": points, "specials": specials,
            "branches": [{"number": b.number, "points": len(b.points),
                          "stop_reason": b.stop_reason} for b in cont.branches],
            "failed_steps": [m for m in lines if "failed" in m][:20],
            "wall_time_s": time.perf_counter() - t0}


def fan_observer(fm, solver, length):
    """Where the fans sit: the runs of consecutive cells where |eta' W| > 1 (half the bound 2),
    each as [S/L first cell's centre, S/L last cell's centre, the largest |eta' W|, S/L of the
    centre of the cells within 1e-3 of it], in S order; and per half of the strip (S < L/2,
    S > L/2) the run nearest the arch's inflection (S/L = 1/4, 3/4)."""
    from dolfinx.mesh import compute_midpoints
    mesh = fm.mesh
    n = mesh.topology.index_map(mesh.topology.dim).size_local
    cells = np.arange(n, dtype=np.int32)
    mid = compute_midpoints(mesh, mesh.topology.dim, cells)[:, 0] / length
    order = np.argsort(mid)
    mid = mid[order]

    def observe():
        if solver._domain_expr is None:
            return {}
        # 1 − |eta' W|/2 at each cell's points (solver.striction_margin takes its minimum)
        slope = 2.0 * (1.0 - solver._domain_expr.eval(cells).min(axis=1))[order]
        wide = np.flatnonzero(slope > 1.0)
        runs = np.split(wide, np.flatnonzero(np.diff(wide) > 1) + 1) if wide.size else []
        fans = []
        for r in runs:
            v = slope[r]
            top = r[v >= v.max() - 1e-3]
            fans.append([float(mid[r[0]]), float(mid[r[-1]]), float(v.max()),
                         float(mid[top].mean())])
        out = {"fans": fans}
        for name, S0 in (("left", 0.25), ("right", 0.75)):
            near = min(fans, key=lambda f: abs(f[3] - S0), default=None)
            out[f"fan_{name}_S"] = near[3] if near else None
            out[f"fan_{name}_max"] = near[2] if near else 0.0
            out[f"fan_{name}_extent"] = (near[1] - near[0]) if near else 0.0
        return out
    return observe


def run(case, elements, width=0.1, bound=0.999, ds=0.02, ds_max=0.05, main_points=40,
        after=4, branch_points=40, sign=1.0, stop_at_mirror=True, symmetric_points=0,
        refine_at=None, grading=1.0):
    """Stage 1, the main branch to just past its first bifurcation, the emanating branch."""
    from fem_ribbon.continuation import ContinuationSettings
    from fem_ribbon.observables import observe as observe_scene
    short, second, scale = scenes(case, elements, width, bound, refine_at, grading)
    head = {"case": case, "elements": elements, "width": width if case == "wunderlich" else None,
            "bound": bound if case == "wunderlich" else None, "delta_over_L": DELTA,
            "d_max": scale, "refine_at": refine_at, "grading": grading}
    t0 = time.perf_counter()
    arch, err1 = run_or_stop(short)
    if err1:
        return {**head, "stage1_failure": err1}
    fm, solver, sampler, problem = second_stage(arch, second)
    S_samples = list(np.linspace(0.0, 1.0, 33) * sampler.length)
    has_eta = fm.slope.variable is not None if fm.slope is not None else False
    fans = fan_observer(fm, solver, sampler.length)

    def observe():
        out = {"end_force_y": observe_scene(sampler, ["end_force"], second)["end_force"][1]}
        # the arch's height out of the clamps' plane z = 0: its sign tells the arch up from its
        # mirror image, ~0 at a state symmetric under z -> -z
        z = sampler.at(S_samples, names=("x", "q"))["x"][:, 2] / fm.scales.length
        out["z_mid"] = float(z[len(z) // 2])
        out["max_abs_z"] = float(np.abs(z).max())
        # the defects of the two symmetries (S -> L - S): z even (the arch, the main branch's
        # rotation about e_z), z odd (the S shape, the inversion through the chord's centre)
        out["z_even_defect"] = float(np.abs(z - z[::-1]).max())
        out["z_odd_defect"] = float(np.abs(z + z[::-1]).max())
        if has_eta:
            problem.residual_norm()  # the active set here
            out["active"] = problem.active_count()
            out["max_abs_eta_prime_w"] = float(2.0 * (1.0 - solver.striction_margin()))
            out.update(fans())
        return out

    settings = ContinuationSettings(ds=ds, ds_min=1e-5, ds_max=ds_max, max_points=main_points,
                                    t_min=-1.05, t_max=1.0)
    cont = continuation_class(after, stop_at_mirror)(problem, settings, energy=sampler.energy, observe=observe)
    with logs.capture() as lines:
        cont.run()
        bifs = [sp for sp in cont.specials if sp.kind == "bifurcation" and sp.mode is not None]
        if bifs:
            cont.s.max_points = branch_points
            cont.switch(bifs[0], sign)
            pitchfork = mirror_fold(cont)
            if symmetric_points and pitchfork is not None:
                cont.s.max_points = symmetric_points
                cont.s.t_min = -0.02  # the S family down to d = 0
                symmetric_family(cont, pitchfork, symmetric_points)
    return branch_record(cont, head, scale, lines, t0)


def case_arguments(ap, elements, width):
    """The options naming one case and its mesh (--case, --elements, --width, --bound,
    --refine-at, --grading), shared with the drivers built on this one."""
    ap.add_argument("--case", choices=tuple(SCENE), default="wunderlich")
    ap.add_argument("--elements", type=int, default=elements)
    ap.add_argument("--width", type=float, default=width)
    ap.add_argument("--bound", type=float, default=0.999)
    ap.add_argument("--refine-at", type=float, nargs="+", default=None, metavar="S",
                    help="S/L where the mesh is graded (mesh.refine_at; several: a list)")
    ap.add_argument("--grading", type=float, default=1.0,
                    help="power of the grading towards --refine-at (mesh.grading)")


def main():
    logs.configure()
    ap = argparse.ArgumentParser()
    case_arguments(ap, elements=96, width=0.1)
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--main-points", type=int, default=40)
    ap.add_argument("--after", type=int, default=4)
    ap.add_argument("--branch-points", type=int, default=40)
    ap.add_argument("--sign", type=float, default=1.0)
    ap.add_argument("--whole-loop", action="store_true",
                    help="follow the emanating branch past its mirror-symmetric state")
    ap.add_argument("--symmetric", type=int, default=0, metavar="N",
                    help="follow the mirror-symmetric family from d* for N points each way")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    rec = run(args.case, args.elements, args.width, args.bound, args.ds, args.ds_max,
              args.main_points, args.after, args.branch_points, args.sign,
              not args.whole_loop, args.symmetric, args.refine_at, args.grading)
    for sp in rec.get("specials", []):
        print(f"branch {sp['branch']}: {sp['kind']} at d/L = {sp['d_over_L']:.6g} "
              f"(± {sp['error']:.1e}) {sp['negative_before']} -> {sp['negative_after']}")
    for b in rec.get("branches", []):
        print(f"branch {b['number']}: {b['points']} points, stop: {b['stop_reason']}")
    print(f"wall {rec.get('wall_time_s', 0):.0f} s", rec.get("stage1_failure") or "")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(rec, indent=1))


if __name__ == "__main__":
    main()
