#!/usr/bin/env python3
"""The copper Taylor bar (Wilkins & Guinan; decks/taylor_bar_copper_*.toml) against the
published converged FE answer: final length 21.42 mm, impact-face radius 7.12-7.22 mm at 80 us.

The (r, z) convergence study is `gsph sweep decks/sweeps/taylor_bar_copper_rz.toml` (run here
unless it has run); the comparisons are single runs (skipped when their folder already
holds a finished run of the same overrides). Prints one row per run: particles, steps, stepping wall time, length and face radius
with their errors, and the energy budget (fractions of the initial energy: plastic work,
numerical dissipation, hydrodynamic heat, deviatoric work). Lengths and radii follow
gsph_cli.analysis.observables (particle centres plus half a spacing at each surface); the
centre-to-centre values (max - min of z; largest radius within a spacing of the wall) are
printed beside them.

    python tools/copper_taylor.py [--out out/copper_taylor] [--only rz] [--threads 1]

On one thread of the 2-core development machine: the (r, z) GSPH rows take about 30 minutes
(most of it the 0.1 mm point), the AVSPH rows 12 minutes, each 3D row 5-12 minutes.
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from gsph_cli.analysis.observables import bar_length, face_radius
from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.analysis.taylor_bar import centre_extents

DECKS = Path(__file__).resolve().parent.parent / "decks"
LENGTH_FE, FACE_FE = 21.42e-3, (7.12e-3, 7.22e-3)

SWEEP = DECKS / "sweeps" / "taylor_bar_copper_rz.toml"
SWEEP_DIR = Path("out/sweeps/taylor_bar_copper_rz")
# (label, sweep point) for the convergence study; (label, deck, overrides) for the comparisons
STUDY = [
    ("rz o2 hancock 0.4 mm", "gsph-o2-hancock_r0.5"),
    ("rz o2 hancock 0.2 mm (the deck)", "gsph-o2-hancock_r1"),
    ("rz o2 hancock 0.1 mm", "gsph-o2-hancock_r2"),
]
RUNS = [
    ("rz o2 euler (paper) 0.2 mm", "taylor_bar_copper_rz.toml", ["scheme.time_integration=euler"]),
    ("rz o1 euler (paper) 0.2 mm", "taylor_bar_copper_rz.toml",
     ["scheme.reconstruction=1", "scheme.time_integration=euler"]),
    ("rz AVSPH (1, 1) 0.4 mm", "taylor_bar_copper_rz.toml",
     ["scheme.kind=avsph", "scheme.av_alpha=1", "scheme.av_beta=1", "bodies.*.spacing=0.4e-3"]),
    ("rz AVSPH (1, 1) 0.2 mm", "taylor_bar_copper_rz.toml", ["scheme.kind=avsph", "scheme.av_alpha=1",
                                                            "scheme.av_beta=1"]),
    ("rz AVSPH (1, 1) 0.1 mm", "taylor_bar_copper_rz.toml",
     ["scheme.kind=avsph", "scheme.av_alpha=1", "scheme.av_beta=1", "bodies.*.spacing=0.1e-3"]),
    ("3D o1 euler (paper) 0.4 mm", "taylor_bar_copper_3d.toml", []),
    ("3D o2 euler (paper) 0.4 mm", "taylor_bar_copper_3d.toml", ["scheme.reconstruction=2",
                                                                 "scheme.time_integration=euler"]),
    ("3D o2 hancock 0.4 mm", "taylor_bar_copper_3d.toml", ["scheme.reconstruction=2",
                                                           "scheme.time_integration=hancock"]),
    ("3D quarter o2 hancock h = 2 dx 0.4 mm (the deck)", "taylor_bar_copper_3d_quarter_h2.toml", []),
]


def slug(label: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in label).strip("_")


def run(deck: Path, overrides: list, out: Path, threads: int) -> None:
    """gsph run of one configuration, skipped when `out` holds a finished run of it."""
    summary = RunReader(out).summary()
    if summary is not None and summary.get("status") == "completed" \
            and (out / "overrides.json").exists() and json.loads((out / "overrides.json").read_text()) == overrides:
        return
    cmd = [sys.executable, "-m", "gsph_cli.cli", "run", "--quiet", "--threads", str(threads), "--overwrite",
           "--out", str(out), "--set", 'output.formats=["hdf5"]']
    for item in overrides:
        cmd += ["--set", item]
    subprocess.run(cmd + [str(deck)], check=True)
    (out / "overrides.json").write_text(json.dumps(overrides))


def row(label: str, out: Path) -> list:
    run = RunReader(out)
    first, last = run.first(), run.last()
    deck, summary = last["deck"], run.summary()
    length, radius = bar_length(first, last, deck), face_radius(first, last, deck)
    centre_length, centre_radius = centre_extents(last, deck)
    face_err = min(radius / FACE_FE[0] - 1.0, radius / FACE_FE[1] - 1.0, key=abs) \
        if not FACE_FE[0] <= radius <= FACE_FE[1] else 0.0
    budget = summary.get("energy_budget", {}).get("fractions", {})
    return [label, str(summary["particles"]), str(summary["steps"]), f"{summary['wall_seconds']['stepping']:.0f}",
            f"{length * 1e3:.2f} ({100 * (length / LENGTH_FE - 1):+.1f}%)",
            f"{radius * 1e3:.2f} ({100 * face_err:+.1f}%)",
            f"{centre_length * 1e3:.2f} / {centre_radius * 1e3:.2f}",
            " ".join(f"{100 * budget.get(k, float('nan')):.1f}" for k in
                     ("plastic_work", "numerical_dissipation", "hydrodynamic_heat", "deviatoric_work"))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/copper_taylor"))
    ap.add_argument("--only", default="", help="run only the configurations whose label contains this")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    table = Table(title="Copper Taylor bar at 80 us against converged FE (21.42 mm, 7.12-7.22 mm)")
    for col in ("configuration", "particles", "steps", "stepping [s]", "length [mm]", "face radius [mm]",
                "centres: length / radius", "budget %: plastic, numerical, hydro heat, dev. work"):
        table.add_column(col, justify="right")
    if any(args.only in label for label, _ in STUDY):
        subprocess.run([sys.executable, "-m", "gsph_cli.cli", "sweep", str(SWEEP), "--jobs", "1"], check=True)
        for label, point in STUDY:
            if args.only in label:
                table.add_row(*row(label, SWEEP_DIR / point))
    for label, deck, overrides in RUNS:
        if args.only not in label:
            continue
        out = args.out / slug(label)
        run(DECKS / deck, overrides, out, args.threads)
        table.add_row(*row(label, out))
    Console(width=200).print(table)


if __name__ == "__main__":
    main()
