"""Running the points of a sweep: each in its own `gsph run` process and folder, one
thread each, in parallel on this machine or on a Dask cluster.

A point is finished when its folder holds point.json with the same resolved deck (a
fingerprint of it: an edit of the base deck runs the point again) and a completed or
unstable run (instability is a result: this configuration fails here). A
point interrupted or killed part-way is run again from the start, so that its cost is
measured in one piece.
"""

import ctypes
import functools
import hashlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.output.atomic import write_text_atomic
from gsph_cli.run_files import SUMMARY
from gsph_cli.run_files import SWEEP_LOG as LOG  # the point process's terminal output (its run writes run.log)
from gsph_cli.run_files import SWEEP_RESULT as RESULT
from gsph_cli.sweep.metrics import score

FINAL = ("completed", "unstable")
RUN_EXIT_CODES = (0, 3, 130, 143)  # gsph run: completed, unstable, interrupted by SIGINT / SIGTERM
_PR_SET_PDEATHSIG = 1  # prctl option, linux/prctl.h


def task_of(sweep, point) -> dict:
    """What a worker needs to run and score a point: plain data, so it pickles to Dask."""
    return {
        "name": point.name,
        "folder": str((sweep.dir / point.name).resolve()),
        "deck": str(sweep.base_deck),
        "overrides": list(point.overrides),
        "resolved_deck": point.deck,
        "deck_fingerprint": hashlib.sha256(json.dumps(point.deck, sort_keys=True).encode()).hexdigest(),
        "metrics": sweep.metrics,
    }


def finished(task: dict) -> dict | None:
    """The stored result of a point already run with this deck, else None."""
    path = Path(task["folder"]) / RESULT
    try:
        row = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return row if row.get("deck_fingerprint") == task["deck_fingerprint"] and row.get("status") in FINAL else None


def command(task: dict) -> list[str]:
    sets = [arg for text in task["overrides"] for arg in ("--set", text)]
    return [sys.executable, "-m", "gsph_cli.cli", "run", task["deck"], *sets, "--out", task["folder"],
            "--threads", "1", "--overwrite"]  # point.log gets its terminal output


def run_point(task: dict) -> dict:
    """Run one point (unless finished), score it, store and return its result row."""
    done = finished(task)
    if done is not None:
        return {**done, "skipped": True}
    if _STOPPING.is_set():  # the sweep was interrupted while this point waited its turn
        return {"name": task["name"], "overrides": task["overrides"], "status": "not started"}
    folder = Path(task["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    for stale in (RESULT, SUMMARY):  # a run that fails to start must not be scored by an old summary
        (folder / stale).unlink(missing_ok=True)
    t0 = time.perf_counter()
    with open(folder / LOG, "w") as log:
        returncode = _run_process(command(task), log)
    if returncode is None:
        return {"name": task["name"], "overrides": task["overrides"], "status": "not started"}
    elapsed = time.perf_counter() - t0
    row = {"name": task["name"], "overrides": task["overrides"], "deck_fingerprint": task["deck_fingerprint"],
           "exit_code": returncode, "process_seconds": elapsed}
    summary = RunReader(folder).summary()
    if summary is None or returncode not in RUN_EXIT_CODES:  # bad input, a crash, or no stepping at all
        return {**row, "status": "failed", "message": _tail(folder / LOG)}
    if "wall_seconds" not in summary:  # interrupted before its first step
        return {**row, "status": summary["status"], "skipped": False}
    wall = summary["wall_seconds"]
    row.update(status=summary["status"], steps=summary["steps"], particles=summary["particles"],
               particle_steps=summary["particles"] * summary["steps"], threads=summary["threads"],
               wall_setup=wall["setup"], wall_jit=wall["jit_compile"], wall_stepping=wall["stepping"],
               wall_output=wall["output"], wall_total=wall["total"],
               cost_seconds=wall["stepping"] + wall["output"],
               peak_memory_mb=summary["peak_memory_bytes"] / 2**20)
    if summary["status"] == "completed":
        try:
            row["metrics"] = score(folder, task["resolved_deck"], task["metrics"])
        except Exception as exc:  # noqa: BLE001  (one point's scoring must not end the sweep)
            return {**row, "status": "failed", "message": f"scoring the run failed: {exc!r}"}
    if summary["status"] in FINAL:
        write_text_atomic(folder / RESULT, json.dumps(row, indent=2) + "\n")
    return {**row, "skipped": False}


# The point processes running in this process, so that a signal to the sweep reaches them:
# each then saves its state and exits (130/143) instead of running on as an orphan. Once
# signalled, no further point starts: the flag is set and checked under the same lock as
# the set of processes, so a point starting at that moment is either signalled or not begun.
_RUNNING: set = set()
_RUNNING_LOCK = threading.Lock()
_STOPPING = threading.Event()


def _run_process(cmd: list[str], log) -> int | None:
    """The point's exit code, or None if the sweep was stopped before it could start."""
    with _RUNNING_LOCK:
        if _STOPPING.is_set():
            return None
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                preexec_fn=functools.partial(_end_with_parent, os.getpid()))
        _RUNNING.add(proc)
    try:
        return proc.wait()
    finally:
        with _RUNNING_LOCK:
            _RUNNING.discard(proc)


def _end_with_parent(parent: int) -> None:
    """In the point's process before exec (Linux): SIGTERM it when the sweep dies, even by
    SIGKILL, which the sweep cannot pass on; the point then saves its state and exits 143."""
    if not sys.platform.startswith("linux"):
        return
    ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the sweep died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


def signal_running(signum: int) -> None:
    with _RUNNING_LOCK:
        _STOPPING.set()
        for proc in _RUNNING:
            proc.send_signal(signum)


def _tail(path: Path, lines: int = 5) -> str:
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def run_local(tasks: list[dict], jobs: int, on_done) -> list[dict]:
    """Run tasks on this machine, jobs at a time (each point one thread); on_done(row) as
    each ends. Tasks should come largest first, so the long ones do not run last."""
    rows = []
    _STOPPING.clear()  # a new sweep in this process
    pool = ThreadPoolExecutor(max_workers=max(1, jobs))
    try:
        for future in as_completed([pool.submit(run_point, t) for t in tasks]):
            rows.append(future.result())
            on_done(rows[-1])
    finally:  # on an interruption: start no more points, let the running ones save and stop
        pool.shutdown(wait=True, cancel_futures=True)
    return rows


class ClusterUnreachable(Exception):
    """--dask names no scheduler that answers."""


def run_dask(tasks: list[dict], address: str, on_done) -> list[dict]:
    """Run tasks on the Dask distributed cluster at address (its workers need gsph
    installed and the sweep's folders on a shared file system)."""
    from distributed import Client, as_completed as dask_completed

    rows = []
    try:
        client = Client(address, set_as_default=False, timeout="10s")
    except (OSError, ValueError) as exc:  # nothing listening, or not an address
        raise ClusterUnreachable(f"cannot reach a Dask scheduler at {address!r}: {exc}") from None
    with client:
        futures = [client.submit(run_point, t, key=f"gsph-point-{t['name']}-{hash(t['folder'])}", pure=False)
                   for t in tasks]
        for future in dask_completed(futures, loop=client.loop):
            rows.append(future.result())
            on_done(rows[-1])
    return rows
