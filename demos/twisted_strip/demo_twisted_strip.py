# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A clamped strip, twisted and brought closer
#
# Both ends of a naturally flat Wunderlich strip (W/L = 0.1) are clamped: position, frame and
# $\eta = 0$, since a held edge is straight and so is a generatrix.  The far end sits at the
# end of a uniform helix, turned and brought closer (chord 0.40 L).  Unlike the helix of
# `demos/helix`, the clamps force $\eta$ from about 0.57 inside to 0 at the ends: $\eta' \neq 0$,
# in layers next to the clamps, and the full Wunderlich energy (eq:Energy5) with its factor
# $f(\eta' W) = \frac{1}{\eta' W}\ln\frac{1+\eta' W/2}{1-\eta' W/2}$ matters there.
#
# ## The path
#
# A flat strip bent in a planar mode has inflection points ($\omega_1 = 0$), where $\eta$
# drops out of the energy; twisting it from there sends $|\eta' W|$ to 2 at once (we tried:
# the striction line reaches an edge almost immediately).  So the scene
# [twisted_strip.toml](twisted_strip.toml) starts from the helix itself, which with
# $\eta = 0.5$ held at both clamps is an exact equilibrium, and ramps the clamped $\eta$ to 0.
# The solver reports the striction margin $\min(1 - V_\pm/V_c)$ at every step: it must stay
# positive (eq:logArgumentPositive1).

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
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "twisted_strip"
scene = load_scene(here / "twisted_strip.toml", sys.argv[1:])
sim = run(scene, out)
# -

# ## The generatrices
#
# $\eta$ along the strip, and the largest $|\eta' W|$ (from the striction margin):

# +
S = np.linspace(0.0, scene.length, 11)
eta = sim.sampler.at(S, names=("x", "q", "eta"))["eta"]
last = sim.summary["observables"][-1]
if MPI.COMM_WORLD.rank == 0:
    print("S   :", np.array2string(S, precision=2))
    print("eta :", np.array2string(eta, precision=4))
    print(f"energy E = {sim.summary['energy']:.10f} J, max |eta' W| = {last['max_abs_eta_prime_w']:.4f}")
assert last["striction_margin"] > 0.0 and abs(eta[0]) < 1e-12 and np.max(eta) > 0.5
# -
