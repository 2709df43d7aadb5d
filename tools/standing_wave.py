#!/usr/bin/env python3
"""The standing elastic wave (gsph_cli.analysis.standing_wave): kinetic-energy loss per period
for each scheme, resolution and CFL, and the observed order in h at fixed CFL.

    python tools/standing_wave.py [--periods 10]
"""

import argparse
import math
import time

from rich.console import Console
from rich.table import Table

from gsph_cli.analysis.standing_wave import energy_loss_per_period, wave_case

ROWS = [  # (label, scheme options, particles per wavelength, CFLs)
    ("GSPH o2 hancock", dict(time_integration="hancock"), (50, 100, 200, 400), (0.3, 0.1, 0.03)),
    ("GSPH o2 euler (paper)", dict(time_integration="euler"), (50, 100, 200), (0.3, 0.1, 0.03)),
    ("GSPH o1 euler (paper)", dict(time_integration="euler", reconstruction=1), (100,), (0.3, 0.1, 0.03)),
    ("AVSPH (1, 1)", dict(time_integration="euler", kind="avsph"), (100, 200), (0.3,)),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=10.0)
    args = ap.parse_args()
    table = Table(title=f"Standing elastic wave: kinetic-energy loss per period ({args.periods:g} periods)")
    for col in ("scheme", "particles / wavelength", "CFL", "loss / period", "order in h", "steps", "wall [s]"):
        table.add_column(col, justify="right")
    for label, options, resolutions, cfls in ROWS:
        for cfl in cfls:
            previous = None
            for n in resolutions:
                t0 = time.perf_counter()
                loss, steps = energy_loss_per_period(wave_case(n, cfl=cfl, **options), args.periods)
                order = f"{math.log2(previous / loss):.2f}" if previous and previous > 0 < loss else ""
                table.add_row(label, str(n), f"{cfl:g}", f"{100 * loss:+.4f}%", order, str(steps),
                              f"{time.perf_counter() - t0:.1f}")
                previous = loss
    Console().print(table)


if __name__ == "__main__":
    main()
