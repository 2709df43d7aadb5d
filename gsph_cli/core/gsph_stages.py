"""The GSPH hydrodynamic stages as one jitted call each (GodunovStepper.step calls them).

Orchestration only: each driver calls the stage's kernels (core.density, core.hydro,
core.integrate) and the ghost refreshes between them (ghosts.GhostRows) in the order the
stepper called them one by one, so the arithmetic is the same. What it saves is the calls
from Python: Numba's dispatcher types and unboxes every argument of every call (the State
alone, 15 arrays, costs about 3 us a call, against 0.3 us for a plain array), and a small
run's step is mostly such calls (decks/sod.toml, 800 particles: 37 jitted calls a step).
Inside a driver the groups are passed on as they are, with no typing at all; a parallel
kernel called from a driver still runs its own parallel region.
"""

from numba import njit

from gsph_cli.core.density import summation_density, volume_smoothing_length
from gsph_cli.core.deviatoric import areas, volumes
from gsph_cli.core.ghosts import refresh_gradient, refresh_scalar, refresh_vector
from gsph_cli.core.hydro import godunov_rates, pair_riemann, sph_gradients
from gsph_cli.core.integrate import end_of_step_update, hydrodynamic_update, update_pressure


@njit(cache=True)
def density_stage(n, st, mt, pairs, summed, kernel, rz, g):
    """The summed materials' rho (eq D1), then every particle's P and c from its EOS, and the
    ghost rows of all three."""
    summation_density(n, st, pairs, summed, kernel, rz)
    update_pressure(n, st, mt)
    refresh_scalar(g, st.rho)
    refresh_scalar(g, st.p)
    refresh_scalar(g, st.c)


@njit(cache=True)
def gradient_stage(n, rows, st, pairs, rz, gradients, corrected, minv, grads, g):
    """V_j of the sums (in rz the planar areas and the radii) on every row in use, then with
    `gradients` the SPH gradients of eq (21) and their ghost rows."""
    if rz:
        areas(rows, st.m, st.rho, st.x, st.h, st.radius, st.vol)
    else:
        volumes(rows, st.m, st.rho, st.vol)
    if gradients:
        sph_gradients(n, st, pairs, corrected, minv, grads)
        refresh_vector(g, grads.rho)
        refresh_vector(g, grads.p)
        refresh_gradient(g, grads.v)


@njit(cache=True)
def hydrodynamic_stage(n, st, mt, pairs, sc, dt, grads, half, star, rates):
    """The pairs' Riemann problems, the rates of eq (20), then the update of eq (28)."""
    pair_riemann(n, st, mt, pairs, sc, dt, grads, half, star)
    godunov_rates(n, st, pairs, star, sc.axisymmetric, rates)
    hydrodynamic_update(n, dt, st, rates, sc.conservative_energy, sc.axisymmetric)


@njit(cache=True)
def end_stage(n, dt, st, rates, h_max, mt, summation, summed, eta, rz):
    """Positions, h and the EOS (eqs 35, 36), then with `summation` the summed materials' h
    from their volume (eq D2)."""
    end_of_step_update(n, dt, st, rates, h_max, mt)
    if summation:
        volume_smoothing_length(n, st, summed, eta, h_max, rz)
