"""Benchmark (issue #10, benchmark 3): the lateral snap-through in Sadowsky's limit, with the
generatrix slope eta (mesh.eta_variable = "slope", strain_penalty 1) or its angle theta
(mesh.eta_variable = "angle": eta = tan theta, omega1 = mu cos²theta, omega3 = mu sin theta
cos theta, e = (D W/2) mu², regular where the generatrix turns through the tangent).

The same two stages as benchmarks/snap_through_bounded.py (shorten by Delta/L = 0.2, then the
far end along e_y by d, pseudo-arclength in d), its Capped continuation and point rows; each
point adds what tells the two formulations apart along the branch:
- min |omega1| L and |omega3| L where it is reached, max |eta| (the slope; |tan theta|
  for the angle), min |cos theta| and the largest |theta| (angle only), max |mu| L;
- z_mid, the midspan height (its sign tells the arch from its mirror image);
- the sign changes of omega1 (`crossings`): inside an element (the angle's smeared jump) or at
  a node (the slope's DG jump), with the element size there.
`--refine-at 0.24,0.76 --grading 2` grades the mesh towards those S (mesh.refine_at, both
stages); `--energies-at 0.05,0.1` first solves the main branch at those d by natural steps
(Newton, steps <= 0.01 L) and records E, R_y and the crossings there, then the continuation
starts again from d = 0, or from `--start-d` (reached by natural steps).
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/snap_through_sadowsky.py \
        --variable angle --elements 48 [--out benchmarks/results/snap_sadowsky_runs/angle_N48.json]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

from common import run_or_stop, second_stage
from fem_ribbon import logs
from snap_through_bounded import DELTA, branch_record, continuation_class

SAMPLES = 961  # stations along the strip for the extrema of the strains and of the generatrix


def scenes(variable, elements, penalty, model="sadowsky", refine_at=None, grading=1.0,
           stage1_elements=None, atol=None):
    """Stage 1 and stage 2 scenes of Sadowsky's model (or the corrected one, which has no
    generatrix variable), and d_max (t = 1).  Graded towards refine_at (in L) if given: then
    stage 1 runs on a uniform mesh of stage1_elements (default 48: the flat strip's symmetry
    break fails on graded meshes, no shift below its eigenvalues), whose planar arch stage 2
    interpolates and solves again on the graded mesh; so does a uniform stage 2 given
    stage1_elements."""
    import tempfile
    from snap_through import SCENES, stages
    overrides = {"mesh.elements": elements, "mesh.strain_penalty": penalty}
    if atol:  # Newton's absolute tolerance on the residual (in stiffness/L²; solver default 1e-10)
        overrides["solver.options"] = {"snes_atol": atol}
    path = SCENES / "snap_through_sadowsky.toml"
    if model == "sadowsky":
        overrides["mesh.eta_variable"] = variable
    else:  # the same scene file with its model replaced
        text = path.read_text().replace('model = "sadowsky"', f'model = "{model}"')
        path = Path(tempfile.mkdtemp()) / path.name
        path.write_text(text)
    d_max = round(0.95 * np.sqrt(1.0 - (1.0 - DELTA) ** 2), 3)  # short of the chord limit
    short, second = stages(path, overrides, DELTA, d_max, 10)
    graded = refine_at is not None and grading != 1.0
    if graded:
        second = stages(path, {**overrides, "mesh.refine_at": list(refine_at),
                               "mesh.grading": grading}, DELTA, d_max, 10)[1]
    if graded or stage1_elements:
        short = stages(path, {**overrides, "mesh.elements": stage1_elements or 48}, DELTA, d_max,
                       10)[0]
    return short, second, d_max


def generatrix(sampler, fm, S, profiles=False):
    """The strains' and the generatrix's extrema along the strip (lengths in L)."""
    angle = "theta" in fm.index
    names = ("x", "q", "omega") + (("theta", "mu") if angle else ("eta",) if fm.has_eta else ())
    v = sampler.at(S, names=names)
    L = fm.scales.length
    w1, w3 = v["omega"][:, 0] * L, v["omega"][:, 2] * L
    i = int(np.argmin(np.abs(w1)))
    out = {"min_abs_omega1_L": float(abs(w1[i])), "omega3_L_at_min_omega1": float(w3[i]),
           "S_at_min_omega1": float(S[i] / L)}
    if angle:
        th = v["theta"][:, 0]
        c = np.cos(th)
        j = int(np.argmin(np.abs(c)))
        out.update(max_abs_theta=float(np.abs(th).max()), min_abs_cos_theta=float(abs(c[j])),
                   S_at_min_cos_theta=float(S[j] / L),
                   max_abs_eta=float(np.abs(np.tan(th)).max()),
                   max_abs_mu_L=float(np.abs(v["mu"][:, 0]).max() * L))
    elif not fm.has_eta:  # sadowsky_corrected: where |tau| > |kappa| (its twist-only region)
        ratio = np.abs(w3) / np.maximum(np.abs(w1), np.finfo(float).tiny)
        out["max_abs_eta"] = float(ratio.max())
        out["region2_fraction"] = float(np.mean(np.abs(w3) > np.abs(w1)))
    else:
        out["max_abs_eta"] = float(np.abs(v["eta"]).max())
        out["S_at_max_eta"] = float(S[int(np.argmax(np.abs(v["eta"])))] / L)
    if profiles:  # every 20th station: omega1 L, omega3 L, and eta (tan theta for the angle)
        eta = np.tan(v["theta"][:, 0]) if angle else v.get("eta", w3 / w1)
        out["profile"] = {"S": (S[::20] / L).tolist(), "omega1_L": w1[::20].tolist(),
                          "omega3_L": w3[::20].tolist(), "eta": np.asarray(eta)[::20].tolist()}
    return out


def vertices(fm):
    """The mesh's vertices in L (graded or uniform), as the formulation built them."""
    from fem_ribbon.formulation import _vertices
    m, n = fm.scene.mesh, fm.scene.mesh.elements
    v = _vertices(m, fm.length)
    return (np.linspace(0.0, fm.length, n + 1) if v is None else np.asarray(v)) / fm.length


def crossings(sampler, fm):
    """Every sign change of omega1: inside an element (S where its DG1 line crosses 0, omega3
    interpolated there), or at a node (the left and right limits differ in sign: a DG jump);
    with the size h of the element holding it (of the smaller neighbour at a node), in L."""
    L = fm.scales.length
    v = vertices(fm)
    eps = 1e-9 * (v[1:] - v[:-1]).min()
    a, b = sampler.at((v[:-1] + eps) * L, names=("x", "q", "omega")), \
        sampler.at((v[1:] - eps) * L, names=("x", "q", "omega"))
    w1a, w1b, w3a, w3b = (u * L for u in (a["omega"][:, 0], b["omega"][:, 0],
                                          a["omega"][:, 2], b["omega"][:, 2]))
    h = np.diff(v)
    out = []
    for i in np.flatnonzero(w1a * w1b < 0.0):  # inside element i (exact for DG1 strains)
        f = w1a[i] / (w1a[i] - w1b[i])
        out.append({"S": float(v[i] + f * h[i]), "inside": True, "h": float(h[i]),
                    "omega3_L": float(w3a[i] + f * (w3b[i] - w3a[i]))})
    for i in np.flatnonzero(w1b[:-1] * w1a[1:] < 0.0):  # at node i + 1
        out.append({"S": float(v[i + 1]), "inside": False, "h": float(min(h[i], h[i + 1])),
                    "omega3_L": [float(w3b[i]), float(w3a[i + 1])]})
    return sorted(out, key=lambda c: c["S"])


def stations(fm, per_element=8):
    """per_element stations in each element and the last vertex, in L (graded or uniform)."""
    v = vertices(fm)
    f = np.linspace(0.0, 1.0, per_element + 1)[:-1]
    return np.append((v[:-1, None] + np.diff(v)[:, None] * f).ravel(), v[-1])


def m1_zeros(sampler, fm):
    """The S (in L) where the moment component M1 changes sign, by linear interpolation
    between the stations: where a jump of omega1 free to move would sit (the
    Weierstrass–Erdmann condition puts it at M1 = 0, where |omega1| = |omega3|)."""
    S = stations(fm)
    m1 = sampler.at(S * fm.scales.length, names=("x", "q", "M"))["M"][:, 0]
    i = np.flatnonzero(m1[:-1] * m1[1:] < 0.0)
    return [float(S[k] + (S[k + 1] - S[k]) * m1[k] / (m1[k] - m1[k + 1])) for k in i]


def region2(sampler, fm):
    """The intervals [S0, S1] (in L, between stations) where |omega1| < |omega3|: where
    Sadowsky's density (D W/2)(omega1² + omega3²)²/omega1² exceeds its convex hull 2 D W
    omega3² (Freddi et al.'s corrected model), which a jump of omega1 from +|omega3| to
    −|omega3| skips."""
    S = stations(fm)
    w = sampler.at(S * fm.scales.length, names=("x", "q", "omega"))["omega"]
    inside = np.abs(w[:, 0]) < np.abs(w[:, 2])
    edges = np.flatnonzero(np.diff(inside.astype(int)))
    starts = [0] * bool(inside[0]) + [k + 1 for k in edges if not inside[k]]
    ends = [k for k in edges if inside[k]] + [len(S) - 1] * bool(inside[-1])
    return [[float(S[a]), float(S[b])] for a, b in zip(starts, ends)]


def jumps(sampler, fm):
    """The sign changes of omega1 at element boundaries (where the DG strains jump): position,
    omega1 L and omega3 L either side, and the jump of H = e − M1 omega1 − M3 omega3 over the
    mean of e, the energy-momentum (Weierstrass–Erdmann) condition a jump free to move meets:
    [H] = 0 there, and [H] ≠ 0 is the force with which the mesh holds the jump in place."""
    L = fm.scales.length
    nodes = vertices(fm)[1:-1] * L
    eps = 1e-9 * sampler.length
    side = [sampler.at(nodes + s, names=("x", "q", "omega", "M")) for s in (-eps, eps)]
    DW = fm.user_scene.ribbon.bending_modulus * fm.user_scene.ribbon.width

    def H(v):
        w1, w3 = v["omega"][:, 0], v["omega"][:, 2]
        e = 0.5 * DW * (w1**2 + w3**2) ** 2 / w1**2
        return e - v["M"][:, 0] * w1 - v["M"][:, 2] * w3

    Hm, Hp = H(side[0]), H(side[1])
    mean_e = 0.5 * sampler.energy() / sampler.length  # (E / L)/2: a scale of e
    out = []
    for i in np.flatnonzero(np.sign(side[0]["omega"][:, 0]) != np.sign(side[1]["omega"][:, 0])):
        out.append({"S": float(nodes[i] / L),
                    "omega1_L": [float(side[0]["omega"][i, 0] * L), float(side[1]["omega"][i, 0] * L)],
                    "omega3_L": [float(side[0]["omega"][i, 2] * L), float(side[1]["omega"][i, 2] * L)],
                    "M1_jump_over_DW": float((side[1]["M"][i, 0] - side[0]["M"][i, 0]) / DW),
                    "M3_jump_over_DW": float((side[1]["M"][i, 2] - side[0]["M"][i, 2]) / DW),
                    "H_jump_over_e": float((Hp[i] - Hm[i]) / mean_e)})
    return out


def walk(problem, solver, scale, d, target, step=0.01, halvings=6):
    """Natural steps in d (in L) from the current equilibrium at d to target: Newton from the
    previous state, steps <= step, halved from the last converged state when Newton fails.
    Returns None, or the failure (a dict) after `halvings` halvings."""
    h = step
    while d < target:
        dd, last = min(target, d + h), problem.u.copy()
        problem.set_parameter(dd / scale)
        ok, its, res, reason = solver.solve()
        if ok:
            d = dd
        elif h > step / 2 ** halvings:
            problem.set_state(last)
            h /= 2
        else:
            return {"d_over_L": float(dd), "failure": f"Newton: {reason}, |F| = {res:.2e}"}
    return None


def fixed_d(problem, solver, sampler, observe, scale, targets, start_d=0.0):
    """The main branch at each d of `targets` (increasing, in L) by natural steps from d = 0
    (walk): E [J], E/(D W) and observe() there, up to the first failure; then the state at
    d = start_d (from d = 0 again, by walk)."""
    fm = problem.fm
    DW = fm.user_scene.ribbon.bending_modulus * fm.user_scene.ribbon.width
    start, rows, d = problem.u.copy(), [], 0.0
    for target in targets:
        failure = walk(problem, solver, scale, d, target)
        if failure:
            rows.append(failure)
            break
        d = target
        energy = sampler.energy()
        rows.append({"d_over_L": float(target), "energy_J": energy, "E_over_DW": energy / DW,
                     **observe()})
    problem.set_state(start)
    problem.set_parameter(0.0)
    assert solver.solve()[0], "the start at d = 0 did not converge again"
    failure = walk(problem, solver, scale, 0.0, start_d)
    assert failure is None, f"no natural path to the continuation's start: {failure}"
    return rows


def run(variable, elements, penalty=1.0, ds=0.02, ds_max=0.05, main_points=40, after=4,
        branch_points=40, sign=1.0, stop_at_mirror=True, model="sadowsky", profiles=False,
        refine_at=None, grading=1.0, energies_at=(), stage1_elements=None, start_d=0.0,
        atol=None):
    """Stage 1, the main branch to just past its first bifurcation, the emanating branch."""
    from fem_ribbon.continuation import ContinuationSettings
    from fem_ribbon.observables import observe as observe_scene
    short, second, scale = scenes(variable, elements, penalty, model, refine_at, grading,
                                  stage1_elements, atol)
    head = {"case": model, "variable": variable if model == "sadowsky" else None, "elements": elements,
            "strain_penalty": penalty, "delta_over_L": DELTA, "d_max": scale,
            "refine_at": None if refine_at is None else list(refine_at), "grading": grading,
            "stage1_elements": short.mesh.elements, "start_d": start_d, "snes_atol": atol}
    t0 = time.perf_counter()
    arch, err1 = run_or_stop(short)
    if err1:
        return {**head, "stage1_failure": err1}
    fm, solver, sampler, problem = second_stage(arch, second)
    S = np.linspace(0.0, 1.0, SAMPLES) * sampler.length

    def observe():
        out = {"end_force_y": observe_scene(sampler, ["end_force"], second)["end_force"][1]}
        z = sampler.at(S[::30], names=("x", "q"))["x"][:, 2] / fm.scales.length
        out["z_mid"] = float(z[len(z) // 2])
        out["max_abs_z"] = float(np.abs(z).max())
        out.update(generatrix(sampler, fm, S, profiles))
        if model == "sadowsky":
            out["jumps"] = jumps(sampler, fm)
        out["crossings"] = crossings(sampler, fm)
        out["M1_zeros"] = m1_zeros(sampler, fm)
        out["region2"] = region2(sampler, fm)
        return out

    fixed = (fixed_d(problem, solver, sampler, observe, scale, energies_at, start_d)
             if energies_at or start_d else [])
    settings = ContinuationSettings(ds=ds, ds_min=1e-5, ds_max=ds_max, max_points=main_points,
                                    t_min=-1.05, t_max=1.0)
    cont = continuation_class(after, stop_at_mirror)(problem, settings, energy=sampler.energy,
                                                     observe=observe)
    with logs.capture() as lines:
        cont.run()
        bifs = [sp for sp in cont.specials if sp.kind == "bifurcation" and sp.mode is not None]
        if bifs and branch_points:
            cont.s.max_points = branch_points
            cont.switch(bifs[0], sign)
    return {**branch_record(cont, head, scale, lines, t0), "fixed_d": fixed}


def main():
    logs.configure()
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", choices=("sadowsky", "sadowsky_corrected"), default="sadowsky")
    ap.add_argument("--variable", choices=("slope", "angle"), default="angle")
    ap.add_argument("--elements", type=int, default=48)
    ap.add_argument("--penalty", type=float, default=1.0, help="mesh.strain_penalty")
    ap.add_argument("--ds", type=float, default=0.02)
    ap.add_argument("--ds-max", type=float, default=0.05)
    ap.add_argument("--main-points", type=int, default=40)
    ap.add_argument("--after", type=int, default=4)
    ap.add_argument("--branch-points", type=int, default=40)
    ap.add_argument("--sign", type=float, default=1.0)
    ap.add_argument("--whole-loop", action="store_true")
    ap.add_argument("--profiles", action="store_true", help="record omega1, omega3, eta along S")
    ap.add_argument("--refine-at", default="", help="mesh.refine_at in L, e.g. 0.24,0.76")
    ap.add_argument("--grading", type=float, default=1.0, help="mesh.grading")
    ap.add_argument("--stage1-elements", type=int, default=None,
                    help="the uniform mesh of stage 1 (default: 48 when graded, else the mesh)")
    ap.add_argument("--start-d", type=float, default=0.0,
                    help="start the continuation at this d/L, reached by natural steps (the "
                         "tangent at d = 0 may point off the stable branch on fine meshes)")
    ap.add_argument("--atol", type=float, default=None,
                    help="solver.options.snes_atol (the finest graded meshes stall at |F| ~ 1e-10)")
    ap.add_argument("--energies-at", default="", help="d/L of fixed-d solves, e.g. 0.05,0.1")
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    floats = lambda text: tuple(float(v) for v in text.split(",") if v.strip())
    rec = run(args.variable, args.elements, args.penalty, args.ds, args.ds_max,
              args.main_points, args.after, args.branch_points, args.sign, not args.whole_loop,
              args.model, args.profiles, floats(args.refine_at) or None, args.grading,
              floats(args.energies_at), args.stage1_elements, args.start_d, args.atol)
    for row in rec.get("fixed_d", []):
        print(f"d/L = {row['d_over_L']:g}: E/(D W) = {row.get('E_over_DW')}",
              row.get("failure", ""), [round(c["S"], 5) for c in row.get("crossings", [])])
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
