# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # Euler's column: bifurcations located and their branches followed
#
# This demo loads a straight, flat Wunderlich strip by a dead compressive end force and follows
# its equilibria by pseudo-arclength continuation.  It shows the `[continuation]` table of a
# scene: the stability of every point, bifurcations detected and located, the branches that
# emanate from them, and the branch file and bifurcation diagram a run writes.
#
# ## The problem
#
# The strip (length $L$, width $W$, bending modulus $D$) is pinned at both ends about its width
# direction $\mathbf d_1 = \mathbf e_y$; the end at $S = L$ slides along the chord $\mathbf e_x$,
# where the force $-P\,\mathbf e_x$ acts.  Straight, the strip is flat ($\omega_1 = 0$), and
# it stays an equilibrium under every $P$.  Bending about $\mathbf d_1$ costs Wunderlich's
# energy (eq:Energy5) $\tfrac12 D W \omega_1^2$ at $\eta = 0$, so the straight strip loses
# stability at Euler's loads
#
# $$P_k = k^2 P_E, \qquad P_E = \frac{\pi^2 D W}{L^2},$$
#
# where the $k$-th mode $\sin(k\pi S/L)$ costs no energy to second order.  At each $P_k$ one more
# eigenvalue of the constrained Hessian turns negative: a pitchfork bifurcation.
#
# ## Continuation
#
# The load path is the ramp $P = t\,P_{\max}$, $t$ the load fraction.  The continuation
# (fem_ribbon.continuation) follows the branch $(u(s), t(s))$ by Keller's pseudo-arclength
# steps: a predictor along the unit tangent, then Newton on
# $F(u, t) = 0$, $\tau\cdot((u, t) - (u_0, t_0)) = \mathrm ds$.  At every point it counts the
# negative eigenvalues of the Hessian on the constraints' tangent space (sparse, with SLEPc).
# A change of that count between two points with no fold between is a bifurcation: its load
# is located as the zero of the crossing eigenvalue, and `follow = [1, 2]` starts a branch
# from each of the first two along its critical mode.

# +
import json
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
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "buckling"
scene = load_scene(here / "buckling.toml", sys.argv[1:])
sim = run(scene, out)
# -

# ## The bifurcations beside Euler's loads
#
# Each located bifurcation of the straight branch, as $P/P_E$, with its error against $k^2$
# and the count of negative eigenvalues on either side.

# +
r = scene.ribbon
P_E = np.pi**2 * r.bending_modulus * r.width / r.length**2
c = sim.summary["continuation"]
straight = [sp for sp in c["specials"] if sp["kind"] == "bifurcation" and sp["branch"] == 1]
worst = 0.0
for k, sp in enumerate(straight, 1):
    ratio = -sp["parameter"] / P_E
    worst = max(worst, abs(ratio / k**2 - 1.0))
    if MPI.COMM_WORLD.rank == 0:
        print(f"bifurcation {k}: P/P_E = {ratio:.12f} (k² = {k**2}, relative error "
              f"{abs(ratio / k**2 - 1.0):.1e}), negative eigenvalues "
              f"{sp['negative_before']} -> {sp['negative_after']}")
assert len(straight) == 2 and worst < 1e-8
# -

# ## The branches
#
# Branch 1 is the straight strip, stable up to $P_E$; branch 2 emanates from $P_E$ (the
# buckled column, first mode) and branch 3 from $4P_E$ (the second mode, which has the first
# mode below it, so one negative eigenvalue).  The branch file lists every point; the
# diagram `bifurcation_diagram.png` draws the energy against the load, stable parts solid,
# unstable ones dashed.

# +
if MPI.COMM_WORLD.rank == 0:
    points = json.loads((out / "branch.json").read_text())["points"]
    for b in (1, 2, 3):
        pts = [p for p in points if p["branch"] == b]
        counts = sorted({p["negative"] for p in pts})
        print(f"branch {b}: {len(pts)} points, P/P_E from {-pts[0]['parameter'] / P_E:.3f} to "
              f"{-pts[-1]['parameter'] / P_E:.3f}, negative eigenvalues {counts}")
    second = [p for p in points if p["branch"] == 2]
    assert all(p["negative"] == 0 for p in second[:4])  # the buckled column: stable
    assert all(p["negative"] == 1 for p in points if p["branch"] == 3)
    print("files:", ", ".join(sorted(sim.files)))
# -
