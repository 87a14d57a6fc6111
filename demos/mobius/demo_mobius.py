# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: light
# ---

# # The elastic Möbius band
#
# A naturally flat rectangular strip of length $L = 2\pi$ and width $W$ is closed with one
# half-turn: $x(L) = x(0)$ and the frame at $L$ is the frame at $0$ turned by $\pi$ about
# $d_3$.  Its energy is Wunderlich's (eq:Energy5),
#
# $$E = \frac{D W}{2}\int_0^L \omega_1^2 (1+\eta^2)^2 f(\eta' W)\,dS, \qquad
#   f(u) = \frac{1}{u}\ln\frac{1+u/2}{1-u/2},$$
#
# and we report $U = 2E/(DW)$.  For any closed band of length $2\pi$,
# $U \ge \int\omega_1^2\,dS \ge 2\pi$ (Fenchel's theorem and Cauchy–Schwarz): a free check.
#
# ## Closure and gauge
#
# The start is clamped, which fixes the rigid motion; the closure is then a clamp of the end
# at the start's pose turned by the half-turn (all four quaternion components, so a band
# that closes "off by a half-turn" is impossible).  Under $d_1 \to -d_1$, $d_2 \to -d_2$ the
# strains $\omega_1$ and $\eta$ change sign: the seam condition is $\eta(L) = -\eta(0)$,
# imposed with a global multiplier.  Sliding the band along itself costs no energy; the
# phase condition $\eta'(0) = 0$ removes that zero mode by putting the seam at an extremum of
# $\eta$, a point of the two-fold symmetry axis.  Every solution is checked for its topology:
# $Lk = Tw + Wr$ (Călugăreanu–White, writhe by the Gauss integral) must be $1/2$.
#
# ## The start and the relaxation
#
# Newton needs a start near a minimiser, and the obvious homotopies land on saddles.  The
# scene [mobius.toml](mobius.toml) starts from an independent Ritz approximation of
# Sadowsky's band (`fem_ribbon/reference/mobius_ritz.py`: anti-periodic Fourier modes for
# $\omega_1$ and $\eta$, closure by SLSQP, $U_\mathrm{Ritz} \approx 18.6$ with 8 modes).  It
# is not an equilibrium of Wunderlich's model; a viscous (proximal-point) relaxation,
# `initial.relax`, descends from it: each step solves for the equilibrium of
# $E + \frac{\nu}{2}|u - u_k|^2$ under every constraint, with $\nu$ lowered as the steps get
# easy, and a last solve at $\nu = 0$ must converge.  Two discretization choices matter here:
#
# - `mesh.eta_slope = "tanh"`: $\eta' W = 2\tanh s$ with $s$ an unknown, so the striction
#   line can never cross an edge; the edge singularity $|\eta' W| \to 2$ is $s \to \infty$.
# - `mesh.strain_penalty`: the strains $\omega$ are a DG projection of the frame's strains;
#   without a penalty on the difference, a descent finds frames that turn *inside* elements
#   at no cost, and "bands" with $U < 2\pi$; with $\beta$ = 1 stiffness, 8 % of the rotation
#   stays unresolved at the flat point, with 10 about 0.1 %.  The observable
#   `unresolved_rotation` reports $\int|\Omega(q) - \omega|^2 / \int|\omega|^2$.
#
# Then the width is ramped (`load.ramp` on `ribbon.width`), steps Newton cannot take being
# tried by relaxation; the run records where and why the continuation stops.  A second
# scene, [mobius_narrow.toml](mobius_narrow.toml), starts the same way and ramps the width
# down to $W/L = 0.01$, towards Sadowsky's limit.

# +
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure

here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "mobius"
out.mkdir(parents=True, exist_ok=True)
overrides = sys.argv[1:]
if os.environ.get("FEM_RIBBON_DEMO_QUICK"):  # the test suite: the start, one attempted step
    overrides += ["load.steps=1", "load.max_retries=0", "load.relax=false",
                  "output.stability=false"]


def continue_width(name):
    """Run one scene of this folder; a stopped continuation keeps what converged."""
    try:
        return run(load_scene(here / f"{name}.toml", overrides), out / name)
    except SolveFailure as failure:
        return failure.simulation


sim = continue_width("mobius")  # W/L from 1/30 up
narrow = None if os.environ.get("FEM_RIBBON_DEMO_QUICK") else continue_width("mobius_narrow")
# -

# ## The bands computed
#
# One line per converged width, narrow to wide, both runs together; written to
# `out/mobius/table.csv` and plotted, $U$ and $Tw$ against $W/L$:

# +
rows = sim.summary["observables"]
if narrow is not None:
    rows = sorted(narrow.summary["observables"][1:] + rows, key=lambda r: r["width_over_length"])
if MPI.COMM_WORLD.rank == 0:
    slope = "max|eta'W|"
    print(f"{'W/L':>7} {'U':>10} {'Tw':>8} {'Wr':>8} {'Lk':>9} {slope:>10} "
          f"{'Newton':>6} {'residual':>9} {'neg.eig':>7} {'lowest eig':>10} {'sym.misfit':>10} "
          f"{'unresolved':>10}")
    for r in rows:
        print(f"{r['width_over_length']:7.4f} {r['energy_normalized']:10.5f} {r['twist']:8.5f} "
              f"{r['writhe']:8.5f} {r['linking_number']:9.6f} {r['max_abs_eta_prime_w']:10.6f} "
              f"{r['newton_iterations']:6d} {r['residual']:9.2e} {r.get('negative', '-'):>7} "
              f"{r.get('lowest_eigenvalues', [float('nan')])[0]:10.3g} "
              f"{r['symmetry_misfit']:10.2e} {r['unresolved_rotation']:10.2e}")
    if "failure" in sim.summary:
        print("continuation stopped:", sim.summary["failure"]["message"])
    from fem_ribbon.results.plots import plot_observables, write_table
    write_table(out / "table.csv", rows)
    plot_observables(out, rows, [["width_over_length", "energy_normalized"],
                                 ["width_over_length", "twist"]])
assert rows, "the relaxation of the start did not converge: " + sim.summary.get("failure", {}).get("message", "")
for r in rows:
    assert abs(r["linking_number"] - 0.5) < 1e-4, r["linking_number"]  # the topology of a band
    assert r["energy_normalized"] >= 2 * np.pi, r["energy_normalized"]  # Fenchel
# -

# ## Comparison with Starostin and van der Heijden (2007)
#
# Their supplementary material gives, for $L = 2\pi$ and half-width $w = \pi/30$
# (our $W/L = 1/30$), the normalised energy $U_\mathrm{SvdH} = V/(D w) = 5.93$, against 9.22
# for the non-equilibrium family of Gravesen and Willatzen.  5.93 is below $2\pi$, which no
# closed band of length $2\pi$ can reach with our $U$: their $V$ is therefore not our
# $E = \frac{D}{2}\iint\kappa_1^2\,dA$ with the same $D$; we could not read their eq. (3) to
# fix the factor, and we print the ratio instead of asserting one.

# +
if MPI.COMM_WORLD.rank == 0:
    at = min(rows, key=lambda r: abs(r["width_over_length"] - 1.0 / 30.0))  # their w = pi/30
    print(f"W/L = {at['width_over_length']:.4f}: U = {at['energy_normalized']:.5f}; "
          f"U / U_SvdH(5.93) = {at['energy_normalized'] / 5.93:.4f}")
# -

# ## Where it stops, and why
#
# On this mesh (64 elements of degree 2, `strain_penalty` 10) the relaxed band at
# $W/L = 1/30$ is closed, has $Lk = 1/2$, the two-fold symmetry to about $10^{-3}$ of its
# size and no negative eigenvalue of the constrained Hessian.  The striction line nearly
# touches the edge at the flat point ($|\eta' W| \to 2$, measured from $\eta$ itself), the
# stress localisation Starostin and van der Heijden found in 2015.  The slope constraint
# $\eta' W = 2\tanh s$ is collocated at the element ends, so that the surface drawn from
# $\eta$ is valid; an $L^2$ projection of it had let $|\eta' W|$ reach 2.08 there.
#
# Newton alone cannot follow a width increment from the flat point; relaxing the failed
# steps carries the band to $W/L \approx 0.064$, and then the linear solve fails (PETSc
# error 56 from the LU factorization).  The lowest eigenvalue of the constrained Hessian falls on
# the way (table above), but we do not read that as the band losing stability.
# `benchmarks/mobius_penalty.py` prints the field shares of the lowest modes at
# $W/L = 1/30$: the lowest one lives mostly (78 %) in the slope variable $s$.
# Where $|\eta' W| \to 2$, $d\tanh s/ds \to 0$, so the variable that keeps the
# striction line off the ribbon also makes the Jacobian degenerate.  The same band re-solved
# with $\eta'$ itself as the unknown (`mesh.eta_slope = "direct"`, 6 Newton steps) has no
# such mode: its lowest modes are frame modes.  But there Newton creeps along the width,
# because the discrete solution closes in on $|\eta' W| = 2$ and the line search only takes
# tiny steps (the same benchmark prints how far it gets in a fixed time, and the margin
# left).  Neither parametrization gets to $W/L = 0.4$ on this mesh, and whether the branch
# stays stable beyond 0.064 is still open.  The run stops, says why,
# and keeps every band computed.
#
# The energy is not converged either.  The same benchmark raises the strain penalty $\beta$
# at fixed mesh and $U$ climbs with it (18.34 at $\beta = 10$, 18.63 at $\beta = 300$ on 64
# elements).  So the frame rotation that the DG strains do not see lowers $U$ by at least
# 1.6 % on this mesh.  Mesh refinement there (`mesh.refine_at`,
# `mesh.grading`) with a large $\beta$ is what the energy needs, and so far no such start
# relaxes (`benchmarks/mobius_mesh.py`).
