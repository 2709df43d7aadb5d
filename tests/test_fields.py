"""The field registry (core.fields) against the code that reads it: every Particles field has
one row, the rollback of a rejected step restores exactly the evolved ones, and the
snapshot holds every field under its registered name. Also: no jitted kernel called from
Python takes more than 10 arguments (the groups of core.state)."""

import importlib
import inspect
import pkgutil
from dataclasses import fields

import numpy as np
import pytest

import gsph_cli.core
from gsph_cli.case import build_case
from gsph_cli.core.fields import EVOLVED, EXTENDED, FIELDS, evolved
from gsph_cli.core.state import Particles
from gsph_cli.deck import load_deck
from gsph_cli.runner.simulation import snapshot_fields
from tests.conftest import DECKS

GHOST_KINDS = {"scalar", "vector", "position", "gradient", "deviator"}


def test_every_particle_field_has_one_row():
    assert sorted(f.name for f in FIELDS) == sorted(f.name for f in fields(Particles))
    assert len({f.snapshot for f in FIELDS}) == len(FIELDS)
    assert set(EXTENDED.values()) <= GHOST_KINDS
    case = build_case(load_deck(DECKS / "taylor_bar_gsph.toml", ["bodies.*.spacing=1e-3"]))
    p = case.initial_particles()
    for f in FIELDS:
        a = getattr(p, f.name)
        assert a.dtype == f.dtype, f.name
        assert a.shape[1:] == {"vector": (p.dimension,), "tensor": (3, 3)}.get(f.shape, ()), f.name


@pytest.mark.parametrize("strength", [False, True])
def test_snapshot_holds_every_registered_field(strength):
    deck = "taylor_bar_gsph.toml" if strength else "sod.toml"
    case = build_case(load_deck(DECKS / deck, ["bodies.*.spacing=0.01" if not strength else
                                               "bodies.*.spacing=1e-3"]))
    p = case.initial_particles()
    x, out = snapshot_fields(p, case.materials.any_strength)
    assert x is p.x
    expected = [f.snapshot for f in FIELDS if f.name != "x" and (strength or not f.strength)]
    assert [f.name for f in out] == expected
    by_name = {f.snapshot: f.name for f in FIELDS}
    for f in out:
        data = getattr(p, by_name[f.name])
        assert np.array_equal(f.data[:, :p.dimension] if f.data.ndim == 2 else f.data, data), f.name


@pytest.mark.parametrize("deck", ["taylor_bar_gsph_order2.toml", "taylor_bar_avsph_11.toml"])
def test_rollback_of_the_evolved_fields_repeats_the_step_bit_for_bit(deck):
    """What the runner does with a rejected step: restore the evolved fields, refresh P and c,
    step again. If a field the step changes were missing from EVOLVED, the repeated step
    would start from a spoiled state and differ from a twin that stepped once."""
    case = build_case(load_deck(DECKS / deck, ["bodies.*.spacing=0.5e-3"]))

    def stepped():
        p = case.initial_particles()
        stepper = case.stepper(p)
        stepper.refresh_eos()
        for _ in range(3):
            stepper.step(stepper.stable_dt())
        return p, stepper

    p, stepper = stepped()
    twin, twin_stepper = stepped()
    dt = stepper.stable_dt()
    good = {name: getattr(p, name).copy() for name in EVOLVED}
    stepper.step(dt)
    changed = [f.name for f in fields(Particles) if not np.array_equal(getattr(p, f.name), getattr(twin, f.name))]
    assert set(changed) <= set(EVOLVED) | {"p", "c"}  # P and c follow from the EOS
    assert {"x", "v", "rho", "e", "tau", "eps_p", "w_p"} <= set(changed)
    for name, saved in good.items():
        np.copyto(getattr(p, name), saved)
    stepper.refresh_eos()
    stepper.step(dt)
    twin_stepper.step(dt)
    for f in fields(Particles):
        assert np.array_equal(getattr(p, f.name), getattr(twin, f.name)), f.name


@pytest.mark.parametrize("kind", ["gsph", "avsph"])
def test_a_step_without_strength_leaves_the_strength_fields_alone(kind):
    """The rollback keeps only evolved(False) when no material has strength."""
    case = build_case(load_deck(DECKS / "sod.toml", ["bodies.*.spacing=0.02", f"scheme.kind={kind}"]))
    p = case.initial_particles()
    stepper = case.stepper(p)
    stepper.refresh_eos()
    before = {name: getattr(p, name).copy() for name in EVOLVED}
    for _ in range(3):
        stepper.step(stepper.stable_dt())
    changed = {name for name in EVOLVED if not np.array_equal(getattr(p, name), before[name])}
    assert changed <= set(evolved(False)) < set(EVOLVED)


def _kernels():
    from numba.core.registry import CPUDispatcher

    for m in pkgutil.iter_modules(gsph_cli.core.__path__):
        mod = importlib.import_module(f"gsph_cli.core.{m.name}")
        for name, f in vars(mod).items():
            if isinstance(f, CPUDispatcher) and f.__module__ == mod.__name__ \
                    and f.targetoptions.get("inline", "never") == "never":
                yield f"{m.name}.{name}", len(inspect.signature(f.py_func).parameters)


def test_no_core_kernel_takes_more_than_ten_arguments():
    """The kernels called from Python take their arrays in groups (State, Pairs, Materials,
    the schemes' work arrays), so that a new field or material parameter changes no signature."""
    wide = {name: count for name, count in _kernels() if count > 10}
    assert not wide
