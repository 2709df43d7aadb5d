"""The material registries (gsph_cli.materials): every registered kind is in the hand-written
dispatch, the codes, rows, schema and material table follow from the kinds' declarations."""

import math

import numpy as np
import pytest

from gsph_cli import materials
from gsph_cli.case import material_table
from gsph_cli.cli import main
from gsph_cli.deck import DeckError, load_deck
from gsph_cli.deck.schema import MATERIAL
from gsph_cli.materials import EOS_KINDS, EOS_MODULES, N_EOS_PARAMETERS, N_STRENGTH_PARAMETERS, STRENGTH_KINDS, \
    STRENGTH_MODULES
from gsph_cli.physics.eos import (eos_energy_from_pressure, eos_is_gas, eos_pressure, eos_reference_density,
                                  eos_shock_parameters, eos_sound_speed)
from gsph_cli.physics.plasticity import plastic_return

# A sample deck table of every registered kind (a new kind must add one: the tests below then
# check that the dispatch knows it).
EOS_SAMPLES = {
    "ideal_gas": {"gamma": 1.4},
    "mie_gruneisen": {"density": 7850.0, "c0": 3630.0, "s": 1.8, "gamma0": 1.81},
    "stiffened_gas": {"density": 2785.0, "c0": 5328.0, "gamma": 2.0, "s": 1.338},
    "tillotson": {"density": 2700.0, "A": 75.2e9, "B": 65e9, "E0": 5e6, "E_iv": 3e6, "E_cv": 13.9e6, "a": 0.5,
                  "b": 1.63, "alpha": 5.0, "beta": 5.0, "s": 1.445},
}
STRENGTH_SAMPLES = {
    "none": None,
    "elastic": {"shear_modulus": 80e9},
    "von_mises": {"shear_modulus": 80e9, "yield_stress": 0.6e9, "hardening": 1e9},
    "johnson_cook": {"shear_modulus": 45e9, "A": 90e6, "B": 292e6, "n": 0.31, "C": 0.025, "m": 1.09,
                     "melt_temperature": 1356.0, "room_temperature": 293.0, "specific_heat": 383.0,
                     "reference_strain_rate": 1.0, "taylor_quinney": 0.9},
}


def eos_row(name):
    par = np.zeros(N_EOS_PARAMETERS)
    row = [EOS_SAMPLES[name][key] for key in EOS_KINDS[name].row]
    par[:len(row)] = row
    return par


def test_every_kind_has_a_sample():
    assert set(EOS_SAMPLES) == set(EOS_KINDS)
    assert set(STRENGTH_SAMPLES) == set(STRENGTH_KINDS)


def test_codes_unique_and_rows_fit():
    assert len({k.code for k in EOS_KINDS.values()}) == len(EOS_KINDS)
    assert len({k.code for k in STRENGTH_KINDS.values()}) == len(STRENGTH_KINDS)
    assert set(EOS_MODULES) == {k.code for k in EOS_KINDS.values()}
    assert set(STRENGTH_MODULES) == {k.code for k in STRENGTH_KINDS.values()}
    assert N_EOS_PARAMETERS == max(len(k.row) for k in EOS_KINDS.values())
    assert N_STRENGTH_PARAMETERS == max(len(k.row) for k in STRENGTH_KINDS.values())
    for kind in EOS_KINDS.values():
        assert set(kind.row) <= set(kind.section.keys) | {"density"}
        assert set(kind.riemann) <= {"exact", "two_shock"} and kind.riemann
        if "exact" in kind.riemann:  # the exact solver reads par[0] as gamma (core/hydro.py)
            assert kind.row[0] == "gamma"
    for kind in STRENGTH_KINDS.values():
        if kind.section is not None:
            assert "shear_modulus" in kind.section.keys
            assert set(kind.row) <= set(kind.section.keys)


@pytest.mark.parametrize("name", sorted(EOS_SAMPLES))
def test_every_eos_kind_is_in_the_dispatch(name):
    kind, module = EOS_KINDS[name], EOS_MODULES[EOS_KINDS[name].code]
    par = eos_row(name)
    rho0 = EOS_SAMPLES[name].get("density", 1.0)
    for rho, e in ((rho0, 1e5), (1.1 * rho0, 3e5), (0.9 * rho0, 2e4)):
        p = eos_pressure(kind.code, par, rho, e)
        assert math.isfinite(p) and p == module.pressure(par, rho, e)
        c = eos_sound_speed(kind.code, par, rho, e, p)
        assert math.isfinite(c) and c == module.sound_speed(par, rho, e, p)
        back = eos_energy_from_pressure(kind.code, par, rho, p)
        assert math.isfinite(back) and back == module.energy(par, rho, p)
        shock = eos_shock_parameters(kind.code, par, rho, p, c)
        assert all(map(math.isfinite, shock)) and shock == module.shock_parameters(par, rho, p, c)
    assert eos_reference_density(kind.code, par) == module.reference_density(par)
    assert eos_is_gas(kind.code) == kind.gas
    assert materials.GAS_CODES.count(kind.code) == int(kind.gas)


@pytest.mark.parametrize("name", sorted(STRENGTH_SAMPLES))
def test_every_strength_kind_is_in_the_dispatch(name):
    kind, module = STRENGTH_KINDS[name], STRENGTH_MODULES[STRENGTH_KINDS[name].code]
    sample = STRENGTH_SAMPLES[name] or {}
    par = np.zeros(N_STRENGTH_PARAMETERS)
    par[:len(kind.row)] = [sample[key] for key in kind.row]
    g = sample.get("shear_modulus", 0.0)
    tau_a, tau_b = np.zeros((3, 3)), np.zeros((3, 3))
    tau_a[0, 1] = tau_a[1, 0] = tau_b[0, 1] = tau_b[1, 0] = 2e9  # well past any sample's yield
    got = plastic_return(kind.code, par, g, tau_a, 0.01, 10.0, 7850.0, 1e-8)
    assert all(map(math.isfinite, got)) and got == module.return_map(par, g, tau_b, 0.01, 10.0, 7850.0, 1e-8)
    assert np.array_equal(tau_a, tau_b)
    unknown = plastic_return(99, par, g, tau_a, 0.01, 10.0, 7850.0, 1e-8)
    assert all(map(math.isnan, unknown))


def test_schema_variants_are_the_registry():
    assert MATERIAL.keys["eos"].kinds == {name: k.section for name, k in EOS_KINDS.items()}
    assert MATERIAL.keys["strength"].kinds == {name: k.section for name, k in STRENGTH_KINDS.items()
                                               if k.section is not None}


def test_material_table_rows_follow_the_declared_layouts():
    decks = {}
    for e in ("ideal_gas", "tillotson"):
        for s in STRENGTH_SAMPLES:
            if e == "ideal_gas" and s != "none":
                continue
            spec = {"eos": {"kind": e, **{k: v for k, v in EOS_SAMPLES[e].items() if k != "density"}}}
            if "density" in EOS_SAMPLES[e]:
                spec["density"] = EOS_SAMPLES[e]["density"]
            if STRENGTH_SAMPLES[s] is not None:
                spec["strength"] = {"kind": s, **STRENGTH_SAMPLES[s]}
            decks[f"{e}-{s}"] = spec
    table = material_table(decks)
    for k, name in enumerate(table.names):
        e, s = name.split("-")
        assert table.eos[k] == EOS_KINDS[e].code
        assert np.array_equal(table.par[k, :len(EOS_KINDS[e].row)], [EOS_SAMPLES[e][key] for key in EOS_KINDS[e].row])
        assert np.all(table.par[k, len(EOS_KINDS[e].row):] == 0.0)
        assert table.strength[k] == STRENGTH_KINDS[s].code
        sample = STRENGTH_SAMPLES[s] or {}
        assert np.array_equal(table.strength_par[k, :len(STRENGTH_KINDS[s].row)],
                              [sample[key] for key in STRENGTH_KINDS[s].row])
        assert table.shear_modulus[k] == sample.get("shear_modulus", 0.0)


TILLOTSON_BAR = """
[case]
name = "bar"
dimension = 2
t_end = 1e-6
[scheme]
riemann = "{riemann}"
[materials.al]
density = 2700.0
eos = {{ kind = "tillotson", A = 75.2e9, B = 65e9, E0 = 5e6, E_iv = 3e6, E_cv = {e_cv}, a = 0.5, b = 1.63, alpha = 5.0, beta = 5.0, s = 1.445 }}
strength = {{ kind = "johnson_cook", shear_modulus = 27e9, A = 0.3e9, B = 0.1e9, n = 0.5, melt_temperature = {t_melt}, specific_heat = 900.0 }}
[[bodies]]
material = "al"
shape = {{ kind = "box", min = [0.0, 0.0], max = [1e-3, 1e-3] }}
spacing = 1e-4
"""


@pytest.mark.parametrize("values, expected", [
    (dict(riemann="two_shock", e_cv=2e6, t_melt=900.0),
     "materials.al.eos.E_cv: must exceed E_iv = 3000000.0 (the blend runs from E_iv to E_cv), got 2000000.0"),
    (dict(riemann="two_shock", e_cv=13.9e6, t_melt=250.0),
     "materials.al.strength.melt_temperature: must exceed room_temperature = 293.0, got 250.0"),
    (dict(riemann="exact", e_cv=13.9e6, t_melt=900.0),
     'scheme.riemann: the exact solver takes only the eos kinds "ideal_gas"; material "al" has eos "tillotson"'),
])
def test_kind_rules_name_the_key(values, expected, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(TILLOTSON_BAR.format(**values))
    with pytest.raises(DeckError) as info:
        load_deck(path)
    assert expected in str(info.value)
    assert main(["check", str(path)]) == 2


def test_good_kinds_resolve(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(TILLOTSON_BAR.format(riemann="two_shock", e_cv=13.9e6, t_melt=900.0))
    deck = load_deck(path)
    strength = deck["materials"]["al"]["strength"]
    assert (strength["C"], strength["m"], strength["room_temperature"], strength["reference_strain_rate"],
            strength["taylor_quinney"]) == (0.0, 1.0, 293.0, 1.0, 0.9)
