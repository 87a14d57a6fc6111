"""How eta' enters a Wunderlich ribbon: the slope strategy of mesh.eta_slope.

Wunderlich's energy holds log(1 − A V±) terms (eq:logArgumentPositive1): on a rectangular
ribbon they are finite only while |eta' W| < 2, i.e. while the striction line stays off the
ribbon.  Three strategies:

- "direct": eta' is the derivative of eta ∈ CG_k; the solver refuses a state outside the domain
  (an infinite residual makes the line search cut the step back).
- "tanh" (rectangular Wunderlich ribbons): s ∈ DG_{k−1} with eta' W = 2 tanh(s) imposed by
  mu_s ∈ DG_{k−1}; the energy uses f = s / tanh(s), so the energy is finite whatever Newton
  does, and the edge singularity |eta' W| → 2 is s → ∞.
- "bounded" (same ribbons): u ∈ DG_{k−1} with eta' W = 2u, imposed by mu_u, and the bounds
  |u| ≤ mesh.slope_bound < 1 on its dofs, which the SNES variational inequality solver
  (vinewtonrsls) keeps every iterate inside.  Why: towards the apex of a fan of generatrices
  through one edge point (the nearly flat triangles of a wide Möbius band) |eta' W| → 2; with
  s, d tanh/ds → 0 there and the Jacobian degenerates; with eta' itself a Newton step leaves
  the domain of the logarithm.  u is linear in eta' and the bound is a box on dofs: the active
  ones leave the Newton system, the others keep a well-posed one.  For k = 2, eta' and 2u/W
  are the same P1 polynomial, so |eta' W| ≤ 2 slope_bound everywhere.

The constraint of "tanh" and "bounded" is collocated at the k Gauss–Lobatto points of each
element (Formulation.dx_slope), not L²-projected: a projection of the saturating tanh(s) onto
P_{k−1} overshoots, so |eta' W| could exceed 2 between the collocated values (a striction line
on the ribbon that the energy does not see).  For k = 2, eta' is linear between two collocated
values inside (−2, 2), so the surface built from eta is valid everywhere.  For k ≥ 3 it is a
polynomial through k such values that can cross ±2 between them, unseen by the energy (which
uses s): the scene rules refuse both strategies above degree 2.
"""
import numpy as np
import ufl

import dolfinx.fem as fem

__all__ = ["DirectSlope", "TanhSlope", "BoundedSlope", "slope_strategy"]

INFINITY = 1e20  # PETSc's infinity for the bounds of SNES VI


class DirectSlope:
    """eta' = d eta / dS, no extra field; the solver checks the striction domain."""
    name = "direct"
    variable = None          # the extra unknown, and its multiplier
    multiplier = None
    checks_striction_domain = True
    snes_type = None         # the SNES type the strategy needs (None: the default)

    def fields(self, cell, k):
        """Extra (name, element) pairs of the mixed space."""
        if self.variable is None:
            return []
        dg = ufl.FiniteElement("DG", cell, k - 1)
        return [(self.variable, dg), (self.multiplier, dg)]

    def eta_prime(self, fm):
        """eta' as UFL, as the energy sees it."""
        return fm.derivative(fm.f["eta"])

    def energy_slope(self, fm):
        """The slope variable s of ribbon_energy_density (None: the energy uses eta')."""
        return None

    def slope_of(self, fm):
        """eta' W / 2 of the strategy's variable, as UFL (None: no variable)."""
        return None

    def constraint(self, fm):
        """The multiplier term mu (eta' − 2 slope / W) at the collocation points, or None."""
        if self.variable is None:
            return None
        f = fm.f
        gap = fm.derivative(f["eta"]) - 2.0 / fm.c["ribbon.width"] * self.slope_of(fm)
        return f[self.multiplier] * gap * fm.dx_slope

    def bounds(self, fm):
        """(lower, upper) Functions on W for a variational-inequality solve, or None."""
        return None

    def active_bound_dofs(self, fm, tol=1e-10):
        """Dofs at their bound: fixed for the second-order (stability) check."""
        return np.zeros(0, dtype=np.int32)

    def project(self, fm):
        """Set the strategy's variable from the current eta (nothing for 'direct')."""
        if self.variable is None:
            return
        t = 0.5 * fm.c["ribbon.width"] * fm.derivative(fm.f["eta"])
        t = ufl.max_value(ufl.min_value(t, self.clip), -self.clip)
        fm.space.set(fm.u, self.variable, self.from_half_slope(t))
        fm.u.x.scatter_forward()


class TanhSlope(DirectSlope):
    """eta' W = 2 tanh(s): the energy is finite for every s."""
    name = "tanh"
    variable, multiplier = "s", "mu_s"
    checks_striction_domain = False  # the energy is finite for every state
    clip = 0.999                      # of eta' W / 2, for s = artanh(eta' W / 2)

    def energy_slope(self, fm):
        return fm.f["s"]

    def slope_of(self, fm):
        return ufl.tanh(fm.f["s"])

    def from_half_slope(self, t):
        """s of t = eta' W / 2."""
        return 0.5 * ufl.ln((1.0 + t) / (1.0 - t))


class BoundedSlope(DirectSlope):
    """eta' W = 2u with the box |u| <= slope_bound on the dofs of u."""
    name = "bounded"
    variable, multiplier = "u", "mu_u"
    checks_striction_domain = False  # the box keeps every iterate inside
    snes_type = "vinewtonrsls"       # the box on u needs a variational-inequality Newton

    def __init__(self, bound):
        self.clip = self.bound = bound

    def eta_prime(self, fm):
        # eta' enters through 2u/W: the same P1 polynomial for k = 2, but bounded
        return 2.0 * fm.f["u"] / fm.c["ribbon.width"]

    def slope_of(self, fm):
        return fm.f["u"]

    def from_half_slope(self, t):
        return t

    def bounds(self, fm):
        """±slope_bound on the dofs of u, ±INFINITY elsewhere."""
        lower, upper = fem.Function(fm.W), fem.Function(fm.W)
        lower.x.array[:], upper.x.array[:] = -INFINITY, INFINITY
        dofs = fm.space.dofs("u")
        lower.x.array[dofs], upper.x.array[dofs] = -self.bound, self.bound
        return lower, upper

    def active_bound_dofs(self, fm, tol=1e-10):
        dofs = fm.space.dofs("u")
        return dofs[np.abs(fm.u.x.array[dofs]) >= self.bound - tol]


def slope_strategy(scene):
    """The strategy of mesh.eta_slope ('direct' for every model but Wunderlich's)."""
    wunderlich = scene.is_ribbon and scene.model == "wunderlich"
    name = scene.mesh.eta_slope if wunderlich else "direct"
    if name == "bounded":
        return BoundedSlope(scene.mesh.slope_bound)
    return {"direct": DirectSlope, "tanh": TanhSlope}[name]()
