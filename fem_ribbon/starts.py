"""Starting states: the reference configuration, a given frame, another formulation's state,
and the Möbius band.

`set_reference_state` is the planar reference (or a helix of constant strains) turned by the
scene's perturbation; `set_frame_state` builds x = ∫ d3 from any frame, with the strains (and
a slope variable) of that frame; `interpolate_from` takes the fields of another formulation of
the same scene shape, e.g. on a coarser mesh.

`mobius_start` takes the Ritz approximation of Sadowsky's Möbius band
(fem_ribbon.reference.mobius_ritz, an independent numpy/scipy computation), which has its
flat point (omega1 = 0) at S = 0 and there an eta jump that Sadowsky's energy does not see.
For the finite element state:

- the arc-length origin moves by L/2, so the flat point sits mid-band and the FE seam lies on
  the other point of the two-fold axis, where eta' = 0 (the phase condition of a closed band);
- the frame is re-posed so that the new S = 0 has the reference pose (the clamp);
- the eta jump 2 eta0 is spread as eta0 tanh(S/delta) over delta = 1.5 W, so that
  |eta' W| ≈ 2 eta0 / 1.5 < 2: inside Wunderlich's domain (eq:logArgumentPositive1).

It is only a start: it is not an equilibrium of Wunderlich's model and must be relaxed.
"""
import dataclasses
import functools

import numpy as np
import ufl

from . import compat, kinematics as kin

__all__ = ["set_start", "set_reference_state", "set_frame_state", "project_strains",
           "interpolate_from", "State", "capture_state", "from_state", "mobius_start"]

HALF_TURN = (0.0, 1.0, 0.0, 0.0)  # rotation by pi about E3 = e_x


def set_start(formulation):
    """Set the scene's starting state (initial.shape): reference, helix or mobius."""
    if formulation.scene.initial.shape == "mobius":
        return mobius_start(formulation)
    formulation.set_reference_state()  # the planar reduction has its own (fem_ribbon.planar)
    return {}


def set_reference_state(fm):
    """Start from the reference configuration, plus the scene's rotation perturbation."""
    init = fm.scene.initial
    L = fm.length
    eps, axis, mode = init.perturbation, init.perturbation_axis, init.perturbation_mode
    shape = np.cos if init.perturbation_shape == "cos" else np.sin

    helix = np.asarray(init.helix_strains, float)
    Omega = sum(w * np.asarray(e) for w, e in zip(helix, kin.E))
    rate = np.linalg.norm(Omega)

    # a closed ribbon's start carries its closure angle (half_turns π + closure.twist, at the
    # start of the path) as a uniform twist about d3: the closure fixes the frame at L only up
    # to whole turns, and the start's own quaternion picks which (the closure sign), so an
    # untwisted start would close untwisted (Lk = 0)
    twist = fm.ends.start_closure_angle() / L if fm.closed else 0.0

    def frame(S):
        if init.shape == "helix":  # constant material strains: q = exp(S Omega / 2)
            qr = kin.rotation_quaternion(Omega / rate, rate * S, np.cos, np.sin)
        else:
            qr = fm.reference.quaternion(S)
        qr = kin.qmul(qr, kin.rotation_quaternion(kin.E[2], twist * S, np.cos, np.sin))
        qp = kin.rotation_quaternion(axis, eps * shape(mode * np.pi * S / L), np.cos, np.sin)
        return kin.qmul(qp, qr)

    set_frame_state(fm, frame, init.eta)


def set_frame_state(fm, frame, eta=0.0):
    """Start from a frame S -> quaternion (numpy), x = ∫ d3 from x(0) = 0, and eta (a
    constant or a function of S).

    The strains are set to those of the frame; a closed ribbon keeps the quaternion sign
    the frame has at S = L.
    """
    L = fm.length
    S_fine = np.linspace(0.0, L, 4001)
    d3 = np.array(kin.rotate(frame(S_fine), kin.E[2]))
    x_fine = np.concatenate([np.zeros((3, 1)), np.cumsum(0.5 * (d3[:, 1:] + d3[:, :-1])
                             * np.diff(S_fine), axis=1)], axis=1)
    fm.u.x.array[:] = 0.0
    fm.space.set(fm.u, "x", lambda p: np.array([np.interp(p[0], S_fine, xi) for xi in x_fine]))
    fm.space.set(fm.u, "q", lambda p: np.array(frame(p[0])))
    if fm.has_eta:
        fm.space.set(fm.u, "eta", lambda p: np.broadcast_to(eta(p[0]) if callable(eta) else eta,
                                                            p.shape[1:]).copy())
    elif fm.angle:  # eta = tan theta
        fm.space.set(fm.u, "theta", lambda p: np.arctan(np.broadcast_to(
            eta(p[0]) if callable(eta) else eta, p.shape[1:])))
    fm.u.x.scatter_forward()
    project_strains(fm)
    if fm.angle:  # omega1 = mu cos²theta: the amplitude of the frame's bending
        fm.space.set(fm.u, "mu", fm.f["omega"][0] / ufl.cos(fm.f["theta"]) ** 2)
        fm.u.x.scatter_forward()
    fm.slope.project(fm)
    fm.ends.keep_closure_sign(frame)


def project_strains(fm):
    """Set the strain unknowns to the strains of the current frame (interpolated)."""
    fm.space.set(fm.u, "omega", ufl.as_vector(fm.strains_of_frame()))
    fm.u.x.scatter_forward()


def interpolate_from(fm, other):
    """Take every field of another formulation of the same scene shape (e.g. a coarser mesh)
    by point evaluation: the start of a finer solve, or of a different degree."""
    for name in fm.names:
        if name not in other.index:
            continue
        src = other.space.get(other.u, name)
        shape = src.ufl_shape
        jumps = compat.is_discontinuous(src.function_space)

        def values(p, src=src, shape=shape, jumps=jumps):
            # the points come cell by cell; nudged towards their cell's middle, a point on a
            # coarse vertex takes the value from the side of its own cell (DG fields jump).
            # A continuous field is evaluated where it is asked: a nudged vertex value would
            # depend on which of its two cells the partition writes last
            if jumps:
                cells = fm.mesh.topology.index_map(1)
                P = p.reshape(3, cells.size_local + cells.num_ghosts, -1)
                p = (P + 1e-8 * (P.mean(axis=2, keepdims=True) - P)).reshape(3, -1)
            v = _eval_gathered(src, p.T, fm.comm)
            return v.reshape(p.shape[1], -1).T if shape else v.reshape(-1)
        fm.space.set(fm.u, name, values)
    fm.u.x.scatter_forward()
    fm.ends.closure_sign = other.ends.closure_sign
    fm.set_boundary_values(other.ends.params)


@dataclasses.dataclass(frozen=True)
class State:
    """A formulation's unknowns on this rank (ghosts included), its closure sign and the
    signature of its space: the start of another run on the same space."""
    array: np.ndarray
    closure_sign: float
    signature: tuple


def _signature(fm):
    """What must agree for a dof array to mean the same state: element, sizes, rank, mesh."""
    imap = fm.W.dofmap.index_map
    x = fm.mesh.geometry.x
    return (str(fm.W.ufl_element()), imap.size_global, imap.size_local, imap.num_ghosts,
            fm.comm.size, fm.comm.rank, x.shape, float(np.sum(x * np.arange(1, x.size + 1)
                                                              .reshape(x.shape))))


def capture_state(fm):
    """The current state of `fm`, copied."""
    return State(fm.u.x.array.copy(), float(fm.ends.closure_sign), _signature(fm))


def from_state(state):
    """An `initial` for simulation.run: set a formulation to `state`, taken from a run on the
    same space (same model fields, mesh, degree and MPI partition); exact, unlike
    interpolate_from.  Raises ValueError when the spaces differ."""
    def initial(fm):
        if _signature(fm) != state.signature:
            raise ValueError("initial state: it was captured on another space (model, mesh, "
                             "degree or MPI partition differ); use starts.interpolate_from")
        fm.u.x.array[:] = state.array
        fm.ends.closure_sign = state.closure_sign
        fm.ends.set_values(fm.ends.params)
        return {"from_state": True}
    return initial


def _eval_gathered(function, points, comm):
    """Values of a function of another mesh at this rank's points (n, 3).

    The two meshes are partitioned independently, so a point of this rank may lie on another
    rank of the source: every rank's points are gathered (the 1D meshes are small), evaluated
    once collectively (compat.eval_at_points, identical on every rank), and each rank keeps
    its own slice.  Collective: every rank calls it once per field (Function.interpolate
    calls its callable once per rank, with or without cells).
    """
    counts = comm.allgather(len(points))
    everyone = np.concatenate(comm.allgather(np.asarray(points, dtype=np.float64).reshape(-1, 3)))
    start = sum(counts[:comm.rank])
    return compat.eval_at_points(function, everyone)[start:start + counts[comm.rank]]


@functools.lru_cache(maxsize=4)
def _ritz_band(modes, chirality=1.0):
    """Sadowsky's Ritz band of length 2π (fem_ribbon.reference.mobius_ritz), computed once per
    process: it depends on neither the mesh nor the width.  Its closure is integrated on 500
    cells (4th-order Magnus: closure and U to ~1e-8), ample for a start that is relaxed next;
    the reference's own default of 2000 is for its benchmark.  Two structured SLSQP starts:
    the reference's other two reach the same band, or its mirror image, and take several
    times longer.  The band, or its mirror image (eta and omega3 negated), with the sign of
    Lk = `chirality`/2: both close, with the same U, and the search alone would pick one by
    round-off."""
    from .reference import mobius_ritz as ritz
    result = ritz.solve(M=modes, n=500, starts=2, seed=0)
    if np.sign(result["Lk"]) != np.sign(chirality):
        c = np.array(result["coefficients"], float)
        c[2 * modes:4 * modes] *= -1.0  # the eta modes, then the eta jump
        c[-1] *= -1.0
        result = ritz.assemble(c, result["n"])
    return result


def mobius_start(formulation, modes=8, spread=1.5):
    """Set the formulation's state to the shifted, smoothed Ritz Möbius band."""
    fm = formulation
    L = fm.length
    result = _ritz_band(modes, float(np.sign(fm.half_turns)) or 1.0)
    eta0 = float(result["coefficients"][-1])
    delta = spread * float(fm.c["ribbon.width"].value) * (2.0 * np.pi / L)
    scale = L / (2.0 * np.pi)  # the Ritz band has length 2 pi: strains scale as 1 / length

    # q(S + L) = ± q(S) h, h a half-turn about d3, with the sign that makes the extension
    # continuous: both signs close the frame, but a CG quaternion interpolating a sign jump
    # passes through 0 in one element, a 2π turn of the frame there that the strains and the
    # quadrature do not see (it was so at the flat point, |q|² = 2e-4 between nodes)
    q_end = np.array(result["quaternion"](np.array([2.0 * np.pi])))[:, 0]
    q_next = np.array(kin.qmul(tuple(np.array(result["quaternion"](np.array([0.0])))[:, 0]), HALF_TURN))
    lift = 1.0 if np.dot(q_end, q_next) >= 0.0 else -1.0

    def q_ext(S):  # S in [0, 2L)
        S = np.asarray(S, float) / scale
        over = S > 2.0 * np.pi
        q = np.array(result["quaternion"](np.where(over, S - 2.0 * np.pi, S)))
        if over.any():
            q[:, over] = lift * np.array(kin.qmul(tuple(q[:, over]), HALF_TURN))
        return q

    def eta_ext(S):  # eta anti-periodic; its jump at the flat point smoothed
        S = np.asarray(S, float) / scale
        over = S > 2.0 * np.pi
        Sm = np.where(over, S - 2.0 * np.pi, S)
        z = np.sin(Sm / 2.0)  # > 0 on (0, 2 pi), ~ S/2 near the flat point
        e = result["eta"](Sm) - eta0 * np.sign(z) + eta0 * np.tanh(2.0 * z / delta)
        return np.where(over, -e, e)

    q_mid = kin.qconj(tuple(q_ext(np.array([0.5 * L]))[:, 0]))
    set_frame_state(fm, lambda S: np.array(kin.qmul(q_mid, tuple(q_ext(np.asarray(S) + 0.5 * L)))),
                       lambda S: eta_ext(np.asarray(S) + 0.5 * L))
    return {"ritz_energy_normalized": float(result["U"]), "ritz_modes": modes,
            "ritz_closure_residual": float(result["closure_residual"]), "eta_jump_spread": delta}
