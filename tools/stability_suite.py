#!/usr/bin/env python3
"""The stability suite: the extremes in decks/stability/, each with every scheme variant, and
the density studies (gsph_cli.analysis.stability holds the measures).

Without --study it prints, for each case and variant, whether the run finished or stopped
(with the check that fired), the error against the exact solution, whether positivity held
(density, and pressure in a gas), the total energy drift and the steps. The studies set the
summation density of the gases (the default) against the paper's continuity density:

    python tools/stability_suite.py                 # the suite (a few minutes)
    python tools/stability_suite.py --quick         # 2x coarser
    python tools/stability_suite.py --study toro    # Toro 2-5, integral L1, both densities
    python tools/stability_suite.py --study sod     # Sod closed and free-ended, 400 to 3200 per unit
    python tools/stability_suite.py --study sedov   # 2D blast at three resolutions, both orders
    python tools/stability_suite.py --study sedov --fine   # and at 0.0025 (about ten minutes more)
    python tools/stability_suite.py --study noh     # Noh's plateau
    python tools/stability_suite.py --study noh_rz  # cylindrical Noh in rz, 40 to 80 across, every scheme
"""

import argparse
from pathlib import Path

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.analysis.stability import (DECKS, NOH_DENSITY, NOH_RZ_DENSITY, NOH_RZ_SPEED, SEDOV_PEAK, TORO, measure,
                                         noh_plateau, noh_rz_plateau, noh_rz_preshock_error, noh_rz_shock_radius,
                                         positive, riemann_errors, run, sedov_energy_overrides, sedov_peak,
                                         sedov_radius, spacing_overrides)
from gsph_cli.deck import load_deck

SOD = Path(__file__).resolve().parent.parent / "decks" / "sod.toml"
SOD_STATES = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1)

# Variants every case runs with.
VARIANTS = {"GSPH o1": ["scheme.reconstruction=1"], "GSPH o2": ["scheme.reconstruction=2"],
            "AVSPH (1,1)": ["scheme.kind=avsph", "scheme.av_alpha=1", "scheme.av_beta=1"]}
DENSITIES = ("continuity", "summation")


def suite(quick: bool) -> list[tuple]:
    rows = []
    for deck in sorted(DECKS.glob("*.toml")):
        base = load_deck(deck)
        spacing = spacing_overrides(deck, 2.0 if quick else 1.0)
        for variant, overrides in VARIANTS.items():
            extra = sedov_energy_overrides(deck, spacing) if deck.stem == "sedov_2d" else []
            p, result = run(deck, spacing + overrides + extra)
            status = "finished" if result.status == "completed" else f"stopped: {result.diagnosis['check']}"
            dr = load_deck(deck, spacing)["bodies"][0]["spacing"]
            rows.append((deck.stem, variant, status, measure(deck.stem, p, result, dr),
                         "yes" if positive(base, p) else "NO", f"{result.conservation['energy_relative']:.1e}",
                         str(result.steps)))
    return rows


def status_of(result) -> str:
    if result.status == "completed":
        return "finished"
    return f"stopped ({result.diagnosis['check']}, t = {result.time:.3g})"


def toro_study() -> list[tuple]:
    rows = []
    for name in TORO:
        for density in DENSITIES:
            for order in (1, 2):
                p, result = run(DECKS / f"{name}.toml", [f"scheme.density={density}", f"scheme.reconstruction={order}"])
                e = riemann_errors(name, p, result.time)
                rows.append((name, density, str(order), status_of(result), f"{e['rho']:.4f}", f"{e['mean rho']:.4f}",
                             f"{e['u']:.4f}", f"{e['p']:.4g}", str(e["wrong sign"]) if name == "toro2" else "-"))
    return rows


def sod_study() -> list[tuple]:
    """decks/sod.toml (closed by walls) at 400 to 3200 particles per unit, second order, both
    densities; first order at 400 and 3200; the free-ended tube (no walls) at 3200 per unit,
    and the continuity density's free tube at 1600 per unit, first order (where it failed).
    L1 in -0.4 < x < 0.4 at t = 0.2."""
    plan = [(n, "walls", d, 2) for n in (400, 800, 1600, 3200) for d in DENSITIES]
    plan += [(n, "walls", d, 1) for n in (400, 3200) for d in DENSITIES]
    plan += [(3200, "free", "summation", order) for order in (1, 2)] + [(1600, "free", "continuity", 1)]
    rows = []
    for per_unit, ends, density, order in plan:
        overrides = [f"bodies.*.spacing={1.0 / per_unit!r}", f"scheme.reconstruction={order}",
                     f"scheme.density={density}", "output.every=0"] + (["walls=[]"] if ends == "free" else [])
        p, result = run(SOD, overrides)
        done = result.status == "completed"
        e = riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, result.time, *SOD_STATES, 1.4, m=p.m)
        mean = riemann_l1(p.x[:, 0], p.rho, p.v[:, 0], p.p, result.time, *SOD_STATES, 1.4)
        rows.append((str(p.n), str(per_unit), ends, density, str(order), status_of(result),
                     f"{e['rho']:.5f}" if done else "-", f"{mean['rho']:.5f}" if done else "-", str(result.steps)))
    return rows


def sedov_study(fine: bool = False) -> list[tuple]:
    """Spacings 0.02, 0.01 (the deck's), 0.005, both densities and orders; with `fine` also
    0.0025 (160k particles, about ten minutes), summation at second order."""
    deck = DECKS / "sedov_2d.toml"
    plan = [(f, d, o) for f in (2.0, 1.0, 0.5) for d in DENSITIES for o in (1, 2)]
    plan += [(0.25, "summation", 2)] if fine else []
    rows = []
    for factor, density, order in plan:
        spacing = spacing_overrides(deck, factor)
        dr = load_deck(deck, spacing)["bodies"][0]["spacing"]
        overrides = spacing + sedov_energy_overrides(deck, spacing) + [f"scheme.density={density}",
                                                                       f"scheme.reconstruction={order}"]
        p, result = run(deck, overrides)
        r, peak = sedov_peak(p, dr)
        exact = sedov_radius(1.0, 1.0, result.time)
        rows.append((f"{dr:g}", str(p.n), density, str(order), status_of(result), f"{r:.4f}",
                     f"{100 * (r / exact - 1):+.1f}%", f"{peak:.2f}", str(result.steps)))
    return rows


def noh_study() -> list[tuple]:
    rows = []
    for density in DENSITIES:
        for order in (1, 2):
            p, result = run(DECKS / "noh.toml", [f"scheme.density={density}", f"scheme.reconstruction={order}"])
            mean, worst = noh_plateau(p, result.time)
            rows.append((density, str(order), status_of(result), f"{mean:.3f}", f"{100 * worst:.1f}%"))
    return rows


def noh_rz_study() -> list[tuple]:
    deck = DECKS / "noh_rz.toml"
    variants = dict(VARIANTS)  # GSPH with its gas's summation density (the default); and with the continuity
    # density at cfl 0.1, where most of its runs finish
    variants.update({f"{name} continuity cfl 0.1": VARIANTS[name] + ["scheme.density=continuity", "scheme.cfl=0.1"]
                     for name in ("GSPH o1", "GSPH o2")})
    rows = []
    for factor in (2.0, 1.5, 1.0):  # 40, 53, 80 across (the spacing divides the period of z)
        spacing = spacing_overrides(deck, factor)
        dr = load_deck(deck, spacing)["bodies"][0]["spacing"]
        for variant, overrides in variants.items():
            p, result = run(deck, spacing + overrides)
            row = [f"{1.0 / dr:.0f}", variant, status_of(result)]
            if result.status == "completed":
                mean, worst = noh_rz_plateau(p, result.time)
                shock = (noh_rz_shock_radius(p) - NOH_RZ_SPEED * result.time) / dr
                row += [f"{mean:.2f}", f"{100 * worst:.0f}%", f"{shock:+.2f}",
                        f"{100 * noh_rz_preshock_error(p, result.time):.2f}%"]
            rows.append(tuple(row + ["-"] * (7 - len(row))))
    return rows


STUDIES = {
    "toro": ("Toro's tests (400 per unit, L1 over |x| < 0.4)",
             ("test", "density", "order", "status", "L1(rho)", "per-particle mean", "L1(u)", "L1(P)",
              "wrong sign"), toro_study),
    "sod": ("Sod, t = 0.2, L1 over |x| < 0.4",
            ("particles", "per unit (paper)", "ends", "density", "order", "status", "L1(rho)", "per-particle mean",
             "steps"), sod_study),
    "sedov": (f"Sedov 2D, t = 0.05: peak of the azimuthal mean density (exact {SEDOV_PEAK:g}) and its radius "
              f"(Sedov-Taylor {sedov_radius(1.0, 1.0, 0.05):.4f})",
              ("spacing", "particles", "density", "order", "status", "peak radius", "vs exact", "peak rho", "steps"),
              sedov_study),
    "noh": (f"Noh, t = 0.6: plateau 0.25-0.8 of the shock radius (exact {NOH_DENSITY:g})",
            ("density", "order", "status", "mean rho", "worst deviation"), noh_study),
    "noh_rz": (f"Noh cylindrical in rz, t = 0.6: plateau 0.3-0.8 of D t (exact {NOH_RZ_DENSITY:g}), the shock "
               f"(v_r = -1/2) against D t, pre-shock rho against 1 + t/r at 0.25-0.35",
               ("across", "variant", "status", "mean rho", "worst deviation", "shock - D t (spacings)",
                "pre-shock"), noh_rz_study),
}


def main() -> None:
    from rich.console import Console
    from rich.table import Table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2x coarser spacing (the suite)")
    ap.add_argument("--study", choices=tuple(STUDIES), help="a density study instead of the suite")
    ap.add_argument("--fine", action="store_true", help="sedov: also spacing 0.0025 (160k particles)")
    args = ap.parse_args()
    if args.study:
        title, columns, study = STUDIES[args.study]
        rows = study(args.fine) if args.study == "sedov" else study()
    else:
        title = "stability suite" + (" (quick)" if args.quick else "")
        columns = ("case", "variant", "status", "against exact", "positive", "energy drift", "steps")
        rows = suite(args.quick)
    table = Table(title=title)
    for col in columns:
        table.add_column(col)
    for row in rows:
        table.add_row(*row)
    Console(width=200).print(table)


if __name__ == "__main__":
    main()
