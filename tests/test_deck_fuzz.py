"""Deck fuzzing: random and mutated decks are either accepted (and build) or refused with a
DeckError naming the problem; never any other exception."""

import copy
import math

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from gsph_cli.case import build_case  # noqa: E402
from gsph_cli.deck import DeckError, resolve  # noqa: E402
from gsph_cli.deck.load import apply_override, parse_override  # noqa: E402
from gsph_cli.deck.validate import particle_estimate, parse_toml  # noqa: E402
from tests.conftest import SMALL_SOD  # noqa: E402
from tests.test_deck import SOLID  # noqa: E402

BASES = [parse_toml(SMALL_SOD), parse_toml(SOLID)]

leaf = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-10**30, max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.floats(min_value=-10, max_value=10), max_size=4), st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _paths(v, prefix + (k,))


def _mutate(deck, path, action, value, key):
    node = deck
    for p in path[:-1]:
        node = node[p]
    last = path[-1]
    if action == "delete" and isinstance(node, dict):
        node.pop(last, None)
    elif action == "replace":
        if value is None:
            node.pop(last, None) if isinstance(node, dict) else None
        else:
            node[last] = value
    elif action == "add" and isinstance(node.get(last) if isinstance(node, dict) else None, dict):
        node[last][key] = value


def _accepted_or_refused(deck):
    try:
        resolved = resolve(deck)
    except DeckError as err:
        assert str(err)  # a message
        return
    if sum(particle_estimate(b, resolved["case"]["dimension"]) for b in resolved["bodies"]) > 2e5:
        return  # valid but too big to build in a unit test
    try:
        build_case(resolved).initial_particles()
    except DeckError as err:
        assert str(err)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(base=st.sampled_from(BASES), picks=st.lists(st.tuples(
    st.integers(min_value=0, max_value=10**6), st.sampled_from(["delete", "replace", "add"]), leaf,
    st.text(min_size=1, max_size=8)), min_size=1, max_size=4))
def test_mutated_decks(base, picks):
    deck = copy.deepcopy(base)
    for index, action, value, key in picks:
        paths = [p for p in _paths(deck) if p]
        if not paths:
            break
        _mutate(deck, paths[index % len(paths)], action, value, key)
    if isinstance(deck, dict):
        _accepted_or_refused(deck)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=60))
def test_overrides_of_any_text(text):
    deck = copy.deepcopy(BASES[0])
    try:
        parts, value = parse_override(text)
        apply_override(deck, parts, value)
    except DeckError as err:
        assert str(err)
        return
    _accepted_or_refused(deck)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_random_toml_text(text):
    try:
        deck = parse_toml(text)
    except DeckError as err:
        assert "TOML syntax error" in str(err)
        return
    _accepted_or_refused(deck)


def test_estimate_is_finite_for_the_bases():
    for deck in BASES:
        r = resolve(copy.deepcopy(deck))
        assert all(math.isfinite(particle_estimate(b, r["case"]["dimension"])) for b in r["bodies"])
