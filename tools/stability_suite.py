#!/usr/bin/env python3
"""The stability suite: the extremes in decks/stability/, each with every scheme variant.

For each case and variant it prints whether the run finished or stopped (with the check
that fired), the error against the exact solution where one exists, whether positivity
held (density, and pressure in a gas), and the total energy drift.

    python tools/stability_suite.py            # full resolution (a few minutes)
    python tools/stability_suite.py --quick    # 2x coarser
"""

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.materials import is_gas
from gsph_cli.runner.simulation import Simulation

DECKS = Path(__file__).resolve().parent.parent / "decks" / "stability"

# Variants every case runs with.
VARIANTS = {"GSPH o1": ["scheme.reconstruction=1"], "GSPH o2": ["scheme.reconstruction=2"],
            "AVSPH (1,1)": ["scheme.kind=avsph", "scheme.av_alpha=1", "scheme.av_beta=1"]}

TORO = {  # left, right (rho, u, p), interface, from Toro's table 4.1
    "toro2": ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.5),
    "toro3": ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 0.5),
    "toro4": ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 0.5),
    "toro5": ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 0.4),
}


@dataclass
class Outcome:
    case: str
    variant: str
    status: str  # "finished" or "stopped: <check>"
    error: str  # the measure against the exact solution, or "-"
    positive: bool
    energy_drift: float
    steps: int


def run(deck: Path, overrides: list[str]):
    case = build_case(load_deck(deck, overrides))
    sim = Simulation(case, None)
    result = sim.run()
    return sim.particles, result


def measure(name: str, p, result) -> str:
    """The error against the exact solution (or the physical check) of one case."""
    x = p.x[:, 0]
    if name in TORO:
        left, right, x0 = TORO[name]
        e = riemann_l1(x, p.rho, p.v[:, 0], p.p, result.time, left, right, 1.4, x0=x0, window=(0.1, 0.9))
        return f"L1 rho {e['rho']:.3g}, u {e['u']:.3g}, P {e['p']:.3g}"
    if name == "noh":  # shocked: rho 4, P 4/3 inside |x| < t/3; pre-shock rho 1
        inside = np.abs(x) < 0.8 * result.time / 3.0
        return (f"shocked rho {p.rho[inside].mean():.3f} (exact 4), P {p.p[inside].mean():.3f} (4/3), "
                f"rho at x=0 {p.rho[np.argmin(np.abs(x))]:.3f} (wall heating)")
    if name == "sedov_2d":
        r = np.hypot(p.x[:, 0], p.x[:, 1])
        return f"blast radius (densest ring) {r[np.argmax(p.rho)]:.3f} at t = {result.time:g}"
    if name == "impact_5kms":
        up, us = 2500.0, 5328.0 + 1.338 * 2500.0
        plateau = np.abs(x) < 0.25 * (us - up) * result.time
        return f"P {p.p[plateau].mean() / 1e9:.2f} GPa (Hugoniot {2785.0 * us * up / 1e9:.2f})"
    if name == "spall":
        return f"min P {p.p.min() / 1e9:.2f} GPa"
    return "-"


def suite(quick: bool) -> list[Outcome]:
    coarse = 2.0 if quick else 1.0
    outcomes = []
    for deck in sorted(DECKS.glob("*.toml")):
        base = load_deck(deck)
        spacing = [f"bodies.{k}.spacing={b['spacing'] * coarse}" for k, b in enumerate(base["bodies"])]
        for variant, overrides in VARIANTS.items():
            p, result = run(deck, spacing + overrides)
            status = "finished" if result.status == "completed" else f"stopped: {result.diagnosis['check']}"
            gas = np.array([is_gas(base["materials"][m]["eos"]["kind"]) for m in base["materials"]])[p.mat]
            positive = bool(np.all(p.rho > 0) and np.all(p.p[gas] >= 0))
            outcomes.append(Outcome(deck.stem, variant, status, measure(deck.stem, p, result), positive,
                                    result.conservation["energy_relative"], result.steps))
    return outcomes


def main() -> None:
    from rich.console import Console
    from rich.table import Table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2x coarser spacing")
    args = ap.parse_args()
    table = Table(title="stability suite" + (" (quick)" if args.quick else ""))
    for col in ("case", "variant", "status", "against exact", "positive", "energy drift", "steps"):
        table.add_column(col)
    for o in suite(args.quick):
        table.add_row(o.case, o.variant, o.status, o.error, "yes" if o.positive else "NO",
                      f"{o.energy_drift:.1e}", str(o.steps))
    Console(width=200).print(table)


if __name__ == "__main__":
    main()
