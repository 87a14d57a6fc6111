"""PETSc SNES on dolfinx assembly, and the stepped load path with retries.

Options: defaults < scene `solver.options` < command line, all under the scene's options
prefix (default 'ribbon_'), so `-ribbon_snes_monitor` or `-ribbon_ksp_type gmres` work as in
any PETSc code.
"""
import dataclasses
import logging
import time

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

import basix

from . import compat, logs
from .scene import SceneError, held_taut, path_scene, ramp_values
from .sparsity import nonzero_matrix
from .stepsize import Stepsize

log = logging.getLogger(__name__)

__all__ = ["SolveFailure", "NonlinearSolver", "LoadStep", "run_load_path", "DEFAULT_OPTIONS",
           "snes_reason_name", "striction_limit_note", "snap_note", "held_curved_start_note"]

DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "bt",
    "snes_rtol": 1e-12,
    "snes_stol": 0.0,
    "snes_max_it": 40,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
    # MUMPS's workspace estimate falls short on long 1D meshes (INFOG(1) = -9 from a few
    # hundred P1 elements on); memory is no concern at these sizes
    "mat_mumps_icntl_14": 100,
}
# MUMPS's workspace errors (INFOG(1) = -8, -9: integer, real workarray too small), which a
# larger ICNTL(14) (the workspace's relaxation, %) cures: NonlinearSolver.solve doubles it, up
# to MUMPS_WORKSPACE_MAX, and solves again, rather than ask the user
MUMPS_WORKSPACE_ERRORS = (-8, -9)
MUMPS_WORKSPACE_MAX = 3200


# a failure whose last converged step has 1 - |eta' W|/2 below this says the striction line stopped it
STRICTION_NEAR = 1e-3
# lowest modes of a symmetric state tried as the direction that breaks its symmetry
SYMMETRY_MODES = 3
# cap of the eta shift mu = |F| of a far iterate, in units of the stiffness (fem_ribbon.units)
ETA_SHIFT_MAX = 1.0


def striction_limit_note(slope):
    """What a failure says when its last converged state has max |eta' W| = slope near 2."""
    if slope <= 2.0 * (1.0 - STRICTION_NEAR):
        return ""
    return (f"; at the last converged step the striction line is at an edge "
            f"(max |eta' W| = {slope:.6g} of 2): the limit of the developable model")


def symmetric_start_note(scene, steps):
    """Why a planar scene's first step fails from a straight start that its whole path keeps
    an equilibrium (fem_ribbon.plane.mirror_symmetric), and what leaves it."""
    if steps or scene.model != "planar":
        return ""
    from .plane import mirror_symmetric
    if not mirror_symmetric(scene):
        return ""
    return ("; the straight start is an equilibrium of this whole path (no perturbation, every "
            "end load along the axis), and the planar model takes no symmetry-breaking step: "
            "give initial.perturbation (about e_y) to buckle it, or use model = 'rod' (or "
            "'auto', which does)")


def held_curved_start_note(scene, steps):
    """Why the first step fails from the flat start of a curved ribbon held at both ends, and
    the scene that solves instead."""
    i = scene.initial
    flat_start = i.shape == "reference" and i.perturbation == 0.0 and i.eta == 0.0
    if steps or scene.closure.closed or not flat_start or not twist_indeterminate(scene):
        return ""
    return ("; the start is a flat ribbon with a curved centre-line (ribbon.geodesic_curvature) "
            "held at both ends: it is rigid in its plane (its ends move apart only to second "
            "order in the out-of-plane deflection), its twisting moment M3 and in-plane forces "
            "are statically indeterminate and eta is undetermined there, so Newton finds no "
            "first step, and fem_ribbon has no automatic start for it yet: pull it with one end "
            "free instead, end.type = 'free' with a dead end.force that has a component out of "
            "the plane (e_z), as demos/kirigami/kirigami.toml does")


def closure_start_note(scene, steps):
    """Why a closed scene's first step fails from the straight start, and the start it needs;
    for a ribbon band with two or more half-turns, that none exists yet."""
    if steps or not scene.closure.closed:
        return ""
    k = scene.closure.half_turns
    if scene.is_ribbon and k >= 2:
        # a ribbon cannot twist without bending (omega3 = eta omega1): the twisted ring a rod
        # starts from is no ribbon state, and Newton or a relaxation does not reach a band from
        # it (tests/hard_cases/ring_wunderlich_3_half_turns.toml)
        return (f"; no start for a ribbon band with closure.half_turns = {k} exists yet (the "
                "straight start cannot be bent round, and a ribbon does not reach such a band "
                "from the ring of initial.shape = 'helix', as a rod does): closed ribbons "
                "start from the ring (closure.half_turns = 0, initial.shape = 'helix', as in "
                "demos/cylindrical_ring) or from the Ritz band (closure.half_turns = 1, the "
                "Möbius band); model = 'rod' closes with any number of half-turns from "
                "initial.shape = 'helix' (tests/hard_cases/ring_rod_3_half_turns.toml)")
    if scene.initial.shape != "reference":
        return ""
    if scene.closure.half_turns == 1 and scene.is_ribbon and scene.is_straight:
        start = ("initial.shape = 'mobius' with initial.relax = true, mesh.eta_slope = "
                 "'bounded' (mesh.slope_bound = 0.999999, the mesh graded at L/2) and "
                 "mesh.strain_penalty = 10, as in fem_ribbon/scenes/mobius_band.toml "
                 "(what a naturally flat rectangular band resolves to when these keys are "
                 "left unset)")
    else:
        start = ("initial.shape = 'helix' with initial.helix_strains near a closed circle "
                 "[2 pi/L, 0, 0], as in tests/hard_cases/ring_rod_2_half_turns.toml")
    return ("; the start (initial.shape = 'reference') is a straight strip that the closure "
            "(closure.closed = true) holds end to end: Newton cannot bend it round from there; "
            f"start from a closed shape: {start}")


def snap_note(record):
    """What a failure says about a snap tried at the fold (PathActions.snap's record)."""
    if not record:
        return ""
    parts = []
    for a in record.get("attempts", []):
        e0, e = record["energy_before"], a["energy"]
        slope = a["max_abs_eta_prime_w"]
        parts.append(f"side {a['side']:+.0f}: E {e0:.6g} -> {e:.6g} "
                     f"({100.0 * (e - e0) / abs(e0) if e0 else 0.0:+.3g}%) in {a['steps']} "
                     "proximal steps" + (f", max |eta' W| = {slope:.4g} of 2" if slope else "")
                     + f", stopped at {a['stopped']}"
                     + ("" if a["converged"] else ", final solve at nu = 0 failed"))
    return ("; a snap to another branch was tried (load.snap) and did not reach an equilibrium "
            "(" + "; ".join(parts) + ")")


def twist_indeterminate(scene):
    """Whether a flat state can carry a twisting moment at no strain: a developable ribbon
    (eta) with both ends held.  Then M3 = lambda_d is a null pivot of Newton's matrix at every
    flat state (omega1 = 0: omega3 = eta omega1 vanishes to first order), which a curved
    centre-line has from rest on (its start frame is not yet the discrete equilibrium, so the
    first Newton step needs that pivot): curved centre-lines only."""
    # not for a straight strip: there a singular matrix is how a compressed flat strip shows
    # that it must break its symmetry (run_load_path), which a null-pivot solve would hide
    return (scene.has_eta and scene.ribbon.geodesic_curvature != 0.0
            and sum(e.type != "free" for e in scene.ends.values()) == 2)


def snes_reason_name(reason):
    """Name of a SNESConvergedReason code."""
    for name in dir(PETSc.SNES.ConvergedReason):
        if not name.startswith("_") and getattr(PETSc.SNES.ConvergedReason, name) == reason:
            return name
    return str(reason)


class SolveFailure(RuntimeError):
    """A load step that did not converge even after the allowed retries."""

    def __init__(self, message, reason=None, step=None, t=None, residual=None):
        super().__init__(message)
        self.reason, self.step, self.t, self.residual = reason, step, t, residual
        self.striction = False  # whether the striction line stopped it (an edge reached)


class NonlinearSolver:
    """Newton (SNES) on the residual and Jacobian of a Formulation."""

    def __init__(self, formulation, prefix="ribbon_", options=None, command_line=None):
        self.fm = formulation
        t0 = time.perf_counter()
        self.F_form = compat.form(formulation.residual)
        self.J_form = compat.form(formulation.newton_jacobian)
        self._domain_expr = None
        if formulation.is_ribbon and formulation.scene.model == "wunderlich":
            pts, _ = basix.make_quadrature(basix.CellType.interval, formulation.quadrature_degree)
            pts = np.concatenate([pts, [[0.0], [1.0]]])  # the nodes too: outputs live there
            self._domain_expr = compat.expression(formulation.striction_margin(), pts)
            self._reach_expr = compat.expression(formulation.domain_margin(), pts)
        # with the slope variable s the energy is finite for every state, and the box on u keeps
        # every iterate inside: no Inf residual is needed (the margin, from eta, is reported)
        self.check_domain = (self._domain_expr is not None
                             and formulation.slope.checks_striction_domain)
        self.jit_time = time.perf_counter() - t0
        self.b = compat.create_vector(self.F_form)
        # Newton's matrix with the Jacobian's nonzeros only (fem_ribbon.sparsity)
        self.A = self._nonzero_jacobian()
        self.x = self.b.duplicate()
        self.snes = PETSc.SNES().create(formulation.comm)
        self.prefix = prefix
        self._set_options(prefix, options or {}, command_line or {})
        self.snes.setOptionsPrefix(prefix)
        self.snes.setFunction(self._F, self.b)
        self.snes.setJacobian(self._J, self.A)
        self.snes.setMonitor(self._monitor)
        try:
            self.snes.setFromOptions()
        except PETSc.Error as err:  # e.g. snes_rtol = "tight": PETSc printed which one
            raise SceneError(f"scene parameter 'solver.options': PETSc refused one of "
                             f"{options or {}} or of the command line's {command_line or {}} "
                             f"(error {err.ierr}; PETSc's message above names it); give each "
                             "a value PETSc accepts") from None
        bounds = formulation.variable_bounds()
        if bounds is not None:
            self._bounds = bounds  # kept alive: PETSc holds references to their vectors
            self.snes.setVariableBounds(bounds[0].vector, bounds[1].vector)
        self.command_line = dict(command_line or {})
        self.reset_counters()

    def _nonzero_jacobian(self):
        """A matrix with the nonzeros the Jacobian has at the current state and at a generic
        state near it (random, seeded), shifts and proximal term included: a pattern that
        rarely has to grow."""
        u = self.fm.u.x.array
        saved = u.copy()
        shifts = [self.fm.c[k] for k in ("solver.eta_shift", "solver.multiplier_shift",
                                          "relaxation.viscosity")]
        samples = [compat.create_matrix(self.J_form) for _ in range(2)]
        self._J(None, self.fm.u.vector, samples[0], samples[0])
        u[:] = saved + 1e-2 * np.random.default_rng(0).standard_normal(u.shape)
        before = [float(c.value) for c in shifts]
        for c in shifts:  # the entries of the shifts and of the relaxation's proximal term too
            c.value = 1.0
        compat.assemble_matrix(samples[1], self.J_form, bcs=self.fm.bcs)
        samples[1].assemble()
        for c, value in zip(shifts, before):
            c.value = value
        u[:] = saved
        A = nonzero_matrix(*samples)
        for S in samples:
            S.destroy()
        return A

    def reset_counters(self):
        """Forget the history, timings and counts of earlier solves (a new run on this solver)."""
        self.history = []
        self.last_error = None  # a PETSc error raised inside the last solve, as text
        self.last_infog = None  # MUMPS (INFOG(1), INFOG(2)) of the last failed factorization
        self.domain_violations = 0
        self.solve_time = 0.0
        self.assembly_calls = 0

    def _set_options(self, prefix, scene_options, command_line):
        opts = PETSc.Options()
        # PETSc's options database is process-wide: a previous scene's options under this
        # prefix would otherwise carry over into this one
        for key in list(opts.getAll()):
            if key.startswith(prefix):
                opts.delValue(key)
        merged = dict(DEFAULT_OPTIONS)
        if self.fm.slope.snes_type:  # the box on u needs a variational-inequality Newton
            merged["snes_type"] = self.fm.slope.snes_type
        # absolute tolerance on the residual, relative to the force scale stiffness / L² [N]
        merged["snes_atol"] = 1e-10 * self.fm.stiffness / self.fm.length**2
        if held_taut(self.fm.scene) or twist_indeterminate(self.fm.scene):
            # ends exactly L apart: the axial tension is a null pivot; a flat developable strip
            # held at both ends: its twisting moment M3 = lambda_d (fem_ribbon.formulation,
            # _multiplier_shift).  MUMPS detects the null pivot and takes one of the
            # equilibria (all differ only by that tension or moment)
            merged["mat_mumps_icntl_24"] = 1
        merged.update(scene_options)
        for key, value in merged.items():
            opts[prefix + key] = value
        for key, value in command_line.items():  # the command line has the last word
            key = key.lstrip("-")
            opts[key if key.startswith(prefix) else prefix + key] = value
        self.options = {k: str(v) for k, v in merged.items()}
        self.options.update({k.lstrip("-"): str(v) for k, v in command_line.items()})

    def striction_margin(self):
        """min over quadrature points of 1 − A V± (∞ for models without a striction line)."""
        if self._domain_expr is None:
            return np.inf
        mesh = self.fm.mesh
        n = mesh.topology.index_map(mesh.topology.dim).size_local
        vals = self._domain_expr.eval(np.arange(n, dtype=np.int32))
        local = np.min(vals) if vals.size else np.inf
        from mpi4py import MPI
        return mesh.comm.allreduce(local, op=MPI.MIN)

    def domain_margin(self):
        """min over the points of the striction margin and the edges' discriminants (curved
        ribbons: the generatrix must meet both edges); NaN counts as outside (−inf)."""
        if self._domain_expr is None:
            return np.inf
        mesh = self.fm.mesh
        n = mesh.topology.index_map(mesh.topology.dim).size_local
        vals = self._reach_expr.eval(np.arange(n, dtype=np.int32))
        local = (-np.inf if np.isnan(vals).any() else np.min(vals)) if vals.size else np.inf
        from mpi4py import MPI
        return mesh.comm.allreduce(local, op=MPI.MIN)

    def _F(self, snes, x, F):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(self.fm.u.vector)
        self.fm.u.vector.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        if self.check_domain and not self.domain_margin() > 0.0:
            # striction line on the ribbon: the log is undefined; an infinite residual makes the
            # line search cut the Newton step back (PETSc treats Inf as a failed trial step)
            self.domain_violations += 1
            F.set(np.inf)
            return
        with F.localForm() as f:
            f.set(0.0)
        compat.assemble_vector(F, self.F_form)
        # a zero condition lifts A (0 − x_b) = 0 where x_b is already 0 (as it is after the
        # first Newton step): then only the valued conditions are lifted, at the ends' cells.
        # A rank decides alone: a cell with a nonzero x_b shows it to every rank that has the
        # cell (ghosts are up to date), and the other cells lift nothing either way
        ends = self.fm.ends
        zeros_hold = not np.any(self.fm.u.x.array[ends.zero_dofs])
        lifted = ends.valued_bcs if zeros_hold else self.fm.bcs
        compat.apply_lifting(F, [self.J_form], bcs=[lifted], x0=[x], scale=-1.0)
        F.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        compat.set_bc(F, self.fm.bcs, x, -1.0)
        self.assembly_calls += 1

    def _J(self, snes, x, J, P):
        # Newton's matrix carries the eta shift mu = |F| (Formulation._eta_shift; |F| is
        # dimensionless, see fem_ribbon.units); called without a SNES (the stability check),
        # it is the true Jacobian
        shift = min(snes.getFunctionNorm(), ETA_SHIFT_MAX) if snes is not None else 0.0
        self.fm.c["solver.eta_shift"].value = shift if np.isfinite(shift) else ETA_SHIFT_MAX
        J.zeroEntries()
        compat.assemble_matrix(J, self.J_form, bcs=self.fm.bcs)
        J.assemble()

    def _factorization_info(self):
        """MUMPS's (INFOG(1), INFOG(2)) of the last factorization, or None."""
        try:
            F = self.snes.getKSP().getPC().getFactorMatrix()
            return F.getMumpsInfog(1), F.getMumpsInfog(2)
        except PETSc.Error:  # another direct solver, or no factorization yet
            return None

    def _factorization_error(self):
        """What MUMPS said about a failed factorization (INFOG(1), INFOG(2)), or None."""
        info = self._factorization_info()
        if info is None:
            return None
        meaning = {-9: "workspace too small: raise solver.options.mat_mumps_icntl_14 (a "
                       "percentage, e.g. 200)",
                   -10: "numerically singular matrix",
                   -13: "out of memory"}.get(info[0], "see the MUMPS manual")
        return f"MUMPS INFOG(1) = {info[0]}, INFOG(2) = {info[1]}: {meaning}" if info[0] < 0 else None

    def is_equilibrium(self):
        """Whether the current state already meets SNES's absolute tolerance (no step taken)."""
        return self.solve(max_it=0)[0]

    def _monitor(self, snes, it, norm):
        self.history.append((it, norm))

    def solve(self, max_it=None):
        """One Newton solve from the current state (at most `max_it` iterations, if given, else
        the options'); returns (converged, iterations, residual, SNES reason).  A factorization
        that ran out of MUMPS workspace is repeated with twice the workspace."""
        while True:
            result = self._solve(max_it)
            if not (result[3] == PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE
                    and self._more_workspace()):
                return result

    def _more_workspace(self):
        """Double ICNTL(14) after a MUMPS workspace error; False if there was none (on any
        rank) or the workspace is at MUMPS_WORKSPACE_MAX."""
        info = self.last_infog
        short = info is not None and info[0] in MUMPS_WORKSPACE_ERRORS
        if not self.fm.comm.allreduce(bool(short), op=MPI.LOR):
            return False
        opts, key = PETSc.Options(), self.prefix + "mat_mumps_icntl_14"
        now = int(opts.getInt(key, 100))
        if now >= MUMPS_WORKSPACE_MAX:
            return False
        opts[key] = min(2 * now, MUMPS_WORKSPACE_MAX)
        self.options["mat_mumps_icntl_14"] = str(opts[key])
        log.debug(f"fem_ribbon: MUMPS workspace too small (INFOG(1) = {info and info[0]}): "
                  f"ICNTL(14) {now} -> {opts[key]}, solving again")
        return True

    def _solve(self, max_it):
        """One Newton solve (solve, without the workspace retries)."""
        self.history = []
        t0 = time.perf_counter()
        self.fm.u.vector.copy(self.x)
        self.last_error = None
        limit = self.snes.getTolerances()[3]
        if max_it is not None:
            self.snes.setTolerances(max_it=max_it)
        try:
            self.snes.solve(None, self.x)
            reason = self.snes.getConvergedReason()
        except PETSc.Error as err:  # e.g. MUMPS on a singular matrix: a failed step, not a crash
            self.last_error = f"PETSc error {err.ierr} in the linear solve"
            reason = PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE
        finally:
            self.snes.setTolerances(max_it=limit)
        self.solve_time += time.perf_counter() - t0
        self.last_infog = None
        if reason == PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE:
            self.last_infog = self._factorization_info()  # gone once the KSP is reset
            self.last_error = self._factorization_error() or self.last_error
            # a failed factorization leaves the PC marked as failed, and every later solve of
            # this SNES would fail at once (as every smaller increment of a retry did): reset it
            self.snes.getKSP().reset()
        residual = self.history[-1][1] if self.history else np.nan
        ok = reason > 0 and np.isfinite(residual)
        if ok:
            self.x.copy(self.fm.u.vector)
            self.fm.u.x.scatter_forward()
        return ok, self.snes.getIterationNumber(), residual, reason


@dataclasses.dataclass
class LoadStep:
    """One converged point of the load path."""
    step: int
    t: float
    values: dict
    iterations: int
    residual: float
    retries: int
    observables: dict


def run_load_path(formulation, solver, scene, actions=None, stops=(), t_end=1.0):
    """Step the ramped parameters from start to stop; returns the list of LoadStep.

    The path lands exactly on every load fraction in `stops` (for snapshots) and ends at the
    load fraction `t_end` (default 1, the ramps' stop; a continuation takes its opening step
    from a degenerate start this way, fem_ribbon.continuation).  `actions`
    (fem_ribbon.path_actions.PathActions; default: do nothing) is asked, at each step, to
    observe the converged state, to recover a step Newton failed (e.g. by relaxation, from the
    predicted state: True accepts it), to polish a converged state (move it to another
    equilibrium of the same load, e.g. off a saddle: the next step then starts without the
    secant predictor, which would extrapolate that jump), to map the ramp values into the
    units a LoadStep records, and, when Newton's matrix is singular at the state a step
    starts from, to break its symmetry along its index-th critical mode (recorded in the
    step's observables as `symmetry_broken`); the same increment is then solved again from
    there, for index = 0, 1, ... up to SYMMETRY_MODES.  The increment is a Stepsize.

    A failed increment is halved (up to load.max_retries times); when the smallest one fails
    from a converged state (not at the striction line), the path may have met a fold of the
    load: `actions.snap` then tries to jump to another branch at the new load, as a
    load-controlled strip does (recorded in the step's observables as `snap`).  Then SolveFailure is raised
    with the converged steps attached as `.steps`, and the formulation holds the last
    converged state, so nothing computed is lost.
    """
    from .path_actions import PathActions
    actions = actions or PathActions()
    # a scene without ramps but with end loads is the same path from rest to its loads
    # (scene.implicit_ramps): its first step is the whole load at once, as before, and a
    # failed one is halved like a ramped step's instead of stopping the run
    scene = path_scene(scene)
    load = scene.load
    n_steps = load.steps if scene.ramps else 1
    dt_nominal = 1.0 / n_steps
    # a path that stalls below the minimum has failed; without ramps a smaller step changes
    # nothing.  Adaptive: the increment doubles after easy steps, up to 4 nominal ones; else
    # it returns to the nominal one after every converged step
    step = Stepsize(dt_nominal, dt_nominal / 2.0 ** load.max_retries if scene.ramps else dt_nominal,
                    4 * dt_nominal if load.adaptive else dt_nominal, growth=2.0, cut_factor=0.5,
                    easy=4 if load.adaptive else 10**9, hard=10**9)
    t, steps, retries, previous = 0.0, [], 0, None
    broken = None  # what break_symmetry did for the step being solved
    converged = formulation.u.x.array.copy()  # restored if the path stops
    while t < t_end - 1e-12:
        next_grid = (np.floor(t / dt_nominal + 1e-9) + 1.0) * dt_nominal
        dt = step.value
        t_new = min(t_end, t + dt) if load.adaptive else min(t_end, t + dt, next_grid)
        t_new = min([t_new] + [s for s in stops if s > t + 1e-12])
        values = ramp_values(scene, t_new)
        saved = formulation.u.x.array.copy()
        formulation.set_boundary_values(values)
        if previous is not None and t > previous[0]:
            # secant predictor along the path: Newton starts close to the new solution
            t_prev, u_prev = previous
            formulation.u.x.array[:] = saved + (t_new - t) / (t - t_prev) * (saved - u_prev)
            if solver.check_domain and not solver.domain_margin() > 0.0:  # left the domain
                formulation.u.x.array[:] = saved
        violations = solver.domain_violations
        predicted = formulation.u.x.array.copy()
        ok, its, res, reason = solver.solve()
        if not ok and reason == PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE:
            # Newton's matrix is singular at a symmetric state (a flat, straight strip) from
            # which the load admits no nearby symmetric equilibrium: a bifurcation.  (A step
            # that is merely too long fails otherwise, and is halved.)  The lowest modes are
            # tried in turn, and again at every smaller increment: the perturbed state is a
            # seed for this load, not a state to go on from
            for index in range(SYMMETRY_MODES):
                formulation.u.x.array[:] = saved
                info = actions.break_symmetry(index)
                if not info:
                    break
                log.info(f"  step at t = {t_new:.4g}: Newton failed ({snes_reason_name(reason)}) "
                         f"from a symmetric state; symmetry broken along mode {index + 1} "
                         f"(eigenvalue {info['eigenvalue']:.4g})")
                ok, its, res, reason = solver.solve()
                if ok:
                    broken = info
                    break
        if not ok and actions.can_recover:
            formulation.u.x.array[:] = predicted
            log.info(f"  step at t = {t_new:.4g}: Newton failed ({snes_reason_name(reason)}); relaxing")
            ok = bool(actions.recover())
            if ok:
                its, res = solver.snes.getIterationNumber(), solver.history[-1][1] if solver.history else 0.0
        striction = solver.domain_violations > violations
        snapped = snap_tried = None
        if not ok:
            formulation.u.x.array[:] = saved
            retries += 1
            last = retries > load.max_retries or step.cut() is None
            if last and steps and not striction:
                # the smallest increment fails from a converged state: the branch may end at
                # a fold of the load, where a load-controlled strip snaps to another branch
                formulation.u.x.array[:] = converged
                snap_tried = actions.snap(t, t_new)
                ok = bool(snap_tried and snap_tried["snapped"])
                if ok:
                    snapped = snap_tried
                    its, res = solver.snes.getIterationNumber(), solver.history[-1][1] if solver.history else 0.0
                    log.info(f"  step at t = {t_new:.4g}: the branch ends (a fold of the load); "
                             f"snapped to another branch, energy {snapped['energy_before']:.8g} -> "
                             f"{snapped['energy']:.8g}")
                else:
                    formulation.u.x.array[:] = saved
        if not ok:
            log.info(f"  step at t = {t_new:.4g} failed ({snes_reason_name(reason)}, "
                     f"{its} iterations, residual {res:.3e}"
                     + (", striction line at an edge" if striction else "")
                     + (")" if last else f"); retry {retries} with dt = {step.value:.3g}"))
            if last:
                formulation.u.x.array[:] = converged
                formulation.set_boundary_values(ramp_values(scene, t))
                slope = steps[-1].observables.get("max_abs_eta_prime_w", 0.0) if steps else 0.0
                err = SolveFailure(
                    f"load step {len(steps) + 1} (t = {t_new:.6g}) did not converge: SNES reason "
                    f"{snes_reason_name(reason)} ({reason}) after {its} iterations, residual "
                    f"{res:.3e}"
                    + (f"; increments down to {dt:.3g} (of {dt_nominal:.3g}) also failed"
                       if retries > 1 else "")
                    + (f" ({solver.last_error})" if solver.last_error else "")
                    + ("; Newton steps were cut back where the striction line would reach an edge "
                       + ("(|eta' W| -> 2): mesh.eta_slope = 'bounded' keeps every iterate inside"
                          if not formulation.general else
                          "or a generatrix miss one (general ribbon; mesh.eta_slope is for "
                          "rectangular ones): more load steps, or gentler slopes of the "
                          "ribbon.geodesic_curvature and edge_offset tables")
                       if striction else "")
                    + striction_limit_note(slope) + snap_note(snap_tried)
                    + ("; if the path meets a fold here (the load cannot grow further on this "
                       "branch), continuation.method = 'arclength' follows it round"
                       if not striction and slope <= 2.0 * (1.0 - STRICTION_NEAR)
                       and scene.ramps and not held_curved_start_note(scene, steps) else "")
                    + closure_start_note(scene, steps) + symmetric_start_note(scene, steps)
                    + held_curved_start_note(scene, steps),
                    reason=snes_reason_name(reason), step=len(steps) + 1, t=t_new, residual=res)
                err.steps = steps
                err.striction = bool(striction or striction_limit_note(slope))
                raise err
            continue
        previous = (t, saved) if steps else None  # the start need not be a solution
        if actions.polish():
            previous = None
        t = t_new
        obs = actions.observe(values, t)
        if broken and "eigenvalue" in broken:
            obs["symmetry_broken"] = broken
            previous = None  # the secant would extrapolate the jump off the symmetric state
        broken = None
        if snapped:
            obs["snap"] = snapped
            previous = None  # the secant would extrapolate the jump
        converged = formulation.u.x.array.copy()
        recorded = actions.to_user(values)
        steps.append(LoadStep(len(steps) + 1, t, recorded, its, float(res), retries, obs))
        log.info(f"  step {len(steps):3d}  t = {t:.4f}  Newton {its:2d}  residual {res:.2e}"
                 + "".join(f"  {k} = {_fmt(v)}" for k, v in list(obs.items())[:3]),
                 extra=logs.progress(t, t_end))
        step.grow(its)
        retries = 0
    return steps


def _fmt(v):
    """An observable for the step line: numbers short, anything else (a record) as text."""
    numbers = (int, float, np.integer, np.floating)
    if isinstance(v, (list, tuple, np.ndarray)) and all(isinstance(c, numbers)
                                                       for c in np.ravel(np.asarray(v, object))):
        return "[" + ", ".join(f"{float(c):.4g}" for c in np.ravel(v)) + "]"
    return f"{float(v):.6g}" if isinstance(v, numbers) and not isinstance(v, bool) else str(v)
