#!/usr/bin/env python3
"""Sod's shock tube at 200/400/800 particles x GSPH order 1/2 (and AVSPH): errors and cost.

Prints one row per run: L1 errors of density, velocity and pressure in -0.4 < x < 0.4 at
t = 0.2 against the exact solution (the integral norm, each particle's error weighted by its
volume m / rho: analysis.errors), the steps taken, the stepping wall
time (JIT compile excluded) and the throughput in particle-steps per second (all particles,
buffers included). A count is the particles of the run, in -1 < x < 1: twice the paper's,
which counts those in -0.5 < x < 0.5 (shown in brackets).

    python tools/bench_sod.py [--particles 200 400 800] [--avsph] [--set KEY=VALUE] [--threads N]
"""

import argparse
from pathlib import Path

from rich.console import Console
from rich.table import Table

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.runner.simulation import Simulation

DECK = Path(__file__).resolve().parent.parent / "decks" / "sod.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, nargs="+", default=[200, 400, 800],
                    help="particles of the run, in -1 < x < 1 (twice the paper's count)")
    ap.add_argument("--orders", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--avsph", action="store_true", help="also the AVSPH baseline, (alpha, beta) = (1, 1)")
    ap.add_argument("--set", dest="overrides", action="append", default=[], help="extra deck override")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    if args.threads:
        import numba
        numba.set_num_threads(args.threads)
    table = Table(title=f"Sod shock tube, t = 0.2 ({' '.join(args.overrides) or 'decks/sod.toml'})")
    for col in ("particles (paper)", "scheme", "L1(rho)", "L1(u)", "L1(P)", "steps", "stepping [s]", "particle-steps/s"):
        table.add_column(col, justify="right")
    variants = [(f"GSPH o{order}", [f"scheme.reconstruction={order}"]) for order in args.orders]
    if args.avsph:
        variants.append(("AVSPH (1,1)", ["scheme.kind=avsph"]))
    for n in args.particles:
        for label, variant in variants:
            deck = load_deck(DECK, [f"bodies.*.spacing={2.0 / n}", *variant, *args.overrides])
            sim = Simulation(build_case(deck), None)
            result = sim.run()
            p = sim.particles
            err = riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, result.time,
                             (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, m=p.m)
            table.add_row(f"{p.n} ({p.n // 2})", label, f"{err['rho']:.5f}", f"{err['u']:.5f}", f"{err['p']:.5f}",
                          str(result.steps), f"{result.wall['stepping']:.3f}",
                          f"{result.particle_steps_per_second:.3g}")
    Console(width=140).print(table)


if __name__ == "__main__":
    main()
