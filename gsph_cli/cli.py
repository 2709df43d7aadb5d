"""The `gsph` command: run, check and document decks; sweep families of them.

Exit codes: 0 success; 2 bad input (deck, options, output folder); 3 the run went
unstable; 4 output could not be written during the run; 130/143 interrupted by
SIGINT/SIGTERM; 1 an internal error (a bug: please report it).
"""

import argparse
import json
import os
import stat
import sys
from pathlib import Path

from rich.console import Console
from rich.text import Text

from gsph_cli import __version__, source_id
from gsph_cli.deck import DeckError, load_deck
from gsph_cli.run_files import DECK, FAILED_STATE, LOG, MANIFEST, SNAPSHOT_RE, SUMMARY
from gsph_cli.runner.signals import Interrupted, SignalGuard

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_OUTPUT = 4
POST_COMMANDS = ("plot", "view", "init")  # gsph_cli.post.commands

# `gsph run out/sod/deck.toml` (a run's resolved deck, whose output.dir is the folder it sits
# in) repeats the run into this sub-folder, leaving the run it came from untouched.
RERUN_FOLDER = "rerun"


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="gsph", description="Godunov SPH for shocks and impact in fluids and solids.")
    ap.add_argument("--version", action="version", version=f"gsph {__version__} (source {source_id()[:12]})")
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
                          "in the snapshot's folder (or --out) goes on")
    run.add_argument("--force-restart", action="store_true",
                     help="restart even though the deck differs from the snapshot's in more than case.t_end and "
                          "output keys (the differences are listed)")
    run.add_argument("--threads", type=int, default=None,
                     help=f"worker threads (default: $GSPH_THREADS, else 1 below {SMALL_RUN} particles and all "
                          f"cores above)")
    run.add_argument("--quiet", action="store_true", help="print only errors")
    check = sub.add_parser("check", help="validate a deck and describe the case, without running it")
    deck_args(check)
    check.add_argument("--threads", type=int, default=None,
                       help="worker threads of the trial that estimates the cost (default: as gsph run chooses)")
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
    # markup=False everywhere: user text (paths, labels, values such as [nan]) is printed as it is.
    err = Console(stderr=True, highlight=False, soft_wrap=True, markup=False)
    guard = SignalGuard().install() if args.command == "run" else None  # until exit, from the start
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
            return _check(deck, args, err)
        code = _run(deck, args, err, guard)
        if argv is None:  # a program whose run is over: everything is written and closed
            _exit_now(code)
        return code
    except DeckError as exc:
        err.print(Text.assemble(("error:", "red"), f" {exc}"))
        return EXIT_BAD_INPUT
    except Interrupted:  # before the run took its folder: nothing written, nothing to save
        err.print("interrupted before the run started; nothing was written")
        return guard.exit_code
    finally:
        if guard is not None and argv is not None:  # a caller gets its handlers back
            guard.restore()
        elif guard is not None:  # a program absorbs signals until it has exited
            guard.ignore_until_exit()


def _exit_now(code: int) -> None:
    """Exit without the interpreter's teardown of Numba, LLVM and NumPy (0.1-0.6 s measured,
    more than the whole of a small run's stepping at times); only the console's buffers are
    still to flush. Signals need no handlers any more: nothing is left to save."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can be told
            pass
    os._exit(code)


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
    console = Console(highlight=False, soft_wrap=True, markup=False)
    if not console.is_terminal:
        console.width = 200  # a log keeps the whole table; a terminal wraps it to fit
    return run_sweep(sweep, args.jobs, args.dask, args.target_error, args.list, console, err)


def _check(deck: dict, args, err: Console) -> int:
    from gsph_cli.case import build_case
    from gsph_cli.runner.estimate import TRIAL_STEPS, estimate_run

    deck_path = args.deck
    if not _set_threads(args.threads, err):
        return EXIT_BAD_INPUT
    case = build_case(deck)
    p = _initial_particles(case, deck_path)
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    dt = stepper.stable_dt()
    if not dt > 0.0:  # also NaN
        err.print(f"error: {deck_path}: the first time step would be {dt:g} s (cfl * h / (c + |v|)): check "
                  f"the bodies' velocity, pressure and spacing and scheme.smoothing_factor")
        return EXIT_BAD_INPUT
    console = Console(highlight=False, soft_wrap=True, markup=False)
    console.print(f"deck OK: case {case.name!r}, {case.dimension}D, t_end = {case.t_end:g} s")
    for line in _describe(case, deck):
        console.print(f"  {line}")
    for b, name in enumerate(case.body_names):
        console.print(f"  body {name!r}: {int((p.body == b).sum())} particles")
    threads = _default_threads(args, p.n)
    est = estimate_run(deck, dt)
    # What the time after the trial was taken from: nothing, the preview, or the trial's last dt.
    coarser = f"preview at {est.preview_coarsening:.2g}x the spacing"
    source = ("" if est.whole_run else
              f" and the trial's last dt for the time left (no {coarser}: {est.no_preview})" if est.no_preview else
              f" and the dt over the run from a {coarser} ({est.trial_steps:.3g} steps at the trial's last dt)")
    console.print(f"  {p.n} particles; first dt {dt:.3g} s; about {est.steps:.3g} steps and {est.seconds:.2g} s "
                  f"on {threads} thread(s) once compiled ({est.stepping_seconds:.2g} s stepping, "
                  f"{est.output_seconds:.2g} s writing {est.snapshots} snapshots; from {TRIAL_STEPS} trial steps "
                  f"through the run loop{source}); output to {case.output.dir}")
    return EXIT_OK


def _describe(case, deck: dict) -> list[str]:
    """What the case models: geometry, method and stages, materials, boundaries."""
    s = deck["scheme"]
    geometry = "axisymmetric (r, z)" if deck["case"]["geometry"] == "rz" else f"{case.dimension}D cartesian"
    if case.method == "avsph":
        method = f"AVSPH (alpha, beta) = {case.av}"
    elif case.method == "tlsph":
        method = (f"TLSPH, hourglass alpha {s['hourglass']:g}, bulk viscosity ({s['q_linear']:g}, "
                  f"{s['q_quadratic']:g}), kick-drift-kick")
    else:
        method = (f"GSPH, {s['riemann']} Riemann solver, reconstruction {s['reconstruction']}, "
                  f"time integration {s['time_integration']}")
    strength = case.materials.any_strength
    stages = "hydrodynamic + deviatoric (strength)" if strength else "hydrodynamic only (no material has strength)"
    if case.method == "tlsph":
        stages = f"a single one, the stress of the deformation gradient (kernel {s['kernel']})"
    elif strength and case.scheme.deviatoric_kernel != case.scheme.kernel:
        stages += f", kernel switch {s['kernel']} -> {s['deviatoric_kernel']}"
    materials = ", ".join(f"{name} ({m['eos']['kind']}" + (f", {m['strength']['kind']})" if "strength" in m else ")")
                          for name, m in deck["materials"].items())
    ghosts = [f"{len(deck['walls'])} wall(s)"] if deck["walls"] else []
    ghosts += [f"periodic axis {per['axis']}" for per in deck["periodic"]]
    if deck["case"]["geometry"] == "rz" and case.method != "tlsph":
        ghosts.append("the axis mirror")
    skin = case.scheme.neighbour_skin
    lists = "made once, in the reference state" if case.method == "tlsph" else \
        f"kept between searches, Verlet skin {skin:g} of the support" if skin > 0 else "a new search every step"
    return [f"geometry {geometry}; {method}", f"stages: {stages}", f"materials: {materials}",
            f"ghost layers: {', '.join(ghosts) or 'none (free surfaces only)'}", f"pair lists: {lists}"]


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


def _initial_particles(case, deck_path: Path):
    """The deck's particles, built before anything is written: a deck whose bodies cannot
    be built (overlaps, an empty lattice) leaves no folder behind."""
    try:
        return case.initial_particles()
    except DeckError as exc:
        raise DeckError(exc.issues, exc.source or str(deck_path)) from None


def _load_restart(path: Path, case, particles: int, force: bool, err: Console):
    """(restart state, run id) of the snapshot a run restarts from, checked against the
    deck; None (reported) if it does not belong."""
    from gsph_cli.runner.restart import RestartError, load_restart

    try:
        regular = stat.S_ISREG(path.stat().st_mode)  # a FIFO would block the HDF5 library
    except OSError as exc:
        err.print(f"error: --restart {path}: {exc.strerror}")
        return None
    if not regular:
        err.print(f"error: --restart {path}: not a snapshot file")
        return None
    try:
        restart, run_id, differs, source = load_restart(path, case, particles, force)
    except RestartError as exc:
        for problem in exc.problems:
            err.print(f"error: --restart {path}: {problem}")
        return None
    for d in differs:  # only with --force-restart
        err.print(f"warning: --restart {path}: the deck differs: {d}")
    if source != source_id():
        wrote = f"other code (source {source[:12]})" if source else "a gsph that did not record its source"
        err.print(f"note: --restart {path}: written by {wrote}; the run goes on with source {source_id()[:12]}")
    return restart, run_id


def _take_folder(out_dir: Path, args, run_id: str | None, err: Console):
    """The output folder, locked and started (or resumed by a restart); None (reported) if
    it cannot take this run."""
    from gsph_cli.output import OutputError
    from gsph_cli.runner.run_folder import FolderError, RunFolder, new_run_id

    folder = RunFolder(out_dir)
    try:
        folder.lock()
        if run_id is not None:
            folder.resume(run_id)
        else:
            folder.start(new_run_id(), args.overwrite)
    except (FolderError, OutputError) as exc:
        folder.release()
        err.print(f"error: {exc}")
        return None
    return folder


def _run(deck: dict, args, err: Console, guard: SignalGuard) -> int:
    from gsph_cli.case import build_case

    if not _set_threads(args.threads, err):
        return EXIT_BAD_INPUT
    case = build_case(deck)
    particles = _initial_particles(case, args.deck)
    restart = run_id = None
    if args.restart is not None and case.method == "tlsph":
        err.print(f'error: --restart {args.restart}: scheme.kind = "tlsph" cannot restart (a snapshot does not '
                  'hold the reference state its neighbours and F are measured from); rerun from t = 0')
        return EXIT_BAD_INPUT
    if args.restart is not None:
        loaded = _load_restart(args.restart, case, particles.n, args.force_restart, err)
        if loaded is None:
            return EXIT_BAD_INPUT
        restart, run_id = loaded
    out_dir = args.out if args.out is not None else args.restart.parent if restart else case.output.dir
    if restart is None and args.out is None and _same_file(out_dir / DECK, args.deck):
        out_dir = out_dir / RERUN_FOLDER  # a run's own deck.toml repeats the run beside it
    if restart is None and _same_file(out_dir / DECK, args.deck):
        err.print(f"error: the deck is {args.deck}, where the run would write its resolved deck; "
                  f"choose another output folder with --out or output.dir")
        return EXIT_BAD_INPUT
    guard.hold()  # from taking the folder on, a signal ends the run with its summary written
    folder = _take_folder(out_dir, args, run_id, err)
    if folder is None:
        return EXIT_BAD_INPUT
    try:
        return _simulate(case, particles, restart, folder, args, err, guard)
    finally:
        folder.release()


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _simulate(case, particles, restart, folder, args, err: Console, guard: SignalGuard) -> int:
    from gsph_cli.output import OutputError
    from gsph_cli.runner.progress import RunLog

    console = Console(highlight=False, soft_wrap=True, markup=False)
    log = RunLog(console, err, quiet=args.quiet)
    try:
        folder.claim(folder.path / LOG)
        log.open(folder.path, append=restart is not None)
    except OutputError as exc:
        err.print(f"error: writing output failed: {exc}")
        return EXIT_OUTPUT
    try:
        return _finish(case, particles, restart, folder, args, guard, log, console)
    finally:
        log.close()


def _finish(case, particles, restart, folder, args, guard: SignalGuard, log, console: Console) -> int:
    """Step the simulation (telling what runs, then how it goes), write the summary and
    tell how it ended; everything said also goes to run.log."""
    from gsph_cli.output import OutputError
    from gsph_cli.output.atomic import write_text_atomic
    from gsph_cli.runner.progress import RunProgress, header_lines, summary_table
    from gsph_cli.runner.simulation import Simulation

    threads = _default_threads(args, particles.n)
    for line in header_lines(case, args.deck, particles.n, threads, folder.path):
        log.say(line)
    progress = RunProgress(log, live=console.is_terminal)
    try:
        with guard.interruptible():  # building the neighbour search can be a cold compile
            sim = Simulation(case, folder.path, progress, restart, run_folder=folder, signals=guard,
                             particles=particles)
    except Interrupted:
        sim = None
    result = sim.run() if sim is not None else None
    summary = _summary(case, args, result, threads, restart, guard, folder.path)
    try:
        folder.claim(folder.path / SUMMARY)
        write_text_atomic(folder.path / SUMMARY, json.dumps(summary, indent=2) + "\n")
    except OutputError as exc:
        log.error(f"error: writing output failed: {exc}")
        return EXIT_OUTPUT
    if result is not None and result.output_error is not None:
        log.error(f"error: writing output failed: {result.output_error}")
    elif result is not None and result.diagnosis is not None:
        _report_instability(result.diagnosis, log)
    elif summary["status"] == "interrupted":
        log.error(f"interrupted at t = {summary['time']:.6g} s (step {summary['steps']}); " + _how_to_go_on(
            result, args, folder.path))
    if result is not None:
        log.table(summary_table(result, folder.path, len(summary["files"])))
    return summary["exit_code"]


def _how_to_go_on(result, args, out_dir: Path) -> str:
    """The --restart that continues an interrupted run: its last HDF5 snapshot."""
    written = [f for f in (result.files if result else []) if (m := SNAPSHOT_RE.fullmatch(Path(f).name)) and m[2] == "h5"]
    snapshot = written[-1] if written else args.restart
    if snapshot is None:
        return f"no HDF5 snapshot was written to restart from (output.formats); the run is in {out_dir}"
    return f"the state is saved: continue with --restart {snapshot}"


def _summary(case, args, result, threads: int, restart, guard: SignalGuard, out_dir: Path) -> dict:
    """summary.json; a run interrupted before its first step has no result but a summary.
    Its files: those the run wrote, then run.log, the manifest and summary.json itself."""
    base = {"gsph_version": __version__, "gsph_source": source_id(), "case": case.name, "t_end": case.t_end,
            "restarted_from": str(args.restart) if args.restart else None, "threads": threads,
            "peak_memory_bytes": peak_memory_bytes()}
    own = [str(out_dir / name) for name in (LOG, MANIFEST, SUMMARY)]
    if result is None:
        return base | {"status": "interrupted", "exit_code": guard.exit_code, "steps": restart.step if restart else 0,
                       "time": restart.time if restart else 0.0, "files": own}
    return base | {
        "status": result.status,
        # a signal during the final write still says the run was interrupted (the state is complete)
        "exit_code": guard.exit_code if result.exit_code == 0 and guard.received else result.exit_code,
        "steps": result.steps,
        "rejected_steps": result.rejected_steps,
        "time": result.time,
        "particles": result.particles,
        "particle_steps_per_second": result.particle_steps_per_second,
        "wall_seconds": result.wall,
        "stage_seconds": result.stages,
        "conservation": result.conservation,
        "energy_budget": result.energy_budget,
        "diagnosis": result.diagnosis,
        "error": result.output_error,
        "files": result.files + own,
    }


def peak_memory_bytes() -> int:
    """This process's peak resident memory (interpreter and compiled code included)."""
    import resource

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)  # bytes on macOS, KiB elsewhere


def _report_instability(d: dict, log) -> None:
    log.error(f"error: the run went unstable at step {d['step']} (t = {d['time']:.6g} s, dt = {d['dt']:.3g} s, "
              f"limited by {d['limited_by']}): {d['check']}; {d['particles_failing']} particle(s)")
    for q in d["particles"]:
        log.error(f"  particle {q['particle_id']} ({q['body']}): x = {q['position']}, v = {q['velocity']}, "
                  f"rho = {q['density']:.6g}, P = {q['pressure']:.6g}, e = {q['internal_energy']:.6g}, "
                  f"h = {q['smoothing_length']:.6g}")
    log.error(f"the last good state (step {d['last_good']['step']}, t = {d['last_good']['time']:.6g} s) is the "
              f"last snapshot; the failed state is in {FAILED_STATE}")


if __name__ == "__main__":
    sys.exit(main())
