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
- mesh.eta_variable = "angle" (Sadowsky's limit only): theta ∈ CG_k, the angle of the
  generatrix from d1 (eta = tan theta), and mu ∈ DG_{k−1}, with omega1 = mu cos²theta,
  omega3 = mu sin theta cos theta: developability holds identically and e = (D W/2) mu², which
  stays regular where the generatrix turns through the tangent (eta = ±inf, cos theta = 0).
  lam = (lambda_g, lambda_1, lambda_3) ∈ DG_{k−1}³ are the multipliers of omega2 = kappa_g and
  of the two strain relations; stationarity in omega gives M = (lambda_1, lambda_g, lambda_3).
- mesh.eta_slope = "tanh" or "bounded" (rectangular Wunderlich ribbons): a slope variable s or
  u ∈ DG_{k−1} and its multiplier, collocated at the Gauss–Lobatto points: fem_ribbon.slope.
- rho ∈ CG_1², only with pinned ends: point multipliers of the pin conditions (fem_ribbon.ends).
- closed Wunderlich ribbons only: rho_eta ∈ CG_1 with sigma_eta ∈ DG_0 imposing rho_eta' = 0, a
  global constant multiplier of the seam condition eta(L) = (−1)^k eta(0); rho_phase ∈ CG_1,
  live at S = 0 only, the multiplier of the phase condition eta'(0) = 0 (the shift gauge).

The Lagrangian is the sum of the named terms of fem_ribbon.lagrangian; the ends, their
conditions and the closure are fem_ribbon.ends; the starting states are fem_ribbon.starts.
"""
import numpy as np
import ufl
from petsc4py import PETSc

import dolfinx.fem as fem
import dolfinx.mesh

from . import compat, kinematics as kin, lagrangian, ops, starts
from .ends import END, START, Ends
from .energy import corrected_sadowsky_density, ribbon_energy_density, rod_energy_density
from . import profile as prof
from .edges import edge_discriminant, general_edge_functions
from .geometry import edge_functions, inverse_striction
from .reference_curve import ReferenceCurve
from .slope import slope_strategy
from .spaces import MixedSpace
from .units import nondimensional, scales_of

__all__ = ["Formulation", "graded_vertices", "end_graded_vertices", "shape_key", "RETARGETABLE",
           "START", "END"]


def _vec(f, n):
    return tuple(f[i] for i in range(n))


def end_graded_vertices(n, L, p):
    """n + 1 vertices on [0, L] crowded towards both ends by the power p (p = 1: uniform).

    Each half maps xi in [0, 1] to (L/2) xi^p from its end, so the end elements shrink like
    (1/n)^p: local refinement for a boundary layer (eta at a clamp, where eta = 0 is held).
    """
    if p == 1.0:
        return None
    xi = np.linspace(-1.0, 1.0, n + 1)
    return 0.5 * L * (1.0 + np.sign(xi) * (1.0 - (1.0 - np.abs(xi)) ** p))


def graded_vertices(n, L, centre, p):
    """n + 1 vertices on [0, L] crowded towards S = centre, or towards each S of a strictly
    increasing sequence `centre`, by the power p (p = 1: uniform).

    The centres cut [0, L] into pieces, which get elements in proportion to their lengths (at
    least one each).  An end piece maps xi in [0, 1] to distance (1 − (1 − xi)^p) from its end,
    a piece between two centres is graded towards both as end_graded_vertices grades [0, L], so
    elements shrink like (1/n)^p at each centre: local refinement for singular points.
    """
    if centre is None or p == 1.0:
        return None
    centres = [float(c) for c in np.atleast_1d(centre)]
    cuts = _piece_cuts(n, L, centres)
    xi_l = np.linspace(0.0, 1.0, cuts[0] + 1)
    xi_r = np.linspace(0.0, 1.0, n - cuts[-1] + 1)
    left = centres[0] * (1.0 - (1.0 - xi_l) ** p)
    right = centres[-1] + (L - centres[-1]) * xi_r ** p
    inner = [_between(a, b, m, p) for a, b, m in zip(centres[:-1], centres[1:], np.diff(cuts))]
    return np.concatenate([left, *inner, right[1:]])


def _between(a, b, m, p):
    """The m vertices after a, up to b itself, of m elements on [a, b] graded towards both."""
    v = a + end_graded_vertices(m, b - a, p)[1:]
    v[-1] = b  # the centre itself, not a + (b − a)
    return v


def _piece_cuts(n, L, centres):
    """The element index of each centre: round(n S / L), shifted so every piece between 0, the
    centres and L keeps at least one element (needs n > len(centres))."""
    k = len(centres)
    if n <= k:
        raise ValueError(f"{n} elements cannot grade towards {k} centres: need more than {k}")
    cuts = [int(round(n * c / L)) for c in centres]
    for j in range(k):  # at least one element before each centre ...
        cuts[j] = max(cuts[j], (cuts[j - 1] if j else 0) + 1)
    for j in reversed(range(k)):  # ... and after it
        cuts[j] = min(cuts[j], (cuts[j + 1] if j + 1 < k else n) - 1)
    return cuts


def _sum_forms(forms):
    """sum(forms) as one ufl.Form of all their integrals (zeros skipped): the same form (Form +
    Form concatenates the integrals, and the Form sorts them stably), without the intermediate
    Forms, each of which walks every integrand so far (UFL's constants of a form)."""
    return ufl.Form([itg for form in forms if not _is_zero(form) for itg in form.integrals()])


def _is_zero(form):
    """The 0 a term without a form is (Form + 0 is the Form)."""
    return not isinstance(form, ufl.Form) and form == 0


def _vertices(m, L):
    """The mesh's vertices for the scene's [mesh] table m (None: uniform)."""
    if m.end_grading != 1.0:  # scene_rules refuses it together with a grading at refine_at
        return end_graded_vertices(m.elements, L, m.end_grading)
    return graded_vertices(m.elements, L, m.refine_at, m.grading)


# Scene keys whose values live in Constants (Formulation.c): scenes that differ only in these,
# and in what is read at solve time, share one set of compiled forms (Formulation.retarget).
RETARGETABLE = {
    "ribbon": ("length", "width", "bending_modulus", "youngs_modulus", "thickness",
               "poisson_ratio", "natural_curvature"),
    "rod": ("bending_stiffness", "twisting_stiffness", "natural_strains"),
    "mesh": ("strain_penalty",),
    # read by Ends.state at every set_values, or Constants (force, moment)
    "end": ("force", "moment", "displacement", "rotation_angle", "rotation_axis"),
}
# tables the formulation does not build from (read at solve time, or by the solver's key)
_READ_AT_SOLVE_TIME = ("load", "initial", "output", "continuation", "relaxation", "source")


def shape_key(twin):
    """What fixes a formulation's forms, mesh and space: the dimensionless scene without the
    RETARGETABLE values and the tables read at solve time."""
    d = twin.as_dict()
    for table in _READ_AT_SOLVE_TIME:
        d.pop(table, None)
    for table, keys in RETARGETABLE.items():
        for name in (("start", "end") if table == "end" else (table,)):
            for k in keys:
                d.get(name, {}).pop(k, None)
    return d


def _constant_values(twin):
    """{Formulation.c key: value} of a dimensionless scene, for the scene-valued Constants."""
    out = {"mesh.strain_penalty": twin.mesh.strain_penalty}
    if twin.is_ribbon:
        r = twin.ribbon
        out.update({"ribbon.width": r.width, "ribbon.natural_curvature": r.natural_curvature,
                    "ribbon.bending_modulus": r.bending_modulus,
                    "ribbon.poisson_ratio": r.poisson_ratio})
    else:
        r = twin.rod
        out.update({"rod.natural_strains": r.natural_strains,
                    "rod.bending_stiffness": r.bending_stiffness,
                    "rod.twisting_stiffness": r.twisting_stiffness})
    for name, e in twin.ends.items():
        out[f"{name}.force"], out[f"{name}.moment"] = e.force, e.moment
    return out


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
        self.angle = scene.has_angle  # theta and mu instead of eta (mesh.eta_variable)
        m = scene.mesh
        self.degree = k = m.degree
        self.length = L = scene.length
        self.mesh = compat.interval_mesh_3d(comm, m.elements, L, _vertices(m, L))
        # kappa_g: a float for a constant curvature (the reference frame's closed forms), None
        # for a table; the forms see kappa_g_form (fem_ribbon.edges for general ribbons)
        kg = scene.ribbon.geodesic_curvature if self.is_ribbon else 0.0
        self.kappa_g = None if isinstance(kg, tuple) else kg
        self.reference = ReferenceCurve(kg, L)
        self.general = scene.is_general_ribbon
        self.closed = scene.closure.closed
        self.half_turns = scene.closure.half_turns
        # Sadowsky's eta is algebraic: only Wunderlich's eta needs the seam condition
        self.seam_eta = self.closed and self.is_ribbon and scene.model == "wunderlich"
        self.slope = slope_strategy(scene)  # how eta' enters (mesh.eta_slope)
        self.ends = Ends(self)
        self.space = MixedSpace(self.mesh, self._fields(k))
        self.W, self.names, self.index = self.space.W, self.space.names, self.space.index
        self.u = fem.Function(self.W, name="state")
        self.f = self.space.split(self.u)
        self.v = self.space.split(ufl.TestFunction(self.W))
        self._build_measures(k)
        self._build_constants()
        self.energy_density = self._energy_density()
        self.terms = lagrangian.terms(self)  # {name: form}
        self.lagrangian = _sum_forms(self.terms.values())
        self.residual = self._residual()
        self.jacobian = ufl.derivative(self.residual, self.u, ufl.TrialFunction(self.W))
        self.newton_jacobian = _sum_forms([self.jacobian, self._eta_shift(),
                                           self._multiplier_shift()])
        self.ends.build()

    # -- spaces -----------------------------------------------------------------------------
    def _fields(self, k):
        """(name, element) of every unknown: see the module docstring."""
        c = self.mesh.ufl_cell()
        cg = lambda n, d=k: ufl.VectorElement("Lagrange", c, d, dim=n)
        dg = lambda n: ufl.VectorElement("DG", c, k - 1, dim=n)
        fields = [("x", cg(3)), ("q", cg(4)), ("R", dg(3)), ("omega", dg(3)), ("M", dg(3))]
        if self.has_eta:
            fields += [("eta", ufl.FiniteElement("Lagrange", c, k)), ("lam", dg(2))]
        elif self.angle:
            fields += [("theta", ufl.FiniteElement("Lagrange", c, k)),
                       ("mu", ufl.FiniteElement("DG", c, k - 1)), ("lam", dg(3))]
        elif self.is_ribbon:  # sadowsky_corrected: the multiplier of omega2 = kappa_g only
            fields += [("lam_g", ufl.FiniteElement("DG", c, k - 1))]
        fields += self.slope.fields(c, k)  # s (or u) and the multiplier of its constraint
        if self.ends.pinned:
            fields += [("rho", cg(2, 1))]
        if self.seam_eta:
            # a global constant multiplier for eta(L) = ±eta(0): rho' = 0 is imposed by sigma
            fields += [("rho_eta", ufl.FiniteElement("Lagrange", c, 1)),
                       ("sigma_eta", ufl.FiniteElement("DG", c, 0))]
            # multiplier of the phase condition eta'(0) = 0, live at the start vertex only
            fields += [("rho_phase", ufl.FiniteElement("Lagrange", c, 1))]
        return fields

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
        # Every number of the scene that enters a form is a Constant, not a literal: a literal
        # is part of the form's signature, so another width, length or Poisson ratio would
        # compile the forms again (seconds of gcc); with Constants a warm process reuses them.
        # In the twin D = L/W and B = D W are 1 only up to rounding, so they too are Constants.
        self.c = {}
        if self.is_ribbon:
            r = sc.ribbon
            self.c["ribbon.width"] = C(r.width)
            self.c["ribbon.natural_curvature"] = C(r.natural_curvature)
            self.c["ribbon.bending_modulus"] = C(r.bending_modulus)
            self.c["ribbon.poisson_ratio"] = C(r.poisson_ratio)
            self.stiffness = r.bending_modulus * r.width  # D W [N m²] at the scene's width
        else:
            self.c["rod.natural_strains"] = C(sc.rod.natural_strains)
            self.c["rod.bending_stiffness"] = C(sc.rod.bending_stiffness)
            self.c["rod.twisting_stiffness"] = C(sc.rod.twisting_stiffness)
            self.stiffness = sc.rod.bending_stiffness[0]
        self._build_profiles()
        self.c["units.stiffness"] = C(self.stiffness)  # B of the twin (1 up to rounding)
        self.c["units.length"] = C(self.length)        # L of the twin (1 up to rounding)
        # B / L², the force scale (fem_ribbon.units), as UFL: the scale of penalties and shifts
        self.force_scale = self.c["units.stiffness"] / self.c["units.length"] ** 2
        self.c["mesh.strain_penalty"] = C(sc.mesh.strain_penalty)
        self.c["relaxation.viscosity"] = C(0.0)  # nu of the proximal term (0: no term)
        self.c["solver.eta_shift"] = C(0.0)  # mu of the Newton matrix's eta shift (_eta_shift)
        self.c["solver.multiplier_shift"] = C(0.0)  # that of its lam block (_multiplier_shift)
        self.anchor = fem.Function(self.W, name="anchor")  # u_k of the proximal term
        for name, e in sc.ends.items():
            self.c[f"{name}.force"] = C(e.force)
            self.c[f"{name}.moment"] = C(e.moment)

    def _build_profiles(self):
        """kappa_g and w± as UFL: the literal 0 (rectangular), a Constant (annulus), or CG_k
        Functions interpolated from the tables (general): values in Constants and Functions,
        so other values of the same kind reuse the compiled forms."""
        self.profiles = {}
        if not self.is_ribbon:
            self.kappa_g_form = 0.0
            return
        r = self.scene.ribbon
        if self.scene.is_rectangular:
            self.kappa_g_form = 0.0
        elif not self.general:
            self.c["ribbon.geodesic_curvature"] = fem.Constant(
                self.mesh, PETSc.ScalarType(r.geodesic_curvature))
            self.kappa_g_form = self.c["ribbon.geodesic_curvature"]
        if not self.general:
            return
        V = fem.FunctionSpace(self.mesh, ("Lagrange", self.degree))
        wp, wm = self.scene.edge_offsets()
        given = {"kappa_g": r.geodesic_curvature, "w_plus": r.edge_offset_plus,
                 "w_minus": r.edge_offset_minus}
        for name, p in given.items():
            if p is None:
                continue
            f = fem.Function(V, name=name)
            f.interpolate(lambda x, p=p: prof.values(p, x[0]))
            self.profiles[name] = f
        self.kappa_g_form = self.profiles["kappa_g"]
        half = 0.5 * self.c["ribbon.width"]
        self.edge_offset_forms = tuple(self.profiles.get(n, half) for n in ("w_plus", "w_minus"))

    def current_kappa_g(self):
        """The annulus's kappa_g now (its Constant, which a ramp moves), dimensionless; the
        scene's value for a rectangle, None for a table."""
        c = self.c.get("ribbon.geodesic_curvature")
        return self.kappa_g if c is None else float(c.value)

    def edges(self, eta):
        """(V-, V+) as UFL: eq:rectangular-ribbon, eq:Bounds, or fem_ribbon.edges (general)."""
        if not self.general:
            return edge_functions(eta, self.c["ribbon.width"], self.kappa_g_form
                                  if self.kappa_g else 0.0, ops.UFL)
        wp, wm = self.edge_offset_forms
        d = lambda f: self.derivative(f) if isinstance(f, fem.Function) else 0.0
        kg = self.kappa_g_form
        return general_edge_functions(eta, wp, wm, kg, (d(wp), d(wm), d(kg)), ops.UFL)

    # -- physics ----------------------------------------------------------------------------
    def derivative(self, f):
        """d/dS of a UFL expression (the mesh is laid along e_x: d/dx0)."""
        return f.dx(0)

    def strains_of_frame(self):
        """Material strains 2 Im(q̄ q')·d_i computed from the frame."""
        q = _vec(self.f["q"], 4)
        qp = tuple(self.derivative(qi) for qi in q)
        return kin.material_strains(q, qp)

    def quaternion_gap(self):
        """UFL q' − ½ q ⊗ (0, Σ omega_i E_i): zero when the strains are the frame's (|q| const)."""
        q = _vec(self.f["q"], 4)
        omega = self.f["omega"]
        spin = (0.0,) + tuple(sum(omega[i] * kin.E[i][j] for i in range(3)) for j in range(3))
        rhs = kin.qmul(q, spin)
        return ufl.as_vector([self.derivative(q[j]) - 0.5 * rhs[j] for j in range(4)])

    def directors(self):
        """UFL directors (d1, d2, d3) as 3-vectors."""
        return tuple(ufl.as_vector(d) for d in kin.directors(_vec(self.f["q"], 4)))

    def _energy_density(self):
        omega = self.f["omega"]
        if self.angle:  # Sadowsky's (D W/2) omega1² (1 + eta²)² at omega1 = mu cos²theta
            return 0.5 * self.stiffness_form() * self.f["mu"] ** 2
        if self.is_ribbon and not self.has_eta:  # sadowsky_corrected: e(omega1, omega3)
            return corrected_sadowsky_density(omega[0], omega[2], self.stiffness_form(), ops.UFL)
        if self.is_ribbon:
            Kr = self.c["ribbon.natural_curvature"]
            return ribbon_energy_density(self.scene.model, omega[0], self.f["eta"],
                                         self.slope.eta_prime(self), self.c["ribbon.bending_modulus"],
                                         self.c["ribbon.width"], self.kappa_g_form,
                                         (Kr[0], Kr[1], Kr[2]),
                                         self.c["ribbon.poisson_ratio"], ops.UFL,
                                         slope=self.slope.energy_slope(self),
                                         edges=self.edges(self.f["eta"]))
        B12 = self.c["rod.bending_stiffness"]
        B = (B12[0], B12[1], self.c["rod.twisting_stiffness"])
        wr = self.c["rod.natural_strains"]
        return rod_energy_density(_vec(omega, 3), B, (wr[0], wr[1], wr[2]))

    def load_potential(self):
        """−Σ F·x over the two ends: the potential of the dead end forces (UFL)."""
        from .lagrangian import dead_loads
        return dead_loads(self)

    def stiffness_form(self):
        """D W (ribbon, with the current width Constant) or B1 (rod) [N m²], as UFL."""
        if self.is_ribbon:
            return self.c["ribbon.bending_modulus"] * self.c["ribbon.width"]
        return self.c["units.stiffness"]

    def current_stiffness(self):
        """D W at the current width (ribbon) or B1 (rod) [N m²]: the energy normalization."""
        if self.is_ribbon:
            return self.scene.ribbon.bending_modulus * float(self.c["ribbon.width"].value)
        return self.stiffness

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
        # theta (mesh.eta_variable = "angle") is as undetermined where mu = 0
        name = "eta" if "eta" in self.index else "theta"
        if not (self.is_ribbon and name in self.index):
            return 0
        trial = ufl.split(ufl.TrialFunction(self.W))[self.index[name]]
        shift = self.c["solver.eta_shift"] * self.force_scale
        return shift * trial * self.v[name] * self.dx

    def _multiplier_shift(self):
        """−mu ∫ lam_trial·lam_test dS: a shift of the block of the constraints' multipliers
        (lambda_g = M2, lambda_d = M3), for the matrices of continuation only (the residual is
        untouched; the Newton solve leaves mu at 0).

        A flat strip held against twist at both ends (pinned or clamped) carries any constant
        twisting moment M3 = lambda_d at no strain: omega3 = eta omega1 vanishes to first order
        at omega1 = 0, so the ribbon does not twist, and the moment is statically
        indeterminate, a null vector of J.  The shift (the stabilized-KKT sign, which keeps
        the inertia) picks the step with the least change of the multiplier in that direction,
        and disappears where the multipliers are determined.
        """
        if not (self.is_ribbon and "lam" in self.index):
            return 0
        trial = ufl.split(ufl.TrialFunction(self.W))[self.index["lam"]]
        shift = self.c["solver.multiplier_shift"] / self.force_scale
        return -shift * ufl.dot(trial, self.v["lam"]) * self.dx

    def _residual(self):
        F = ufl.derivative(self.lagrangian, self.u, ufl.TestFunction(self.W))
        q = _vec(self.f["q"], 4)
        psi = ufl.as_vector(kin.virtual_rotation(q, _vec(self.v["q"], 4)))
        # a dead moment is not conservative for finite rotations: add its virtual work
        return _sum_forms([F] + [-(ufl.dot(self.c[f"{name}.moment"], psi) * self.ds(tag))
                                 for name, tag in (("start", START), ("end", END))])

    def striction_margin(self):
        """UFL min(1 − A V+, 1 − A V-): must stay > 0 (striction line off the ribbon).

        From eta itself, also with a slope variable: the surface is built from eta."""
        eta = self.f["eta"]
        A = inverse_striction(eta, self.derivative(eta), self.kappa_g_form)
        Vm, Vp = self.edges(eta)
        return ufl.min_value(1.0 - A * Vp, 1.0 - A * Vm)

    def domain_margin(self):
        """UFL: the striction margin and, on a curved ribbon, each edge's discriminant 1 − a c
        (> 0: the generatrix meets the edge, fem_ribbon.edges): the solver refuses a state
        where it is <= 0 (or NaN)."""
        margin = self.striction_margin()
        if self.kappa_g_form == 0.0:
            return margin
        eta, kg = self.f["eta"], self.kappa_g_form
        if self.general:
            wp, wm = self.edge_offset_forms
        else:
            wp = wm = 0.5 * self.c["ribbon.width"]
        for n in (wp, -wm):
            margin = ufl.min_value(margin, edge_discriminant(eta, n, kg))
        return margin

    def variable_bounds(self):
        """(lower, upper) Functions on W for a variational-inequality solve, or None."""
        return self.slope.bounds(self)

    def active_bound_dofs(self, tol=1e-10):
        """Dofs of a slope variable at its bound: fixed for the second-order (stability) check."""
        return self.slope.active_bound_dofs(self, tol)

    # -- another scene on the same forms ----------------------------------------------------
    def retarget(self, scene):
        """Take another scene that differs from this one only in values held by Constants
        (RETARGETABLE keys) or read at solve time (loads, the start, outputs): the compiled
        forms, the mesh and the space are kept.  Returns False (and changes nothing) when the
        scenes differ in anything else."""
        scales = scales_of(scene)
        twin = nondimensional(scene, scales)
        if (shape_key(twin) != shape_key(self.scene)
                or abs(twin.length - self.length) > 4.0 * np.finfo(float).eps * self.length):
            return False  # the mesh is [0, L] of the twin: L/L = 1 up to rounding
        self.scales, self.user_scene, self.scene = scales, scene, twin
        self.stiffness = (twin.ribbon.bending_modulus * twin.ribbon.width if self.is_ribbon
                          else twin.rod.bending_stiffness[0])
        for key, value in _constant_values(twin).items():
            self.c[key].value = np.asarray(value, dtype=float).reshape(self.c[key].value.shape)
        self.c["units.stiffness"].value = self.stiffness
        for key in ("relaxation.viscosity", "solver.eta_shift", "solver.multiplier_shift"):
            self.c[key].value = 0.0
        self.anchor.x.array[:] = 0.0
        self.ends.closure_sign = 1.0
        self.ends.set_values({})
        return True

    # -- boundary conditions and states (fem_ribbon.ends, fem_ribbon.starts) ---------------
    @property
    def bcs(self):
        """The Dirichlet conditions (fem_ribbon.ends)."""
        return self.ends.bcs

    def set_boundary_values(self, params):
        """Update Dirichlet values and load constants for ramp values `params`."""
        self.ends.set_values(params)

    def set_reference_state(self):
        """Start from the reference configuration, plus the scene's rotation perturbation."""
        starts.set_reference_state(self)

    def set_frame_state(self, frame, eta=0.0):
        """Start from a frame S -> quaternion (numpy) and eta (fem_ribbon.starts.set_frame_state)."""
        starts.set_frame_state(self, frame, eta)

    def interpolate_from(self, other):
        """Take every field of another formulation of the same scene shape (e.g. a coarser mesh)."""
        starts.interpolate_from(self, other)
