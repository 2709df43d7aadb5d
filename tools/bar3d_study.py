#!/usr/bin/env python3
"""The copper Taylor bar in 3D (the quarter model, decks/taylor_bar_copper_3d_quarter.toml)
against (r, z) (decks/taylor_bar_copper_rz.toml) at equal spacing and equal h / dx, second
order, "hancock", 80 us, and with TLSPH (scheme.kind = "tlsph"); and the published converged
FE (21.42 mm, 7.12-7.22 mm).

Runs each configuration unless its folder holds a finished run of the same overrides, then
prints per run: particles, steps, CPU seconds of the run's process (user + system, one
thread), length and face radius (gsph_cli.analysis.observables), the face's median over
10-degree sectors of their largest radius (a face wide all round has it near the face
radius), the largest azimuthal gap at the rim in spacings (3D; tools/bar3d_diagnosis.py) and
the numerical dissipation (share of the initial energy). The diagnosis over time is
tools/bar3d_diagnosis.py RUN.

    python tools/bar3d_study.py [--out out/bar3d] [--only TEXT]

On the shared 2-core machine: the 0.4 mm quarter runs take 2-6 CPU minutes each, the 0.3 mm
ones 6-15, the rz ones well under a minute (TLSPH's: up to 10 minutes at 0.2 mm, its 3D quarter
at 0.3 mm 17-27 minutes, its full 3D model at 0.4 mm 17; --only tlsph runs its rows, whose label
names alpha where it is not the default 0.1; the TLSPH quarter at 0.3 mm with alpha = 1 is left
out: its time step collapsed, see README).
"""

import argparse
import json
import resource
import subprocess
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bar3d_diagnosis import snapshot_row  # noqa: E402

from gsph_cli.analysis.observables import bar_length, face_radius  # noqa: E402
from gsph_cli.analysis.run_reader import RunReader  # noqa: E402

DECKS = Path(__file__).resolve().parent.parent / "decks"
QUARTER, RZ, FULL = "taylor_bar_copper_3d_quarter.toml", "taylor_bar_copper_rz.toml", "taylor_bar_copper_3d.toml"
O2 = ["scheme.reconstruction=2", "scheme.time_integration=hancock"]
TL = ["scheme.kind=tlsph"]  # total Lagrangian SPH (hourglass 0.1, bulk viscosity 0.06 / 1.5)
LENGTH_FE, FACE_FE = 21.42e-3, (7.12e-3, 7.22e-3)


def _at(spacing: float, factor: float) -> list:
    return [f"bodies.*.spacing={spacing:g}", f"scheme.smoothing_factor={factor:g}"]


RUNS = [  # (label, deck, overrides)
    ("rz 0.4 mm h/dx 1.2", RZ, _at(0.4e-3, 1.2)),
    ("3D 0.4 mm h/dx 1.2", QUARTER, O2 + _at(0.4e-3, 1.2)),
    ("3D 0.4 mm h/dx 1.2 euler", QUARTER, ["scheme.reconstruction=2", "scheme.time_integration=euler"]
     + _at(0.4e-3, 1.2)),
    ("rz 0.4 mm h/dx 1.2 euler", RZ, ["scheme.time_integration=euler"] + _at(0.4e-3, 1.2)),
    ("rz 0.4 mm h/dx 1.5", RZ, _at(0.4e-3, 1.5)),
    ("3D 0.4 mm h/dx 1.5", QUARTER, O2 + _at(0.4e-3, 1.5)),
    ("rz 0.4 mm h/dx 2.0", RZ, _at(0.4e-3, 2.0)),
    ("3D 0.4 mm h/dx 2.0", QUARTER, O2 + _at(0.4e-3, 2.0)),
    ("3D 0.4 mm h/dx 1.2 wendland_c2", QUARTER, O2 + _at(0.4e-3, 1.2)
     + ["scheme.kernel=wendland_c2", "scheme.deviatoric_kernel=wendland_c2"]),
    ("rz 0.3 mm h/dx 1.2", RZ, _at(0.3e-3, 1.2)),
    ("3D 0.3 mm h/dx 1.2", QUARTER, O2 + _at(0.3e-3, 1.2)),
    ("rz 0.3 mm h/dx 2.0", RZ, _at(0.3e-3, 2.0)),
    ("3D 0.3 mm h/dx 2.0", QUARTER, O2 + _at(0.3e-3, 2.0)),
    ("rz 0.4 mm h/dx 1.2 tlsph", RZ, TL + _at(0.4e-3, 1.2)),
    ("3D 0.4 mm h/dx 1.2 tlsph", QUARTER, TL + _at(0.4e-3, 1.2)),
    ("rz 0.3 mm h/dx 1.2 tlsph", RZ, TL + _at(0.3e-3, 1.2)),
    ("3D 0.3 mm h/dx 1.2 tlsph", QUARTER, TL + _at(0.3e-3, 1.2)),
    ("rz 0.2 mm h/dx 1.2 tlsph", RZ, TL + _at(0.2e-3, 1.2)),
    ("rz 0.4 mm h/dx 1.2 tlsph hourglass 0", RZ, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=0"]),
    ("3D 0.4 mm h/dx 1.2 tlsph hourglass 0", QUARTER, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=0"]),
    ("full 3D 0.4 mm h/dx 1.2 tlsph hourglass 0", FULL, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=0"]),
    ("rz 0.3 mm h/dx 1.2 tlsph hourglass 0", RZ, TL + _at(0.3e-3, 1.2) + ["scheme.hourglass=0"]),
    ("3D 0.3 mm h/dx 1.2 tlsph hourglass 0", QUARTER, TL + _at(0.3e-3, 1.2) + ["scheme.hourglass=0"]),
    ("rz 0.2 mm h/dx 1.2 tlsph hourglass 0", RZ, TL + _at(0.2e-3, 1.2) + ["scheme.hourglass=0"]),
    ("rz 0.4 mm h/dx 1.2 tlsph hourglass 1", RZ, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=1"]),
    ("3D 0.4 mm h/dx 1.2 tlsph hourglass 1", QUARTER, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=1"]),
    ("rz 0.3 mm h/dx 1.2 tlsph hourglass 1", RZ, TL + _at(0.3e-3, 1.2) + ["scheme.hourglass=1"]),
    ("rz 0.2 mm h/dx 1.2 tlsph hourglass 1", RZ, TL + _at(0.2e-3, 1.2) + ["scheme.hourglass=1"]),
    ("rz 0.4 mm h/dx 1.2 tlsph hourglass 3", RZ, TL + _at(0.4e-3, 1.2) + ["scheme.hourglass=3"]),
    ("rz 0.4 mm h/dx 1.2 tlsph hourglass 1 no bulk viscosity", RZ, TL + _at(0.4e-3, 1.2)
     + ["scheme.hourglass=1", "scheme.q_linear=0", "scheme.q_quadratic=0"]),
]


def slug(label: str) -> str:
    return "".join(c if c.isalnum() or c == "." else "_" for c in label)


def run(deck: Path, overrides: list, out: Path) -> None:
    """gsph run on one thread, skipped when `out` holds a finished run of the same overrides;
    the process's CPU time goes to out/cpu.json."""
    summary = RunReader(out).summary()
    if summary is not None and summary.get("status") == "completed" \
            and (out / "overrides.json").exists() and json.loads((out / "overrides.json").read_text()) == overrides:
        return
    cmd = [sys.executable, "-m", "gsph_cli.cli", "run", "--quiet", "--threads", "1", "--overwrite", "--out", str(out),
           "--set", "output.every=5e-6"]
    for item in overrides:
        cmd += ["--set", item]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(cmd + [str(deck)], check=True, env={**__import__("os").environ, "NUMBA_NUM_THREADS": "1"})
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    (out / "overrides.json").write_text(json.dumps(overrides))
    (out / "cpu.json").write_text(json.dumps({"cpu_seconds": cpu}))


def _error(radius: float) -> float:
    if FACE_FE[0] <= radius <= FACE_FE[1]:
        return 0.0
    return min(radius / FACE_FE[0] - 1.0, radius / FACE_FE[1] - 1.0, key=abs)


def row(label: str, out: Path) -> list:
    reader = RunReader(out)
    first, last = reader.first(), reader.last()
    deck, summary = last["deck"], reader.summary()
    length, radius = bar_length(first, last, deck), face_radius(first, last, deck)
    diag = snapshot_row(last)
    cpu = json.loads((out / "cpu.json").read_text())["cpu_seconds"] if (out / "cpu.json").exists() else float("nan")
    budget = summary["energy_budget"]["fractions"]
    return [label, str(summary["particles"]), str(summary["steps"]), f"{cpu:.0f}",
            f"{length * 1e3:.2f} ({100 * (length / LENGTH_FE - 1):+.1f}%)",
            f"{radius * 1e3:.2f} ({100 * _error(radius):+.1f}%)", f"{diag.get('sector_med_mm', float('nan')):.2f}",
            f"{diag.get('rim_gap_dx', float('nan')):.1f}", f"{100 * budget['numerical_dissipation']:.1f}%"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/bar3d"))
    ap.add_argument("--only", default="", help="only the configurations whose label contains this")
    ap.add_argument("--no-run", action="store_true", help="print the finished runs only")
    args = ap.parse_args()
    table = Table(title="Copper Taylor bar, o2 hancock, 80 us: 3D quarter against (r, z) and FE "
                        "(21.42 mm, 7.12-7.22 mm)")
    for col in ("configuration", "particles", "steps", "CPU [s]", "length [mm]", "face radius [mm]",
                "sector median [mm]", "rim gap [dx]", "numerical dissipation"):
        table.add_column(col, justify="right")
    for label, deck, overrides in RUNS:
        if args.only not in label:
            continue
        out = args.out / slug(label)
        if not args.no_run:
            run(DECKS / deck, overrides, out)
        elif not RunReader(out).has_run():
            continue
        table.add_row(*row(label, out))
    Console(width=200).print(table)


if __name__ == "__main__":
    main()
