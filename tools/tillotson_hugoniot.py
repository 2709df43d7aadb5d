#!/usr/bin/env python3
"""The Hugoniot of a Tillotson EOS from rest (rho0, E = 0, P = 0), and the linear Us = c0 + s up
law the two-shock solver takes for it: c0 = sqrt(A/rho0) (the cold compressed branch's slope
at rho0) and s the least-squares slope with that intercept over 0 < up <= --up-max.

Each Hugoniot state solves P(rho, E) = P with E = P (1/rho0 - 1/rho) / 2 (Rankine-Hugoniot
energy jump) for E at the given rho; then up = sqrt(P (1/rho0 - 1/rho)), Us = up / (1 - rho0/rho).
Defaults: aluminium (Tillotson 1962, as tabulated by Melosh 1989).

    python tools/tillotson_hugoniot.py [--up-max 3000]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from gsph_cli.materials.tillotson import pressure  # noqa: E402

ALUMINIUM = dict(density=2700.0, A=75.2e9, B=65e9, E0=5e6, E_iv=3e6, E_cv=13.9e6, a=0.5, b=1.63, alpha=5.0,
                 beta=5.0)


def hugoniot(par: np.ndarray, rho: float) -> tuple[float, float, float]:
    """(P, up, Us) of the Hugoniot state at density rho > rho0 (bisection on E)."""
    rho0 = par[0]
    dv = 1.0 / rho0 - 1.0 / rho
    lo, hi = 0.0, 1.0e9
    for _ in range(200):  # f(E) = E - P(rho, E) dv / 2 rises with E (dP/dE dv / 2 < 1 here)
        mid = 0.5 * (lo + hi)
        if mid - 0.5 * pressure(par, rho, mid) * dv < 0.0:
            lo = mid
        else:
            hi = mid
    e = 0.5 * (lo + hi)
    p = pressure(par, rho, e)
    up = math.sqrt(p * dv)
    return p, up, up / (1.0 - rho0 / rho)


def fit(par: np.ndarray, up_max: float) -> tuple[float, float, list]:
    c0 = math.sqrt(par[1] / par[0])
    rows = []
    for mu in np.linspace(1e-3, 0.6, 600):
        p, up, us = hugoniot(par, par[0] * (1.0 + mu))
        if up <= up_max:
            rows.append((mu, p, up, us))
    up = np.array([r[2] for r in rows])
    us = np.array([r[3] for r in rows])
    s = float(np.sum(up * (us - c0)) / np.sum(up * up))
    return c0, s, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--up-max", type=float, default=3000.0, help="fit range of the particle velocity [m/s]")
    args = ap.parse_args()
    par = np.zeros(11)
    par[:10] = list(ALUMINIUM.values())
    c0, s, rows = fit(par, args.up_max)
    print(f"aluminium Tillotson: c0 = sqrt(A/rho0) = {c0:.1f} m/s, s = {s:.3f} (fit over up <= {args.up_max:g} m/s)")
    worst = max(abs(r[3] - (c0 + s * r[2])) / r[3] for r in rows)
    print(f"largest |Us - (c0 + s up)| / Us over the fit: {worst:.2%}")
    print("   up [m/s]   Us [m/s]   c0 + s up   P [GPa]")
    for r in rows[:: max(1, len(rows) // 8)]:
        print(f"  {r[2]:9.1f}  {r[3]:9.1f}  {c0 + s * r[2]:10.1f}  {r[1] / 1e9:8.2f}")


if __name__ == "__main__":
    main()
