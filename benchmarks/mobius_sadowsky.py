"""The Möbius band in Sadowsky's model (eq:Energy6), and Wunderlich's as W/L → 0.

About 12 minutes (one core).  Three parts, all from the Ritz start of demos/mobius/mobius.toml
(L = 2 pi, one half-turn, flat point on the vertex S = L/2), relaxed, no width steps for
Sadowsky (its U = 2E/(DW) does not depend on W):

1. Sadowsky (model = "sadowsky", mesh.eta_slope = "direct": tanh and bounded are Wunderlich's)
   on N = 32, 64, 128, 256 elements of degree 2, uniform and graded towards the flat point
   (mesh.refine_at = L/2, mesh.grading = p): U, Tw, Wr, Lk, min |q|² between nodes, the
   unresolved rotation, whether the relaxation converged, its steps, the Newton iterations of
   all its solves, the wall time; on N <= MAX_DENSE the lowest eigenvalues of the constrained
   Hessian (a band found to be a saddle would be left along its unstable mode, as in
   mobius_mesh.py; the Sadowsky bands are not saddles).  Per family: the rate p of
   U(N) − U∞ ~ N^(−p) fitted with np.polyfit on the log of successive differences, and U and Tw
   extrapolated (Richardson) from the two finest meshes with that p.
2. The flat point of each Sadowsky band: omega1, omega3 just left and right of S = L/2 (the DG
   strains may jump there), eta at the neighbouring vertices, max |eta| and where, eta and the
   algebraic slope omega3/omega1 at fixed distances d from the flat point, and the share of U
   in the two elements next to it.
3. Wunderlich (the scene as it is: tanh slope, strain penalty 10) on 64 and 128 elements,
   uniform and graded (p = 2), the width ramped down from W/L = 1/30 to 0.005 with the path
   landing on 0.02 and 0.01: U and Tw at each width, and fits of U_W(w) = U_S + c w^p,
   w = W/L, with U_S the Sadowsky band on the same mesh, U_S the Sadowsky extrapolation, and
   U_S free (scipy curve_fit), and U_W = U0 + a w + b w² (np.polyfit; the same for Tw); on
   N <= MAX_DENSE the constrained Hessian of the narrowest band reached.

Why output.stability is off in the solves (and the dense check is done here on N <= 128
only): the check is a dense eigenproblem of the constrained Hessian, O(dofs³): 0.5, 4 and
35 s at N = 32, 64, 128 (1224, 2440, 4872 dofs); N = 256 has 9736 dofs (a 0.76 GB dense
matrix, some 5 minutes per check by that scaling).  Where it is done it finds no negative
eigenvalue for Sadowsky, so there is no saddle to leave.  Wunderlich runs without it, on the
symmetric band (flat point on a vertex) as mobius_widths.py does; the narrowest band of each
path is checked and, if it is a saddle, left along its unstable mode (its U is reported
beside the saddle's).

Solver tolerance on graded meshes: the residual of a converged Newton solve stalls at a
round-off floor that grows like 1/h_min (2.5e-10 at p = 2, N = 128; 1.2e-8 at p = 3, N = 128,
against the scene's snes_atol = 1e-10), so snes_atol is scaled by (L/N)/h_min (1e-10 on a
uniform mesh).

The graded Wunderlich runs meet singular Newton matrices (MUMPS INFOG(1) = -10) near the flat
point; they rely on the solver resetting its KSP after a failed factorization (before that,
every later solve failed at once, INFOG(1) = -3, and the relaxation of the start on N = 128
stopped).

Printed and written to benchmarks/results/mobius_sadowsky.json.

    .venv/bin/python benchmarks/mobius_sadowsky.py [sadowsky] [wunderlich]
"""
import json
import sys
import time
from pathlib import Path

import numpy as np

from common import MOBIUS_SCENE, MOBIUS_TANH, relaxed_mobius, run_or_stop, write_results
import dolfinx.fem as fem
import dolfinx.mesh
from fem_ribbon.observables import observe
from fem_ribbon.scene import load_scene
from fem_ribbon.solver import NonlinearSolver
from fem_ribbon.stability import constrained_hessian_eigenvalues, leave_saddles

ROOT = Path(__file__).resolve().parents[1]
L = 2.0 * np.pi
MESHES = [32, 64, 128, 256]
GRADINGS = [1.0, 1.5, 2.0, 3.0]  # 1: uniform
MAX_DENSE = 128
WIDTHS = [1.0 / 30.0, 0.02, 0.01, 0.005]  # W/L for Wunderlich, the ramp's start first
W_MESHES = [64, 128]
W_GRADINGS = [1.0, 2.0]
SADOWSKY = ["model=sadowsky", "mesh.eta_slope=direct"]
# signs of omega1 on the two elements left and the two right of the flat point, for the band
# the symmetric descent finds; a mesh that lands on another pattern holds another discrete
# state (measured once, at grading 3), which is kept out of the rate fit
MAIN_BRANCH = [1, 1, -1, -1]

# every Newton solve's iteration count (the relaxation's are not in the summary)
_iterations = []
_solve = NonlinearSolver.solve


def _counted_solve(self):
    result = _solve(self)
    _iterations.append(int(result[1]))
    return result


NonlinearSolver.solve = _counted_solve


def h_min(n, p):
    """Smallest element of mesh.grading p towards L/2 (fem_ribbon.formulation.graded_vertices)."""
    if p == 1.0:
        return L / n
    return 0.5 * L * (1.0 / (n // 2)) ** p


def mesh_overrides(n, p):
    """mesh.elements, the grading at the flat point and the scaled snes_atol (see docstring)."""
    out = [f"mesh.elements={n}"]
    if p != 1.0:
        out += [f"mesh.refine_at={0.5 * L!r}", f"mesh.grading={p}",
                f"solver.options.snes_atol={1e-10 * (L / n) / h_min(n, p):.3g}"]
    return out


class CellSampler:
    """Fields of the current state at points given with their cell, in the user's units.

    Sampler.at finds the cell by dolfinx 0.5's compute_colliding_cells, which misses points
    within about 1e-9 L of a vertex (measured here on the graded meshes: eval_at_points then
    says "outside the mesh"); naming the cell avoids the search, and gives both one-sided
    values of the DG strains at a vertex."""

    def __init__(self, fm, sampler):
        self.fm, self.sampler = fm, sampler
        self.scale = sampler.scales.length
        x, dm = fm.mesh.geometry.x[:, 0], fm.mesh.geometry.dofmap
        ends = np.array([np.sort(x[dm.links(c)]) for c in range(dm.num_nodes)])
        order = np.argsort(ends[:, 0])
        self.cells = order.astype(np.int32)            # cells left to right
        self.left = ends[order, 0] * self.scale       # their left ends [m]
        self.vertices = np.append(self.left, ends[order[-1], 1] * self.scale)

    def cell_of(self, S, side=+1):
        """The cell holding S; at a vertex the one on `side` (+1 right, −1 left)."""
        j = np.searchsorted(self.vertices, S, side="right" if side > 0 else "left") - 1
        return self.cells[np.clip(j, 0, len(self.cells) - 1)]

    def at(self, name, S, side=+1):
        """Values of field `name` at stations S [m], from the cells on `side`."""
        from fem_ribbon.units import FIELD_DIMENSIONS, ONE
        S = np.atleast_1d(np.asarray(S, float))
        f = self.sampler.field(name)
        pts = np.zeros((len(S), 3))
        pts[:, 0] = S / self.scale
        cells = np.array([self.cell_of(v, side) for v in S], dtype=np.int32)
        values = np.asarray(f.eval(pts, cells)).reshape(len(S), -1)
        values = values * self.sampler.scales.factor(FIELD_DIMENSIONS.get(name, ONE))
        return values[:, 0] if values.shape[1] == 1 else values


def layer_energy(fm, sampler, S0, h_left, h_right):
    """U of the two elements next to S0: 2/(DW) ∫ e dS over [S0 − h_left, S0 + h_right]."""
    s = 1.0 / sampler.scales.length
    # locate_entities tests the cell's vertices: both inside for the two cells only
    a, b = (S0 - 1.001 * h_left) * s, (S0 + 1.001 * h_right) * s
    cells = dolfinx.mesh.locate_entities(fm.mesh, 1, lambda x: (x[0] > a) & (x[0] < b))
    assert len(cells) == 2, cells
    V0 = fem.FunctionSpace(fm.mesh, ("DG", 0))
    chi = fem.Function(V0)
    chi.x.array[cells] = 1.0
    e = fem.assemble_scalar(fem.form(chi * fm.energy_density * fm.dx)) * sampler.scales.energy
    return 2.0 * e / sampler.stiffness()


def flat_point(fm, sampler):
    """The strains and eta next to the flat point S0 = L/2 (a vertex), measured."""
    cs = CellSampler(fm, sampler)
    S0 = 0.5 * sampler.length
    V = cs.vertices
    i = int(np.argmin(abs(V - S0)))
    hl, hr = V[i] - V[i - 1], V[i + 1] - V[i]
    w_left, w_right = cs.at("omega", V[i], -1)[0], cs.at("omega", V[i], +1)[0]  # one-sided
    eta = cs.at("eta", [V[i], V[i - 1], V[i + 1], V[i - 2], V[i + 2]])
    # max |eta|: 32 stations per element
    S = np.concatenate([np.linspace(V[j], V[j + 1], 33)[:-1] for j in range(len(V) - 1)])
    eta_all = cs.at("eta", S)
    j = int(np.argmax(abs(eta_all)))
    d = np.array([0.4, 0.2, 0.1, 0.05, 0.025])
    w_far, eta_far = cs.at("omega", S0 - d), cs.at("eta", S0 - d)
    return {
        "vertex": float(V[i]), "h_left": float(hl), "h_right": float(hr),
        "omega1_left": float(w_left[0]), "omega1_right": float(w_right[0]),
        "omega3_left": float(w_left[2]), "omega3_right": float(w_right[2]),
        "strain_ratio_left": float(w_left[2] / w_left[0]),
        "strain_ratio_right": float(w_right[2] / w_right[0]),
        "eta_at_flat_point": float(eta[0]),
        "eta_next_vertices": [float(eta[1]), float(eta[2])],
        "eta_second_vertices": [float(eta[3]), float(eta[4])],
        "eta_jump_next_vertices": float(eta[2] - eta[1]),
        "max_abs_eta": float(abs(eta_all[j])), "max_abs_eta_at_distance": float(S[j] - S0),
        "max_abs_eta_at_distance_over_h": float((S[j] - S0) / (hr if S[j] > S0 else hl)),
        "distances": d.tolist(), "eta_left_at_distances": eta_far.tolist(),
        "strain_ratio_left_at_distances": (w_far[:, 2] / w_far[:, 0]).tolist(),
        "omega1_left_at_distances": w_far[:, 0].tolist(),
        "omega3_left_at_distances": w_far[:, 2].tolist(),
        # the sign pattern of omega1 on the four elements around S0 (+ + − − on the band
        # found from the symmetric start; another pattern is another discrete state)
        "omega1_signs_next_elements": [int(np.sign(cs.at("omega", 0.5 * (V[k] + V[k + 1]))[0, 0]))
                                       for k in (i - 2, i - 1, i, i + 1)],
        "energy_normalized_next_elements": layer_energy(fm, sampler, S0, hl, hr),
    }


def sadowsky_band(n, p):
    """Relax Sadowsky's band on n elements, grading p; the measured row."""
    t0 = time.perf_counter()
    _iterations.clear()
    sim = relaxed_mobius(SADOWSKY + mesh_overrides(n, p))
    fm, solver, sampler = sim.formulation, sim.solver, sim.sampler
    r = sim.summary["start"]["relaxation"]
    obs = observe(sampler, ["energy", "linking"], fm.scene)
    row = {"elements": n, "grading": p, "h_min": h_min(n, p), "degree": fm.degree,
           "dofs": sim.summary["dofs"], "equilibrium": bool(r["converged"]),
           "relaxation_steps": r["steps"], "relaxation_retried": r["failed_steps"],
           "newton_iterations": int(sum(_iterations)), "newton_solves": len(_iterations),
           "message": r["message"], "snes_atol": float(solver.options["snes_atol"]),
           "final_residual": float(solver.history[-1][1]) if solver.history else None,
           "energy_normalized": obs["energy_normalized"], "twist": obs["twist"],
           "writhe": obs["writhe"], "linking_number": obs["linking_number"],
           "min_quaternion_norm": sampler.min_quaternion_norm(),
           "unresolved_rotation": sampler.unresolved_rotation()}
    row["wall_time_s"] = time.perf_counter() - t0  # relaxed band, no dense check
    if r["converged"]:
        row["flat_point"] = flat_point(fm, sampler)
        row["main_branch"] = row["flat_point"]["omega1_signs_next_elements"] == MAIN_BRANCH
        if n <= MAX_DENSE:
            t1 = time.perf_counter()
            ev = constrained_hessian_eigenvalues(solver)
            row["lowest_eigenvalues"] = ev[:4].tolist()
            row["negative_eigenvalues"] = int(np.sum(ev < -1e-8 * abs(ev).max()))
            if row["negative_eigenvalues"]:
                left, _ = leave_saddles(solver, sampler.energy)
                row["saddles_left"] = left
                row["stable_energy_normalized"] = 2.0 * sampler.energy() / sampler.stiffness()
            row["dense_check_s"] = time.perf_counter() - t1
    return row


def rate_fit(rows, keys=("energy_normalized", "twist")):
    """Rate of successive differences of U (np.polyfit, log–log) and Richardson values."""
    good = [r for r in rows if r["equilibrium"] and r.get("main_branch", True)]
    if len(good) < 3:
        return None
    N = np.array([r["elements"] for r in good], float)
    U = np.array([r["energy_normalized"] for r in good])
    d = np.abs(np.diff(U))
    rate = -np.polyfit(np.log(N[1:]), np.log(d), 1)[0]
    ratio = N[-1] / N[-2]
    out = {"elements": N.astype(int).tolist(), "rate": float(rate),
           "local_rates": (np.log(d[:-1] / d[1:]) / np.log(N[2:] / N[1:-1])).tolist(),
           "differences": np.diff(U).tolist()}
    for k in keys:
        v = [r[k] for r in good]
        out[f"{k}_finest"] = v[-1]
        out[f"{k}_extrapolated"] = float(v[-1] + (v[-1] - v[-2]) / (ratio**rate - 1.0))
    return out


def wunderlich_path(n, p):
    """Wunderlich's band on n elements (grading p), W/L from 1/30 down to 0.005."""
    overrides = mesh_overrides(n, p) + [
        "load.ramp=[{parameter=\"ribbon.width\", start=%r, stop=%r}]" % (WIDTHS[0] * L, WIDTHS[-1] * L),
        "load.steps=8", "load.max_retries=4", "load.relax=true", "output.stability=false",
        "output.picture=false", "output.xdmf=false", "output.plots=[]",
        "output.snapshots=[" + ",".join(repr(w * L) for w in WIDTHS[1:-1]) + "]"]
    t0 = time.perf_counter()
    _iterations.clear()
    sim, stop = run_or_stop(load_scene(MOBIUS_SCENE, MOBIUS_TANH + overrides))
    rows = sim.summary["observables"]
    wall = time.perf_counter() - t0
    last = None
    if n <= MAX_DENSE and rows:  # is the last band (the narrowest reached) a saddle?
        ev = constrained_hessian_eigenvalues(sim.solver)
        last = {"width_over_length": rows[-1]["width_over_length"],
                "lowest_eigenvalues": ev[:4].tolist(),
                "negative_eigenvalues": int(np.sum(ev < -1e-8 * abs(ev).max()))}
        if last["negative_eigenvalues"]:  # left along its unstable mode, as mobius_mesh.py does
            left, after = leave_saddles(sim.solver, sim.sampler.energy)
            if after is None:
                after = constrained_hessian_eigenvalues(sim.solver)
            obs = observe(sim.sampler, ["energy", "linking"], sim.formulation.scene)
            last.update(saddles_left=left, stable_energy_normalized=obs["energy_normalized"],
                        stable_twist=obs["twist"], stable_lowest_eigenvalues=after[:4].tolist())
    out = {"elements": n, "grading": p, "h_min": h_min(n, p), "stop": stop,
           "dense_check_last": last,
           "newton_iterations": int(sum(_iterations)), "load_steps": len(rows),
           "wall_time_s": wall, "widths": []}
    for w in WIDTHS:
        hit = [r for r in rows if abs(r["width_over_length"] - w) < 1e-9]
        out["widths"].append({"width_over_length": w, "reached": bool(hit)})
        if hit:
            out["widths"][-1].update({k: hit[0].get(k) for k in (
                "energy_normalized", "twist", "linking_number", "max_abs_eta_prime_w",
                "min_quaternion_norm", "unresolved_rotation", "symmetry_misfit",
                "newton_iterations", "retries")})
    return out


def width_fits(path, U_same, U_best, Tw_best):
    """U_W(w) = U_S + c w^p: with U_S given (same mesh; extrapolated) and free."""
    w = np.array([v["width_over_length"] for v in path["widths"] if v["reached"]])
    U = np.array([v["energy_normalized"] for v in path["widths"] if v["reached"]])
    out = {"width_over_length": w.tolist(), "energy_normalized": U.tolist()}
    for name, US in (("same_mesh_sadowsky", U_same), ("extrapolated_sadowsky", U_best)):
        if US is None or len(w) < 2 or np.any(U <= US):
            out[name] = None
            continue
        slope, logc = np.polyfit(np.log(w), np.log(U - US), 1)
        local = np.log((U[:-1] - US) / (U[1:] - US)) / np.log(w[:-1] / w[1:])
        out[name] = {"U_S": US, "p": float(slope), "c": float(np.exp(logc)),
                     "local_p": local.tolist()}
    if len(w) >= 3:  # U_W = U0 + a w + b w², Tw_W = T0 + a w + b w² (np.polyfit, degree 2)
        T = np.array([v["twist"] for v in path["widths"] if v["reached"]])
        for name, y, ref in (("quadratic", U, U_best), ("twist_quadratic", T, Tw_best)):
            b, a, y0 = np.polyfit(w, y, 2)
            out[name] = {"intercept": float(y0), "a": float(a), "b": float(b),
                         "intercept_minus_extrapolated_sadowsky": float(y0 - ref) if ref else None}
    if len(w) >= 4:
        from scipy.optimize import curve_fit
        guess = out["extrapolated_sadowsky"] or {"U_S": U.min() - 0.1, "c": 10.0, "p": 1.0}
        try:
            (U0, c, p), cov = curve_fit(lambda x, U0, c, p: U0 + c * x**p, w, U,
                                        p0=[guess["U_S"], guess["c"], guess["p"]], maxfev=20000)
            out["free"] = {"U_S": float(U0), "c": float(c), "p": float(p),
                           "U_S_minus_extrapolated_sadowsky": float(U0 - U_best) if U_best else None,
                           "residual_max": float(np.max(abs(U0 + c * w**p - U)))}
        except RuntimeError as err:
            out["free"] = {"error": str(err)}
    return out


def main(parts):
    results_path = ROOT / "benchmarks" / "results" / "mobius_sadowsky.json"
    old = json.loads(results_path.read_text()) if results_path.exists() else {}
    data = {"length": L, "degree": 2, "max_dense": MAX_DENSE}
    if "sadowsky" in parts:
        families = {}
        for p in GRADINGS:
            rows = []
            for n in MESHES:
                row = sadowsky_band(n, p)
                rows.append(row)
                fp = row.get("flat_point", {})
                print(json.dumps({k: v for k, v in row.items() if k != "flat_point"}), flush=True)
                if fp:
                    print("  flat point:", json.dumps(fp), flush=True)
            families[f"{p:g}"] = {"rows": rows, "fit": rate_fit(rows)}
        data["sadowsky"] = families
    else:
        data["sadowsky"] = old.get("sadowsky")
    sad = data["sadowsky"] or {}
    best = sad.get("2", {}).get("fit")
    U_best = best["energy_normalized_extrapolated"] if best else None
    Tw_best = best["twist_extrapolated"] if best else None
    data["sadowsky_best"] = {"grading": 2, "energy_normalized": U_best, "twist": Tw_best}
    for fam in sad.values():  # the error against the best extrapolation, per smallest element
        for r in fam["rows"]:
            if U_best and r["equilibrium"]:
                r["error_over_h_min"] = (r["energy_normalized"] - U_best) / r["h_min"]
    if "wunderlich" in parts:
        paths = []
        for p in W_GRADINGS:
            for n in W_MESHES:
                path = wunderlich_path(n, p)
                same = [r for r in sad.get(f"{p:g}", {}).get("rows", [])
                        if r["elements"] == n and r["equilibrium"]]
                path["fit"] = width_fits(path, same[0]["energy_normalized"] if same else None,
                                         U_best, Tw_best)
                paths.append(path)
                print(json.dumps(path), flush=True)
        data["wunderlich"] = paths
    else:
        data["wunderlich"] = old.get("wunderlich")
    report(data)
    write_results(results_path, data)


def report(data):
    """The tables."""
    for key, fam in (data["sadowsky"] or {}).items():
        print(f"\nSadowsky, grading {key} (1: uniform)")
        print(f"{'N':>5} {'h_min':>9} {'U':>11} {'Tw':>9} {'Lk':>9} {'min|q|^2':>9} {'unresolved':>10} "
              f"{'conv':>5} {'Newton':>6} {'steps':>5} {'lowest ev':>9} {'max|eta|':>8} "
              f"{'w1(S0-)':>8} {'w1(S0+)':>8} {'U next':>8} {'(U-U*)/h':>8} {'t [s]':>6}")
        for r in fam["rows"]:
            fp = r.get("flat_point", {})
            ev = r.get("lowest_eigenvalues", [np.nan])[0]
            print(f"{r['elements']:5d} {r['h_min']:9.2e} {r['energy_normalized']:11.6f} {r['twist']:9.6f} "
                  f"{r['linking_number']:9.6f} {r['min_quaternion_norm']:9.6f} "
                  f"{r['unresolved_rotation']:10.2e} {str(r['equilibrium']):>5} "
                  f"{r['newton_iterations']:6d} {r['relaxation_steps']:5d} {ev:9.2e} "
                  f"{fp.get('max_abs_eta', np.nan):8.4f} {fp.get('omega1_left', np.nan):8.4f} "
                  f"{fp.get('omega1_right', np.nan):8.4f} "
                  f"{fp.get('energy_normalized_next_elements', np.nan):8.5f} "
                  f"{r.get('error_over_h_min', np.nan):8.4f} {r['wall_time_s']:6.1f}"
                  + ("" if r.get("main_branch", True) else "  another state: not fitted"))
        f = fam["fit"]
        if f:
            print(f"  rate {f['rate']:.2f} (local {np.round(f['local_rates'], 2).tolist()}); "
                  f"U extrapolated {f['energy_normalized_extrapolated']:.6f}, "
                  f"Tw extrapolated {f['twist_extrapolated']:.6f}")
        else:
            print("  no rate (fewer than 3 converged meshes)")
    print("\nFlat point S0 = L/2 (a vertex): one-sided strains there, eta at the next vertices, "
          "max |eta| (at distance/h from S0), eta and omega3/omega1 at S0 − d")
    for key, fam in (data["sadowsky"] or {}).items():
        for r in fam["rows"]:
            fp = r.get("flat_point")
            if not fp:
                continue
            print(f"  p {key:>3} N {r['elements']:4d}: w1 {fp['omega1_left']:+.4f}|{fp['omega1_right']:+.4f} "
                  f"w3 {fp['omega3_left']:.4f}|{fp['omega3_right']:.4f} "
                  f"eta(S0∓h) {fp['eta_next_vertices'][0]:+.4f}|{fp['eta_next_vertices'][1]:+.4f} "
                  f"eta(S0∓2h) {fp['eta_second_vertices'][0]:+.4f}|{fp['eta_second_vertices'][1]:+.4f} "
                  f"max|eta| {fp['max_abs_eta']:.4f} ({fp['max_abs_eta_at_distance_over_h']:+.3f} h)")
            print(f"      d {fp['distances']}: eta {np.round(fp['eta_left_at_distances'], 4).tolist()} "
                  f"w3/w1 {np.round(fp['strain_ratio_left_at_distances'], 4).tolist()} "
                  f"w1 {np.round(fp.get('omega1_left_at_distances', []), 4).tolist()}")
    best = data.get("sadowsky_best") or {}
    if best.get("energy_normalized"):
        print(f"\nSadowsky, best estimate (grading {best['grading']}, Richardson): "
              f"U {best['energy_normalized']:.6f}, Tw {best['twist']:.6f}")
    for path in data["wunderlich"] or []:
        print(f"\nWunderlich, N = {path['elements']}, grading {path['grading']:g}: "
              f"{path['load_steps']} steps, {path['newton_iterations']} Newton iterations, "
              f"{path['wall_time_s']:.0f} s{'; stopped: ' + path['stop'] if path['stop'] else ''}")
        for v in path["widths"]:
            if v["reached"]:
                print(f"  W/L {v['width_over_length']:.4f}: U {v['energy_normalized']:.6f}  "
                      f"Tw {v['twist']:.6f}  Lk {v['linking_number']:.6f}  "
                      f"max|eta'W| {v['max_abs_eta_prime_w']:.4f}  min|q|^2 "
                      f"{v['min_quaternion_norm']:.6f}  unresolved {v['unresolved_rotation']:.1e}")
            else:
                print(f"  W/L {v['width_over_length']:.4f}: not reached")
        if path.get("dense_check_last"):
            dc = path["dense_check_last"]
            print(f"  constrained Hessian at W/L {dc['width_over_length']:.4f}: "
                  f"{dc['negative_eigenvalues']} negative, lowest {dc['lowest_eigenvalues'][0]:.3g}"
                  + (f"; left along its unstable mode: U {dc['stable_energy_normalized']:.6f}, "
                     f"Tw {dc['stable_twist']:.6f}, lowest eigenvalue "
                     f"{dc['stable_lowest_eigenvalues'][0]:.3g}" if "stable_twist" in dc else ""))
        for name in ("quadratic", "twist_quadratic"):
            f = path["fit"].get(name)
            if f:
                print(f"  fit ({name}): intercept {f['intercept']:.6f}, a {f['a']:.4g}, b {f['b']:.4g}"
                      + (f", intercept − Sadowsky extrapolation "
                         f"{f['intercept_minus_extrapolated_sadowsky']:.2e}"
                         if f["intercept_minus_extrapolated_sadowsky"] is not None else ""))
        for name, f in path["fit"].items():
            if isinstance(f, dict) and "p" in f:
                print(f"  fit ({name}): U_S {f['U_S']:.6f}, c {f['c']:.4g}, p {f['p']:.3f}"
                      + (f", local p {np.round(f['local_p'], 3).tolist()}" if "local_p" in f else "")
                      + (f", intercept − Sadowsky extrapolation {f['U_S_minus_extrapolated_sadowsky']:.2e}"
                         if f.get("U_S_minus_extrapolated_sadowsky") is not None else ""))


if __name__ == "__main__":
    main(sys.argv[1:] or ["sadowsky", "wunderlich"])
