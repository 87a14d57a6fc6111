"""The two ends of a ribbon: the reference pose, Dirichlet conditions, pins and the closure.

A clamped end holds x and q, a pinned end holds x and two components of q (the end turns
about its pin axis), and a held Wunderlich end may hold eta.  Pins are imposed by rho ∈ CG_1²,
only with pinned ends: point multipliers of the pin conditions, kept at zero away from the
pinned vertices (dolfinx 0.5 has no global "Real" space).

A held end may slide along a lab axis (End.slide_axis, a roller): its x is then held
component by component, the one along the axis left free, where a dead force may act.

Closure: q(L) = ±q(0) h with h the turn by half_turns π + twist about d3 (closure.twist, rods
only, may be ramped: h turns continuously, the sign is kept).  Both signs close the frame; they
differ by a 2π turn, which changes Lk by one, so the sign is taken from the start's own
continuous quaternion (closure_sign).  A start with the other sign, or a sign jump inside it,
makes the CG quaternion pass through 0 in one element: a hidden 2π turn of the frame, at no
energy cost if the strain penalty is not integrated exactly (see the strain penalty in
fem_ribbon.lagrangian, and Sampler.min_quaternion_norm, which flags it).
"""
import numpy as np

import dolfinx.fem as fem

from . import compat, kinematics as kin
from .scene import ramp_values

__all__ = ["Ends", "pin_rows", "START", "END"]

START, END = 1, 2  # facet tags of the two end vertices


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


class Ends:
    """Boundary conditions of a Formulation: what each end holds, and its prescribed values."""

    def __init__(self, formulation):
        self.fm = formulation
        self.closure_sign = 1.0  # q(L) = ±q(0) h: the sign the starting state has
        self.params = {}         # the ramp values of the current boundary values
        self.values = {}         # key -> (Function, field, S0, value) of each Dirichlet condition
        self.bcs = []
        # local dofs (ghosts included) of the zero conditions on point-multiplier fields: they
        # touch every cell, so lifting them would cost a Jacobian assembly per residual
        self.zero_dofs = np.zeros(0, dtype=np.int32)
        self.zero_bcs = []
        self.valued_bcs = []  # the conditions with prescribed values: all but zero_bcs

    def position(self, name):
        """S of the end `name` [L]."""
        return 0.0 if name == "start" else self.fm.length

    @property
    def pinned(self):
        """Names of the pinned ends."""
        return [n for n, e in self.fm.scene.ends.items() if e.type == "pinned"]

    def pin_rows(self, name):
        """The two quaternion rows b with b·q = 0 at a pinned end (reference frame there)."""
        q_c = self.fm.reference.quaternion(self.position(name))
        return pin_rows(q_c, self.fm.scene.ends[name].pin_axis)

    def build(self):
        """The Dirichlet conditions of both ends (and of the closure), at the scene's values."""
        fm = self.fm
        for name, e in fm.scene.ends.items():
            S0 = self.position(name)
            if e.type == "free" and not (fm.closed and name == "end"):
                continue
            if e.slide_index is None or (fm.closed and name == "end"):
                self._add(f"{name}.x", "x", S0)
            else:  # a roller: the component along the slide axis is free
                for i in range(3):
                    if i != e.slide_index:
                        self._add(f"{name}.x{i}", "x", S0, component=i)
            if fm.closed and name == "end":
                # with the start clamped (the gauge), closure is the end clamped at the start's
                # pose turned by half_turns * pi + twist about d3: x(L) = x(0), q(L) = ±q(0) h
                self._add("end.q", "q", S0)
                continue
            if e.type == "clamped":
                self._add(f"{name}.q", "q", S0)
            if fm.has_eta and e.eta != "natural":
                self._add(f"{name}.eta", "eta", S0, value=e.eta)
            elif fm.angle and e.eta not in (None, "natural"):  # e.g. a closed band's phase
                self._add(f"{name}.theta", "theta", S0, value=float(np.arctan(e.eta)))
        if self.pinned:
            self._zero_away_from("rho", [self.position(n) for n in self.pinned])
        if fm.seam_eta:
            self._zero_away_from("rho_phase", [0.0])
        self.set_values({})

    def _zero_away_from(self, field, positions):
        """Dirichlet zero on every dof of a point-multiplier field except those at `positions`."""
        sub, V = self.fm.space.sub(field)
        keep = np.concatenate([compat.locate_dofs_at(sub, V, S0)[1] for S0 in positions])
        n_local = V.dofmap.index_map.size_local + V.dofmap.index_map.num_ghosts
        all_dofs = np.arange(n_local * V.dofmap.index_map_bs, dtype=np.int32)
        collapsed = np.setdiff1d(all_dofs, keep)
        parent = np.asarray(self.fm.space.collapse(field)[1], dtype=np.int32)[collapsed]
        zero = fem.Function(V)
        self.zero_bcs.append(fem.dirichletbc(zero, [parent, collapsed], sub))
        self.bcs.append(self.zero_bcs[-1])
        self.zero_dofs = np.union1d(self.zero_dofs, parent).astype(np.int32)

    def _add(self, key, field, S0, value=None, component=None):
        """A Dirichlet condition on `field` (or on one component of it) at the vertex S0."""
        space = self.fm.space
        sub, V = space.sub(field) if component is None else space.component(field, component)
        g = fem.Function(V)
        dofs = compat.locate_dofs_at(sub, V, S0)
        self.values[key] = (g, field, S0, value, component)
        self.valued_bcs.append(fem.dirichletbc(g, dofs, sub))
        self.bcs.append(self.valued_bcs[-1])

    def closure_angle(self, params):
        """half_turns π + twist [rad]: the closure turns the start's frame by this about d3."""
        twist = params.get("closure.twist", self.fm.scene.closure.twist)
        return np.pi * self.fm.half_turns + float(np.ravel(twist)[0])

    def start_closure_angle(self):
        """The closure angle at the start of the load path (a ramped twist at its start)."""
        return self.closure_angle(ramp_values(self.fm.scene, 0.0))

    def state(self, name, params):
        """Prescribed (position, quaternion) of a supported end under ramp values `params`."""
        fm = self.fm
        if fm.closed and name == "end":
            X0, q0 = self.state("start", params)
            h = kin.rotation_quaternion(kin.E[2], self.closure_angle(params), np.cos, np.sin)
            return X0, self.closure_sign * np.asarray(kin.qmul(tuple(q0), h), float)
        e = fm.scene.ends[name]
        S0 = self.position(name)
        disp = np.asarray(params.get(f"{name}.displacement", e.displacement), float)
        angle = float(np.ravel(params.get(f"{name}.rotation_angle", e.rotation_angle))[0])
        X0 = fm.reference.position(S0).ravel() + disp
        q0 = kin.qmul(kin.rotation_quaternion(e.rotation_axis, angle),
                      fm.reference.quaternion(S0))
        return X0, np.asarray(q0, float)

    def set_values(self, params):
        """Update Dirichlet values and load constants for ramp values `params`."""
        self.params = dict(params)
        for key, (g, field, S0, value, component) in self.values.items():
            X0, q0 = self.state(key.split(".")[0], params)
            v = {"x": X0, "q": q0}.get(field, params.get(key, value))
            v = np.atleast_1d(np.asarray(v, dtype=float))
            v = v if component is None else v[component:component + 1]
            # the interpolant of a constant in a Lagrange space: every nodal dof is the constant
            g.x.array.reshape(-1, len(v))[:] = v
        c = self.fm.c
        for key, value in params.items():
            if key in c:
                c[key].value = np.asarray(value, dtype=float).reshape(c[key].value.shape)

    def keep_closure_sign(self, frame):
        """A closed ribbon: take the sign of q(L) = ±q(0) h from the starting frame at S = L.

        Taken once, at the closure angle of the start of the path (with a ramped
        closure.twist, h then turns continuously and keeps that sign)."""
        if not self.fm.closed:
            return
        _, q0 = self.state("start", self.params)
        h = kin.rotation_quaternion(kin.E[2], self.start_closure_angle(), np.cos, np.sin)
        q_end = np.asarray(kin.qmul(tuple(q0), h), float)
        L = self.fm.length
        self.closure_sign = 1.0 if np.dot(q_end, np.asarray(frame(L), float)) >= 0 else -1.0
        self.set_values(self.params)
