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
# that closes "off by a half-turn" is impossible).  The two quaternions $\pm q(0)h$ give the
# same frame but differ by a $2\pi$ turn, which changes $Lk$ by one: the sign is the one of
# the start's own continuous quaternion.  Under $d_1 \to -d_1$, $d_2 \to -d_2$ the
# strains $\omega_1$ and $\eta$ change sign: the seam condition is $\eta(L) = -\eta(0)$,
# imposed with a global multiplier.  Sliding the band along itself costs no energy; the
# phase condition $\eta'(0) = 0$ removes that zero mode by putting the seam at an extremum of
# $\eta$, a point of the two-fold symmetry axis.  Every solution is checked for its topology:
# $Lk = Tw + Wr$ (Călugăreanu–White, writhe by the Gauss integral) must be $1/2$, and
# $|q|^2$ between the nodes must stay near 1 (`min_quaternion_norm`): a CG quaternion through 0
# inside an element is a hidden $2\pi$ turn of the frame that $Lk$, computed from the strains,
# would not see.
#
# ## The start, the relaxation, and the saddle next to the minimum
#
# Newton needs a start near a minimiser, and the obvious homotopies land on saddles.  The
# scene [mobius.toml](mobius.toml) starts from an independent Ritz approximation of
# Sadowsky's band (`fem_ribbon/reference/mobius_ritz.py`: anti-periodic Fourier modes for
# $\omega_1$ and $\eta$, closure by SLSQP, $U_\mathrm{Ritz} \approx 18.6$ with 8 modes),
# shifted so that its flat point sits at $S = L/2$, a vertex.  It is not an equilibrium of
# Wunderlich's model; a viscous (proximal-point) relaxation, `initial.relax`, descends from
# it: each step solves for the equilibrium of $E + \frac{\nu}{2}|u - u_k|^2$ under every
# constraint, with $\nu$ lowered as the steps get easy, and a last solve at $\nu = 0$ must
# converge.  Three discretization choices matter here:
#
# - `mesh.eta_slope = "bounded"`: $\eta' W = 2u$ with the box $|u| \le$ `mesh.slope_bound`
#   $= 0.999999$ on the dofs of $u$, held by SNES `vinewtonrsls`, so no iterate of the
#   descent or of Newton can put the striction line on the ribbon; at degree 2, $u$ is
#   $\eta' W/2$ itself wherever the box is not active, and it is active only at the flat
#   point, where $|\eta' W| \to 2$.  (`"tanh"`, $\eta' W = 2\tanh s$ collocated at the
#   element ends, also keeps the line off the ribbon, but converges at second order only.)
# - `mesh.refine_at` $= L/2$ with `mesh.grading = 2`: the elements shrink like $(1/N)^2$
#   towards the flat point, where the Ritz start puts it and where the energy density
#   concentrates; with the bounded slope, $U$ converges at order 4
#   (`benchmarks/results/mobius_speed.md`).  `mesh.sequence = [32]` relaxes the start on 32
#   elements, where each descent step is cheap, and carries it to 64 by Newton.
# - `mesh.strain_penalty`: the strains $\omega$ are a DG projection of the frame's strains;
#   the penalty $2\beta|q' - \tfrac12 q\,\omega|^2$ charges a frame that turns inside an
#   element unseen by them.  It is a polynomial, integrated exactly; the rational
#   $|\Omega(q) - \omega|^2$ it replaces was not, and let $q$ pass through 0 between
#   quadrature points.  `unresolved_rotation` reports $4\int|q' - \tfrac12 q\omega|^2 /
#   \int|\omega|^2$.
#
# The descent keeps the start's two-fold symmetry, and ends on the band with its flat point
# on the vertex at $S = L/2$.  On the graded mesh that band is a minimum: the lowest
# eigenvalue of the constrained Hessian is small and positive, its mode a shift of the flat
# point that the small elements there make nearly free.  `output.stability` checks every
# step all the same, and a step that ends on a saddle is left along its unstable mode by a
# viscous descent (`relaxation.escape_saddle`; `saddles_left` in the summary and the
# observables), which must keep $Lk$: a descent whose centre-line passed through itself would
# be another band.  On a uniform mesh with the tanh slope (the former route:
# `python demo_mobius.py mesh.eta_slope=tanh mesh.grading=1 mesh.sequence=[]`) the descent
# ends on a saddle, whose mode shifts the flat point by half an element; the run leaves it and
# keeps a band whose symmetry centre sits mid-element.  The saddle and the minimum differ by
# 0.017 in $U$ (0.09 %) there on 64 elements and by $2\times10^{-4}$ on 128, a
# discretization effect that vanishes with the mesh (`benchmarks/mobius_mesh.py`).
#
# Then the width is ramped (`load.ramp` on `ribbon.width`) to $W/L = 0.5$, towards the
# aspect-ratio limit $W/L = 1/\sqrt3$ above which no paper Möbius band exists; steps Newton
# cannot take are tried by relaxation.  Wider bands, by arclength continuation on graded
# meshes, are `benchmarks/mobius_width_branch.py`'s (see the last section).  A second scene,
# [mobius_narrow.toml](mobius_narrow.toml), starts from the first one's relaxed band
# (`starts.from_state`: same mesh and width, so the state is copied exactly) and ramps the
# width down to $W/L = 0.01$, towards Sadowsky's limit.

# +
import os
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI

from fem_ribbon import logs
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
from fem_ribbon.solver import SolveFailure
from fem_ribbon.starts import from_state

logs.configure()  # the run's lines on the console: the library prints nothing itself
here = Path(__file__).resolve().parent
out = Path(os.environ.get("FEM_RIBBON_DEMO_OUT", "out")) / "mobius"
out.mkdir(parents=True, exist_ok=True)
overrides = sys.argv[1:]
if os.environ.get("FEM_RIBBON_DEMO_QUICK"):  # the test suite: the relaxed start only
    overrides += ["load.ramp=[]", "load.steps=1", "load.relax=false", "output.stability=false",
                  "output.snapshots=[]"]


def continue_width(name, initial=None):
    """Run one scene of this folder; a stopped continuation keeps what converged."""
    try:
        return run(load_scene(here / f"{name}.toml", overrides), out / name, initial=initial)
    except SolveFailure as failure:
        return failure.simulation


sim = continue_width("mobius")  # W/L from 1/30 up, to where Newton stops
# the narrow scene starts where the first one's relaxation ended (same mesh and width at
# t = 0), so its start is already a stable equilibrium: no second Ritz band, descent or saddle
shared = from_state(sim.start_state) if sim.start_state is not None else None
narrow = None if os.environ.get("FEM_RIBBON_DEMO_QUICK") else continue_width("mobius_narrow",
                                                                             shared)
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
          f"{'unresolved':>10} {'min|q|^2':>8}")
    for r in rows:
        print(f"{r['width_over_length']:7.4f} {r['energy_normalized']:10.5f} {r['twist']:8.5f} "
              f"{r['writhe']:8.5f} {r['linking_number']:9.6f} {r['max_abs_eta_prime_w']:10.6f} "
              f"{r['newton_iterations']:6d} {r['residual']:9.2e} {r.get('negative', '-'):>7} "
              f"{r.get('lowest_eigenvalues', [float('nan')])[0]:10.3g} "
              f"{r['symmetry_misfit']:10.2e} {r['unresolved_rotation']:10.2e} "
              f"{r['min_quaternion_norm']:8.5f}")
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
    assert r["min_quaternion_norm"] > 0.9, r["min_quaternion_norm"]  # no hidden 2 pi turn
# -

# ## Comparison with Starostin and van der Heijden (2007)
#
# Their supplementary material gives, for $L = 2\pi$ and half-width $w = \pi/30$ (our
# $W/L = 1/30$), the normalised energy $U_\mathrm{SvdH} = V/(D w) = 5.93$, against 9.22 for
# the non-equilibrium family of Gravesen and Willatzen.  5.93 is below $2\pi$, which no closed
# band of length $2\pi$ can reach with our $U$, so their $V$ is not our
# $E = \frac{D}{2}\iint\kappa_1^2\,dA$ with the same $D$; their definition (eq. 3 of the
# paper) is not in the copy we could read.  What we can say is measured: our $U$ at this
# width, mesh-converged, is $18.630$ (`benchmarks/mobius_mesh.py`, 32 to 512 elements), and
# $18.630/\pi = 5.930$.  The factor between the two normalizations is $\pi$ to the three
# digits they print; we infer it from this agreement, we did not derive it.

# +
if MPI.COMM_WORLD.rank == 0:
    at = min(rows, key=lambda r: abs(r["width_over_length"] - 1.0 / 30.0))  # their w = pi/30
    print(f"W/L = {at['width_over_length']:.4f}: U = {at['energy_normalized']:.5f}, "
          f"U/pi = {at['energy_normalized'] / np.pi:.4f} (Starostin & van der Heijden: 5.93)")
# -

# ## How far it goes, and why it stops there
#
# The table above is what this run measured.  On 64 graded elements of degree 2, every band from
# $W/L = 0.01$ to $0.5$ is closed, has $Lk = 1/2$, $|q|^2 \approx 1$ between nodes and
# no negative eigenvalue of the constrained Hessian; the twist $Tw$ falls from 0.32 at
# $W/L = 0.01$ to a minimum near 0.239 at $W/L \approx 0.3$ and rises again, and $U$ grows
# steeply towards the aspect-ratio limit, as in their figure 3.  The bands flatten into nearly
# flat triangles bounded by fans of generatrices through one edge point, where
# $|\eta' W| \to 2$: the stress localisation of Starostin and van der Heijden (2015).
# The natural-parameter path on 64 uniform elements (tanh slope) stops near
# $W/L = 0.52$–$0.55$, where $|\eta' W|$ is within $10^{-6}$ of 2 and the mesh no longer
# resolves the frame at the fan's apex ($|q|^2$ falls below 0.9 between nodes): so this demo
# ends at 0.5.  With the bounded slope, $|\eta' W|$ sits on its box, $2 \times 0.999999$, at
# the flat point at every width.  The arclength branch
# of `benchmarks/mobius_width_branch.py` (graded towards the flat point, up to 256 elements)
# follows the band to $W/L \approx 0.556$–$0.561$, with no fold in $W$ and no bifurcation on
# the way; it ends where the striction margin $1 - |\eta' W|/2$ reaches $10^{-14}$ and double
# precision can no longer tell $\eta' W$ from 2 (its results file has the table).
#
# $U$ and $Tw$ at $W/L$ = 1/30, 0.1, 0.2, 0.3, 0.4 on 64, 128 and 256 elements, with their
# rate (2, tanh slope, uniform) and extrapolated values, are printed by `benchmarks/mobius_widths.py`;
# `benchmarks/mobius_mesh.py` adds 32 and 512 elements at $W/L = 1/30$.
