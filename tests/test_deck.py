"""Decks: defaults, overrides, the resolved deck, and every kind of bad input.

A bad deck must give one clear line naming the key path and the bad value, exit
code 2, no traceback, and write nothing."""

import subprocess
import sys

import numpy as np
import pytest

from gsph_cli.case import build_case
from gsph_cli.cli import main
from gsph_cli.deck import DeckError, load_deck, resolve, resolved_deck_text
from gsph_cli.deck.validate import parse_toml
from tests.conftest import DECKS, SMALL_SOD


def _errors(text, tmp_path, *overrides):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(DeckError) as info:
        load_deck(path, list(overrides))
    return str(info.value)


def test_defaults_are_filled(small_deck):
    deck = load_deck(small_deck)
    assert deck["scheme"]["cfl"] == 0.3
    assert deck["scheme"]["smoothing_factor"] == 1.2
    assert deck["scheme"]["kind"] == "gsph"
    assert deck["bodies"][0]["velocity"] == [0.0]
    assert deck["output"]["formats"] == ["hdf5", "xdmf", "vtu"]


def test_resolved_deck_round_trips(small_deck):
    deck = load_deck(small_deck)
    text = resolved_deck_text(deck)
    assert text.startswith("# Resolved deck written by gsph")
    assert resolve(parse_toml(text)) == deck


def test_overrides(small_deck):
    deck = load_deck(small_deck, ["scheme.reconstruction=1", "bodies.*.spacing=0.005", "scheme.kernel=m4",
                                  "bodies.1.velocity=[0.5]", 'case.name="renamed"'])
    assert deck["scheme"]["reconstruction"] == 1
    assert [b["spacing"] for b in deck["bodies"]] == [0.005, 0.005]
    assert deck["scheme"]["kernel"] == "m4"
    assert deck["bodies"][1]["velocity"] == [0.5]
    assert deck["case"]["name"] == "renamed"


@pytest.mark.parametrize("override, expected", [
    ("bodies.7.spacing=0.1", "bodies.7: no such entry (the deck has 2)"),
    ("scheme.cfl", "--set expects key.path=value"),
    ("scheme.cfl=2", "scheme.cfl: must be in (0, 1), got 2"),
    ("scheme.neighbour_skin=-0.1", "scheme.neighbour_skin: must be in [0, 1], got -0.1"),
    ("scheme.neighbour_skin=1.5", "scheme.neighbour_skin: must be in [0, 1], got 1.5"),
])
def test_bad_overrides(small_deck, override, expected):
    with pytest.raises(DeckError) as info:
        load_deck(small_deck, [override])
    assert expected in str(info.value)


def _replace(old, new):
    assert old in SMALL_SOD
    return SMALL_SOD.replace(old, new, 1)


BAD_DECKS = [
    # (deck text, expected message fragment)
    (_replace('t_end = 0.05', 't_end = = 0.05'), "TOML syntax error at line 5, column 9"),
    (_replace('kernel = "gaussian"', 'kernal = "gaussian"'), "scheme.kernal: unknown key; did you mean 'kernel'?"),
    (_replace('t_end = 0.05', 't_end = "soon"'), 'case.t_end: must be a number, got "soon" (string)'),
    (_replace('gamma = 1.4', 'gamma = 0.9'), "materials.gas.eos.gamma: must be > 1, got 0.9"),
    (_replace('gamma = 1.4', 'gamma = 1.0'), "materials.gas.eos.gamma: must be > 1, got 1.0"),
    (_replace('density = 1.0', 'density = -1.0'), "bodies.0.density: must be > 0, got -1.0"),
    (_replace('spacing = 0.01', 'spacing = -0.01'), "bodies.0.spacing: must be > 0, got -0.01"),
    (_replace('reconstruction = 2', 'reconstruction = 2\ncfl = 1.5'), "scheme.cfl: must be in (0, 1), got 1.5"),
    (_replace('reconstruction = 2', 'reconstruction = 2\nneighbour_skin = 2.0'),
     "scheme.neighbour_skin: must be in [0, 1], got 2.0"),
    (_replace('reconstruction = 2', 'reconstruction = 2\ncfl = 0.0'), "scheme.cfl: must be in (0, 1), got 0.0"),
    (_replace('reconstruction = 2', 'reconstruction = 3'), "scheme.reconstruction: must be one of 1, 2, got 3"),
    (_replace('reconstruction = 2', 'reconstruction = 2.0'),
     "scheme.reconstruction: must be an integer, got 2.0 (number)"),
    (_replace('kernel = "gaussian"', 'kernel = "cubic"'), 'scheme.kernel: must be one of "gaussian", "m4"'),
    (_replace('kind = "ideal_gas"', 'kind = "ideal_gass"'),
     'materials.gas.eos.kind: must be one of "ideal_gas", "mie_gruneisen", "stiffened_gas", "tillotson", got "ideal_gass"; '
     'did you mean "ideal_gas"?'),
    (_replace('reconstruction = 2', 'reconstruction = 2\nriemann = "hllc"'),
     'scheme.riemann: must be one of "exact", "two_shock", got "hllc"'),
    (_replace('material = "gas"', 'material = "air"'),
     'bodies.0.material: no such material (defined: gas), got "air"'),
    (_replace('dimension = 1\n', ''), "case.dimension: required key is missing"),
    (_replace('name = "sod_small"', 'name = "sod small"'), 'case.name: must be letters, digits'),
    (_replace('min = [-0.6], max = [0.0]', 'min = [-0.6, 0.0], max = [0.0, 1.0]'),
     "bodies.0.shape.min: must have 1 component (case.dimension = 1), got [-0.6, 0.0]"),
    (_replace('pressure = 1.0', ''), "bodies.0.pressure: a gas body needs pressure or internal_energy"),
    (_replace('every = 0.025', 'every = 0.025\nformats = ["xdmf"]'), 'output.formats: xdmf needs hdf5'),
    (_replace('every = 0.025', 'every = 0.025\nformats = ["hdf5", "png"]'),
     'output.formats: must be one of "hdf5", "xdmf", "vtu", got "png"'),
    (_replace('shape = { kind = "box", min = [-0.6], max = [0.0] }', 'shape = { kind = "box", min = [0.0], '
              'max = [-0.6] }'), "bodies.0.shape.max: must exceed shape.min in every component"),
    (SMALL_SOD.replace("[[bodies]]", "[[bodeis]]"), "bodeis: unknown key; did you mean 'bodies'?"),
]


@pytest.mark.parametrize("text, expected", BAD_DECKS, ids=[e[:40] for _, e in BAD_DECKS])
def test_bad_deck_is_refused_by_name(text, expected, tmp_path):
    assert expected in _errors(text, tmp_path)


@pytest.mark.parametrize("text, expected", BAD_DECKS, ids=[e[:40] for _, e in BAD_DECKS])
def test_bad_deck_cli_exit_2_writes_nothing(text, expected, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert expected in " ".join(err.split())
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_every_problem_is_reported(tmp_path):
    text = _replace('gamma = 1.4', 'gamma = 0.5').replace('density = 1.0', 'density = 0.0')
    msg = _errors(text, tmp_path)
    assert "materials.gas.eos.gamma: must be > 1, got 0.5" in msg
    assert "bodies.0.density: must be > 0, got 0.0" in msg


def test_missing_deck_file(tmp_path, capsys):
    assert main(["check", str(tmp_path / "nope.toml")]) == 2
    assert "cannot read the deck" in capsys.readouterr().err


def test_unwritable_output_folder_is_refused_before_computing(small_deck, tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    assert main(["run", "--quiet", "--out", str(blocker / "sub"), str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert "output folder" in err and "Traceback" not in err


def test_console_script_gives_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(_replace('gamma = 1.4', 'gamma = 0.9'))
    proc = subprocess.run([sys.executable, "-m", "gsph_cli.cli", "check", str(path)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert "materials.gas.eos.gamma: must be > 1, got 0.9" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_check_describes_the_case(small_deck, capsys):
    assert main(["check", str(small_deck)]) == 0
    out = capsys.readouterr().out
    assert "deck OK" in out and "120 particles" in out


SOLID = """
[case]
name = "solid"
dimension = 2
t_end = 1e-6
[scheme]
kernel = "m4"
[materials.iron]
density = 7850.0
eos = { kind = "mie_gruneisen", c0 = 3630.0, s = 1.8, gamma0 = 1.81 }
strength = { kind = "von_mises", shear_modulus = 80e9, yield_stress = 0.6e9 }
[[bodies]]
material = "iron"
shape = { kind = "box", min = [0.0, 0.0], max = [1e-3, 1e-3] }
spacing = 1e-4
"""


def test_solid_defaults(tmp_path):
    path = tmp_path / "solid.toml"
    path.write_text(SOLID)
    deck = load_deck(path)
    assert deck["scheme"]["riemann"] == "two_shock"  # derived: not every material is a gas
    assert deck["scheme"]["deviatoric_kernel"] == "m4"
    assert deck["bodies"][0]["density"] == 7850.0  # the material's reference density
    assert deck["materials"]["iron"]["strength"]["hardening"] == 0.0
    assert deck["scheme"]["neighbour_skin"] == 0.1  # derived: every material has strength
    assert load_deck(path, ["scheme.neighbour_skin=0"])["scheme"]["neighbour_skin"] == 0.0


def test_gases_search_every_step(small_deck):
    assert load_deck(small_deck)["scheme"]["neighbour_skin"] == 0.0


BAD_SOLIDS = [
    (SOLID.replace('kernel = "m4"', 'kernel = "m4"\nriemann = "exact"'),
     'scheme.riemann: the exact solver takes only the eos kinds "ideal_gas"; material "iron" has eos "mie_gruneisen"'),
    (SOLID.replace('density = 7850.0\n', ''), "materials.iron.density: the mie_gruneisen EOS needs the reference"),
    (SOLID.replace('kernel = "m4"', 'kernel = "m4"\ndeviatoric_kernel = "gaussian"'),
     "scheme.deviatoric_kernel: must have the same support radius as scheme.kernel"),
    (SOLID.replace('yield_stress = 0.6e9', 'yield_stress = -1.0'),
     "materials.iron.strength.yield_stress: must be > 0, got -1.0"),
    (SOLID.replace('kind = "von_mises"', 'kind = "tresca"'),
     'materials.iron.strength.kind: must be one of "elastic", "von_mises", "johnson_cook", got "tresca"'),
    (SMALL_SOD.replace('eos = { kind = "ideal_gas", gamma = 1.4 }',
                       'eos = { kind = "ideal_gas", gamma = 1.4 }\nstrength = { kind = "elastic", shear_modulus = 1.0 }'),
     "materials.gas.strength: a gas (ideal_gas) has no strength"),
]


@pytest.mark.parametrize("text, expected", BAD_SOLIDS, ids=[e[:40] for _, e in BAD_SOLIDS])
def test_bad_solid_deck(text, expected, tmp_path):
    assert expected in _errors(text, tmp_path)


def test_cylinder_lattice_and_its_rules(tmp_path):
    from gsph_cli.case import lattice_points

    pts = lattice_points({"kind": "cylinder", "base": [1.0, 0.0, 0.0], "axis": [0.0, 0.0, 2.0],
                          "radius": 3.2e-3, "length": 32.4e-3}, 0.4e-3, 3)
    assert np.allclose(pts[:, 2].min(), 0.2e-3) and np.allclose(pts[:, 2].max(), 32.2e-3)
    assert np.hypot(pts[:, 0] - 1.0, pts[:, 1]).max() < 3.2e-3
    assert len(pts) == 81 * 208  # 81 layers of the 208 lattice cells inside the disc
    text = SOLID.replace('shape = { kind = "box", min = [0.0, 0.0], max = [1e-3, 1e-3] }',
                         'shape = { kind = "cylinder", base = [0.0, 0.0], axis = [0.0, 1.0], radius = 1e-3, '
                         'length = 2e-3 }')
    assert "bodies.0.shape.kind: a cylinder needs case.dimension = 3" in _errors(text, tmp_path)


HARDENING = [
    (SMALL_SOD.replace('kind = "ideal_gas"', 'kind = ["ideal_gas"]'), 'materials.gas.eos.kind: must be one of'),
    (SMALL_SOD.replace("spacing = 0.01", "spacing = 1" + "0" * 400, 1), "bodies.0.spacing: must be a finite number"),
    (SMALL_SOD.replace("min = [-0.6]", "min = [-1" + "0" * 400 + "]"), "bodies.0.shape.min: must be an array of"),
    (SMALL_SOD.replace('dir = "out"', 'dir = ""'), "output.dir: must name a folder"),
    (SMALL_SOD.replace('dir = "out"', 'dir = "a\\u0000b"'), "output.dir: must not contain a NUL character"),
    (SMALL_SOD.replace("every = 0.025", "every = 1e-12"), "output.every: would write 5e+10 snapshots"),
    (SMALL_SOD.replace("spacing = 0.01", "spacing = 1e-9", 1), "the bodies would hold about 6e+08 particles"),
]


@pytest.mark.parametrize("text, expected", HARDENING, ids=[e[:30] for _, e in HARDENING])
def test_hostile_values_are_refused_cleanly(text, expected, tmp_path):
    assert expected in _errors(text, tmp_path)


def test_bad_override_index_is_refused(small_deck):
    with pytest.raises(DeckError) as info:
        load_deck(small_deck, ["bodies.\u00b2.spacing=0.1"])
    assert "no such entry" in str(info.value)


@pytest.mark.parametrize("text, expected", [
    (SOLID.replace('shape = { kind = "box", min = [0.0, 0.0], max = [1e-3, 1e-3] }',
                   'shape = { kind = "sphere", centre = [0.0, 0.0], radius = 0.7e-4 }\nlattice = "cubic"'),
     "bodies.0.spacing: no lattice cell centre falls inside the shape"),  # a fitted disc always holds 4
    (SOLID + SOLID[SOLID.index("[[bodies]]"):], "bodies.1.shape: overlaps bodies.0"),
])
def test_bodies_that_cannot_be_built_are_refused(text, expected, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    assert expected in capsys.readouterr().err


def test_run_never_overwrites_its_own_deck(small_deck, tmp_path, capsys):
    folder = tmp_path / "case"
    folder.mkdir()
    deck = folder / "deck.toml"
    deck.write_text(small_deck.read_text())
    before = deck.read_text()
    assert main(["run", "--quiet", "--overwrite", "--out", str(folder), str(deck)]) == 2
    assert "where the run would write its resolved deck" in capsys.readouterr().err
    assert deck.read_text() == before


def test_carve_replaces_what_earlier_bodies_hold_inside(tmp_path):
    text = SOLID + SOLID[SOLID.index("[[bodies]]"):].replace(
        'shape = { kind = "box", min = [0.0, 0.0], max = [1e-3, 1e-3] }',
        'shape = { kind = "sphere", centre = [5e-4, 5e-4], radius = 2e-4 }\ncarve = true\nvelocity = [1.0, 0.0]')
    path = tmp_path / "carve.toml"
    path.write_text(text)

    p = build_case(load_deck(path)).initial_particles()
    assert p.n == 100  # the 12 disc particles replaced the 12 box particles inside the disc
    assert np.sum(p.body == 1) == 12 and np.all(p.v[p.body == 1, 0] == 1.0)


NEW_KEYS = [
    ("case.dt_min_fraction=1.5", "case.dt_min_fraction: must be in (0, 1), got 1.5"),
    ("case.domain={min=[0.0, 1.0], max=[2.0, 3.0]}", "case.domain.min: must have 1 component"),
    ("case.domain={min=[1.0], max=[0.0]}", "case.domain.max: must exceed case.domain.min"),
    ("scheme.rate_limit=-1", "scheme.rate_limit: must be >= 0, got -1"),
    ("scheme.av_alpha=-1", "scheme.av_alpha: must be >= 0, got -1"),
    ("scheme.av_beta=true", "scheme.av_beta: must be a number, got true"),
    ("scheme.kind=sph", 'scheme.kind: must be one of "gsph", "avsph", "tlsph", got "sph"'),
    ("bodies.1.carve=1", "bodies.1.carve: must be true or false, got 1"),
    ("periodic=[{axis=1, min=0.0, max=1.0}]", "periodic.0.axis: must be below case.dimension = 1, got 1"),
    ("periodic=[{axis=0, min=1.0, max=0.0}]", "periodic.0.max: must exceed periodic.0.min"),
    ("walls=[{point=[0.0], normal=[0.0]}]", "walls.0.normal: must not be the zero vector"),
    ("walls=[{point=[0.0, 0.0], normal=[1.0]}]", "walls.0.point: must have 1 component"),
    ("scheme.time_integration=rk4", 'scheme.time_integration: must be one of "euler", "hancock", got "rk4"'),
    ("bodies.0.velocity_field={kind=\"sine\", amplitude=[1.0, 0.0], axis=0, wavelength=1.0}",
     "bodies.0.velocity_field.amplitude: must have 1 component"),
    ("bodies.0.velocity_field={kind=\"sine\", amplitude=[1.0], axis=1, wavelength=1.0}",
     "bodies.0.velocity_field.axis: must be below case.dimension = 1, got 1"),
    ("bodies.0.velocity_field={kind=\"sine\", amplitude=[1.0], axis=0, wavelength=0.0}",
     "bodies.0.velocity_field.wavelength: must be > 0, got 0.0"),
    ("bodies.0.velocity_field={kind=\"sine\", amplitude=[1.0], axis=0}",
     "bodies.0.velocity_field.wavelength: required key is missing"),
    ("bodies.0.velocity_field={kind=\"swirl\"}", 'bodies.0.velocity_field.kind: must be one of "sine", "rotation"'),
    ("bodies.0.velocity_field={kind=\"rotation\", centre=[0.0], omega=[0.0, 0.0, 1.0]}",
     "bodies.0.velocity_field.kind: a rotation needs case.dimension 2 or 3, got dimension 1"),
    ("bodies.1.clip={min=[0.0, 1.0]}", "bodies.1.clip.min: must have 1 component"),
    ("bodies.1.clip={max=[true]}", "bodies.1.clip.max: must be an array of finite numbers"),
    ("bodies.1.clip={min=[0.3], max=[0.1]}", "bodies.1.clip.max: must exceed clip.min in every component"),
    ("bodies.1.clip={low=[0.0]}", "bodies.1.clip.low: unknown key"),
    ("bodies.1.clip={min=[0.7]}", "bodies.1.clip: keeps none of the body's lattice points"),
]


def test_velocity_fields(tmp_path):
    """A sine mode along an axis and a rigid rotation, added to the body's velocity."""
    deck = tmp_path / "field.toml"
    deck.write_text(SMALL_SOD.replace("dimension = 1", "dimension = 2")
                    .replace("min = [-0.6], max = [0.0]", "min = [-0.6, 0.0], max = [0.0, 0.1]")
                    .replace("min = [0.0], max = [0.6]", "min = [0.0, 0.0], max = [0.6, 0.1]")
                    .replace("pressure = 1.0", "pressure = 1.0\nvelocity = [0.5, 0.0]\n"
                             "velocity_field = { kind = \"sine\", amplitude = [0.0, 2.0], axis = 0, "
                             "wavelength = 0.4, phase = 0.25 }")
                    .replace("pressure = 0.1", "pressure = 0.1\n"
                             "velocity_field = { kind = \"rotation\", centre = [0.3, 0.05], omega = [0.0, 0.0, 3.0] }"))
    from gsph_cli.case import build_case

    case = build_case(load_deck(deck))
    p = case.initial_particles()
    left, right = p.body == 0, p.body == 1
    x = p.x[left]
    assert np.allclose(p.v[left, 0], 0.5)
    assert np.allclose(p.v[left, 1], 2.0 * np.sin(2 * np.pi * x[:, 0] / 0.4 + 0.25))
    rel = p.x[right] - [0.3, 0.05]
    assert np.allclose(p.v[right, 0], -3.0 * rel[:, 1]) and np.allclose(p.v[right, 1], 3.0 * rel[:, 0])
    with pytest.raises(DeckError, match="in 2D only wz may be non-zero"):
        load_deck(deck, ['bodies.1.velocity_field.omega=[1.0, 0.0, 3.0]'])


@pytest.mark.parametrize("override, expected", NEW_KEYS, ids=[o for o, _ in NEW_KEYS])
def test_bad_values_of_every_key(small_deck, override, expected, capsys):
    assert main(["check", "--set", override, str(small_deck)]) == 2
    err = capsys.readouterr().err
    assert expected in " ".join(err.split()) and "Traceback" not in err


@pytest.mark.parametrize("lattice", ["cubic", "fitted"])
def test_clip_keeps_a_quarter_whose_mirrors_are_the_rest_of_the_cylinder(tmp_path, lattice):
    """bodies.<i>.clip keeps the lattice points in its box. Both lattices of a cylinder are
    mirror symmetric about the planes x = 0 and y = 0 through its axis with no particle on
    them (cubic: cell centres at +-(k + 1/2) dx; fitted: rings of a multiple of 4 particles
    at half-step angles), so the quarter x, y > 0 mirrored across x = 0, y = 0 and both is the
    full body: positions (bitwise on the cubic lattice, to round-off on the fitted one, whose
    angles go through cos and sin), masses and velocities."""
    from gsph_cli.case import build_case

    deck = (DECKS / "taylor_bar_copper_3d.toml").read_text().replace('every = 10e-6', 'every = 0.0')
    path = tmp_path / "bar.toml"
    path.write_text(deck)
    sets = [f"bodies.0.lattice={lattice}"]
    full = build_case(load_deck(path, sets)).initial_particles()
    quarter = build_case(load_deck(path, sets + ["bodies.0.clip={min=[0.0, 0.0, 0.0]}"])).initial_particles()
    assert np.all(quarter.x[:, :2] > 0.1e-3) and 4 * quarter.n == full.n
    mirrors = np.concatenate([quarter.x * s for s in ([1, 1, 1], [-1, 1, 1], [1, -1, 1], [-1, -1, 1])])
    a, b = np.lexsort(np.round(mirrors / 1e-9).T[::-1]), np.lexsort(np.round(full.x / 1e-9).T[::-1])
    np.testing.assert_allclose(mirrors[a], full.x[b], rtol=0, atol=0 if lattice == "cubic" else 1e-15)
    np.testing.assert_array_equal(np.tile(quarter.m, 4)[a], full.m[b])
    assert np.array_equal(quarter.v, full.v[:quarter.n])
    half = build_case(load_deck(path, sets + ["bodies.0.clip={max=[1.0, 0.0, 1.0]}"])).initial_particles()
    assert 2 * half.n == full.n and np.all(half.x[:, 1] < 0.0)
