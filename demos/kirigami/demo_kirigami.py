# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # Kirigami strips pulled at their ends: a zig-zag and a spiral
#
# Paper cut along lines unfolds into a 3D shape when pulled (§ ssec:cutouts, figure Fig9): a
# strip patched from rectangular pieces "can be viewed as a single strip having a variable
# width and a zigzagging center-line", and a spiral cut (Fig9a) is a strip whose centre-line
# curvature varies monotonically.  In both the centre-line is not a geodesic: on the deformed
# surface it keeps the geodesic curvature $\kappa_g(S)$ of the cut.  This demo
# solves two such general ribbons, given by tables of $\kappa_g(S)$ and of the edge offsets
# $w_\pm(S)$:
#
# - **the zig-zag** ([kirigami.toml](kirigami.toml)): $\kappa_g$ = +6, −6, +6 /m joined by
#   linear ramps, the edges widening linearly from $W/2$ at the ends to $W$ at mid-length;
# - **the spiral** ([kirigami_spiral.toml](kirigami_spiral.toml)): $\kappa_g(S) = k_0/(1 -
#   S/s_1)$, a logarithmic spiral (its radius of curvature $1/\kappa_g$ falls linearly with
#   $S$), growing sixfold from 0.675 to 4.05 /m, constant width $W$ = 0.05 m.
#
# ## The model
#
# The ribbon is Wunderlich's, with eq:Energy4 for the energy per unit length,
#
# $$ e = \frac{D}{2}\Big[\Big(-V_c \ln\frac{1 - V_+/V_c}{1 - V_-/V_c}\Big)\,\mathrm{tr}\,K_0^2
#        - 2 (V_+ - V_-)\, Q_r : K_0\Big], \qquad \mathrm{tr}\,K_0^2 = \omega_1^2 (1+\eta^2)^2,$$
#
# with $Q_r = 0$ here (naturally flat paper), $V_c$ the striction-line coordinate of the
# generatrix and $V_\pm(\eta, S)$ where the generatrix $x + V(\eta d_3 + d_1)$ meets the two
# edges.  The constraints are $\omega_2 = \kappa_g(S)$ (geodesic: the in-plane curvature of the
# paper is that of the cut) and $\omega_3 = \eta\,\omega_1$ (developable).  For varying
# $\kappa_g$ and $w_\pm$, $V_\pm$ are the osculating annulus's (eq:Bounds at the local
# $\kappa_g$, $w_\pm$) plus a first-order correction in $w_\pm'$ and $\kappa_g'$
# (`fem_ribbon.edges`), accurate while $W^2 |\kappa_g'|$ and $|w_\pm'|$ are small: 0.11 and
# 0.075 for the zig-zag, whose curvature ramps are long (0.4 L), and $W^2|\kappa_g'| \le 0.039$,
# $|\kappa_g| W \le 0.21$ for the spiral (the domain needs $|\kappa_g| w_\pm < 1$).
#
# ## The loads, and the pull that does not solve yet
#
# Each strip is clamped at $S = 0$, and its other end, free, carries a dead force that grows
# from 0: $(F, 0, F)$ for the zig-zag (a pull along its chord $e_x$ and a lift), $F e_z$ for
# the spiral (pulled out of its plane).  A pull along the chord alone would leave the strip
# flat: in its plane the paper is rigid (the geodesic constraint carries the force through
# $M_2 = \lambda_g$), and only a load with a component out of the plane brings out the bending
# and twisting that unfold a kirigami.
#
# Why a lift, and why this spiral.  At a flat state $\eta$ is undetermined (the energy is
# $\propto \omega_1^2$), and the first step from rest has to find it.  To first order in the
# load the internal moment is the statically determined one, and the pointwise stationarity of
# Sadowsky's density in $(\omega_1, \eta)$ gives $\eta^2 M_3 + 2\eta M_1 - M_3 = 0$: the
# generatrix bisects the angle between $d_1$ and the moment's component in the $(d_1, d_3)$
# plane (or is perpendicular to that bisector, the other root).  Where that moment is a pure
# twist ($M_1 = 0$) both roots are $\eta = \pm 1$, and the root of smaller $|\eta|$ jumps from
# one to the other as $M_1$ changes sign; the $\eta'$ term of Wunderlich's energy would turn the
# jump into a layer where the striction line reaches the edges.  That is how we read the
# failures below.  A force $F e_z$ at the end gives $M_1 \propto F\,r\cdot d_3$, $r$ the chord
# from $S$ to the end: no pure twist as long as that
# chord stays within 90° of the tangent, which is why this spiral turns through 83° only (its
# chord stays within 30° of the tangent, the zig-zag's within 66°).  Near or past 90° the runs
# did not converge from rest: an arc of constant $\kappa_g$ = 3 /m over $L$ (86°), one of
# 8 /m, and 1.5 turns of an Archimedean spiral ($\kappa_g$ from 7.4 to 13 /m).
#
# The strip **clamped at both ends and pulled apart** is what one would try first, and it does
# not solve yet: a flat curved strip held at both ends is rigid in its plane (its ends move
# apart only to second order in the out-of-plane deflection), its twisting moment and in-plane
# forces are statically indeterminate and $\eta$ is undetermined, so Newton finds no first
# step from rest ([kirigami_clamped.toml](kirigami_clamped.toml), run at the end: the failure
# says so and names the scene that solves instead).
#
# At every load level the script prints the end force, the energy, the largest
# $|\eta' W(S)|$ ($W(S) = w_+ + w_-$, $\eta'$ by differences of $\eta$ sampled on 801 points)
# and the striction margin $\min(1 - V_\pm/V_c)$, which must stay positive (the striction line
# off the paper).

# +
import dataclasses
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.integrate import simpson

from fem_ribbon import logs, profile
from fem_ribbon.reference_curve import ReferenceCurve
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "kirigami"
quick = bool(os.environ.get("FEM_RIBBON_DEMO_QUICK"))  # the test suite: coarser, two levels
overrides = ["mesh.elements=16", "load.steps=4"] if quick else []
levels = (0.5, 1.0) if quick else (0.25, 0.5, 1.0)  # fractions of the full force
root = MPI.COMM_WORLD.rank == 0
# -

# ## The pull, level by level
#
# Each level is one run from rest up to that fraction of the force (the later runs reuse the
# first one's compiled forms), so each writes its own picture `<strip>/level_<i>/ribbon.png`:
# the surface with its generatrices, coloured by the energy density.

# +
def max_eta_slope_width(sim, scene, n=801):
    """max |eta' (w+ + w-)| along the strip, eta' by differences of eta sampled on n points."""
    S = np.linspace(0.0, scene.length, n)
    eta = sim.sampler.at(S, names=("x", "q", "eta"))["eta"]
    w_plus, w_minus = scene.edge_offsets()
    width = profile.values(w_plus, S) + profile.values(w_minus, S)
    return float(np.max(np.abs(np.gradient(eta, S) * width)))


def pull(name, scene_file):
    """Runs from rest to each level of the scene's end force; (rows, the full run, the scene)."""
    scene = load_scene(here / scene_file, overrides + sys.argv[1:])
    ramp = scene.ramps[0]
    F_full = np.asarray(ramp.stop, float)
    rows, previous = [], None
    for i, level in enumerate(levels):
        r = dataclasses.replace(ramp, stop=tuple(level * F_full))
        sc = dataclasses.replace(scene, load=dataclasses.replace(scene.load, ramp=(r,)))
        with logs.quiet():  # one line per level below, not every step of every run
            sim = run(sc, out / name / f"level_{i}", reuse=previous)
        previous = sim
        last = sim.summary["observables"][-1]
        rows.append((level, last["end_force"], sim.summary["energy"],
                     max_eta_slope_width(sim, scene), last["striction_margin"],
                     last["end_position"]))
    if root:
        print(f"{name}:")
        print(" level  end force [N]             energy [J]    max|eta' W|  striction margin  "
              "end position [m]")
        for level, f, E, s, m, x in rows:
            print(f" {level:5.2f}  {np.array2string(np.asarray(f), precision=4, suppress_small=True):24s}  {E:.6e}  "
                  f"{s:11.4f}  {m:16.4f}  {np.array2string(np.asarray(x), precision=4, suppress_small=True)}")
    assert all(m > 0.0 for *_, m, _ in rows)                 # the striction line off the paper
    assert all(b[2] > a[2] for a, b in zip(rows, rows[1:]))  # the energy grows with the pull
    return rows, sim, scene


zigzag_rows, zigzag, zigzag_scene = pull("zigzag", "kirigami.toml")
spiral_rows, spiral, spiral_scene = pull("spiral", "kirigami_spiral.toml")
# the spiral's pulled end rises along the force, and further at each level
assert all(b[5][2] > a[5][2] > 0.0 for a, b in zip(spiral_rows, spiral_rows[1:]))
# -

# ## Check 1: the work of the dead force is the stored energy
#
# Along a path of equilibria under a dead end force $F(t)$ the elastic energy grows by the
# force's work, $dE = F\cdot dx(L)$ (the constraints do no work), so
# $E = \int_0^{F} F\cdot dx(L)$.  With $F = t F_1$ linear in the load fraction $t$, by parts,
# $E = F_1\cdot\Delta x(1) - F_1\cdot\int_0^1 \Delta x(t)\,dt$, $\Delta x(t)$ the end's
# displacement from rest, and $\int dt$ by Simpson's rule on the load steps of the level-1 run
# (their $t$ need not be equally spaced: the zig-zag's first step was cut back): an estimate
# of $E$ from the end's path alone, independent of the energy functional the solver evaluates.

# +
def work(sim, scene):
    """The work of the end force along the run's steps [J]: ∫ F·dx = [F·x] − ∫ x·dF, with F
    linear in the load fraction t (dF = F_full dt) and ∫ x dt by Simpson's rule on the steps."""
    t = np.array([0.0] + [s.t for s in sim.steps])
    at_rest = ReferenceCurve(scene.ribbon.geodesic_curvature, scene.length).position(scene.length)
    x = np.array([np.ravel(at_rest)] + [o["end_position"] for o in sim.summary["observables"]])
    F_full = np.asarray(sim.summary["observables"][-1]["end_force"], float)
    x -= x[0]
    return float(F_full @ x[-1] - F_full @ simpson(x, x=t, axis=0))


for name, sim, scene in (("zig-zag", zigzag, zigzag_scene), ("spiral", spiral, spiral_scene)):
    E, W_F = sim.summary["energy"], work(sim, scene)
    if root:
        print(f"{name}: energy {E:.8e} J, work of the end force {W_F:.8e} J, "
              f"relative difference {W_F / E - 1.0:.2e}")
    assert abs(W_F / E - 1.0) < (2e-2 if quick else 5e-3)
# -

# ## Check 2: the spiral's energy under mesh refinement
#
# The same pull on $N$ = 8, 16, 32 (and 64, 128 in the full run) elements of degree 2: the
# differences $|E_{2N} - E_N|$ fall as $N^{-p}$, $p$ fitted (np.polyfit of their logarithms);
# Richardson's extrapolation $E_\infty \approx E_{N} + (E_N - E_{N/2})/(2^p - 1)$ gives the
# error of each mesh.

# +
Ns = (8, 16, 32) if quick else (8, 16, 32, 64, 128)
energies = []
for N in Ns:
    sc = load_scene(here / "kirigami_spiral.toml",
                    [f"mesh.elements={N}", "output.picture=false"] + sys.argv[1:])
    with logs.quiet():
        sim = run(sc, None)
    energies.append(sim.summary["energy"])
energies = np.array(energies)
diffs = np.abs(np.diff(energies))
rate = -np.polyfit(np.log(Ns[1:]), np.log(diffs), 1)[0]
E_inf = energies[-1] + (energies[-1] - energies[-2]) / (2.0**rate - 1.0)
if root:
    for N, E in zip(Ns, energies):
        print(f" N = {N:4d}  E = {E:.10e} J  E - E_inf = {E - E_inf:+.2e} J")
    print(f" fitted rate of |E_2N - E_N|: {rate:.2f}; extrapolated E = {E_inf:.10e} J")
assert np.all(np.diff(diffs) < 0.0) and rate > 1.0  # converging
# -

# ## The strip clamped at both ends and pulled apart
#
# The user's first try: the zig-zag clamped at both ends, the end displaced along the chord by
# a ramp from rest ([kirigami_clamped.toml](kirigami_clamped.toml)).  It fails at its first step
# (one step, one retry here: every smaller step fails the same way), and the failure says why
# and which scene solves instead.

# +
try:
    with logs.quiet():
        run(load_scene(here / "kirigami_clamped.toml",
                       ["load.steps=1", "load.max_retries=1", "output.picture=false"]), None)
    raise AssertionError("the clamped-clamped pull converged: update this demo")
except SolveFailure as err:
    message = str(err)
if root:
    print("clamped at both ends:", message[message.index("the start is"):])
assert "end.type = 'free'" in message and "end.force" in message
# -
