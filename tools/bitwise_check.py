#!/usr/bin/env python3
"""Bitwise regression of the core: run a fixed set of small cases through the run loop and
save, or compare against, the final particle state array by array (exact equality).

For refactors that must not change the arithmetic: save at the old commit, compare at the
new one. Each case is a deck with overrides that keep it small (a few hundred to a few
thousand particles, tens of steps); together they cover GSPH order 1 and 2, the Hancock
half step, rz, strength, the kernel switch, AVSPH, walls (corners) and periodic axes.

    python tools/bitwise_check.py save /tmp/before      # at the old commit
    python tools/bitwise_check.py compare /tmp/before   # at the new one: exit 1 on a difference
    python tools/bitwise_check.py compare /tmp/before --set scheme.neighbour_skin=0   # every case

A difference is printed as the largest one of each array that differs, absolute and relative
to the array's largest magnitude (round-off shows as ~1e-15 .. 1e-10).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DECKS = ROOT / "decks"

# name: (deck, overrides); t_end set from the first CFL step (a fixed number of steps).
CASES = {
    "sod": ("sod.toml", ["bodies.*.spacing=0.01"], 60),
    "taylor_o2": ("taylor_bar_gsph_order2.toml", ["bodies.*.spacing=0.4e-3"], 40),
    "taylor_o1": ("taylor_bar_gsph.toml", ["bodies.*.spacing=0.4e-3"], 40),
    "taylor_mixed": ("taylor_bar_gsph_mixed.toml", ["bodies.*.spacing=0.4e-3"], 40),
    "copper_rz": ("taylor_bar_copper_rz.toml", ["bodies.*.spacing=0.4e-3"], 50),
    "copper_rz_euler": ("taylor_bar_copper_rz.toml", ["bodies.*.spacing=0.4e-3", "scheme.time_integration=euler"],
                        30),
    "copper_quarter": ("taylor_bar_copper_3d_quarter.toml", ["bodies.*.spacing=0.8e-3"], 15),
    "avsph_taylor": ("taylor_bar_avsph_11.toml", ["bodies.*.spacing=0.4e-3"], 40),
    "avsph_shear": ("shear_avsph_11.toml", [], 20),
    "shear_o2": ("shear_gsph_o2.toml", [], 20),
    "impact": ("impact_gsph.toml", ["bodies.*.spacing=0.5e-3"], 30),
    "toro2_summation": ("stability/toro2.toml", ["bodies.*.spacing=0.02"], 40),
    "sedov_summation": ("stability/sedov_2d.toml", ["bodies.*.spacing=0.05"], 20),
    "copper_rz_jc": ("taylor_bar_copper_rz_jc.toml", ["bodies.*.spacing=0.4e-3"], 30),
    "impact_tillotson": ("impact_gsph_tillotson.toml", ["bodies.*.spacing=0.5e-3"], 30),
    "avsph_copper_rz": ("taylor_bar_copper_rz.toml", ["scheme.kind=avsph", "bodies.*.spacing=0.4e-3"], 30),
}


def run_case(name: str, extra: list[str]) -> dict:
    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.runner.simulation import Simulation

    deck_name, overrides, steps = CASES[name]
    overrides = [*overrides, *extra]
    deck = DECKS / deck_name
    case = build_case(load_deck(deck, overrides))
    probe = case.stepper(case.initial_particles())
    probe.refresh_eos()
    t_end = probe.stable_dt() * steps
    case = build_case(load_deck(deck, [*overrides, f"case.t_end={t_end!r}"]))
    sim = Simulation(case, None)
    result = sim.run()
    p = sim.particles
    order = np.argsort(p.pid)
    out = {f: getattr(p, f)[order] for f in p.__dataclass_fields__}
    out["_steps"] = np.array([result.steps])
    out["_time"] = np.array([result.time])
    out["_dt"] = np.array([row[2] for row in sim.history.rows])
    return out


def _difference(a: np.ndarray, b: np.ndarray) -> str:
    if a.shape != b.shape:
        return "shape"
    gap = float(np.max(np.abs(a.astype(float) - b.astype(float))))
    scale = float(np.max(np.abs(a.astype(float))))
    return f"{gap:.3g} ({gap / scale:.2g} rel)" if scale > 0 else f"{gap:.3g}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("save", "compare"))
    ap.add_argument("folder", type=Path)
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--set", dest="extra", action="append", default=[], help="a deck override for every case")
    args = ap.parse_args()
    args.folder.mkdir(parents=True, exist_ok=True)
    failed = 0
    for name in args.cases:
        state = run_case(name, args.extra)
        path = args.folder / f"{name}.npz"
        if args.mode == "save":
            np.savez(path, **state)
            print(f"{name}: saved {state['_steps'][0]} steps, n = {state['rho'].shape[0]}", flush=True)
            continue
        ref = np.load(path)
        diff = [k for k in ref.files if not np.array_equal(ref[k], state[k], equal_nan=True)]
        if diff:
            failed += 1
            worst = {k: _difference(ref[k], state[k]) for k in diff}
            print(f"{name}: DIFFERS in {worst}", flush=True)
        else:
            print(f"{name}: bitwise equal ({state['_steps'][0]} steps, n = {state['rho'].shape[0]})", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
