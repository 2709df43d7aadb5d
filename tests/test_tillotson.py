"""Tillotson EOS (materials/tillotson.py): hand-computed points on each branch, continuity
across the branch boundaries, the thermodynamic sound speed against the isentrope, the
inverse e(rho, P) and the Hugoniot slope the two-shock solver takes."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from gsph_cli.materials import tillotson
from gsph_cli.materials.sound import SOUND_SPEED2_FLOOR
from gsph_cli.physics.eos import (TILLOTSON, eos_energy_from_pressure, eos_pressure, eos_reference_density,
                                  eos_shock_parameters, eos_sound_speed)
from tests.test_eos import isentropic_c2, row

# aluminium, Tillotson (1962) as tabulated by Melosh (1989): rho0, A, B, E0, E_iv, E_cv, a, b, alpha, beta, s
AL = row(2700.0, 75.2e9, 65e9, 5e6, 3e6, 13.9e6, 0.5, 1.63, 5.0, 5.0, 1.445)
RHO0, A, B, E0, E_IV, E_CV = 2700.0, 75.2e9, 65e9, 5e6, 3e6, 13.9e6


def p(rho, e):
    return eos_pressure(TILLOTSON, AL, rho, e)


def test_compressed_branch_by_hand():
    # rho = 3000: eta = 10/9, mu = 1/9, w = 1 + 1e6 / (5e6 * 100/81) = 1.162;
    # P = (0.5 + 1.63/1.162) * 3000 * 1e6 + 75.2e9/9 + 65e9/81
    #   = 5.708261617900e9 + 8.355555555556e9 + 0.802469135802e9 = 14.866286309258e9
    assert p(3000.0, 1e6) == pytest.approx(14.8662863092582e9, rel=1e-13)
    # at rest: P = 0, and the cold curve A mu + B mu^2 at E = 0
    assert p(RHO0, 0.0) == 0.0
    assert p(3000.0, 0.0) == pytest.approx(75.2e9 / 9 + 65e9 / 81, rel=1e-14)


def test_cold_expanded_branch_by_hand():
    # rho = 2400 < rho0, E = 1e6 <= E_iv: the compressed form; eta = 8/9, mu = -1/9,
    # w = 1 + 1e6 / (5e6 * 64/81) = 1.253125; P = (0.5 + 1.63/1.253125) 2.4e9 - 75.2e9/9 + 65e9/81
    expected = (0.5 + 1.63 / 1.253125) * 2.4e9 - 75.2e9 / 9 + 65e9 / 81
    assert expected == pytest.approx(-3.23129090853114e9, rel=1e-13)
    assert p(2400.0, 1e6) == pytest.approx(expected, rel=1e-13)


def test_hot_expanded_branch_by_hand():
    # rho = 2000, E = 2e7 >= E_cv: eta = 20/27, mu = -7/27, z = 0.35, w = 1 + 2e7 / (5e6 * 400/729) = 8.29;
    # P = 0.5 * 2000 * 2e7 + (1.63 * 2000 * 2e7 / 8.29 + 75.2e9 * (-7/27) * exp(-5 * 0.35)) * exp(-5 * 0.35^2)
    expected = 2e10 + (6.52e10 / 8.29 - 75.2e9 * 7.0 / 27.0 * math.exp(-1.75)) * math.exp(-0.6125)
    assert expected == pytest.approx(22.4264804358212e9, rel=1e-13)
    assert p(2000.0, 2e7) == pytest.approx(expected, rel=1e-13)


def test_blended_branch_by_hand():
    # rho = 2000, E = 8e6: lambda = (8e6 - 3e6)/(13.9e6 - 3e6) = 5/10.9; P = lambda P_e + (1 - lambda) P_c
    w = 1.0 + 8e6 / (5e6 * 400.0 / 729.0)
    pc = (0.5 + 1.63 / w) * 2000.0 * 8e6 - 75.2e9 * 7.0 / 27.0 + 65e9 * 49.0 / 729.0
    pe = 0.5 * 2000.0 * 8e6 + (1.63 * 2000.0 * 8e6 / w - 75.2e9 * 7.0 / 27.0 * math.exp(-1.75)) * math.exp(-0.6125)
    lam = 5.0 / 10.9
    assert lam * pe + (1.0 - lam) * pc == pytest.approx(4.23017225338551e9, rel=1e-13)
    assert p(2000.0, 8e6) == pytest.approx(lam * pe + (1.0 - lam) * pc, rel=1e-13)


@pytest.mark.parametrize("e", [0.0, 1e6, 2.9e6, 3.1e6, 8e6, 13.8e6, 14e6, 3e7])
def test_continuous_across_the_reference_density(e):
    # at rho0 the expanded form equals the compressed one (mu = z = 0): no jump for any E
    pc, _, _, pe, _, _ = tillotson._branches(RHO0, e, *AL[:4], *AL[6:10])
    assert pe == pytest.approx(pc, rel=1e-15, abs=1e-6)
    d = 1e-9 * RHO0
    _, dp_drho, _ = tillotson.tillotson_state(RHO0, e, *AL[:10])
    assert abs(p(RHO0 + d, e) - p(RHO0 - d, e)) <= 4.0 * d * abs(dp_drho) + 1e-6 * A * 1e-9


@pytest.mark.parametrize("rho", [2600.0, 2000.0, 1000.0, 300.0])
@pytest.mark.parametrize("edge", [E_IV, E_CV])
def test_continuous_across_the_energy_boundaries(rho, edge):
    de = 1e-7 * edge
    below, above = p(rho, edge - de), p(rho, edge + de)
    _, _, dp_de = tillotson.tillotson_state(rho, edge + 2 * de, *AL[:10])
    scale = max(abs(dp_de), 0.5 * rho) * 10.0
    assert abs(above - below) <= 2.0 * de * scale
    # and the blend takes the branch values at its ends
    pc, _, _, pe, _, _ = tillotson._branches(rho, edge, *AL[:4], *AL[6:10])
    assert p(rho, edge) == pytest.approx(pc if edge == E_IV else pe, rel=1e-14)


@pytest.mark.parametrize("rho, e", [(3000.0, 1e6), (4000.0, 5e6), (2400.0, 1e6), (2000.0, 2e7), (2000.0, 8e6),
                                    (2200.0, 1.2e7), (1000.0, 3e7), (2650.0, 4e6)])
def test_sound_speed_is_the_isentropic_derivative(rho, e):
    pres = p(rho, e)
    c = eos_sound_speed(TILLOTSON, AL, rho, e, pres)
    c2 = isentropic_c2(TILLOTSON, AL, rho, e)
    assert c2 > SOUND_SPEED2_FLOOR * A / RHO0  # not the floor: the analytic derivative is tested
    assert c * c == pytest.approx(c2, rel=1e-6)


def test_sound_speed_at_rest_and_floor():
    assert eos_sound_speed(TILLOTSON, AL, RHO0, 0.0, 0.0) == pytest.approx(math.sqrt(A / RHO0), rel=1e-15)
    floor = math.sqrt(SOUND_SPEED2_FLOOR * A / RHO0)
    for rho in (0.0, 1e-3, 100.0, 1000.0, 2000.0):
        for e in (-1e6, 0.0, 1e6, 5e6, 1e7, 1e8):
            pres = p(rho, e)
            c = eos_sound_speed(TILLOTSON, AL, rho, e, pres)
            assert math.isfinite(pres) and math.isfinite(c) and c >= floor * (1 - 1e-15)


def test_energy_from_pressure_inverts_pressure_on_every_branch():
    rng = np.random.default_rng(5)
    for _ in range(300):
        rho = RHO0 * rng.uniform(0.3, 2.0)
        e = rng.uniform(0.0, 3e7)
        pres = p(rho, e)
        e_back = eos_energy_from_pressure(TILLOTSON, AL, rho, pres)
        _, _, dp_de = tillotson.tillotson_state(rho, e, *AL[:10])
        assert abs(p(rho, e_back) - pres) <= 1e-13 * (abs(pres) + A)
        if dp_de > 0.1 * rho:  # where P(e) is not flat the energy itself comes back
            assert e_back == pytest.approx(e, rel=1e-9, abs=1e-3)
    assert eos_energy_from_pressure(TILLOTSON, AL, RHO0, 0.0) == 0.0
    assert eos_reference_density(TILLOTSON, AL) == RHO0


def test_two_shock_parameters_and_hugoniot_slope():
    a, big_a = eos_shock_parameters(TILLOTSON, AL, 3000.0, 1e9, 6000.0)
    assert a == pytest.approx(math.sqrt(A / RHO0), rel=1e-15) and big_a == 1.445
    # the Hugoniot from rest: Us = c0 + s0 up + O(up^2), s0 = (1 + K')/4 with the isentropic
    # K' = dK/dP = 1 + 2B/A + (a + b) of the compressed branch (the cold mu^2 term and the
    # thermal term (a + b) rho E of the Hugoniot energy A mu^2 / (2 rho0))
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
    from tillotson_hugoniot import fit, hugoniot
    s0 = (2.0 + 2.0 * B / A + 0.5 + 1.63) / 4.0
    c0 = math.sqrt(A / RHO0)
    for mu in (1e-3, 1e-4):
        _, up, us = hugoniot(AL, RHO0 * (1.0 + mu))
        assert (us - c0) / up == pytest.approx(s0, rel=0.2 * mu)
    # the deck's s = 1.445 is the tool's least-squares slope over up <= 3 km/s
    c0_fit, s_fit, _ = fit(AL, 3000.0)
    assert c0_fit == c0 and round(s_fit, 3) == 1.445


def test_plate_impact_reaches_the_tillotson_hugoniot():
    """Strengthless aluminium plates at +-1550 m/s (1D, second order): the shocked plateau is the
    Rankine-Hugoniot state of the Tillotson EOS itself (P(rho, E) with E = P (1/rho0 - 1/rho)/2, solved
    for up = 1550 m/s: rho 3397.7, P 31.59 GPa, E = up^2/2), not that of the two-shock solver's linear
    fit. Measured: E to 1.4e-4, the lattice density m/dx +0.23%, the continuity density -0.49% (the
    method's continuity-density offset behind shocks, README "First order and density"), and so P
    -2.3% (dP/P = 4.6 drho/rho on this Hugoniot)."""
    from gsph_cli.case import build_case
    from gsph_cli.deck import resolve
    from gsph_cli.deck.validate import parse_toml
    from gsph_cli.runner.simulation import Simulation
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
    from tillotson_hugoniot import hugoniot
    up = 1550.0
    lo, hi = RHO0 * 1.0001, RHO0 * 1.6
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if hugoniot(AL, mid)[1] < up else (lo, mid)
    rho_h = 0.5 * (lo + hi)
    p_h = hugoniot(AL, rho_h)[0]
    # the two-shock solver's law, rho0 (c0 + s up) up = 31.46 GPa, is within the fit's 0.72 % in Us
    assert p_h == pytest.approx(RHO0 * (math.sqrt(A / RHO0) + 1.445 * up) * up, rel=7.2e-3)
    eos = "{ kind = \"tillotson\", A = 75.2e9, B = 65e9, E0 = 5e6, E_iv = 3e6, E_cv = 13.9e6, a = 0.5, " \
          "b = 1.63, alpha = 5.0, beta = 5.0, s = 1.445 }"
    deck = resolve(parse_toml(f"""
[case]
name = "plates"
dimension = 1
t_end = 0.8e-6
[scheme]
reconstruction = 2
[materials.al]
density = 2700.0
eos = {eos}
[[bodies]]
material = "al"
shape = {{ kind = "box", min = [-0.01], max = [0.0] }}
spacing = 5e-5
velocity = [{up}]
[[bodies]]
material = "al"
shape = {{ kind = "box", min = [0.0], max = [0.01] }}
spacing = 5e-5
velocity = [{-up}]
"""))
    sim = Simulation(build_case(deck), None)
    result = sim.run()
    assert result.status == "completed"
    p = sim.particles
    plateau = (p.x[:, 0] > 1.0e-3) & (p.x[:, 0] < 3.5e-3)
    assert np.abs(p.v[plateau, 0]).max() < 0.01 * up  # at rest behind the shock
    assert p.e[plateau].mean() == pytest.approx(0.5 * up * up, rel=1e-3)
    xs = np.sort(p.x[plateau, 0])
    assert p.m[plateau].mean() * (len(xs) - 1) / (xs[-1] - xs[0]) == pytest.approx(rho_h, rel=4e-3)
    assert p.rho[plateau].mean() == pytest.approx(rho_h, rel=8e-3)
    assert p.p[plateau].mean() == pytest.approx(p_h, rel=3e-2)
