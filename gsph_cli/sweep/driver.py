"""`gsph sweep`: run a sweep's points, then report. Orchestration only."""

import os
import signal

from rich.console import Console
from rich.table import Table

from gsph_cli.output import OutputError, check_writable
from gsph_cli.sweep import report
from gsph_cli.sweep.execute import ClusterUnreachable, run_dask, run_local, signal_running, task_of

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130  # 143 after SIGTERM


def run_sweep(sweep, jobs: int | None, dask: str | None, target: float | None, list_only: bool,
              console: Console, err: Console) -> int:
    # Largest first (particles x steps, steps ~ refine), so the long points do not run last.
    points = sorted(sweep.points, key=lambda p: -p.particles * (p.refine or 1.0))
    if list_only:
        for p in sweep.points:
            console.print(f"{p.name}: about {p.particles:.0f} particles; gsph run {sweep.base_deck} "
                          + " ".join(f"--set '{s}'" for s in p.overrides))
        return EXIT_OK
    try:
        check_writable(sweep.dir)
    except OutputError as exc:
        err.print(f"error: sweep.dir: {exc}")
        return EXIT_BAD_INPUT
    tasks = [task_of(sweep, p) for p in points]
    jobs = jobs or os.cpu_count() or 1
    where = f"on the Dask cluster at {dask}" if dask else f"{min(jobs, len(tasks))} at a time"
    console.print(f"sweep {sweep.name}: {len(tasks)} points, {where}; folders in {sweep.dir}")
    done = []

    def on_done(row):
        done.append(row)
        state = "finished earlier" if row.get("skipped") else f"{row['status']} in {row['process_seconds']:.1f} s"
        metric = row.get("metrics", {})
        shown = ", ".join(f"{k} {v:.4g}" for k, v in metric.items())
        console.print(f"  [{len(done)}/{len(tasks)}] {row['name']}: {state}" + (f"; {shown}" if shown else ""))

    stop = {}

    def interrupted(signum, frame):
        stop["signal"] = signum
        signal_running(signum)  # each running point saves its state and exits
        raise KeyboardInterrupt

    previous = {s: signal.signal(s, interrupted) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        rows = run_dask(tasks, dask, on_done) if dask else run_local(tasks, jobs, on_done)
    except ClusterUnreachable as exc:
        err.print(f"error: --dask: {exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        err.print("sweep interrupted: finished points are kept; run the same command again to go on")
        return 128 + stop.get("signal", signal.SIGINT)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    results = {r["name"]: r for r in rows}
    table_rows = report.tabulate(sweep, results)
    csv_path, png_path = sweep.dir / "sweep.csv", sweep.dir / "sweep.png"
    report.write_csv(table_rows, csv_path)
    console.print(report.table(sweep, table_rows))
    column, m = sweep.error_column, sweep.metrics
    self_referenced = m["kind"] == "observables" and m["error"] not in m["reference"]
    fits = report.convergence(table_rows, column, m["error"] if self_referenced else None)
    console.print(_orders_table(fits, m["error"] if self_referenced else column, self_referenced))
    targets = (target,) if target is not None else DEFAULT_TARGETS
    report.plot(sweep, table_rows, fits, png_path, targets)
    console.print(f"results: {csv_path}; plot: {png_path}")
    if target is None:
        console.print(f"without --target-error, the cheapest points for {column} <= "
                      + " and <= ".join(f"{t:g}" for t in DEFAULT_TARGETS) + ":")
    for t in targets:
        _print_target(table_rows, fits, column, t, console, extrapolate=not self_referenced)
    return _exit_code(rows, err)


# The recommendation printed without --target-error: errors of 1% and 0.1% (relative for
# observables; for Sod's L1 errors, of a density of order 1).
DEFAULT_TARGETS = (0.01, 0.001)


def _orders_table(fits: dict, column: str, successive: bool) -> Table:
    what = (f"the change of {column} from one refinement to the next ~ spacing^p (all points; local: the three "
            "finest)" if successive else f"{column} ~ spacing^p (all points; local: the two finest)")
    t = Table(title=f"convergence: {what}, cost ~ spacing^-q")
    for col in ("configuration", "p", "local p", "q", "points"):
        t.add_column(col, justify="left" if col == "configuration" else "right")
    for config, f in fits.items():
        t.add_row(config, f"{f['order']:.2f}", f"{f['local_order']:.2f}", f"{f['cost_order']:.2f}", str(f["points"]))
    return t


def _print_target(rows, fits, column: str, target: float, console: Console, extrapolate: bool) -> None:
    best = report.cheapest_within(rows, column, target)
    if best is not None:
        console.print(f"cheapest point with {column} <= {target:g}: {best['configuration']} at refine "
                      f"{best['refine']} ({best['particles']} particles): {column} = {best[column]:.4g}, "
                      f"cost {best['cost_seconds']:.3g} s")
        return
    console.print(f"no point reaches {column} <= {target:g}")
    if not extrapolate:  # each error is against its own configuration's finest run, itself error-free
        console.print("  (the errors are against each configuration's finest run, so they cannot be "
                      "extrapolated; give metrics.reference values to estimate the spacing needed)")
        return
    guesses = report.extrapolate(fits, column, target)
    if guesses:
        g = guesses[0]
        console.print(f"  extrapolating each configuration's local order, the cheapest would be "
                      f"{g['configuration']} at spacing {g['spacing']:.3g} (order {g['order']:.2f}), costing about "
                      f"{g['cost_seconds']:.3g} s: an estimate, not a measurement")


def _exit_code(rows: list[dict], err: Console) -> int:
    if any(r["status"] == "interrupted" for r in rows):
        err.print("sweep interrupted: finished points are kept; run the same command again to go on")
        return EXIT_INTERRUPTED
    failed = [r for r in rows if r["status"] not in ("completed", "unstable")]
    for r in failed:
        err.print(f"error: point {r['name']} failed (exit code {r['exit_code']}):\n{r.get('message', '')}")
    unstable = [r["name"] for r in rows if r["status"] == "unstable"]
    if unstable:
        err.print(f"note: {len(unstable)} point(s) went unstable (a result, not an error): {', '.join(unstable)}")
    return EXIT_FAILED if failed else EXIT_OK

