"""Numerical shear viscosity from the shear test's centre line (paper section 7.4).

In an inviscid fluid the velocity jump U across y = 0 stays sharp; numerical viscosity nu
spreads it as Stokes' first problem (Rayleigh), u = U/2 (1 + erf(y / (2 sqrt(nu t)))).
A particle that started on the vertical centre line at height y has by time t moved
X(y) = U t (1 + G(y / (2 sqrt(nu t)))) / 2, G(eta) = sgn(eta) (1 - 4 i2erfc(|eta|)),
the time integral of that profile. The strip's surfaces y = +-L carry no shear stress
(free surfaces or slip walls), which mirror images of the jump enforce.

Two measures of the final profile: the displacement thickness (model-free) and the nu
whose Rayleigh profile fits it best (least squares in X).
"""

import math

import numpy as np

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
