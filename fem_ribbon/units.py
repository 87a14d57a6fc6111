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
import dataclasses
import math
from dataclasses import replace

from .schema import UNIT_POWERS, SceneError, specs_of
from .profile import scaled
from .scene_tables import TABLES

__all__ = ["Scales", "scales_of", "nondimensional", "dimensional", "DIMENSIONS", "FIELD_DIMENSIONS",
           "OBSERVABLE_DIMENSIONS", "ONE", "LENGTH", "FORCE", "MOMENT", "CURVATURE"]

ONE, LENGTH, CURVATURE = UNIT_POWERS["-"], UNIT_POWERS["m"], UNIT_POWERS["1/m"]
STIFFNESS = UNIT_POWERS["N m^2"]  # B [N m²]
FORCE = UNIT_POWERS["N"]          # B / L² [N]
MOMENT = ENERGY = (-1, 1)         # B / L [N m], [J]
MODULUS = UNIT_POWERS["N m"]      # D [N m] = B / L
DENSITY = (-2, 1)                 # energy per unit length [J/m]

# Every dimensional key of a validated scene, from the units of the schema (others are
# dimensionless); Y and h are not rescaled: the twin carries the resolved D alone.
DIMENSIONS = {f"{section}.{name}": spec.dimension for section, (cls, _) in TABLES.items()
              for name, spec in specs_of(cls).items()
              if spec.dimension != ONE and name not in ("youngs_modulus", "thickness")}

# Keys whose value may be a table [[S, value], ...] (fem_ribbon.profile)
PROFILE_KEYS = {f"{section}.{name}" for section, (cls, _) in TABLES.items()
                for name, spec in specs_of(cls).items() if spec.kind == "profile"}

# Unknowns and output fields of the formulation.
FIELD_DIMENSIONS = {
    "x": LENGTH, "displacement": LENGTH, "R": FORCE, "M": MOMENT, "M2": MOMENT, "M3": MOMENT,
    "lam": MOMENT, "lam_g": MOMENT, "omega": CURVATURE, "mu": CURVATURE,
    "eta_prime": CURVATURE,
    "energy_density": DENSITY,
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
        return Scales(scene.length, scene.ribbon.bending_modulus * scene.ribbon.width)
    return Scales(scene.length, scene.rod.bending_stiffness[0])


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
    changes = {}
    for key, dim in DIMENSIONS.items():
        section, name = key.split(".")
        value = getattr(getattr(scene, section), name)
        if key in PROFILE_KEYS and isinstance(value, tuple):  # [[S, v], ...]: S is a length
            s_factor, v_factor = convert(1.0, LENGTH), convert(1.0, dim)
            changes.setdefault(section, {})[name] = _checked_profile(key, scaled(value, s_factor, v_factor))
        elif value is not None:
            changes.setdefault(section, {})[name] = _checked(key, convert(value, dim), value)
    tables = {section: replace(getattr(scene, section), **values)
              for section, values in changes.items()}
    tables["ribbon"] = replace(tables["ribbon"], youngs_modulus=None, thickness=None)  # D is resolved
    dims = [DIMENSIONS.get(r.parameter, ONE) for r in scene.ramps]
    ramps = tuple(replace(r, **{end: _checked(f"load.ramp[{i}].{end}", convert(getattr(r, end), dim),
                                              getattr(r, end)) for end in ("start", "stop")})
                  for i, (r, dim) in enumerate(zip(scene.ramps, dims)))
    snapshots = scene.output.snapshots
    if snapshots:
        snapshots = _checked("output.snapshots", convert(snapshots, dims[0]), snapshots)
    return replace(scene, load=replace(scene.load, ramp=ramps),
                   output=replace(scene.output, snapshots=snapshots), **tables)


def _checked_profile(key, value):
    """A scaled table whose numbers stayed finite, else a SceneError naming the key."""
    for row in value:
        _checked(key, list(row), row)
    return value


def _checked(key, value, original):
    """A scaled value that stayed finite (a tuple where the original was), else a SceneError
    naming the key."""
    flat = value if isinstance(value, list) else [value]
    if any(not math.isfinite(v) for v in flat if isinstance(v, float)):
        raise SceneError(f"scene parameter '{key}': not finite once divided by the scene's "
                         "scale (L or B/L²); the value is out of proportion with the ribbon")
    return tuple(value) if isinstance(original, tuple) else value
