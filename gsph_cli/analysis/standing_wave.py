"""A standing elastic wave: the measure of how much energy a scheme's time integration and
spatial discretisation lose in smooth flow.

An iron bar (the 2D Taylor bar's material, strength `elastic`, G = 80 GPa), periodic over
L = 10 mm, v = A sin(2 pi x / L), M4 with h = 1.2 dx. The exact solution keeps its energy:
the kinetic-energy peaks (twice a period) stay at their first value.
"""

import math
import tempfile
from pathlib import Path

import numpy as np

from gsph_cli.case import Case, build_case
from gsph_cli.deck import load_deck

LENGTH = 0.01  # m
RHO0, C0, SHEAR_MODULUS = 7850.0, 3630.0, 80e9
WAVE_SPEED = math.sqrt(C0**2 + 4.0 * SHEAR_MODULUS / (3.0 * RHO0))  # longitudinal, uniaxial strain
PERIOD = LENGTH / WAVE_SPEED


def wave_deck(particles: int, time_integration: str, cfl: float = 0.3, reconstruction: int = 2,
              kind: str = "gsph", amplitude: float = 1.0) -> str:
    """The deck of the wave with `particles` per wavelength."""
    return f"""
[case]
name = "standing_wave"
dimension = 1
t_end = {PERIOD!r}
[scheme]
kind = "{kind}"
riemann = "two_shock"
reconstruction = {reconstruction}
time_integration = "{time_integration}"
kernel = "m4"
cfl = {cfl!r}
rate_limit = 0
[materials.iron]
density = {RHO0!r}
eos = {{ kind = "mie_gruneisen", c0 = {C0!r}, s = 1.8, gamma0 = 1.81 }}
strength = {{ kind = "elastic", shear_modulus = {SHEAR_MODULUS!r} }}
[[bodies]]
material = "iron"
shape = {{ kind = "box", min = [0.0], max = [{LENGTH!r}] }}
spacing = {LENGTH / particles!r}
velocity_field = {{ kind = "sine", amplitude = [{amplitude!r}], axis = 0, wavelength = {LENGTH!r} }}
[[periodic]]
axis = 0
min = 0.0
max = {LENGTH!r}
"""


def wave_case(particles: int, time_integration: str, **options) -> Case:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "wave.toml"
        path.write_text(wave_deck(particles, time_integration, **options))
        return build_case(load_deck(path))


def stepped(case: Case, steps: int, t_end: float):
    """The particles after `steps` equal steps to t_end (no output, no guard)."""
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    dt = t_end / steps
    for _ in range(steps):
        stepper.step(dt)
    return p


def energy_loss_per_period(case: Case, periods: float = 4.0) -> tuple[float, int]:
    """(fractional loss of the kinetic-energy peaks per period, steps): a least-squares fit of
    log(peak) against time, each peak refined by a parabola through its three samples. Steps at
    the deck's CFL."""
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    ke0 = 0.5 * float(np.sum(p.m * np.sum(p.v**2, axis=1)))
    t, times, ke = 0.0, [], []
    while t < periods * PERIOD:
        dt = stepper.stable_dt()
        stepper.step(dt)
        t += dt
        times.append(t / PERIOD)
        ke.append(0.5 * float(np.sum(p.m * np.sum(p.v**2, axis=1))) / ke0)
    ke = np.array(ke)
    peak_t, peak_ke = [], []
    for i in range(1, len(ke) - 1):
        if ke[i - 1] <= ke[i] > ke[i + 1] and ke[i] > 0.5:
            y0, y1, y2 = ke[i - 1:i + 2]
            curvature = y0 - 2.0 * y1 + y2
            shift = 0.5 * (y0 - y2) / curvature if curvature else 0.0
            peak_t.append(times[i])
            peak_ke.append(y1 - 0.25 * (y0 - y2) * shift)
    slope = np.polyfit(peak_t, np.log(peak_ke), 1)[0]
    return -float(slope), len(times)
