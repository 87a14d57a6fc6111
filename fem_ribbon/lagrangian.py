"""The Lagrangian of a ribbon (or rod) as a sum of named terms.

`terms(fm)` returns {name: UFL form} in a fixed order; Formulation.lagrangian is their sum.
Every multiplier term is −lambda C for a constraint C = 0, so stationarity in the multiplier
is the constraint and stationarity in the primal fields is equilibrium (eq:constit-final).
"""
import numpy as np
import ufl
from petsc4py import PETSc

import dolfinx.fem as fem

from .ends import END, START

__all__ = ["terms"]


def elastic_energy(fm):
    """∫ e dS, the energy of the model."""
    return fm.energy_density * fm.dx


def frame_constraint(fm):
    """M·(Omega(q) − omega): the strains are the frame's (eq:Frame1-bis)."""
    Omega = ufl.as_vector(fm.strains_of_frame())
    return ufl.dot(fm.f["M"], Omega - fm.f["omega"]) * fm.dx


def position_constraint(fm):
    """R·(x' − d3): the centre-line is inextensible and the frame adapted (eq:adaptation)."""
    x = fm.f["x"]
    xp = ufl.as_vector([fm.derivative(x[i]) for i in range(3)])
    return ufl.dot(fm.f["R"], xp - fm.directors()[2]) * fm.dx


def gauge(fm):
    """(k_ref/2)(|q|² − 1)² at the Lagrange nodes: fixes the norm of q, a gauge."""
    # the norm of q is a gauge (the frame uses q/|q|): this term fixes it without changing the
    # solution, since nothing else depends on |q|.  It acts at the Lagrange nodes only (GLL
    # points): between nodes a CG_k q cannot keep |q| = 1 under rotation, and penalising it
    # there would lock the rotations
    q = fm.f["q"]
    return 0.5 * fm.force_scale * (ufl.dot(q, q) - 1.0) ** 2 * fm.dx_nodes


def strain_penalty(fm):
    """2 beta |q' − ½ q omega|², beta = mesh.strain_penalty times the current D W."""
    # M only sees the DG_{k−1} moments of Omega − omega: the frame could rotate inside an
    # element (Omega − omega orthogonal to DG_{k−1}) at no cost, which an energy descent
    # finds (a band "closes" with U below Fenchel's 2π).  This consistent penalty, zero
    # for exact strains and O(h^2k) on smooth discrete solutions, charges that motion.
    # It is written on the quaternion ODE q' = ½ q (0, omega), 2|q' − ½ q omega|² ≈
    # ½|Omega(q) − omega|² at |q| = 1, because that is a polynomial, integrated exactly:
    # the rational Omega(q) = 2 Im(q̄ q')/|q|² is not, and a CG q that passes through 0
    # between quadrature points (a hidden 2π turn of the frame) would go unseen.  Scaled by
    # the current D W: a width ramp keeps its relative weight.
    beta = fm.c["mesh.strain_penalty"] * fm.stiffness_form()
    gap = fm.quaternion_gap()
    return 2.0 * beta * ufl.dot(gap, gap) * fm.dx


def ribbon_constraints(fm):
    """−lambda_g C_g − lambda_d C_d with C_g = kappa_g − omega2, C_d = eta omega1 − omega3."""
    f, omega = fm.f, fm.f["omega"]
    if not fm.is_ribbon:
        return None
    if fm.angle:  # omega1 = mu cos²theta, omega3 = mu sin theta cos theta (mesh.eta_variable)
        lam, mu, theta = f["lam"], f["mu"], f["theta"]
        c, s = ufl.cos(theta), ufl.sin(theta)
        return (lam[0] * (omega[1] - fm.kappa_g_form) + lam[1] * (omega[0] - mu * c * c)
                + lam[2] * (omega[2] - mu * s * c)) * fm.dx
    if not fm.has_eta:  # sadowsky_corrected: −lambda_g C_g only
        return f["lam_g"] * (omega[1] - fm.kappa_g_form) * fm.dx
    lam, eta = f["lam"], f["eta"]
    # tested against DG_{k-1} (an L² projection), not collocated: collocating omega3 = eta
    # omega1 at the Gauss-Lobatto points adds a mesh-dependent soft mode to an arch whose
    # spectrum the projection converges (benchmarks/results/korte_inflection.md)
    return (lam[0] * (omega[1] - fm.kappa_g_form) + lam[1] * (omega[2] - eta * omega[0])) * fm.dx


def proximal(fm):
    """(c/2) |u − u_anchor|² on x/L, q and eta, in units of stiffness/L² (c = 0: no term).

    A viscous pull towards an anchor state: proximal-point steps (anchor = last state,
    c decreasing) descend the energy on the constraint manifold, which Newton alone does
    not do from a far start.  At c = 0 the equilibrium is untouched.
    """
    f, a = fm.f, fm.space.split(fm.anchor)
    dist = ufl.dot(f["x"] - a["x"], f["x"] - a["x"]) / fm.c["units.length"] ** 2
    dist += ufl.dot(f["q"] - a["q"], f["q"] - a["q"])
    if fm.has_eta:
        dist += (f["eta"] - a["eta"]) ** 2
    if fm.angle:
        dist += (f["theta"] - a["theta"]) ** 2
    return 0.5 * fm.c["relaxation.viscosity"] * fm.force_scale * dist * fm.dx


def slope_constraint(fm):
    """The constraint of the slope strategy (mesh.eta_slope), collocated: see fem_ribbon.slope."""
    return fm.slope.constraint(fm)


def seam(fm):
    """rho_eta (eta(L) − (−1)^k eta(0)) with rho_eta' = 0: eta continues across a closed seam."""
    if not fm.seam_eta:
        return None
    f = fm.f
    rho, sigma, eta = f["rho_eta"], f["sigma_eta"], f["eta"]
    parity = (-1.0) ** fm.half_turns  # eta changes sign with d1 for odd half-turns
    return (rho * eta * fm.ds(END) - parity * rho * eta * fm.ds(START)
            + sigma * fm.derivative(rho) * fm.dx)


def phase(fm):
    """rho_phase eta'(0): the shift gauge of a closed band."""
    # Sliding the band along itself (a shift of the arc-length origin, re-posed at the
    # clamp) costs no energy: a zero mode.  eta'(0) = 0 fixes it by putting the seam at
    # an extremum of eta, e.g. a point of the two-fold symmetry axis.  At a solution the
    # multiplier vanishes (the shift is a symmetry), so the equilibrium is unchanged.
    if not fm.seam_eta:
        return None
    return fm.f["rho_phase"] * fm.derivative(fm.f["eta"]) * fm.ds(START)


def dead_loads(fm):
    """−F·x at both ends: the potential of the dead forces (dead moments: Formulation._residual)."""
    x = fm.f["x"]
    return sum(-ufl.dot(fm.c[f"{name}.force"], x) * fm.ds(tag)
               for name, tag in (("start", START), ("end", END)))


def pins(fm):
    """rho·(b1·q, b2·q) at each pinned end: the end turns about its pin axis only."""
    if not fm.ends.pinned:
        return None
    rho, q = fm.f["rho"], fm.f["q"]
    out = 0
    for name in fm.ends.pinned:
        b = [fem.Constant(fm.mesh, np.asarray(r, dtype=PETSc.ScalarType))
             for r in fm.ends.pin_rows(name)]
        out += (rho[0] * ufl.dot(b[0], q) + rho[1] * ufl.dot(b[1], q)) * fm.ds(
            START if name == "start" else END)
    return out


TERMS = (elastic_energy, frame_constraint, position_constraint, strain_penalty,
         ribbon_constraints, gauge, proximal, slope_constraint, seam, phase, dead_loads, pins)


def terms(fm):
    """{name: form} of the terms the formulation has, in order."""
    out = {}
    for term in TERMS:
        form = term(fm)
        if form is not None:
            out[term.__name__] = form
    return out
