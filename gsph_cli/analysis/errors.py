"""Error norms of a run against an exact solution."""

import numpy as np

from gsph_cli.analysis.exact_riemann import sample_riemann


def riemann_l1(x, rho, u, p, t, left, right, gamma, x0=0.0, window=(-0.4, 0.4), m=None) -> dict:
    """L1 errors of density, velocity and pressure against the exact Riemann solution, over
    the particles with window[0] < x < window[1].

    With the masses m: the integral norm, (1 / L) sum_i V_i |q_i - q_exact(x_i)| with V_i =
    m_i / rho_i and L the window's length, the integral of the error over the window per unit
    length: what a finite-volume code's mean over its uniform cells measures, however the
    particles are spaced. Without m: the mean over the particles of |q - q_exact| (the usual
    SPH convention; the same on a uniform lattice, but it weights a compressed region by its
    particle count)."""
    x = np.asarray(x)
    inside = (x > window[0]) & (x < window[1])
    rho_e, u_e, p_e, _ = sample_riemann(x[inside], t, left, right, gamma, x0)
    if m is None:
        weight = np.full(int(inside.sum()), 1.0 / max(int(inside.sum()), 1))
    else:
        weight = np.asarray(m)[inside] / np.asarray(rho)[inside] / (window[1] - window[0])
    return {
        "rho": float(np.sum(weight * np.abs(rho[inside] - rho_e))),
        "u": float(np.sum(weight * np.abs(u[inside] - u_e))),
        "p": float(np.sum(weight * np.abs(p[inside] - p_e))),
        "n": int(inside.sum()),
    }
