"""Particle layouts (gsph_cli/lattice.py): the fitted lattice's masses add up to density *
the shape's exact volume at any spacing, its particle volumes stay near spacing^d, its rings
mirror onto a quarter model, a fitted body at rest stays at rest, overlapping bodies are still
refused and touching ones accepted, and the cubic lattice is today's, bit for bit."""

import hashlib
import math

import numpy as np
import pytest

from gsph_cli.case import build_case, lattice_points
from gsph_cli.deck import DeckError, resolve
from gsph_cli.deck.validate import parse_toml
from gsph_cli.lattice import layout, shape_volume

BAR = {"kind": "cylinder", "base": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0], "radius": 3.2e-3, "length": 32.4e-3}
TILTED = {"kind": "cylinder", "base": [1e-3, -2e-3, 0.5e-3], "axis": [1.0, 2.0, -0.5], "radius": 1.1e-3,
          "length": 2.3e-3}
DISC = {"kind": "sphere", "centre": [0.0, 5.1e-3], "radius": 5e-3}  # the impactor of decks/impact_gsph.toml
BALL = {"kind": "sphere", "centre": [0.1e-3, 0.2e-3, -0.3e-3], "radius": 1e-3}
BOX_2D = {"kind": "box", "min": [0.0, -0.2e-3], "max": [1.03e-3, 0.5e-3]}
BOX_3D = {"kind": "box", "min": [0.0, 0.0, 0.0], "max": [1.03e-3, 0.5e-3, 0.77e-3]}
SEGMENT = {"kind": "sphere", "centre": [0.3], "radius": 0.011}

# (shape, dimension, spacings): some divide the extent, most do not.
SHAPES = [
    (BAR, 3, (0.4e-3, 0.324e-3, 0.27e-3, 0.37e-3)),
    (TILTED, 3, (0.17e-3, 0.3e-3)),
    (DISC, 2, (0.1e-3, 0.13e-3, 0.37e-3)),
    (BALL, 3, (0.1e-3, 0.13e-3, 0.3e-3)),
    (BOX_2D, 2, (0.1e-3, 0.07e-3, 0.3e-3)),
    (BOX_3D, 3, (0.1e-3, 0.13e-3)),
    (SEGMENT, 1, (0.0013, 0.001)),
]
CASES = [(shape, d, dx) for shape, d, spacings in SHAPES for dx in spacings]
IDS = [f"{s['kind']}{d}d-{dx:g}" for s, d, dx in CASES]


def body_deck(shape: dict, dimension: int, spacing: float, lattice: str = "fitted", pressure: float = 0.0,
              t_end: float = 1e-6) -> dict:
    """A resolved deck of one copper body (strength on) at rest."""
    shape_toml = "{ " + ", ".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                                  for k, v in shape.items()) + " }"
    return resolve(parse_toml(f"""
[case]
name = "lattice"
dimension = {dimension}
t_end = {t_end}

[scheme]
riemann = "two_shock"
reconstruction = 2
kernel = "m4"

[materials.copper]
density = 8930.0
eos = {{ kind = "mie_gruneisen", c0 = 3815.0, s = 1.49, gamma0 = 2.0 }}
strength = {{ kind = "von_mises", shear_modulus = 43.33e9, yield_stress = 400e6, hardening = 100e6 }}

[[bodies]]
material = "copper"
shape = {shape_toml}
spacing = {spacing!r}
lattice = "{lattice}"
pressure = {pressure!r}
"""))


@pytest.mark.parametrize("shape, dimension, spacing", CASES, ids=IDS)
def test_fitted_masses_add_up_to_the_exact_volume(shape, dimension, spacing):
    """Through the deck: sum m = rho * V to round-off; the cubic staircase is off for the round
    shapes and for the boxes the spacing does not divide (e.g. the copper bar: +3.45%)."""
    p = build_case(body_deck(shape, dimension, spacing)).initial_particles()
    exact = 8930.0 * shape_volume(shape, dimension)
    assert abs(p.m.sum() / exact - 1.0) < 1e-12
    cubic = build_case(body_deck(shape, dimension, spacing, "cubic")).initial_particles()
    extents = (list(np.subtract(shape["max"], shape["min"])) if shape["kind"] == "box"
               else [2.0 * shape["radius"]] if dimension == 1 else None)
    if extents is None or any(abs(e / spacing - round(e / spacing)) > 1e-9 for e in extents):
        assert abs(cubic.m.sum() / exact - 1.0) > 1e-4


def test_the_copper_bar_mass_errors():
    """The figures of the README: cubic +3.45% at 0.4 mm, +0.51% at 0.324 mm; fitted 0."""
    exact = shape_volume(BAR, 3)
    for dx, cubic_error in ((0.4e-3, 0.0345), (0.324e-3, 0.0051)):
        assert len(lattice_points(BAR, dx, 3)) * dx**3 / exact - 1.0 == pytest.approx(cubic_error, abs=1e-4)
        assert layout(BAR, dx, 3, "fitted")[1].sum() / exact - 1.0 == pytest.approx(0.0, abs=1e-12)


def _cell_width(shape: dict, dimension: int, spacing: float) -> float:
    """The fitted lattice's own cell volume: ring (shell) width R / K to the power d, times the
    layer pitch of a cylinder."""
    if shape["kind"] == "box" or dimension == 1:
        lo, hi = (shape["min"], shape["max"]) if shape["kind"] == "box" else ([-shape["radius"]], [shape["radius"]])
        return math.prod((b - a) / max(1, round((b - a) / spacing)) / spacing for a, b in zip(lo, hi))
    width = shape["radius"] / max(1, round(shape["radius"] / spacing))
    if shape["kind"] == "cylinder":
        pitch = shape["length"] / max(1, round(shape["length"] / spacing))
        return width**2 * pitch / spacing**3
    return (width / spacing) ** dimension


@pytest.mark.parametrize("shape, dimension, spacing", CASES, ids=IDS)
def test_fitted_volumes_stay_near_the_spacing(shape, dimension, spacing):
    """V_i over the lattice's own cell, (R/K)^d (rings, shells; times the layer pitch over R/K
    in a cylinder) or the product of the pitches L_a / n_a (boxes), in [0.69, 1.25] (measured
    0.70-1.22: rings of 4 on the axis or at a pole hold 0.79 of a cell, rings of 8 1.18; the
    outer rings within a few %); that cell is dx^d within a factor (1 +- 1/(2K))^d, K =
    round(R/dx) or n_a = round(L_a/dx)."""
    x, v = layout(shape, spacing, dimension, "fitted")
    cell = _cell_width(shape, dimension, spacing)
    ratio = v / spacing**dimension / cell
    assert ratio.min() > 0.69 and ratio.max() < 1.25
    if shape["kind"] == "box" or dimension == 1:
        assert np.allclose(ratio, 1.0, rtol=1e-12, atol=0.0)
    sizes = (np.subtract(shape["max"], shape["min"]) if shape["kind"] == "box" else
             [2.0 * shape["radius"]] if dimension == 1 else [shape["radius"]] * dimension)
    k = np.maximum(1, np.rint(np.array(sizes) / spacing))
    assert np.prod(1.0 - 0.5 / k) <= cell <= np.prod(1.0 + 0.5 / k)
    assert np.mean(np.abs(ratio - 1.0) < 0.1) >= 0.7  # most particles within 10% of a cell


def test_a_fitted_box_is_flush_with_its_faces_and_cubic_when_the_spacing_divides():
    x, v = layout(BOX_2D, 0.07e-3, 2, "fitted")  # 1.03 / 0.07 = 14.7 -> 15 cells; 0.7 / 0.07 = 10
    pitch = np.array([1.03e-3 / 15, 0.7e-3 / 10])
    assert len(x) == 150
    assert np.allclose(x.min(axis=0), np.array(BOX_2D["min"]) + 0.5 * pitch, rtol=0, atol=1e-15)
    assert np.allclose(x.max(axis=0), np.array(BOX_2D["max"]) - 0.5 * pitch, rtol=0, atol=1e-15)
    box = {"kind": "box", "min": [-20e-3, -2e-3], "max": [20e-3, 0.0]}  # the impact plate
    assert layout(box, 0.1e-3, 2, "fitted")[0].tobytes() == lattice_points(box, 0.1e-3, 2).tobytes()


def _mirror_images(x: np.ndarray) -> np.ndarray:
    q = x[(x[:, 0] > 0.0) & (x[:, 1] > 0.0)]
    return np.concatenate([q * s for s in ([1, 1] + [1] * (x.shape[1] - 2), [-1, 1] + [1] * (x.shape[1] - 2),
                                           [1, -1] + [1] * (x.shape[1] - 2), [-1, -1] + [1] * (x.shape[1] - 2))])


def _same_sets(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    if a.shape != b.shape:
        return False
    key = lambda p: p[np.lexsort(np.round(p / tol).T[::-1])]  # noqa: E731
    return np.allclose(key(a), key(b), rtol=0.0, atol=tol)


@pytest.mark.parametrize("shape, dimension, spacing", [
    (BAR, 3, 0.4e-3), (BAR, 3, 0.324e-3), ({**DISC, "centre": [0.0, 0.0]}, 2, 0.13e-3),
    ({**BALL, "centre": [0.0, 0.0, 0.0]}, 3, 0.13e-3)], ids=["bar-0.4", "bar-0.324", "disc", "ball"])
def test_the_rings_mirror_onto_a_quarter_model(shape, dimension, spacing):
    """The quarter x > 0, y > 0 mirrored across x = 0 and y = 0 is the full body, masses
    included; no particle sits on either plane (a quarter model cut there loses none)."""
    x, v = layout(shape, spacing, dimension, "fitted")
    assert np.abs(x[:, :2]).min() > 0.1 * spacing
    quarter = (x[:, 0] > 0.0) & (x[:, 1] > 0.0)
    assert 4 * quarter.sum() == len(x)
    tol = 1e-9 * shape["radius"]
    assert _same_sets(_mirror_images(x), x, tol)
    with_volume = np.column_stack([x, v / spacing**dimension * shape["radius"]])
    images = np.column_stack([_mirror_images(x), np.tile(v[quarter], 4) / spacing**dimension * shape["radius"]])
    assert _same_sets(images, with_volume, tol)
    if dimension == 3 and shape["kind"] == "sphere":
        assert _same_sets(x * np.array([1.0, 1.0, -1.0]), x, tol)  # and about z = 0


def test_the_cylinder_frame_for_an_axis_along_z_is_x_and_y():
    """So that the quarter copper bar's planes x = 0 and y = 0 are the rings' mirror planes,
    for an axis along -z too; and a tilted cylinder's particles lie inside it."""
    down = {**BAR, "base": [0.0, 0.0, 32.4e-3], "axis": [0.0, 0.0, -1.0]}
    x = layout(down, 0.4e-3, 3, "fitted")[0]
    assert _same_sets(_mirror_images(x), x, 1e-12)
    from gsph_cli.lattice import inside_shape
    assert inside_shape(layout(TILTED, 0.17e-3, 3, "fitted")[0], TILTED).all()


@pytest.mark.parametrize("shape, dimension", [({**DISC, "radius": 1.2e-3}, 2),
                                              ({**BAR, "radius": 0.5e-3, "length": 1e-3}, 3)], ids=["disc", "bar"])
def test_a_fitted_solid_at_rest_stays_at_rest(shape, dimension):
    """No boundary, zero pressure, strength on, 40 steps: every velocity and stress stays
    exactly zero, as on the cubic lattice (a GSPH pair of equal states has P* = 0, u* = 0,
    whatever the lattice)."""
    for lattice in ("fitted", "cubic"):
        case = build_case(body_deck(shape, dimension, 0.1e-3, lattice))
        p = case.initial_particles()
        stepper = case.stepper(p)
        stepper.refresh_eos()
        for _ in range(40):
            stepper.step(stepper.stable_dt())
        assert np.abs(p.v).max() == 0.0 and np.abs(p.tau).max() == 0.0 and np.abs(p.p).max() == 0.0


def test_a_pressed_fitted_disc_holds_its_interior_still():
    """A copper disc at 1 GPa, free surface: after 10 steps the particles the release has not
    reached move at most 0.07 p / (rho c) (measured: fitted 0.052, cubic 0.040; with h from each
    particle's own volume instead of the nominal spacing 0.104). The rings' sum_j V_j grad W_ij
    does not vanish as the square lattice's does, and pushes their particles a little."""
    shape, pressure, c, rho = {**DISC, "centre": [0.0, 0.0], "radius": 1.2e-3}, 1e9, 3815.0, 8930.0
    speeds = {}
    for lattice in ("fitted", "cubic"):
        case = build_case(body_deck(shape, 2, 0.1e-3, lattice, pressure))
        p = case.initial_particles()
        stepper = case.stepper(p)
        stepper.refresh_eos()
        t = 0.0
        for _ in range(10):
            dt = stepper.stable_dt()
            stepper.step(dt)
            t += dt
        core = np.hypot(p.x[:, 0], p.x[:, 1]) < shape["radius"] - c * t - 2.4e-4
        assert core.sum() > 100
        speeds[lattice] = np.abs(p.v[core]).max() / (pressure / (rho * c))
    assert speeds["fitted"] < 0.07 and speeds["cubic"] < 0.07


def _two_body_deck(first: str, second: str, lattice: str = "fitted") -> str:
    return f"""
[case]
name = "two"
dimension = 2
t_end = 1e-6
[materials.copper]
density = 8930.0
eos = {{ kind = "mie_gruneisen", c0 = 3815.0, s = 1.49, gamma0 = 2.0 }}
[[bodies]]
material = "copper"
shape = {first}
spacing = 0.1e-3
lattice = "{lattice}"
[[bodies]]
material = "copper"
shape = {second}
spacing = 0.1e-3
lattice = "{lattice}"
"""


PLATE = '{ kind = "box", min = [-2e-3, -1e-3], max = [2e-3, 0.0] }'


@pytest.mark.parametrize("lattice", ["fitted", "cubic"])
@pytest.mark.parametrize("second, overlapping", [
    ('{ kind = "sphere", centre = [0.0, 1e-3], radius = 1e-3 }', False),  # touches the plate
    ('{ kind = "sphere", centre = [0.3e-3, 0.85e-3], radius = 1e-3 }', True),  # 0.15 mm into it
    ('{ kind = "sphere", centre = [0.0, 0.5e-3], radius = 1e-3 }', True),
    ('{ kind = "box", min = [-2e-3, 0.0], max = [2e-3, 0.73e-3] }', False),  # on top of it
    ('{ kind = "box", min = [-1e-3, -0.43e-3], max = [2e-3, 0.73e-3] }', True),
], ids=["disc-touching", "disc-0.15mm-in", "disc-half-in", "box-on-top", "box-0.43mm-in"])
def test_overlapping_bodies_are_refused_touching_ones_accepted(lattice, second, overlapping):
    text = _two_body_deck(PLATE, second, lattice)
    case = build_case(resolve(parse_toml(text)))
    if overlapping:
        with pytest.raises(DeckError, match="bodies.1.shape: overlaps bodies.0"):
            case.initial_particles()
    else:
        assert case.initial_particles().n > 0


def test_touching_fitted_discs_are_accepted():
    a = '{ kind = "sphere", centre = [0.0, 0.0], radius = 1e-3 }'
    for centre in ("[2e-3, 0.0]", f"[{math.sqrt(2e-6)}, {math.sqrt(2e-6)}]"):  # side by side, diagonal
        text = _two_body_deck(a, '{ kind = "sphere", centre = ' + centre + ', radius = 1e-3 }')
        assert build_case(resolve(parse_toml(text))).initial_particles().n > 0


def test_an_unknown_lattice_is_refused():
    with pytest.raises(DeckError, match='bodies.0.lattice: must be one of "fitted", "cubic"'):
        body_deck(DISC, 2, 0.1e-3, lattice="hexagonal")


# sha256 (first 16 hex digits) of today's cubic positions, computed with the code of main
# before the fitted lattice existed: the cubic layout is unchanged bit for bit.
CUBIC_DIGESTS = [
    (BAR, 0.4e-3, 3, 16848, "ff9beb63d39234c3"),
    (BAR, 0.324e-3, 3, 30800, "20bb6cc4972aad52"),
    (TILTED, 0.17e-3, 3, 1612, "9ffea1bcf5e2c7bf"),
    (DISC, 0.1e-3, 2, 7860, "1fef1e81ecd18807"),
    ({"kind": "sphere", "centre": [0.1, 0.2, -0.3], "radius": 0.011}, 0.0013, 3, 2512, "07072c5f3e9c3c93"),
    (SEGMENT, 0.0013, 1, 16, "65cbd8e8f02b7526"),
    ({"kind": "box", "min": [-20e-3, -2e-3], "max": [20e-3, 0.0]}, 0.1e-3, 2, 8000, "39d5408e02e000c1"),
    (BOX_3D, 0.1e-3, 3, 350, "3788df9536e3aec3"),
    ({"kind": "box", "min": [-0.6], "max": [0.0]}, 0.007, 1, 85, "923a90fc280149bf"),
]


@pytest.mark.parametrize("shape, spacing, dimension, n, digest", CUBIC_DIGESTS,
                         ids=[f"{c[0]['kind']}{c[2]}d-{c[1]:g}" for c in CUBIC_DIGESTS])
def test_the_cubic_lattice_is_unchanged(shape, spacing, dimension, n, digest):
    x, v = layout(shape, spacing, dimension, "cubic")
    assert len(x) == n and hashlib.sha256(x.tobytes()).hexdigest()[:16] == digest
    assert np.all(v == spacing**dimension)


@pytest.mark.parametrize("deck, n, digest", [("taylor_bar_copper_3d.toml", 16848, "98693d104c6facd2"),
                                             ("impact_gsph.toml", 15860, "8562a93646d2ea1a")])
def test_cubic_decks_build_the_particles_of_before(deck, n, digest):
    """Positions, masses and h of a whole deck with lattice = "cubic", as main built them."""
    from gsph_cli.deck import load_deck
    from tests.conftest import DECKS

    p = build_case(load_deck(DECKS / deck, ["bodies.*.lattice=cubic"])).initial_particles()
    blob = b"".join(np.ascontiguousarray(a).tobytes() for a in (p.x, p.m, p.h))
    assert p.n == n and hashlib.sha256(blob).hexdigest()[:16] == digest
