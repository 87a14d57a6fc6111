"""Point values of the solution and the observables recorded along the load path."""
import functools

import numpy as np
import ufl


from . import compat, exact, kinematics as kin, model_choice
from .functionals import Functionals
from .units import FIELD_DIMENSIONS, ONE

__all__ = ["Sampler", "observe", "linking"]


class Sampler:
    """Evaluates the unknowns and derived fields of a Formulation at arc-length stations, in the
    user's units (the formulation itself is dimensionless: fem_ribbon.units)."""

    def __init__(self, formulation):
        self.fm = fm = formulation
        omega = fm.f["omega"]
        gap = fm.quaternion_gap()
        delta = model_choice.energy_change_density(fm)
        # one form for every scalar observable: a JIT module each would cost a C compilation
        # each on a cold cache, while assembling the unused ones costs next to nothing
        self._functionals = Functionals(fm.mesh, {
            "energy": fm.energy_density * fm.dx,
            "loads": fm.load_potential(),
            "twist": omega[2] * fm.dx,
            "unresolved": 4.0 * ufl.dot(gap, gap) * fm.dx,
            "resolved": ufl.dot(omega, omega) * fm.dx,
            # what model_choice.assess reports the other model would change
            "energy_change": 0 if delta is None else delta * fm.dx,
        })
        self._tree = compat.bounding_box_tree(fm.mesh)  # the mesh never moves
        self._copies = {}  # field name -> its Function, refreshed from the state at each use

    @property
    def scales(self):
        """The formulation's units (read each time: Formulation.retarget changes them)."""
        return self.fm.scales

    @property
    def length(self):
        """L [m]."""
        return self.fm.length * self.fm.scales.length

    def field(self, name):
        """A standalone copy of one unknown field."""
        return self.fm.space.get(self.fm.u, name)

    def _current(self, name):
        """One unknown field of the current state, in a Function built once per field: under
        MPI each new Function sets up its ghost exchange, a collective, and `at` runs at every
        load step."""
        f = self._copies[name] = self.fm.space.get(self.fm.u, name, out=self._copies.get(name))
        return f

    def at(self, S, names=("x", "q", "R", "omega", "M", "eta", "lam")):
        """Dict of arrays (n, ...) at stations S [m], in the user's units; adds d1, d2, d3 and
        M_spatial."""
        S = np.atleast_1d(np.asarray(S, dtype=float)) / self.scales.length
        pts = np.zeros((len(S), 3))
        pts[:, 0] = np.clip(S, 0.0, self.fm.length)
        embed = getattr(self.fm, "embed_point_values", None)  # the planar reduction's 3D values
        # the cells holding the points are found, and the values gathered, once for all the
        # fields: each eval_at_points is two collectives
        if embed is not None:
            planar = list(self.fm.names)
            values = dict(zip(planar, compat.eval_many_at_points(
                [self._current(n) for n in planar], pts, self._tree)))
            raw = embed(values.__getitem__, names)
        else:
            names = [n for n in names if n in self.fm.index]
            raw = dict(zip(names, compat.eval_many_at_points([self._current(n) for n in names],
                                                             pts, self._tree)))
        out = {n: v * self.scales.factor(FIELD_DIMENSIONS.get(n, ONE)) for n, v in raw.items()}
        q = out["q"].T
        d = [np.array(kin.rotate(q, e)).T for e in kin.E]
        out["d1"], out["d2"], out["d3"] = d
        if "M" in out:
            out["M_spatial"] = sum(out["M"][:, [i]] * d[i] for i in range(3))
        if "eta" in out:
            out["eta"] = out["eta"][:, 0]
        return out

    def min_quaternion_norm(self, per_element=16):
        """min |q|² over per_element × (number of elements) uniform stations [-]: 1 at the
        nodes (the gauge); well below 1 flags a frame that turns fast between nodes (q through
        0 is a hidden 2π turn)."""
        n = self.fm.mesh.topology.index_map(1).size_global
        q = self.at(np.linspace(0.0, self.length, n * per_element + 1), names=("q",))["q"]
        return float(np.min(np.sum(q**2, axis=1)))

    def energy(self):
        """Elastic energy E = ∫ e dS [J]."""
        return self._functionals.values()["energy"] * self.scales.energy

    def energy_change(self):
        """∫ (e_other − e) dS [J] (model_choice.energy_change_density), 0 for models without."""
        return self._functionals.values()["energy_change"] * self.scales.energy

    def potential(self):
        """Total potential energy E − Σ F·x of the dead end forces [J]: what a stable
        equilibrium minimises (dead end moments, not conservative, are left out)."""
        v = self._functionals.values()
        return (v["energy"] + v["loads"]) * self.scales.energy

    def total_twist(self):
        """∫ omega3 dS [rad]: the frame's turns about the centre-line."""
        return self._functionals.values()["twist"]

    def frame_closes(self):
        """Whether d1(L) = ±d1(0) by the closure: a closure angle that is a multiple of π."""
        turns = self.fm.ends.closure_angle(self.fm.ends.params) / np.pi
        return abs(turns - round(turns)) <= 8.0 * np.finfo(float).eps * max(1.0, abs(turns))

    def stiffness(self):
        """D W at the current width (ribbon) or B1 (rod) [N m²]: the energy normalization."""
        return self.fm.current_stiffness() * self.scales.stiffness

    def unresolved_rotation(self):
        """4∫|q' − ½ q omega|² / ∫|omega|² (≈ ∫|Omega(q) − omega|² / ∫|omega|²): frame rotation
        the DG strains do not see [-].

        Small (O(h^2k)) on resolved solutions; a large value flags elements where the frame
        turns inside the element at no energy cost (see Formulation, strain_penalty).  The
        polynomial form is integrated exactly, so a q passing through 0 inside an element shows.
        """
        v = self._functionals.values()
        return v["unresolved"] / max(v["resolved"], 1e-300)


def _rotation_angle(q):
    """Signed rotation angle [rad] of quaternion q and its unit axis."""
    q = np.asarray(q, float) / np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    s = np.linalg.norm(q[1:])
    axis = q[1:] / s if s > 0 else np.array([1.0, 0.0, 0.0])
    return 2.0 * np.arctan2(s, q[0]), axis


def observe(sampler, names, scene, solver=None):
    """The scene's observables for the current state, as a flat dict of floats and lists."""
    L = sampler.length
    ends = sampler.at([0.0, L])
    out = {}
    curve = functools.lru_cache(maxsize=2)(lambda n: _curve(sampler, n))  # shared samples
    for name in names:
        if name == "energy":
            E = sampler.energy()
            out["energy"] = E
            out["energy_normalized"] = 2.0 * E / sampler.stiffness()  # U = 2E/(D W)
        elif name == "end_force":
            out["end_force"] = ends["R"][1].tolist()
            out["start_force"] = ends["R"][0].tolist()
        elif name == "end_moment":
            out["end_moment"] = ends["M_spatial"][1].tolist()
            out["start_moment"] = ends["M_spatial"][0].tolist()
        elif name == "end_position":
            out["end_position"] = ends["x"][1].tolist()
        elif name == "end_rotation":
            for i, end in enumerate(("start", "end")):
                angle, axis = _rotation_angle(ends["q"][i])
                out[f"{end}_rotation_angle"] = angle
                out[f"{end}_rotation_axis"] = axis.tolist()
        elif name == "midspan_deflection":
            mid = sampler.at([0.5 * L])["x"][0]
            chord = ends["x"][1] - ends["x"][0]
            rel = mid - ends["x"][0]
            n = np.linalg.norm(chord)
            # a closed centre-line's chord is round-off in a random direction: its midspan
            # deflection is the distance from x(0) to x(L/2) (a ring's diameter)
            closed = scene.closure.closed or n == 0.0
            perp = rel if closed else rel - (np.dot(rel, chord) / n**2) * chord
            out["midspan_deflection"] = float(np.linalg.norm(perp))
        elif name == "elastica":
            out.update(_elastica(sampler, ends, L))
        elif name == "linking":
            out.update(linking(sampler, 4 * scene.mesh.elements + 1, curve))
        elif name == "symmetry":
            out.update(symmetry(sampler, 8 * scene.mesh.elements + 1, curve))
        elif name == "unresolved_rotation":
            out["unresolved_rotation"] = sampler.unresolved_rotation()
            out["min_quaternion_norm"] = sampler.min_quaternion_norm()
    return out


def _curve(sampler, n):
    """Stations S [m], centre-line x [m] (closed exactly) and d1 at n uniform stations."""
    S = np.linspace(0.0, sampler.length, n)
    v = sampler.at(S, names=("x", "q"))
    x = v["x"].copy()
    x[-1] = x[0]  # closed to solver tolerance; make it exact for the Gauss integral
    return S, x, v["d1"]


def linking(sampler, n, curve=None):
    """Twist, writhe and linking number of the centre-line framed by d1 (Călugăreanu–White),
    on n stations (n − 1 even), each Richardson-extrapolated from n and (n + 1)/2 stations.

    The stations include the nodes at both levels, so each element's polygon error has the
    smooth h², h⁴ expansion; the extrapolation then buys more than doubling n, which costs
    four times as much in the O(n²) writhe (4 stations per element, extrapolated, give Lk
    closer to its half-integer than 16 did unextrapolated).  A closure angle that is not a multiple of π
    (closure.twist) leaves d1(L) ≠ ±d1(0): no linking number then, and the twist is
    (1/2π) ∫ omega3 dS, the turns of the frame."""
    from .topology import twist, writhe
    S, x, d1 = (curve or (lambda n: _curve(sampler, n)))(n)
    Wr = writhe(x, S, extrapolate=True)
    if not sampler.frame_closes():
        return {"twist": sampler.total_twist() / (2.0 * np.pi), "writhe": Wr}
    Tw = twist(d1, x, S, extrapolate=True)
    return {"twist": Tw, "writhe": Wr, "linking_number": Tw + Wr}


def symmetry(sampler, n, curve=None):
    """Best two-fold rotation S -> S0 − S of the centre-line: misfit [m], angle [rad], S0 [m]."""
    from .symmetry import two_fold_symmetry
    S, x, _ = (curve or (lambda n: _curve(sampler, n)))(n)
    sym = two_fold_symmetry(x, S)
    return {"symmetry_misfit": sym["misfit"], "symmetry_angle": sym["angle"],
            "symmetry_S0": sym["S0"]}


def _elastica(sampler, ends, L):
    """Pinned–pinned planar elastica in the (e_x, e_z) plane, beside its closed form."""
    alpha = abs(2.0 * np.arctan2(ends["q"][0][2], ends["q"][0][0]))
    P = -ends["R"][0][0]
    P_E = np.pi**2 * sampler.stiffness() / L**2
    Delta = L - (ends["x"][1][0] - ends["x"][0][0])
    w_mid = abs(sampler.at([0.5 * L], names=("x", "q"))["x"][0][2])  # at() needs q for d_i
    ref = exact.elastica_pinned(alpha)
    return {"alpha_deg": float(np.degrees(alpha)),
            "P_over_PE": P / P_E, "P_over_PE_exact": float(ref["P_over_PE"]),
            "Delta_over_L": Delta / L, "Delta_over_L_exact": float(ref["Delta_over_L"]),
            "deflection_over_L": w_mid / L, "deflection_over_L_exact": float(ref["deflection_over_L"])}
