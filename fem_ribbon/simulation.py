"""One run: validated scene -> formulation -> load path or branches -> summary, XDMF, picture.

`run` is four stages on one `Run` (the live objects): `prepare` (formulation, start, solver,
writers), `relax_start` (initial.relax), `follow_path` (the load path, or arclength
continuation) and `write_outputs`; a converged state is checked for answers the model gives but
the user may not mean (fem_ribbon.diagnostics, logged warnings).  What the load path does at
each step (observables, stability, saddles, symmetry breaking, relaxation) is
fem_ribbon.path_actions.SceneActions.
"""
import dataclasses
import logging
import time
from pathlib import Path

import numpy as np
from mpi4py import MPI

from . import compat, logs
from .diagnostics import warn_rigid_twist, warn_twisted_inflection
from .formulation import Formulation
from .planar import formulation_of
from . import profile as prof
from .edges import general_edge_functions
from .energy import across_width_weight, surface_energy_density
from .geometry import edge_functions
from .observables import Sampler, observe
from .results.fields import OutputFields
from .results.summary import write_summary
from .results.plots import plot_observables, write_table
from .results.xdmf import XDMFWriter
from .relaxation import relax
from .sequence import sequence_time, sequenced_start, settle
from .scene import held_taut, ramp_values, snapshot_fractions
from .starts import capture_state, from_state, interpolate_from, set_start
from . import model_choice, scene_rules
from .solver import (LoadStep, NonlinearSolver, SolveFailure, run_load_path, snes_reason_name,
                     striction_limit_note)
from .units import DIMENSIONS, ONE
from .path_actions import SceneActions

log = logging.getLogger(__name__)

__all__ = ["Simulation", "Run", "run", "prepare", "relax_start", "follow_path", "write_outputs",
           "follow_branches", "point_observables", "ramp_parameter"]


@dataclasses.dataclass
class Simulation:
    """What a run leaves behind: the summary, the live formulation and its helpers."""
    summary: dict
    formulation: Formulation
    solver: NonlinearSolver
    sampler: Sampler
    fields: OutputFields
    steps: list
    files: dict
    start_state: object = None  # starts.State of the (relaxed) start: another run's start
    stages: tuple = ()  # fem_ribbon.sequence.Stage of each mesh of mesh.sequence


@dataclasses.dataclass
class Run:
    """The live objects of one run, made once from the validated scene and handed to its
    stages (relax the start, follow the path, write the outputs)."""
    scene: object      # the user's scene
    fm: Formulation    # on the dimensionless twin (fem_ribbon.units)
    solver: NonlinearSolver
    sampler: Sampler
    fields: OutputFields
    out: object        # Path or None
    writer: object     # the XDMF series, or None
    files: dict
    stops: list        # load fractions of the snapshots
    jit: float
    dofs: int
    t_start: float
    start_state: object = None  # starts.State after relax_start
    stages: tuple = ()  # the coarse meshes of mesh.sequence (fem_ribbon.sequence)


def run(scene, out=None, comm=MPI.COMM_WORLD, petsc_options=None, initial=None, reuse=None):
    """Solve a scene along its load path and write the results into `out` (if given).

    `initial`, if given, is called with the Formulation to set the starting state (default:
    the reference configuration with the scene's perturbation); `starts.from_state(
    other.start_state)` starts from another run's relaxed start on the same space.  `reuse`,
    a previous Simulation on `comm`, lends its formulation, solver, sampler and output fields
    when the scene differs only in values they hold as Constants (Formulation.retarget): no
    form is built or compiled again; that Simulation's live objects then belong to this run.
    Raises SolveFailure after writing what converged, with `.simulation` attached.
    """
    compat.quiet_jit_logs()
    r, start_info = prepare(scene, out, comm, petsc_options, initial, reuse)
    actions = SceneActions(r)
    first, failure = relax_start(r, actions, start_info)
    steps, continued = [], None
    if failure is None:
        r.start_state = capture_state(r.fm)
        steps, continued, failure = follow_path(r, actions)
    if failure is None:  # a converged answer the model gives but the user may not mean
        warn_rigid_twist(r.fm)
        warn_twisted_inflection(r.fm)
    if first is not None:
        steps = [first] + list(steps)
    estimate = model_choice.assess(r.fm, r.sampler) if steps else None
    why = (model_choice.needs_wunderlich(scene, estimate) if failure is None
           else _sadowsky_failed(scene, failure))
    if why:  # model = "auto" tried Sadowsky, which is outside its validity here: Wunderlich
        log.info(f"fem_ribbon: {why}: solving again with Wunderlich")
        if r.writer:
            r.writer.close()
        fallback = model_choice.fallback_scene(scene, why)
        # a Sadowsky state with |eta' W| >= 2 somewhere is outside Wunderlich's domain (its
        # energy is not finite there): the scene's own start then
        inside = failure is None and estimate["max_abs_eta_prime_w"] < 2.0
        if not inside:
            return run(fallback, out, comm, petsc_options)
        try:
            return run(fallback, out, comm, petsc_options, initial=_warm_start(r))
        except SolveFailure as err:
            log.info(f"fem_ribbon: the warm-started Wunderlich solve failed ({err}): solving again "
                "from the scene's start")
            return run(fallback, out, comm, petsc_options)
    if failure is not None and failure.striction and scene_rules.has_slope_fallback(scene):
        # the direct slope stopped at the striction line, which the bounded slope keeps off the
        # edges: the scene (mesh.eta_slope unset) is solved again with it from its start
        at = f"t = {steps[-1].t:.6g}" if steps else "the start"
        why = f"the striction line stopped the path after {at}"
        log.info(f"fem_ribbon: the direct slope stopped at the striction line after {at}: "
                 f"solving again with mesh.eta_slope = '{scene_rules.SLOPE_FALLBACK}' (unset in the scene)")
        kept = _keep_attempt(r, steps, failure, start_info, continued, estimate)
        try:
            sim = run(scene_rules.slope_fallback_scene(scene, why), out, comm, petsc_options,
                      initial=initial)
        except SolveFailure as err:  # what the direct path reached is said, and kept
            where = f"; its results are in {kept}" if kept else ""
            err.args = (f"{err} (re-solved with mesh.eta_slope = '{scene_rules.SLOPE_FALLBACK}' after the direct slope "
                        f"stopped at the striction line after {at}: {failure}{where})",)
            raise
        _discard_attempt(kept, comm)  # the re-solve answers the whole path
        return sim
    return write_outputs(r, steps, failure, start_info, continued, estimate)


ATTEMPT_DIR = "direct_attempt"  # where a run that is solved again keeps its first attempt


def _keep_attempt(r, steps, failure, start_info, continued, estimate):
    """Write the failed attempt's results, then move them into out/ATTEMPT_DIR, so that a
    re-solve writing into `out` cannot lose them; that folder (None without `out`)."""
    try:
        write_outputs(r, steps, failure, start_info, continued, estimate)
    except SolveFailure:
        pass  # the failure is the reason for the re-solve; its results are now written
    if not r.out:
        return None
    kept = Path(r.out) / ATTEMPT_DIR
    if r.fm.comm.rank == 0:
        import shutil
        shutil.rmtree(kept, ignore_errors=True)
        kept.mkdir()
        paths = [p for v in r.files.values() for p in (v if isinstance(v, (list, tuple)) else [v])]
        for path in paths:
            for p in (Path(path), Path(path).with_suffix(".h5")):
                if p.is_file():
                    shutil.move(str(p), str(kept / p.name))
    r.fm.comm.barrier()
    return kept


def _discard_attempt(kept, comm):
    """Remove a kept first attempt once the re-solve converged."""
    if kept is not None and comm.rank == 0:
        import shutil
        shutil.rmtree(kept, ignore_errors=True)


def _sadowsky_failed(scene, failure):
    """Why an auto scene whose Sadowsky solve failed is tried with Wunderlich, or None."""
    c = scene.model_choice
    return f"the Sadowsky solve failed ({failure})" if c is not None and c.check_after else None


def _warm_start(r):
    """An `initial` that starts the Wunderlich re-solve of an auto scene from the Sadowsky run:
    its final state when the scene has no ramps (the single step then starts next to its
    answer), else its state at the path's start (t = 0); exact on the same space, else
    interpolated (fem_ribbon.starts)."""
    old = r.fm
    state = r.start_state if old.scene.ramps else capture_state(old)

    def initial(fm):
        try:
            from_state(state)(fm)
        except ValueError:  # another space (e.g. the seam multipliers of a closed band)
            old.u.x.array[:] = state.array
            interpolate_from(fm, old)
        return {"warm_start": "the Sadowsky state" + (" at t = 0" if old.scene.ramps else "")}
    return initial


def prepare(scene, out, comm, petsc_options, initial, reuse=None):
    """The formulation, its start, the solver and the output writers: (Run, start_info)."""
    t_start = time.perf_counter()
    stages = ()
    if scene.mesh.sequence:  # the start solved on coarser meshes first (fem_ribbon.sequence)
        stages, initial, _ = sequenced_start(scene, comm, petsc_options, initial,
                                             reuse.stages if reuse is not None else ())
    reused = _reusable(reuse, scene, comm, petsc_options)
    if reused:
        fm, solver, sampler, fields = reused
        start_info = (initial or set_start)(fm) or {}
        jit = 0.0
    else:
        fm = formulation_of(scene, comm)  # PlanarFormulation for model = "planar"
        start_info = (initial or set_start)(fm) or {}
        solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options, petsc_options)
        t_jit = time.perf_counter()
        sampler = Sampler(fm)  # these compile the energy form and the output expressions
        fields = OutputFields(fm)
        jit = solver.jit_time + (time.perf_counter() - t_jit)
    dofs = fm.W.dofmap.index_map.size_global * fm.W.dofmap.index_map_bs
    log.info(f"fem_ribbon: model {scene.model}, {scene.mesh.elements} elements of degree "
             f"{fm.degree}, {dofs} dofs, {len(scene.ramps)} ramped parameter(s) in "
             f"{scene.load.steps} step(s), {comm.size} MPI rank(s); forms compiled in "
             f"{jit:.2f} s")
    if scene.resolved_defaults is not None:
        log.info(f"fem_ribbon: dependent defaults: {scene.resolved_defaults.reason}")
    files, writer = {}, None
    out = Path(out) if out else None
    if out:
        if comm.rank == 0:
            out.mkdir(parents=True, exist_ok=True)
        comm.barrier()
        if scene.output.xdmf and scene.continuation.method != "arclength":
            files["xdmf"] = str(out / "ribbon.xdmf")
            writer = XDMFWriter(files["xdmf"], fields)
        if scene.output.picture and comm.rank == 0:  # VTK's import runs beside the solve
            from .results.render_process import start_renderer
            start_renderer()
    return Run(scene, fm, solver, sampler, fields, out, writer, files,
               snapshot_fractions(scene), jit, dofs, t_start, stages=tuple(stages)), start_info


def _reusable(previous, scene, comm, petsc_options):
    """(fm, solver, sampler, fields) of a previous Simulation retargeted to `scene`, or None
    when it was made on another communicator, solver set-up or form shape."""
    if previous is None or previous.formulation.comm is not comm:
        return None
    fm, solver = previous.formulation, previous.solver
    # the solver's options come from the scene's solver table (in the shape key), the command
    # line and whether the ends are held taut (a MUMPS option)
    if (solver.command_line != dict(petsc_options or {})
            or held_taut(fm.user_scene) != held_taut(scene) or not fm.retarget(scene)):
        return None
    solver.reset_counters()
    return fm, solver, previous.sampler, previous.fields


def relax_start(r, actions, start_info):
    """With initial.relax, relax the start to an equilibrium of t = 0 and record it as step 0:
    (the LoadStep or None, the SolveFailure or None)."""
    if not r.scene.initial.relax:
        return None, None
    fm = r.fm
    values = ramp_values(fm.scene, 0.0)
    fm.set_boundary_values(values)
    # from a coarser mesh's equilibrium (mesh.sequence): Newton, relaxing only if it fails
    settles = start_info.get("sequence_settles", False)
    relaxation = (settle if settles else relax)(fm, r.solver, r.sampler.potential)
    start_info["relaxation"] = dataclasses.asdict(relaxation)
    if not relaxation.converged:
        failure = SolveFailure("the relaxation of the start did not reach an equilibrium: "
                               + relaxation.message, step=0)
        failure.steps = []
        return None, failure
    if actions.stability:  # its eigenvalues serve step 0's record; what it did goes in start_info
        actions.polish()
        start_info["saddles_left"], actions.saddles_left = actions.saddles_left, []
    history = r.solver.history
    return LoadStep(0, 0.0, _user_values(fm, values), 0,
                    float(history[-1][1]) if history else 0.0, 0,
                    actions.observe(values, 0.0)), None


def follow_path(r, actions):
    """The load path (natural-parameter steps) or the arclength branches, from the current
    state: (steps, the continuation's record or None, the SolveFailure or None)."""
    try:
        if r.scene.continuation.method == "arclength":
            steps, continued, failure = follow_branches(r.fm, r.solver, r.sampler, r.fields,
                                                        r.scene, r.out, actions)
            if failure is not None:
                _report_failure(r, failure)
            return steps, continued, failure
        return run_load_path(r.fm, r.solver, r.fm.scene, actions, stops=r.stops), None, None
    except SolveFailure as err:
        _report_failure(r, err)
        return err.steps, None, err


def _report_failure(r, failure):
    """Log a failed path: an error, or a warning when the run solves the scene again (the slope
    fallback), since the failure is then not the run's."""
    if getattr(failure, "striction", False) and scene_rules.has_slope_fallback(r.scene):
        log.warning(f"fem_ribbon: the path stopped: {failure}", extra=logs.ONCE)
    else:
        log.error(f"fem_ribbon: FAILED: {failure}", extra=logs.ONCE)


def write_outputs(r, steps, failure, start_info, continued, estimate=None):
    """summary.json, the table, plots and picture of what converged; raises `failure` after.
    `estimate`: model_choice.assess of the final state (computed here if not given)."""
    scene, fm, files = r.scene, r.fm, r.files
    if r.writer:
        r.writer.close()
        if not r.writer.written:  # no converged state: no ribbon.xdmf to read as an answer
            r.writer.discard_stale()
            files.pop("xdmf", None)
    summary = _summary(scene, fm, r.solver, r.sampler, steps, failure, r.jit, r.dofs, r.t_start)
    if start_info and "sequence" in start_info:  # the coarse meshes' solves are the answer's too
        summary["wall_time_s"]["sequence"] = sequence_time(start_info)
        summary["wall_time_s"]["solve"] += summary["wall_time_s"]["sequence"]
    if estimate is None and steps:
        estimate = model_choice.assess(fm, r.sampler)
    summary["model"] = model_choice.model_record(scene, estimate)
    log.info(model_choice.describe(summary["model"]))
    if fm.comm.rank == 0:
        model_choice.warn_outside_validity(scene, estimate)
    if start_info:
        summary["start"] = start_info
    if continued:
        summary["continuation"] = continued
        files.update(continued["files"])
    if scene.output.stability and steps and "negative" in steps[-1].observables:
        summary["stability"] = {k: steps[-1].observables[k] for k in _STABILITY_KEYS
                                if k in steps[-1].observables}
        log.info(f"fem_ribbon: constrained Hessian: {summary['stability']['negative']} negative of "
                 f"the lowest {len(summary['stability']['lowest_eigenvalues'])} eigenvalues")
    sim = Simulation(summary, fm, r.solver, r.sampler, r.fields, steps, files, r.start_state,
                     r.stages)
    if r.out:
        _write_files(r, sim, summary, steps)
    if steps:
        # a failed run reports its last converged state, which is no answer to the whole load
        state = ("converged" if summary["converged"] else
                 f"NOT converged (the last converged state, t = {steps[-1].t:.6g}, is reported)")
        log.info(f"fem_ribbon: {state}; energy E = "
                 f"{summary['energy']:.10g}, 2E/(stiffness) = {summary['energy_normalized']:.10g}, "
                 f"{summary['newton_iterations']} Newton iterations in {len(steps)} step(s), "
                 f"solve {summary['wall_time_s']['solve']:.2f} s")
    else:
        log.info("fem_ribbon: NOT converged: no load step converged, so there is no state to "
                 "report (and no ribbon.xdmf)")
    for kind, path in files.items():
        log.info(f"  {kind:8s} {path}")
    if failure:
        failure.simulation = sim
        raise failure
    return sim


def _write_files(r, sim, summary, steps):
    """The picture, table.csv, plots and summary.json into r.out."""
    out, files, scene = r.out, r.files, r.scene
    if scene.output.picture and steps:
        try:
            picture(sim, out / "ribbon.png")
            files["picture"] = str(out / "ribbon.png")
        except (RuntimeError, ValueError) as err:  # a picture never costs the results
            summary["picture_error"] = str(err)
            log.warning(f"fem_ribbon: no picture: {err}")
    from .results.render_process import finish_pictures
    late = finish_pictures()  # the snapshots' pictures, queued along the path
    if late:
        summary["picture_errors"] = {str(p): e for p, e in late}
        for p, e in late:
            log.warning(f"fem_ribbon: no picture {p}: {e}")
    if r.fm.comm.rank == 0 and steps:
        files["table"] = str(out / "table.csv")
        write_table(files["table"], summary["observables"])
        if scene.output.plots:
            files["plots"], errors = plot_observables(out, summary["observables"],
                                                      scene.output.plots)
            if errors:
                summary["plot_errors"] = errors
    files["summary"] = str(out / "summary.json")
    summary["files"] = files
    if r.fm.comm.rank == 0:
        sim.summary = write_summary(files["summary"], summary)


_STABILITY_KEYS = ("lowest_eigenvalues", "negative", "near_zero")


def point_observables(fm, solver, sampler, names, scene):
    """The scene's observables at the current state, with the ribbon's striction margins."""
    obs = observe(sampler, names, scene)
    if fm.is_ribbon:
        margin = solver.striction_margin()
        # min(1 - V±/V_c), eq:logArgumentPositive1; inf for Sadowsky's models, which have no
        # striction line: not recorded (JSON has no inf, and a non-finite summary fails)
        if np.isfinite(margin):
            obs["striction_margin"] = margin
        obs["width_over_length"] = float(fm.c["ribbon.width"].value) / fm.length
        if fm.kappa_g == 0.0 and np.isfinite(margin):
            obs["max_abs_eta_prime_w"] = 2.0 * (1.0 - margin)  # 1 - |eta'| W/2 at the worst node
    return obs


def ramp_parameter(fm, t):
    """The ramps at load fraction t in the user's units: the first ramp's value as a scalar
    (for a vector, its component that changes most along the ramp) and {name: value}."""
    values = _user_values(fm, ramp_values(fm.scene, t))
    r = fm.scene.ramps[0]
    i = int(np.argmax(np.abs(np.asarray(r.stop) - np.asarray(r.start))))
    return float(np.ravel(values[r.parameter])[i]), values


def follow_branches(fm, solver, sampler, fields, scene, out, actions=None):
    """Pseudo-arclength continuation from t = 0 (fem_ribbon.continuation); returns the main
    branch as LoadSteps, the continuation's record (branches, specials, files) and a
    SolveFailure if a branch stopped short of its bounds for a failure (else None).

    A start no arclength step leaves (a flat strip whose ends move as no flat state can follow)
    is left by the load path's first step, with `actions` (default: a bare PathActions), which
    breaks the flat start's symmetry as a load path does; the branch goes on from there."""
    from .continuation import Continuation, ContinuationSettings
    from .problem import Problem
    from .results.branch import branch_rows, special_rows
    c = scene.continuation
    problem = Problem(fm, solver)
    problem.set_parameter(0.0)
    ok, its, res, reason = solver.solve()
    if not ok:
        err = SolveFailure(f"the branch's first point (t = 0) did not converge: SNES reason "
                           f"{snes_reason_name(reason)} after {its} iterations, residual "
                           f"{res:.3e}", reason=snes_reason_name(reason), step=0, t=0.0,
                           residual=res)
        err.steps = []
        raise err
    settings = ContinuationSettings(
        ds=c.ds, ds_min=c.ds_min, ds_max=c.ds_max, max_points=c.max_points, t_min=c.t_min,
        t_max=c.t_max, direction=c.direction, max_newton=c.max_newton, locate=c.locate,
        follow=tuple(c.follow), metric=c.metric)
    names = scene.output.observables
    cont = Continuation(problem, settings, energy=sampler.energy,
                        observe=lambda: point_observables(fm, solver, sampler, names, scene))
    log.info(f"fem_ribbon: arclength continuation in the load fraction t of "
             f"{', '.join(r.parameter for r in scene.ramps)}")
    branches = cont.run(opening=lambda: _opening_step(fm, solver, scene, actions))
    parameter = lambda t: ramp_parameter(fm, t)
    rows, specials = branch_rows(branches, parameter), special_rows(cont.specials, parameter)
    files = {}
    if out:
        files = _write_branch_outputs(cont, branches, rows, specials, fm, sampler, fields,
                                      scene, out)
    main = branches[0]
    steps = [LoadStep(pt.index, pt.t, parameter(pt.t)[1], pt.iterations, 0.0, 0,
                      dict(pt.observables, negative=pt.negative, near_zero=pt.near_zero,
                           stable=pt.stable, kind=pt.kind,
                           lowest_eigenvalues=pt.eigenvalues))
             for pt in main.points]
    problem.set_parameter(main.points[-1].t)  # the state the summary and picture describe
    problem.set_state(main.states[-1])
    record = {"branches": [{"number": b.number, "points": len(b.points),
                            "stop_reason": b.stop_reason, "failure": b.failure,
                            "from_bifurcation": (cont.specials.index(b.origin) + 1
                                                 if b.origin is not None else None)}
                           for b in branches],
              "specials": specials, "files": files}
    # the main branch's failure first; a followed branch's (asked for by continuation.follow)
    # also fails the run, after everything was followed and written
    failures = [_branch_failure(b, scene) for b in branches]
    return steps, record, next((f for f in failures if f is not None), None)


def _opening_step(fm, solver, scene, actions):
    """The load path's first step from the current state (a natural-parameter step that breaks a
    flat start's symmetry): (t, Newton iterations), or (None, why not)."""
    c = scene.continuation
    t_end = min(1.0 / scene.load.steps, c.t_max)
    if c.direction < 0 or t_end <= 0.0:
        return None, "the load path steps towards increasing t only"
    from .path_actions import PathActions
    try:
        path = run_load_path(fm, solver, fm.scene, actions or PathActions(), t_end=t_end)
    except SolveFailure as err:
        return None, str(err)
    return path[-1].t, path[-1].iterations


def _branch_failure(branch, scene):
    """A SolveFailure for a branch that stopped short of its bounds for a failure, or None; it
    names the folds passed (the branch may have turned back) and the striction limit."""
    f = branch.failure
    if f is None:
        return None
    at = f"point {f['point']}" if f["point"] is not None else "its start"
    folds = [sp.t for sp in branch.specials if sp.kind == "fold"]
    last = branch.points[-1].observables if branch.points else {}
    slope = last.get("max_abs_eta_prime_w", 0.0)
    note = striction_limit_note(slope)
    if note and scene.mesh.eta_slope == "direct":
        note += "; mesh.eta_slope = 'bounded' keeps every iterate inside"
    err = SolveFailure(
        f"arclength continuation: branch {branch.number} stopped at {at} (t = {f['t']:.8g}) "
        f"before leaving [{scene.continuation.t_min:g}, {scene.continuation.t_max:g}]: "
        f"{branch.stop_reason}"
        + (f"; folds passed at t = {', '.join(f'{t:.8g}' for t in folds)}" if folds else "")
        + note, reason=f["reason"], step=f["point"], t=f["t"], residual=f["residual"])
    err.striction = bool(note)
    return err


def _write_branch_outputs(cont, branches, rows, specials, fm, sampler, fields, scene,
                          out):
    """branch.csv/json, the diagram, and XDMF (output.xdmf) and PNG (output.picture) of the
    chosen points and of every special."""
    from .results.branch import plot_diagram, write_branches
    files = {}
    r = scene.ramps[0]
    if fm.comm.rank == 0:
        files.update(write_branches(out, rows, specials, {"parameter": r.parameter,
                                                          "ordinate": scene.continuation.diagram}))
        label = r.parameter if len(r.start) == 1 else (
            f"{r.parameter}[{int(np.argmax(np.abs(np.subtract(r.stop, r.start))))}]")
        files["diagram"] = plot_diagram(out / "bifurcation_diagram.png", rows, specials,
                                        scene.continuation.diagram, label)
    if not (scene.output.xdmf or scene.output.picture):
        return files
    chosen = [(f"branch_point_{i}", branches[0].points[i].t, branches[0].states[i])
              for i in scene.continuation.xdmf_points if i < len(branches[0].points)]
    chosen += [(f"{sp.kind}_{n}", sp.t, sp.state) for n, sp in enumerate(cont.specials, 1)
               if sp.state is not None]
    for name, t, state in chosen:
        cont.p.set_parameter(t)
        cont.p.set_state(state)
        fields.update()
        if scene.output.xdmf:
            path = str(out / f"{name}.xdmf")
            w = XDMFWriter(path, fields)
            w.write(float(t))
            w.close()
            files[name] = path
        if scene.output.picture:  # queued: write_outputs collects it (finish_pictures)
            value = ramp_parameter(fm, t)[0]
            title = f"{scene.model}: {name}, {r.parameter} = {value:.6g}"
            try:
                render_state(fm, sampler, fields, out / f"{name}.png", title,
                             wait=False)
                files[f"{name}_picture"] = str(out / f"{name}.png")
            except (RuntimeError, ValueError) as err:  # a picture never costs the results
                log.warning(f"fem_ribbon: no picture {name}: {err}")
    return files


def _user_values(fm, values):
    """Ramp values of the dimensionless solve, in the user's units, as lists."""
    return {k: fm.scales.to_user(np.asarray(v).tolist(), DIMENSIONS.get(k, ONE))
            for k, v in values.items()}


def _snapshot(scene, fm, sampler, fields, values, out):
    """XDMF and PNG of the current state, named after the ramped parameter's value."""
    r = scene.ramps[0]
    v = float(np.ravel(_user_values(fm, values)[r.parameter])[0])
    tag = f"{r.parameter.replace('.', '_')}_{v:.6g}"
    files = {}
    fields.update()
    if scene.output.xdmf:
        files["xdmf"] = str(out / f"snapshot_{tag}.xdmf")
        w = XDMFWriter(files["xdmf"], fields)
        w.write(0.0)
        w.close()
    if scene.output.picture:
        files["picture"] = str(out / f"snapshot_{tag}.png")
        try:
            title = f"{scene.model}, {r.parameter} = {v:.4g}: E = {sampler.energy():.6g}"
            render_state(fm, sampler, fields, files["picture"], title, wait=False)
        except (RuntimeError, ValueError) as err:
            files.pop("picture")
            log.warning(f"fem_ribbon: no snapshot picture: {err}")
    return files


def _summary(scene, fm, solver, sampler, steps, failure, jit, dofs, t_start):
    energy = sampler.energy() if steps else float("nan")
    total = time.perf_counter() - t_start
    s = {
        "converged": failure is None and bool(steps),
        "model": scene.model,
        "energy": energy,
        "energy_normalized": 2.0 * energy / sampler.stiffness(),
        "energy_normalization": "2E/(D W)" if fm.is_ribbon else "2E/B1",
        "newton_iterations": int(sum(st.iterations for st in steps)),
        "load_steps": len(steps),
        "wall_time_s": {"jit": jit, "solve": solver.solve_time, "total": total},
        "n_elements": scene.mesh.elements,
        "degree": fm.degree,
        "dofs": dofs,
        "mpi_ranks": fm.comm.size,
        "petsc_options_prefix": solver.prefix,
        "petsc_options": solver.options,
        "dolfinx_version": compat.dolfinx_version,
        "scene": scene.as_dict(),
        "scene_source": scene.source,
        "observables": [dict(step=st.step, t=st.t, newton_iterations=st.iterations,
                             residual=st.residual, retries=st.retries, **st.values,
                             **st.observables) for st in steps],
    }
    snaps = [dict(st.observables["snap"], step=st.step) for st in steps if "snap" in st.observables]
    if snaps:  # where the path met a fold of the load and jumped to another branch
        s["snaps"] = snaps
    if failure:
        s["failure"] = {"message": str(failure), "snes_reason": failure.reason,
                        "step": failure.step, "t": failure.t, "residual": failure.residual}
    return s


_PICTURE_ACROSS = 11  # grid points across the width for the surface energy density
# Above this max/min the surface density is coloured by its log10: towards the striction line
# (|eta' W| -> 2 at a Möbius band's flat point) it grows by orders of magnitude
_LOG_COLOURS = 100.0
# decades the log scale spans below the peak: a density that is zero up to round-off somewhere
# (a free end, a pin) would otherwise stretch the scale to 1e-10 and leave one colour elsewhere
_LOG_DECADES = 5


def _surface_density(fm, sampler, fields, S, eta, V_minus, V_plus):
    """Energy per unit area on the picture's (n, n_across) grid, from V- to V+ (scene units).

    A naturally flat ribbon spreads e(S) over the width (energy.across_width_weight), so the
    colours integrate to the energy whatever the sampling; with natural curvature the density
    is evaluated from the sampled strains.  Sadowsky's energy does not see eta' (its W -> 0
    limit): the density is then uniform across."""
    L = sampler.length
    f = fields.sample(S, ["omega", "eta_prime", "energy_density"])
    eta_prime = f["eta_prime"] if fm.scene.model == "wunderlich" else np.zeros_like(eta)
    t = np.linspace(0.0, 1.0, _PICTURE_ACROSS)[None, :]
    v = (1.0 - t) * V_minus[:, None] + t * V_plus[:, None]  # as picture._across_coordinates
    kappa_g = _reference_samples(fm, S)[0][:, None]
    col = (eta[:, None], eta_prime[:, None])
    Kr = [float(k) / L for k in fm.c["ribbon.natural_curvature"].value]
    if not any(Kr):
        return f["energy_density"][:, None] * across_width_weight(
            *col, kappa_g, v, V_minus[:, None], V_plus[:, None])
    W = float(fm.c["ribbon.width"].value) * L
    omega1 = np.atleast_2d(f["omega"])[:, :1]
    return surface_energy_density(omega1, *col, v, sampler.stiffness() / W, kappa_g, Kr,
                                  float(fm.c["ribbon.poisson_ratio"].value))


def _reference_samples(fm, S):
    """kappa_g [1/m], w± [m] and (w+', w-', kappa_g') at S [m], in the user's units."""
    L = fm.scales.length
    s = np.asarray(S, dtype=float) / L
    kg = fm.scene.ribbon.geodesic_curvature if fm.is_ribbon else 0.0
    kg = kg if fm.general or not fm.is_ribbon else fm.current_kappa_g()  # a ramp moves it
    wp, wm = fm.scene.edge_offsets() if fm.is_ribbon else (0.0, 0.0)
    slopes = (prof.slopes(wp, s), prof.slopes(wm, s), prof.slopes(kg, s) / L**2)
    return prof.values(kg, s) / L, L * prof.values(wp, s), L * prof.values(wm, s), slopes


def picture(sim, path, n=None):
    """Render the current ribbon (or rod centre-line as a thin strip) to a PNG."""
    title = f"{sim.formulation.scene.model}: E = {sim.summary['energy']:.6g}"
    sim.fields.update()  # the output fields of the current state
    render_state(sim.formulation, sim.sampler, sim.fields, path, title, n)


def render_state(fm, sampler, fields, path, title, n=None, wait=True):
    """Render the formulation's current state to a PNG (in a child process: VTK + dolfinx);
    wait=False queues it (results.render_process.finish_pictures collects it).  Ribbons with
    eta are coloured by the surface energy density across the width, the rest by e(S)."""
    from .results.render_process import render_ribbon_in_subprocess
    n = n or min(2001, 8 * fm.scene.mesh.elements + 1)
    L = sampler.length  # [m]: the sampler and the fields answer in the user's units
    S = np.linspace(0.0, L, n)
    v = sampler.at(S, names=("x", "q", "eta"))  # the degree-k state, not its P1 copy
    v.update(fields.sample(S, ["energy_density"]))
    # the scene's own units (any consistent set: fem_ribbon.units), so no unit names
    options = {"scalars_name": "energy density e [energy/length]", "title": title}
    scalars = v["energy_density"]
    if fm.is_ribbon:
        W = float(fm.c["ribbon.width"].value)
        # sadowsky_corrected has no eta: its generatrices are drawn along d1 (eta = 0)
        eta = v["eta"] if fm.has_eta else np.zeros(n)
        if fm.general:
            kg, wp, wm, slopes = _reference_samples(fm, S)
            Vm, Vp = general_edge_functions(eta, wp, wm, kg, slopes)
        else:
            Vm, Vp = (L * V for V in edge_functions(eta, W, fm.current_kappa_g()))
        if fm.has_eta:
            options.update(n_across=_PICTURE_ACROSS,
                           scalars_name="surface energy density [energy/area]")
            scalars = _surface_density(fm, sampler, fields, S, eta, Vm + 0 * eta, Vp + 0 * eta)
            lo, hi = float(np.min(scalars)), float(np.max(scalars))
            if lo >= 0.0 and hi > _LOG_COLOURS * lo:  # a linear scale would show only the peak
                floor = hi * 10.0 ** -_LOG_DECADES
                scalars = np.log10(np.maximum(scalars, floor))
                options["scalars_name"] = ("log10 of the surface energy density [energy/area]"
                                           + (f" (from {floor:.1e})" if lo < floor else ""))
    else:
        eta, Vm, Vp = np.zeros(n), -0.01 * L, 0.01 * L
    if fm.comm.rank == 0:
        render_ribbon_in_subprocess(
            path, options, x=v["x"], d1=v["d1"], d3=v["d3"], eta=eta, V_minus=Vm + 0 * eta,
            V_plus=Vp + 0 * eta, scalars=scalars, wait=wait)
    if wait:  # the picture exists on every rank's return
        fm.comm.barrier()
