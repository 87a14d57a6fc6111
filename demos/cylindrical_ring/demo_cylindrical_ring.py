# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A cylindrical ribbon closed into a ring: the ribbon model makes a difference
#
# This demo takes a strip cut out of a cylinder, with natural curvature $\kappa_r$ along its
# length (Dias & Audoly, § ssec:slabCylindrical), closes it into a ring of length $L$ with
# $\kappa_r \neq 2\pi/L$, and follows the circular ring by arclength continuation in
# $\rho = \kappa_r L/2\pi$ with the stability of every point.  It locates where the circle
# buckles out of plane, for several Poisson ratios $\nu$, with the ribbon model (Wunderlich)
# and with a rod of the equivalent stiffnesses, checks both against closed forms, and follows
# the buckled branch a little way.  This buckling is the subject of the study the paper cites
# (SeffenAudoly-2014, "the ribbon model makes a difference"); here the difference is that the
# ribbon's threshold depends strongly on $\nu$ and the rod's does not.
#
# ## The problem
#
# Laid flat, the strip is a rectangle $L \times W$; in its natural shape its width lies along
# the axis of a cylinder of curvature $\kappa_r$, so its natural curvature tensor in the
# tangent basis $(\mathbf d_3, \mathbf d_1)$ is
# $\mathbf K_r = -\kappa_r\,\mathbf d_3\otimes\mathbf d_3$: only $K^r_{33}$, the component
# along the length, is non-zero (in the scene, `ribbon.natural_curvature =
# [K^r_33, K^r_13, K^r_11] = [-kappa_r, 0, 0]`).  By eq:MomentQ,
# $\mathbf Q_r = \mathbf K_r + \nu\,\mathrm{cof}\,\mathbf K_r$ with the cofactor that swaps the
# diagonal ($\mathrm{cof}\,\mathbf K_r = K^r_{11}\,\mathbf d_3\otimes\mathbf d_3 + K^r_{33}\,
# \mathbf d_1\otimes\mathbf d_1 - K^r_{13}(\dots)$; eq:cofactors prints the diagonal unswapped,
# which would give $\mathbf Q_r = (1+\nu)\mathbf K_r$, not eq:MomentQEx), so
#
# $$\mathbf Q_r = -\kappa_r\,(\mathbf d_3\otimes\mathbf d_3 + \nu\,\mathbf d_1\otimes\mathbf d_1)
# \qquad\text{(eq:MomentQEx)},$$
#
# and eq:Energy4 becomes eq:Energy7; in Sadowsky's limit (eq:Energy8, first line)
#
# $$E = \frac{D W}{2}\int_0^L \left[\omega_1^2 (1+\eta^2)^2
#       - 2\kappa_r\,\omega_1 (1 + \nu\eta^2)\right] \mathrm dS .$$
#
# (The second line of eq:Energy8, $(\omega_1(1+\eta^2) - \kappa_r)^2 - \kappa_r^2$, has
# $1 + \eta^2$ in the natural term: it is the first line at $\nu = 1$ only.)
#
# Closed (0 half-turns), the ring of curvature $\kappa_0 = 2\pi/L$, $\eta = 0$, is an
# equilibrium for every $\kappa_r$, stress-free at $\rho = 1$, and carries the bending moment
# $M_1 = D W (\kappa_0 - \kappa_r)$ about its axis $\mathbf d_1$.
#
# ## Its stability: a rod whose twisting stiffness depends on $\kappa_r$
#
# With $\eta = \omega_3/\omega_1$, Sadowsky's density is
# $\frac{DW}{2}[\omega_1^2 + 2\omega_3^2 + \omega_3^4/\omega_1^2 - 2\kappa_r\omega_1
# - 2\nu\kappa_r\,\omega_3^2/\omega_1]$: to second order about the circle it is a rod's,
# with $B_1 = D W$, $B_2 = \infty$ (the ribbon cannot bend in its plane, $\omega_2 = \kappa_g
# = 0$) and the twisting stiffness
#
# $$C_{\text{ribbon}} = 2 D W\,(1 - \nu\rho) + D W\,\frac{W^2 (n\kappa_0)^2}{12},$$
#
# the last term Wunderlich's (its $f(\eta' W) = 1 + (\eta' W)^2/12$, with $\eta' \approx
# \omega_3'/\kappa_0$, for a mode of wavenumber $n\kappa_0$).  At rest ($\rho = 1$) this is
# $2(1-\nu) D W$, St Venant's torsional stiffness $G W h^3/3$ of a thin strip; the term
# $\nu\,\mathrm{cof}\,\mathbf K_r$ of $\mathbf Q_r$ lowers it as the ring is overcurved.
#
# For a rod ring, rotate the frame by small angles $(\varphi_2, \varphi_3)$ about
# $\mathbf d_2$ (the in-plane normal) and $\mathbf d_3$; to second order the strains are
# $\boldsymbol\omega_0 + \boldsymbol\psi - \frac12\boldsymbol\varphi\times\boldsymbol\psi$,
# $\boldsymbol\psi = \boldsymbol\varphi' + \boldsymbol\omega_0\times\boldsymbol\varphi$, and the
# second variation is $\int [B_2\psi_2^2 + C\psi_3^2 - M_1(\boldsymbol\varphi\times
# \boldsymbol\psi)_1]\,\mathrm dS$.  For $(\varphi_2, \varphi_3) = (a\cos, b\sin)(n\kappa_0 S)$
# it is singular when $\mu = -M_1/\kappa_0$ solves $\mu^2 + (B_2 + C)\mu = B_2 C (n^2-1)$;
# as $B_2\to\infty$, $\mu = C(n^2-1)$.  The in-plane modes cost $B_1\varphi_1'^2 \ge 0$, and
# $\mu > 0$ needs $\kappa_r > \kappa_0$: an undercurved ring ($\rho < 1$) stays circular.
# The first mode to go is $n = 2$ (a saddle, a double eigenvalue: its two orientations), at
#
# $$\rho_c^{\text{rod}} = 1 + \frac{\mu}{B_1} \xrightarrow{B_2\to\infty} 1 + \frac{3C}{B_1},
# \qquad
# \rho_c^{\text{ribbon}} = \frac{7 + (2\pi W/L)^2}{1 + 6\nu}\ \text{(Wunderlich)},
# \quad \frac{7}{1 + 6\nu}\ \text{(Sadowsky)},$$
#
# the ribbon's from $\rho - 1 = 3\,C_{\text{ribbon}}(\rho)/B_1$ (fem_ribbon.exact:
# `rod_ring_threshold`, `ribbon_ring_threshold`).  The rod of `cylindrical_ring_rod.toml` has
# $B_1 = D W$, $B_2 = 10^4 B_1$ and $C = 2 D W$, the ribbon's twisting stiffness at $\nu = 0$,
# so $\rho_c^{\text{rod}} \approx 7$ whatever $\nu$: the rod has no Poisson ratio, and at
# $\nu = 0$ rod and ribbon agree.  Giving the rod St Venant's $C = 2(1-\nu) D W$ instead (the
# ribbon's own at rest) moves its threshold to $1 + 6(1-\nu)$: 7, 5.2, 4 for $\nu$ = 0, 0.3,
# 0.5, still far from the ribbon's 7.10, 2.54, 1.77.  A rod would match the ribbon's threshold
# only with $C = 2 D W (1 - \nu\rho_c)$, which depends on the answer: the ribbon's twisting
# stiffness moves with the load, through $\nu$.

# +
import json
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon import logs
from fem_ribbon.exact import ribbon_ring_threshold, rod_ring_threshold
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "cylindrical_ring"
quick = os.environ.get("FEM_RIBBON_DEMO_QUICK") == "1"  # the test suite: one coarse mesh, two nu
rank0 = MPI.COMM_WORLD.rank == 0
NUS = (0.0, 0.5) if quick else (0.0, 0.3, 0.5)
MESHES = (16,) if quick else (32, 64)
RHO_SPAN = 7.0  # both scenes ramp rho = kappa_r L / 2 pi = 1 + 7 t, t the load fraction
extra = sys.argv[1:]


def scene_of(name, nu, elements, *more):
    """A scene of this folder at Poisson ratio nu on `elements` P2 elements."""
    return load_scene(here / name, [f"ribbon.poisson_ratio={nu}", f"mesh.elements={elements}",
                                    "output.xdmf=false", *more,
                                    *extra])


def threshold(sim):
    """rho at the circle's first located bifurcation (branch 1), with its count change."""
    sp = next(s for s in sim.summary["continuation"]["specials"]
              if s["kind"] == "bifurcation" and s["branch"] == 1 and s["located"])
    return 1.0 + RHO_SPAN * sp["t"], sp


def up_to(rho):
    """Overrides that follow the circle in two steps of t to just past rho (a predicted
    threshold) and stop: the second point lies before the next mode's threshold, so one
    eigenvalue pair crosses in between (each point costs eigenvalue solves, no Newton: the
    circle is exact)."""
    t = (rho - 1.0) / RHO_SPAN
    return [f"continuation.ds={0.55 * t!r}", f"continuation.ds_max={0.55 * t!r}",
            f"continuation.t_max={1.05 * t!r}"]
# -

# ## The thresholds: ribbon against rod, for several Poisson ratios
#
# Each run follows the circle from $\rho = 1$ to a little beyond the predicted threshold
# (`continuation.t_max`, in two steps: `up_to`), counting the negative eigenvalues of the
# constrained Hessian at every point; the count jumps from 0 to 2 (the saddle's two
# orientations) and the continuation locates the zero of the eigenvalue that crosses.  Runs on
# one mesh reuse one set of compiled forms (`run(..., reuse=...)`: $\nu$ and the natural
# curvature are Constants).  The quick mode of the test suite takes $\nu$ = 0 and 0.5 on 16
# elements; the full run $\nu$ = 0, 0.3, 0.5 on 32 and 64 elements, and the relative change
# between the two meshes.

# +
r = scene_of("cylindrical_ring.toml", 0.0, 4).ribbon
W_over_L = r.width / r.length
rod_scene = scene_of("cylindrical_ring_rod.toml", 0.0, 4).rod
(B1, B2), C = rod_scene.bending_stiffness, rod_scene.twisting_stiffness
assert np.isclose(B1, r.bending_modulus * r.width) and np.isclose(C, 2 * B1)  # as stated
rho_rod = rod_ring_threshold(B1, B2, C)
results = {}
for elements in MESHES:
    for model, name in (("ribbon", "cylindrical_ring.toml"), ("rod", "cylindrical_ring_rod.toml")):
        sim = None
        for nu in NUS:
            rho_c = ribbon_ring_threshold(nu, W_over_L) if model == "ribbon" else rho_rod
            sim = run(scene_of(name, nu, elements, *up_to(rho_c)), None, reuse=sim)
            rho_h, sp = threshold(sim)
            results[model, nu, elements] = rho_h
            assert (sp["negative_before"], sp["negative_after"]) == (0, 2), sp
if rank0:
    print(f"{'nu':>4} {'elements':>8} {'ribbon rho_c':>14} {'closed form':>12} {'error':>8} "
          f"{'rod rho_c':>10} {'closed form':>12} {'error':>8}")
    for nu in NUS:
        for elements in MESHES:
            rib, rod = results["ribbon", nu, elements], results["rod", nu, elements]
            exact = ribbon_ring_threshold(nu, W_over_L)
            print(f"{nu:4.1f} {elements:8d} {rib:14.8f} {exact:12.8f} {abs(rib / exact - 1):8.1e} "
                  f"{rod:10.6f} {rho_rod:12.8f} {abs(rod / rho_rod - 1):8.1e}")
for (model, nu, elements), rho_h in results.items():
    exact = ribbon_ring_threshold(nu, W_over_L) if model == "ribbon" else rho_rod
    tol = 1e-4 * (32 / elements) ** 4  # P2: the error falls like N^-4
    assert abs(rho_h / exact - 1.0) < tol, (model, nu, elements, rho_h, exact)
fine = MESHES[-1]
ribbon = [results["ribbon", nu, fine] for nu in NUS]
rod = [results["rod", nu, fine] for nu in NUS]
assert all(np.diff(ribbon) < 0) and ribbon[-1] < 0.3 * ribbon[0]  # 7.10, 2.54, 1.77
assert np.ptp(rod) < 1e-9 * rod[0]  # the rod's threshold does not depend on ν
assert abs(ribbon[0] / rod[0] - 1.0) < 0.02  # at ν = 0 the ribbon is the rod (to W², 1/B2)
if len(MESHES) > 1 and rank0:
    for nu in NUS:
        for model in ("ribbon", "rod"):
            a, b = (results[model, nu, n] for n in MESHES)
            print(f"{model} nu = {nu}: relative change {MESHES[0]} -> {MESHES[1]} elements "
                  f"{abs(b / a - 1):.1e}")
# -

# ## Sadowsky's threshold
#
# Without Wunderlich's width term the ribbon's threshold is exactly $7/(1+6\nu)$.

# +
if not quick:
    sim = None
    for nu in NUS:
        sim = run(scene_of("cylindrical_ring.toml", nu, MESHES[-1], "model=sadowsky",
                           *up_to(ribbon_ring_threshold(nu))), None, reuse=sim)
        rho_h, _ = threshold(sim)
        if rank0:
            print(f"Sadowsky, nu = {nu}: rho_c = {rho_h:.8f} (7/(1 + 6 nu) = "
                  f"{7 / (1 + 6 * nu):.8f})")
        assert abs(rho_h / ribbon_ring_threshold(nu) - 1.0) < 2e-5
# -

# ## The buckled ring
#
# At $\nu = 0.5$ the continuation switches branch at the first bifurcation (`follow = [1]`)
# and follows the saddle-shaped ring a little way.  Its points lie at $\rho$ above the
# threshold (a supercritical pitchfork) and are stable: no negative eigenvalue.  Of the pair
# that vanished at the bifurcation, one grows along the branch (the saddle's amplitude) and one
# stays near zero: the buckled ring can slide along itself, a symmetry of the continuum that the
# mesh breaks only slightly (on the circle that sliding is a rigid rotation, which the clamp
# forbids).  The distance between the clamped point and
# the antipode (`midspan_deflection`, $d = L/\pi$ on the circle) measures the buckling: it
# falls in proportion to $\rho - \rho_c$, as the square of a pitchfork's amplitude; the files
# are `branch.csv`, `branch.json` and `bifurcation_diagram.png`.

# +
nu = 0.5
rho_c = ribbon_ring_threshold(nu, W_over_L)
sim = run(scene_of("cylindrical_ring.toml", nu, MESHES[0], *up_to(rho_c),
                   "continuation.follow=[1]", "continuation.ds=0.05", "continuation.ds_max=0.2",
                   "continuation.max_points=5" if quick else "continuation.max_points=12",
                   "continuation.diagram='midspan_deflection'"), out)
if rank0:
    points = json.loads((out / "branch.json").read_text())["points"]
    buckled = [p for p in points if p["branch"] == 2]
    circle = [p for p in points if p["branch"] == 1]
    diameter = circle[0]["midspan_deflection"]  # L/pi, to the mesh's interpolation of x
    L = scene_of("cylindrical_ring.toml", nu, 4).ribbon.length
    assert abs(diameter * np.pi / L - 1.0) < 1e-4
    assert all(abs(p["midspan_deflection"] / diameter - 1.0) < 1e-10 for p in circle)
    print(f"{'rho':>10} {'energy 2E/DW':>13} {'|x(L/2) - x(0)| - d':>24} {'negative':>8} "
          f"{'lowest eigenvalues':>24}")
    for p in buckled:
        low = " ".join(f"{v:10.2e}" for v in p["lowest_eigenvalues"][:2])
        print(f"{1 + RHO_SPAN * p['t']:10.6f} {p['energy_normalized']:13.6f} "
              f"{p['midspan_deflection'] - diameter:24.3e} {p['negative']:8d} {low:>24}")
    assert len(buckled) >= 4
    assert all(p["t"] > threshold(sim)[1]["t"] for p in buckled[1:])  # supercritical
    assert all(p["negative"] == 0 for p in buckled)  # stable
    assert abs(buckled[-1]["midspan_deflection"] - diameter) > 1e-3 * diameter
    # a pitchfork's amplitude² grows like rho − rho_c, and so does this second-order measure
    rho_h = threshold(sim)[0]
    slope = [(diameter - p["midspan_deflection"]) / (RHO_SPAN * p["t"] + 1 - rho_h)
             for p in buckled[:4]]
    print("(d − |x(L/2) − x(0)|) / (rho − rho_c):", " ".join(f"{v:.4f}" for v in slope))
    assert min(slope) > 0 and max(slope) < 1.15 * min(slope)
    print("files:", ", ".join(sorted(sim.files)))
# -

# ## The undercurved ring
#
# Down from $\rho = 1$ the moment $M_1 > 0$ and $C_{\text{ribbon}} > 0$: the circle stays
# stable.  The continuation goes the other way (`continuation.direction = -1`) down to
# $\rho = -1$ (through the naturally flat strip closed into a ring, $\rho = 0$, to the everted
# one): no eigenvalue turns negative, for the ribbon at $\nu = 0.5$ as for the rod.

# +
for name in ("cylindrical_ring.toml",) if quick else ("cylindrical_ring.toml",
                                                       "cylindrical_ring_rod.toml"):
    sim = run(scene_of(name, 0.5, MESHES[0], "continuation.direction=-1",
                       f"continuation.t_min={-2.0 / RHO_SPAN!r}", "continuation.ds=0.15",
                       "continuation.ds_max=0.15"), None)
    steps = sim.summary["observables"]
    rhos = [1 + RHO_SPAN * s["t"] for s in steps]
    if rank0:
        print(f"{name}: {len(steps)} points from rho = {rhos[0]:.3g} to {rhos[-1]:.3g}, "
              f"negative eigenvalues {sorted({s['negative'] for s in steps})}")
    assert min(rhos) <= -1.0 and all(s["negative"] == 0 for s in steps)
    assert not sim.summary["continuation"]["specials"]
# -

# ## A sweep over $\nu$ on MPI ranks
#
# The same continuation for many $\nu$ is a sweep, one case per rank at a time:
#
#     mpirun -n 2 fem-ribbon sweep demos/cylindrical_ring/cylindrical_ring.toml \
#         --param ribbon.poisson_ratio=0,0.3,0.5 --out sweep --chunk 1
#
# Each case follows the circle from $\rho = 1$ to 8; `sweep.csv` has, per case, the count of
# located bifurcations of the main branch (`bifurcations`) and the ramped parameter at each
# (`bifurcation_1`, ...: $K^r_{33} = -\kappa_r$, so $\rho_c = -K^r_{33} L/2\pi$ for the
# first).  The rod's scene gives the same $\rho_c$ in every row.
