"""The plots and docs/performance.md of benchmarks/speed_error.py, from its JSON record."""
import os
from pathlib import Path


__all__ = ["plots", "write_doc"]

TARGETS = (1e-4, 1e-6, 1e-8)
MOBIUS_TARGET, MOBIUS_BUDGET_S = 1e-6, 5.0
ELASTICA_TARGET, CLI_BARE_S, CLI_OUTPUTS_S = 1e-7, 1.0, 1.5


def plots(data, out):
    """One PNG per case: error against warm solve time, a line per discretisation."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = {}
    for name, rec in data["cases"].items():
        fig, ax = plt.subplots(figsize=(6, 4.2))
        for disc in dict.fromkeys(r["disc"] for r in rec["rows"]):
            rows = [r for r in rec["rows"] if r["disc"] == disc and r.get("error")]
            if rows:
                ax.loglog([r["solve_s"] for r in rows], [r["error"] for r in rows], "o-",
                          label=f"FE {disc}")
                for r in rows:
                    ax.annotate(str(r["elements"]), (r["solve_s"], r["error"]), fontsize=7,
                                xytext=(3, 3), textcoords="offset points")
        ref = [r for r in rec.get("reference_solver", {}).get("rows", []) if r.get("error")]
        if ref:
            ax.loglog([r["time_s"] for r in ref], [r["error"] for r in ref], "s--k",
                      label="solve_bvp (tol)")
        ax.set_xlabel("solve wall time, warm process [s]")
        ax.set_ylabel("error (" + ("closed form" if rec["truth"] == "closed form"
                                   else "vs Richardson") + ")")
        ax.set_title(name + (": FE against solve_bvp" if ref else ""), fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = Path(out) / f"speed_error_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files[name] = path
    return files


def _f(x, fmt=".3g"):
    return "–" if x is None else format(x, fmt)


def _case_table(rec):
    lines = ["| disc | N | dofs | error | solve warm [s] | run warm [s] | solve 1st [s] | "
             "JIT cached [s] | Newton |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rec["rows"]:
        if "failed" in r:
            lines.append(f"| {r['disc']} | {r['elements']} | {r['dofs']} | failed: "
                         f"{r['failed'][:70]} | | | | | |")
            continue
        lines.append(f"| {r['disc']} | {r['elements']} | {r['dofs']} | {_f(r.get('error'), '.2e')} "
                     f"| {r['solve_s']:.3f} | {r['run_s']:.3f} | {r['solve_first_s']:.3f} | "
                     f"{r['jit_cached_s']:.2f} | {r['newton_iterations']} |")
    return lines


def _fastest(rows, target, key):
    ok = [r for r in rows if r.get("error") is not None and r["error"] <= target]
    return min(ok, key=lambda r: r[key]) if ok else None


def _targets_table(data):
    lines = ["| case | error ≤ | fastest FE (disc, N, dofs) | FE solve [s] | solve_bvp "
             "(tol) | solve_bvp [s] | FE speed-up |", "|---|---|---|---|---|---|---|"]
    for name, rec in data["cases"].items():
        bvp = rec.get("reference_solver", {}).get("rows", [])
        for t in TARGETS:
            fe = _fastest(rec["rows"], t, "solve_s")
            b = _fastest(bvp, t, "time_s")
            fe_s = f"{fe['disc']}, {fe['elements']}, {fe['dofs']}" if fe else "none measured"
            ratio = f"{b['time_s'] / fe['solve_s']:.2g}×" if fe and b else "–"
            lines.append(f"| {name} | {t:g} | {fe_s} | {_f(fe and fe['solve_s'])} | "
                         f"{_f(b and b['tol'], 'g') if bvp else 'n/a'} | "
                         f"{_f(b and b['time_s'])} | {ratio} |")
    return lines


def _goals(data):
    lines = []
    e = data["cases"].get("elastica")
    if e:
        fe = _fastest(e["rows"], ELASTICA_TARGET, "solve_s")
        lines.append(f"- **Elastica to {ELASTICA_TARGET:g}**: " + (
            f"{fe['disc']} on {fe['elements']} elements (error {fe['error']:.2e}), warm solve "
            f"{fe['solve_s']:.2f} s, whole run in a warm process {fe['run_s']:.2f} s."
            if fe else "not reached on the meshes measured."))
        cli = data.get("elastica_cli")
        if cli:
            bare, full = cli["outputs off"], cli["with picture and XDMF"]
            lines.append(
                f"  Process wall time of `fem-ribbon run demos/elastica/elastica.toml --set "
                f"mesh.elements={cli['elements']} --set mesh.degree={cli['degree']}"
                + "".join(f" --set {s}" for s in cli.get("sets", ())) + "` (warm JIT "
                f"cache, min of {len(bare['wall_s'])}): outputs off (`output.picture=false`, "
                f"`output.xdmf=false`) {bare['min_s']:.2f} s (target < {CLI_BARE_S} s: "
                f"{'met' if bare['min_s'] < CLI_BARE_S else 'NOT met'}); with picture and XDMF "
                f"{full['min_s']:.2f} s (target < {CLI_OUTPUTS_S} s: "
                f"{'met' if full['min_s'] < CLI_OUTPUTS_S else 'NOT met'}).  Of this, "
                f"`python -c 'import fem_ribbon.simulation'` alone takes "
                f"{cli['import_fem_ribbon_simulation_s']:.2f} s (dolfinx, petsc4py, ufl).")
    m = data["cases"].get("mobius")
    if m:
        fe = _fastest(m["rows"], MOBIUS_TARGET, "solve_s")
        ok = fe is not None and fe["solve_s"] < MOBIUS_BUDGET_S
        best = min((r for r in m["rows"] if r.get("error")), key=lambda r: r["error"], default=None)
        lines.append(
            f"- **Möbius band, W/L = 1/30, to {MOBIUS_TARGET:g} in U from the Ritz start in < "
            f"{MOBIUS_BUDGET_S:g} s of solve**: " + (
                f"{'met' if ok else 'NOT met'}: the cheapest run at that error is "
                f"{fe['disc']} on {fe['elements']} elements, solve {fe['solve_s']:.2f} s "
                f"(error {fe['error']:.1e})." if fe else
                "NOT met: no run measured reaches it.") +
            (f"  Smallest error measured: {best['disc']} on {best['elements']} elements, "
             f"{best['error']:.1e}, solve {best['solve_s']:.2f} s." if best else "") +
            "  (The errors are against an extrapolated reference; errors far below the spread "
            "of the extrapolations, listed above, are not meaningful.)")
    return lines


def write_doc(data, pngs, path):
    """docs/performance.md: machine, versions, the tables, the targets, the plots."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mc = data["machine"]
    la0 = ", ".join(f"{x:.2f}" for x in mc["load_average_start"])
    la1 = ", ".join(f"{x:.2f}" for x in mc["load_average_end"])
    L = ["# Performance: speed against error", "",
         "Generated by `python benchmarks/speed_error.py" + (" --quick" if data["quick"] else "")
         + f"` on {mc['date']} (total {data['total_wall_s']:.0f} s); every figure is in "
         "`benchmarks/results/speed_error.json`.  Do not edit by hand.", "",
         "## Machine", "",
         f"- CPU: {mc['cpu_model']}, {mc['cores']} cores (lscpu); host {mc['node']}.",
         f"- Load average (1, 5, 15 min) at the start: {la0}; at the end: {la1}.  The machine "
         "is shared with other jobs, so every time here is measured under whatever load they "
         "made; compare times within this file, not across machines.",
         f"- Versions: dolfinx {mc['dolfinx']}, PETSc {mc['petsc']}, Python {mc['python']}.  "
         "Serial runs (1 MPI rank).", "",
         "## What is measured", "",
         "- **solve warm**: SNES time (`summary.wall_time_s.solve`, relaxation included) of a "
         "run in a process that already ran the same scene, with `simulation.run(reuse=...)` "
         "(no form built or compiled).  **run warm**: the wall time of that whole `run` call "
         "(start, solve, observables; no outputs).  **solve 1st**: the same for the first run "
         "of that mesh (new forms, JIT cache warm).  **JIT cached**: form compilation time of "
         "that first run with a warm disk cache.  **JIT empty cache**: one run in a child "
         "process with `XDG_CACHE_HOME` an empty folder (for the scene's own degree only, to keep "
         "the run short; the forms do not depend on N).",
         "- **error**: against a closed form where there is one (elastica: elliptic integrals; "
         "helix: the uniform helix), else against a **Richardson extrapolation** of the finest "
         "meshes of one discretisation (twisted strip energy, Möbius U), with the rate fitted "
         "from the successive differences of the three finest.  Fitted rates: −slope of "
         "log error against log N (np.polyfit) over the meshes of one discretisation.",
         "- **solve_bvp**: an independent solver (scipy's collocation) of the same equations, "
         "timed in the same process at several tolerances, error against the same truth.", ""]
    L += ["## Targets (issue #11)", ""] + _goals(data) + [""]
    L += ["## Which discretisation reaches an error fastest", "",
          "Among the runs measured (not interpolated), the smallest warm solve time at or below "
          "each error, and the same for solve_bvp; speed-up = solve_bvp time / FE time (> 1: "
          "the finite elements are faster).", ""] + _targets_table(data) + [""]
    for name, rec in data["cases"].items():
        L += [f"## {name}", "", f"Error: {rec['quantity']}; truth: {rec['truth']}.", ""]
        if "reference" in rec:
            ref = rec["reference"]
            L.append(f"Reference: {ref['value']:.12g} ({ref['source']}; rate of the "
                     f"differences {_f(ref.get('rate_of_differences'))}"
                     + ("; quick mode: the finest run, not extrapolated" if ref.get("finest_only")
                        else "") + ").  Extrapolations of every discretisation: "
                     + ", ".join(f"{k} {v['value']:.12g} (rate {v['rate_of_differences']:.2f})"
                                 for k, v in ref["all"].items()) + ".")
            if name == "mobius":
                L.append(f"U/π = {rec['reference_U_over_pi']:.6f}; Starostin & van der "
                         f"Heijden's published value ≈ {rec['published_U_over_pi']}.")
            L.append("")
        L += _case_table(rec) + [""]
        L.append("Fitted rates: " + ", ".join(f"{k} {_f(v, '.2f')}"
                                              for k, v in rec["fitted_rates"].items()) + ".")
        jit = rec.get("jit_empty_cache")
        if jit:
            L.append("JIT with an empty cache: " + ", ".join(
                f"{k} {v['jit_s']:.1f} s (process {v['process_wall_s']:.1f} s)" if "jit_s" in v
                else f"{k} failed" for k, v in jit.items()) + ".")
        rs = rec.get("reference_solver")
        if rs:
            L += ["", f"Reference solver: {rs['name']}"
                  + (f" (that FE guess cost {rs['guess_solve_s']:.2f} s of solve, not counted "
                     "below)" if "guess_solve_s" in rs else "") + ".", "",
                  "| tol | error | time [s] | nodes |", "|---|---|---|---|"]
            for r in rs["rows"]:
                L.append(f"| {r['tol']:g} | failed: {r['failed'][:60]} | | |" if "failed" in r
                         else f"| {r['tol']:g} | {r['error']:.2e} | {r['time_s']:.3f} | "
                              f"{r['nodes']} |")
        if name in pngs:
            rel = os.path.relpath(pngs[name], path.parent)
            L += ["", f"![{name}: error against solve time]({rel})"]
        L.append("")
    path.write_text("\n".join(L) + "\n")
