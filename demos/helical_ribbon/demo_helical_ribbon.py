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
# Starostin & van der Heijden (PRL 101, 084301, 2008) report, for their model of such ribbons,
# hysteresis for low-pitch ribbons "of arbitrary material properties", a first-order transition
# between two helical states, non-uniform uncoiling with hysteresis under controlled tension, and,
# at very low pitch, a ribbon that shears and releases almost planar loops.  Only their abstracts
# were available to this demo: nothing here is compared with their numbers or their boundary
# conditions, only with those qualitative statements (section 2 and the end).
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
# has the energy per length (eq:Energy4,
# $\mathbf Q_r = \mathbf K_r + \nu\,\mathrm{cof}\,\mathbf K_r$)
#
# $$e = \tfrac{B}{2}\big[\omega_1^2(1+\eta^2)^2 - 2\,\omega_1\,\pi(\eta)\big],\qquad
# \pi(\eta) = \omega_1^r\big[(1+\eta\eta_r)^2 + \nu(\eta-\eta_r)^2\big],\qquad B = DW.$$
#
# As in demos/helix, $M_3 = e_{,\eta}/\omega_1$, $M_1 = e_{,\omega_1} - \eta M_3$, $M_2 = 0$, the
# force lies along the axis $\boldsymbol\omega/|\boldsymbol\omega|$ with
# $f = |\boldsymbol\omega|(M_3 - \eta M_1)$, and the axial moment is
# $\omega_1 e_{,\omega_1}/|\boldsymbol\omega|$.  With no axial moment (an end free to turn about
# the axis) $e_{,\omega_1} = 0$: $\omega_1 = \pi(\eta)/(1+\eta^2)^2$, and then
#
# $$f(\eta) = (1+\eta^2)^{3/2}\,e_{,\eta}
#   = 2B(\omega_1^r)^2(1-\nu)\,\frac{(1+\eta\eta_r)(\eta-\eta_r)
#     \big[(1+\eta\eta_r)^2+\nu(\eta-\eta_r)^2\big]}{(1+\eta^2)^{3/2}},
# \qquad \xi = \frac{\eta}{\sqrt{1+\eta^2}},$$
#
# $\xi$ the extension per unit length ($f = \mathrm d e^*/\mathrm d\xi$ for the reduced energy
# $e^*$).  For $\eta_r = 0$, $\nu = 0$, $f$ has a maximum and falls to 0; for small $\eta_r > 0$
# it rises, falls and rises again: two folds, and between their tensions three helices, the two
# with $\mathrm df/\mathrm d\xi > 0$ stable within the family under a dead axial load.  Above a
# threshold $\eta_r^*(\nu)$ the folds merge and $f$ is monotone.  (At $\nu = 1$, outside the
# physical range, $f \equiv 0$: every helix of the family is free.)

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
# $f$ in units of $2B(\omega_1^r)^2$; its folds are the zeros of $\mathrm df/\mathrm d\eta$.  The
# threshold $\eta_r^*(\nu)$ (by bisection on the number of folds) falls with $\nu$ but stays
# positive for every $\nu$ in $[0, 1/2]$: a low enough natural pitch gives two folds, hence a
# bistable window and hysteresis under a dead tension, whatever the Poisson ratio, and a high
# pitch a monotone curve, as Starostin & van der Heijden state for their model.  The jump at a
# fold goes from one uniform helix of the family to another of a different pitch: a first-order
# transition between two helical states.

# +


def family(eta, er, w1=1.0, Bs=0.5, nu=0.0):
    """Torque-free uniform helices: (omega1, f, xi) for natural (w1, er), stiffness B = Bs."""
    pi = w1 * ((1.0 + eta * er) ** 2 + nu * (eta - er) ** 2)
    f = (2.0 * Bs * w1**2 * (1.0 - nu) * (1.0 + eta * er) * (eta - er)
         * ((1.0 + eta * er) ** 2 + nu * (eta - er) ** 2) / (1.0 + eta**2) ** 1.5)
    return pi / (1.0 + eta**2) ** 2, f, eta / np.sqrt(1.0 + eta**2)


def folds(er, nu=0.0, eta_max=1e4, n=200001):
    """The etas where df/deta = 0 beyond eta_r (brentq between sign changes on a fine grid)."""
    h = 1e-6
    df = lambda e: (family(e + h * e, er, nu=nu)[1] - family(e - h * e, er, nu=nu)[1]) / (2 * h * e)
    grid = np.geomspace(er + 1e-3, eta_max, n)
    d = df(grid)
    return [brentq(df, grid[i], grid[i + 1], xtol=1e-14) for i in np.where(d[:-1] * d[1:] < 0)[0]]


def threshold(nu, lo=0.01, hi=1.0):
    """eta_r*(nu): two folds below, none above (bisection to 1e-6)."""
    assert len(folds(lo, nu)) == 2 and folds(hi, nu) == []
    while hi - lo > 1e-6:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if len(folds(mid, nu)) == 2 else (lo, mid)
    return 0.5 * (lo + hi)


for er in (0.1, 0.2, eta_r, 0.5, 1.0):
    fs = folds(er)
    if rank0:
        print(f"eta_r = {er}: folds at " + (", ".join(
            f"eta = {e:.6f} (xi = {family(e, er)[2]:.6f}, f/(2 B w1r^2) = {family(e, er)[1]:.6f})"
            for e in fs) or "none (monotone)"))
fold_etas = folds(eta_r)
assert len(fold_etas) == 2 and folds(1.0) == []
f_max, f_min = (family(e, eta_r, w1r, B)[1] for e in fold_etas)  # N: upper, lower fold
thresholds = {nu: threshold(nu) for nu in (0.0, 0.25, 0.5)}
if rank0:
    print("threshold natural pitch eta_r*(nu): " + ", ".join(
        f"nu = {nu}: {t:.5f} (pitch angle {np.degrees(np.arctan(t)):.2f} deg)"
        for nu, t in thresholds.items()))
ts = list(thresholds.values())
assert eta_r < ts[0] and all(a > b > 0.0 for a, b in zip(ts, ts[1:]))
# -

# ## 3. Three helices at one tension, by finite elements
#
# At $f = (f_{\max} + f_{\min})/2$ the family has three helices.  Each is solved by the finite
# elements as in demos/helix: a ribbon clamped at $S = 0$ (frame of the lab) and free at
# $S = L$ under the dead force $f\,\boldsymbol\omega/|\boldsymbol\omega|$ and the dead moment
# $M_1\mathbf d_1 + M_3\mathbf d_3$ (the helix's own wrench), from a start 1% off.  The computed
# strains are the family's.

# The same check at $\nu = 0.3$ on one helix ($\eta = 2$): the closed-form $f$ with $\nu$ is
# the Kirchhoff balance's, and the finite elements hold that helix under its own wrench.

# +
f_mid = 0.5 * (f_max + f_min)
g = lambda e: family(e, eta_r, w1r, B)[1] - f_mid
roots = [brentq(g, eta_r, fold_etas[0]), brentq(g, *fold_etas), brentq(g, fold_etas[1], 1e3)]
checks = [(eta, 0.0) for eta in (roots[2:] if QUICK else roots)] + [(2.0, 0.3)]
worst = 0.0
for k, (eta, nu) in enumerate(checks):
    w1, f_family, _ = family(eta, eta_r, w1r, B, nu)
    # e_eta = (B/2)[w1^2 4 eta (1+eta^2) - 2 w1 pi'(eta)], M3 = e_eta / w1
    dpi = 2.0 * w1r * (eta_r * (1 + eta * eta_r) + nu * (eta - eta_r))
    M3 = 0.5 * B * (4 * w1**2 * eta * (1 + eta**2) - 2 * w1 * dpi) / w1
    M = (-eta * M3, 0.0, M3)  # torque-free: e_omega1 = 0
    omega = (w1, 0.0, eta * w1)
    f = exact._helix_force(omega, M)
    assert abs(f / f_family - 1.0) < 1e-10  # the family's tension, by the Kirchhoff balance
    _, d = exact.helix_frame(omega, [0.0, L])
    ax = sum(wi * np.asarray(e) for wi, e in zip(omega, kin.E))
    raw = copy.deepcopy(base)
    raw["load"], raw["continuation"] = {}, {}
    raw["ribbon"]["poisson_ratio"] = nu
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
        stable = family(eta * 1.0001, eta_r, w1r, B, nu)[1] > f_family
        print(f"nu = {nu}: f = {f:.6f} N: eta = {eta:.6f}, xi = {eta / np.hypot(1, eta):.6f}, "
              f"df/dxi {'> 0 (stable)' if stable else '< 0 (unstable)'}; "
              f"FE max strain error / w1r, eta error: {err:.1e}")
assert worst < 1e-6
# -

# ## 4. A finite ribbon pulled by a dead force: continuation with stability
#
# The scene [helical_ribbon.toml](helical_ribbon.toml): clamped start, free end, dead force
# $F\mathbf e_x$ along the natural axis ramped by arclength continuation, the count of negative
# eigenvalues of the constrained Hessian at every point.  The force acts at the end point, a
# radius off the axis, so the ribbon is not a uniform helix: it bends towards the force line.
#
# Sadowsky's model on 48 elements, with pictures (full run: `branch_point_0.png`, the stress-free
# start; `branch_point_8.png` and `branch_point_14.png`, the two stable ribbons at about the same
# force, before the first fold and after the second; `fold_1.png`, `fold_2.png`; `ribbon.png`
# at the end of the path), and, up to $F L^2/B = 180$ (past both folds), on 24 and 96 elements
# for the folds' mesh convergence; Wunderlich's model at two widths, the ramp scaled with $B = DW$
# so that the same load fraction is the same $F L^2/B$ (Sadowsky's energy is proportional to
# $W$: its folds in $F L^2/B$ do not depend on $W$).  A clamped Wunderlich end holds
# $\eta = 0$ (its straight clamped edge is a generatrix), where the free helix has
# $\eta \geq \eta_r$: a boundary layer of width $\sim W$ next to the clamp, whose $|\eta' W|$
# grows with the tension towards the developable model's limit 2, where a longer path stops;
# hence the bound (the runs print their largest $|\eta' W|$).  A third Wunderlich run at
# $W = 0.05$ leaves $\eta$ free at the clamp (`start.eta = "natural"`), to tell that boundary
# layer from the width's effect on the bulk.  Quick mode: Sadowsky on 24 elements only.

# +
t_fold = 0.45  # load fraction past both folds: F L^2/B = 8 t L^2/(D W) = 180
cases = {"sadowsky_N24": ("sadowsky", W, 24, t_fold, {})}
if not QUICK:
    cases = {"sadowsky_N48": ("sadowsky", W, 48, 1.0, {}), **cases,
             "sadowsky_N96": ("sadowsky", W, 96, t_fold, {}),
             "wunderlich_W0.02": ("wunderlich", W, 48, t_fold, {}),
             "wunderlich_W0.05": ("wunderlich", 2.5 * W, 48, t_fold, {}),
             "wunderlich_W0.05_free_eta": ("wunderlich", 2.5 * W, 48, t_fold, {"eta": "natural"})}
MAIN = "sadowsky_N24" if QUICK else "sadowsky_N48"
PICTURED = [0, 8, 14]  # main-branch points pictured (full run), checked below
results = {}
for name, (model, width, elements, t_max, start) in cases.items():
    raw = copy.deepcopy(base)
    raw["model"] = model
    raw["ribbon"]["width"] = width
    raw["start"].update(start)
    raw["mesh"]["elements"] = elements
    raw["load"]["ramp"][0]["stop"] = [x * width / W for x in raw["load"]["ramp"][0]["stop"]]
    raw["continuation"].update(t_max=t_max)
    if name == MAIN and not QUICK:
        raw["output"]["picture"] = True
        raw["continuation"]["xdmf_points"] = PICTURED
    sim = run(scene_of(raw), out / name)
    c = sim.summary["continuation"]
    if rank0:
        pts = json.loads((out / name / "branch.json").read_text())["points"]
        fl = [sp for sp in c["specials"] if sp["kind"] == "fold"]
        Bw = D * width
        results[name] = dict(points=pts, folds=fl, B=Bw, width=width, model=model,
                             elements=elements,
                             eta_prime_w=max(p.get("max_abs_eta_prime_w", 0.0) for p in pts))
        print(f"{name}: {len(pts)} points, F from {pts[0]['end.force'][0]:.3f} to "
              f"{pts[-1]['end.force'][0]:.3f} N, extension x_end from "
              f"{pts[0]['end_position'][0]:.4f} to {pts[-1]['end_position'][0]:.4f} m, "
              f"negative counts {sorted({p['negative'] for p in pts})}, folds "
              f"{[round(sp['end.force'][0], 6) for sp in fl]} N = "
              f"{[round(sp['end.force'][0] * L**2 / Bw, 4) for sp in fl]} B/L^2, "
              f"max unresolved rotation {max(p['unresolved_rotation'] for p in pts):.2e}"
              + (f", max |eta' W| {results[name]['eta_prime_w']:.3f}" if model == "wunderlich"
                 else ""))
        if name == MAIN:
            for p in pts[:: max(1, len(pts) // 8)]:
                print(f"   F = {p['end.force'][0]:8.4f} N  x_end = {p['end_position'][0]:.5f}  "
                      f"E = {p['energy']:.6f}  negative {p['negative']}")
# -

# Every run: stable from the stress-free helix up to the first fold, unstable (one negative
# eigenvalue) between the two folds, stable again beyond the second: between the two folds'
# tensions the same dead force holds two stable ribbons, and a ribbon loaded past the first
# fold would jump to the longer one, unloaded below the second back to the shorter one
# (hysteresis under a dead, i.e. controlled, tension; the shapes are not uniform helices). The
# finite ribbon's folds lie below both of the uniform family's ($f_{\min}$ and $f_{\max}$): the
# clamp and the off-axis force.

# +


def fold_tensions(name):
    """The two folds' F L^2/B of a run, after checking the stability pattern 0, 1, 0."""
    r = results[name]
    fl, pts = r["folds"], r["points"]
    assert [(sp["negative_before"], sp["negative_after"]) for sp in fl] == [(0, 1), (1, 0)], name
    pattern = [p["negative"] for p in pts]
    runs = [n for i, n in enumerate(pattern) if i == 0 or n != pattern[i - 1]]
    assert runs == [0, 1, 0], (name, pattern)
    up, down = (sp["end.force"][0] * L**2 / r["B"] for sp in fl)
    assert down < up < f_min * L**2 / B
    return up, down


if rank0:
    table = {name: fold_tensions(name) for name in results}
    pts, fl = results[MAIN]["points"], results[MAIN]["folds"]
    F_up, F_down = (sp["end.force"][0] for sp in fl)
    both = [p for p in pts if F_down < p["end.force"][0] < F_up and p["negative"] == 0]
    assert min(p["end_position"][0] for p in both) < max(p["end_position"][0] for p in both)
    print(f"multistable for {F_down:.6f} N < F < {F_up:.6f} N "
          f"(F L^2/B from {F_down * L**2 / B:.3f} to {F_up * L**2 / B:.3f}); uniform family: "
          f"{f_min * L**2 / B:.3f} to {f_max * L**2 / B:.3f}")
    if not QUICK:  # the pictured points: the start, and the two stable ribbons at one force
        i0, i1 = PICTURED[1:]
        assert pts[PICTURED[0]]["end.force"][0] == 0.0
        assert i0 < fl[0]["between"][1] and i1 > fl[1]["between"][0]
        assert all(pts[i]["negative"] == 0 and F_down < pts[i]["end.force"][0] < F_up
                   for i in (i0, i1))
        print(f"pictured: point {i0} (F = {pts[i0]['end.force'][0]:.4f} N, x_end = "
              f"{pts[i0]['end_position'][0]:.4f} m) and point {i1} (F = "
              f"{pts[i1]['end.force'][0]:.4f} N, x_end = {pts[i1]['end_position'][0]:.4f} m)")
# -

# ## 5. Mesh convergence and Wunderlich against Sadowsky (full run)
#
# The folds in $F L^2/B$ on 24, 48 and 96 elements: the relative change from 48 to 96 is below
# that from 24 to 48 and below $10^{-5}$.  Wunderlich's folds, with the clamp holding $\eta = 0$,
# lie below Sadowsky's, by less than 3%, the more so the wider the ribbon; with $\eta$ free at
# the clamp the gap is smaller still (below $5\times10^{-3}$): the lowering comes mostly from
# the clamp's boundary layer, which Sadowsky's narrow limit does not resolve, not from the
# width's effect on the uncoiling bulk.

# +
if rank0 and not QUICK:
    s24, s48, s96 = (np.array(table[f"sadowsky_N{n}"]) for n in (24, 48, 96))
    change = {"24->48": np.abs(s48 / s24 - 1.0), "48->96": np.abs(s96 / s48 - 1.0)}
    print("Sadowsky folds F L^2/B: " + ", ".join(
        f"N = {n}: {table[f'sadowsky_N{n}'][0]:.6f}, {table[f'sadowsky_N{n}'][1]:.6f}"
        for n in (24, 48, 96)) + "; relative changes " + ", ".join(
        f"{k}: {v[0]:.2e}, {v[1]:.2e}" for k, v in change.items()))
    assert np.all(change["48->96"] < change["24->48"]) and np.all(change["48->96"] < 1e-5)
    gap = {n: np.array(table[n]) / s48 - 1.0 for n in table if n.startswith("wunderlich")}
    for n, v in gap.items():
        print(f"{n}: folds F L^2/B {table[n][0]:.6f}, {table[n][1]:.6f}; relative to "
              f"Sadowsky (48) {v[0]:+.2e}, {v[1]:+.2e}")
    assert np.all(gap["wunderlich_W0.05"] < gap["wunderlich_W0.02"])
    assert np.all(gap["wunderlich_W0.02"] < 0.0) and np.all(gap["wunderlich_W0.05"] > -0.03)
    assert np.all(np.abs(gap["wunderlich_W0.05_free_eta"]) < 5e-3)
    assert np.all(np.abs(gap["wunderlich_W0.05_free_eta"]) < np.abs(gap["wunderlich_W0.05"]))
    record = {
        "scene": "demos/helical_ribbon/helical_ribbon.toml (eta_r = 0.3, two turns, L = 1 m, "
                 "D = 1 N m, nu = 0; P2; ramp of end.force scaled with W)",
        "uniform_family": {"folds_N": [f_max, f_min], "folds_FL2_over_B": [
            f_max * L**2 / B, f_min * L**2 / B], "fold_etas": fold_etas,
            "threshold_eta_r_of_nu": {str(k): v for k, v in thresholds.items()}},
        "runs": {n: {"model": r["model"], "width": r["width"], "elements": r["elements"],
                     "folds_N": [sp["end.force"][0] for sp in r["folds"]],
                     "folds_FL2_over_B": list(table[n]), "points": len(r["points"]),
                     "max_abs_eta_prime_w": r["eta_prime_w"] if r["model"] == "wunderlich"
                     else None}
                 for n, r in results.items()},
        "sadowsky_relative_change": {k: v.tolist() for k, v in change.items()},
        "wunderlich_relative_to_sadowsky_N48": {k: v.tolist() for k, v in gap.items()},
    }
    (out / "results.json").write_text(json.dumps(record, indent=1))
    print(f"wrote {out / 'results.json'}")
# -

# ## Against Starostin & van der Heijden's statements
#
# What agrees, qualitatively: (i) low pitch gives hysteresis, high pitch a monotone
# force-extension curve: the torque-free family has two folds for $\eta_r < \eta_r^*(\nu)$ and
# none above, and $\eta_r^* > 0$ at each of $\nu = 0, 1/4, 1/2$ (only those three are checked),
# so a low enough pitch is bistable whatever the Poisson ratio there; (ii) the jump at a fold of
# the family is between two uniform helices of different pitch: a first-order transition between
# two helical states; (iii) the finite ribbon, clamped and pulled at its end point under a dead
# (controlled) tension, uncoils non-uniformly (its folds lie well below the family's) and still
# passes two folds with the stability pattern stable, unstable, stable: hysteresis under
# controlled tension, in both models.  Not examined: their shearing of a very-low-pitch ribbon
# into almost planar loops ($\eta_r = 0.3$ only here), their fold values and their boundary
# conditions.
