# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # A helical ribbon under its end wrench
#
# A uniform helix is the simplest non-planar equilibrium of a ribbon: constant $\omega_1$,
# constant $\eta$, $\eta' = 0$, and so $\omega_3 = \eta\,\omega_1$ and $\omega_2 = \kappa_g = 0$.
# This demo computes the end force and moment that hold a naturally flat Wunderlich ribbon
# in such a helix, applies them as dead loads at the free end of a clamped strip, and checks
# that the finite-element solution has constant strains equal to the closed form.
#
# ## The closed form
#
# With $\eta' = 0$ the Wunderlich factor is 1 and $\partial\mathcal E/\partial\eta' = 0$, so
# eq:equilibrium-repeat gives $M_3 = (\partial\mathcal E/\partial\eta)/\omega_1
# = 2 D W \omega_1 \eta (1+\eta^2)$ and eq:constit-final gives
# $M_1 = D W \omega_1 (1+\eta^2)^2 - \eta M_3$.  For constant material strains
# $\mathbf M' = \boldsymbol\omega\times\mathbf M$, and eq:classicalKirchhoffEquilibrium-m,
# $\boldsymbol\omega\times\mathbf M + \mathbf d_3\times\mathbf R = 0$ with $\mathbf R$ along the
# helix axis $\boldsymbol\omega/|\boldsymbol\omega|$, gives $M_2 = 0$ and the axial force
# $f = |\boldsymbol\omega|(M_3 - \eta M_1)$.  `fem_ribbon.exact` holds these formulas.

# +
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon import exact, kinematics as kin, logs
from fem_ribbon.scene import apply_overrides, scene_from_dict
import tomllib

from fem_ribbon.simulation import run

omega1, eta, D, W, L = 3.0, 0.5, 1.0, 0.05, 1.0
helix = exact.ribbon_helix_wrench(omega1, eta, D, W)
_, d = exact.helix_frame(helix["omega"], [0.0, L])
axis = sum(w * np.asarray(e) for w, e in zip(helix["omega"], kin.E))
force = helix["force"] * axis / np.linalg.norm(axis)
moment = sum(helix["M"][i] * d[i][:, 1] for i in range(3))
# -

# The scene [helix.toml](helix.toml) has the ribbon and the mesh; the wrench is added here.

# +
logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
raw = tomllib.loads((here / "helix.toml").read_text())
raw["end"].update(force=force.tolist(), moment=moment.tolist())
scene = scene_from_dict(apply_overrides(raw, sys.argv[1:]), source=str(here / "helix.toml"))
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "helix"
sim = run(scene, out)
# -

# ## Constant strains
#
# The strains, $\eta$ and the moment components, sampled along the ribbon, against the
# closed form:

# +
S = np.linspace(0.0, L, 51)
v = sim.sampler.at(S)
err_strain = np.max(np.abs(v["omega"] - np.array(helix["omega"])))
err_eta = np.max(np.abs(v["eta"] - eta))
err_M = np.max(np.abs(v["M"] - np.array(helix["M"])))
err_x = np.max(np.abs(v["x"] - exact.helix_frame(helix["omega"], S)[0].T))
if MPI.COMM_WORLD.rank == 0:
    print(f"max |omega - exact| = {err_strain:.2e}, max |eta - exact| = {err_eta:.2e}, "
          f"max |M - exact| = {err_M:.2e}, max |x - exact| = {err_x:.2e}")
assert max(err_strain, err_eta, err_M) < 1e-6 and err_x < 1e-5
# -
