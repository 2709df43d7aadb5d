"""The stability suite at coarse resolution: every extreme finishes, or stops cleanly with a
diagnosis, and never leaves a NaN or a negative density behind; the gases' summation density
(the default) follows them where the continuity density cannot (tools/stability_suite.py
runs the same cases at full resolution and prints the figures)."""

import numpy as np
import pytest

from gsph_cli.analysis.stability import (DECKS, NOH_DENSITY, TORO, measure, noh_plateau, riemann_errors, run,
                                         sedov_energy_overrides, sedov_peak, sedov_radius, spacing_overrides)
from gsph_cli.case import build_case
from gsph_cli.deck import load_deck

CASES = ["toro2", "toro3", "toro4", "toro5", "noh", "impact_5kms", "spall"]


def coarse_run(name, order, factor=4.0, *extra):
    deck = DECKS / f"{name}.toml"
    return run(deck, spacing_overrides(deck, factor) + [f"scheme.reconstruction={order}", *extra])


@pytest.mark.parametrize("variant", ["gsph o1", "gsph o2", "avsph"])
@pytest.mark.parametrize("name", CASES)
def test_extreme_finishes_with_positive_state(name, variant):
    extra = ["scheme.kind=avsph"] if variant == "avsph" else []
    p, result = coarse_run(name, 2 if variant == "gsph o2" else 1, 4.0, *extra)
    assert result.status == "completed", result.diagnosis
    assert np.all(np.isfinite(p.rho)) and np.all(p.rho > 0)
    # GSPH conserves energy to round-off; AVSPH's predictor-corrector to O(dt^2).
    assert result.conservation["energy_relative"] < (1e-12 if variant != "avsph" else 2e-2)
    assert measure(name, p, result)


def test_toro_123_converges_and_keeps_its_centre():
    """Toro's test 2 (the near-vacuum 123 problem), second order, summation density: the
    integral L1 of density and pressure fall as the spacing halves (rho measured 0.0122 at 100
    per unit, 0.0070 at 200), no particle near the centre moves the wrong way and no pressure
    goes negative; the continuity density at 200 per unit is more than 2x worse (0.040: its
    centre particles keep a density several times the exact one)."""
    errors = []
    for factor in (4.0, 2.0):
        p, result = coarse_run("toro2", 2, factor)
        errors.append(riemann_errors("toro2", p, result.time))
        assert np.all(p.p >= 0) and errors[-1]["wrong sign"] == 0
    for q in ("rho", "p"):
        assert errors[0][q] > 1.4 * errors[1][q]
    p, result = coarse_run("toro2", 2, 2.0, "scheme.density=continuity")
    assert riemann_errors("toro2", p, result.time)["rho"] > 2.0 * errors[1]["rho"]


@pytest.mark.parametrize("name", ["toro3", "toro4", "toro5"])
def test_blast_waves_no_worse_with_summation(name):
    """Toro 3-5 at 200 per unit, second order: the summation density's integral L1(rho) is no
    worse than the continuity density's (measured 0.026, 0.027, 0.085 against 0.042, 0.048,
    0.37)."""
    err = {}
    for density in ("summation", "continuity"):
        p, result = coarse_run(name, 2, 2.0, f"scheme.density={density}")
        assert result.status == "completed"
        err[density] = riemann_errors(name, p, result.time)["rho"]
    assert err["summation"] <= err["continuity"]


@pytest.mark.parametrize("order", [1, 2])
def test_noh_plateau(order):
    """Noh's implosion at 200 per unit: the post-shock density between a quarter and 0.8 of the
    shock radius is within 5% of the exact 4 (measured within 0.1% at both orders; with the
    continuity density, at 400 per unit, 3.0 at first order, 3.9 at second)."""
    p, result = coarse_run("noh", order, 2.0)
    assert result.status == "completed"
    mean, worst = noh_plateau(p, result.time)
    assert worst < 0.05 and abs(mean / NOH_DENSITY - 1) < 0.05


@pytest.mark.parametrize("order", [1, 2])
def test_sedov_blast_finishes_with_its_radius(order):
    """The 2D point blast (E = 1, spacing 0.02, 2.5k particles): finishes to t = 0.05 at both
    orders with energy conserved to round-off (the continuity density stops: the time step
    collapses at first order, e < 0 at second), the peak of its azimuthal mean density (rings
    of one spacing) less than a smoothing length (1.2 dx) inside the Sedov-Taylor radius,
    where the kernel puts a smoothed shock's peak, and below the strong-shock ratio 6
    (measured 0.2065 and 0.2070 at orders 1 and 2 against 0.2245; the figures at finer
    spacing: tools/stability_suite.py --study sedov)."""
    deck = DECKS / "sedov_2d.toml"
    spacing = spacing_overrides(deck, 2.0)
    p, result = run(deck, spacing + sedov_energy_overrides(deck, spacing) + [f"scheme.reconstruction={order}"])
    assert result.status == "completed", result.diagnosis
    assert result.conservation["energy_relative"] < 1e-12
    r, peak = sedov_peak(p, 0.02)
    assert 0.0 < sedov_radius(1.0, 1.0, 0.05) - r < 1.2 * 0.02
    assert 2.0 < peak < 6.0


def test_sedov_energy_override_gives_the_blast_energy():
    """The hot disc holds E = 1 at any spacing: internal energy times its mass."""
    deck = DECKS / "sedov_2d.toml"
    for factor in (2.0, 1.0):
        spacing = spacing_overrides(deck, factor)
        (override,) = sedov_energy_overrides(deck, spacing)
        e = float(override.split("=")[1])
        p = build_case(load_deck(deck, spacing + [override])).initial_particles()
        hot = p.body == 1
        assert np.isclose(np.sum(p.m[hot] * p.e[hot]), 1.0, rtol=1e-12) and e > 0


def test_toro_states_are_listed():
    assert set(TORO) == {"toro2", "toro3", "toro4", "toro5"}


def test_sedov_peak_is_the_vertex_of_the_ring_profile():
    """A ring of density exp(-((r - 0.2137) / 0.02)^2) on a fine 2D lattice: the parabola's
    vertex finds its radius to a tenth of the 0.01 rings (the highest ring's centre alone is
    off by 0.0037)."""
    from types import SimpleNamespace
    g = np.arange(-0.45, 0.45, 0.0025)
    x = np.array([(a, b) for a in g for b in g])
    rho = 1.0 + np.exp(-((np.hypot(x[:, 0], x[:, 1]) - 0.2137) / 0.02) ** 2)
    r, peak = sedov_peak(SimpleNamespace(x=x, rho=rho), 0.01)
    assert abs(r - 0.2137) < 0.001 and 1.9 < peak < 2.0
