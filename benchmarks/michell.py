"""Michell's instability of the twisted ring, located on a mesh: Θ_h where λ(Θ) = 0.

An isotropic, naturally straight ring (B1 = B2 = B, twisting stiffness C) closed with total
twist Θ is the twisted circle for every Θ; it loses stability at Θ_c = 2π√3 B/C (Michell).
On a mesh, λ(Θ) is the lowest eigenvalue of the constrained Hessian (fem_ribbon.stability) of
the solved twisted circle, with the ring's exact zero eigenvalue set aside (with the start
clamped as the gauge, the ring can still slide along itself with a spin: that mode costs
nothing at every Θ).  Θ_h is the root of λ: brentq on the interpolant of λ sampled off Θ_c
(MichellRing.threshold says why not on λ itself).  Nothing here comes from
fem_ribbon.reference: the closed form is the independent truth the test and the benchmark
compare against.

The scene is tests/test_closure.ring_scene's rod (L = 1, B = 1) closed with half_turns = k
and closure.twist = Θ − kπ.  One Formulation serves every Θ: the closure twist is a boundary
value (Ends.closure_angle reads it from the parameters set), the start is the twisted circle
of that Θ, and the closure sign, taken from the start at the scene's own twist, is the same
for every Θ within π of it.
"""
import sys
from pathlib import Path

import numpy as np
import scipy.optimize

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "tests"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from fem_ribbon.scene import scene_from_dict  # noqa: E402
from fem_ribbon.simulation import run  # noqa: E402
from fem_ribbon.eigen import ZERO_SHIFT, KKTPencil  # noqa: E402
from fem_ribbon.stability import constrained_hessian_eigenvalues  # noqa: E402

from test_closure import L, ring_scene, twisted_circle  # noqa: E402

__all__ = ["critical_twist", "michell_scene", "MichellRing"]

# the residual's round-off floor on this ring sits at the default snes_atol (1e-10 B/L²)
SNES_ATOL = 1e-9
SPREAD = 0.02  # the bracket: Θ_c (1 ± SPREAD)
NODES = 10  # Chebyshev samples of λ on the bracket
EIGENVALUES = 4  # the zero mode, the writhing pair and one above: the pair is never cut off


def critical_twist(c_over_b):
    """Michell's threshold Θ_c = 2π√3 B/C [rad] of the isotropic ring."""
    if not c_over_b > 0.0:
        raise ValueError(f"c_over_b must be positive, not {c_over_b!r}")
    return 2.0 * np.pi * np.sqrt(3.0) / c_over_b


def michell_scene(c_over_b, half_turns, theta, elements, degree):
    """The isotropic rod ring (B = 1, C = c_over_b) closed with total twist theta [rad]."""
    d = ring_scene("rod", half_turns=half_turns, n=elements, degree=degree).as_dict()
    d["rod"]["twisting_stiffness"] = float(c_over_b)
    d["closure"]["twist"] = float(theta - half_turns * np.pi)
    d["solver"] = {**d.get("solver", {}), "options": {"snes_atol": SNES_ATOL}}
    return scene_from_dict(d)


class MichellRing:
    """One mesh of the twisted ring: the solved circle's eigenvalues at any Θ, and Θ_h."""

    def __init__(self, c_over_b, half_turns, elements, degree, spread=SPREAD):
        self.c_over_b, self.half_turns = c_over_b, half_turns
        self.elements, self.degree, self.spread = elements, degree, spread
        self.theta_c = critical_twist(c_over_b)
        theta0 = self.theta_c * (1.0 - spread)  # away from Θ_c: Newton is well conditioned
        self.sim = run(michell_scene(c_over_b, half_turns, theta0, elements, degree),
                       None, initial=twisted_circle(theta0 / L))
        self.fm, self.solver = self.sim.formulation, self.sim.solver
        self.evaluations = 0
        # an exact zero mode's eigenvalue is round-off, far below ZERO_SHIFT |H| (the
        # convention of fem_ribbon.eigen); |H| hardly changes with Θ near Θ_c
        pencil = KKTPencil(self.solver)
        self.zero_tol = ZERO_SHIFT * pencil.norm
        pencil.destroy()

    def solve(self, theta):
        """The twisted circle of total twist theta, solved on this mesh from the circle."""
        twist = theta - self.half_turns * np.pi
        if abs(twist - self.fm.scene.closure.twist) >= np.pi:
            # the closure sign was taken at the scene's twist: it holds within π of it
            raise ValueError(f"theta = {theta} is π or more from the scene's {self.theta_c}")
        self.fm.set_boundary_values({"closure.twist": twist})
        twisted_circle(theta / L)(self.fm)
        ok, its, residual, reason = self.solver.solve()
        if not ok:
            raise RuntimeError(f"the twisted ring at Θ = {theta:.12g} did not converge "
                               f"({self.elements} elements of degree {self.degree}: reason "
                               f"{reason}, {its} iterations, residual {residual:.3e})")
        self.evaluations += 1

    def eigenvalues(self, theta, count=EIGENVALUES):
        """The `count` lowest constrained-Hessian eigenvalues at theta (dof metric)."""
        self.solve(theta)
        return np.sort(constrained_hessian_eigenvalues(self.solver, count))

    def pair(self, theta):
        """The writhing pair (ascending): the two lowest eigenvalues once the slide's exact
        zero is set aside."""
        ev = self.eigenvalues(theta)
        zero = int(np.argmin(np.abs(ev)))
        if abs(ev[zero]) > self.zero_tol:
            raise RuntimeError(f"no zero eigenvalue at Θ = {theta:.12g}: {ev} (the slide of "
                               "the ring should be exact)")
        return np.delete(ev, zero)[:2]

    def threshold(self, nodes=NODES, xtol=1e-12):
        """Θ_h, the root of λ(Θ) (the mean of the writhing pair), and what the root rests on.

        λ is sampled at `nodes` Chebyshev points of Θ_c (1 ± spread), none within
        spread·sin(π/2nodes) of Θ_c, and the root is brentq's on their Chebyshev interpolant.
        Near Θ_h the circle is a poor Newton target: the pair makes Newton's matrix nearly
        singular, so that the residual's round-off leaves an error along the pair of
        round-off / λ in the state, which shifts λ itself; solved a few 1e-6 from Θ_c, the
        ring is no longer the circle.  Away from it, λ is analytic in Θ on the circle's
        branch, so the interpolant on a few per cent of Θ_c is exact to round-off.

        Why the mean: the two members of the pair are one two-dimensional irreducible mode
        of the mesh's rotation symmetry, singular at the same Θ, but in the dof metric (the
        clamped start breaks the symmetry of the metric, not of the energy) their values
        differ by a factor 1 + O(1e-4) that differs on the two sides: the lower member has a
        kink at Θ_h, which a polynomial does not follow.  Their mean is analytic.

        Returns (Θ_h, info): info has the root of a fit of two degrees less (the
        interpolation's own error) and the samples.
        """
        x = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)  # Chebyshev points in (−1, 1)
        thetas = self.theta_c * (1.0 + self.spread * x)
        pairs = np.array([self.pair(t) for t in thetas])
        mean = pairs.mean(axis=1)
        roots = []
        for degree in (nodes - 1, nodes - 3):
            p = np.polynomial.Chebyshev.fit(x, mean, degree)
            r = scipy.optimize.brentq(p, -1.0, 1.0, xtol=xtol / (self.spread * self.theta_c))
            roots.append(self.theta_c * (1.0 + self.spread * r))
        return roots[0], {"lower_degree_root": roots[1],
                          "samples": {"theta": thetas.tolist(), "pair": pairs.tolist()}}
