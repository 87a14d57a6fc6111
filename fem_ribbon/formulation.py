"""The mixed function space and the single UFL Lagrangian of a ribbon (or rod).

Unknowns (eq:unknowns), with the reason for each space (degree k ≥ 1, N elements):

- x ∈ CG_k³, centre-line [m]; q ∈ CG_k⁴, quaternion of the frame: both need a derivative in L².
- R ∈ DG_{k−1}³, internal force [N], multiplier of x' = d3 (eq:adaptation).  d/dS maps
  CG_k (one end fixed) one-to-one onto DG_{k−1}, so this pair is inf–sup stable with constant 1.
- omega ∈ DG_{k−1}³, strains [1/m], and M ∈ DG_{k−1}³, internal moment in the material frame
  [N m], multiplier of omega = 2 Im(q̄ q')·d_i (eq:Frame1-bis).  Same argument: the strain map
  of a clamped frame is onto DG_{k−1}³.  At equilibrium M_i = ∂e/∂omega_i (rod).
- ribbon only: eta ∈ CG_k, the generatrix slope: the weak form of eq:equilibrium-repeat needs
  eta' in L², not eta'' (no Hermite element is needed); lam = (lambda_g, lambda_d) ∈ DG_{k−1}²,
  multipliers of the geodesic (eq:geodesicConstraint) and developability
  (eq:developabilityConstraint) constraints.  Stationarity in omega2, omega3 gives M2 = lambda_g,
  M3 = lambda_d and M1 = ∂e/∂omega1 − eta M3: eq:constit-final.  So the ribbon is the rod plus
  eta and two constraints, as the paper argues.
- model 'sadowsky_corrected' (Freddi et al.): the energy is a function of (omega1, omega3)
  only, so there is no eta and no developability constraint: a Kirchhoff rod with that
  energy and the geodesic constraint omega2 = kappa_g = 0, whose multiplier lam_g = M2 is in
  DG_{k−1} as lambda_g is for the ribbon (the strain map is onto DG_{k−1}³, so one component
  of it is onto DG_{k−1}).
- rho ∈ CG_1², only with pinned ends: point multipliers of the pin conditions, kept at zero away
  from the pinned vertices (dolfinx 0.5 has no global "Real" space).
- closed Wunderlich ribbons only: rho_eta ∈ CG_1 with sigma_eta ∈ DG_0 imposing rho_eta' = 0, a
  global constant multiplier of the seam condition eta(L) = (−1)^k eta(0); rho_phase ∈ CG_1,
  live at S = 0 only, the multiplier of the phase condition eta'(0) = 0 (the shift gauge).
- mesh.eta_slope = "tanh" (rectangular Wunderlich ribbons): s ∈ DG_{k−1} with eta' W = 2 tanh(s)
  imposed by mu_s ∈ DG_{k−1}; the energy uses f = s / tanh(s), so the energy is finite whatever
  Newton does, and the edge singularity |eta' W| → 2 is s → ∞.  The constraint is collocated at
  the k Gauss–Lobatto points of each element, not L²-projected: a projection of the saturating
  tanh(s) onto P_{k−1} overshoots (|eta' W| = 2.08 was measured next to a Möbius flat point, a
  striction line on the ribbon that the energy did not see).  For k = 2, eta' is linear between
  two collocated values inside (−2, 2), so the surface built from eta is valid everywhere.
- mesh.eta_slope = "bounded" (same ribbons): u ∈ DG_{k−1} with eta' W = 2u, collocated the
  same way, and the bounds |u| ≤ mesh.slope_bound < 1 on its dofs, which the SNES variational
  inequality solver (vinewtonrsls) keeps every iterate inside.  Why: towards the apex of a fan
  of generatrices through one edge point (the nearly flat triangles of a wide Möbius band)
  |eta' W| → 2; with s, d tanh/ds → 0 there and the Jacobian degenerates; with eta' itself a
  Newton step leaves the domain of the logarithm.  u is linear in eta' and the bound is a
  box on dofs: the active ones leave the Newton system, the others keep a well-posed one.
  For k = 2, eta' and 2u/W are the same P1 polynomial, so |eta' W| ≤ 2 slope_bound everywhere.

The norm of q is a gauge (the frame uses q/|q|); the term (k_ref/2)(|q|² − 1)² fixes it without
changing the solution, since nothing else depends on |q|.

Closure: q(L) = ±q(0) h with h the half-turns about d3.  Both signs close the frame; they
differ by a 2π turn, which changes Lk by one, so the sign is taken from the start's own
continuous quaternion (closure_sign).  A start with the other sign, or a sign jump inside it,
makes the CG quaternion pass through 0 in one element: a hidden 2π turn of the frame, at no
energy cost if the strain penalty is not integrated exactly (see the strain penalty below, and
Sampler.min_quaternion_norm, which flags it).
"""
import math

import numpy as np
import ufl
from petsc4py import PETSc

import basix
import dolfinx.fem as fem
import dolfinx.mesh

from . import compat, kinematics as kin, ops
from .energy import corrected_sadowsky_density, ribbon_energy_density, rod_energy_density
from .geometry import edge_functions, inverse_striction
from .units import nondimensional, scales_of

__all__ = ["Formulation", "START", "END"]

START, END = 1, 2  # facet tags of the two end vertices


def _vec(f, n):
    return tuple(f[i] for i in range(n))


def reference_quaternion(kappa_g, S):
    """Quaternion of the planar reference frame: D3 turns about E2 = e_z at rate kappa_g."""
    return kin.rotation_quaternion((0.0, 0.0, 1.0), kappa_g * S, np.cos, np.sin)


def reference_centreline(kappa_g, S):
    """X(S) of the planar reference configuration [m] (a straight line or a circular arc)."""
    S = np.asarray(S, dtype=float)
    if kappa_g == 0.0:
        return np.stack([S, 0 * S, 0 * S])
    return np.stack([np.sin(kappa_g * S) / kappa_g, (1 - np.cos(kappa_g * S)) / kappa_g, 0 * S])


def graded_vertices(n, L, centre, p):
    """n + 1 vertices on [0, L] crowded towards S = centre by the power p (p = 1: uniform).

    Each side of the centre maps xi in [0, 1] to distance (1 − (1 − xi)^p) from its end, so
    elements shrink like (1/n)^p at the centre: local refinement for a singular point.
    """
    if centre is None or p == 1.0:
        return None
    n_left = max(1, min(n - 1, int(round(n * centre / L))))
    xi_l = np.linspace(0.0, 1.0, n_left + 1)
    xi_r = np.linspace(0.0, 1.0, n - n_left + 1)
    left = centre * (1.0 - (1.0 - xi_l) ** p)
    right = centre + (L - centre) * xi_r ** p
    return np.concatenate([left, right[1:]])


def pin_rows(q_c, axis):
    """Two unit quaternions orthogonal to span{q_c, (0, axis) q_c}: the pin conditions."""
    basis = [np.array(q_c, float), np.array(kin.qmul((0.0,) + tuple(axis), q_c), float)]
    rows = []
    for e in np.eye(4):
        v = e.copy()
        for b in basis + rows:
            v -= np.dot(v, b) * b
        if np.linalg.norm(v) > 1e-8:
            rows.append(v / np.linalg.norm(v))
        if len(rows) == 2:
            break
    return rows


class Formulation:
    """Mesh, mixed space, Lagrangian, residual, Jacobian and boundary conditions of a scene."""

    def __init__(self, scene, comm):
        # the solve is dimensionless (fem_ribbon.units): lengths in L, stiffnesses in B; the
        # twin of a twin is itself, so a formulation's own scene may be passed back in
        self.scales = scales_of(scene)
        self.user_scene = scene
        self.scene = scene = nondimensional(scene, self.scales)
        self.comm = comm
        self.is_ribbon = scene.is_ribbon
        self.has_eta = scene.has_eta  # False for 'sadowsky_corrected' (a ribbon without eta)
        mesh_d = scene.mesh
        self.degree = k = mesh_d.degree
        self.length = L = scene.length
        self.mesh = compat.interval_mesh_3d(comm, mesh_d.elements, L,
                                            graded_vertices(mesh_d.elements, L,
                                                            mesh_d.refine_at, mesh_d.grading))
        self.kappa_g = scene.ribbon.geodesic_curvature if self.is_ribbon else 0.0
        self.pinned = [n for n, e in scene.ends.items() if e.type == "pinned"]
        self.closed = scene.closure.closed
        self.half_turns = scene.closure.half_turns
        self.closure_sign = 1.0  # q(L) = ±q(0) h: the sign the starting state has
        # Sadowsky's eta is algebraic: only Wunderlich's eta needs the seam condition
        self.seam_eta = self.closed and self.is_ribbon and scene.model == "wunderlich"
        # mesh.eta_slope = "tanh": eta' W = 2 tanh(s) with s an unknown, so |eta' W| < 2 always;
        # "bounded": eta' W = 2u with the box |u| <= slope_bound on the dofs of u
        wunderlich = self.is_ribbon and scene.model == "wunderlich"
        slope_mode = mesh_d.eta_slope if wunderlich else "direct"
        self.slope_variable = slope_mode == "tanh"
        self.slope_bounded = slope_mode == "bounded"
        self.slope_bound = mesh_d.slope_bound
        self._build_space(k)
        self._build_measures(k)
        self._build_constants()
        self.energy_density = self._energy_density()
        self.lagrangian = self._lagrangian()
        self.residual = self._residual()
        self.jacobian = ufl.derivative(self.residual, self.u, ufl.TrialFunction(self.W))
        self.newton_jacobian = self.jacobian + self._eta_shift()
        self._build_bcs()

    # -- spaces -----------------------------------------------------------------------------
    def _build_space(self, k):
        c = self.mesh.ufl_cell()
        cg = lambda n, d=k: ufl.VectorElement("Lagrange", c, d, dim=n)
        dg = lambda n: ufl.VectorElement("DG", c, k - 1, dim=n)
        fields = [("x", cg(3)), ("q", cg(4)), ("R", dg(3)), ("omega", dg(3)), ("M", dg(3))]
        if self.has_eta:
            fields += [("eta", ufl.FiniteElement("Lagrange", c, k)), ("lam", dg(2))]
        elif self.is_ribbon:  # sadowsky_corrected: the multiplier of omega2 = kappa_g only
            fields += [("lam_g", ufl.FiniteElement("DG", c, k - 1))]
        if self.slope_variable or self.slope_bounded:
            dg1 = ufl.FiniteElement("DG", c, k - 1)
            # s (or u) and the multiplier of eta' = 2 tanh(s)/W (or 2u/W)
            fields += [("s", dg1), ("mu_s", dg1)] if self.slope_variable else [("u", dg1), ("mu_u", dg1)]
        if self.pinned:
            fields += [("rho", cg(2, 1))]
        if self.seam_eta:
            # a global constant multiplier for eta(L) = ±eta(0): rho' = 0 is imposed by sigma
            fields += [("rho_eta", ufl.FiniteElement("Lagrange", c, 1)),
                       ("sigma_eta", ufl.FiniteElement("DG", c, 0))]
            # multiplier of the phase condition eta'(0) = 0, live at the start vertex only
            fields += [("rho_phase", ufl.FiniteElement("Lagrange", c, 1))]
        self.names = [n for n, _ in fields]
        self.W = fem.FunctionSpace(self.mesh, ufl.MixedElement([e for _, e in fields]))
        self.u = fem.Function(self.W, name="state")
        self.index = {n: i for i, n in enumerate(self.names)}
        self.f = dict(zip(self.names, ufl.split(self.u)))
        self.v = dict(zip(self.names, ufl.split(ufl.TestFunction(self.W))))

    def _build_measures(self, k):
        tdim = self.mesh.topology.dim
        self.mesh.topology.create_connectivity(tdim - 1, tdim)
        L = self.length
        facets, tags = [], []
        for tag, s in ((START, 0.0), (END, L)):
            f = dolfinx.mesh.locate_entities_boundary(self.mesh, 0, lambda x, s=s: np.isclose(x[0], s))
            facets.append(f)
            tags.append(np.full(len(f), tag, dtype=np.int32))
        facets = np.concatenate(facets).astype(np.int32)
        order = np.argsort(facets)
        self.facet_tags = dolfinx.mesh.meshtags(self.mesh, 0, facets[order],
                                                np.concatenate(tags)[order])
        # M·Omega(q) has a numerator of degree 5k − 2 over |q|⁴ ≈ 1: a rule of degree 5k integrates it
        # to well below the discretization error (3k+2 under-integrates and makes spurious modes).
        self.quadrature_degree = 5 * k
        md = {"quadrature_degree": self.quadrature_degree}
        self.dx = ufl.Measure("dx", domain=self.mesh, metadata=md)
        self.dx_nodes = ufl.Measure("dx", domain=self.mesh, metadata={
            "quadrature_rule": "GLL", "quadrature_degree": 2 * k - 1})
        # k Gauss–Lobatto points (exact to degree 2k − 3): as many as a P_{k−1} field has dofs
        self.dx_slope = ufl.Measure("dx", domain=self.mesh, metadata={
            "quadrature_rule": "GLL", "quadrature_degree": max(2 * k - 3, 1)})
        self.ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)

    def _build_constants(self):
        m = self.mesh
        sc = self.scene
        C = lambda v: fem.Constant(m, PETSc.ScalarType(v) if np.ndim(v) == 0
                                   else np.asarray(v, dtype=PETSc.ScalarType))
        self.c = {}
        if self.is_ribbon:
            r = sc.ribbon
            self.c["ribbon.width"] = C(r.width)
            self.c["ribbon.natural_curvature"] = C(r.natural_curvature)
            self.stiffness = r.bending_modulus * r.width  # D W [N m²] at the scene's width
        else:
            rod = sc.rod
            self.c["rod.natural_strains"] = C(rod.natural_strains)
            self.stiffness = rod.bending_stiffness[0]
        self.c["mesh.strain_penalty"] = C(sc.mesh.strain_penalty)
        self.c["relaxation.viscosity"] = C(0.0)  # nu of the proximal term (0: no term)
        self.c["solver.eta_shift"] = C(0.0)  # mu of the Newton matrix's eta shift (_eta_shift)
        self.anchor = fem.Function(self.W, name="anchor")  # u_k of the proximal term
        for name in ("start", "end"):
            e = sc.ends[name]
            self.c[f"{name}.force"] = C(e.force)
            self.c[f"{name}.moment"] = C(e.moment)

    # -- physics ----------------------------------------------------------------------------
    def _derivative(self, f):
        return f.dx(0)  # mesh laid along e_x: d/dx0 is d/dS

    def strains_of_frame(self):
        """Material strains 2 Im(q̄ q')·d_i computed from the frame."""
        q = _vec(self.f["q"], 4)
        qp = tuple(self._derivative(qi) for qi in q)
        return kin.material_strains(q, qp)

    def quaternion_gap(self):
        """UFL q' − ½ q ⊗ (0, Σ omega_i E_i): zero when the strains are the frame's (|q| const)."""
        q = _vec(self.f["q"], 4)
        omega = self.f["omega"]
        spin = (0.0,) + tuple(sum(omega[i] * kin.E[i][j] for i in range(3)) for j in range(3))
        rhs = kin.qmul(q, spin)
        return ufl.as_vector([self._derivative(q[j]) - 0.5 * rhs[j] for j in range(4)])

    def directors(self):
        """UFL directors (d1, d2, d3) as 3-vectors."""
        return tuple(ufl.as_vector(d) for d in kin.directors(_vec(self.f["q"], 4)))

    def _energy_density(self):
        omega = self.f["omega"]
        if self.is_ribbon and not self.has_eta:  # sadowsky_corrected: e(omega1, omega3)
            return corrected_sadowsky_density(omega[0], omega[2], self.stiffness_form(), ops.UFL)
        if self.is_ribbon:
            r = self.scene.ribbon
            eta = self.f["eta"]
            Kr = self.c["ribbon.natural_curvature"]
            # "bounded": eta' enters through 2u/W, the same P1 polynomial for k = 2, but bounded
            eta_prime = (2.0 * self.f["u"] / self.c["ribbon.width"] if self.slope_bounded
                         else self._derivative(eta))
            return ribbon_energy_density(self.scene.model, omega[0], eta, eta_prime,
                                         r.bending_modulus, self.c["ribbon.width"],
                                         self.kappa_g, (Kr[0], Kr[1], Kr[2]),
                                         r.poisson_ratio, ops.UFL,
                                         slope=self.f["s"] if self.slope_variable else None)
        rod = self.scene.rod
        B = tuple(rod.bending_stiffness) + (rod.twisting_stiffness,)
        wr = self.c["rod.natural_strains"]
        return rod_energy_density(_vec(omega, 3), B, (wr[0], wr[1], wr[2]))

    def _lagrangian(self):
        f, dx, ds = self.f, self.dx, self.ds
        x, q, R, omega, M = f["x"], f["q"], f["R"], f["omega"], f["M"]
        xp = ufl.as_vector([self._derivative(x[i]) for i in range(3)])
        d3 = self.directors()[2]
        Omega = ufl.as_vector(self.strains_of_frame())
        gauge = 0.5 * self.stiffness / self.length**2 * (ufl.dot(q, q) - 1.0) ** 2
        density = self.energy_density + ufl.dot(M, Omega - omega) + ufl.dot(R, xp - d3)
        # M only sees the DG_{k−1} moments of Omega − omega: the frame could rotate inside an
        # element (Omega − omega orthogonal to DG_{k−1}) at no cost, which an energy descent
        # finds (a band "closes" with U below Fenchel's 2π).  This consistent penalty, zero
        # for exact strains and O(h^2k) on smooth discrete solutions, charges that motion.
        # It is written on the quaternion ODE q' = ½ q (0, omega), 2|q' − ½ q omega|² ≈
        # ½|Omega(q) − omega|² at |q| = 1, because that is a polynomial, integrated exactly:
        # the rational Omega(q) = 2 Im(q̄ q')/|q|² is not, and a CG q that passes through 0
        # between quadrature points (a hidden 2π turn of the frame, measured on a Möbius band)
        # went unseen.  Scaled by the current D W: a width ramp keeps its relative weight.
        beta = self.c["mesh.strain_penalty"] * self.stiffness_form()
        gap = self.quaternion_gap()
        density += 2.0 * beta * ufl.dot(gap, gap)
        if self.is_ribbon and not self.has_eta:
            density += f["lam_g"] * (omega[1] - self.kappa_g)  # −lambda_g C_g only
        if self.has_eta:
            lam, eta = f["lam"], f["eta"]
            # −lambda_g C_g − lambda_d C_d with C_g = kappa_g − omega2, C_d = eta omega1 − omega3
            density += lam[0] * (omega[1] - self.kappa_g) + lam[1] * (omega[2] - eta * omega[0])
        # the gauge acts at the Lagrange nodes only (GLL points): between nodes a CG_k q cannot
        # keep |q| = 1 under rotation, and penalising it there would lock the rotations
        lag = density * dx + gauge * self.dx_nodes + self._proximal_term()
        if self.slope_variable:  # collocated at the GLL points: see the module docstring
            gap = self._derivative(f["eta"]) - 2.0 / self.c["ribbon.width"] * ufl.tanh(f["s"])
            lag += f["mu_s"] * gap * self.dx_slope
        if self.slope_bounded:
            gap = self._derivative(f["eta"]) - 2.0 / self.c["ribbon.width"] * f["u"]
            lag += f["mu_u"] * gap * self.dx_slope
        if self.seam_eta:
            rho, sigma, eta = f["rho_eta"], f["sigma_eta"], f["eta"]
            parity = (-1.0) ** self.half_turns  # eta changes sign with d1 for odd half-turns
            lag += rho * eta * ds(END) - parity * rho * eta * ds(START)
            lag += sigma * self._derivative(rho) * dx
            # Sliding the band along itself (a shift of the arc-length origin, re-posed at the
            # clamp) costs no energy: a zero mode.  eta'(0) = 0 fixes it by putting the seam at
            # an extremum of eta, e.g. a point of the two-fold symmetry axis.  At a solution the
            # multiplier vanishes (the shift is a symmetry), so the equilibrium is unchanged.
            lag += f["rho_phase"] * self._derivative(eta) * ds(START)
        for name, tag in (("start", START), ("end", END)):
            lag -= ufl.dot(self.c[f"{name}.force"], x) * ds(tag)  # dead force potential
        if self.pinned:
            rho = f["rho"]
            self.pin_constants = {}
            for name in self.pinned:
                tag = START if name == "start" else END
                S0 = 0.0 if name == "start" else self.length
                rows = pin_rows(reference_quaternion(self.kappa_g, S0), self.scene.ends[name].pin_axis)
                b = [fem.Constant(self.mesh, np.asarray(r, dtype=PETSc.ScalarType)) for r in rows]
                lag += (rho[0] * ufl.dot(b[0], q) + rho[1] * ufl.dot(b[1], q)) * ds(tag)
        return lag

    def stiffness_form(self):
        """D W (ribbon, with the current width Constant) or B1 (rod) [N m²], as UFL."""
        if self.is_ribbon:
            return self.scene.ribbon.bending_modulus * self.c["ribbon.width"]
        return self.stiffness

    def current_stiffness(self):
        """D W at the current width (ribbon) or B1 (rod) [N m²]: the energy normalization."""
        if self.is_ribbon:
            return self.scene.ribbon.bending_modulus * float(self.c["ribbon.width"].value)
        return self.stiffness

    def _proximal_term(self):
        """(c/2) |u − u_anchor|² on x/L, q and eta, in units of stiffness/L² (c = 0: no term).

        A viscous pull towards an anchor state: proximal-point steps (anchor = last state,
        c decreasing) descend the energy on the constraint manifold, which Newton alone does
        not do from a far start.  At c = 0 the equilibrium is untouched.
        """
        a = dict(zip(self.names, ufl.split(self.anchor)))
        dist = ufl.dot(self.f["x"] - a["x"], self.f["x"] - a["x"]) / self.length**2
        dist += ufl.dot(self.f["q"] - a["q"], self.f["q"] - a["q"])
        if self.has_eta:
            dist += (self.f["eta"] - a["eta"]) ** 2
        return 0.5 * self.c["relaxation.viscosity"] * self.stiffness / self.length**2 * dist * self.dx

    def _eta_shift(self):
        """mu ∫ eta_trial eta_test dS: a Levenberg–Marquardt shift of the eta block, for the
        Newton matrix only (the residual, and so every equilibrium, is untouched).

        Where omega1 = 0 (a flat start, an inflection point, a moment-free end, pure bending
        turned into pure twist) the ribbon energy does not depend on eta or eta' at all:
        e ∝ omega1² and the multiplier term lambda_d eta omega1 vanishes with lambda_d = 0.  The
        generatrix direction of a flat strip is undetermined, so the eta rows of the Jacobian are
        zero and every Newton matrix from a flat state is singular.  Regularising the energy
        instead (a small eta'² or eta² term) would move the solution; the shift only changes
        the step: a flat part keeps the eta it has, and as soon as omega1 ≠ 0 the eta equation
        takes over.  The solver sets mu ∝ |F| (NonlinearSolver._J), which vanishes at
        convergence, so Newton keeps its quadratic rate where the eta block is regular
        (Yamashita and Fukushima's choice for Levenberg–Marquardt).  The rod has no eta.
        """
        if not (self.is_ribbon and "eta" in self.index):
            return 0
        trial = ufl.split(ufl.TrialFunction(self.W))[self.index["eta"]]
        shift = self.c["solver.eta_shift"] * self.stiffness / self.length**2
        return shift * trial * self.v["eta"] * self.dx

    def _residual(self):
        F = ufl.derivative(self.lagrangian, self.u, ufl.TestFunction(self.W))
        q = _vec(self.f["q"], 4)
        psi = ufl.as_vector(kin.virtual_rotation(q, _vec(self.v["q"], 4)))
        for name, tag in (("start", START), ("end", END)):
            # a dead moment is not conservative for finite rotations: add its virtual work
            F -= ufl.dot(self.c[f"{name}.moment"], psi) * self.ds(tag)
        return F

    def striction_margin(self):
        """UFL min(1 − A V+, 1 − A V-): must stay > 0 (striction line off the ribbon).

        From eta itself, also with the slope variable s: the surface is built from eta."""
        eta = self.f["eta"]
        A = inverse_striction(eta, self._derivative(eta), self.kappa_g)
        Vm, Vp = edge_functions(eta, self.c["ribbon.width"], self.kappa_g, ops.UFL)
        return ufl.min_value(1.0 - A * Vp, 1.0 - A * Vm)

    def variable_bounds(self):
        """(lower, upper) Functions on W for a variational-inequality solve, or None: ±slope_bound
        on the dofs of u, ±1e20 (PETSc's infinity for SNES VI) elsewhere."""
        if not self.slope_bounded:
            return None
        lower, upper = fem.Function(self.W), fem.Function(self.W)
        lower.x.array[:], upper.x.array[:] = -1e20, 1e20
        dofs = self._field_dofs("u")
        lower.x.array[dofs], upper.x.array[dofs] = -self.slope_bound, self.slope_bound
        return lower, upper

    def active_bound_dofs(self, tol=1e-10):
        """Dofs of u at their bound: fixed for the second-order (stability) check."""
        if not self.slope_bounded:
            return np.zeros(0, dtype=np.int32)
        dofs = self._field_dofs("u")
        return dofs[np.abs(self.u.x.array[dofs]) >= self.slope_bound - tol]

    def _field_dofs(self, name):
        """Indices in the mixed space of one field's dofs."""
        return np.asarray(compat.collapse(self.W.sub(self.index[name]))[1])

    # -- boundary conditions ----------------------------------------------------------------
    def _sub(self, name):
        sub = self.W.sub(self.index[name])
        return sub, compat.collapse(sub)[0]

    def _build_bcs(self):
        self.bc_values = {}
        self.bcs = []
        for name in ("start", "end"):
            e = self.scene.ends[name]
            S0 = 0.0 if name == "start" else self.length
            if e.type == "free" and not (self.closed and name == "end"):
                continue
            self._add_bc(f"{name}.x", "x", S0)
            if self.closed and name == "end":
                # with the start clamped (the gauge), closure is the end clamped at the start's
                # pose turned by half_turns * pi about d3: x(L) = x(0), q(L) = ±q(0) h
                self._add_bc("end.q", "q", S0)
                continue
            if e.type == "clamped":
                self._add_bc(f"{name}.q", "q", S0)
            if self.has_eta and e.eta != "natural":
                self._add_bc(f"{name}.eta", "eta", S0, value=e.eta)
        if self.pinned:
            self._zero_away_from("rho", [0.0 if n == "start" else self.length for n in self.pinned])
        if self.seam_eta:
            self._zero_away_from("rho_phase", [0.0])
        self.set_boundary_values({})

    def _zero_away_from(self, field, positions):
        """Dirichlet zero on every dof of a point-multiplier field except those at `positions`."""
        sub, V = self._sub(field)
        keep = np.concatenate([compat.locate_dofs_at(sub, V, S0)[1] for S0 in positions])
        n_local = V.dofmap.index_map.size_local + V.dofmap.index_map.num_ghosts
        all_dofs = np.arange(n_local * V.dofmap.index_map_bs, dtype=np.int32)
        collapsed = np.setdiff1d(all_dofs, keep)
        parent = np.asarray(compat.collapse(sub)[1], dtype=np.int32)[collapsed]
        zero = fem.Function(V)
        self.bcs.append(fem.dirichletbc(zero, [parent, collapsed], sub))

    def _add_bc(self, key, field, S0, value=None):
        sub, V = self._sub(field)
        g = fem.Function(V)
        dofs = compat.locate_dofs_at(sub, V, S0)
        self.bc_values[key] = (g, field, S0, value)
        self.bcs.append(fem.dirichletbc(g, dofs, sub))

    def end_state(self, name, params):
        """Prescribed (position, quaternion) of a supported end under ramp values `params`."""
        if self.closed and name == "end":
            X0, q0 = self.end_state("start", params)
            k = self.half_turns
            h = (np.cos(0.5 * np.pi * k),) + tuple(np.sin(0.5 * np.pi * k) * np.asarray(kin.E[2]))
            return X0, self.closure_sign * np.asarray(kin.qmul(tuple(q0), h), float)
        e = self.scene.ends[name]
        S0 = 0.0 if name == "start" else self.length
        disp = np.asarray(params.get(f"{name}.displacement", e.displacement), float)
        angle = float(np.ravel(params.get(f"{name}.rotation_angle", e.rotation_angle))[0])
        X0 = reference_centreline(self.kappa_g, S0).ravel() + disp
        q0 = kin.qmul(kin.rotation_quaternion(e.rotation_axis, angle),
                      reference_quaternion(self.kappa_g, S0))
        return X0, np.asarray(q0, float)

    def set_boundary_values(self, params):
        """Update Dirichlet values and load constants for ramp values `params`."""
        self._params = dict(params)
        for key, (g, field, S0, value) in self.bc_values.items():
            name = key.split(".")[0]
            X0, q0 = self.end_state(name, params)
            v = {"x": X0, "q": q0}.get(field, params.get(key, value))
            v = np.atleast_1d(np.asarray(v, dtype=float))
            g.interpolate(lambda x, v=v: np.tile(v[:, None], (1, x.shape[1])) if len(v) > 1
                          else np.full(x.shape[1], v[0]))
        for key, value in params.items():
            if key in self.c:
                self.c[key].value = np.asarray(value, dtype=float).reshape(self.c[key].value.shape)

    # -- initial state ----------------------------------------------------------------------
    def set_reference_state(self):
        """Start from the reference configuration, plus the scene's rotation perturbation."""
        init = self.scene.initial
        L, kg = self.length, self.kappa_g
        eps, axis, mode = init.perturbation, init.perturbation_axis, init.perturbation_mode
        shape = np.cos if init.perturbation_shape == "cos" else np.sin

        helix = np.asarray(init.helix_strains, float)
        Omega = sum(w * np.asarray(e) for w, e in zip(helix, kin.E))
        rate = np.linalg.norm(Omega)

        def frame(S):
            if init.shape == "helix":  # constant material strains: q = exp(S Omega / 2)
                qr = kin.rotation_quaternion(Omega / rate, rate * S, np.cos, np.sin)
            else:
                qr = reference_quaternion(kg, S)
            qp = kin.rotation_quaternion(axis, eps * shape(mode * np.pi * S / L), np.cos, np.sin)
            return kin.qmul(qp, qr)

        self.set_frame_state(frame, init.eta)

    def set_frame_state(self, frame, eta=0.0):
        """Start from a frame S -> quaternion (numpy), x = ∫ d3 from x(0) = 0, and eta (a
        constant or a function of S).

        The strains are set to those of the frame; a closed ribbon keeps the quaternion sign
        the frame has at S = L.
        """
        L = self.length
        S_fine = np.linspace(0.0, L, 4001)
        d3 = np.array(kin.rotate(frame(S_fine), kin.E[2]))
        x_fine = np.concatenate([np.zeros((3, 1)), np.cumsum(0.5 * (d3[:, 1:] + d3[:, :-1])
                                 * np.diff(S_fine), axis=1)], axis=1)
        self.u.x.array[:] = 0.0
        self._interp("x", lambda p: np.array([np.interp(p[0], S_fine, xi) for xi in x_fine]))
        self._interp("q", lambda p: np.array(frame(p[0])))
        if self.has_eta:
            self._interp("eta", lambda p: np.broadcast_to(eta(p[0]) if callable(eta) else eta,
                                                          p.shape[1:]).copy())
        self.u.x.scatter_forward()
        self.project_strains()
        self.project_slope()
        if self.closed:
            self.closure_sign = 1.0
            _, q_end = self.end_state("end", self._params)
            self.closure_sign = 1.0 if np.dot(q_end, np.asarray(frame(L), float)) >= 0 else -1.0
            self.set_boundary_values(self._params)

    def project_strains(self):
        """Set the strain unknowns to the strains of the current frame (interpolated)."""
        sub, V = self._sub("omega")
        expr = fem.Expression(ufl.as_vector(self.strains_of_frame()),
                              compat.interpolation_points(V))
        tmp = fem.Function(V)
        tmp.interpolate(expr)
        self.u.x.array[np.asarray(compat.collapse(sub)[1])] = tmp.x.array
        self.u.x.scatter_forward()

    def interpolate_from(self, other):
        """Take every field of another formulation of the same scene shape (e.g. a coarser mesh)
        by point evaluation: the start of a finer solve, or of a different degree."""
        for name in self.names:
            if name not in other.index:
                continue
            src = other.u.sub(other.index[name]).collapse()
            shape = src.ufl_shape

            def values(p, src=src, shape=shape):
                # the points come cell by cell; nudged towards their cell's middle, a point on a
                # coarse vertex takes the value from the side of its own cell (DG fields jump)
                n_cells = self.mesh.topology.index_map(1).size_local + self.mesh.topology.index_map(1).num_ghosts
                P = p.reshape(3, n_cells, -1)
                P = P + 1e-8 * (P.mean(axis=2, keepdims=True) - P)
                v = compat.eval_at_points(src, P.reshape(3, -1).T)
                return v.reshape(p.shape[1], -1).T if shape else v.reshape(-1)
            self._interp(name, values)
        self.u.x.scatter_forward()
        self.closure_sign = other.closure_sign
        self.set_boundary_values(other._params)

    def project_slope(self):
        """Set s = artanh(eta' W / 2) (or u = eta' W / 2) of the current eta, clipped inside
        (−1, 1) (or the bound)."""
        if not (self.slope_variable or self.slope_bounded):
            return
        name = "s" if self.slope_variable else "u"
        sub, V = self._sub(name)
        b = self.slope_bound if self.slope_bounded else 0.999
        t = ufl.max_value(ufl.min_value(0.5 * self.c["ribbon.width"] * self._derivative(self.f["eta"]),
                                        b), -b)
        expr = fem.Expression(0.5 * ufl.ln((1.0 + t) / (1.0 - t)) if self.slope_variable else t,
                              compat.interpolation_points(V))
        tmp = fem.Function(V)
        tmp.interpolate(expr)
        self.u.x.array[np.asarray(compat.collapse(sub)[1])] = tmp.x.array
        self.u.x.scatter_forward()

    def _interp(self, field, fn):
        sub, V = self._sub(field)
        tmp = fem.Function(V)
        tmp.interpolate(fn)
        dofs = compat.collapse(sub)[1]
        self.u.x.array[np.asarray(dofs)] = tmp.x.array
