"""The names of the files in a run's output folder: the one place they are spelled, for the
code that writes a run (runner, output series, cli) and the code that reads one
(gsph_cli.analysis.run_reader, the sweeps, the post-processing commands, tools).

    deck.toml                       the resolved deck (``gsph run out/x/deck.toml`` repeats the run)
    snap_00000.h5, snap_00001.h5    one HDF5 file per snapshot (the number counts snapshots)
    snap_00000.vtu, ...             one VTU per snapshot
    series.xdmf, series.pvd         the index files over them (ParaView)
    history.csv                     one row per step (conserved totals, extremes, dt)
    observables.csv                 the monitor's probes and integrals (when the deck has a monitor)
    summary.json                    how the run ended, its cost and conservation
    run.log                         everything the run said, timestamped
    failed_state.h5                 the state that failed a check (an unstable run)
    gsph_run.txt                    the manifest: every file the run wrote
    point.json, point.log           a sweep point's result and terminal output, beside its run
"""

import re

DECK = "deck.toml"
HISTORY = "history.csv"
OBSERVABLES_CSV = "observables.csv"
SUMMARY = "summary.json"
LOG = "run.log"
FAILED_STATE = "failed_state.h5"
MANIFEST = "gsph_run.txt"
XDMF = "series.xdmf"
PVD = "series.pvd"
SWEEP_RESULT = "point.json"
SWEEP_LOG = "point.log"
WRITE_TEST = "gsph-write-test"  # output.check_writable's probe (.gsph-write-test.<pid>.tmp)

SNAPSHOT_GLOB = "snap_*.h5"  # the HDF5 snapshots, which a reader opens
SNAPSHOT_RE = re.compile(r"snap_(\d{5,})\.(h5|vtu)")  # (counter, extension)
_SNAPSHOT_ANY = r"snap_\d{5,}\.(?:h5|vtu)"
# The series' own files (snapshots and index files), and every file a run writes.
SERIES_RE = re.compile("|".join([_SNAPSHOT_ANY, *map(re.escape, (XDMF, PVD))]))
RUN_FILES_RE = re.compile("|".join([_SNAPSHOT_ANY, *map(re.escape, (
    XDMF, PVD, DECK, HISTORY, SUMMARY, FAILED_STATE, OBSERVABLES_CSV, LOG, MANIFEST, WRITE_TEST))]))


def snapshot_stem(index: int) -> str:
    """snap_NNNNN: the name of snapshot `index` without its extension (.h5, .vtu)."""
    return f"snap_{index:05d}"
