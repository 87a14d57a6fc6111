# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # The Euler elastica of a pinned–pinned ribbon
#
# This demo buckles a naturally flat, rectangular Wunderlich ribbon between two pins by
# moving one pin towards the other, and compares the whole post-buckling path with the
# closed-form elastica.  It shows the load stepping, displacement control, pinned ends and
# the `elastica` observables.
#
# ## The model
#
# The ribbon bends about its width direction $\mathbf d_1$ only, so the generatrices stay
# across the strip, $\eta = 0$, the developability constraint $\omega_3 = \eta\,\omega_1$ gives
# $\omega_3 = 0$, and Wunderlich's energy (eq:Energy5) reduces to the energy of an
# inextensible rod with bending stiffness $B = D W$:
#
# $$E = \frac{D W}{2}\int_0^L \omega_1^2 \,\mathrm dS .$$
#
# With $k = \sin(\alpha/2)$, $\alpha$ the rotation of an end, $K$ and $E$ the complete
# elliptic integrals, the pinned–pinned elastica has
#
# $$\frac{P}{P_E} = \Big(\frac{2K(k)}{\pi}\Big)^2,\qquad
# \frac{\Delta}{L} = 2\Big(1-\frac{E(k)}{K(k)}\Big),\qquad
# \frac{w_{\rm mid}}{L} = \frac{k}{K(k)},\qquad P_E = \frac{\pi^2 D W}{L^2}.$$
#
# The solver does not know these formulas: it solves eq:classicalKirchhoffEquilibrium with
# eq:constit-final and eq:equilibrium-repeat in their weak form.  The scene
# [elastica.toml](elastica.toml) ramps the end displacement $\Delta$ from 0 to $1.25L$
# (past the point $\Delta = L$ where the two pins meet) in 12 steps; a small rotation
# perturbation $0.05\cos(\pi S/L)$ picks the first buckling mode.

# +
import os
import sys
from pathlib import Path

from mpi4py import MPI

from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "elastica"
scene = load_scene(here / "elastica.toml", sys.argv[1:])
sim = run(scene, out)
# -

# ## The path beside its closed form
#
# Each row is a converged load step: the measured end rotation $\alpha$, and for each of
# $P/P_E$, $\Delta/L$ and $w_{\rm mid}/L$ the computed value and the closed form at that
# $\alpha$.

# +
rows = sim.summary["observables"]
worst = 0.0
if MPI.COMM_WORLD.rank == 0:
    print(f"{'alpha [deg]':>11} {'P/P_E':>12} {'exact':>12} {'Delta/L':>10} {'exact':>10}"
          f" {'w_mid/L':>10} {'exact':>10}")
for r in rows:
    for q in ("P_over_PE", "Delta_over_L", "deflection_over_L"):
        worst = max(worst, abs(r[q] / r[q + "_exact"] - 1.0))
    if MPI.COMM_WORLD.rank == 0:
        print(f"{r['alpha_deg']:11.3f} {r['P_over_PE']:12.8f} {r['P_over_PE_exact']:12.8f}"
              f" {r['Delta_over_L']:10.7f} {r['Delta_over_L_exact']:10.7f}"
              f" {r['deflection_over_L']:10.7f} {r['deflection_over_L_exact']:10.7f}")
if MPI.COMM_WORLD.rank == 0:
    print(f"largest relative error along the path: {worst:.2e}")
assert rows[-1]["alpha_deg"] > 150.0 and worst < 1e-6
# -
