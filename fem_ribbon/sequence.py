"""Mesh sequencing (mesh.sequence): the start relaxed on a coarse mesh, carried up to the fine one.

Relaxing a rough start (the Möbius band's Ritz start) by viscous descent costs many Newton
solves; on a coarse mesh each is cheap.  Its equilibrium, interpolated onto the next mesh
(fem_ribbon.starts.interpolate_from, point evaluation: exact for the nested meshes of doubled
element counts of one grading), is within Newton's reach of that mesh's equilibrium, so each
finer mesh costs a few Newton iterations.  A mesh whose Newton solve fails is relaxed from the
interpolated state instead (`settle`), so a sequence never does worse than the descent.

Each stage is the scene with only mesh.elements changed (same degree, grading, slope and
penalty), at the load path's start (t = 0).  Its live objects are kept on the Simulation
(`stages`) and lent again by simulation.run(reuse=...), as the final mesh's are.
"""
import dataclasses
import logging
import time

from .relaxation import RelaxationResult, relax
from .scene import ramp_values

log = logging.getLogger(__name__)

__all__ = ["Stage", "stage_scene", "settle", "sequenced_start", "sequence_time"]


@dataclasses.dataclass
class Stage:
    """One coarse mesh of the sequence: its formulation, solver and sampler."""
    fm: object
    solver: object
    sampler: object


def stage_scene(scene, elements):
    """The scene on `elements` elements, without a sequence of its own."""
    return dataclasses.replace(scene, mesh=dataclasses.replace(scene.mesh, elements=elements,
                                                               sequence=()))


def settle(fm, solver, energy):
    """Newton from the current state (one interpolated from a coarser mesh); the viscous
    relaxation from there if Newton fails: a RelaxationResult either way."""
    saved = fm.u.x.array.copy()
    e0 = energy()
    ok, its, res, reason = solver.solve()
    if ok:
        return RelaxationResult(True, 0, 0, e0, energy(), f"Newton from the coarser mesh's "
                                f"equilibrium: {its} iterations (mesh.sequence)")
    fm.u.x.array[:] = saved
    fm.u.x.scatter_forward()
    log.info(f"fem_ribbon: mesh.sequence: Newton from the interpolated state failed on "
             f"{fm.scene.mesh.elements} elements (SNES reason {reason}); relaxing instead")
    return relax(fm, solver, energy)


def _build(scene, comm, petsc_options, previous):
    """A Stage for `scene`: the previous one's objects retargeted if it fits, else new ones."""
    from .formulation import Formulation
    from .observables import Sampler
    from .solver import NonlinearSolver
    if (previous is not None and previous.fm.comm is comm
            and previous.solver.command_line == dict(petsc_options or {})
            and previous.fm.retarget(scene)):
        previous.solver.reset_counters()
        return previous
    fm = Formulation(scene, comm)
    solver = NonlinearSolver(fm, scene.solver.prefix, scene.solver.options, petsc_options)
    return Stage(fm, solver, Sampler(fm))


def sequenced_start(scene, comm, petsc_options, initial, previous=()):
    """Solve the start on each mesh of scene.mesh.sequence in turn.

    The first mesh takes `initial` (or the scene's start) and relaxes it; each next one starts
    from the previous equilibrium and settles.  Returns (the stages, an `initial` for the final
    formulation that interpolates the last stage's equilibrium, the record of every stage:
    elements, energy, Newton iterations, relaxation steps, solve time).  `previous`: the
    stages of an earlier run, reused where their forms fit (simulation.run's `reuse`).
    """
    from .starts import interpolate_from, set_start
    stages, records, before = [], [], None
    previous = list(previous) + [None] * len(scene.mesh.sequence)
    for n, old in zip(scene.mesh.sequence, previous):
        t0 = time.perf_counter()
        st = _build(stage_scene(scene, n), comm, petsc_options, old)
        t_built = time.perf_counter()
        if before is None:
            (initial or set_start)(st.fm)
        else:
            interpolate_from(st.fm, before.fm)
        t_start = time.perf_counter()
        st.fm.set_boundary_values(ramp_values(st.fm.scene, 0.0))
        if before is None:
            result = relax(st.fm, st.solver, st.sampler.potential)
        else:
            result = settle(st.fm, st.solver, st.sampler.potential)
        records.append({"elements": n, "converged": bool(result.converged),
                        "energy_normalized": 2.0 * st.sampler.energy() / st.sampler.stiffness(),
                        "relaxation_steps": result.steps,
                        "newton_iterations": int(st.solver.snes.getIterationNumber()),
                        "message": result.message, "build_s": t_built - t0,
                        "start_s": t_start - t_built, "solve_s": st.solver.solve_time})
        stages.append(st)
        if not result.converged:  # the final mesh then starts from the last equilibrium
            log.warning(f"fem_ribbon: mesh.sequence: no equilibrium on {n} elements "
                        f"({result.message}); the sequence stops there")
            break
        log.info(f"fem_ribbon: mesh.sequence: {n} elements: {result.message}")
        before = st
    if before is None:  # not even the coarsest mesh: the final mesh relaxes the scene's start
        def start(fm):
            info = (initial or set_start)(fm) or {}
            return dict(info, sequence=records)
        return stages, start, records
    last = before

    def start(fm):
        t0 = time.perf_counter()
        interpolate_from(fm, last.fm)
        return {"sequence": records, "sequence_settles": True,
                "sequence_interpolation_s": time.perf_counter() - t0}
    return stages, start, records


def sequence_time(start_info):
    """The solve time of the sequence's stages and of the interpolations (s)."""
    records = start_info.get("sequence", ())
    return (sum(r["start_s"] + r["solve_s"] for r in records[1:])
            + (records[0]["solve_s"] if records else 0.0)
            + start_info.get("sequence_interpolation_s", 0.0))
