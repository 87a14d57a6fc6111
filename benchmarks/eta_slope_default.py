"""Benchmark: the slope of rectangular Wunderlich ribbons at degree <= 2, "direct" against "tanh".

1. Every scene of tests/hard_cases/ whose mesh.eta_slope is unset and has the tanh fallback
   (fem_ribbon.scene_rules._slope_default) is run with mesh.eta_slope = "direct" and "tanh" set
   (no fallback), and, where "direct" fails, unset (direct, then the fallback): its [expect]
   verdict (tests/test_hard_cases.py), how it ended, the energy, the last load fraction, the
   steps, Newton iterations, retries, the final negative count and the wall time.  (Set
   explicitly, a slope strategy makes model = "auto" choose Wunderlich.)
2. The accuracy of each at degree 2 where |eta' W| nears 2: demos/twisted_strip on 16, 32 and
   64 P2 elements against the same scene on 128 P3 elements.

    .venv/bin/python benchmarks/eta_slope_default.py [--out benchmarks/results/eta_slope_default.json] [CASE ...]
"""
import argparse
import copy
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from common import write_results  # noqa: E402
import test_hard_cases as hard  # noqa: E402
from fem_ribbon import logs, scene_rules  # noqa: E402
from fem_ribbon.scene import load_scene, scene_from_dict  # noqa: E402
from fem_ribbon.simulation import run  # noqa: E402

TWISTED = ROOT / "demos" / "twisted_strip" / "twisted_strip.toml"


def has_fallback(path):
    """Whether hard case `path` (or auto's Wunderlich fallback of it) has the slope fallback."""
    raw, _ = hard.load_case(path)
    try:
        s = scene_from_dict(raw)
    except Exception:
        return False
    c = s.model_choice
    return any(x is not None and scene_rules.has_slope_fallback(x)
               for x in (s, c.fallback if c is not None else None))


def one(path, slope):
    """The row of one run of hard case `path` with mesh.eta_slope = `slope` (None: unset)."""
    load_case = hard.load_case

    def with_slope(p):  # run_case reads the case through load_case
        raw, expect = load_case(p)
        if slope is not None:
            raw = copy.deepcopy(raw)
            raw.setdefault("mesh", {})["eta_slope"] = slope
        return raw, expect
    hard.load_case = with_slope
    try:
        with tempfile.TemporaryDirectory() as out:
            res = hard.run_case(path, out)
            try:
                hard.check_outcome(res)
                verdict = "PASS"
            except AssertionError as err:
                verdict = "FAIL: " + str(err).splitlines()[0][:300]
    finally:
        hard.load_case = load_case
    s = res["summary"] or {}
    rows = s.get("observables", [])
    return {"slope": slope or "unset", "verdict": verdict, "outcome": res["outcome"],
            "model": (s.get("model") or {}).get("used"),
            "slope_used": ((s.get("scene") or {}).get("mesh") or {}).get("eta_slope"),
            "energy": s.get("energy"), "t_last": rows[-1]["t"] if rows else None,
            "steps": len(rows), "newton_iterations": s.get("newton_iterations"),
            "retries": sum(r.get("retries", 0) for r in rows),
            "negative": (s.get("stability") or {}).get("negative"),
            "max_abs_eta_prime_w": rows[-1].get("max_abs_eta_prime_w") if rows else None,
            "wall_time_s": round(res["wall_time_s"], 3), "error": (res["error"] or "")[:300]}


def accuracy():
    """demos/twisted_strip at degree 2 with each slope against 128 P3 elements."""
    with logs.quiet():
        ref = run(load_scene(TWISTED, ["mesh.elements=128"]), None).summary["energy"]
        rows = []
        for n in (16, 32, 64):
            for slope in ("direct", "tanh"):
                s = run(load_scene(TWISTED, [f"mesh.elements={n}", "mesh.degree=2",
                                             f"mesh.eta_slope={slope}"]), None).summary
                rows.append({"elements": n, "slope": slope, "energy": s["energy"],
                             "relative_error": abs(s["energy"] / ref - 1.0),
                             "max_abs_eta_prime_w": s["observables"][-1]["max_abs_eta_prime_w"],
                             "newton_iterations": s["newton_iterations"]})
                print(rows[-1], flush=True)
    return {"scene": "demos/twisted_strip/twisted_strip.toml", "reference": "128 P3 elements",
            "reference_energy": ref, "rows": rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "eta_slope_default.json"))
    ap.add_argument("--no-accuracy", action="store_true")
    a = ap.parse_args()
    rows = []
    for path in [p for p in hard.CASES if not a.cases or p.stem in a.cases]:
        if not has_fallback(path):
            continue
        runs = {slope: one(path, slope) for slope in ("direct", "tanh")}
        if runs["direct"]["verdict"] != "PASS":
            runs["unset"] = one(path, None)
        for r in runs.values():
            print(f"{path.stem:45s} {r['slope']:6s} {r['verdict'][:30]:30s} {r['outcome']:9s} "
                  f"E={r['energy']} t={r['t_last']} its={r['newton_iterations']} "
                  f"retries={r['retries']} neg={r['negative']} {r['wall_time_s']} s", flush=True)
        rows.append({"case": path.stem, **runs})
    data = {"cases": rows, "note": "wall times under load (2 shared cores, other jobs running)"}
    if not a.no_accuracy:
        data["accuracy"] = accuracy()
    write_results(a.out, data)


if __name__ == "__main__":
    main()
