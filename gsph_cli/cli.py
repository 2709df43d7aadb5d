"""The `gsph` command: run, check and document decks; sweep families of them.

Exit codes: 0 success; 2 bad input (deck, options, output folder); 3 the run went
unstable; 4 output could not be written during the run; 130/143 interrupted by
SIGINT/SIGTERM; 1 an internal error (a bug: please report it).
"""

import argparse
import json
import os
import sys
from pathlib import Path

from rich.console import Console
from rich.markup import escape

from gsph_cli import __version__
from gsph_cli.deck import DeckError, load_deck

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_OUTPUT = 4
POST_COMMANDS = ("plot", "view", "init")  # gsph_cli.post.commands

# Files a run writes into its output folder (replaced together by --overwrite), and those
# that mark a folder as holding a run.
RUN_FILE_PATTERNS = ("snap_*.h5", "snap_*.vtu", "series.xdmf", "series.pvd", "deck.toml", "summary.json",
                     "history.csv", "failed_state.h5", "run.log", "observables.csv")
RUN_MARKERS = ("summary.json", "snap_*.h5", "snap_*.vtu")
# `gsph run out/sod/deck.toml` (a run's resolved deck, whose output.dir is the folder it sits
# in) repeats the run into this sub-folder, leaving the run it came from untouched.
RERUN_FOLDER = "rerun"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gsph", description="Godunov SPH for shocks and impact in fluids and solids.")
    ap.add_argument("--version", action="version", version=f"gsph {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    def deck_args(p):
        p.add_argument("deck", type=Path, help="TOML input deck")
        p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override a deck key, e.g. --set scheme.reconstruction=1 or "
                            "--set 'bodies.*.spacing=0.005' (repeatable)")

    run = sub.add_parser("run", help="run a deck")
    deck_args(run)
    run.add_argument("--out", type=Path, help="output folder (default: the deck's output.dir)")
    run.add_argument("--overwrite", action="store_true", help="replace a previous run in the output folder")
    run.add_argument("--restart", type=Path, metavar="SNAPSHOT",
                     help="continue from a snapshot (snap_NNNNN.h5) of an earlier run of this deck; the series "
                          "in the output folder goes on")
    run.add_argument("--threads", type=int, default=None,
                     help=f"worker threads (default: $GSPH_THREADS, else 1 below {SMALL_RUN} particles and all "
                          f"cores above)")
    run.add_argument("--quiet", action="store_true", help="print only errors")
    check = sub.add_parser("check", help="validate a deck and describe the case, without running it")
    deck_args(check)
    keys = sub.add_parser("keys", help="print the reference table of every deck key (Markdown)")
    keys.add_argument("--sweep", action="store_true", help="the keys of a sweep file instead")
    sweep = sub.add_parser("sweep", help="run a family of deck variants; score each against its cost")
    sweep.add_argument("sweep", type=Path, help="TOML sweep file")
    sweep.add_argument("--jobs", type=int, default=None,
                       help="points run at once on this machine, one thread each (default: every core)")
    sweep.add_argument("--dask", metavar="ADDRESS", help="run the points on the Dask distributed cluster at "
                       "ADDRESS (e.g. tcp://host:8786); needs pip install 'gsph[dask]'")
    sweep.add_argument("--target-error", type=float, default=None, metavar="E",
                       help="print the cheapest configuration whose error metric is at most E")
    sweep.add_argument("--list", action="store_true", help="list the points and their overrides; run nothing")
    from gsph_cli.post.commands import add_post_commands
    add_post_commands(sub)
    return ap


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    try:
        if args.command == "keys":
            from gsph_cli.deck.reference import reference_table
            from gsph_cli.sweep.spec import SWEEP
            print(reference_table(SWEEP) if args.sweep else reference_table())
            return EXIT_OK
        if args.command == "sweep":
            return _sweep(args, err)
        if args.command in POST_COMMANDS:
            from gsph_cli.post.commands import run_post_command
            return run_post_command(args, err)
        deck = load_deck(args.deck, args.overrides)
        if args.command == "check":
            return _check(deck)
        return _run(deck, args, err)
    except DeckError as exc:
        err.print(f"[red]error:[/red] {escape(str(exc))}", markup=True, highlight=False)  # [[walls]] is not markup
        return EXIT_BAD_INPUT


def _sweep(args, err: Console) -> int:
    from gsph_cli.sweep import load_sweep
    from gsph_cli.sweep.driver import run_sweep

    if args.jobs is not None and args.jobs < 1:
        err.print(f"error: --jobs must be at least 1, got {args.jobs}")
        return EXIT_BAD_INPUT
    if args.target_error is not None and not args.target_error > 0:
        err.print(f"error: --target-error must be > 0, got {args.target_error}")
        return EXIT_BAD_INPUT
    if args.dask:
        try:
            import distributed  # noqa: F401
        except ImportError:
            err.print("error: --dask needs dask.distributed: pip install 'gsph[dask]'")
            return EXIT_BAD_INPUT
    sweep = load_sweep(args.sweep)
    console = Console(highlight=False, soft_wrap=True)
    if not console.is_terminal:
        console.width = 200  # a log keeps the whole table; a terminal wraps it to fit
    return run_sweep(sweep, args.jobs, args.dask, args.target_error, args.list, console, err)


def _check(deck: dict) -> int:
    from gsph_cli.case import build_case

    case = build_case(deck)
    p = case.initial_particles()
    console = Console(highlight=False, soft_wrap=True)
    console.print(f"deck OK: case {case.name!r}, {case.dimension}D, t_end = {case.t_end:g} s")
    for b, name in enumerate(case.body_names):
        console.print(f"  body {name!r}: {int((p.body == b).sum())} particles")
    from gsph_cli.core.integrate import cfl_time_step, update_pressure

    mt = case.materials
    update_pressure(p.n, p.mat, mt.eos, mt.par, p.rho, p.e, p.p, p.c)
    dt = cfl_time_step(p.n, p.h, p.c, p.v, p.rho, p.mat, mt.shear_modulus, case.scheme.cfl)
    console.print(f"  {p.n} particles; first dt {dt:.3g} s, so about {case.t_end / dt:.0f} steps "
                  f"(more if the flow speeds up); output to {case.output.dir}")
    return EXIT_OK


# Below this many particles a run uses one thread unless told otherwise: the threads'
# (passive) wake-ups at each parallel region cost more than they share (Sod, 800
# particles: 0.97 s on 1 thread, 1.51 s on 2).
SMALL_RUN = 10_000


def _set_threads(requested, err: Console) -> bool:
    """Apply --threads or $GSPH_THREADS; False (reported) if invalid. Neither given: leave the
    choice to _default_threads once the particle count is known."""
    import numba

    if requested is None:
        env = os.environ.get("GSPH_THREADS")
        if not env:
            return True
        try:
            requested = int(env)
        except ValueError:
            err.print(f"error: GSPH_THREADS must be a whole number, got {env!r}")
            return False
    limit = numba.config.NUMBA_NUM_THREADS
    if not 1 <= requested <= limit:
        err.print(f"error: --threads must be between 1 and {limit} on this machine, got {requested}")
        return False
    numba.set_num_threads(requested)
    return True


def _default_threads(args, particles: int) -> int:
    """The thread count of this run: as set, or one for a small run, or every core."""
    import numba

    if args.threads is None and not os.environ.get("GSPH_THREADS"):
        numba.set_num_threads(1 if particles < SMALL_RUN else numba.config.NUMBA_NUM_THREADS)
    return numba.get_num_threads()


def _previous_run(out_dir: Path) -> list[Path]:
    """The files of an earlier run in out_dir (none unless a run marker is there)."""
    if not out_dir.is_dir() or not any(any(out_dir.glob(m)) for m in RUN_MARKERS):
        return []
    return sorted(f for pattern in RUN_FILE_PATTERNS for f in out_dir.glob(pattern))


def _load_restart(path: Path, case, err: Console):
    """The snapshot a run restarts from, checked against the deck; None (reported) if unusable."""
    from gsph_cli.output import OutputError, read_snapshot
    from gsph_cli.runner.simulation import Restart

    try:
        snap = read_snapshot(path)
    except OutputError as exc:
        err.print(f"error: --restart: {exc}")
        return None
    try:
        restart = Restart.from_snapshot(snap, case.dimension)
    except (KeyError, ValueError) as exc:
        err.print(f"error: --restart {path}: not a gsph snapshot with everything a restart needs (missing {exc})")
        return None
    expected = case.initial_particles().n
    if restart.particles.n != expected:
        err.print(f"error: --restart {path}: the snapshot has {restart.particles.n} particles, the deck makes "
                  f"{expected}; restart with the deck that wrote it (its deck.toml)")
        return None
    if restart.time >= case.t_end:
        err.print(f"error: --restart {path}: the snapshot is at t = {restart.time:g} s, not before "
                  f"case.t_end = {case.t_end:g} s (raise t_end with --set case.t_end=...)")
        return None
    return restart


def _run(deck: dict, args, err: Console) -> int:
    from gsph_cli.case import build_case
    from gsph_cli.output import OutputError, check_writable
    from gsph_cli.runner.progress import RunLog, RunProgress, header_lines
    from gsph_cli.runner.simulation import Simulation

    if not _set_threads(args.threads, err):
        return EXIT_BAD_INPUT
    case = build_case(deck)
    out_dir = args.out if args.out is not None else case.output.dir
    if args.out is None and (out_dir / "deck.toml").resolve() == args.deck.resolve():
        out_dir = out_dir / RERUN_FOLDER  # a run's own deck.toml repeats the run beside it
    if (out_dir / "deck.toml").resolve() == args.deck.resolve():
        err.print(f"error: the deck is {args.deck}, where the run would write its resolved deck; "
                  f"choose another output folder with --out or output.dir")
        return EXIT_BAD_INPUT
    restart = None
    if args.restart is not None:
        restart = _load_restart(args.restart, case, err)
        if restart is None:
            return EXIT_BAD_INPUT
        old = []  # the series in out_dir goes on
    else:
        old = _previous_run(out_dir)
        if old and not args.overwrite:
            err.print(f"error: {out_dir} already holds a run ({len(old)} files, e.g. {old[0].name}); "
                      f"pass --overwrite to replace it, --restart to continue it, or choose another folder "
                      f"with --out")
            return EXIT_BAD_INPUT
    try:
        check_writable(out_dir)
    except OutputError as exc:
        err.print(f"error: output folder: {exc}")
        return EXIT_BAD_INPUT
    console = Console(highlight=False, soft_wrap=True)
    log = RunLog(console, err, quiet=args.quiet)
    sim = Simulation(case, out_dir, RunProgress(log, live=console.is_terminal), restart)  # bad bodies fail here
    threads = _default_threads(args, sim.particles.n)
    for f in old:  # only now that the new run can start
        f.unlink()
    log.open(out_dir, append=restart is not None)
    try:
        for line in header_lines(case, args.deck, sim.particles.n, threads, out_dir):
            log.say(line)
        return _finish(sim, args, out_dir, threads, log)
    finally:
        log.close()


def _finish(sim, args, out_dir: Path, threads: int, log) -> int:
    """Step the simulation, then write the summary and tell how it ended."""
    from gsph_cli.output import OutputError
    from gsph_cli.output.atomic import write_text_atomic
    from gsph_cli.runner.progress import LOG_NAME, summary_table

    case = sim.case
    try:
        result = sim.run()
    except OutputError as exc:
        log.error(f"error: writing output failed: {exc}")
        return EXIT_OUTPUT
    files = result.files + [str(out_dir / LOG_NAME), str(out_dir / "summary.json")]
    summary = {
        "gsph_version": __version__,
        "case": case.name,
        "status": result.status,
        "exit_code": result.exit_code,
        "steps": result.steps,
        "rejected_steps": result.rejected_steps,
        "time": result.time,
        "t_end": case.t_end,
        "restarted_from": str(args.restart) if args.restart else None,
        "particles": result.particles,
        "threads": threads,
        "particle_steps_per_second": result.particle_steps_per_second,
        "wall_seconds": result.wall,
        "stage_seconds": result.stages,
        "peak_memory_bytes": peak_memory_bytes(),
        "conservation": result.conservation,
        "energy_budget": result.energy_budget,
        "diagnosis": result.diagnosis,
        "files": files,
    }
    write_text_atomic(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    if result.diagnosis is not None:
        _report_instability(result.diagnosis, log)
    elif result.status == "interrupted":
        last = [f for f in result.files if f.endswith(".h5")]
        log.error(f"interrupted at t = {result.time:.6g} s (step {result.steps}); the state is saved: continue "
                  f"with --restart {last[-1] if last else out_dir}")
    log.table(summary_table(result, out_dir, len(files)))
    return result.exit_code


def peak_memory_bytes() -> int:
    """This process's peak resident memory (interpreter and compiled code included)."""
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)  # bytes on macOS, KiB elsewhere


def _report_instability(d: dict, log) -> None:
    log.error(f"error: the run went unstable at step {d['step']} (t = {d['time']:.6g} s, dt = {d['dt']:.3g} s): "
              f"{d['check']}; {d['particles_failing']} particle(s)")
    for q in d["particles"]:
        log.error(f"  particle {q['particle_id']} ({q['body']}): x = {q['position']}, v = {q['velocity']}, "
                  f"rho = {q['density']:.6g}, P = {q['pressure']:.6g}, e = {q['internal_energy']:.6g}, "
                  f"h = {q['smoothing_length']:.6g}")
    log.error(f"the last good state (step {d['last_good']['step']}, t = {d['last_good']['time']:.6g} s) is the "
              f"last snapshot; the failed state is in failed_state.h5")


if __name__ == "__main__":
    sys.exit(main())
