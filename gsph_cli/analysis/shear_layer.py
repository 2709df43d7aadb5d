"""Numerical shear viscosity from the shear test's centre line (paper section 7.4).

In an inviscid fluid the velocity jump U across y = 0 stays sharp; numerical viscosity nu
spreads it as Stokes' first problem (Rayleigh), u = U/2 (1 + erf(y / (2 sqrt(nu t)))).
A particle that started on the vertical centre line at height y has by time t moved
X(y) = U t (1 + G(y / (2 sqrt(nu t)))) / 2, G(eta) = sgn(eta) (1 - 4 i2erfc(|eta|)),
the time integral of that profile. The strip's surfaces y = +-L carry no shear stress
(free surfaces or slip walls), which mirror images of the jump enforce.

Two measures of the final profile: the displacement thickness (model-free) and the nu
whose Rayleigh profile fits it best (least squares in X), from a run's centre line
(bodies named centre_line*) by shear_viscosity.
"""

import math
from pathlib import Path

import numpy as np

from gsph_cli.analysis.run_reader import RunReader

_erfc = np.vectorize(math.erfc, otypes=[float])


def _i2erfc(z: np.ndarray) -> np.ndarray:
    """Second repeated integral of erfc: 4 t i2erfc(a / sqrt t) = int_0^t erfc(a / sqrt s) ds."""
    return 0.25 * ((1.0 + 2.0 * z * z) * _erfc(z) - 2.0 / math.sqrt(math.pi) * z * np.exp(-z * z))


def _g(eta: np.ndarray) -> np.ndarray:
    """(1 / t) int_0^t erf(a / sqrt s) ds with eta = a / sqrt t."""
    return np.sign(eta) * (1.0 - 4.0 * _i2erfc(np.abs(eta)))


def rayleigh_displacement(y: np.ndarray, u_jump: float, t: float, nu: float, half_width: float = math.inf,
                          images: int = 3) -> np.ndarray:
    """X(y) at time t of material lines that started vertical, lower side at rest, upper at u_jump.

    With a finite half_width L the jump's stress-free images sit at 2kL: the initial profile
    extended evenly about y = +-L is U on (4kL, (4k+2)L), 0 elsewhere."""
    s = 2.0 * math.sqrt(nu * t)
    y = np.asarray(y, dtype=float)
    if math.isinf(half_width):
        return 0.5 * u_jump * t * (1.0 + _g(y / s))
    ell = half_width
    x = np.zeros_like(y)
    for k in range(-images, images + 1):
        x += 0.5 * (_g((y - 4 * k * ell) / s) - _g((y - (4 * k + 2) * ell) / s))
    return u_jump * t * x


def displacement_thickness(y: np.ndarray, x: np.ndarray, u_jump: float, t: float) -> float:
    """delta* = (1 / (U t)) [int_{y<0} X dy + int_{y>0} (U t - X) dy] over evenly spaced y;
    4 sqrt(nu t) / (3 sqrt pi) for the unbounded Rayleigh layer, 0 for a sharp jump."""
    order = np.argsort(y)
    y, x = np.asarray(y)[order], np.asarray(x)[order] / (u_jump * t)
    dy = np.diff(y).mean()
    return float(dy * (x[y < 0].sum() + (1.0 - x[y > 0]).sum()))


def nu_from_thickness(delta: float, t: float) -> float:
    """The nu of an unbounded Rayleigh layer of displacement thickness delta at time t."""
    return (0.75 * math.sqrt(math.pi) * delta) ** 2 / t


def fit_viscosity(y: np.ndarray, x: np.ndarray, u_jump: float, t: float, half_width: float = math.inf,
                  bounds: tuple = (1e-9, 10.0)) -> tuple[float, float]:
    """(nu, rms misfit of X) of the Rayleigh profile nearest the measured X(y): a log-spaced
    scan of nu, then golden-section search in log nu around the best scan point."""
    def misfit(log_nu):
        return float(np.sqrt(np.mean((rayleigh_displacement(y, u_jump, t, math.exp(log_nu), half_width) - x) ** 2)))

    grid = np.linspace(math.log(bounds[0]), math.log(bounds[1]), 61)
    best = int(np.argmin([misfit(g) for g in grid]))
    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        if misfit(a) < misfit(b):
            hi = b
        else:
            lo = a
    log_nu = 0.5 * (lo + hi)
    return math.exp(log_nu), misfit(log_nu)


def centre_line_displacement(snaps: list[dict]) -> tuple[float, np.ndarray, np.ndarray]:
    """(t, y0, X) at the last of a run's snapshots (RunReader.snapshots, in order): the
    unwrapped x displacement X of each centre-line particle (bodies named centre_line*)
    against its initial height y0."""
    deck = snaps[-1]["deck"]
    names = [b["name"] for b in deck["bodies"]]
    period = deck["periodic"][0]["max"] - deck["periodic"][0]["min"]
    first = snaps[0]
    line = np.isin(first["fields"]["body_id"], [k for k, n in enumerate(names) if n.startswith("centre_line")])
    ids = first["fields"]["particle_id"][line]
    x0, y0 = first["positions"][line, 0], first["positions"][line, 1]
    x_prev, shift = x0.copy(), np.zeros_like(x0)
    for snap in snaps[1:]:  # unwrap by continuity: a snapshot interval moves less than half a period
        order = np.argsort(snap["fields"]["particle_id"])
        k = order[np.searchsorted(snap["fields"]["particle_id"], ids, sorter=order)]
        x = snap["positions"][k, 0]
        shift -= period * np.round((x - x_prev) / period)
        x_prev = x
    return snaps[-1]["time"], y0, x_prev + shift - x0


def shear_viscosity(folder: Path) -> dict:
    """Displacement thickness and fitted Rayleigh viscosity of a shear run's centre line: the
    jump U and the strip's stress-free half-width L come from the run's deck. Formatted for
    compare.py's table."""
    snaps = list(RunReader(folder).snapshots())
    t, y0, x = centre_line_displacement(snaps)
    deck = snaps[-1]["deck"]
    vx = [b.get("velocity", [0.0])[0] for b in deck["bodies"]]
    boxes = [b["shape"] for b in deck["bodies"] if b["shape"]["kind"] == "box"]
    half_width = 0.5 * (max(b["max"][1] for b in boxes) - min(b["min"][1] for b in boxes))
    u_jump = max(vx) - min(vx)
    delta = displacement_thickness(y0, x, u_jump, t)
    nu, rms = fit_viscosity(y0, x, u_jump, t, half_width)
    return {"delta* [mm]": f"{delta * 1e3:.3f}", "nu(delta*) [m2/s]": f"{nu_from_thickness(delta, t):.4f}",
            "nu fit [m2/s]": f"{nu:.4f}", "fit rms [mm]": f"{rms * 1e3:.3f}"}
