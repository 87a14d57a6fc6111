# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A kirigami strip pulled at its end
#
# Paper cut along alternating lines unfolds into a 3D shape when pulled (§ ssec:cutouts, figure
# Fig9c): patched from rectangular pieces, it "can be viewed as a single strip having a variable
# width and a zigzagging center-line" whose centre-line is not a geodesic.  This demo solves such
# a general ribbon: the reference centre-line has a piecewise-linear geodesic curvature
# $\kappa_g(S)$ (+6, −6, +6 /m joined by linear ramps: a zig-zag of arcs), and the edges lie at
# the distances $w_\pm(S)$ from it, widening linearly from $W/2$ at the ends to $W$ at
# mid-length ([kirigami.toml](kirigami.toml)).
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
# paper is that of the cut) and $\omega_3 = \eta\,\omega_1$ (developable).  For a centre-line of
# varying $\kappa_g$ and edges of varying $w_\pm$, $V_\pm$ are the osculating annulus's
# (eq:Bounds at the local $\kappa_g$, $w_\pm$) plus a first-order correction in $w_\pm'$ and
# $\kappa_g'$ (`fem_ribbon.edges`): accurate while $W^2 |\kappa_g'|$ and $|w_\pm'|$ are small,
# which is why the curvature ramps are long (0.4 L: $W^2|\kappa_g'| = 0.11$).  Zig-zags with
# sharp corners ($W^2|\kappa_g'| \approx 0.7$, ramps of L/16) did not converge from rest.
#
# ## The load
#
# The start is clamped; at the free end a dead force grows from 0 to $(F, 0, F)$, pulling along
# the chord $e_x$ and lifting along $e_z$.  A pure pull along the chord would leave the strip flat:
# in its plane the paper is rigid (the geodesic constraint carries the force through
# $M_2 = \lambda_g$), and only a lift brings out the out-of-plane bending and twisting that
# unfold a kirigami.  The run starts from rest, the flat reference strip.  At every load level
# the script prints the end force, the energy, the largest $|\eta' W(S)|$ ($W(S) = w_+ + w_-$, $\eta'$ by differences of $\eta$ sampled on 801 points) and the striction
# margin $\min(1 - V_\pm/V_c)$, which must stay positive (the striction line off the paper).

# +
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "kirigami"
quick = bool(os.environ.get("FEM_RIBBON_DEMO_QUICK"))  # the test suite: coarser, two levels
overrides = ["mesh.elements=16", "load.steps=4"] if quick else []
scene = load_scene(here / "kirigami.toml", overrides + sys.argv[1:])
levels = (0.5, 1.0) if quick else (0.25, 0.5, 1.0)  # fractions of the full force
# -

# ## The pull, level by level
#
# Each level is one run from rest up to that fraction of the force (the later runs reuse the
# first one's compiled forms), so each writes its own picture `level_<i>/ribbon.png`: the
# surface with its generatrices, coloured by the energy density.

# +
import dataclasses

from fem_ribbon import profile


def max_eta_slope_width(sim, n=801):
    """max |eta' (w+ + w-)| along the strip, eta' by differences of eta sampled on n points."""
    S = np.linspace(0.0, scene.length, n)
    eta = sim.sampler.at(S, names=("x", "q", "eta"))["eta"]
    width = profile.values(scene.ribbon.edge_offset_plus, S) + profile.values(
        scene.ribbon.edge_offset_minus, S)
    return float(np.max(np.abs(np.gradient(eta, S) * width)))


ramp = scene.ramps[0]
F_full = np.asarray(ramp.stop, float)
rows, previous = [], None
for i, level in enumerate(levels):
    r = dataclasses.replace(ramp, stop=tuple(level * F_full))
    sc = dataclasses.replace(scene, load=dataclasses.replace(scene.load, ramp=(r,)))
    with logs.quiet():  # one line per level below, not every step of every run
        sim = run(sc, out / f"level_{i}", reuse=previous)
    previous = sim
    last = sim.summary["observables"][-1]
    rows.append((level, last["end_force"], sim.summary["energy"], max_eta_slope_width(sim), last["striction_margin"],
                 last["end_position"]))
if MPI.COMM_WORLD.rank == 0:
    print(" level  end force [N]             energy [J]    max|eta' W|  striction margin  end position [m]")
    for level, f, E, s, m, x in rows:
        print(f" {level:5.2f}  {np.array2string(np.asarray(f), precision=4):24s}  {E:.6e}  "
              f"{s:11.4f}  {m:16.4f}  {np.array2string(np.asarray(x), precision=4)}")
assert all(m > 0.0 for *_, m, _ in rows)                 # the striction line stays off the paper
assert all(b[2] > a[2] for a, b in zip(rows, rows[1:]))  # the energy grows with the pull
# -
