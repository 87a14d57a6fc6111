"""What a load path does at its steps besides Newton: one object instead of loose callbacks.

`run_load_path` (fem_ribbon.solver) asks a PathActions, at each step, to observe the converged
state, to recover a failed step, to polish a converged one (leave a saddle) and to break the
symmetry of a state Newton cannot leave.  The base class does nothing; `SceneActions` does what
a scene asks (its observables, output.stability, load.relax, the XDMF series and snapshots)
and keeps the state those actions share: the saddles left and the eigenvalues of the current
state, and the critical modes of the last symmetric state.
"""
import numpy as np
from mpi4py import MPI

from . import logs

__all__ = ["PathActions", "SceneActions"]


class PathActions:
    """The actions of a bare load path: observe nothing, recover nothing, polish nothing."""

    can_recover = False

    def observe(self, values, t):
        """Observables of the converged state at load fraction t (ramp values `values`)."""
        return {}

    def recover(self):
        """Try to reach an equilibrium from the predicted state of a failed step; True if so."""
        return False

    def polish(self):
        """Move a converged state to another equilibrium of the same load; True if it moved."""
        return False

    def _linking(self):
        """Lk of a closed ribbon (a callable), or None: an escape must not change it, since
        the model has no contact and a centre-line that passes through itself changes Lk by 2."""
        r = self.run
        if not (r.fm.closed and r.sampler.frame_closes()):
            return None
        from .observables import linking
        n = 4 * r.scene.mesh.elements + 1
        return lambda: linking(r.sampler, n)["linking_number"]

    def break_symmetry(self, index):
        """Move a symmetric state along its index-th critical mode; what was done, or None."""
        return None

    def snap(self, t, t_new):
        """From the last converged state (at load fraction t; the failed step's load, t_new,
        set), reach an equilibrium of another branch: a record of the attempt (`snapped`
        True or False), or None if no snap is tried."""
        return None

    def to_user(self, values):
        """The ramp values as a LoadStep records them."""
        return {k: np.asarray(v).tolist() for k, v in values.items()}


# the snap at a fold (SceneActions.snap): the push along the fold's mode (largest entry in x or
# q, in units of L or rad), the descents tried (the two sides of the mode), the proximal steps
# of each and the viscosities: a failing snap costs at most SNAP_SIDES * SNAP_STEPS proximal
# steps of at most STEP_NEWTON (fem_ribbon.relaxation) Newton iterations each
SNAP_AMPLITUDE = 0.05
SNAP_SIDES = 2
SNAP_STEPS = 60
SNAP_NU_START = 1.0e2
SNAP_NU_MAX = 1.0e6


def _peak(fm, mode):
    """max |mode| over the x and q dofs of all ranks (the scale of a push)."""
    shape = fm.space.dofs("x", "q")
    peak = np.max(np.abs(mode[shape]), initial=0.0)
    return max(fm.comm.allreduce(peak, op=MPI.MAX), np.finfo(float).tiny)


def _energy_at(fm, energy, u):
    """E at the state u, the formulation's state kept."""
    kept = fm.u.x.array.copy()
    fm.u.x.array[:] = u
    try:
        return energy()
    finally:
        fm.u.x.array[:] = kept


class SceneActions(PathActions):
    """The actions of a scene's run (fem_ribbon.simulation): observables and stability per
    step, saddles left, symmetry broken, relaxation after a failure, XDMF and snapshots."""

    def __init__(self, run):
        self.run = run
        scene, fm = run.scene, run.fm
        self.stability = scene.output.stability
        self.can_recover = scene.load.relax
        self.saddles_left, self.eigenvalues = [], None  # of the current state
        self._modes_state, self._modes = None, None      # the last symmetric state's modes
        self.written = 0
        self._stops = run.stops
        self.fm = fm
        # the planar reduction (fem_ribbon.planar) has no constrained-Hessian machinery: its
        # start's perturbation breaks the symmetry, and a fold is not snapped through
        self.in_plane = getattr(fm, "planar", False)

    def to_user(self, values):
        from .simulation import _user_values
        return _user_values(self.fm, values)

    def recover(self):
        from .relaxation import relax
        r = self.run
        with logs.quiet():
            return relax(r.fm, r.solver, r.sampler.potential, nu_start=1e2).converged

    def polish(self):
        """Leave a saddle along its unstable mode: every band reported is a local minimum.

        Without output.stability only a flat, straight state is checked: it is an equilibrium
        under any load that keeps the symmetry (an axially compressed strip), stable or not,
        and Newton converges to it from a flat start.
        """
        from .stability import is_flat_and_straight, leave_saddles
        r = self.run
        if self.in_plane:
            return False
        if not (self.stability or is_flat_and_straight(r.fm)):
            return False
        self.saddles_left, self.eigenvalues = leave_saddles(r.solver, r.sampler.potential,
                                                            invariant=self._linking())
        return any(d["escaped"] for d in self.saddles_left)

    def break_symmetry(self, index):
        """From a flat, straight state that Newton cannot leave, step along its index-th
        critical mode (the modes of one state are computed once for all its retries)."""
        from .solver import SYMMETRY_MODES
        from .stability import critical_modes, is_flat_and_straight
        fm = self.fm
        if self.in_plane or not is_flat_and_straight(fm):
            return None
        # the same answer on every rank: the eigensolve below is collective
        same = self._modes_state is not None and fm.comm.allreduce(
            bool(np.array_equal(self._modes_state, fm.u.x.array)), op=MPI.LAND)
        if not same:
            self._modes_state = fm.u.x.array.copy()
            self._modes = critical_modes(self.run.solver, SYMMETRY_MODES)
        if index >= len(self._modes):
            return None
        value, shares, mode = self._modes[index]
        fm.u.x.array[:] += mode
        fm.u.x.scatter_forward()
        return {"mode": index + 1, "eigenvalue": value,
                "mode_shares": {k: v for k, v in shares.items() if v > 1e-3}}

    def snap(self, t, t_new):
        """Snap-through at a fold of the load path, as a load-controlled strip does.

        Past a fold the branch has no equilibrium near the last one, so Newton fails at every
        increment.  The last state (at t), pushed either way along the lowest mode of its
        constrained Hessian (the fold's critical mode: its eigenvalue tends to 0 there), is
        relaxed at the new load (t_new) by the viscous descent of fem_ribbon.relaxation; the
        first converged end below the last energy is the state after the snap.  The cost is
        bounded: SNAP_SIDES descents of at most SNAP_STEPS proximal steps each, given up when
        a step needs a viscosity above SNAP_NU_MAX.  Off with `load.snap = false`.  Returns
        the record (`snapped` True or False, with what the descents reached), or None if off.
        """
        from .relaxation import INVARIANT_CHANGE, relax
        from .stability import constrained_hessian_modes
        r = self.run
        if self.in_plane or not r.scene.load.snap:
            return None
        fm, energy = r.fm, r.sampler.potential
        u0 = fm.u.x.array.copy()
        e0 = energy()
        values, _, modes = constrained_hessian_modes(r.solver, 2, vectors=True)
        mode = modes[:, 0] * (SNAP_AMPLITUDE / _peak(fm, modes[:, 0]))
        # the side the energy falls to first (the fold's cubic term) is descended first
        sides = sorted((1.0, -1.0), key=lambda sign: _energy_at(fm, energy, u0 + sign * mode))
        record = {"snapped": False, "t_from": float(t), "t": float(t_new),
                  "energy_before": e0, "mode_eigenvalues": [float(v) for v in values[:2]]}
        inv = self._linking()
        inv0 = inv() if inv else None
        tried = []
        for sign in sides[:SNAP_SIDES]:
            fm.u.x.array[:] = u0 + sign * mode
            with logs.quiet():
                res = relax(fm, r.solver, energy, nu_start=SNAP_NU_START, max_steps=SNAP_STEPS,
                            nu_max=SNAP_NU_MAX, done=lambda: energy() < e0 - 1e-9 * abs(e0))
            tried.append({"side": sign, "steps": res.steps, "energy": res.energy_end,
                          "max_abs_eta_prime_w": self._slope(), "converged": res.converged,
                          "stopped": res.stopped})
            same = inv is None or abs(inv() - inv0) < INVARIANT_CHANGE
            if res.converged and same and res.energy_end < e0 - 1e-9 * abs(e0):
                record.update(snapped=True, energy=res.energy_end, side=sign,
                              relaxation_steps=res.steps)
                return record
        fm.u.x.array[:] = u0
        record["attempts"] = tried
        return record

    def _slope(self):
        """max |eta' W| of the current state (Wunderlich), or None."""
        margin = self.run.solver.striction_margin()
        return float(2.0 * (1.0 - margin)) if np.isfinite(margin) else None

    def observe(self, values, t):
        from .simulation import _snapshot, point_observables
        from .stability import EIGENVALUES, constrained_hessian_eigenvalues, stability_record
        r = self.run
        obs = point_observables(r.fm, r.solver, r.sampler, r.scene.output.observables, r.scene)
        if self.saddles_left:
            obs["saddles_left"] = self.saddles_left
        if self.stability:
            ev = self.eigenvalues
            obs.update(stability_record(ev if ev is not None
                                        else constrained_hessian_eigenvalues(r.solver, EIGENVALUES)))
        self.saddles_left, self.eigenvalues = [], None
        if r.writer:
            r.writer.write(self.written + 1.0)
        self.written += 1
        if r.out and any(abs(t - s) < 1e-9 for s in self._stops):
            obs["snapshot"] = _snapshot(r.scene, r.fm, r.sampler, r.fields, values, r.out)
        return obs
