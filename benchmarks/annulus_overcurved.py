"""Diagnostic: why no lobed branch of the overcurved annulus (kappa_g L > 2 pi) is found.

Three measurements (benchmarks/results/annulus_overcurved.md says what they mean):
1. The flat annulus (kappa_g L = 2 pi) of demos/annulus with a uniform in-plane moment
   M2 = lam_g = m (R = 0, M1 = M3 = lam_d = 0), an equilibrium for every m: the lowest
   eigenvalues of the constrained Hessian with eta held (shape metric, dense) at several m, the
   Fourier number of omega1 in each mode, and the critical m of the cone and of the n = 2 pair
   (brentq), against the closed forms m = kappa K (cone) and m = (1 - n²) kappa K (eta = 0).
2. Continuation.switch from the n = 2 critical point along its mode: every corrector tried.
3. The first-order solution with eta free in Sadowsky's limit (numpy): theta' = (kappa -
   m cos⁴theta / K) / 2, eta = tan theta, omega1 ∝ cos⁴theta exp(-∫ m cos³ sin / K); for k
   windings of theta the m it needs, and the frame's closure defect at amplitudes a (O(a²):
   it closes at first order) with the coefficient of alpha = -C a².
    PYTHONPATH=$PWD:$PWD/benchmarks /work/main/.venv/bin/python benchmarks/annulus_overcurved.py \
        [--elements 32] [--out benchmarks/results/annulus_overcurved.json]
"""
import argparse
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.integrate import quad, solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq

from common import write_results

HERE = Path(__file__).resolve().parent
SCENE = HERE.parent / "demos" / "annulus" / "annulus.toml"


def flat_annulus(elements):
    """The flat annulus of the demo at alpha = 0 (its ramp towards alpha < 0), solved once."""
    from fem_ribbon.formulation import Formulation
    from fem_ribbon.observables import Sampler
    from fem_ribbon.problem import Problem
    from fem_ribbon.scene import read_scene_file, scene_from_dict
    from fem_ribbon.solver import NonlinearSolver
    from fem_ribbon.starts import set_start
    d = read_scene_file(SCENE)
    L = d["ribbon"]["length"]
    k0 = 2.0 * np.pi / L
    d["ribbon"]["geodesic_curvature"] = k0
    d["initial"]["helix_strains"] = [0.0, k0, 0.0]
    d["load"]["ramp"][0].update(start=k0, stop=k0 + 0.5 / L)  # t = 1: alpha = -0.5
    d["mesh"]["elements"] = elements
    fm = Formulation(scene_from_dict(d), MPI.COMM_WORLD)
    set_start(fm)
    solver = NonlinearSolver(fm, "ribbon_", {}, {})
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    solver.solve()  # the multipliers are not unique at the flat annulus: set below
    W = d["ribbon"]["width"] / L
    c = np.log((1 + np.pi * W) / (1 - np.pi * W)) / (2 * np.pi * W)  # kappa W = 2 pi W, L = 1
    return fm, solver, problem, Sampler(fm), 2 * np.pi * c  # kappa K, dimensionless


def set_moment(fm, base, m):
    """The flat state `base` with R = 0, M = (0, m, 0), lam = (m, 0)."""
    fm.u.x.array[:] = base
    for name, comp, width in (("R", None, 3), ("M", 1, 3), ("lam", 0, 2)):
        dofs = fm.space.collapse(name)[1]
        A = np.zeros((len(dofs) // width, width))
        if comp is not None:
            A[:, comp] = m
        fm.u.x.array[dofs] = A.ravel()
    fm.u.x.scatter_forward()


def modes_at(fm, solver, count=6):
    """Lowest eigenvalues (eta held, shape metric) and the dominant Fourier number of omega1."""
    from fem_ribbon.stability import constrained_hessian_modes
    values, _, modes = constrained_hessian_modes(solver, count, vectors=True, hold=("eta",),
                                                 metric="shape", method="dense")
    V, dofs = fm.space.collapse("omega")
    S = V.tabulate_dof_coordinates()[:, 0]
    order = np.argsort(S)
    out = []
    for j in range(len(values)):
        w1 = modes[dofs, j].reshape(-1, 3)[order, 0]
        amps = [abs(np.sum(w1 * np.exp(-2j * np.pi * n * S[order]))) for n in range(6)]
        out.append({"eigenvalue": float(values[j]), "fourier_n": int(np.argmax(amps))})
    return values, modes, out


def flat_spectrum(elements):
    fm, solver, problem, sampler, kK = flat_annulus(elements)
    base = fm.u.x.array.copy()
    rows = []
    for ratio in (1.0, 0.0, -1.0, -3.0, -6.4641016, -8.0):
        set_moment(fm, base, ratio * kK)
        rows.append({"m_over_kappa_K": ratio, "residual": float(problem.residual_norm()),
                     "modes": modes_at(fm, solver)[2]})
        print(f"m/(kappa K) = {ratio:+.3f}: " + ", ".join(
            f"{r['eigenvalue']:+.3e} (n={r['fourier_n']})" for r in rows[-1]["modes"]))

    def lowest(m, j=0):
        set_moment(fm, base, m)
        return modes_at(fm, solver, 3)[0][j]
    cone = brentq(lowest, 0.5 * kK, 1.5 * kK, xtol=1e-12)
    lobe = brentq(lowest, -3.5 * kK, -2.5 * kK, xtol=1e-12)
    set_moment(fm, base, lobe)
    values, modes, described = modes_at(fm, solver, 4)
    print(f"critical m/(kappa K): cone {cone / kK:.9f}, n = 2 {lobe / kK:.9f}; there {values}")
    return {"elements": elements, "kappa_K": kK, "rows": rows,
            "critical_cone_over_kappa_K": cone / kK, "critical_n2_over_kappa_K": lobe / kK,
            "at_n2": described}, (fm, solver, problem, sampler, base, lobe, modes)


def switch_attempt(live, steps=10):
    """Continuation.switch's first step off the n = 2 point along its mode, every corrector."""
    from fem_ribbon.continuation import Continuation, ContinuationSettings
    fm, solver, problem, sampler, base, lobe, modes = live
    set_moment(fm, base, lobe)
    state = problem.state()
    mode = state.duplicate()
    mode.array[:] = modes[:mode.getLocalSize(), 0]
    cont = Continuation(problem, ContinuationSettings(ds=0.01, ds_min=1e-7, max_points=2,
                                                      t_min=-0.5, t_max=1.0), energy=sampler.energy)
    problem.set_parameter(0.0)
    tries = []
    phi = mode.copy()
    phi.scale(1.0 / np.sqrt(cont._dot(phi, phi)))
    ds = 0.01
    for _ in range(steps):
        ok, its, res, why = cont.correct(state, 0.0, phi, 0.0, ds)
        tries.append({"ds": ds, "converged": bool(ok), "iterations": its, "residual": float(res),
                      "why": why, "t": problem.t,
                      "alpha": float(-0.5 * problem.t)})
        print(f"  switch ds = {ds:.3g}: ok {ok}, {its} its, |F| = {res:.3e} {why}, t = {problem.t:.3g}")
        if ok:
            set_moment(fm, base, lobe)
            tries[-1]["eigenvalues_after"] = None
            break
        ds *= 0.5
    return tries


def sadowsky_first_order(k, amplitudes=(1e-2, 2e-2), n=4000):
    """The first-order solution with eta free (Sadowsky's limit, L = 1, kappa = 2 pi) with k
    windings of theta: the m it needs and its closure defect at the given amplitudes."""
    kap = 2 * np.pi
    r = brentq(lambda r: quad(lambda t: 1 / (1 - r * np.cos(t) ** 4), 0, np.pi)[0] - np.pi / k,
               -1e4, 0.999)
    mh = r * kap
    sol = solve_ivp(lambda S, y: [(kap - mh * np.cos(y[0]) ** 4) / 2,
                                  -mh * np.cos(y[0]) ** 3 * np.sin(y[0])],
                    (0, 1), [0.3, 0.0], rtol=1e-12, atol=1e-12, dense_output=True)
    S = (np.arange(n) + 0.5) / n
    th, lg = sol.sol(S)
    w = np.cos(th) ** 4 * np.exp(lg)
    hat = lambda o: np.array([[0, -o[2], o[1]], [o[2], 0, -o[0]], [-o[1], o[0], 0]])
    defects = []
    for a in amplitudes:
        R, x = np.eye(3), np.zeros(3)
        for o in np.stack([a * w, kap * np.ones_like(w), a * np.tan(th) * w], 1):
            Rn = R @ expm(hat(o) / n)
            x, R = x + 0.5 * (R[:, 2] + Rn[:, 2]) / n, Rn
        rot = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        defects.append({"a": a, "rotation": rot.tolist(), "position": x.tolist()})
    C = -defects[0]["rotation"][1] / amplitudes[0] ** 2
    return {"k": k, "m_over_kappa_K": r, "winding_over_pi": float(sol.sol(1.0)[0] - 0.3) / np.pi,
            "min_omega1_over_a": float(w.min()), "max_abs_eta": float(np.abs(np.tan(th)).max()),
            "closure": defects, "alpha_coefficient": C}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elements", type=int, default=32)
    ap.add_argument("--out", default=str(HERE / "results" / "annulus_overcurved.json"))
    args = ap.parse_args()
    from fem_ribbon import compat
    compat.quiet_jit_logs()
    flat, live = flat_spectrum(args.elements)
    data = {"scene": str(SCENE.relative_to(HERE.parent)), "flat_annulus": flat,
            "switch_n2": switch_attempt(live),
            "sadowsky_first_order": [sadowsky_first_order(k) for k in (2, 3)]}
    for s in data["sadowsky_first_order"]:
        print(f"Sadowsky k = {s['k']}: m/(kappa K) = {s['m_over_kappa_K']:.6f}, alpha = "
              f"-{s['alpha_coefficient']:.3f} a², closure {s['closure']}")
    write_results(args.out, data)


if __name__ == "__main__":
    main()
