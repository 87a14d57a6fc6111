"""Probe (issue #10, benchmark 3): where the critical mode of the main branch's first
bifurcation d_b lives along the strip.

The main branch is followed (benchmarks/snap_through_bounded.py's continuation, graded meshes
through mesh.refine_at / mesh.grading) to its first located bifurcation.  At that state the
lowest modes of the constrained Hessian are computed (fem_ribbon.stability, dof and shape
metrics, the continuation's held fields), and each mode is measured along S:
- its share in the fans (runs of cells with |eta' W| > 1 away from the ends), in the clamp
  layers (such runs touching an end; for the rod, or when there is none, S < W_ref from each
  end) and in the rest: in the dof metric (every field's dofs, by their coordinate) and in the
  L² norm of the sampled x, q and omega fields (16 stations per element);
- the S of the peak of |δq| and |δomega|;
- its symmetry under the main branch's symmetry S -> L - S with the rotation by pi about the
  vertical axis through the chord's centre: δx(S) -> diag(-1, -1, 1) δx(L - S); sym_share is
  the share of the symmetric part in the L² norm of δx (1: symmetric, 0: antisymmetric).
    PYTHONPATH=$PWD:$PWD/benchmarks .venv/bin/python benchmarks/snap_through_mode.py \
        --case wunderlich --width 0.05 --elements 192 --refine-at 0.002 0.237 0.763 0.998 \
        --grading 2 --out benchmarks/results/snap_mode_runs/w005.json
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from common import run_or_stop, second_stage
from snap_through_bounded import DELTA, SCENE, case_arguments, continuation_class
from fem_ribbon import logs

__all__ = ["scenes", "regions", "measure", "run"]

PER_ELEMENT = 16
ROT = np.array([-1.0, -1.0, 1.0])  # rotation by pi about e_z, on components


def scenes(case, elements, width, bound, refine_at, grading):
    """Stage 1 and 2 scenes (as snap_through_bounded.scenes, with the mesh's grading)."""
    from snap_through import SCENES, stages
    overrides = {"mesh.elements": elements}
    if refine_at and grading != 1.0:
        overrides.update({"mesh.refine_at": (refine_at[0] if len(refine_at) == 1
                                             else list(refine_at)), "mesh.grading": grading})
    if case == "wunderlich":
        overrides.update({"ribbon.width": width, "mesh.eta_slope": "bounded",
                          "mesh.slope_bound": bound})
    d_max = round(0.95 * np.sqrt(1.0 - (1.0 - DELTA) ** 2), 3)
    short, second = stages(SCENES / SCENE[case], overrides, DELTA, d_max, 10)
    return short, second, d_max


def cell_slope(fm, solver):
    """(cell midpoints S/L sorted, cell bounds S/L, |eta' W| per cell in that order) or None."""
    from dolfinx.mesh import compute_midpoints
    mesh = fm.mesh
    n = mesh.topology.index_map(1).size_local
    cells = np.arange(n, dtype=np.int32)
    mid = compute_midpoints(mesh, 1, cells)[:, 0] / fm.length
    order = np.argsort(mid)
    x = np.sort(mesh.geometry.x[:, 0]) / fm.length
    if solver._domain_expr is None:
        return mid[order], x, None
    # 1 − |eta' W|/2 at each cell's points: the striction margin
    slope = 2.0 * (1.0 - solver._domain_expr.eval(cells).min(axis=1))[order]
    return mid[order], x, slope


def regions(mid, slope, w_ref, fan_window=None):
    """Intervals (S/L) of the fans and clamp layers: runs of cells with |eta' W| > 1, those
    touching an end being clamp layers; without a slope (rod), or no run at an end, the clamp
    layers are [0, w_ref] and [1 - w_ref, 1]."""
    h = np.diff(np.concatenate(([0.0], (mid[1:] + mid[:-1]) / 2, [1.0])))
    fans, clamps = [], []
    if slope is not None:
        wide = np.flatnonzero(slope > 1.0)
        runs = np.split(wide, np.flatnonzero(np.diff(wide) > 1) + 1) if wide.size else []
        for r in runs:
            iv = [float(mid[r[0]] - h[r[0]] / 2), float(mid[r[-1]] + h[r[-1]] / 2),
                  float(slope[r].max())]
            (clamps if r[0] == 0 or r[-1] == len(mid) - 1 else fans).append(iv)
    if not fans and fan_window:  # reference windows (the rod): [a, b] and its mirror
        a, b = fan_window
        fans = [[a, b, None], [1.0 - b, 1.0 - a, None]]
    if not any(c[0] < 0.5 for c in clamps):
        clamps.insert(0, [0.0, w_ref, None])
    if not any(c[1] > 0.5 for c in clamps):
        clamps.append([1.0 - w_ref, 1.0, None])
    out = {"fans": fans, "clamps": clamps}
    # the shares a density uniform in S would have: what a global mode is compared with
    out["length_shares"] = _shares(h, mid, out)
    return out


def _inside(S, intervals):
    m = np.zeros(S.shape, dtype=bool)
    for a, b, *_ in intervals:
        m |= (S >= a - 1e-12) & (S <= b + 1e-12)
    return m


def _shares(weights, S, reg):
    """Shares of sum(weights) in fans, clamps, rest (station or dof positions S)."""
    total = float(weights.sum())
    fan = _inside(S, reg["fans"])
    clamp = _inside(S, reg["clamps"]) & ~fan
    return {"fans": float(weights[fan].sum()) / total, "clamps": float(weights[clamp].sum()) / total,
            "rest": float(weights[~fan & ~clamp].sum()) / total}


def second_variation(solver, hold, modes, reg):
    """Where each mode's second variation v·Kv sits (K: the symmetrized KKT Jacobian of the
    stability check, fem_ribbon.eigen.KKTPencil): per field, the sum of v_i (K v)_i over its
    dofs, split by region and by sign (the negative part is what destabilises)."""
    from fem_ribbon.eigen import KKTPencil
    fm = solver.fm
    pencil = KKTPencil(solver, hold, "dofs")
    v, Kv = pencil.K.createVecs()
    n = pencil.n_owned
    out = []
    try:
        for k in range(modes.shape[1]):
            v.array[:] = modes[:n, k]
            pencil.K.mult(v, Kv)
            e = v.array * Kv.array
            rec = {"total": float(e.sum()), "fields": {}}
            for name in fm.names:
                V, dofs = fm.space.collapse(name)
                dofs = np.asarray(dofs)
                keep = dofs < n
                bs = V.dofmap.index_map_bs
                S = np.repeat(V.tabulate_dof_coordinates()[:, 0] / fm.length, bs)[keep]
                ef = e[dofs[keep]]
                if not np.any(ef):
                    continue
                fan = _inside(S, reg["fans"])
                clamp = _inside(S, reg["clamps"]) & ~fan
                rest = ~fan & ~clamp
                rec["fields"][name] = {
                    part: {"positive": float(ef[m & (ef > 0)].sum()),
                           "negative": float(ef[m & (ef < 0)].sum())}
                    for part, m in (("fans", fan), ("clamps", clamp), ("rest", rest))}
            out.append(rec)
    finally:
        v.destroy()
        Kv.destroy()
        pencil.destroy()
    return out


def measure(fm, sampler, mode, reg, fields):
    """The shares, peaks and symmetry of one mode (array aligned with fm.u.x.array)."""
    out = {"dof_metric": {}, "l2": {}, "peak_S": {}}
    every = np.zeros(0)
    every_S = np.zeros(0)
    for name in fm.names:
        V, dofs = fm.space.collapse(name)
        bs = V.dofmap.index_map_bs
        coords = V.tabulate_dof_coordinates()[:, 0] / fm.length
        vals = mode[dofs].reshape(-1, bs)
        w = np.sum(vals ** 2, axis=1)
        if w.sum() > 0:
            out["dof_metric"][name] = {"norm_share": float(w.sum()), **_shares(w, coords, reg)}
        every = np.concatenate((every, w))
        every_S = np.concatenate((every_S, coords))
    tot = sum(v["norm_share"] for v in out["dof_metric"].values())
    for v in out["dof_metric"].values():
        v["norm_share"] /= tot
    out["dof_metric"]["all"] = _shares(every, every_S, reg)
    # the L² shares of the sampled fields: the mode put into the state for the Sampler
    n = fm.mesh.topology.index_map(1).size_global
    S = np.linspace(0.0, 1.0, n * PER_ELEMENT + 1)
    saved = fm.u.x.array.copy()
    fm.u.x.array[:] = mode
    try:
        v = sampler.at(S * sampler.length, names=fields)
    finally:
        fm.u.x.array[:] = saved
    dS = np.gradient(S)
    for name in fields:
        if name not in v:
            continue
        a = np.asarray(v[name]).reshape(len(S), -1)
        dens = np.sum(a ** 2, axis=1) * dS
        out["l2"][name] = _shares(dens, S, reg)
        out["peak_S"][name] = float(S[np.argmax(np.sum(a ** 2, axis=1))])
        if name == "x":
            sym = a - ROT * a[::-1]   # antisymmetric part * 2
            asym = a + ROT * a[::-1]  # symmetric part * 2
            out["sym_share_x"] = float(np.sum(asym ** 2 * dS[:, None])
                                       / np.sum((asym ** 2 + sym ** 2) * dS[:, None]))
            out["z_mid"] = float(a[len(S) // 2, 2] / np.sqrt(np.sum(a ** 2 * dS[:, None])))
    # the profile along S, coarsely: sqrt of the densities on 129 stations, and δx, δq there
    # (to compare mode shapes between cases: the stations are the same for every mesh)
    idx = np.searchsorted(S, np.linspace(0.0, 1.0, 129) - 1e-12)
    out["x_samples"] = np.asarray(v["x"])[idx].tolist()
    out["q_samples"] = np.asarray(v["q"])[idx].tolist()
    out["profile"] = {"S": S[idx].tolist(),
                      **{k: np.sqrt(np.sum(np.asarray(v[k]).reshape(len(S), -1)[idx] ** 2,
                                           axis=1)).tolist() for k in fields if k in v}}
    return out


def run(case, elements, width, bound, refine_at, grading, count, w_ref, fan_window=None,
        main_points=40):
    """The main branch to its first located bifurcation, and the modes there."""
    from fem_ribbon.continuation import ContinuationSettings
    from fem_ribbon.stability import constrained_hessian_modes
    short, second, scale = scenes(case, elements, width, bound, refine_at, grading)
    head = {"case": case, "elements": elements, "width": width if case == "wunderlich" else None,
            "bound": bound, "refine_at": refine_at, "grading": grading, "d_max": scale}
    t0 = time.perf_counter()
    arch, err = run_or_stop(short)
    if err:
        return {**head, "stage1_failure": err}
    fm, solver, sampler, problem = second_stage(arch, second)
    settings = ContinuationSettings(ds=0.02, ds_min=1e-5, ds_max=0.05, max_points=main_points,
                                    t_min=-1.05, t_max=1.0)
    cont = continuation_class(1)(problem, settings, energy=sampler.energy)
    with logs.capture() as lines:
        cont.run()
    bifs = [sp for sp in cont.specials if sp.kind == "bifurcation" and sp.state is not None]
    head["points"] = [{"d_over_L": p.t * scale, "negative": p.negative,
                       "lowest": p.eigenvalues[:3]} for p in cont.branches[0].points]
    head["failed_steps"] = [m for m in lines if "failed" in m][:20]
    if not bifs:
        return {**head, "error": "no located bifurcation", "wall_time_s": time.perf_counter() - t0}
    sp = bifs[0]
    problem.set_parameter(sp.t)
    problem.set_state(sp.state)
    problem.residual_norm()  # the active set here
    mid, _, slope = cell_slope(fm, solver)
    reg = regions(mid, slope, w_ref, fan_window)
    fields = tuple(n for n in ("x", "q", "omega", "eta") if n in fm.index)
    rec = {**head, "d_b": sp.t * scale, "d_b_error": sp.t_error * scale,
           "active": problem.active_count() if fm.has_eta else None,
           "max_abs_eta_prime_w": float(slope.max()) if slope is not None else None,
           "regions": reg, "hold": list(cont.hold())}
    for metric in ("dofs", "shape"):
        values, shares, modes = constrained_hessian_modes(solver, count, vectors=True,
                                                         hold=cont.hold(), metric=metric)
        modes = np.asarray(modes)
        rec[metric] = {"eigenvalues": list(map(float, values)), "field_shares": shares,
                       "modes": [measure(fm, sampler, modes[:, k], reg, fields)
                                 for k in range(min(count, 3))],
                       "second_variation": second_variation(solver, cont.hold(),
                                                            modes[:, :min(count, 3)], reg)}
        if metric == "dofs":
            low = modes[:, 0]
        else:  # the overlap of the two metrics' lowest modes (the same null vector at d_b)
            m = modes[:, 0]
            rec["overlap_dofs_shape"] = float(abs(low @ m) / np.linalg.norm(low) / np.linalg.norm(m))
    crit = sp.mode.array.copy()  # the continuation's critical mode (owned dofs, one rank)
    full = np.zeros_like(fm.u.x.array)
    full[:len(crit)] = crit
    rec["special_mode"] = measure(fm, sampler, full, reg, fields)
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def main():
    logs.configure()
    ap = argparse.ArgumentParser()
    case_arguments(ap, elements=192, width=0.05)
    ap.add_argument("--count", type=int, default=6)
    ap.add_argument("--main-points", type=int, default=40)
    ap.add_argument("--w-ref", type=float, default=None,
                    help="clamp layer width S/L where no bound run marks it (default 0.55 W)")
    ap.add_argument("--fan-window", type=float, nargs=2, default=None, metavar=("A", "B"),
                    help="S/L interval (and its mirror) taken as the fans where there are none")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    w_ref = args.w_ref if args.w_ref is not None else 0.55 * args.width
    rec = run(args.case, args.elements, args.width, args.bound, args.refine_at, args.grading,
              args.count, w_ref, args.fan_window, args.main_points)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rec, indent=1, default=float))
    print(json.dumps({k: rec.get(k) for k in ("d_b", "regions", "overlap_dofs_shape",
                                              "wall_time_s")}, default=float))
    for metric in ("dofs", "shape"):
        if metric in rec:
            print(metric, rec[metric]["eigenvalues"])
            m = rec[metric]["modes"][0]
            print("  dof", m["dof_metric"]["all"], "l2", m["l2"], "peak", m["peak_S"],
                  "sym", m.get("sym_share_x"))


if __name__ == "__main__":
    main()
