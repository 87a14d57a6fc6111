"""The cylindrical ribbon ring's buckling threshold rho_c = kappa_r L / 2π, ribbon against rod.

demos/cylindrical_ring: the circle of a closed strip with natural curvature kappa_r along its
length, followed by arclength continuation from rho = 1 (stress-free) upwards; the first located
bifurcation (the two-lobed out-of-plane mode, a double eigenvalue) on meshes of 32 and 64
elements (P2), against the closed forms of fem_ribbon.exact:
- Wunderlich (W/L = 0.05): (7 + (2π W/L)²) / (1 + 6ν); Sadowsky: 7 / (1 + 6ν);
- the rod with B1 = D W, B2 = 10^4 B1 and C = 2 D W (no ν): 1 + μ/B1 ≈ 7;
- the rod with St Venant's C = 2(1 − ν) D W (a thin strip's torsion): 1 + μ/B1 ≈ 1 + 6(1 − ν).
Also the undercurved side: from rho = 1 down to rho = −1, the largest count of negative
eigenvalues along the circle (0: no bifurcation).

    python benchmarks/cylindrical_ring_thresholds.py

Prints the table and writes benchmarks/results/cylindrical_ring_thresholds.json.  Wall times
are under whatever load the (shared) machine has.
"""
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from common import write_results  # noqa: E402

from fem_ribbon import logs  # noqa: E402
from fem_ribbon.exact import ribbon_ring_threshold, rod_ring_threshold  # noqa: E402
from fem_ribbon.scene import load_scene  # noqa: E402
from fem_ribbon.simulation import run  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "cylindrical_ring_thresholds.json"
DEMO = ROOT / "demos" / "cylindrical_ring"
NUS = (0.0, 0.3, 0.5)
MESHES = (32, 64)
RHO_SPAN = 7.0  # the scenes' ramp: rho = 1 + 7 t
BASE = ["output.xdmf=false", "output.picture=false", "continuation.ds_max=0.3"]


def cases():
    """(label, scene file, nu, overrides, closed-form rho_c) of every model and nu."""
    W, D = 0.05, 1.0
    for nu in NUS:
        yield ("wunderlich", "cylindrical_ring.toml", nu, [], ribbon_ring_threshold(nu, W))
        yield ("sadowsky", "cylindrical_ring.toml", nu, ["model=sadowsky"],
               ribbon_ring_threshold(nu, 0.0))
        yield ("rod C=2DW", "cylindrical_ring_rod.toml", nu, [],
               rod_ring_threshold(D * W, 1e4 * D * W, 2 * D * W))
        C = 2 * (1 - nu) * D * W
        yield ("rod C=2(1-nu)DW", "cylindrical_ring_rod.toml", nu,
               [f"rod.twisting_stiffness={C!r}"], rod_ring_threshold(D * W, 1e4 * D * W, C))


def first_bifurcation(sim):
    """rho at the first located bifurcation of the circle (branch 1), and its count change."""
    sp = next(s for s in sim.summary["continuation"]["specials"]
              if s["kind"] == "bifurcation" and s["branch"] == 1 and s["located"])
    return 1.0 + RHO_SPAN * sp["t"], (sp["negative_before"], sp["negative_after"])


def main():
    logs.configure()
    rows, reuse = [], {}
    print(f"{'model':>16} {'nu':>4} {'N':>3} {'rho_h':>16} {'rho_c':>16} {'error':>9} "
          f"{'change':>9} {'time':>6}")
    for label, scene_file, nu, over, rho_c in cases():
        previous = None
        for n in MESHES:
            t_max = (1.05 * rho_c - 1.0) / RHO_SPAN
            scene = load_scene(DEMO / scene_file, BASE + over + [
                f"ribbon.poisson_ratio={nu}", f"mesh.elements={n}",
                f"continuation.t_max={t_max!r}"])
            t0 = time.perf_counter()
            with logs.quiet():
                sim = run(scene, None, reuse=reuse.pop((scene_file, n, scene.model), None))
            reuse[(scene_file, n, scene.model)] = sim
            rho_h, counts = first_bifurcation(sim)
            row = {"model": label, "nu": nu, "elements": n, "degree": scene.mesh.degree,
                   "rho_h": rho_h, "rho_c": rho_c, "error": abs(rho_h / rho_c - 1.0),
                   "negative_before_after": counts,
                   "change_from_coarser": (abs(rho_h / previous - 1.0) if previous else None),
                   "time_s": time.perf_counter() - t0}
            rows.append(row)
            previous = rho_h
            change = f"{row['change_from_coarser']:9.2e}" if row["change_from_coarser"] else " " * 9
            print(f"{label:>16} {nu:4.1f} {n:3d} {rho_h:16.10f} {rho_c:16.10f} "
                  f"{row['error']:9.2e} {change} {row['time_s']:6.1f}", flush=True)
    under = []
    for label, scene_file, nu, over in (("wunderlich", "cylindrical_ring.toml", 0.5, []),
                                        ("wunderlich", "cylindrical_ring.toml", 0.0, []),
                                        ("rod C=2DW", "cylindrical_ring_rod.toml", 0.5, [])):
        scene = load_scene(DEMO / scene_file, BASE + over + [
            f"ribbon.poisson_ratio={nu}", "mesh.elements=32", "continuation.direction=-1",
            f"continuation.t_min={-2.0 / RHO_SPAN!r}"])
        with logs.quiet():
            sim = run(scene, None)
        steps = sim.summary["observables"]
        worst = max(s["negative"] for s in steps)
        rho_end = 1.0 + RHO_SPAN * steps[-1]["t"] if "t" in steps[-1] else None
        under.append({"model": label, "nu": nu, "points": len(steps), "max_negative": worst,
                      "specials": len(sim.summary["continuation"]["specials"]),
                      "rho_last": rho_end})
        print(f"undercurved {label} nu = {nu}: {len(steps)} points down to rho = "
              f"{rho_end}, largest negative count {worst}")
    write_results(RESULTS, {"width_over_length": 0.05, "rho": "kappa_r L / (2 pi)",
                            "thresholds": rows, "undercurved": under,
                            "note": "times under the shared machine's load"})


if __name__ == "__main__":
    main()
