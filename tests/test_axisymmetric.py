"""Axisymmetric (r, z) geometry: exact flows that test the hoop terms, conservation, the axis,
and the deck's rules for rz."""

import math

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.cli import main
from gsph_cli.deck import load_deck

DUST = """
[case]
name = "rz"
dimension = 2
geometry = "rz"
t_end = 1e-5
[scheme]
riemann = "two_shock"
reconstruction = 2
kernel = "m4"
[materials.dust]
density = 1000.0
eos = { kind = "stiffened_gas", c0 = 1e-3, gamma = 1.0001 }
[[bodies]]
material = "dust"
shape = { kind = "box", min = [0.0, 0.0], max = [1.0, 0.2] }
spacing = 0.025
pressure = 0.0
[[periodic]]
axis = 1
min = 0.0
max = 0.2
"""


def _case(tmp_path, text, overrides=()):
    path = tmp_path / "rz.toml"
    path.write_text(text)
    return build_case(load_deck(path, list(overrides)))


@pytest.mark.parametrize("rate", [1e4, -1e4])
def test_homologous_expansion_and_compression(tmp_path, rate):
    """Pressureless v_r = a r: each particle keeps its velocity and rho = rho0 / (1 + a t)^2
    (cylindrical: the hoop strain rate is half of div v). Away from the free outer surface
    the density is exact to the lattice's gradient factor (M4, h = 1.2 dx: 0.991 in 2D),
    on the axis as well as inside."""
    case = _case(tmp_path, DUST)
    p = case.initial_particles()
    p.v[:, 0] = rate * p.x[:, 0]
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    t, dt = 0.0, 1e-7
    for _ in range(100):
        stepper.step(dt)
        t += dt
    exact = 1000.0 / (1.0 + rate * t) ** 2
    inner = p.x[:, 0] < 0.8
    err = np.abs(p.rho[inner] / exact - 1.0)
    change = abs(exact / 1000.0 - 1.0)
    assert err.max() < 0.012 * change  # without the hoop term: half the change is missing
    axis = p.x[:, 0] < 0.05
    assert np.abs(p.rho[axis] / exact - 1.0).max() < 0.012 * change


def _bessel_j1(x):
    """J1 by its power series (|x| < 5 here)."""
    return sum((-1) ** k * (x / 2) ** (2 * k + 1) / (math.factorial(k) * math.factorial(k + 1)) for k in range(30))


IRON_TUBE = """
[case]
name = "rz_mode"
dimension = 2
geometry = "rz"
t_end = 1e-5
[scheme]
riemann = "two_shock"
reconstruction = 2
kernel = "m4"
cfl = 0.3
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
strength = { kind = "elastic", shear_modulus = 80e9 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [0.0, 0.0], max = [0.01, 0.002] }
spacing = 0.0005
[[walls]]
point = [0.01, 0.0]
normal = [-1.0, 0.0]
[[periodic]]
axis = 1
min = 0.0
max = 0.002
"""
J1_ZERO = 3.8317059702075125  # first zero of J1


@pytest.mark.parametrize("kind", ["gsph", "avsph"])
def test_radial_mode_of_an_elastic_rod_in_a_rigid_sleeve(kind):
    """u_r = J1(k r) sin(w t) with J1(k R) = 0 (u_r = 0 at the sleeve, a frictionless wall
    normal to r): w = c_L k, c_L^2 = c0^2 + 4G / (3 rho0). The measured period is the exact one
    times the 2D lattice factor of M4 at h = 1.2 dx (0.9908) within 0.5%; without the hoop
    terms the mode would be the slab's (k R = pi), 18% slower."""
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as tmp:
        case = _case(Path(tmp), IRON_TUBE, [f"scheme.kind={kind}"])
    p = case.initial_particles()
    k = J1_ZERO / 0.01
    p.v[:, 0] = np.array([_bessel_j1(k * r) for r in p.x[:, 0]])
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    c_l = math.sqrt(3630.0**2 + 4.0 * 80e9 / (3.0 * 7850.0))
    period = 2.0 * math.pi / (c_l * k)
    t, times, ke = 0.0, [], []
    while t < 1.6 * period:
        dt = stepper.stable_dt()
        stepper.step(dt)
        t += dt
        times.append(t)
        ke.append(float(np.sum(p.m * p.v[:, 0] ** 2)))
    ke = np.array(ke)
    # Kinetic energy has period T/2: its minima at T/4, 3T/4, ...
    minima = [times[i] for i in range(1, len(ke) - 1) if ke[i - 1] > ke[i] <= ke[i + 1]]
    measured = 2.0 * (minima[2] - minima[0]) / 2.0
    assert measured == pytest.approx(period / 0.9908, rel=5e-3)


@pytest.mark.parametrize("kind", ["gsph", "avsph"])
def test_uniform_pressure_at_rest_stays_at_rest(tmp_path, kind):
    """A strengthless cylinder at 1 GPa in a rigid sleeve, periodic in z: nothing should move.
    The hoop force P / (rho r) and the r-weighted planar force cancel (to the lattice's gradient
    factor), on the axis too."""
    text = IRON_TUBE.replace('strength = { kind = "elastic", shear_modulus = 80e9 }', "") \
        .replace("spacing = 0.0005", "spacing = 0.0005\npressure = 1e9")
    case = _case(tmp_path, text, [f"scheme.kind={kind}"])
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    for _ in range(20):
        stepper.step(1e-9)
    # Against the velocity a free end would reach: P / (rho c) = 1e9 / (7850 * 3630) = 35 m/s.
    assert np.abs(p.v).max() < 1e-2 * 35.0


COLLISION = """
[case]
name = "rz_collision"
dimension = 2
geometry = "rz"
t_end = 2e-6
[scheme]
riemann = "two_shock"
kernel = "m4"
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
strength = { kind = "von_mises", shear_modulus = 80e9, yield_stress = 0.6e9, hardening = 1e9 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [R0, -4e-3], max = [R1, 0.0] }
spacing = 2.5e-4
velocity = [0.0, 200.0]
[[bodies]]
material = "iron"
shape = { kind = "sphere", centre = [RC, 1.6e-3], radius = RS }
spacing = 2.5e-4
velocity = [0.0, -300.0]
"""


def _collision_errors(tmp_path, integration, on_axis):
    """Relative z-momentum and energy errors after 60 steps of two elastic-plastic bodies hitting
    along z: on the axis (a cylinder and a ball), or off it (two rings, r >= 3 mm)."""
    values = ("0.0", "2e-3", "0.0", "1.5e-3") if on_axis else ("3e-3", "5e-3", "4e-3", "0.9e-3")
    text = COLLISION
    for key, value in zip(("R0", "R1", "RC", "RS"), values):
        text = text.replace(key, value)
    case = _case(tmp_path, text, [f"scheme.time_integration={integration}"])
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()

    def totals():
        return float(np.sum(p.m * p.v[:, 1])), float(np.sum(p.m * (p.e + 0.5 * np.sum(p.v**2, axis=1))))

    pz0, e0 = totals()
    scale = float(np.sum(p.m * np.abs(p.v[:, 1])))
    for _ in range(60):
        stepper.step(2e-8)
    assert p.eps_p.max() > 0.0 and np.all(p.w_p >= 0.0)
    pz, e = totals()
    return abs(pz - pz0) / scale, abs(e - e0) / e0


@pytest.mark.parametrize("integration", ["euler", "hancock"])
def test_collision_off_the_axis_conserves_to_round_off(tmp_path, integration):
    """The r-weighted pair sums and the per-particle hoop force and work are exactly
    conservative: z-momentum and total energy to round-off."""
    dp, de = _collision_errors(tmp_path, integration, on_axis=False)
    assert dp < 1e-12 and de < 1e-12


@pytest.mark.parametrize("integration", ["euler", "hancock"])
def test_collision_on_the_axis_leaves_a_small_residual(tmp_path, integration):
    """Across the axis the pressure's r-weight is odd (physics.axisymmetric), so a pair with a
    ghost and its mirror pair do not balance: a known residual, measured 4.8e-4 to 7.8e-4 of
    the z-momentum and 1.5e-3 to 1.8e-3 of the energy in this violent on-axis impact (the
    copper bar: 1.4e-3 of its energy over 80 us). Pinned so that it cannot grow unseen."""
    dp, de = _collision_errors(tmp_path, integration, on_axis=True)
    assert dp < 2e-3 and de < 3e-3


SHEARED = """
[case]
name = "rz_sheared"
dimension = 2
geometry = "rz"
t_end = 1e-6
[scheme]
riemann = "two_shock"
kernel = "m4"
time_integration = "euler"
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
strength = { kind = "von_mises", shear_modulus = 80e9, yield_stress = 5e9, hardening = 0.0 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [0.0, 0.0], max = [2e-3, 2e-3] }
spacing = 2.5e-4
velocity = [0.0, 0.0]
[[periodic]]
axis = 1
min = 0.0
max = 2e-3
"""


def test_shear_next_to_the_axis_pulls_as_in_the_interior(tmp_path):
    """The z-force of the shear tau_rz = c r at rest: (1/rho)(1/r) d(r tau_rz)/dr = 2c/rho at
    every radius. r tau_rz is even across the axis, and the ghosts carry it so (signed r times
    the mirrored tau_rz): the first ring pulls as the interior does (measured 0.991 of 2c/rho
    in rings 0 to 5, the lattice's own error). The conservative alternative, |r| as the shear's
    weight (its mirror pairs' z-forces cancel), extends it as sign(r) r tau_rz, whose slope
    the kernel smears: 1.338 of 2c/rho in ring 0 (tools/rz_axis_energy.py)."""
    case = _case(tmp_path, SHEARED)
    p = case.initial_particles()
    c = 1e8 / 2e-3
    p.tau[:, 0, 1] = p.tau[:, 1, 0] = c * p.x[:, 0]
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    dt = 1e-10
    stepper.step(dt)
    ratio = p.v[:, 1] / dt / (2.0 * c / 7850.0)
    ring = np.round(p.x[:, 0] / 2.5e-4 - 0.5).astype(int)
    for k in range(6):  # rings 6 and 7 feel the free surface at r = 2 mm
        assert abs(ratio[ring == k].mean() - 1.0) < 0.012


BAD_RZ = [
    ("case.dimension=3", "case.geometry: rz needs case.dimension = 2"),
    ("bodies.0.shape={kind=\"box\", min=[-0.001, 0.0], max=[0.01, 0.002]}", "bodies.0.shape.min: rz: a body lies at r < 0"),
    ("bodies.0.shape={kind=\"sphere\", centre=[0.001, 0.0], radius=0.002}", "bodies.0.shape.centre: rz: the disc reaches r < 0"),
    ("walls.0.normal=[-1.0, 1.0]", "walls.0.normal: rz: a wall must be normal to z or to r"),
    ("periodic.0.axis=0", "periodic.0.axis: rz: r cannot be periodic"),
    ("scheme.kind=avsph", None),  # AVSPH runs in rz
    ("bodies.0.shape={kind=\"sphere\", centre=[0.0, 0.001], radius=0.002}",
     None),  # a ball centred on the axis is fine (cubic by default)
]


@pytest.mark.parametrize("override, expected", BAD_RZ, ids=[o for o, _ in BAD_RZ])
def test_bad_rz_decks_are_refused_by_key(tmp_path, capsys, override, expected):
    path = tmp_path / "rz.toml"
    path.write_text(IRON_TUBE)
    if expected is None:
        assert main(["check", "--set", override, str(path)]) == 0
        return
    assert main(["check", "--set", override, str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in " ".join(err.split()) and "Traceback" not in err


def test_rz_masses_are_per_radian(tmp_path):
    """m = rho r dx^2 for each lattice cell: their sum is rho R^2 L / 2 exactly."""
    p = _case(tmp_path, IRON_TUBE).initial_particles()
    assert np.sum(p.m) == pytest.approx(7850.0 * 0.01**2 * 0.002 / 2.0, rel=1e-12)


def test_rz_fitted_lattice_is_for_boxes_only(tmp_path, capsys):
    path = tmp_path / "rz.toml"
    path.write_text(IRON_TUBE)
    ball = 'bodies.0.shape={kind="sphere", centre=[0.0, 0.001], radius=0.002}'
    assert main(["check", "--set", ball, "--set", "bodies.0.lattice=fitted", str(path)]) == 2
    assert "bodies.0.lattice: rz: a fitted lattice is for boxes only" in " ".join(capsys.readouterr().err.split())


def test_revolve_turns_vectors_and_tensors_with_the_body():
    """The 3D copies of an (r, z) particle: on its circle, v_r radial, mass summing to the
    ring's, and a tensor turned by the rotation about z (tau_rr lands on xx at angle 0 ...)."""
    from gsph_cli.analysis.revolve import revolve
    pos = np.array([[2.0, 1.0, 0.0]])
    tau = np.zeros((1, 3, 3))
    tau[0, 0, 0], tau[0, 2, 2], tau[0, 0, 1] = 3.0, -1.0, 0.5  # rr, theta-theta, rz
    tau[0, 1, 0] = 0.5
    tau[0, 1, 1] = -2.0
    fields = {"velocity": np.array([[1.0, -2.0, 0.0]]), "mass": np.array([5.0]), "stress_deviator": tau,
              "density": np.array([7.0])}
    points, out = revolve(pos, fields, spacing=0.5)
    n = len(points)
    assert n == round(2 * np.pi * 2.0 / 0.5)
    assert np.allclose(np.hypot(points[:, 0], points[:, 1]), 2.0) and np.allclose(points[:, 2], 1.0)
    radial = points[:, :2] / 2.0
    assert np.allclose(out["velocity"][:, :2], radial) and np.allclose(out["velocity"][:, 2], -2.0)
    assert np.sum(out["mass"]) == pytest.approx(2 * np.pi * 5.0)
    t = out["stress_deviator"]
    # tau . e_r = tau_rr e_r + tau_rz e_z at every copy; trace kept
    tr = np.einsum("nij,nj->ni", t, np.column_stack([radial, np.zeros(n)]))
    assert np.allclose(tr, 3.0 * np.column_stack([radial, np.zeros(n)]) + 0.5 * np.array([0, 0, 1.0]))
    assert np.allclose(np.einsum("nii->n", t), 0.0) and np.allclose(out["density"], 7.0)
