"""Where the run loop's time goes beyond the stepper, timed inside the loop itself.

Runs the 77k 2D Taylor bar (decks/taylor_bar_gsph.toml at 0.05 mm) through `gsph run`'s loop
(Simulation, nothing written) for --steps steps under cProfile, after one warm run, and prints
the stepping time and what each of the loop's own parts (the history row, the rollback copy,
the dt vote, the guard's scan) costs a step and as a share of it. Timed alone, called again
and again, those parts read arrays still in cache; inside the loop they follow a step whose
neighbour lists have streamed through the caches, so only this measure says what they cost.

    python tools/profile_run_loop.py [--steps 60] [--spacing 0.05e-3]
"""

import argparse
import cProfile
import pstats
from pathlib import Path

from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.runner.simulation import Simulation

DECK = Path(__file__).resolve().parents[1] / "decks" / "taylor_bar_gsph.toml"
PARTS = {"energy_parts": "history row (energy sums)", "_keep_good": "rollback copy",
         "time_step_votes": "dt vote (CFL and rate bounds)", "scan_particles": "guard's scan"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--spacing", default="0.05e-3")
    args = ap.parse_args()
    overrides = [f"bodies.0.spacing={args.spacing}"]
    case = build_case(load_deck(DECK, overrides))
    probe = case.stepper(case.initial_particles())
    probe.refresh_eos()
    t_end = probe.stable_dt() * args.steps
    deck = load_deck(DECK, [*overrides, f"case.t_end={t_end!r}"])
    Simulation(build_case(deck), None).run()  # JIT and caches warm
    sim = Simulation(build_case(deck), None)
    profile = cProfile.Profile()
    profile.enable()
    result = sim.run()
    profile.disable()
    stepping, steps = result.wall["stepping"], result.steps_taken
    print(f"{result.particles} particles, {steps} steps, stepping {stepping:.3f} s "
          f"({1e3 * stepping / steps:.1f} ms a step)")
    total = 0.0
    for (_, _, name), row in pstats.Stats(profile).stats.items():
        if name in PARTS:
            cumulative = row[3]
            total += cumulative
            print(f"  {PARTS[name]:32s} {1e3 * cumulative / steps:6.2f} ms a step  {100 * cumulative / stepping:5.1f}%")
    print(f"  {'the loop own parts':32s} {1e3 * total / steps:6.2f} ms a step  {100 * total / stepping:5.1f}%")


if __name__ == "__main__":
    main()
