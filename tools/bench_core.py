#!/usr/bin/env python3
"""Throughput, scaling and time per stage of the Numba core on fixed Taylor-bar problems.

Each row steps one problem for a fixed number of steps of the deck's stepper (the runner's
time loop is not involved) in its own process, so that its peak memory is its own:

  2D iron Taylor bar (decks/taylor_bar_gsph.toml), GSPH first order M4/M4, and second
  order, at about 5k, 20k, 80k and 320k particles, and AVSPH (1, 1) with M4 (the deck
  with scheme.kind=avsph, as decks/taylor_bar_avsph_11.toml) at about 5k, 20k and 80k;
  the same 2D bar at h = 2 dx (scheme.smoothing_factor=2.0, about 45 neighbours: the work
  per particle of PySPH's Taylor-bar example, issue 18), orders 1 and 2, at about 20k and 80k;
  3D copper bar (decks/taylor_bar_copper_3d.toml) at about 20k, 100k and 160k.

Columns: neighbours per particle (list entries over particles); particle-steps per second;
pair interactions per second (neighbour-list entries: each pair counted from both ends, as
the gathers visit it and as PySPH counts its pair loops); the share of the step in each stage; peak
memory per particle while stepping (peak RSS above the interpreter with the compiled
code loaded, particle state included); threads. "output" is one snapshot of every
format, timed, at the deck's snapshot cadence (snapshots per step = (t_end / every) /
(t_end / dt)), as a share of step + output time. Then the hardware's own ceiling (a
compute-bound loop and a streaming triad on 1 thread and on all); the 80k 2D row through
the run loop of `gsph run` (guard, rollback copy, history; nothing written); the scaling
of the 80k 2D row, from --repeat interleaved 1-thread / all-thread runs. The host's other
tenants slow any single run, all stages alike, by up to 30% (all-thread runs far more than
1-thread ones), so best, median and worst are printed; the targets are checked on the best
of the runs, what the code does when the host lets it, with the medians beside. The JIT
figures: a
fresh process
with an empty cache (NUMBA_CACHE_DIR pointed at an empty folder) and a warm one, each to
its first step of the 2D strength deck; and the issue's targets, checked.

    python tools/bench_core.py            # default sizes, < 10 min on 2 cores
    python tools/bench_core.py --quick    # smoke test: smallest sizes, few steps
    python tools/bench_core.py --threads 1 --rows 2d-o1
    python tools/bench_core.py --rows 2d-o1-h2 2d-o2-h2 --row-repeat 3 --no-scaling --no-jit
    python tools/bench_core.py --sod --repeat 5   # small runs: warm Sod wall time, per-step costs
    python tools/bench_core.py --run-loop --repeat 5   # the run loop against the bare stepper
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DECK_2D = ROOT / "decks" / "taylor_bar_gsph.toml"
DECK_3D = ROOT / "decks" / "taylor_bar_copper_3d.toml"
DECK_SOD = ROOT / "decks" / "sod.toml"

# (key, label, deck, overrides, [(target particles, spacing)])
# 2D bar: 7.6 mm x 25.4 mm; 3D bar: radius 3.2 mm, length 32.4 mm.
PROBLEMS = [
    ("2d-o1", "2D GSPH order 1 M4/M4", DECK_2D, [],
     [(5e3, 0.2e-3), (20e3, 0.1e-3), (80e3, 0.05e-3), (320e3, 0.025e-3)]),
    ("2d-o2", "2D GSPH order 2 M4/M4", DECK_2D, ["scheme.reconstruction=2"],
     [(5e3, 0.2e-3), (20e3, 0.1e-3), (80e3, 0.05e-3), (320e3, 0.025e-3)]),
    ("2d-av11", "2D AVSPH (1,1) M4", DECK_2D, ["scheme.kind=avsph", "scheme.av_alpha=1.0", "scheme.av_beta=1.0"],
     [(5e3, 0.2e-3), (20e3, 0.1e-3), (80e3, 0.05e-3)]),
    ("2d-o1-h2", "2D GSPH o1 M4/M4 h=2dx", DECK_2D, ["scheme.smoothing_factor=2.0"],
     [(20e3, 0.1e-3), (80e3, 0.05e-3)]),
    ("2d-o2-h2", "2D GSPH o2 M4/M4 h=2dx", DECK_2D, ["scheme.reconstruction=2", "scheme.smoothing_factor=2.0"],
     [(20e3, 0.1e-3), (80e3, 0.05e-3)]),
    ("3d-o1", "3D GSPH order 1 M4/M4", DECK_3D, [],
     [(20e3, 0.38e-3), (100e3, 0.222e-3), (160e3, 0.187e-3)]),
]
STAGES = ("neighbours", "gradients", "hydrodynamic", "deviatoric", "avsph", "update", "ghosts", "other", "output")


def steps_for(n: int, quick: bool) -> int:
    """About 4 million particle-steps per row (a few seconds), at least 10 steps."""
    if quick:
        return 5
    return int(min(200, max(10, 4e6 / n)))


# -- child: one problem ---------------------------------------------------------------


def _status_kib(key: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key):
                return int(line.split()[1])
    return 0


def _reset_peak_rss() -> bool:
    """Linux: writing 5 to clear_refs resets VmHWM (the peak RSS) to the current RSS."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def run_problem(spec: dict) -> dict:
    import numba
    import numpy as np

    from gsph_cli.case import build_case
    from gsph_cli.core.state import Particles
    from gsph_cli.deck import load_deck

    if spec["threads"]:
        numba.set_num_threads(spec["threads"])

    deck = load_deck(Path(spec["deck"]), spec["overrides"])
    case = build_case(deck)
    p = case.initial_particles()
    # Compile or load every stage on a few particles first, as the runner does.
    few = Particles(**{k: getattr(p, k)[:8].copy() for k in p.__dataclass_fields__})
    tiny = case.stepper(few)
    tiny.refresh_eos()
    tiny.step(tiny.stable_dt() * 1e-3)
    del tiny, few
    base_kib = _status_kib("VmRSS:") - sum(getattr(p, k).nbytes for k in p.__dataclass_fields__) // 1024
    peak_ok = _reset_peak_rss()

    stepper = case.stepper(p)
    stepper.refresh_eos()
    dt0 = stepper.stable_dt()
    for _ in range(spec["warm_steps"]):
        stepper.step(stepper.stable_dt())
    stepper.times.seconds.clear()
    t0 = time.perf_counter()
    pairs = 0
    for _ in range(spec["steps"]):
        stepper.step(stepper.stable_dt())
        pairs += stepper.pair_count
    wall = time.perf_counter() - t0
    # Without the reset the peak includes building the lattice: an upper bound.
    peak_kib = _status_kib("VmHWM:")
    stages = {k: v for k, v in stepper.times.seconds.items()}
    stages["other"] = max(wall - sum(stages.values()), 0.0)

    # One snapshot of every format of the deck, timed (the second of two: the first pays
    # for imports), scaled to the deck's cadence.
    from gsph_cli.output import SnapshotSeries
    from gsph_cli.runner.simulation import snapshot_fields

    write_s = float("nan")
    with tempfile.TemporaryDirectory() as tmp:
        series = SnapshotSeries(Path(tmp), case.output.formats, attrs={"deck": "bench"})
        for k in range(2):
            t1 = time.perf_counter()
            x, fields = snapshot_fields(p, case.materials.any_strength)
            series.write(step=k, time=float(k), dt=dt0, positions=x, fields=fields)
            write_s = time.perf_counter() - t1
    every = case.output.every
    snaps_per_step = (case.t_end / every) / (case.t_end / dt0) if every > 0 else 0.0
    return {
        "n": int(p.n),
        "steps": spec["steps"],
        "wall": wall,
        "pairs": pairs,
        "stages": stages,
        "output_per_step": write_s * snaps_per_step,
        "snapshot_seconds": write_s,
        "peak_bytes_per_particle": (peak_kib - base_kib) * 1024 / p.n,
        "threads": numba.get_num_threads(),
        "layer": numba.threading_layer(),
        "peak_reset": peak_ok,
        "finite": bool(np.all(np.isfinite(p.p)) and np.all(np.isfinite(p.x))),
    }


def run_jit_probe(spec: dict) -> dict:
    """Import, build the 2D strength deck, compile (or load) every stage: the time a fresh
    `gsph run` needs before its first step."""
    t_start = spec["spawned"]
    t_imp = time.perf_counter()
    import numba

    from gsph_cli.case import build_case
    from gsph_cli.core.state import Particles
    from gsph_cli.core.gsph import GodunovStepper
    from gsph_cli.deck import load_deck

    imported = time.perf_counter() - t_imp
    if spec["threads"]:
        numba.set_num_threads(spec["threads"])
    case = build_case(load_deck(DECK_2D, []))
    p = case.initial_particles()
    t0 = time.perf_counter()
    few = Particles(**{k: getattr(p, k)[:8].copy() for k in p.__dataclass_fields__})
    tiny = GodunovStepper(few, case.materials, case.scheme, case.boundaries())
    tiny.refresh_eos()
    tiny.step(tiny.stable_dt() * 1e-3)
    compile_s = time.perf_counter() - t0
    stepper = GodunovStepper(p, case.materials, case.scheme, case.boundaries())
    stepper.refresh_eos()
    to_first_step = time.time() - t_start
    stepper.step(stepper.stable_dt())
    return {"import": imported, "compile": compile_s, "to_first_step": to_first_step}


def _bare_same_steps(case, dts) -> float:
    """Seconds the bare stepper takes for the steps a run took (the same dt, the same re-sorts,
    the CFL vote of each step as the bare rows take it): the run loop's steps at equal work."""
    from gsph_cli.core.stepper import REORDER_EVERY

    stepper = case.stepper(case.initial_particles())
    stepper.refresh_eos()
    t0 = time.perf_counter()
    for k, dt in enumerate(dts, 1):
        stepper.stable_dt()
        stepper.step(dt)
        if k % REORDER_EVERY == 0:
            stepper.reorder()
    return time.perf_counter() - t0


def run_through_runner(spec: dict) -> dict:
    """The same problem through the run loop of `gsph run` (Simulation, nothing written): the
    stepper plus the guard's scan, the rollback copy, the history row and the rate bound of
    every step; and the bare stepper taking the same steps (_bare_same_steps), loop and bare
    alternated three times, the fastest of each kept: the host's other tenants only ever add
    time, so the two fastest differ by the loop's own cost alone (the bare rows stop earlier in
    the impact, where the lists are shorter). Three times the steps of a row; both include the
    first step, which sizes the neighbour lists."""
    import numba

    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.runner.simulation import Simulation

    if spec["threads"]:
        numba.set_num_threads(spec["threads"])
    case = build_case(load_deck(Path(spec["deck"]), spec["overrides"]))
    probe = case.stepper(case.initial_particles())
    probe.refresh_eos()
    t_end = probe.stable_dt() * spec["steps"]
    case = build_case(load_deck(Path(spec["deck"]), [*spec["overrides"], f"case.t_end={t_end!r}"]))
    sim = Simulation(case, None)
    result = sim.run()
    dts = [row[2] for row in sim.history.rows[1:]]
    loop, bare = [result.wall["stepping"]], [_bare_same_steps(case, dts)]
    for _ in range(2):
        loop.append(Simulation(build_case(case.deck), None).run().wall["stepping"])
        bare.append(_bare_same_steps(case, dts))
    return {"n": result.particles, "steps": result.steps_taken, "wall": min(loop), "bare_wall": min(bare),
            "threads": numba.get_num_threads()}


def run_sod_probe(spec: dict) -> dict:
    """A warm small run, decks/sod.toml (800 particles, one thread as `gsph run` chooses below
    cli.SMALL_RUN): its stepping through the run loop (Simulation, nothing written) and the
    bare stepper taking the same steps (the same dt, the same reorders), so that the
    difference is the loop's own per-step cost (guard, rollback copy, history, rate bound,
    landing); and the bare step of the deck at 50 particles, where the pair work is small:
    the stepper's own per-step cost (Python and the calls into the jitted stages)."""
    import numba

    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.runner.simulation import Simulation

    numba.set_num_threads(spec["threads"] or 1)
    case = build_case(load_deck(DECK_SOD, []))
    sim = Simulation(case, None)
    result = sim.run()
    dts = [row[2] for row in sim.history.rows[1:]]

    bare_s = _bare_same_steps(case, dts)
    small_case = build_case(load_deck(DECK_SOD, ["bodies.*.spacing=0.04"]))
    small = min(_bare_same_steps(small_case, [dts[0] * 16] * 300) for _ in range(3)) / 300
    steps = result.steps_taken
    return {"steps": steps, "run_wall": result.wall["stepping"], "bare_wall": bare_s,
            "loop_us": 1e6 * (result.wall["stepping"] - bare_s) / steps, "step_us": 1e6 * bare_s / steps,
            "small_step_us": 1e6 * small, "threads": numba.get_num_threads()}


def run_ceiling_probe(spec: dict) -> dict:
    """What 2 threads can gain on this machine at all: a compute-bound loop (a dependent
    chain of multiplies and a division per element, no memory traffic) and a streaming
    triad (memory bandwidth), each timed on 1 thread and on all of them, best of 3."""
    import numba
    import numpy as np
    from numba import njit, prange

    @njit(parallel=True)
    def compute(out, iters):
        for i in prange(out.shape[0]):
            x = i * 1e-6
            for _ in range(iters):
                x = x * 0.999999 + 1e-7 / (1.0 + x * x)
            out[i] = x

    @njit(parallel=True)
    def triad(a, b, c):
        for i in prange(a.shape[0]):
            a[i] = b[i] + 1.5 * c[i]

    out = np.empty(100_000)
    a, b, c = np.zeros(8_000_000), np.ones(8_000_000), np.ones(8_000_000)
    result = {}
    for threads in (1, spec["threads"] or numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        compute(out[:10], 10)
        triad(a, b, c)
        best_c = best_t = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            compute(out, 1000)
            t1 = time.perf_counter()
            triad(a, b, c)
            t2 = time.perf_counter()
            best_c, best_t = min(best_c, t1 - t0), min(best_t, t2 - t1)
        result[str(threads)] = {"compute": best_c, "triad": best_t, "triad_gb_s": 3 * a.nbytes / best_t / 1e9}
    return result


def child(argv: list[str]) -> None:
    import gsph_cli  # noqa: F401  (first, as in `gsph run`: its thread settings precede NumPy and Numba)

    spec = json.loads(argv[0])
    probe = spec.get("probe")
    run = {"jit": run_jit_probe, "ceiling": run_ceiling_probe, "runner": run_through_runner,
           "sod": run_sod_probe}.get(probe, run_problem)
    out = run(spec)
    print("RESULT " + json.dumps(out), flush=True)


# -- parent -------------------------------------------------------------------------


def spawn(spec: dict, env=None) -> dict:
    spec = dict(spec, spawned=time.time())
    proc = subprocess.run([sys.executable, __file__, "--child", json.dumps(spec)], capture_output=True,
                          text=True, env=_this_tree(env), cwd=ROOT)
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    sys.stderr.write(proc.stdout + proc.stderr)
    raise SystemExit(f"bench_core: child failed: {spec}")


def _this_tree(env=None) -> dict:
    """The environment with this tree's gsph_cli first on the path (a copy of the repository
    at another commit benchmarks its own code)."""
    env = dict(env if env is not None else os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def sod_wall(out: Path) -> float:
    """Process wall time of a warm `gsph run decks/sod.toml` (start-up, imports, the run, its
    snapshots and summary), seconds."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "gsph_cli", "run", str(DECK_SOD), "--out", str(out), "--quiet"],
                   check=True, env=_this_tree(), cwd=ROOT, capture_output=True)
    return time.perf_counter() - t0


def small_runs(repeat: int) -> None:
    """--sod: the warm Sod run, `repeat` times (the cache warmed first): best and median."""
    with tempfile.TemporaryDirectory() as tmp:
        sod_wall(Path(tmp) / "warm")
        walls, probes = [], []
        for k in range(repeat):
            walls.append(sod_wall(Path(tmp) / f"sod{k}"))
            probes.append(spawn({"probe": "sod", "threads": 0}))
    median = lambda values: sorted(values)[len(values) // 2]  # noqa: E731
    steps = probes[0]["steps"]

    def line(what, values, unit, scale=1.0):
        print(f"  {what:58s} {min(values) * scale:8.3g} {median(values) * scale:8.3g} {max(values) * scale:8.3g} {unit}")

    print(f"\nwarm Sod (decks/sod.toml, 800 particles, {steps} steps, {probes[0]['threads']} thread), {repeat} runs:"
          f"{'best':>13s} {'median':>8s} {'worst':>8s}")
    line("`gsph run decks/sod.toml` wall time (process)", walls, "s")
    line("stepping through the run loop", [p["run_wall"] for p in probes], "s")
    line("the bare stepper, the same steps", [p["bare_wall"] for p in probes], "s")
    line("the run loop's own cost a step (guard, copy, history, vote)", [p["loop_us"] for p in probes], "us")
    line("a bare step", [p["step_us"] for p in probes], "us")
    line("a bare step at 50 particles (the stepper's own cost)", [p["small_step_us"] for p in probes], "us")


def run_loop_rows(repeat: int, threads: int, steps: int) -> None:
    """--run-loop: the 77k 2D order 1 bar through the run loop against the bare stepper taking
    the same steps, `repeat` times: best and median of each and of the gap."""
    spec = {"probe": "runner", "deck": str(DECK_2D), "overrides": ["bodies.*.spacing=0.05e-3"], "threads": threads,
            "steps": steps or 3 * steps_for(80_000, False)}
    runs = [spawn(spec) for _ in range(repeat)]
    median = lambda values: sorted(values)[len(values) // 2]  # noqa: E731
    loop = [r["n"] * r["steps"] / r["wall"] for r in runs]
    bare = [r["n"] * r["steps"] / r["bare_wall"] for r in runs]
    gap = [100 * (r["bare_wall"] / r["wall"] - 1) for r in runs]
    print(f"\n2D order 1 at {runs[0]['n']}, {runs[0]['steps']} steps, {runs[0]['threads']} threads, {repeat} runs "
          f"(best / median / worst):")
    print(f"  through the run loop        {max(loop):.3g} / {median(loop):.3g} / {min(loop):.3g} p-steps/s")
    print(f"  the bare stepper, same steps {max(bare):.3g} / {median(bare):.3g} / {min(bare):.3g} p-steps/s")
    print(f"  the loop against the bare stepper, each run's pair: {max(gap):+.1f}% / {median(gap):+.1f}% / "
          f"{min(gap):+.1f}%")


def fmt_rate(x: float) -> str:
    return f"{x:.3g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke test: smallest size of each problem, 5 steps")
    ap.add_argument("--threads", type=int, default=0, help="threads (default: all cores)")
    ap.add_argument("--rows", nargs="+", default=[k for k, *_ in PROBLEMS],
                    help="problems: " + " ".join(k for k, *_ in PROBLEMS))
    ap.add_argument("--row-repeat", type=int, default=1,
                    help="runs of each row, interleaved over the rows: the table shows the best, with the median")
    ap.add_argument("--max-particles", type=float, default=float("inf"), help="skip larger sizes")
    ap.add_argument("--steps", type=int, default=0, help="steps per row (default: ~4e6 particle-steps)")
    ap.add_argument("--no-jit", action="store_true", help="skip the cold/warm compile probes")
    ap.add_argument("--no-scaling", action="store_true", help="skip the 1-thread runs of the 80k 2D row")
    ap.add_argument("--repeat", type=int, default=5,
                    help="1-thread / all-thread pairs of the 80k 2D row for the scaling figures (default 3)")
    ap.add_argument("--json", type=Path, help="also write the results here")
    ap.add_argument("--sod", action="store_true",
                    help="only the small-run figures: a warm Sod run and its per-step costs, --repeat times")
    ap.add_argument("--run-loop", action="store_true",
                    help="only the 77k 2D row through the run loop against the bare stepper, --repeat times")
    args = ap.parse_args()
    if args.sod:
        small_runs(args.repeat)
        return
    if args.run_loop:
        run_loop_rows(args.repeat, args.threads, args.steps)
        return
    t_bench = time.time()
    cores = os.cpu_count() or 1
    rows = []
    todo = []
    for key, label, deck, overrides, sizes in PROBLEMS:
        if key not in args.rows:
            continue
        for target, spacing in sizes[:1] if args.quick else sizes:
            if target > args.max_particles:
                continue
            spec = {"deck": str(deck), "overrides": [*overrides, f"bodies.*.spacing={spacing}"],
                    "threads": args.threads, "warm_steps": 1 if args.quick else 2}
            # The step count needs n; the lattice gives about target particles.
            spec["steps"] = args.steps or steps_for(int(target), args.quick)
            todo.append((key, label, spec))
    # --row-repeat: every row once, then again (the host's load drifts over minutes: each row
    # sees all of it); the best run of a row is kept, the median of its rates beside it.
    runs = {k: [] for k in range(len(todo))}
    for _ in range(max(1, args.row_repeat)):
        for k, (key, label, spec) in enumerate(todo):
            res = spawn(spec)
            runs[k].append(res)
            print(f"  {label:24s} n={res['n']:>7d} {res['n'] * res['steps'] / res['wall']:.3g} particle-steps/s "
                  f"({res['pairs'] / res['steps'] / res['n']:.1f} neighbours)", file=sys.stderr, flush=True)
    for k, (key, label, spec) in enumerate(todo):
        rates = sorted(r["n"] * r["steps"] / r["wall"] for r in runs[k])
        best = max(runs[k], key=lambda r: r["n"] * r["steps"] / r["wall"])
        rows.append((key, label, dict(best, rate_median=rates[len(rates) // 2], repeats=len(rates))))
    # Scaling: the 80k 2D row again on 1 thread and on all, interleaved, `repeat` times (the
    # host's other tenants slow a single run by up to 30%): best, median and worst are reported.
    scaling = None
    if not args.quick and not args.no_scaling and "2d-o1" in args.rows and cores > 1:
        many = next((r for k, _, r in rows if k == "2d-o1" and abs(r["n"] - 77e3) < 10e3), None)
        if many is not None:
            spec = {"deck": str(DECK_2D), "overrides": ["bodies.*.spacing=0.05e-3"], "warm_steps": 2,
                    "steps": args.steps or steps_for(80_000, False)}
            ones, alls = [], [many]
            for k in range(args.repeat):
                ones.append(spawn(dict(spec, threads=1)))
                if k < args.repeat - 1:
                    alls.append(spawn(dict(spec, threads=args.threads)))
            scaling = (ones, alls)
    runner = None
    if not args.quick and "2d-o1" in args.rows and any(k == "2d-o1" and abs(r["n"] - 77e3) < 10e3
                                                        for k, _, r in rows):
        runner = spawn({"probe": "runner", "deck": str(DECK_2D), "overrides": ["bodies.*.spacing=0.05e-3"],
                        "threads": args.threads, "steps": 3 * (args.steps or steps_for(80_000, False))})
    ceiling = None if args.quick or cores < 2 else spawn({"probe": "ceiling", "threads": args.threads})
    jit = None
    if not args.no_jit:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            probe = {"probe": "jit", "threads": args.threads}
            cold = spawn(probe, env)
            warm = spawn(probe, env)
        jit = (cold, warm)

    layer = rows[0][2]["layer"] if rows else "?"
    print(f"\ngsph core benchmark: {cores} cores, threading layer {layer} "
          f"(OMP_WAIT_POLICY {os.environ.get('OMP_WAIT_POLICY', 'PASSIVE')}, GOMP_SPINCOUNT "
          f"{os.environ.get('GOMP_SPINCOUNT', '30000')}: the gsph defaults unless set); "
          f"load average before/after {os.getloadavg()[0]:.2f}")
    head = ["problem", "N", "nbrs", "steps", "ms/step", "p-steps/s", "median", "pair-int/s", "ns/pair",
            *[s[:5] for s in STAGES], "B/part", "thr"]
    lines = [head]
    for _, label, r in rows:
        step = r["wall"] / r["steps"]
        total = r["wall"] + r["output_per_step"] * r["steps"]
        share = [100.0 * r["stages"].get(s, 0.0) / total for s in STAGES[:-1]]
        share.append(100.0 * r["output_per_step"] * r["steps"] / total)
        lines.append([label, str(r["n"]), f"{r['pairs'] / r['steps'] / r['n']:.1f}", str(r["steps"]),
                      f"{1e3 * step:.1f}", fmt_rate(r["n"] / step), fmt_rate(r["rate_median"]),
                      fmt_rate(r["pairs"] / r["wall"]), f"{1e9 * r['wall'] / r['pairs']:.1f}",
                      *[f"{s:.0f}%" for s in share], f"{r['peak_bytes_per_particle']:.0f}", str(r["threads"])])
    widths = [max(len(row[c]) for row in lines) for c in range(len(head))]
    for i, row in enumerate(lines):
        print("  ".join(cell.ljust(w) if c == 0 else cell.rjust(w) for c, (cell, w) in enumerate(zip(row, widths))))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    print("(stages: neighbours, gradients and reconstruction slopes, hydrodynamic rates (Riemann problems and\n"
          " their gather), deviatoric stage, AVSPH predictor-corrector (rates and updates), per-particle\n"
          " updates, ghosts, other = dt and Python; output = one snapshot of every format at the deck's\n"
          " cadence. nbrs = neighbour-list entries per particle; pair-int/s = entries per second, ns/pair its\n"
          " inverse (wall time per entry, all threads); median = median p-steps/s over --row-repeat runs, the\n"
          " row itself the best. B/part = peak bytes per particle.)")
    checks = []
    rate = lambda r: r["n"] * r["steps"] / r["wall"]  # noqa: E731
    median = lambda values: sorted(values)[len(values) // 2]  # noqa: E731
    if ceiling:
        one, many = ceiling["1"], ceiling[max(ceiling, key=int)]
        print(f"\nhardware ceiling, {max(ceiling, key=int)} threads against 1: compute-bound loop "
              f"{one['compute'] / many['compute']:.2f}x, streaming triad {one['triad'] / many['triad']:.2f}x "
              f"({one['triad_gb_s']:.1f} -> {many['triad_gb_s']:.1f} GB/s)")
    rate80 = None
    if scaling:
        ones, alls = scaling
        r1, rn = [rate(r) for r in ones], [rate(r) for r in alls]
        speedup, speedup_median = max(rn) / max(r1), median(rn) / median(r1)
        rate80 = max(rn)
        print(f"scaling, 2D order 1 at {alls[0]['n']} particles ({len(r1)} interleaved runs each; best / median / "
              f"worst): 1 thread {max(r1):.3g} / {median(r1):.3g} / {min(r1):.3g} p-steps/s, {alls[0]['threads']} "
              f"threads {max(rn):.3g} / {median(rn):.3g} / {min(rn):.3g}: {speedup:.2f}x best to best, "
              f"{speedup_median:.2f}x median to median")
        checks.append((f"{alls[0]['threads']} threads >= 1.75x faster than 1", speedup >= 1.75,
                       f"{speedup:.2f}x best (median {speedup_median:.2f}x)"))
    if runner:
        loop, bare = rate(runner), runner["n"] * runner["steps"] / runner["bare_wall"]
        print(f"through the run loop (guard, rollback copy, history, rate bound; nothing written), 2D order 1 at "
              f"{runner['n']}, {runner['steps']} steps: {loop:.3g} p-steps/s, {100 * (loop / bare - 1):+.1f}% against "
              f"the bare stepper taking the same steps ({bare:.3g})")
        checks.append(("the run loop within 5% of the bare stepper", loop >= 0.95 * bare,
                       f"{100 * (loop / bare - 1):+.1f}%"))
    if jit:
        cold, warm = jit
        print(f"JIT, 2D strength deck: cold (empty cache) compile {cold['compile']:.1f} s, first step after "
              f"{cold['to_first_step']:.1f} s; warm (cached) compile {warm['compile']:.2f} s, first step after "
              f"{warm['to_first_step']:.2f} s (import {warm['import']:.2f} s)")
        checks.append(("cold compile < 60 s", cold["compile"] < 60.0, f"{cold['compile']:.1f} s"))
        checks.append(("warm run steps within 3 s", warm["to_first_step"] < 3.0, f"{warm['to_first_step']:.2f} s"))
    o1 = sorted((r["n"], r) for k, _, r in rows if k == "2d-o1")
    near = lambda target: min(o1, key=lambda t: abs(t[0] - target))[1] if o1 else None  # noqa: E731
    if o1 and not args.quick:
        r80 = near(80e3)
        rate_80 = rate80 if rate80 is not None else rate(r80)
        spread = f" best (median {median(rn):.3g})" if scaling else ""
        checks.append((f"2D order 1 at {r80['n']}: >= 1.0e6 p-steps/s", rate_80 >= 1e6, f"{rate_80:.3g}{spread}"))
        checks.append((f"2D order 1 at {r80['n']}: < 2 kB/particle", r80["peak_bytes_per_particle"] < 2048,
                       f"{r80['peak_bytes_per_particle']:.0f} B"))
        small, large = near(20e3), near(320e3)
        if large is not small:
            growth = (large["wall"] / large["steps"] / large["n"]) / (small["wall"] / small["steps"] / small["n"]) - 1
            checks.append((f"time per particle-step {small['n']} -> {large['n']}: < +25%", growth < 0.25,
                           f"{100 * growth:+.0f}%"))
    h2 = {k: sorted((r["n"], r) for kk, _, r in rows if kk == k) for k in ("2d-o1-h2", "2d-o2-h2")}
    if h2["2d-o1-h2"] and not args.quick:
        r1 = min(h2["2d-o1-h2"], key=lambda t: abs(t[0] - 80e3))[1]
        checks.append((f"2D order 1 at {r1['n']}, h = 2 dx: >= 0.8e6 p-steps/s", rate(r1) >= 0.8e6,
                       f"{rate(r1):.3g} best (median {r1['rate_median']:.3g}), {r1['pairs'] / r1['wall']:.3g} "
                       f"pair interactions/s"))
        if h2["2d-o2-h2"]:
            r2 = min(h2["2d-o2-h2"], key=lambda t: abs(t[0] - r1["n"]))[1]
            ratio = rate(r1) / rate(r2)
            checks.append((f"2D order 2 at {r2['n']}, h = 2 dx: within 1.5x of order 1's cost", ratio <= 1.5,
                           f"{ratio:.2f}x best (median {r1['rate_median'] / r2['rate_median']:.2f}x)"))
    three = sorted((r["n"], r) for k, _, r in rows if k == "3d-o1")
    if three and not args.quick:
        r3 = three[-1][1]
        checks.append((f"3D order 1 at {r3['n']}: >= 0.5e6 p-steps/s", rate(r3) >= 0.5e6,
                       f"{rate(r3):.3g} best (median {r3['rate_median']:.3g})"))
        small3 = three[0][1]
        if small3 is not r3:
            growth = (small3["n"] * small3["steps"] / small3["wall"]) / rate(r3) - 1
            checks.append((f"3D time per particle-step {small3['n']} -> {r3['n']}: < +25%", growth < 0.25,
                           f"{100 * growth:+.0f}%"))
    if checks:
        print("\ntargets (issues 7 and 18):")
        for what, ok, value in checks:
            print(f"  [{'ok' if ok else 'MISSED'}] {what}: {value}")
    if not all(r["finite"] for _, _, r in rows):
        print("WARNING: non-finite state in some row")
    print(f"\n(benchmark wall time {time.time() - t_bench:.0f} s)")
    if args.json:
        args.json.write_text(json.dumps({"rows": [{"problem": l, **r} for _, l, r in rows],
                                         "scaling": scaling, "runner": runner, "ceiling": ceiling, "jit": jit},
                                        indent=1))


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        child(sys.argv[2:])
    else:
        main()
