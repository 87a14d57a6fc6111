"""The tables of a scene file, one frozen dataclass each: every key with its default, its valid
range or choices, its unit and a one-line doc (fem_ribbon.schema).

Units are SI-consistent: any consistent set works (lengths [m], moduli [N m], forces [N],
moments [N m], angles [rad]).  Models (the `model` key): 'wunderlich' (eq:Energy4/eq:Energy5,
eta and eta'), 'sadowsky' (its narrow limit eq:Energy6, eta algebraic), 'sadowsky_corrected'
(Freddi, Hornung, Mora and Paroni's corrected Sadowsky energy, a function of omega1 and omega3
only: a Kirchhoff rod with omega2 = 0, no eta and no developability constraint; naturally flat
rectangular ribbons only, so ribbon.geodesic_curvature = 0 and ribbon.natural_curvature = 0),
'rod' (quadratic Kirchhoff rod) and 'planar' (its planar reduction, the elastica: bending about
d1 = e_y in the plane (x, z), fem_ribbon.planar).  The three ribbon models take the [ribbon]
table; 'rod' and 'planar' take [rod] (a 'planar' scene without one: B1 = D W).  Cross-field
rules are in fem_ribbon.scene_rules.
"""
import dataclasses
import math

from .schema import markdown_rows, param, plain, specs_of, table, tables_of

__all__ = ["Ribbon", "Rod", "End", "Ramp", "Load", "Mesh", "Closure", "Initial", "Solver",
           "Output", "Continuation", "Scene", "TABLES", "DEFAULTS", "END_DEFAULTS", "RAMPABLE", "MODELS", "AUTO",
           "NO_ETA_MODELS", "ROD_MODELS", "END_TYPES", "OBSERVABLES", "ResolvedDefaults", "markdown_table"]

MODELS = ("sadowsky", "wunderlich", "sadowsky_corrected", "rod", "planar")
AUTO = "auto"  # the `model` value resolved by fem_ribbon.model_choice to one of MODELS
NO_ETA_MODELS = ("sadowsky_corrected", "rod", "planar")  # models without the generatrix slope eta
ROD_MODELS = ("rod", "planar")  # the models of the [rod] table (stiffness B1)
END_TYPES = ("clamped", "pinned", "free")
OBSERVABLES = ("energy", "end_force", "end_moment", "end_position", "end_rotation",
               "midspan_deflection", "elastica", "linking", "symmetry", "unresolved_rotation")
ZERO = (0.0, 0.0, 0.0)
# the scenes whose start keys have dependent defaults (fem_ribbon.scene_rules, written with
# their reason as `resolved_defaults`)
BAND = ("a closed, naturally flat rectangular band with closure.half_turns = 1 (when unset; "
        "recorded with the reason in `resolved_defaults`)")


@dataclasses.dataclass(frozen=True)
class Ribbon:
    """The ribbon: its length (also the rod's), width and material."""
    length: float = param(1.0, "L, the length of the centre-line (of a rod too)", "m",
                          low=0.0, low_open=True, scale="L")
    width: float = param(0.05, "W, the full width (ribbon models)", "m", ramp=True,
                         shown_range="0 < W < ribbon.length")
    bending_modulus: float = param(
        None, "D; or give youngs_modulus and thickness instead", "N m", kind="number",
        optional=True, low=0.0, low_open=True, scale="D", shown_default="1, or Y h³/12(1−ν²)")
    youngs_modulus: float = param(None, "Y, with thickness: D = Y h³/12(1−ν²)", "Pa",
                                  kind="number", optional=True, low=0.0, low_open=True)
    thickness: float = param(None, "h, with youngs_modulus", "m", kind="number", optional=True,
                             low=0.0, low_open=True)
    poisson_ratio: float = param(0.0, "ν", low=-1.0, high=0.5, low_open=True)
    geodesic_curvature: object = param(
        0.0, "κg(S) of the reference centre-line: a number (0: rectangular, else annular, "
        "edges by eq:Bounds) or a table `[[S, κg], ...]`, piecewise linear, S covering [0, L]",
        "1/m", kind="profile", ramp=True,
        shown_range="number or table; 1 − κg w+ > 0 and 1 + κg w- > 0 (|κg| W/2 < 1); "
        "ramped: a non-zero number, the ramp keeping its sign and |κg| W/2 < 1 over the path")
    edge_offset_plus: object = param(
        None, "w+(S): distance of the + edge (towards +D1) from the centre-line, a number or a "
        "table `[[S, w+], ...]`; with either offset set, W is only the stiffness scale D W "
        "(and W/L), and edges are fem_ribbon.edges", "m", kind="profile", optional=True,
        shown_default="W/2", shown_range="number or table; w+ + w- > 0")
    edge_offset_minus: object = param(
        None, "w-(S): distance of the − edge (towards −D1), the same way", "m", kind="profile",
        optional=True, shown_default="W/2", shown_range="number or table; w+ + w- > 0")
    natural_curvature: tuple = param(
        ZERO, "(K^r_33, K^r_13, K^r_11) in (d3, d1); Q_r by eq:MomentQ", "1/m", ramp=True)


@dataclasses.dataclass(frozen=True)
class Rod:
    """The Kirchhoff rod (model 'rod'): stiffnesses and natural strains."""
    bending_stiffness: tuple = param((1.0, 1.0), "(B1, B2)", "N m^2", low=0.0, low_open=True,
                                     scale="B")
    twisting_stiffness: float = param(1.0, "C", "N m^2", low=0.0, low_open=True, scale="C")
    natural_strains: tuple = param(ZERO, "ω^r = (ω1^r, ω2^r, ω3^r)", "1/m", ramp=True)


@dataclasses.dataclass(frozen=True)
class End:
    """One end of the ribbon (the [start] or the [end] table): its support and its loads."""
    type: str = param("free", "the support: `clamped` holds the position and the frame, "
                      "`pinned` the position (the end turns about pin_axis), `free` nothing",
                      choices=END_TYPES)
    displacement: tuple = param(ZERO, "prescribed displacement of a held end (clamped, pinned)",
                                "m", ramp=True)
    rotation_axis: tuple = param((1.0, 0.0, 0.0), "lab axis of the prescribed end rotation",
                                 unit_vector=True)
    rotation_angle: float = param(0.0, "prescribed end rotation (clamped)", "rad", ramp=True)
    pin_axis: tuple = param((0.0, 1.0, 0.0), "pinned: the end turns freely about this lab axis",
                            unit_vector=True)
    slide_axis: tuple = param(
        ZERO, "a held end (clamped, pinned) slides along this lab axis: its position along it "
        "is free (a roller), the other two components follow `displacement`; `[0, 0, 0]`: no "
        "sliding", shown_range="[0, 0, 0], or ±e_x, ±e_y, ±e_z")
    force: tuple = param(ZERO, "dead force on a free end, or along the slide_axis of a held end "
                         "that slides", "N", ramp=True)
    moment: tuple = param(ZERO, "dead moment on a free end", "N m", ramp=True)
    eta: object = param(None, "η boundary value (`\"natural\"`: none)", kind="number",
                        optional=True, also=("natural",), ramp=True,
                        shown_default='0 at held Wunderlich ends, else `"natural"`')

    @property
    def slide_index(self):
        """The lab axis (0, 1, 2 for e_x, e_y, e_z) the end slides along, or None."""
        return next((i for i, c in enumerate(self.slide_axis) if c != 0.0), None)


@dataclasses.dataclass(frozen=True)
class Ramp:
    """One parameter ramped linearly from start to stop along the load path."""
    parameter: str
    start: tuple  # its n numbers, n = RAMPABLE[parameter] (1 for a scalar)
    stop: tuple

    def plain(self):
        """The ramp as a scene file writes it: a scalar parameter's start and stop as numbers."""
        scalar = RAMPABLE.get(self.parameter) == 1 and len(self.start) == len(self.stop) == 1
        value = (lambda v: float(v[0])) if scalar else (lambda v: [float(c) for c in v])
        return {"parameter": self.parameter, "start": value(self.start), "stop": value(self.stop)}


@dataclasses.dataclass(frozen=True)
class Load:
    """The load path: its steps, retries and ramps."""
    steps: int = param(1, "equal increments of the load path", low=1, high=100000)
    adaptive: bool = param(False, "grow the increment after easy steps, shrink it after failures")
    max_retries: int = param(8, "halvings of a failed increment before the run stops",
                             low=0, high=50)
    relax: bool = param(False, "a step Newton cannot take is tried by viscous relaxation from "
                        "the predicted state")
    snap: bool = param(True, "a step that fails at the smallest increment from a converged "
                       "state (the branch ends at a fold of the load) is taken by relaxing the "
                       "last state, pushed along its softest mode, at the new load: the snap of "
                       "a load-controlled strip (`snap` in the step's observables and in "
                       "summary.json's `snaps`); a bounded attempt, its failure says what the "
                       "descent reached")
    ramp: tuple = param((), "list of `{parameter, start, stop}`: each parameter goes linearly "
                        "from start to stop along the path", shown_range="list of tables")


@dataclasses.dataclass(frozen=True)
class Mesh:
    """The mesh and the discrete choices of the formulation."""
    elements: int = param(64, "N, the number of elements", low=2, high=10**6)
    degree: int = param(2, "k, the polynomial degree", low=1, high=4)
    eta_slope: str = param(
        "direct", "`tanh` (Wunderlich, κg = 0): η' W = 2 tanh s with s an unknown, so the "
        "striction line cannot cross an edge; `bounded` (same): η' W = 2u with the box "
        "|u| ≤ mesh.slope_bound on the dofs of u, solved by SNES `vinewtonrsls`; both "
        "need mesh.degree ≤ 2",
        choices=("direct", "tanh", "bounded"),
        shown_default='`"direct"`, solved again with `"bounded"` when the striction line stops the '
                      'path of a rectangular Wunderlich ribbon (κg = 0, no edge offsets) at '
                      'mesh.degree ≤ 2 (when unset; recorded with the reason in '
                      f'`resolved_defaults`); `"bounded"` from the `mobius` start of {BAND}')
    eta_variable: str = param(
        "slope", "`slope`: the generatrix slope η is the unknown; `angle` (model `sadowsky`, "
        "naturally flat, constant κg with |κg| W <= 0.2): its angle θ = arctan η and the "
        "amplitude μ, with ω1 = μ cos²θ, ω3 = μ sinθ cosθ and e = (D W/2) μ², so the "
        "generatrix may turn through the tangent (η = ±∞)",
        choices=("slope", "angle"))
    slope_bound: float = param(0.999, "the box of `bounded`", low=0.0, high=1.0, low_open=True,
                               high_open=True,
                               shown_default=f"0.999; 0.999999 from the `mobius` start of {BAND}")
    strain_penalty: float = param(
        0.0, "β/stiffness: adds 2β|q' − ½ q ω|² (≈ (β/2)|Ω(q) − ω|², a polynomial, so "
        "integrated exactly), charging frame rotation inside an element that the DG strains do "
        "not see (needed by energy descents)", low=0.0,
        shown_default=f"0; 10 from the `mobius` start of {BAND}")
    refine_at: object = param(None, "S where the mesh is graded (e.g. a Möbius flat point), or "
                              "a list of such S, graded towards each (e.g. the inflection "
                              "points of an arch)", "m",
                              kind="points", optional=True, low=0.0, high="ribbon.length",
                              low_open=True, high_open=True,
                              shown_default=f"none; ribbon.length / 2 from the `mobius` start of "
                                            f"{BAND}")
    grading: float = param(1.0, "power of the grading towards refine_at (1: uniform): the "
                           "elements shrink like (1/N)^grading there",
                           low=1.0, high=4.0,
                           shown_default=f"1; 2 from the `mobius` start of {BAND}")
    end_grading: float = param(1.0, "power of a grading towards both ends (1: uniform), e.g. "
                               "for the boundary layer of eta at a clamp", low=1.0, high=4.0)
    sequence: tuple = param(
        (), "mesh sequencing: coarser element counts, increasing, each < mesh.elements; the "
        "start is relaxed on the first, each next mesh (and then mesh.elements) starts from "
        "the previous one's equilibrium (interpolated) and solves it by Newton, relaxing only "
        "if Newton fails; same degree, grading and slope (needs initial.relax = true); "
        "wall_time_s.solve includes these solves (wall_time_s.sequence)", kind="list",
        entries="integer",
        shown_default=f"[]; [32] from the relaxed `mobius` start of {BAND}, on more than 32 "
                      "elements")


@dataclasses.dataclass(frozen=True)
class Closure:
    """A closed centre-line: x(L) = x(0), the frame at L that of 0 turned about d3 by
    half_turns·π + twist."""
    closed: bool = param(False, "close the centre-line (the start must be clamped: it fixes "
                         "the rigid motion; no [end] table, or one that only repeats the free end the "
                         "closure implies); adds the `linking` observable")
    half_turns: int = param(0, "the end frame is the start's turned by this many half-turns "
                            "about d3 (1: a Möbius band)", low=0, high=20)
    twist: float = param(0.0, "model `rod` only: the end frame is turned by a further angle "
                         "about d3 (a total closure twist half_turns·π + twist; a ribbon's "
                         "surface closes only after whole half-turns); off multiples of π, "
                         "d1 does not close: `linking` records twist and writhe, no linking "
                         "number", "rad", ramp=True,
                         low=-20.0 * math.pi, high=20.0 * math.pi, shown_range="[−20π, 20π]")


@dataclasses.dataclass(frozen=True)
class Initial:
    """The starting state of the solve."""
    shape: str = param("reference", "`reference` (planar), `helix` (constant helix_strains) or "
                       "`mobius` (closed, one half-turn: the Ritz approximation of Sadowsky's "
                       "band, fem_ribbon/reference/mobius_ritz.py)",
                       choices=("reference", "helix", "mobius"),
                       shown_default=f'`"reference"`; `"mobius"` for {BAND}')
    helix_strains: tuple = param(ZERO, "helix: the constant strains (ω1, ω2, ω3)", "1/m")
    eta: float = param(0.0, "starting η (a constant)")
    perturbation: float = param(0.0, "amplitude of a rotation added to the start: angle = "
                                "amplitude · shape(mode π S / L)", "rad", low=-math.pi,
                                high=math.pi)
    perturbation_axis: tuple = param((0.0, 1.0, 0.0), "lab axis of that rotation",
                                     unit_vector=True)
    perturbation_mode: int = param(1, "mode of that rotation", low=0, high=100)
    perturbation_shape: str = param("cos", "shape of that rotation", choices=("cos", "sin"))
    relax: bool = param(False, "viscous (proximal-point) descent from the start to an "
                        "equilibrium before the load path; the relaxed state is step 0",
                        shown_default=f"false; true from the `mobius` start of {BAND}")


@dataclasses.dataclass(frozen=True)
class Solver:
    """PETSc options of the Newton solve."""
    prefix: str = param("ribbon_", "PETSc options prefix", kind="identifier")
    options: dict = param({}, "PETSc options without the leading dash (snes_, ksp_, pc_, mat_)")


@dataclasses.dataclass(frozen=True)
class Output:
    """What a run writes and records."""
    xdmf: bool = param(True, "write the XDMF")
    picture: bool = param(True, "write the PNG")
    stability: bool = param(
        False, "at every step, the lowest eigenvalues of the constrained Hessian Zᵀ H Z (sparse, any ranks) "
        "(`lowest_eigenvalues`, `negative`, `near_zero`; the last step also under `stability`); "
        "an equilibrium that is a saddle (the relaxed start or a load step) is left along its "
        "unstable mode and relaxed, the lower end kept (`start.saddles_left`, or "
        "`saddles_left` in the step's observables)")
    snapshots: tuple = param((), "values of the (scalar) ramped parameter where the path stops "
                             "exactly and `snapshot_*.xdmf` / `.png` are written",
                             kind="list", entries="number")
    plots: tuple = param((), "`[[x, y], ...]`: `plot_y_vs_x.png` of two step columns "
                         "(observables or the ramped parameter); every run writes `table.csv`")
    observables: tuple = param(
        ("energy", "end_force", "end_moment", "end_rotation", "midspan_deflection"),
        "recorded at every step: `symmetry` is the best two-fold rotation S → S0 − S (misfit "
        "[m], angle, S0), `unresolved_rotation` comes with `min_quaternion_norm`, min |q|² "
        "between nodes (well below 1: a frame turning unseen between nodes); ribbons always "
        "record `width_over_length`, Wunderlich ribbons also `striction_margin` = "
        "min(1 − V±/V_c) and, rectangular, `max_abs_eta_prime_w`", choices=OBSERVABLES)


@dataclasses.dataclass(frozen=True)
class Continuation:
    """Pseudo-arclength continuation along the ramp line (fem_ribbon.continuation)."""
    method: str = param("load_path", "`load_path`: natural-parameter steps of [load]; `arclength`: "
                        "pseudo-arclength continuation in the load fraction t of the ramps, "
                        "through folds, with the stability of every point, folds and "
                        "bifurcations located; writes `branch.csv`, `branch.json` and "
                        "`bifurcation_diagram.png`", choices=("load_path", "arclength"))
    ds: float = param(0.05, "first arclength step (w ‖δu‖² + δt², ‖δu‖² the mean square over "
                      "the dofs `metric` weighs, u dimensionless)",
                      low=0.0, low_open=True, shown_range="[ds_min, ds_max]")
    ds_min: float = param(1e-6, "smallest step: the branch stops below it", low=0.0, low_open=True)
    ds_max: float = param(0.2, "largest step", low=0.0, low_open=True, shown_range=">= ds_min")
    max_points: int = param(200, "points per branch", low=2, high=100000)
    t_min: float = param(0.0, "the branch stops when the load fraction t leaves [t_min, t_max]",
                         shown_range="< t_max")
    t_max: float = param(1.0, "(t = 0 and 1 are the ramps' start and stop; t may go beyond)",
                         shown_range="> t_min")
    direction: int = param(1, "+1: start towards increasing t, −1: decreasing", low=-1, high=1,
                           shown_range="−1 or 1")
    max_newton: int = param(10, "Newton iterations of one corrector", low=1, high=200)
    locate: bool = param(True, "locate folds and bifurcations (to ~1e-12 in t)")
    follow: tuple = param((), "numbers (1, 2, ...) of the located bifurcations whose emanating "
                          "branches are followed along the critical mode", kind="list",
                          entries="integer")
    xdmf_points: tuple = param((), "indices of main-branch points written as "
                               "`branch_point_<i>.xdmf`, and `.png` with output.picture (every located "
                               "special is written too)",
                               kind="list", entries="integer")
    metric: str = param("primal", "the arclength's ‖δu‖²: `primal`, the mean square change of "
                        "the dofs that set the shape (x, q, omega, eta, s); `dofs`, of every dof "
                        "(the multipliers too: they scale with the stiffness); either is scaled "
                        "by w so that the first step is a step in t", choices=("primal", "dofs"))
    diagram: str = param("energy", "the diagram's ordinate: `energy` or a recorded observable "
                         "(its first component if a vector)", kind="identifier")


@dataclasses.dataclass(frozen=True)
class ResolvedDefaults:
    """Keys the user did not set that a rule gave a value other than their ordinary default
    (fem_ribbon.scene_rules: a dependent default), or a value a run may change (the slope
    fallback of scene_rules._slope_default), and why."""
    keys: tuple  # dotted keys, e.g. "initial.shape"
    reason: str

    def plain(self):
        """The record a resolved scene writes (resolved_defaults): read back, it resolves again."""
        return {"keys": list(self.keys), "reason": self.reason}


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene: every default resolved, every table typed."""
    model: str = param("wunderlich", "`sadowsky` (eq:Energy6), `wunderlich` (eq:Energy5/"
                       "eq:Energy4), `sadowsky_corrected` (Freddi et al. 2016: (B/2)(κ²+τ²)²/κ² "
                       "for |τ| ≤ |κ|, 2Bτ² beyond, B = D W; no η, finite for pure twist; κg = 0, "
                       "no natural curvature), `rod`, `planar` (the rod reduced to the plane (x, z): "
                       "x in the plane, one angle θ about d1 = e_y, B = B1, or D W without a "
                       "[rod] table; planar scenes only, no stability), or `auto`: the simplest "
                       "model valid for the scene (fem_ribbon.model_choice: `planar` for planar "
                       "bending about d1 without a stability computation, "
                       "Sadowsky re-solved as Wunderlich if max |η' W| exceeds √(12 ε), "
                       "Wunderlich otherwise), written with the reason as `model_choice`",
                       choices=MODELS + (AUTO,))
    ribbon: Ribbon = table(Ribbon, "the ribbon")
    rod: Rod = table(Rod, "the rod")
    start: End = table(End, "the end at S = 0", type="clamped")
    end: End = table(End, "the end at S = L")
    load: Load = table(Load, "the load path")
    mesh: Mesh = table(Mesh, "the mesh")
    closure: Closure = table(Closure, "closed ribbons")
    initial: Initial = table(Initial, "the starting state")
    solver: Solver = table(Solver, "the solver")
    output: Output = table(Output, "the outputs")
    continuation: Continuation = table(Continuation, "arclength continuation")
    source: str = "<dict>"
    model_choice: object = None  # model_choice.ModelChoice of a scene given model = "auto"
    resolved_defaults: object = None  # ResolvedDefaults: keys a rule set because the scene needs them

    @property
    def is_ribbon(self):
        """True for the three ribbon models."""
        return self.model not in ROD_MODELS

    @property
    def has_eta(self):
        """True for the models with the unknown eta (and the developability constraint as
        omega3 = eta omega1); the angle formulation has theta instead."""
        return self.model not in NO_ETA_MODELS and not self.has_angle

    @property
    def has_angle(self):
        """True for Sadowsky's limit written on the generatrix angle (mesh.eta_variable)."""
        return self.model == "sadowsky" and self.mesh.eta_variable == "angle"

    @property
    def length(self):
        """L [m]."""
        return self.ribbon.length

    @property
    def is_general_ribbon(self):
        """True for a ribbon with a kappa_g table or edge offsets: edges by fem_ribbon.edges."""
        r = self.ribbon
        return self.is_ribbon and (isinstance(r.geodesic_curvature, tuple)
                                   or r.edge_offset_plus is not None
                                   or r.edge_offset_minus is not None)

    @property
    def is_rectangular(self):
        """True for a ribbon of constant width W about a straight centre-line (kappa_g = 0)."""
        return self.is_ribbon and not self.is_general_ribbon and self.ribbon.geodesic_curvature == 0.0

    @property
    def is_straight(self):
        """True when the reference centre-line is straight (kappa_g = 0 everywhere)."""
        k = self.ribbon.geodesic_curvature
        return all(v == 0.0 for _, v in k) if isinstance(k, tuple) else k == 0.0

    def edge_offsets(self):
        """(w+, w-) as profiles (numbers or tables), W/2 where unset."""
        r = self.ribbon
        half = 0.5 * r.width
        return tuple(half if w is None else w for w in (r.edge_offset_plus, r.edge_offset_minus))

    @property
    def ends(self):
        """{'start': End, 'end': End}."""
        return {"start": self.start, "end": self.end}

    @property
    def ramps(self):
        """The ramped parameters (load.ramp)."""
        return self.load.ramp

    def as_dict(self):
        """The resolved scene, ready for JSON: a scene file that validates to this scene."""
        d = plain(self)
        del d["source"]
        if self.model_choice is None:  # a model given by name: no record
            del d["model_choice"]
        if self.resolved_defaults is None:  # every key its ordinary default or given
            del d["resolved_defaults"]
        return d


TABLES = tables_of(Scene)  # {name: (class, default overrides)}
DEFAULTS = {"model": specs_of(Scene)["model"].default,
            **{n: ({} if cls is End else plain(cls(**over))) for n, (cls, over) in TABLES.items()}}
END_DEFAULTS = plain(End())
RAMPABLE = {f"{n}.{k}": s.size for n, (cls, _) in TABLES.items()
            for k, s in specs_of(cls).items() if s.ramp}


def markdown_table():
    """The README's table of scene keys, generated from the schema."""
    rows = ["| key | default | range | unit | meaning |", "|---|---|---|---|---|"]
    rows += markdown_rows([""], Scene)
    shared = {}
    for name, (cls, over) in TABLES.items():
        shared.setdefault(cls, []).append((name, over))
    for cls, uses in shared.items():
        rows += markdown_rows([n for n, _ in uses], cls, [o for _, o in uses])
        if cls is Load:
            rows.append(f"| `load.ramp[i].parameter` | | {', '.join(f'`{p}`' for p in RAMPABLE)}"
                        " | | a rampable key; start and stop are numbers or lists like its value |")
    return "\n".join(rows) + "\n"
