"""Cheap checks of a converged state that flag an answer the model gives but the user did not
mean: logged as warnings (the `logging` module), never errors.

`warn_rigid_twist`: a developable ribbon (Sadowsky, Wunderlich) is rigid to first order against
twist from a flat state: omega3 = eta omega1 vanishes with omega1, so a dead end moment about
the tangent is carried at no strain by the multiplier M3 = lambda_d (M2 = lambda_g likewise
carries in-plane moments).  The flat state (eta = 0) is then an equilibrium, but a saddle of
the potential: a bent and slanted state (omega1 ≠ 0, eta ≠ 0) lets the moment work.  Newton
from a flat start stays on the flat one and reports zero energy, silently.
"""
import logging

import numpy as np
from mpi4py import MPI

from . import compat, kinematics as kin
from .units import MOMENT

__all__ = ["rigid_twist", "warn_rigid_twist", "twisted_inflections", "warn_twisted_inflection"]

log = logging.getLogger(__name__)
TOL = np.sqrt(np.finfo(float).eps)  # relative: "zero" is below this share of its scale
TWIST_SHARE = 1e-2  # |omega3| at a sign change of omega1, over max |omega|, that counts as twisted


def _max_flat_strain(fm):
    """max |omega1|, |omega3| over the owned dofs [1/L]: 0 for a flat, untwisted ribbon."""
    V, dofs = fm.space.collapse("omega")
    owned = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
    omega = fm.u.x.array[dofs[:owned]].reshape(-1, 3)
    local = float(np.max(np.abs(omega[:, [0, 2]]))) if len(omega) else 0.0
    return fm.comm.allreduce(local, op=MPI.MAX)


def rigid_twist(fm):
    """[(end name, M·d3 [B/L])] of the free ends whose dead moment twists a developable ribbon
    that stayed flat and untwisted: the twisting part of the moment does no work.  Collective."""
    if not (fm.is_ribbon and fm.has_eta):  # the rod and the corrected Sadowsky energy twist
        return []
    q = fm.space.get(fm.u, "q")
    twisted, strain = [], None
    for name, end in fm.scene.ends.items():
        if end.type != "free" or (fm.closed and name == "end"):
            continue
        m = np.asarray(fm.c[f"{name}.moment"].value, dtype=float)  # dimensionless: B/L = 1
        if np.linalg.norm(m) <= TOL:  # no moment, relative to the moment scale B/L
            continue
        S = fm.ends.position(name)
        qe = compat.eval_at_points(q, [[S, 0.0, 0.0]])[0]
        d3 = np.array(kin.rotate(tuple(qe), kin.E[2]), dtype=float)
        m3 = float(np.dot(m, d3 / np.linalg.norm(d3)))
        if abs(m3) <= TOL:  # no twisting moment, relative to the moment scale B/L
            continue
        strain = _max_flat_strain(fm) if strain is None else strain
        # a ribbon that answers the moment takes strains of its order (omega L ~ M L/B)
        if strain <= TOL * abs(m3):
            twisted.append((name, m3))
    return twisted


def warn_rigid_twist(fm):
    """Log a warning (rank 0) for every end of `rigid_twist`; returns that list.  Collective."""
    found = rigid_twist(fm)
    if fm.comm.rank != 0:
        return found
    unit = fm.scales.factor(MOMENT)
    for name, m3 in found:
        log.warning(
            "fem_ribbon: the dead moment %s.moment (at S = %g) has a twisting part M·d3 = "
            "%.6g [N m] (%.3g B/L) that does no work: the ribbon stayed flat and untwisted (omega1 = "
            "omega3 = 0), and a developable ribbon (model '%s') is rigid to first order "
            "against twist from a flat state (omega3 = eta omega1), so M3 is a reaction and "
            "the solve converged to this zero-strain state, a saddle of the potential.  Start "
            "off the flat state (a slanted generatrix and a small bend: e.g. initial.eta = 0.5 "
            "and initial.perturbation = 0.05 about the width axis, the default "
            "perturbation_axis), or use model 'sadowsky_corrected' (finite for pure twist) or "
            "'rod'", name, fm.ends.position(name) * fm.scales.length, m3 * unit, m3,
            fm.scene.model)
    return found


def _strain_nodes(fm):
    """(S, omega1, omega3) at every dof node of omega on every rank [solve units], by S."""
    V, dofs = fm.space.collapse("omega")
    n = V.dofmap.index_map.size_local
    S = V.tabulate_dof_coordinates()[:n, 0]
    omega = fm.u.x.array[dofs[:n * V.dofmap.index_map_bs]].reshape(n, -1)
    rows = np.column_stack([S, omega[:, 0], omega[:, 2]])
    rows = np.concatenate(fm.comm.allgather(rows))
    return rows[np.argsort(rows[:, 0], kind="stable")]


def twisted_inflections(fm):
    """[S [solve units]] where a Sadowsky strip's omega1 changes sign between neighbouring
    strain nodes (inside an element, or across a node where the DG strains jump) while
    |omega3| there exceeds TWIST_SHARE of max |omega|.  Collective."""
    if fm.scene.model != "sadowsky" or "omega" not in fm.index:
        return []
    rows = _strain_nodes(fm)
    scale = float(np.max(np.abs(rows[:, 1:]))) if len(rows) else 0.0
    if scale == 0.0:
        return []
    w1, w3 = rows[:, 1], rows[:, 2]
    flips = np.flatnonzero(w1[:-1] * w1[1:] < 0.0)
    twisted = flips[np.minimum(np.abs(w3[flips]), np.abs(w3[flips + 1])) > TWIST_SHARE * scale]
    found = []
    for S in 0.5 * (rows[twisted, 0] + rows[twisted + 1, 0]):  # one S per inflection
        if not found or S - found[-1] > 1e-6 * fm.length:
            found.append(float(S))
    return found


def warn_twisted_inflection(fm):
    """Log a warning (rank 0) if `twisted_inflections` finds any; returns them.  Collective."""
    found = twisted_inflections(fm)
    if found and fm.comm.rank == 0:
        L = fm.scales.length
        log.warning(
            "fem_ribbon: Sadowsky's energy (D W/2)(omega1² + omega3²)²/omega1² is not integrable "
            "where omega1 changes sign while omega3 ≠ 0, as it does here near S = %s: the exact "
            "strip's strains jump there (at M1 = 0), and this discretisation pins that jump at a "
            "node or smears it over one element, so this state's stability, and any threshold "
            "along its path, depend on the mesh.  For mesh-converged stability use model "
            "'wunderlich' with the strip's width", ", ".join(f"{S * L:.4g}" for S in found[:6]))
    return found
