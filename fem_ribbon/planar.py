"""The planar reduction of the Kirchhoff rod (model = "planar"): the elastica in the plane (x, z).

A straight rod bent about d1 = e_y in the plane (x, z) (fem_ribbon.plane: the scenes that stay
there, and the plane's basis a1 = e_x, a2 = −e_z) has one rotation angle theta(S), with
d3 = cos(theta) a1 + sin(theta) a2, and one strain omega1 = theta' (bending about d1).  Unknowns,
in the mixed style of fem_ribbon.formulation (degree k, N elements):

- x ∈ CG_k², the centre-line in the plane, and theta ∈ CG_k: both need a derivative in L²;
- R ∈ DG_{k−1}², the internal force, multiplier of x' = (cos theta, sin theta): d/dS maps
  CG_k (one end fixed) onto DG_{k−1}, the rod's inf–sup argument in one dimension less;
- omega1 ∈ DG_{k−1} and M1 ∈ DG_{k−1}, its multiplier of omega1 = theta' (at equilibrium the
  bending moment B1 (omega1 − omega1^r)), as the rod's omega and M: so the outputs read the
  same fields.

Energy (B1/2)(omega1 − omega1^r)² with B1 = rod.bending_stiffness[0] (D W for a ribbon scene,
fem_ribbon.model_choice), omega1^r = rod.natural_strains[0].  Ends: clamped holds x and theta,
pinned holds x (theta is free: no pin multiplier is needed), a slide frees one in-plane
component of x; dead end forces (their in-plane part) and dead moments about e_y, which are
conservative in the plane: the potential −F·x − m theta.

Why a module of its own rather than more fields in Formulation: the 3D formulation is built on
the quaternion q (its strains, gauge, strain penalty, pins by rho, the closure), none of which
the plane has; threading a second kinematics through every one of its methods would be
contorted.  PlanarFormulation has the attributes and methods of a Formulation that the solver
(NonlinearSolver, run_load_path), the relaxation, observables.Sampler and the output fields
use, and `fm.f` holds, beside the planar unknowns, their embedding in 3D as UFL ("x", "q",
"R", "omega", "M", the directors): the XDMF fields, the picture, the observables and the
summary are those of every other model.  There is no stability computation (the in-plane
Hessian misses every out-of-plane mode): scene_rules refuses output.stability and arclength
continuation for this model.
"""
import numpy as np
import ufl
from petsc4py import PETSc

import dolfinx.fem as fem
import dolfinx.mesh

from . import compat
from .ends import END, START
from .formulation import _constant_values, _vertices, shape_key
from .plane import PLANE_INDEX, axis_sign, to_lab, to_plane
from .reference_curve import ReferenceCurve
from .slope import slope_strategy
from .spaces import MixedSpace
from .units import nondimensional, scales_of

__all__ = ["PlanarFormulation", "PlanarEnds", "formulation_of", "FIELDS"]

# the planar unknowns, and the 3D names their embedding goes by in `f`
FIELDS = ("x2", "theta", "R2", "omega1", "M1")


class PlanarEnds:
    """Boundary conditions of a PlanarFormulation: the Ends interface of the solver and the
    starts (no closure: a planar scene is open)."""

    def __init__(self, formulation):
        self.fm = formulation
        self.closure_sign = 1.0
        self.params = {}
        self.values = {}  # key -> (Function, field, end name, component)
        self.bcs, self.valued_bcs, self.zero_bcs = [], [], []
        self.zero_dofs = np.zeros(0, dtype=np.int32)
        self.pinned = []  # a pinned end needs no multiplier here: theta is simply free

    def position(self, name):
        """S of the end `name` [L]."""
        return 0.0 if name == "start" else self.fm.length

    def build(self):
        """The Dirichlet conditions of both ends, at the scene's values."""
        for name, e in self.fm.scene.ends.items():
            if e.type == "free":
                continue
            slide = PLANE_INDEX.get(e.slide_index)
            for i in range(2):
                if i != slide:
                    self._add(f"{name}.x{i}", "x2", name, i)
            if e.type == "clamped":
                self._add(f"{name}.theta", "theta", name, None)
        self.set_values({})

    def _add(self, key, field, name, component):
        space = self.fm.space
        sub, V = space.sub(field) if component is None else space.component(field, component)
        g = fem.Function(V)
        self.values[key] = (g, field, name, component)
        self.valued_bcs.append(fem.dirichletbc(g, compat.locate_dofs_at(sub, V,
                                                                        self.position(name)), sub))
        self.bcs.append(self.valued_bcs[-1])

    def closure_angle(self, params):
        """0: a planar scene is open (observables.Sampler.frame_closes asks)."""
        return 0.0

    def start_closure_angle(self):
        """0: a planar scene is open."""
        return 0.0

    def keep_closure_sign(self, frame):
        """Nothing: a planar scene is open."""

    def state(self, name, params):
        """Prescribed (in-plane position, theta) of a held end under ramp values `params`."""
        e = self.fm.scene.ends[name]
        disp = np.asarray(params.get(f"{name}.displacement", e.displacement), float)
        angle = float(np.ravel(params.get(f"{name}.rotation_angle", e.rotation_angle))[0])
        X0 = to_plane(self.fm.reference.position(self.position(name)).ravel() + disp)
        # a clamp turned about ±e_y by angle turns theta by ±angle (fem_ribbon.plane)
        return X0, axis_sign(e.rotation_axis) * angle if angle != 0.0 else 0.0

    def set_values(self, params):
        """Update Dirichlet values and load constants for ramp values `params`."""
        self.params = dict(params)
        for key, (g, field, name, component) in self.values.items():
            X0, theta0 = self.state(name, params)
            g.x.array[:] = theta0 if component is None else X0[component]
        c = self.fm.c
        for key, value in params.items():
            if key in c:
                c[key].value = np.asarray(value, dtype=float).reshape(c[key].value.shape)


class PlanarFormulation:
    """Mesh, mixed space, Lagrangian, residual, Jacobian and boundary conditions of the planar
    elastica of a planar scene (model = "planar"), with the 3D embedding of its fields."""

    planar = True
    is_ribbon = has_eta = general = closed = seam_eta = False
    half_turns = 0
    kappa_g = 0.0
    kappa_g_form = 0.0

    def __init__(self, scene, comm):
        if scene.model != "planar":
            raise ValueError(f"PlanarFormulation is for model = 'planar', got {scene.model!r}")
        self.scales = scales_of(scene)
        self.user_scene = scene
        self.scene = scene = nondimensional(scene, self.scales)
        self.comm = comm
        m = scene.mesh
        self.degree = k = m.degree
        self.length = L = scene.length
        self.mesh = compat.interval_mesh_3d(comm, m.elements, L, _vertices(m, L))
        self.reference = ReferenceCurve(0.0, L)
        self.slope = slope_strategy(scene)  # 'direct', no field: the solver's interface
        self.ends = PlanarEnds(self)
        c = self.mesh.ufl_cell()
        self.space = MixedSpace(self.mesh, [
            ("x2", ufl.VectorElement("Lagrange", c, k, dim=2)),
            ("theta", ufl.FiniteElement("Lagrange", c, k)),
            ("R2", ufl.VectorElement("DG", c, k - 1, dim=2)),
            ("omega1", ufl.FiniteElement("DG", c, k - 1)),
            ("M1", ufl.FiniteElement("DG", c, k - 1))])
        self.W, self.names, self.index = self.space.W, self.space.names, self.space.index
        self.u = fem.Function(self.W, name="state")
        self.anchor = fem.Function(self.W, name="anchor")
        self.v = self.space.split(ufl.TestFunction(self.W))
        self._build_measures(k)
        self._build_constants()
        self.f = self.space.split(self.u)
        self.f.update(self._embedding(self.f))
        w = self.f["omega1"]
        self.energy_density = 0.5 * self.c["rod.bending_stiffness"][0] * (
            w - self.c["rod.natural_strains"][0]) ** 2
        self.terms = self._terms()
        self.lagrangian = sum(self.terms.values())
        self.residual = ufl.derivative(self.lagrangian, self.u, ufl.TestFunction(self.W))
        self.jacobian = ufl.derivative(self.residual, self.u, ufl.TrialFunction(self.W))
        self.newton_jacobian = self.jacobian  # no eta, no ribbon multipliers: no shifts
        self.ends.build()

    def _build_measures(self, k):
        tdim = self.mesh.topology.dim
        self.mesh.topology.create_connectivity(tdim - 1, tdim)
        facets, tags = [], []
        for tag, s in ((START, 0.0), (END, self.length)):
            f = dolfinx.mesh.locate_entities_boundary(self.mesh, 0,
                                                      lambda x, s=s: np.isclose(x[0], s))
            facets.append(f)
            tags.append(np.full(len(f), tag, dtype=np.int32))
        facets = np.concatenate(facets).astype(np.int32)
        order = np.argsort(facets)
        self.facet_tags = dolfinx.mesh.meshtags(self.mesh, 0, facets[order],
                                                np.concatenate(tags)[order])
        # R·(cos theta, sin theta) is not a polynomial: a rule of degree 4k integrates it to
        # well below the discretization error (the rest is of degree <= 2k − 2)
        self.quadrature_degree = 4 * k
        self.dx = ufl.Measure("dx", domain=self.mesh,
                              metadata={"quadrature_degree": self.quadrature_degree})
        self.ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=self.facet_tags)

    def _build_constants(self):
        sc = self.scene
        C = lambda v: fem.Constant(self.mesh, PETSc.ScalarType(v) if np.ndim(v) == 0
                                   else np.asarray(v, dtype=PETSc.ScalarType))
        # the keys of Formulation.c: the same ramps, retargets and solver shifts apply
        self.c = {key: C(value) for key, value in _constant_values(sc).items()}
        self.stiffness = sc.rod.bending_stiffness[0]
        self.c["units.stiffness"] = C(self.stiffness)
        self.c["units.length"] = C(self.length)
        self.force_scale = self.c["units.stiffness"] / self.c["units.length"] ** 2
        for key in ("relaxation.viscosity", "solver.eta_shift", "solver.multiplier_shift"):
            self.c[key] = C(0.0)  # the solver sets the shifts: nothing here depends on them

    def _embedding(self, f):
        """The planar fields as the 3D ones of every other model: x = x0 a1 + x1 a2 (a1 = e_x,
        a2 = −e_z), q the turn by theta about e_y, R likewise, omega = (omega1, 0, 0) and
        M = (M1, 0, 0) in the material frame."""
        x, R, th = f["x2"], f["R2"], f["theta"]
        lab = lambda p: ufl.as_vector([p[0], 0.0, -p[1]])
        return {"x": lab(x), "R": lab(R),
                "q": ufl.as_vector([ufl.cos(th / 2), 0.0, ufl.sin(th / 2), 0.0]),
                "omega": ufl.as_vector([f["omega1"], 0.0, 0.0]),
                "M": ufl.as_vector([f["M1"], 0.0, 0.0])}

    def _tangent(self):
        th = self.f["theta"]
        return ufl.as_vector([ufl.cos(th), ufl.sin(th)])

    def _terms(self):
        """{name: form} of the planar Lagrangian (the names of fem_ribbon.lagrangian)."""
        f, dx = self.f, self.dx
        xp = ufl.as_vector([self.derivative(f["x2"][i]) for i in range(2)])
        out = {
            "elastic_energy": self.energy_density * dx,
            "frame_constraint": f["M1"] * (self.derivative(f["theta"]) - f["omega1"]) * dx,
            "position_constraint": ufl.dot(f["R2"], xp - self._tangent()) * dx,
            "proximal": self._proximal(),
            "dead_loads": self.load_potential(),
        }
        return out

    def _proximal(self):
        """(c/2)(|x − x_anchor|²/L² + (theta − theta_anchor)²) in units of B/L², as
        lagrangian.proximal (fem_ribbon.relaxation sets c; c = 0: no term)."""
        f, a = self.f, self.space.split(self.anchor)
        d = f["x2"] - a["x2"]
        dist = ufl.dot(d, d) / self.c["units.length"] ** 2 + (f["theta"] - a["theta"]) ** 2
        return 0.5 * self.c["relaxation.viscosity"] * self.force_scale * dist * self.dx

    # -- the Formulation interface ----------------------------------------------------------
    def derivative(self, f):
        """d/dS of a UFL expression (the mesh is laid along e_x: d/dx0)."""
        return f.dx(0)

    def load_potential(self):
        """−F·x − m theta over the two ends: dead forces, and dead moments about e_y (in the
        plane a moment about the fixed axis e_y does the work m dtheta: conservative)."""
        x, th = self.f["x2"], self.f["theta"]
        out = 0
        for name, tag in (("start", START), ("end", END)):
            F, m = self.c[f"{name}.force"], self.c[f"{name}.moment"]
            out += -(F[0] * x[0] - F[2] * x[1] + m[1] * th) * self.ds(tag)
        return out

    def directors(self):
        """UFL (d1, d2, d3) in 3D: e_y, and the turn of (e_z, e_x) by theta about it."""
        th = self.f["theta"]
        c, s = ufl.cos(th), ufl.sin(th)
        return (ufl.as_vector([0.0, 1.0, 0.0]), ufl.as_vector([s, 0.0, c]),
                ufl.as_vector([c, 0.0, -s]))

    def quaternion_gap(self):
        """UFL q' − ½ q ⊗ (0, omega1 E1) of the embedded frame q = (cos(theta/2), sin(theta/2)
        e_y): ((theta' − omega1)/2)(−sin(theta/2), 0, cos(theta/2), 0), zero where the strain
        unknown is the frame's."""
        th = self.f["theta"]
        gap = 0.5 * (self.derivative(th) - self.f["omega1"])
        return ufl.as_vector([-gap * ufl.sin(th / 2), 0.0, gap * ufl.cos(th / 2), 0.0])

    def stiffness_form(self):
        """B1 [of the twin], as UFL."""
        return self.c["units.stiffness"]

    def current_stiffness(self):
        """B1: the energy normalization."""
        return self.stiffness

    def current_kappa_g(self):
        """0: the planar rod is straight."""
        return 0.0

    def variable_bounds(self):
        """None: no bounded variable."""
        return None

    def active_bound_dofs(self, tol=1e-10):
        """No bounded variable: no dof at a bound."""
        return np.zeros(0, dtype=np.int32)

    @property
    def bcs(self):
        """The Dirichlet conditions (PlanarEnds)."""
        return self.ends.bcs

    def set_boundary_values(self, params):
        """Update Dirichlet values and load constants for ramp values `params`."""
        self.ends.set_values(params)

    def set_reference_state(self):
        """The straight reference turned by the scene's perturbation about ±e_y: theta(S) =
        ±eps shape(mode pi S/L), x = ∫ d3 from x(0) = 0, omega1 = theta', R = M1 = 0."""
        init, L = self.scene.initial, self.length
        shape = np.cos if init.perturbation_shape == "cos" else np.sin
        eps = init.perturbation * (axis_sign(init.perturbation_axis) or 1.0)
        theta = lambda S: eps * shape(init.perturbation_mode * np.pi * S / L)
        S_fine = np.linspace(0.0, L, 4001)
        t = theta(S_fine)
        d3 = np.stack([np.cos(t), np.sin(t)])
        x_fine = np.concatenate([np.zeros((2, 1)), np.cumsum(
            0.5 * (d3[:, 1:] + d3[:, :-1]) * np.diff(S_fine), axis=1)], axis=1)
        self.u.x.array[:] = 0.0
        self.space.set(self.u, "x2", lambda p: np.array([np.interp(p[0], S_fine, xi)
                                                         for xi in x_fine]))
        self.space.set(self.u, "theta", lambda p: theta(p[0]))
        self.u.x.scatter_forward()
        self.space.set(self.u, "omega1", self.derivative(self.f["theta"]))
        self.u.x.scatter_forward()

    def interpolate_from(self, other):
        """Take every field of another planar formulation of the same scene shape."""
        from .starts import interpolate_from
        interpolate_from(self, other)

    def embed_point_values(self, evaluate, names):
        """The 3D values {x, q, R, omega, M} (those of `names`, and q) of the planar fields,
        `evaluate(name)` giving a planar field's values (n, ...) at the stations
        (observables.Sampler.at)."""
        theta = evaluate("theta").reshape(-1)
        out = {"q": np.stack([np.cos(theta / 2), 0 * theta, np.sin(theta / 2), 0 * theta], 1)}
        if "x" in names:
            out["x"] = to_lab(evaluate("x2"))
        if "R" in names:
            out["R"] = to_lab(evaluate("R2"))
        for name, field in (("omega", "omega1"), ("M", "M1")):
            if name in names:
                v = evaluate(field).reshape(-1)
                out[name] = np.stack([v, 0 * v, 0 * v], 1)
        return out

    def retarget(self, scene):
        """Take another planar scene that differs from this one only in values held by
        Constants or read at solve time (as Formulation.retarget); False if it differs more."""
        if scene.model != "planar":
            return False
        scales = scales_of(scene)
        twin = nondimensional(scene, scales)
        if (shape_key(twin) != shape_key(self.scene)
                or abs(twin.length - self.length) > 4.0 * np.finfo(float).eps * self.length):
            return False
        self.scales, self.user_scene, self.scene = scales, scene, twin
        self.stiffness = twin.rod.bending_stiffness[0]
        for key, value in _constant_values(twin).items():
            self.c[key].value = np.asarray(value, dtype=float).reshape(self.c[key].value.shape)
        self.c["units.stiffness"].value = self.stiffness
        for key in ("relaxation.viscosity", "solver.eta_shift", "solver.multiplier_shift"):
            self.c[key].value = 0.0
        self.anchor.x.array[:] = 0.0
        self.ends.set_values({})
        return True


def formulation_of(scene, comm):
    """The formulation of a validated scene: PlanarFormulation for model = "planar", else the
    3D Formulation."""
    if scene.model == "planar":
        return PlanarFormulation(scene, comm)
    from .formulation import Formulation
    return Formulation(scene, comm)
