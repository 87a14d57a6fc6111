# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A clamped strip, twisted and brought closer
#
# Both ends of a Wunderlich strip are clamped (position, frame, and $\eta = 0$: a held edge is
# straight, so it is a generatrix).  One end turns about the axis and moves towards the other,
# as in the twisted strips of Korte, Starostin and van der Heijden (2011).  The start is the
# straight strip bent slightly in its second mode: a flat strip has $\omega_1 = 0$, where
# $\eta$ drops out of the energy.
#
# This demo is also the honest limit of the present solver: the mode-2 start has inflection
# points ($\omega_1 = 0$), the twist concentrates there, $|\eta' W|$ grows towards 2 (the
# striction line reaching an edge, where eq:Energy5's logarithm is undefined) and the load
# path stops.  The run says where and why, keeps every converged step in summary.json and
# ribbon.xdmf, and exits with the SNES reason.

# +
import os
import sys
from pathlib import Path

from mpi4py import MPI

from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "twisted_strip"
scene = load_scene(here / "twisted_strip.toml", sys.argv[1:])
try:
    sim = run(scene, out)
except SolveFailure as failure:
    sim = failure.simulation
# -

# The last converged step and the margin $\min(1 - V_\pm/V_c)$ of eq:logArgumentPositive1
# there:

# +
last = sim.summary["observables"][-1]
if MPI.COMM_WORLD.rank == 0:
    print(f"reached t = {last['t']:.4f} of the load path; striction margin "
          f"{last['striction_margin']:.3e}; energy {last['energy']:.6e}")
assert sim.summary["load_steps"] >= 1 and last["striction_margin"] > 0.0
# -
