"""The sweep's results: one row per point, errors, the Pareto front of error against cost,
convergence orders, the cheapest point within a tolerance; as CSV, a table and a PNG.

Cost is the wall time of stepping and writing output: what grows with the problem. The
setup (building the particles, loading the compiled code) and the JIT compile are recorded
apart; once the compiled code is cached they are a second or two per run.
"""

import csv
import io
import math
import os
from pathlib import Path

import numpy as np
from rich.table import Table

from gsph_cli.output.atomic import open_exclusive, temp_path, write_text_atomic

# Columns of every row, in CSV order, after the point and its axes.
COST_COLUMNS = ("status", "particles", "steps", "particle_steps", "threads", "wall_setup", "wall_jit",
                "wall_stepping", "wall_output", "wall_total", "cost_seconds", "process_seconds", "peak_memory_mb")


def tabulate(sweep, results: dict) -> list[dict]:
    """Rows in the sweep's point order: axes, resolution, metrics, errors and cost.

    results maps point name -> run_point's row. Observables get a relative error against
    the sweep file's reference or the finest completed run of their configuration (whose
    own error is then 0 and which is left out of fits and plots)."""
    rows = []
    for point in sweep.points:
        r = results.get(point.name, {"status": "not run"})
        row = {"point": point.name, **dict(point.labels), "configuration": point.configuration,
               "refine": point.refine, "spacing": point.spacing}
        row.update({k: r.get(k) for k in COST_COLUMNS})
        row.update(r.get("metrics", {}))
        rows.append(row)
    if sweep.metrics["kind"] == "observables":
        _observable_errors(sweep, rows)
    for row in rows:
        if row.get(sweep.error_column) is None:
            row[sweep.error_column] = math.nan
    return rows


def _observable_errors(sweep, rows: list[dict]) -> None:
    names, given = sweep.metrics["names"], sweep.metrics["reference"]
    for name in names:
        for config in {row["configuration"] for row in rows}:
            mine = [r for r in rows if r["configuration"] == config and r.get(name) is not None]
            if name in given:
                ref, ref_row = given[name], None
            elif mine:
                ref_row = min(mine, key=lambda r: r["spacing"])
                ref = ref_row[name]
            else:
                continue
            for r in mine:
                r[f"{name}_error"] = math.nan if r is ref_row else abs(r[name] - ref) / abs(ref)
                r[f"{name}_reference"] = ref


def usable(rows: list[dict], column: str) -> list[dict]:
    """Rows with a finite, positive error and a cost."""
    return [r for r in rows if r.get("cost_seconds") is not None and np.isfinite(r[column]) and r[column] > 0]


def pareto_front(costs, errors) -> list[int]:
    """Indices of the points no other point beats in both cost and error, cheapest first."""
    order = sorted(range(len(costs)), key=lambda k: (costs[k], errors[k]))
    front, best = [], math.inf
    for k in order:
        if errors[k] < best:
            front.append(k)
            best = errors[k]
    return front


def power_law(x, y) -> tuple[float, float]:
    """Least-squares fit of log y = p log x + log c: returns (p, c). Needs two distinct x."""
    lx, ly = np.log(np.asarray(x, float)), np.log(np.asarray(y, float))
    p, logc = np.polyfit(lx, ly, 1)
    return float(p), float(math.exp(logc))


def convergence(rows: list[dict], column: str, values: str | None = None) -> dict:
    """Per configuration: the fitted order of error in spacing over all its usable points
    (error ~ c spacing^p), the local order of its two finest points, and the order of cost
    in spacing (cost ~ k spacing^-q).

    values: the observable column when the errors are against each configuration's own
    finest run. Those errors, f(h) - f(h_finest), are not ~ h^p (at h = 2 h_finest and
    4 h_finest a first-order f gives an order of 1.58), so the orders are taken instead
    from the change between successive refinements, |f(h_k) - f(h_k+1)| ~ h^p, which needs
    three points; local: the three finest."""
    fits = {}
    for config in dict.fromkeys(r["configuration"] for r in rows):
        if values is None:
            mine = sorted((r for r in usable(rows, column) if r["configuration"] == config),
                          key=lambda r: r["spacing"])
            h = [r["spacing"] for r in mine]
            e = [r[column] for r in mine]
        else:
            mine = sorted((r for r in rows if r["configuration"] == config and r.get("cost_seconds") is not None
                           and r.get(values) is not None and np.isfinite(r[values])), key=lambda r: r["spacing"])
            h = [r["spacing"] for r in mine[1:]]  # each change at the coarser spacing of its pair
            e = [abs(b[values] - a[values]) for a, b in zip(mine, mine[1:])]
        if len(set(h)) < 2 or min(e, default=0.0) <= 0.0:
            continue
        p, _ = power_law(h, e)
        local, _ = power_law(h[:2], e[:2])
        q, k = power_law([r["spacing"] for r in mine], [r["cost_seconds"] for r in mine])
        fits[config] = {"order": p, "local_order": local, "cost_order": -q, "cost_c": k, "points": len(mine),
                        "finest": mine[0]}
    return fits


def cheapest_within(rows: list[dict], column: str, target: float) -> dict | None:
    ok = [r for r in usable(rows, column) if r[column] <= target]
    return min(ok, key=lambda r: r["cost_seconds"]) if ok else None


def extrapolate(fits: dict, column: str, target: float) -> list[dict]:
    """For each configuration still above target at its finest point: the spacing at which
    the local order (of its two finest points) would reach target, and the cost of that
    spacing by the fitted cost law; cheapest first. An error curve that levels off has a
    small local order, and its extrapolation is rightly expensive."""
    out = []
    for config, f in fits.items():
        finest = f["finest"]
        if f["local_order"] <= 0 or finest[column] <= target:
            continue
        h = finest["spacing"] * (target / finest[column]) ** (1.0 / f["local_order"])
        out.append({"configuration": config, "spacing": h, "order": f["local_order"],
                    "cost_seconds": f["cost_c"] * h ** -f["cost_order"]})
    return sorted(out, key=lambda e: e["cost_seconds"])


def write_csv(rows: list[dict], path: Path) -> None:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, columns)
    w.writeheader()
    w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
    write_text_atomic(path, text.getvalue())


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def table(sweep, rows: list[dict]) -> Table:
    metric_cols = (["L1_rho", "L1_u", "L1_p"] if sweep.metrics["kind"] == "riemann"
                   else [c for n in sweep.metrics["names"] for c in (n, f"{n}_error")])
    t = Table(title=f"sweep {sweep.name}: {len(rows)} points (cost: wall time of stepping and output, one thread each)")
    for col in ("configuration", "refine", "particles", "status", *metric_cols, "steps", "cost [s]", "memory [MB]"):
        t.add_column(col, justify="left" if col == "configuration" else "right")
    for r in rows:
        t.add_row(r["configuration"], _fmt(r["refine"]), _fmt(r["particles"]), _fmt(r["status"]),
                  *[_fmt(r.get(c)) for c in metric_cols], _fmt(r["steps"]), _fmt(r["cost_seconds"]),
                  _fmt(r["peak_memory_mb"]))
    return t


def plot(sweep, rows: list[dict], fits: dict, path: Path, targets=()) -> None:
    """Left: error against cost, log axes, the Pareto front joined and labelled, the target
    errors as lines. Right: error against spacing per configuration, with its fitted order."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, NullFormatter

    column = sweep.error_column
    pts = usable(rows, column)
    configs = list(dict.fromkeys(r["configuration"] for r in rows))
    colours = {c: plt.cm.tab10(k % 10) for k, c in enumerate(configs)}
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5))
    for c in configs:
        mine = [r for r in pts if r["configuration"] == c]
        if not mine:
            continue
        ax.scatter([r["cost_seconds"] for r in mine], [r[column] for r in mine], color=colours[c], label=c, zorder=3)
        mine.sort(key=lambda r: r["spacing"])
        fit = fits.get(c)
        tag = f"{c} (order {fit['order']:.2f})" if fit else c
        bx.plot([r["spacing"] for r in mine], [r[column] for r in mine], "o-", color=colours[c], label=tag)
    front = [pts[k] for k in pareto_front([r["cost_seconds"] for r in pts], [r[column] for r in pts])]
    if front:
        ax.plot([r["cost_seconds"] for r in front], [r[column] for r in front], "k--", lw=1, zorder=2,
                label="Pareto front")
        for r in front:
            ax.annotate(f"{r['configuration']}, r={_fmt(r['refine'])}", (r["cost_seconds"], r[column]),
                        textcoords="offset points", xytext=(5, 4), fontsize=7)
    for t in targets:
        for a in (ax, bx):
            a.axhline(t, color="grey", ls=":", lw=1.2, label=f"target {column} = {t:g}")
    plain = FuncFormatter(lambda v, _: f"{v:g}")  # 0.1, 1, 10 rather than 10^-1, 10^0, 10^1
    for a, xlabel in ((ax, "cost: stepping + output wall time [s]"), (bx, "spacing of the first body [m]")):
        a.set_xscale("log")
        a.set_yscale("log")
        for axis in (a.xaxis, a.yaxis):
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(NullFormatter())
        a.set_xlabel(xlabel)
        a.set_ylabel(column)
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    ax.set_title(f"{sweep.name}: error against cost")
    bx.set_title("error against resolution")
    fig.tight_layout()
    tmp = temp_path(path)
    open_exclusive(tmp).close()  # savefig then writes into our own file, not a planted link
    fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    os.replace(tmp, path)
