#!/usr/bin/env python3
"""A ceiling for the pair loops: a bare gather over the stepper's own neighbour lists that
reads what the hydrodynamic stage reads of a pair (v, rho, P, c, V and the material at i and
at j, the entry's neighbour and geometry) and writes the per-particle sums it writes (an
acceleration, de/dt, drho/dt), with trivial arithmetic in between. Its pair entries per second
are what the memory traffic of a pair loop allows on this machine; each stage's rate, from
the stage timers of the same steps on the same problem, is given as a fraction of it.

The hydrodynamic stage walks the lists once (godunov_rates: each entry's Riemann problem,
then the sums); the deviatoric stage three times (stress predictor, acceleration, work and
corrector). The fractions compare a whole stage with ONE bare walk, so 100% means the stage
costs one walk.

    python tools/bench_pair_ceiling.py                       # the 77k 2D Taylor bar, all threads
    python tools/bench_pair_ceiling.py --h-factor 2          # the same at h = 2 dx (about 45 neighbours)
    python tools/bench_pair_ceiling.py --spacing 0.1e-3 --steps 20 --threads 1
"""

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _kernels():
    from numba import njit, prange

    @njit(parallel=True)
    def bare_gather(n, v, rho, p, c, vol, mat, first, count, nbr, geo, acc, de, drho):
        d = v.shape[1]
        for i in prange(n):
            vi0 = v[i, 0]
            ri, pi, ci, wi, mi = rho[i], p[i], c[i], vol[i], mat[i]
            a0 = 0.0
            a1 = 0.0
            s_e = 0.0
            s_r = 0.0
            for e in range(first[i], first[i] + count[i]):
                j = nbr[e]
                dw = geo[e, 0]
                nx = geo[e, 2]
                w = vol[j] * dw
                a0 += w * (p[j] + pi) * nx
                if d > 1:
                    a1 += w * (v[j, 1] - ri) * geo[e, 3]
                s_e += w * (v[j, 0] - vi0) * (c[j] + ci)
                s_r += w * (rho[j] - ri) * (mat[j] - mi + wi)
            acc[i, 0] = a0
            if d > 1:
                acc[i, 1] = a1
            de[i] = s_e
            drho[i] = s_r

    return bare_gather


def measure(deck: Path, spacing: float, steps: int, threads: int, repeat: int, h_factor: float = 0.0) -> dict:
    import numba
    import numpy as np

    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck

    if threads:
        numba.set_num_threads(threads)
    overrides = [f"bodies.*.spacing={spacing}"] + ([f"scheme.smoothing_factor={h_factor}"] if h_factor else [])
    case = build_case(load_deck(deck, overrides))
    stepper = case.stepper(case.initial_particles())
    stepper.refresh_eos()
    for _ in range(2):  # sizes the lists, compiles or loads every stage
        stepper.step(stepper.stable_dt())
    stepper.times.seconds.clear()
    entries = 0
    for _ in range(steps):
        stepper.step(stepper.stable_dt())
        entries += stepper.pair_count
    stages = dict(stepper.times.seconds)

    n, d = stepper.p.n, stepper.p.dimension
    b, s = stepper._buf, stepper.lists.last
    args = (n, b["v"], b["rho"], b["p"], b["c"], b["vol"], b["mat"], s.first[:n], s.count[:n], s.nbr, s.geo)
    acc, de, drho = np.zeros((n, d)), np.zeros(n), np.zeros(n)
    bare_gather = _kernels()
    bare_gather(*args, acc, de, drho)  # compile
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            bare_gather(*args, acc, de, drho)
        best = min(best, time.perf_counter() - t0)
    ceiling = entries / best
    rates = {k: entries / stages[k] for k in ("hydrodynamic", "deviatoric", "neighbours") if stages.get(k)}
    return {"n": n, "steps": steps, "entries_per_step": entries / steps, "threads": numba.get_num_threads(),
            "ceiling": ceiling, "stages": rates, "fractions": {k: r / ceiling for k, r in rates.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--deck", type=Path, default=ROOT / "decks" / "taylor_bar_gsph.toml")
    ap.add_argument("--spacing", type=float, default=0.05e-3, help="particle spacing (default: the 77k 2D bar)")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--threads", type=int, default=0, help="threads (default: all cores)")
    ap.add_argument("--repeat", type=int, default=5, help="timings of the bare gather (the best is kept)")
    ap.add_argument("--h-factor", type=float, default=0.0, help="h / dx (scheme.smoothing_factor; default: the deck's)")
    args = ap.parse_args()
    import gsph_cli  # noqa: F401  (first, as in `gsph run`: its thread settings precede NumPy and Numba)

    r = measure(args.deck, args.spacing, args.steps, args.threads, args.repeat, args.h_factor)
    print(f"pair ceiling, {args.deck.name} at {r['n']} particles, {r['entries_per_step']:.0f} entries a step "
          f"({r['entries_per_step'] / r['n']:.1f} a particle), "
          f"{r['threads']} threads:")
    print(f"  bare gather (one walk, the pair's state read, the sums written): {r['ceiling']:.3g} entries/s")
    for k, rate in r["stages"].items():
        print(f"  {k:13s} {rate:.3g} entries/s = {100 * r['fractions'][k]:.0f}% of one bare walk")


if __name__ == "__main__":
    sys.exit(main())
