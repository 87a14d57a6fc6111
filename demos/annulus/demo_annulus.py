# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # Undercurved annuli: the cone, its closed form, and the fold at the flat annulus
#
# This demo closes a flat annulus after a sector has been removed (Dias & Audoly,
# § ssec:overcurvedAnnular) and follows its equilibria by arclength continuation in the
# sector angle $\alpha$, with the stability of every point.  It shows a ramp of
# `ribbon.geodesic_curvature` at fixed length (the closure holds at every step), the
# conical equilibrium checked against its closed form along the whole branch, and the fold
# of that branch at $\alpha = 0$, where the cone passes through the flat annulus and comes
# back as its mirror image.
#
# ## The problem
#
# The reference centre-line is the middle circle of the annulus, of geodesic curvature
# $\kappa_g$; the strip has width $W$ and bending modulus $D$.  Removing a sector of angle
# $\alpha > 0$ and joining the cut leaves a closed centre-line of length
#
# $$L = \frac{2\pi - \alpha}{\kappa_g}, \qquad \kappa_g L = 2\pi - \alpha .$$
#
# With $\Omega = \kappa_g L / 2\pi = 1 - \alpha/2\pi$ the ratio of the natural curvature to
# that of a circle of length $L$ (Mouthuy et al.'s "overcurvature"), $\alpha > 0$ is
# $\Omega < 1$: undercurved in that sense (the paper calls it overcurved, reading it as the
# closed ring being more curved than its natural circle).  The scene keeps $L = 2\pi$ m
# and ramps $\kappa_g$, so $\alpha = 2\pi - \kappa_g L$ is linear in the load fraction.
#
# ## The cone
#
# A cone cut by a plane normal to its axis is a circle along which the generatrices are the
# cone's meridians: perpendicular to the centre-line ($\eta = 0$), and the parallels are
# lines of curvature, so the geodesic torsion vanishes, $\omega_3 = \eta\,\omega_1 = 0$.  The
# centre-line is a circle of radius $L/2\pi$: its curvature
# $\sqrt{\omega_1^2 + \omega_2^2} = 2\pi/L$ with $\omega_2 = \kappa_g$ gives the constant
#
# $$\omega_1 = \pm\sqrt{(2\pi/L)^2 - \kappa_g^2}
#           = \pm\kappa_g\sqrt{\left(\tfrac{2\pi}{2\pi - \alpha}\right)^2 - 1},$$
#
# real for $\alpha \ge 0$ only.  Developed, the strip is the annulus; on the cone its
# normal curvature across the generatrix at a distance $v$ from the centre-line (towards the
# centre of the annulus) is $\omega_1/(1 - \kappa_g v)$, since the cone's curvature scales
# like the inverse distance to the apex, which is the developed radius $1/\kappa_g - v$.
# With the area element $(1 - \kappa_g v)\,dS\,dv$ the bending energy is
#
# $$E_{\text{cone}} = \frac{D}{2}\,\omega_1^2\,L \int_{-W/2}^{W/2}\frac{dv}{1 - \kappa_g v}
#   = \frac{D L\,\omega_1^2}{2\kappa_g}\,
#     \ln\frac{1 + \kappa_g W/2}{1 - \kappa_g W/2},$$
#
# which is Wunderlich's energy (eq:Energy5 with the annular edges eq:Bounds) at
# $\eta = \eta' = 0$.  The two signs of $\omega_1$ are the cone and its mirror image
# (apex up or down).  Near $\alpha = 0$, $\omega_1^2 \approx (2\pi/L)^2\,\alpha/\pi$: the
# branch is a parabola $\alpha \propto \omega_1^2$, so in the plane $(\alpha, \text{shape})$
# it folds at $\alpha = 0$, at the flat annulus.  For $\alpha < 0$ no cone exists and the
# flat annulus cannot close either (a planar curve of curvature $\kappa_g$ closes after
# $2\pi/\kappa_g$ only): the annulus must buckle out of its plane.
#
# ## Continuation
#
# The scene starts on the exact cone at $\alpha = 0.05$ (a helix of constant strains
# $(\omega_1, \kappa_g, 0)$, `initial.shape = "helix"`), continues towards $\alpha = 0$
# (`direction = -1`), and is allowed just past it (`t_min`): the continuation meets the fold
# there and turns back on the mirror cone, which it follows to $\alpha = 4$.  At every point
# it counts the negative eigenvalues of the constrained Hessian.

# +
import json
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import picture, run

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "annulus"
quick = os.environ.get("FEM_RIBBON_DEMO_QUICK") == "1"
root = MPI.COMM_WORLD.rank == 0


def say(*a):
    if root:
        print(*a)


scene = load_scene(here / "annulus.toml", sys.argv[1:])
r = scene.ribbon
L, W, D = r.length, r.width, r.bending_modulus
alpha_of = lambda kappa_g: 2.0 * np.pi - np.asarray(kappa_g) * L
cone_omega1 = lambda kappa_g: np.sqrt((2.0 * np.pi / L) ** 2 - np.asarray(kappa_g) ** 2)


def cone_energy(kappa_g):
    """E of the cone of the closed annulus at kappa_g (the closed form above) [J]."""
    k = np.asarray(kappa_g)
    return D * L * cone_omega1(k) ** 2 / (2.0 * k) * np.log((1 + k * W / 2) / (1 - k * W / 2))


# the start is the exact cone at the ramp's start
assert np.isclose(scene.initial.helix_strains[0], cone_omega1(r.geodesic_curvature), rtol=1e-12)
sim = run(scene, out)
# -

# ## The cone against its closed form
#
# Every point of the branch (both cones, and the points next to the flat annulus) against
# $E_{\text{cone}}(\alpha)$; the largest relative error, and the count of negative
# eigenvalues along the branch.

# +
points = [p for p in sim.summary["continuation"]["points"] if p["branch"] == 1] \
    if "points" in sim.summary.get("continuation", {}) else None
if points is None:
    points = [p for p in json.loads((out / "branch.json").read_text())["points"]
              if p["branch"] == 1]
kg = np.array([p["parameter"] for p in points])
E = np.array([p["energy"] for p in points])
alpha = alpha_of(kg)
inside = alpha >= 0.0  # the last point may lie one step past t_min
E_exact = cone_energy(kg[inside])
err = np.max(np.abs(E[inside] - E_exact) / E_exact)
say(f"{len(points)} points, alpha from {alpha.min():.4g} to {alpha.max():.4g}; "
    f"max |E - E_cone| / E_cone = {err:.2e} ({scene.mesh.elements} elements of degree "
    f"{scene.mesh.degree})")
negative = sorted({p["negative"] for p in points})
say(f"negative eigenvalues along the branch: {negative}")
assert err < 1e-6 and negative == [0]
# -

# ## The fold at the flat annulus
#
# The continuation locates a fold (a sign change of $dt/ds$) where the cone turns into its
# mirror image: at $\alpha = 0$, the flat annulus.  No bifurcation is found along the cone
# (the count of negative eigenvalues stays 0 up to $\alpha = 4$): the branches of buckled
# shapes for $\alpha < 0$ do not meet it away from $\alpha = 0$.

# +
specials = sim.summary["continuation"]["specials"]
folds = [sp for sp in specials if sp["kind"] == "fold"]
bifurcations = [sp for sp in specials if sp["kind"] == "bifurcation"]
for sp in folds:
    say(f"fold at kappa_g = {sp['parameter']:.12f}: alpha = {alpha_of(sp['parameter']):.2e}")
assert len(folds) == 1 and abs(alpha_of(folds[0]["parameter"])) < 1e-6
assert not bifurcations
# -

# ## The shape: constant omega1, eta = 0, a circle of radius L / 2 pi
#
# The state left by the run is the last point, on the mirror cone: its strains against the
# closed form, and its centre-line against the circle.  The number of lobes, half the number of
# sign changes of $\omega_1$ along $S$, is 0 for the cone.

# +
last = points[-1]
S = np.linspace(0.0, L, 4 * scene.mesh.elements, endpoint=False)  # centroid: the centre
v = sim.sampler.at(S, names=("x", "q", "omega", "eta"))
omega = np.atleast_2d(v["omega"])
w1 = cone_omega1(last["parameter"])
dev = {
    "omega1": np.max(np.abs(np.abs(omega[:, 0]) - w1)) / w1,
    "omega2": np.max(np.abs(omega[:, 1] - last["parameter"])) / w1,
    "omega3": np.max(np.abs(omega[:, 2])) / w1,
    "eta": np.max(np.abs(v["eta"])),
}
x = v["x"]
radius = np.linalg.norm(x - x.mean(axis=0), axis=1)
dev["radius"] = np.max(np.abs(radius - L / (2 * np.pi))) / (L / (2 * np.pi))
lobes = np.count_nonzero(np.diff(np.sign(omega[:, 0])) != 0) // 2
say(f"alpha = {alpha_of(last['parameter']):.4g}: relative deviations from the cone "
    + ", ".join(f"{k} {d:.1e}" for k, d in dev.items()) + f"; lobes {lobes}")
# constant strains are in the discrete space (exact up to rounding); the position, integrated
# from the degree-2 frame, carries the discretization error
assert max(dev[k] for k in ("omega1", "omega2", "omega3", "eta")) < 1e-9
assert dev["radius"] < 1e-4 and lobes == 0
picture(sim, out / "cone.png")
# -

# ## Energy against alpha
#
# `bifurcation_diagram.png` draws the energy against $\kappa_g$; here against $\alpha$, with
# the closed form.

# +
if root:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    a = np.linspace(0.0, alpha.max(), 200)
    ax.plot(a, cone_energy((2 * np.pi - a) / L), "-", label="cone, closed form")
    ax.plot(alpha, E, "o", ms=3, label="continuation (stable)")
    ax.set_xlabel(r"$\alpha$ [rad]")
    ax.set_ylabel("E [J]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "energy_vs_alpha.png", dpi=120)
    print("files:", ", ".join(sorted(sim.files)), "cone.png, energy_vs_alpha.png")
# -

# ## The overcurved side, alpha < 0
#
# For $\alpha < 0$ ($\Omega > 1$) neither the cone nor the flat annulus closes, so the
# annulus buckles.  The flat annulus under a uniform in-plane moment $M_2 = m$ is an
# equilibrium for every $m$; with $\eta$ free its lobed modes need $\eta = O(1)$ at vanishing
# amplitude, with the generatrices turning through the tangent ($\eta = \pm\infty$), which
# this scene's edge functions forbid ($|\eta| < 4/3$ at $\kappa_g W = 0.4$;
# benchmarks/results/annulus_overcurved.md, sections 1-3).
#
# A narrow annulus in Sadowsky's limit can have them when it is written on the generatrix
# angle, `mesh.eta_variable = "angle"` (demos/annulus/annulus_overcurved.toml, $W = 0.05$ m):
# with $\eta = \tan\theta$,
#
# $$\omega_1 = \mu\cos^2\theta,\quad \omega_3 = \mu\sin\theta\cos\theta,\qquad
#   \frac{D W}{2}\,\frac{(\omega_1^2 + \omega_3^2)^2}{\omega_1^2} = \frac{D W}{2}\,\mu^2 ,$$
#
# regular at $\cos\theta = 0$.  Linearised about the flat ring,
# $\theta' = (\kappa - (m/K)\cos^4\theta)/2$: $\theta$ winds $k\pi$ over $L$ for
# $m = r_k \kappa K$, $r_2 = -3 - 2\sqrt 3$, and the ring closes at $\alpha = -C a^2$
# ($a$ = max $\omega_1 L$, $C = 3.90\times 10^{-3}$), with $E = m\alpha$
# (fem_ribbon.overcurved).  The computed ring at $a = 0.25$ agrees with this to $10^{-4}$ in
# energy, is two-lobed (a saddle) and unstable (two negative eigenvalues); from larger $a$
# Newton finds a stable two-lobed saddle with $E \approx 1.58\,\kappa K |\alpha|$ whose
# strains jump at four points where $\eta$ jumps from $1$ to $-1$ (corners of Sadowsky's
# non-convex energy).  Mouthuy et al.'s stable saddle at $\Omega > 1$ is this one; their
# three loops at $\Omega = 3$ are not reached yet (section 4 of the results, and
# tests/test_annulus_overcurved.py).

# ## The two saddles, computed
#
# Both rings at small amplitude, each a single Newton solve at $\alpha = -C a^2$ from the
# first-order ring: $a = 0.25$ stays on the smooth ring ($\theta$ winds $2\pi$), $a = 1$
# lands on the stable saddle with four corners.  Drawn: the centre-line and its generatrices
# $\cos\theta\,d_1 + \sin\theta\,d_3$ (length $4W$), the height stretched to 0.3 of the
# radius for visibility.

# +
from fem_ribbon.overcurved import first_order, lobe_count, set_first_order_state
from fem_ribbon.scene import read_scene_file, scene_from_dict

over = read_scene_file(here / "annulus_overcurved.toml")
over.pop("load"), over.pop("continuation")
Lo, Wo = over["ribbon"]["length"], over["ribbon"]["width"]
kK = 2 * np.pi / Lo * over["ribbon"]["bending_modulus"] * Wo  # kappa K of the narrow ring
rings = {}
for a in (0.25, 1.0):
    first = first_order(2, amplitude=a)
    alpha_a = -first["C"] * a ** 2
    over["ribbon"]["geodesic_curvature"] = (2 * np.pi - alpha_a) / Lo
    s = run(scene_from_dict(over), None,
            initial=lambda fm, a=a: set_first_order_state(fm, 2, a) and {})
    v = s.sampler.at(np.linspace(0.0, Lo, 480, endpoint=False),
                     names=("x", "q", "omega", "theta", "M"))
    rings[a] = dict(alpha=alpha_a, E=s.summary["energy"], E1=first["r"] * kK * alpha_a,
                    m=float(np.mean(v["M"][:, 1]) / kK), lobes=lobe_count(v["x"])[0],
                    negative=s.summary["stability"]["negative"], v=v)
    say(f"a = {a}: alpha = {alpha_a:.3e}, E = {rings[a]['E']:.5e} J (first order "
        f"{rings[a]['E1']:.5e}), M2/(kappa K) = {rings[a]['m']:.4f}, lobes {rings[a]['lobes']}, "
        f"negative eigenvalues {rings[a]['negative']}")
smooth, cornered = rings[0.25], rings[1.0]
assert abs(smooth["E"] / smooth["E1"] - 1) < 1e-3 and abs(smooth["m"] + 3 + 2 * np.sqrt(3)) < 1e-2
assert smooth["lobes"] == cornered["lobes"] == 2
assert smooth["negative"] == 2 and cornered["negative"] == 0 and cornered["E"] < cornered["E1"]

if root:
    fig = plt.figure(figsize=(9, 4))
    for j, (a, ring_) in enumerate(rings.items()):
        ax = fig.add_subplot(1, 2, j + 1, projection="3d")
        v = ring_["v"]
        x, th = v["x"], v["theta"][:, 0]
        g = np.cos(th)[:, None] * v["d1"] + np.sin(th)[:, None] * v["d3"]
        h = x[:, 2] - x[:, 2].mean()  # the height, drawn up to 0.3 of the radius
        xs = x.copy()
        xs[:, 2] = h * 0.3 * Lo / (2 * np.pi) / np.max(np.abs(h))
        for i in range(0, len(x), 6):
            seg = np.array([xs[i] - 2 * Wo * g[i], xs[i] + 2 * Wo * g[i]])
            ax.plot(*seg.T, color="0.5", lw=0.6)
        ax.plot(*xs.T, "k-", lw=1)
        ax.set_title(f"a = {a}: E = {ring_['E']:.2e} J, {ring_['negative']} negative",
                     fontsize=9)
        ax.set_box_aspect(tuple(np.ptp(xs, axis=0)))  # true proportions (height stretched)
        ax.view_init(elev=35, azim=-60)
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(out / "overcurved_saddles.png", dpi=120)
    print("files: overcurved_saddles.png")
# -

# ## The stable branch up to the triple ring, Omega = 1 -> 3
#
# The stable saddle is the one branch that runs the whole way: computed by
# benchmarks/annulus_overcurved_far.py (minutes, so this demo draws its recorded shapes), it
# starts from the cone covered three times, $\sqrt{\omega_1^2 + \kappa_g^2} = 6\pi/L$
# (`fem_ribbon.overcurved.covered_cone_strains`), an exact but unstable equilibrium, at
# $\Omega = 2.5$: left along its unstable modes it relaxes onto a stable folded ring with the flat
# annulus's linking number 0, which arclength continuation in $\kappa_g$ follows down to the
# flat annulus ($E \to 0$ at $\Omega = 1$, where it is the stable saddle above) and up to the
# stress-free triple ring ($E \to 0$ at $\Omega = 3$), stable at every point.  The model has no
# contact: near $\Omega = 2.5$ the strip passes through itself (results section 5), so beyond
# $\Omega \approx 2.3$ this is a contact-free ribbon's branch, not yet a real ring's.
# (tests/test_annulus_overcurved.py checks the start and the descent on a live run.)

# +
far = json.loads((here.parent.parent / "benchmarks" / "results"
                  / "annulus_overcurved_far_48.json").read_text())
points = sorted(far["down"]["points"] + far["up"]["points"], key=lambda p: p["Omega"])
ends = sorted([far["minimum"]] + [e for e in far["down"]["ends"] + far["up"]["ends"]
                                  if "x" in e], key=lambda e: e["Omega"])
Om = np.array([p["Omega"] for p in points])
Ef = np.array([p["energy"] for p in points])
say(f"stable branch: Omega from {Om.min():.4f} to {Om.max():.4f} ({len(points)} points), "
    f"max E = {Ef.max():.4g} J at Omega = {Om[np.argmax(Ef)]:.3f}; negative eigenvalues "
    f"{sorted({p['negative'] for p in points})}")
for e in ends:
    say(f"  Omega = {e['Omega']:.4f}: E = {e['energy']:.5g} J, lobes {e['lobes']}, projected "
        f"turns {e['projected_turns']:+.0f}, Lk {e['linking_number']:.1e}, "
        f"mu sign changes {e['mu_sign_changes']}")
assert all(p["negative"] == 0 for p in points)
assert Om.min() < 1.03 and Om.max() > 2.95 and Ef[0] < 0.1 * Ef.max() and Ef[-1] < 0.1 * Ef.max()

if root:
    fig = plt.figure(figsize=(12, 6))
    ax = fig.add_subplot(2, 1, 1)
    ax.plot(Om, Ef, ".", ms=3, label="stable branch (48 elements)")
    ax.set_xlabel(r"$\Omega = \kappa_g L / 2\pi$")
    ax.set_ylabel("E [J]")
    ax.legend()
    show = [min(ends, key=lambda e: abs(e["Omega"] - w)) for w in (1.1, 1.6, 2.0, 2.5, 2.8, 2.99)]
    for j, e in enumerate(show):
        ax = fig.add_subplot(2, len(show), len(show) + j + 1, projection="3d")
        x = np.array(e["x"])
        ax.plot(*x.T, "k-", lw=1)
        ax.set_box_aspect(tuple(np.ptp(x, axis=0) + 1e-3))
        ax.set_title(rf"$\Omega$ = {e['Omega']:.2f}, E = {e['energy']:.3f} J", fontsize=9)
        ax.view_init(elev=25, azim=-60)
        ax.set_axis_off()
    fig.tight_layout()
    fig.savefig(out / "overcurved_far_branch.png", dpi=110)
    print("files: overcurved_far_branch.png")
# -
