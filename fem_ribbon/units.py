"""Dimensionless variables: the solve sees lengths in units of L and energies in units of B/L.

The equations of a ribbon are the same in every system of units, and so must be the discrete
system the solver sees: Newton, its line search, its stopping tests, the LU pivoting and every
penalty or gauge constant depend on the relative sizes of the unknowns and of the residual's
rows.  Expressed in the user's units, a 1 mm polymer strip (D ~ 1e-9 N m) and a 1 m steel one
give systems whose rows differ by twenty orders of magnitude.  So a validated scene is mapped
once to its dimensionless twin (`nondimensional`), with

    length  L               (ribbon.length)
    B       D W (ribbon, at the scene's width) or B1 (rod)  [N m²]
    force   B / L²,  moment and energy  B / L,  energy density  B / L²,

the formulation and the solver see only that twin, and every result is mapped back to the
user's units (`Scales.to_user`).  A quantity's dimension is a pair (a, b): its value in the
user's units is the dimensionless value times L^a B^b.
"""
import copy
import dataclasses
import math

from .scene import SceneError

__all__ = ["Scales", "scales_of", "nondimensional", "dimensional", "DIMENSIONS", "FIELD_DIMENSIONS",
           "OBSERVABLE_DIMENSIONS", "ONE", "LENGTH", "FORCE", "MOMENT", "CURVATURE"]

ONE, LENGTH, CURVATURE = (0, 0), (1, 0), (-1, 0)
STIFFNESS = (0, 1)            # B [N m²]
FORCE = (-2, 1)               # B / L² [N]
MOMENT = ENERGY = (-1, 1)     # B / L [N m], [J]
MODULUS = (-1, 1)             # D [N m] = B / L
DENSITY = (-2, 1)             # energy per unit length [J/m]

# Every dimensional key of a validated scene (others are dimensionless).
DIMENSIONS = {
    "ribbon.length": LENGTH, "ribbon.width": LENGTH, "ribbon.bending_modulus": MODULUS,
    "ribbon.geodesic_curvature": CURVATURE, "ribbon.natural_curvature": CURVATURE,
    "rod.bending_stiffness": STIFFNESS, "rod.twisting_stiffness": STIFFNESS,
    "rod.natural_strains": CURVATURE,
    "start.displacement": LENGTH, "end.displacement": LENGTH,
    "start.force": FORCE, "end.force": FORCE, "start.moment": MOMENT, "end.moment": MOMENT,
    "mesh.refine_at": LENGTH, "initial.helix_strains": CURVATURE,
}

# Unknowns and output fields of the formulation.
FIELD_DIMENSIONS = {
    "x": LENGTH, "displacement": LENGTH, "R": FORCE, "M": MOMENT, "M2": MOMENT, "M3": MOMENT,
    "lam": MOMENT, "lam_g": MOMENT, "omega": CURVATURE, "energy_density": DENSITY,
}

# Observables recorded along the load path that carry a unit (the rest are dimensionless).
OBSERVABLE_DIMENSIONS = {
    "energy": ENERGY, "end_force": FORCE, "start_force": FORCE, "end_moment": MOMENT,
    "start_moment": MOMENT, "end_position": LENGTH, "midspan_deflection": LENGTH,
    "symmetry_misfit": LENGTH, "symmetry_S0": LENGTH,
}


@dataclasses.dataclass(frozen=True)
class Scales:
    """The units of the dimensionless solve, in the user's units: length L [m], stiffness B [N m²]."""
    length: float
    stiffness: float

    def factor(self, dim):
        """L^a B^b for dim = (a, b)."""
        a, b = dim
        try:
            return self.length ** a * self.stiffness ** b
        except OverflowError:  # a float power raises where a product would give inf
            return math.inf

    def to_user(self, value, dim):
        """A dimensionless value (number or nested list) in the user's units."""
        return _scaled(value, self.factor(dim))

    def to_solve(self, value, dim):
        """A value in the user's units made dimensionless."""
        return _scaled(value, 1.0 / self.factor(dim))

    @property
    def force(self):
        """B / L² [N]."""
        return self.factor(FORCE)

    @property
    def energy(self):
        """B / L [J]."""
        return self.factor(ENERGY)


UNIT = Scales(1.0, 1.0)


def _scaled(value, factor):
    if isinstance(value, (list, tuple)):
        return [_scaled(v, factor) for v in value]
    if value is None or isinstance(value, (str, bool)):
        return value
    return float(value) * factor if factor != 0.0 else math.nan  # 1/inf: flagged, not 0


def scales_of(scene):
    """The scales of a validated scene (scene validation keeps them inside floating point)."""
    if scene.is_ribbon:
        return Scales(scene.length, scene.ribbon["bending_modulus"] * scene.ribbon["width"])
    return Scales(scene.length, scene.rod["bending_stiffness"][0])


def nondimensional(scene, scales=None):
    """The dimensionless twin of a validated scene (lengths / L, stiffnesses / B, loads / their scale)."""
    scales = scales or scales_of(scene)
    return _rescaled(scene, scales.to_solve)


def dimensional(scene, scales):
    """The inverse of `nondimensional`: a dimensionless scene expressed with length L and
    stiffness B in the user's units (the same ribbon in another system of units)."""
    return _rescaled(scene, scales.to_user)


def _rescaled(scene, convert):
    """A copy of a validated scene with every dimensional value passed through convert(value, dim)."""
    from .scene import Scene
    d = copy.deepcopy(scene.data)
    for key, dim in DIMENSIONS.items():
        section, name = key.split(".")
        if name in d[section] and d[section][name] is not None:
            d[section][name] = _checked(key, convert(d[section][name], dim))
    d["ribbon"]["youngs_modulus"] = d["ribbon"]["thickness"] = None  # D is resolved
    for i, r in enumerate(d["load"]["ramp"]):
        dim = DIMENSIONS.get(r["parameter"], ONE)
        for end in ("start", "stop"):
            r[end] = _checked(f"load.ramp[{i}].{end}", convert(r[end], dim))
    if d["output"]["snapshots"]:
        dim = DIMENSIONS.get(d["load"]["ramp"][0]["parameter"], ONE)
        d["output"]["snapshots"] = _checked("output.snapshots",
                                            convert(d["output"]["snapshots"], dim))
    return Scene(data=d, source=scene.source)


def _checked(key, value):
    """A scaled value that stayed finite, else a SceneError naming the key."""
    flat = value if isinstance(value, list) else [value]
    if any(not math.isfinite(v) for v in flat if isinstance(v, float)):
        raise SceneError(f"scene parameter '{key}': not finite once divided by the scene's "
                         "scale (L or B/L²); the value is out of proportion with the ribbon")
    return value
