# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A naturally helical ribbon under tension
#
# A ribbon whose natural curvature is that of a helix (ssec:helicalRibbons) is stress-free as a
# helix.  This demo checks that stress-free state, derives the family of uniform helices that
# an axial force and no axial moment hold (its force-extension curve has two folds for a
# small natural pitch: two stable helices at one tension), confirms points of that family with
# the finite elements, and follows a finite ribbon, clamped at one end and pulled at the other
# by a dead axial force, by arclength continuation with its stability at every point.
#
# Starostin & van der Heijden (PRL 101, 084301, 2008) report tension-induced multistability of
# such ribbons.  No copy of their paper or of their curves was available to this demo, so
# nothing here is compared with their numbers, nor are their boundary conditions known here.
#
# ## The stress-free helix
#
# With geodesic curvature 0, a helix of constant strains $(\omega_1^r, 0, \omega_3^r =
# \eta_r\omega_1^r)$ is stress-free when $\mathbf K_r = \mathbf K_0(\eta_r, \omega_1^r)$
# (eq:Curvature2FormMaterial0):
#
# $$(K^r_{33}, K^r_{13}, K^r_{11}) = (-\omega_1^r,\ \omega_1^r\eta_r,\ -\omega_1^r\eta_r^2),$$
#
# the scene key `ribbon.natural_curvature`.  Its centre-line has curvature $\omega_1^r$ and
# torsion $\omega_3^r$, so radius and pitch
#
# $$r = \frac{1}{\omega_1^r(1+\eta_r^2)}, \qquad p = \frac{2\pi\eta_r}{\omega_1^r(1+\eta_r^2)}.$$
#
# The energy (eq:2Dplateenergy) is zero for a flat ribbon; at $\mathbf K = \mathbf K_r$ the
# full plate energy (the sum of squares of $\mathbf K - \mathbf K_r$) is zero, so with
# $\det\mathbf K_r = 0$ the package's energy there is
# $E_r = -\tfrac{D}{2}WL\,\mathrm{tr}\,\mathbf K_r^2 = -\tfrac{D}{2}WL\,(\omega_1^r)^2(1+\eta_r^2)^2$,
# whatever $\nu$.
#
# ## The helical family under tension
#
# A uniform helix $(\omega_1, \eta)$, $\eta' = 0$ (Sadowsky's and Wunderlich's energies agree),
# has the energy per length (eq:Energy4, $\nu = 0$: $\mathbf Q_r = \mathbf K_r$)
#
# $$e = \tfrac{B}{2}\big[\omega_1^2(1+\eta^2)^2 - 2\,\omega_1\,\pi(\eta)\big],\qquad
# \pi(\eta) = \omega_1^r(1+\eta\eta_r)^2,\qquad B = DW.$$
#
# As in demos/helix, $M_3 = e_{,\eta}/\omega_1$, $M_1 = e_{,\omega_1} - \eta M_3$, $M_2 = 0$, the
# force lies along the axis $\boldsymbol\omega/|\boldsymbol\omega|$ with
# $f = |\boldsymbol\omega|(M_3 - \eta M_1)$, and the axial moment is
# $\omega_1 e_{,\omega_1}/|\boldsymbol\omega|$.  With no axial moment (an end free to turn about
# the axis) $e_{,\omega_1} = 0$: $\omega_1 = \pi(\eta)/(1+\eta^2)^2$, and then
#
# $$f(\eta) = (1+\eta^2)^{3/2}\,e_{,\eta}
#   = 2B(\omega_1^r)^2\,\frac{(1+\eta\eta_r)^3(\eta-\eta_r)}{(1+\eta^2)^{3/2}},
# \qquad \xi = \frac{\eta}{\sqrt{1+\eta^2}},$$
#
# $\xi$ the extension per unit length ($f = \mathrm d e^*/\mathrm d\xi$ for the reduced energy
# $e^*$).  For $\eta_r = 0$, $f$ has a maximum and falls to 0; for small $\eta_r > 0$ it rises,
# falls and rises again (as $\eta_r^3\eta$): two folds, and between their tensions three
# helices, the two with $\mathrm df/\mathrm d\xi > 0$ stable within the family under a dead
# axial load.  Above a threshold of $\eta_r$ the folds merge and $f$ is monotone.

# +
import copy
import json
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.optimize import brentq

from fem_ribbon import exact, kinematics as kin, logs
from fem_ribbon.scene import apply_overrides, scene_from_dict
from fem_ribbon.simulation import run

logs.configure()  # the run's lines on the console: the library prints nothing itself
QUICK = os.environ.get("FEM_RIBBON_DEMO_QUICK") == "1"
rank0 = MPI.COMM_WORLD.rank == 0
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "helical_ribbon"
base = apply_overrides(tomllib.loads((here / "helical_ribbon.toml").read_text()), sys.argv[1:])
K33, K13, K11 = base["ribbon"]["natural_curvature"]
w1r, eta_r = -K33, K13 / -K33
L, W, D = (base["ribbon"][k] for k in ("length", "width", "bending_modulus"))
B = D * W
assert abs(K11 + w1r * eta_r**2) <= 1e-12 * w1r  # det K_r = 0: a developable natural shape


def scene_of(raw):
    return scene_from_dict(raw, source=str(here / "helical_ribbon.toml"))
# -

# ## 1. The stress-free helix
#
# The scene without its load: the start is the helix of the natural strains, turned so that its
# axis is $\mathbf e_x$.  Newton has nothing to do; the energy is $E_r$, and the radius and
# pitch measured on the computed centre-line (the axis fitted as the mean tangent, a circle
# fitted to the centre-line projected across it) are the closed form's.  (Without the strain
# penalty: the penalty vanishes only where q' = q omega / 2 pointwise, which the interpolated
# quaternion of a helix satisfies only up to the discretization error, so with it the discrete
# stress-free state moves off the exact helix by that error.)

# +
raw = copy.deepcopy(base)
raw["load"] = {}
raw["continuation"] = {}
raw["mesh"]["strain_penalty"] = 0.0  # see below
rest = run(scene_of(raw), out / "stress_free")
E_r = -0.5 * D * W * L * w1r**2 * (1.0 + eta_r**2) ** 2
S = np.linspace(0.0, L, 401)
v = rest.sampler.at(S)
x, t = v["x"], v["d3"]
axis = np.trapz(t, S, axis=0)
axis /= np.linalg.norm(axis)  # whole turns: the mean tangent
e1 = np.cross(axis, [0.0, 0.0, 1.0]); e1 /= np.linalg.norm(e1)
e2 = np.cross(axis, e1)
u, w = x @ e1, x @ e2
# circle u² + w² + a u + b w + c = 0, least squares
a, b, c = np.linalg.lstsq(np.c_[u, w, np.ones_like(u)], -(u**2 + w**2), rcond=None)[0]
radius = np.sqrt(a**2 / 4 + b**2 / 4 - c)
phase = np.unwrap(np.arctan2(w + b / 2, u + a / 2))
pitch = 2.0 * np.pi * np.polyfit(S, x @ axis, 1)[0] / abs(np.polyfit(S, phase, 1)[0])
r_exact = 1.0 / (w1r * (1.0 + eta_r**2))
p_exact = 2.0 * np.pi * eta_r / (w1r * (1.0 + eta_r**2))
E = rest.summary["energy"]
err_omega = np.max(np.abs(v["omega"] - [w1r, 0.0, w1r * eta_r]))
err_M = np.max(np.abs(v["M"])) / (B * w1r)
if rank0:
    print(f"stress-free helix: E = {E:.15f}, E_r = {E_r:.15f}, (E - E_r)/|E_r| = "
          f"{(E - E_r) / abs(E_r):.1e}; max |omega - omega_r| = {err_omega:.1e}, "
          f"max |M|/(B w1r) = {err_M:.1e}")
    print(f"radius {radius:.12f} (closed form {r_exact:.12f}), pitch {pitch:.12f} "
          f"(closed form {p_exact:.12f}), axis {np.round(axis, 12)}")
eps = np.finfo(float).eps
assert abs(E - E_r) < 1e3 * eps * abs(E_r) and err_omega < 1e-10 * w1r and err_M < 1e-12
# the centre-line between nodes is a degree-2 polynomial: radius and pitch to that accuracy
assert abs(radius / r_exact - 1.0) < 1e-4 and abs(pitch / p_exact - 1.0) < 1e-4
# -

# ## 2. The helical family: folds in closed form
#
# $f$ in units of $2B(\omega_1^r)^2$; its folds are the zeros of $\mathrm df/\mathrm d\eta$.

# +


def family(eta, er, w1=1.0, Bs=0.5):
    """Torque-free uniform helices: (omega1, f, xi) for natural (w1, er), stiffness B = Bs."""
    w = w1 * (1.0 + eta * er) ** 2 / (1.0 + eta**2) ** 2
    f = 2.0 * Bs * w1**2 * (1.0 + eta * er) ** 3 * (eta - er) / (1.0 + eta**2) ** 1.5
    return w, f, eta / np.sqrt(1.0 + eta**2)


def folds(er, eta_max=200.0, n=20001):
    """The etas where df/deta = 0 beyond eta_r (brentq between sign changes on a fine grid)."""
    df = lambda e: np.gradient(family(np.array([e - 1e-6, e, e + 1e-6]), er)[1], 1e-6)[1]
    grid = np.geomspace(er + 1e-3, eta_max, n)
    d = np.array([df(e) for e in grid])
    return [brentq(df, grid[i], grid[i + 1], xtol=1e-14) for i in np.where(d[:-1] * d[1:] < 0)[0]]


for er in (0.1, 0.2, eta_r, 0.5, 1.0):
    fs = folds(er)
    if rank0:
        print(f"eta_r = {er}: folds at " + (", ".join(
            f"eta = {e:.6f} (xi = {family(e, er)[2]:.6f}, f/(2 B w1r^2) = {family(e, er)[1]:.6f})"
            for e in fs) or "none (monotone)"))
fold_etas = folds(eta_r)
assert len(fold_etas) == 2 and folds(1.0) == []
f_max, f_min = (family(e, eta_r, w1r, B)[1] for e in fold_etas)  # N: upper, lower fold
# -

# ## 3. Three helices at one tension, by finite elements
#
# At $f = (f_{\max} + f_{\min})/2$ the family has three helices.  Each is solved by the finite
# elements as in demos/helix: a ribbon clamped at $S = 0$ (frame of the lab) and free at
# $S = L$ under the dead force $f\,\boldsymbol\omega/|\boldsymbol\omega|$ and the dead moment
# $M_1\mathbf d_1 + M_3\mathbf d_3$ (the helix's own wrench), from a start 1% off.  The computed
# strains are the family's.

# +
f_mid = 0.5 * (f_max + f_min)
g = lambda e: family(e, eta_r, w1r, B)[1] - f_mid
roots = [brentq(g, eta_r, fold_etas[0]), brentq(g, *fold_etas), brentq(g, fold_etas[1], 1e3)]
worst = 0.0
for k, eta in enumerate(roots[2:] if QUICK else roots):
    w1 = family(eta, eta_r, w1r, B)[0]
    M3 = 0.5 * B * (4 * w1**2 * eta * (1 + eta**2) - 4 * w1 * w1r * eta_r * (1 + eta * eta_r)) / w1
    M = (-eta * M3, 0.0, M3)  # torque-free: e_omega1 = 0
    omega = (w1, 0.0, eta * w1)
    f = exact._helix_force(omega, M)
    assert abs(f / f_mid - 1.0) < 1e-10  # the family's tension, by the Kirchhoff balance
    _, d = exact.helix_frame(omega, [0.0, L])
    ax = sum(wi * np.asarray(e) for wi, e in zip(omega, kin.E))
    raw = copy.deepcopy(base)
    raw["load"], raw["continuation"] = {}, {}
    raw["start"] = {"type": "clamped"}
    raw["end"] = {"type": "free", "force": (f * ax / np.linalg.norm(ax)).tolist(),
                  "moment": sum(M[i] * d[i][:, 1] for i in range(3)).tolist()}
    raw["initial"] = {"shape": "helix", "helix_strains": [1.01 * w1, 0.0, 1.01 * eta * w1],
                      "eta": 0.99 * eta}
    raw["output"]["observables"] = ["energy", "end_force"]
    sim = run(scene_of(raw), out / f"family_{k}")
    vs = sim.sampler.at(np.linspace(0.0, L, 41))
    err = max(np.max(np.abs(vs["omega"] - omega)) / w1r, np.max(np.abs(vs["eta"] - eta)))
    worst = max(worst, err)
    if rank0:
        print(f"f = {f:.6f} N: eta = {eta:.6f}, xi = {eta / np.hypot(1, eta):.6f}, "
              f"df/dxi {'> 0 (stable)' if g(eta * 1.0001) > g(eta) else '< 0 (unstable)'}; "
              f"FE max strain error / w1r, eta error: {err:.1e}")
assert worst < 1e-6
# -

# ## 4. A finite ribbon pulled by a dead force: continuation with stability
#
# The scene [helical_ribbon.toml](helical_ribbon.toml): clamped start, free end, dead force
# $F\mathbf e_x$ along the natural axis ramped by arclength continuation, the count of negative
# eigenvalues of the constrained Hessian at every point.  The force acts at the end point, a
# radius off the axis, so the ribbon is not a uniform helix: it bends towards the force line.
# Sadowsky's model, and Wunderlich's at two widths (full run only).

# +
cases = [("sadowsky", W)] if QUICK else [("sadowsky", W), ("wunderlich", W),
                                         ("wunderlich", 2.5 * W)]
results = {}
for model, width in cases:
    raw = copy.deepcopy(base)
    raw["model"] = model
    raw["ribbon"]["width"] = width
    if QUICK:
        raw["mesh"]["elements"] = 24
        raw["continuation"].update(t_max=0.45)  # past both folds
    name = f"{model}_W{width:g}"
    sim = run(scene_of(raw), out / name)
    c = sim.summary["continuation"]
    if rank0:
        pts = json.loads((out / name / "branch.json").read_text())["points"]
        fl = [sp for sp in c["specials"] if sp["kind"] == "fold"]
        results[name] = (pts, fl)
        print(f"{name}: {len(pts)} points, F from {pts[0]['end.force'][0]:.3f} to "
              f"{pts[-1]['end.force'][0]:.3f} N, extension x_end from "
              f"{pts[0]['end_position'][0]:.4f} to {pts[-1]['end_position'][0]:.4f} m, "
              f"negative counts {sorted({p['negative'] for p in pts})}, folds "
              f"{[round(sp['end.force'][0], 6) for sp in fl]}, max unresolved rotation "
              f"{max(p['unresolved_rotation'] for p in pts):.2e}")
        for p in pts[:: max(1, len(pts) // 8)]:
            print(f"   F = {p['end.force'][0]:8.4f} N  x_end = {p['end_position'][0]:.5f}  "
                  f"E = {p['energy']:.6f}  negative {p['negative']}")
# -

# The Sadowsky ribbon: stable from the stress-free helix up to the first fold, unstable (one
# negative eigenvalue) between the two folds, stable again beyond the second: between the two
# folds' tensions the same dead force holds two stable ribbons (the other models: see above).

# +
if rank0:
    pts, fl = results[f"sadowsky_W{W:g}"]
    assert [(sp["negative_before"], sp["negative_after"]) for sp in fl] == [(0, 1), (1, 0)]
    F_up, F_down = (sp["end.force"][0] for sp in fl)
    assert F_down < F_up
    pattern = [p["negative"] for p in pts]
    runs = [n for i, n in enumerate(pattern) if i == 0 or n != pattern[i - 1]]
    assert runs == [0, 1, 0], pattern
    both = [p for p in pts if F_down < p["end.force"][0] < F_up and p["negative"] == 0]
    assert min(p["end_position"][0] for p in both) < max(p["end_position"][0] for p in both)
    print(f"multistable for {F_down:.6f} N < F < {F_up:.6f} N "
          f"(F L^2/B from {F_down * L**2 / B:.3f} to {F_up * L**2 / B:.3f})")
# -
