"""Total Lagrangian SPH (scheme.kind = "tlsph"): the corrected deformation gradient is exact
for affine maps (free surfaces, 2D, 3D and rz with its hoop stretch), affine motion stretches
no hourglass spring and a kinked one pulls back, a rotation's velocity gradient is a spin,
momentum and the integrator's shadow energy are kept to round-off in a free body, the
elastic standing wave keeps the period of c_L with no lattice factor, a plate impact reaches
the Hugoniot, the time step's smallest stretch, det and inverse are LAPACK's, and the deck and
the CLI refuse what TLSPH cannot do."""

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.cli import main
from gsph_cli.deck import DeckError, load_deck, resolve
from gsph_cli.deck.validate import parse_toml
from gsph_cli.physics.total_lagrangian import det3, inverse3, smallest_stretch, velocity_gradient_of
from gsph_cli.runner.simulation import Totals
from tests.conftest import DECKS
from gsph_cli.analysis.standing_wave import PERIOD, wave_case
from tests.test_solids import C0, G, GAMMA0, RHO0, S, plates_1d, run

SHAPES = {
    "2d": ("cartesian", 2, '{ kind = "box", min = [0.0, 0.0], max = [2.4e-3, 1.6e-3] }'),
    "3d": ("cartesian", 3, '{ kind = "box", min = [0.0, 0.0, 0.0], max = [1.2e-3, 1.0e-3, 0.8e-3] }'),
    "rz": ("rz", 2, '{ kind = "box", min = [0.0, 0.0], max = [1.6e-3, 2.0e-3] }'),
}


def block(shape: str, hourglass: float = 1.0, yield_stress: float = 0.3e9, extra: str = ""):
    """A free iron block of 0.2 mm particles, TLSPH, elastic-plastic (von Mises)."""
    geometry, dim, box = SHAPES[shape]
    return build_case(resolve(parse_toml(f"""
[case]
name = "block"
dimension = {dim}
geometry = "{geometry}"
t_end = 1e-6
[scheme]
kind = "tlsph"
kernel = "m4"
hourglass = {hourglass}
{extra}
[materials.iron]
density = {RHO0}
eos = {{ kind = "mie_gruneisen", c0 = {C0}, s = {S}, gamma0 = {GAMMA0} }}
strength = {{ kind = "von_mises", shear_modulus = {G}, yield_stress = {yield_stress} }}
[[bodies]]
material = "iron"
shape = {box}
spacing = 2e-4
""")))


def stepper_of(case):
    p = case.initial_particles()
    stepper = case.stepper(p)
    stepper.refresh_eos()
    return p, stepper


def affine(dim: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    A = np.eye(dim) + 0.15 * rng.uniform(-1.0, 1.0, (dim, dim))
    A[0, :] = np.abs(A[0, :])  # in rz the map keeps r >= 0
    return A, 1e-4 * rng.uniform(0.0, 1.0, dim)


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_deformation_gradient_is_exact_for_affine_maps(shape):
    """x = A X + b: F = A at every particle, the free surfaces and corners included (the
    correction matrices); in rz the hoop stretch F_tt = r / R. Without the correction F is off
    by tens of percent at the surface."""
    case = block(shape)
    p, stepper = stepper_of(case)
    dim, X = p.dimension, p.x.copy()
    A, b = affine(dim)
    if shape == "rz":
        b[0] = 0.0  # the axis stays the axis
    p.x[:] = X @ A.T + b
    stepper.evaluate()
    F = stepper.F
    assert np.abs(F[:, :dim, :dim] - A).max() < 1e-11
    if shape == "rz":
        assert np.abs(F[:, 2, 2] - p.x[:, 0] / X[:, 0]).max() < 1e-12
    elif dim < 3:
        assert np.abs(F[:, dim:, dim:] - np.eye(3 - dim)).max() == 0.0


def test_affine_motion_stretches_no_hourglass_spring_and_a_kink_is_pulled_back():
    """Under x = A X + b, with a uniform stress (so that the surfaces feel forces), every pair's
    separation is the one its F predict: the hourglass forces vanish (alpha = 1 gives alpha =
    0's accelerations). A particle pushed off the map feels a
    force back towards it, and only the hourglass control sees that (F at the particle is
    unchanged: the displacement is a zero-energy mode of the gradient)."""
    accelerations = []
    for alpha in (0.0, 1.0):
        p, stepper = stepper_of(block("2d", hourglass=alpha))
        A, b = affine(2)
        p.x[:] = p.x @ A.T + b
        p.tau[:] = np.array([[1.0, 0.4, 0.0], [0.4, -0.3, 0.0], [0.0, 0.0, -0.7]]) * 1e8
        p.p[:] = 2e8
        stepper.evaluate()
        accelerations.append(stepper.rates.acc.copy())
    scale = np.abs(accelerations[0]).max()
    assert scale > 0.0 and np.abs(accelerations[1] - accelerations[0]).max() < 1e-9 * scale
    kicked = []
    for alpha in (0.0, 1.0):
        p, stepper = stepper_of(block("2d", hourglass=alpha))
        i = int(np.argmin(np.sum((p.x - p.x.mean(axis=0)) ** 2, axis=1)))  # a particle deep inside
        p.x[i, 0] += 0.05 * 2e-4
        stepper.evaluate()
        kicked.append(stepper.rates.acc[i].copy())
    restoring = kicked[1] - kicked[0]
    assert restoring[0] < 0.0 and abs(restoring[1]) < 1e-6 * abs(restoring[0])


def test_velocity_gradient_of_a_rotation_is_a_spin():
    """l = (F1 - F0)/dt ((F0 + F1)/2)^-1: for two rotations it is skew to round-off (the
    Cayley transform), so a rigid rotation strains nothing; for a stretch it is the log rate."""
    def rot(a):
        return np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    F0, F1, dt = rot(0.3), rot(0.45), 1e-3
    Fi, lv = np.zeros((3, 3)), np.zeros((3, 3))
    inverse3(0.5 * (F0 + F1), Fi)
    velocity_gradient_of((F1 - F0) / dt, Fi, lv)
    assert np.abs(lv + lv.T).max() < 1e-12 * np.abs(lv).max()
    stretch0, stretch1 = np.diag([1.0, 1.0, 1.0]), np.diag([1.02, 1.0, 1.0])
    inverse3(0.5 * (stretch0 + stretch1), Fi)
    velocity_gradient_of((stretch1 - stretch0) / dt, Fi, lv)
    assert lv[0, 0] == pytest.approx(0.02 / 1.01 / dt, rel=1e-14)


@pytest.mark.parametrize("d", [1, 2, 3])
def test_closed_forms_match_lapack(d):
    """The time step's smallest stretch (closed form in 2D, Smith's eigenvalues in 3D) is the
    least singular value of F's d x d block, and det3 / inverse3 are LAPACK's, for random
    deformation gradients from near-singular to strongly sheared, and for pure rotations
    (a repeated Gram eigenvalue, the branch p2 = 0)."""
    rng = np.random.default_rng(7)
    out = np.zeros((3, 3))
    cases = [np.eye(3) + rng.normal(scale=s, size=(3, 3)) for s in (1e-3, 0.3, 1.0, 3.0) for _ in range(50)]
    a = 0.7
    cases.append(np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]]))
    for F in cases:
        least = np.linalg.svd(F[:d, :d], compute_uv=False).min()
        assert smallest_stretch(F, d) == pytest.approx(least, rel=1e-7, abs=1e-7 * np.abs(F).max())
        assert det3(F) == pytest.approx(np.linalg.det(F), rel=1e-12, abs=1e-14)
        if abs(np.linalg.det(F)) > 1e-6:
            inverse3(F, out)
            np.testing.assert_allclose(out, np.linalg.inv(F), rtol=0, atol=1e-10 * np.abs(np.linalg.inv(F)).max())


@pytest.mark.parametrize("shape", ["2d", "rz"])
def test_free_body_keeps_momentum_and_the_shadow_energy(shape):
    """A free block with random velocities (plastic flow, bulk viscosity and hourglass springs
    all active), 40 equal steps: momentum (rz: along z) to round-off, and kick-drift-kick's
    conserved energy E - dt^2/8 sum m |a|^2 to round-off (E alone drifts by that telescoping
    term, 1e-6 here). A stress power at the wrong time level, hourglass work not turned into
    heat, or a hoop term inconsistent with the energy would break it by orders of magnitude."""
    p, stepper = stepper_of(block(shape, yield_stress=0.05e9))
    rng = np.random.default_rng(7)
    p.v[:] = rng.normal(0.0, 40.0, p.v.shape)
    stepper.refresh_eos()
    stepper.evaluate()
    dt = 0.5 * stepper.vote().dt

    def shadow():
        return Totals.of(p).energy - dt**2 / 8.0 * float(np.sum(p.m * np.sum(stepper.rates.acc**2, axis=1)))

    start, e0 = Totals.of(p), shadow()
    for _ in range(40):
        stepper.step(dt)
    end = Totals.of(p)
    axes = [1] if shape == "rz" else [0, 1]
    assert np.abs(end.momentum[axes] - start.momentum[axes]).max() < 1e-13 * start.momentum_scale
    assert p.eps_p.max() > 0.0 and stepper.q.max() > 0.0
    assert abs(shadow() - e0) < 1e-12 * abs(e0)
    assert abs(end.energy - start.energy) > 100.0 * abs(shadow() - e0)  # the shadow term is not round-off


def half_period(particles: int) -> float:
    """The time of the standing wave's first kinetic-energy peak after t = 0 (half a period),
    a parabola through the five steps around it; returns twice that in periods of c_L."""
    case = wave_case(particles, "euler", kind="tlsph", cfl=0.1)
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    t, times, ke = 0.0, [], []
    while t < 0.75 * PERIOD:
        dt = stepper.vote().dt
        stepper.step(dt)
        t += dt
        times.append(t)
        ke.append(0.5 * float(np.sum(p.m * np.sum(p.v**2, axis=1))))
    times, ke = np.array(times), np.array(ke)
    k = int(np.argmax(np.where(times > 0.3 * PERIOD, ke, 0.0)))
    c = np.polyfit(times[k - 2:k + 3] - times[k], ke[k - 2:k + 3], 2)
    return 2.0 * (times[k] - 0.5 * c[1] / c[0]) / PERIOD


def test_elastic_standing_wave_keeps_the_period_of_c_l():
    """The periodic iron wave of analysis/standing_wave.py, uniaxial strain: half its period
    at c_L = sqrt((K + 4G/3)/rho0) to second order in the spacing (measured +0.66% at 32
    particles per wavelength, +0.13% at 64). GSPH's uncorrected M4 gradient at h = 1.2 dx
    makes the wave 2.2% fast (its lattice factor, tests/test_solids.py); without the
    correction matrices TLSPH's would be too. (A plate-impact front, where test_solids
    measures its speeds, lags by its growing dispersive tail here: TLSPH has no upwind
    dissipation to keep the front's shape.)"""
    errors = [half_period(n) - 1.0 for n in (32, 64)]
    assert abs(errors[1]) < 2e-3
    assert 3.0 < errors[0] / errors[1] < 6.0  # 4 for second order


def test_plate_impact_reaches_the_hugoniot():
    """Strengthless iron plates at +-500 m/s (as tests/test_solids.py): the plateau behind the
    bulk-viscosity-spread shock sits on the Hugoniot, rho = rho0 Us/(Us - up), P = rho0 Us up."""
    up = 500.0
    us = C0 + S * up
    p, result, _ = run(plates_1d(up, 1.0e-6, dx=5e-5, kind="tlsph"))
    assert result.status == "completed"
    plateau = (p.x[:, 0] > 1.5e-3) & (p.x[:, 0] < 3.5e-3)
    assert p.rho[plateau].mean() == pytest.approx(RHO0 * us / (us - up), rel=2.5e-3)
    assert p.p[plateau].mean() == pytest.approx(RHO0 * us * up, rel=1.5e-2)


@pytest.mark.parametrize("overrides, expected", [
    (["scheme.kind=tlsph"], 'scheme.kind: "tlsph" follows a reference state, which a gas\'s flow leaves; material '),
    (["scheme.kind=tlsph", "scheme.density=summation"],
     'scheme.density: the summation density is for kind = "gsph" (TLSPH\'s is rho0 / det F), got "summation"'),
    (["scheme.kind=tlsph", "scheme.hourglass=-1"], "scheme.hourglass"),
    (["scheme.kind=tlsph", "scheme.q_linear=-0.1"], "scheme.q_linear"),
    (["scheme.kind=tlsph", "scheme.q_quadratic=-1"], "scheme.q_quadratic"),
])
def test_deck_refuses_what_tlsph_cannot_do(small_deck, overrides, expected):
    with pytest.raises(DeckError) as info:
        load_deck(small_deck, overrides)
    assert expected in str(info.value)


def test_restart_is_refused_with_exit_2(tmp_path, monkeypatch, capsys):
    """A snapshot does not hold the reference state: a TLSPH restart is bad input, and the
    run's folder is left as it was."""
    monkeypatch.chdir(tmp_path)
    deck = DECKS / "taylor_bar_copper_rz_tlsph.toml"
    args = ["run", "--quiet", "--out", "a", "--set", "case.t_end=2e-7", "--set", "output.every=1e-7",
            "--set", "bodies.*.spacing=0.8e-3", str(deck)]
    assert main(args) == 0
    before = sorted((f.name, f.stat().st_mtime_ns) for f in (tmp_path / "a").iterdir())
    capsys.readouterr()
    assert main(["run", "--quiet", "--restart", "a/snap_00001.h5", str(deck)]) == 2
    assert 'scheme.kind = "tlsph" cannot restart' in capsys.readouterr().err
    assert sorted((f.name, f.stat().st_mtime_ns) for f in (tmp_path / "a").iterdir()) == before
