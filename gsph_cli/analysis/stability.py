"""The measures of the extremes in decks/stability/ (tools/stability_suite.py prints them).

Each case is measured against its exact solution: Toro's Riemann problems by the integral L1
norm over -0.4 < x < 0.4 (analysis.errors), Noh's implosion by its post-shock plateau (the
cylindrical one in rz also by its shock radius and pre-shock compression), the 2D point blast
by the radius and height of its azimuthally averaged density peak against the Sedov-Taylor
solution, the solid impact by the Hugoniot pressure.
"""

from pathlib import Path

import numpy as np

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.case import build_case
from gsph_cli.deck import load_deck
from gsph_cli.materials import is_gas
from gsph_cli.runner.simulation import Simulation

DECKS = Path(__file__).resolve().parents[2] / "decks" / "stability"
WINDOW = (-0.4, 0.4)  # where the Riemann problems are measured

TORO = {  # left, right (rho, u, p), from Toro's table 4.1; the decks put the interface at x = 0
    "toro2": ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4)),
    "toro3": ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01)),
    "toro4": ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0)),
    "toro5": ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950)),
}
GAMMA = 1.4

SEDOV_XI0 = 1.004  # Sedov-Taylor constant of the cylindrical blast, gamma = 1.4 (R = xi0 (E t^2 / rho)^(1/4))
SEDOV_PEAK = (GAMMA + 1.0) / (GAMMA - 1.0)  # the strong-shock density ratio, 6
NOH_DENSITY = 4.0  # Noh's post-shock density, gamma = 5/3
NOH_RZ_DENSITY = 16.0  # cylindrical: ((gamma + 1) / (gamma - 1))^2, tests/test_noh_rz.py derives it
NOH_RZ_SPEED = 1.0 / 3.0  # the cylindrical shock's speed D = (gamma - 1) / 2
NOH_RZ_PRESHOCK = (0.25, 0.35)  # radii of the pre-shock check at t = 0.6 (shock 0.2, free surface 0.4)
ALUMINIUM = (2785.0, 5328.0, 1.338)  # rho0, c0, s of decks/stability/impact_5kms.toml


def spacing_overrides(deck: Path, factor: float) -> list[str]:
    """Overrides that multiply every body's spacing by `factor`."""
    base = load_deck(deck)
    return [f"bodies.{k}.spacing={b['spacing'] * factor}" for k, b in enumerate(base["bodies"])]


def run(deck: Path, overrides: list[str]):
    """(particles, result) of a deck run to its end without output."""
    sim = Simulation(build_case(load_deck(deck, overrides)), None)
    result = sim.run()
    return sim.particles, result


def riemann_errors(name: str, p, t: float) -> dict:
    """Integral L1 of rho, u, P over WINDOW (analysis.errors; "mean rho" is the per-particle
    mean beside it), and how many particles move the wrong way: u x < 0 where the exact u
    has the sign of x and is at least a tenth of its largest |u| (Toro 2's centre)."""
    left, right = TORO[name]
    x, u = p.x[:, 0], p.v[:, 0]
    err = riemann_l1(x, p.rho, u, p.p, t, left, right, GAMMA, window=WINDOW, m=p.m)
    err["mean rho"] = riemann_l1(x, p.rho, u, p.p, t, left, right, GAMMA, window=WINDOW)["rho"]
    wrong = 0
    if name == "toro2":
        inside = (x > WINDOW[0]) & (x < WINDOW[1])
        wrong = int(np.sum(inside & (u * x < 0.0) & (np.abs(x) > 0.0)))
    err["wrong sign"] = wrong
    return err


def sedov_radius(energy: float, rho0: float, t: float) -> float:
    """R = xi0 (E t^2 / rho0)^(1/4), the cylindrical Sedov-Taylor blast radius."""
    return SEDOV_XI0 * (energy * t * t / rho0) ** 0.25


def sedov_energy_overrides(deck: Path, overrides: list[str], energy: float = 1.0) -> list[str]:
    """The override that gives the deck's hot disc (body 1) the blast energy `energy` at the
    spacing the overrides set (the disc's particle count changes with it)."""
    p = build_case(load_deck(deck, overrides)).initial_particles()
    hot = p.body == 1
    return [f"bodies.1.internal_energy={energy / float(p.m[hot].sum())!r}"]


def azimuthal_profile(x: np.ndarray, rho: np.ndarray, dr: float, r_max: float):
    """(bin centres, mean density) of the particles in rings of width dr about the origin."""
    r = np.hypot(x[:, 0], x[:, 1])
    edges = np.arange(0.0, r_max + dr, dr)
    k = np.digitize(r, edges) - 1
    keep = (k >= 0) & (k < edges.size - 1)
    total = np.bincount(k[keep], weights=rho[keep], minlength=edges.size - 1)
    count = np.bincount(k[keep], minlength=edges.size - 1)
    mean = np.where(count > 0, total / np.maximum(count, 1), 0.0)
    return 0.5 * (edges[1:] + edges[:-1]), mean


def sedov_peak(p, dr: float, r_max: float = 0.45) -> tuple[float, float]:
    """(radius, density) of the peak of the azimuthally averaged density: the vertex of the
    parabola through the highest ring and its two neighbours (the radius to a fraction of a
    ring), and the highest ring's mean density."""
    r, rho = azimuthal_profile(p.x, p.rho, dr, r_max)
    i = int(np.argmax(rho))
    if 0 < i < rho.size - 1:
        curvature = rho[i - 1] - 2.0 * rho[i] + rho[i + 1]
        shift = 0.5 * (rho[i - 1] - rho[i + 1]) / curvature if curvature < 0.0 else 0.0
        return float(r[i] + shift * dr), float(rho[i])
    return float(r[i]), float(rho[i])


def noh_plateau(p, t: float) -> tuple[float, float]:
    """(mean, largest relative deviation from 4) of the density between a quarter and 0.8 of
    the shock radius t/3: the plateau away from the origin's wall-heating dip."""
    x = np.abs(p.x[:, 0])
    inside = (x > 0.25 * t / 3.0) & (x < 0.8 * t / 3.0)
    rho = p.rho[inside]
    return float(rho.mean()), float(np.max(np.abs(rho / NOH_DENSITY - 1.0)))


def noh_rz_shock_radius(p) -> float:
    """Where v_r crosses -1/2, half the inflow speed: the mean of the outermost radius moving
    slower and the innermost moving faster (the velocity jump, whatever the density's error)."""
    r, fast = p.x[:, 0], p.v[:, 0] < -0.5
    return 0.5 * (float(r[~fast].max()) + float(r[fast].min()))


def noh_rz_preshock_error(p, t: float) -> float:
    """Largest relative deviation from rho = 1 + t / r (the converging cold flow) over
    NOH_RZ_PRESHOCK."""
    r = p.x[:, 0]
    ahead = (r > NOH_RZ_PRESHOCK[0]) & (r < NOH_RZ_PRESHOCK[1])
    return float(np.max(np.abs(p.rho[ahead] / (1.0 + t / r[ahead]) - 1.0)))


def noh_rz_plateau(p, t: float, inner: float = 0.3, outer: float = 0.8) -> tuple[float, float]:
    """(mean, largest relative deviation from 16) of the density between `inner` and `outer` of
    the exact shock radius D t: the plateau away from the axis's wall-heating dip."""
    r = p.x[:, 0]
    inside = (r > inner * NOH_RZ_SPEED * t) & (r < outer * NOH_RZ_SPEED * t)
    rho = p.rho[inside]
    return float(rho.mean()), float(np.max(np.abs(rho / NOH_RZ_DENSITY - 1.0)))


def measure(name: str, p, result, spacing: float = 0.01) -> str:
    """The error against the exact solution (or the physical check) of one case, as text;
    `spacing`, the run's, sets the width of the point blast's rings."""
    x = p.x[:, 0]
    if name in TORO:
        e = riemann_errors(name, p, result.time)
        wrong = f", {e['wrong sign']} moving the wrong way" if name == "toro2" else ""
        return (f"L1 rho {e['rho']:.3g} (per-particle mean {e['mean rho']:.3g}), u {e['u']:.3g}, "
                f"P {e['p']:.3g}{wrong}")
    if name == "noh":
        mean, worst = noh_plateau(p, result.time)
        return (f"plateau rho {mean:.3f} (exact 4, worst {100 * worst:.1f}%), "
                f"rho at x=0 {p.rho[np.argmin(np.abs(x))]:.3f} (wall heating)")
    if name == "noh_rz":
        if result.status != "completed":  # the windows are set for t = 0.6
            return "-"
        mean, worst = noh_rz_plateau(p, result.time)
        shock = noh_rz_shock_radius(p)
        ahead = noh_rz_preshock_error(p, result.time)
        return (f"plateau rho {mean:.2f} (exact 16, worst {100 * worst:.0f}%), shock r {shock:.4f} "
                f"(exact {NOH_RZ_SPEED * result.time:.4f}), pre-shock {100 * ahead:.1f}%")
    if name == "sedov_2d":
        r, peak = sedov_peak(p, spacing)
        return (f"peak rho {peak:.2f} (exact {SEDOV_PEAK:g}) at r {r:.4f} "
                f"(Sedov-Taylor {sedov_radius(1.0, 1.0, result.time):.4f}) at t = {result.time:g}")
    if name == "impact_5kms":
        rho0, c0, s = ALUMINIUM
        up = 2500.0
        us = c0 + s * up
        plateau = np.abs(x) < 0.25 * (us - up) * result.time
        return f"P {p.p[plateau].mean() / 1e9:.2f} GPa (Hugoniot {rho0 * us * up / 1e9:.2f})"
    if name == "spall":
        return f"min P {p.p.min() / 1e9:.2f} GPa"
    return "-"


def positive(deck_data: dict, p) -> bool:
    """Density positive everywhere, and pressure non-negative in the gases."""
    gas = np.array([is_gas(deck_data["materials"][m]["eos"]["kind"]) for m in deck_data["materials"]])[p.mat]
    return bool(np.all(p.rho > 0) and np.all(p.p[gas] >= 0))
