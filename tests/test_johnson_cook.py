"""Johnson-Cook strength (materials/johnson_cook.py): the Newton return against closed forms
on a pure-shear strain path, its reduction to the linear radial return, the rate and thermal
factors, the plastic work, and the dispatch."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gsph_cli.cli import main
from gsph_cli.output import read_snapshot

from gsph_cli.materials import johnson_cook as jc
from gsph_cli.materials.von_mises import return_with_work
from gsph_cli.physics.plasticity import JOHNSON_COOK, plastic_return
from gsph_cli.physics.strength import von_mises_stress

G = 45e9  # copper-like shear modulus
RHO = 8930.0


def row(a=90e6, b=292e6, n=0.31, c=0.025, m=1.09, t_melt=1356.0, t_room=293.0, cp=383.0, rate0=1.0, chi=0.9):
    """OFHC copper (Johnson & Cook 1983) by default."""
    return np.array([a, b, n, c, m, t_melt, t_room, cp, rate0, chi])


def shear(gamma):
    """Deviator of the engineering shear strain gamma in the x-y plane at shear modulus G: tau_xy = G gamma;
    its equivalent value is sqrt(3) G gamma."""
    t = np.zeros((3, 3))
    t[0, 1] = t[1, 0] = G * gamma
    return t


def bisect(f, lo, hi):
    """A root of f, f(lo) > 0 > f(hi), to the last bit."""
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if f(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def hardening(par, eps):
    return par[0] + par[1] * eps ** par[2]


def test_linear_hardening_is_the_radial_return():
    """n = 1, C = 0, no heating: Y = A + B eps_p, the von Mises return with Y0 = A, H = B."""
    par = row(a=400e6, b=100e6, n=1.0, c=0.0, chi=0.0)
    for eps_p in (0.0, 0.05, 0.7):
        for gamma in (0.011, 0.02, 0.3):
            t_jc, t_vm = shear(gamma), shear(gamma)
            d_jc, w_jc = jc.return_map(par, G, t_jc, eps_p, 1e4, RHO, 1e-8)
            d_vm, w_vm = return_with_work(t_vm, 400e6 + 100e6 * eps_p, G, 100e6, RHO)
            assert d_vm > 0.0
            assert d_jc == pytest.approx(d_vm, rel=1e-14)
            assert w_jc == pytest.approx(w_vm, rel=1e-13)
            np.testing.assert_allclose(t_jc, t_vm, rtol=1e-14, atol=1e-14 * G * gamma)


def test_elastic_below_yield_untouched():
    par = row()
    t = shear(90e6 / math.sqrt(3.0) / G * 0.999)
    before = t.copy()
    assert jc.return_map(par, G, t, 0.0, 0.0, RHO, 1e-8) == (0.0, 0.0)
    assert np.array_equal(t, before)


@pytest.mark.parametrize("steps", [1, 7, 200])
def test_pure_shear_rate_independent_closed_form(steps):
    """Monotonic pure shear, no rate or heat (C = 0, chi = 0): the stress keeps its direction, so the
    exact return gives, after any number of steps, sigma_eq = Y(eps_p) with eps_p the root of
    eps_eq = eps_p + Y(eps_p) / (3G), eps_eq = gamma / sqrt(3) the equivalent total strain."""
    par = row(c=0.0, chi=0.0)
    gamma_total = 0.05
    t = np.zeros((3, 3))
    eps_p = 0.0
    for _ in range(steps):
        t += shear(gamma_total / steps)
        d, _ = jc.return_map(par, G, t, eps_p, 0.0, RHO, 1e-6)
        eps_p += d
    eps_eq = gamma_total / math.sqrt(3.0)
    exact = bisect(lambda x: eps_eq - x - hardening(par, x) / (3.0 * G), 0.0, eps_eq)
    assert eps_p == pytest.approx(exact, rel=1e-12)
    assert von_mises_stress(t) == pytest.approx(hardening(par, exact), rel=1e-12)


def test_pure_shear_steady_viscoplastic_flow_stress():
    """No hardening (B = 0), C > 0: sheared at a constant equivalent rate, the flow settles where every
    increment is plastic, d_eps_p / dt = eps_dot_eq, at sigma_eq = A (1 + C ln(eps_dot_eq / eps_dot0))."""
    par = row(b=0.0, c=0.025, chi=0.0)
    rate_eq = 1.0e4  # equivalent strain rate, 1/s
    dt = 1.0e-7
    t = np.zeros((3, 3))
    eps_p = 0.0
    for _ in range(400):
        t += shear(math.sqrt(3.0) * rate_eq * dt)
        d, _ = jc.return_map(par, G, t, eps_p, 0.0, RHO, dt)
        eps_p += d
    assert d / dt == pytest.approx(rate_eq, rel=1e-12)
    assert von_mises_stress(t) == pytest.approx(90e6 * (1.0 + 0.025 * math.log(rate_eq)), rel=1e-12)


def test_one_step_with_rate_and_hardening_solves_its_equation():
    """A single increment with everything on: d_eps_p is the root of s_tr - 3G x = Y(eps_p + x, x/dt)
    (found here by bisection), and the stress lands on that Y."""
    par = row()
    dt, eps_p, w_p = 2e-8, 0.1, 2e4
    theta = 1.0 - ((0.9 * w_p / 383.0) / (1356.0 - 293.0)) ** 1.09
    t = shear(0.004)
    s_tr = von_mises_stress(t)

    def f(x):
        rate = max(x / (1.0 * dt), 1.0)
        return s_tr - 3.0 * G * x - hardening(par, eps_p + x) * (1.0 + 0.025 * math.log(rate)) * theta
    exact = bisect(f, 0.0, s_tr / (3.0 * G))
    d, w = jc.return_map(par, G, t, eps_p, w_p, RHO, dt)
    assert d == pytest.approx(exact, rel=1e-12)
    y = hardening(par, eps_p + d) * (1.0 + 0.025 * math.log(d / dt)) * theta
    assert von_mises_stress(t) == pytest.approx(y, rel=1e-12)
    assert d / dt > 1e4  # the rate term is active
    # the work is the integral of Y d eps_p / rho over the increment (Simpson, 2000 panels)
    xs = np.linspace(0.0, d, 2001)
    ys = hardening(par, eps_p + xs) * (1.0 + 0.025 * math.log(d / dt)) * theta
    simpson = (d / 2000 / 3.0) * (ys[0] + ys[-1] + 4.0 * ys[1:-1:2].sum() + 2.0 * ys[2:-1:2].sum())
    assert w == pytest.approx(simpson / RHO, rel=1e-10)


def test_thermal_softening_from_plastic_work():
    """T = T_room + chi w_p / c_p; Y scales by 1 - T*^m; at T* >= 1 (melt) no strength."""
    par = row()
    w_half = 0.5 * (1356.0 - 293.0) * 383.0 / 0.9  # plastic work that heats to T* = 1/2
    assert jc.thermal_factor(par, w_half) == pytest.approx(1.0 - 0.5 ** 1.09, rel=1e-14)
    assert jc.thermal_factor(par, 0.0) == 1.0
    assert jc.thermal_factor(par, 2.0 * w_half) == 0.0
    assert jc.flow_stress(par, 0.2, 0.0, 1e-8, w_half) == pytest.approx(
        hardening(par, 0.2) * (1.0 - 0.5 ** 1.09), rel=1e-14)
    t = shear(0.01)
    d, w = jc.return_map(par, G, t, 0.2, 3.0 * w_half, RHO, 1e-8)
    assert np.all(t == 0.0) and d == pytest.approx(von_mises_stress(shear(0.01)) / (3.0 * G), rel=1e-15)
    assert w == 0.0


def test_dispatch_reaches_johnson_cook():
    par = row()
    a, b = shear(0.01), shear(0.01)
    assert plastic_return(JOHNSON_COOK, par, G, a, 0.05, 100.0, RHO, 1e-8) == \
        jc.return_map(par, G, b, 0.05, 100.0, RHO, 1e-8)
    assert np.array_equal(a, b)


# --------------------------------------------------------------------------
# in a run: the 2D Armco-iron Taylor bar (decks/taylor_bar_iron_jc.toml), coarse
# --------------------------------------------------------------------------

IRON_JC = Path(__file__).resolve().parent.parent / "decks" / "taylor_bar_iron_jc.toml"
COARSE = ["bodies.*.spacing=0.4e-3", "case.t_end=6e-6", "output.every=6e-6", 'output.formats=["hdf5"]']


def _run_bar(tmp_path, overrides, name):
    out = tmp_path / name
    args = ["run", "--quiet", "--threads", "1", "--out", str(out)]
    for item in COARSE + overrides:
        args += ["--set", item]
    assert main(args + [str(IRON_JC)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    return read_snapshot(sorted(out.glob("snap_*.h5"))[-1])["fields"], summary


@pytest.mark.parametrize("scheme, conservative", [
    (["scheme.reconstruction=2", "scheme.time_integration=hancock"], True),
    (["scheme.kind=avsph"], False)], ids=["gsph-hancock", "avsph"])
def test_iron_bar_conserves_energy_and_stays_on_its_yield_surface(tmp_path, scheme, conservative):
    """Rate-independent and isothermal (C = 0, chi = 0): every particle's stress within its surface
    Y = A + B eps_p^n, and some on it; GSPH conserves energy to round-off (AVSPH's predictor-corrector
    does not, with any strength model: 7e-5 on the von Mises bar); with the rate and heat switched
    on the bar is stronger (ln eps_dot* >= 0) and warms (T* > 0)."""
    f, summary = _run_bar(tmp_path, scheme + ["materials.iron.strength.C=0.0",
                                              "materials.iron.strength.taylor_quinney=0.0"], "plain")
    assert summary["status"] == "completed"
    assert abs(summary["conservation"]["energy_relative"]) < (1e-12 if conservative else 1e-3)
    tau = f["stress_deviator"].reshape(-1, 3, 3)
    seq = np.sqrt(1.5 * np.einsum("iab,iab->i", tau, tau))
    y = 175e6 + 380e6 * f["plastic_strain"] ** 0.32
    plastic = f["plastic_strain"] > 0.0
    assert plastic.sum() > 50 and f["plastic_strain"].max() > 0.1
    assert np.all(seq <= y * (1.0 + 1e-12))
    assert np.sum(seq[plastic] > y[plastic] * (1.0 - 1e-9)) > 10
    f_full, summary_full = _run_bar(tmp_path, scheme, "full")
    assert abs(summary_full["conservation"]["energy_relative"]) < (1e-12 if conservative else 1e-3)
    t_star = 0.9 * f_full["plastic_work"] / (452.0 * (1811.0 - 293.0))
    assert 0.0 < t_star.max() < 1.0
    assert summary_full["energy_budget"]["plastic_work"] > 0.0
    # the rate term raises the flow stress: less plastic strain at the impact face
    assert f_full["plastic_strain"].max() < f["plastic_strain"].max()
