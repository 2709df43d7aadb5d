"""Deck fuzzing: random and mutated decks are either accepted (and build) or refused with a
DeckError naming the problem; never any other exception."""

import copy
import math
import os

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


# -- hostile and careless input, through the command line: exit 2, the key named, no traceback --

WIDE_2D = ["--set", "case.dimension=2", "--set", "bodies.0.shape={kind='box', min=[0, 0], max=[1, 1]}",
           "--set", "bodies.1.shape={kind='box', min=[2, 0], max=[3, 1]}", "--set", "bodies.*.velocity=[0, 0]"]

HOSTILE_OVERRIDES = {  # --set arguments -> what the refusal must say
    "markup in a name": (["--set", 'case.name="[/x]"'], 'case.name: must be letters, digits'),
    "markup-like value kept": (["--set", "bodies.0.velocity=[nan]"], "got [nan]"),
    "array-of-tables text kept": (["--set", "bodies=1"], "([[bodies]])"),
    "1000-part key": (["--set", ".".join(["a"] * 1000) + "=1"], "more than 32 parts"),
    "1000-deep value": (["--set", "a=" + "[" * 1000 + "]" * 1000], "nests more than 32 deep"),
    "4400-digit integer": (["--set", "scheme.cfl=" + "1" * 4400], "scheme.cfl"),
    "2D spacing 1e300": (WIDE_2D + ["--set", "bodies.*.spacing=1e300"], "bodies.0.spacing"),
    "2D spacing 1e-170": (WIDE_2D + ["--set", "bodies.*.spacing=1e-170"], "outside floating point"),
    "first dt of 0": (["--set", "bodies.*.velocity=[1e308]", "--set", "bodies.*.pressure=1e308"],
                      "the first time step would be 0 s"),
    "wall normal overflowing to zero": (["--set", "walls=[{point=[-0.7], normal=[1e-320]}, "
                                                  "{point=[0.0], normal=[-1e300]}]"], "walls.1: bodies.1 lies"),
    "infinite wall normal": (["--set", "walls=[{point=[-0.7], normal=[inf]}]"], "walls.0.normal: must be an array of finite numbers"),
    "smoothing_factor 1e300": (["--set", "scheme.smoothing_factor=1e300"], "scheme.smoothing_factor: must be at most"),
    "bodies behind a wall": (["--set", "walls=[{point=[-0.5], normal=[1.0]}]"], "walls.0: bodies.0 lies"),
    "walls facing away": (["--set", "walls=[{point=[0.7], normal=[1.0]}, {point=[-0.7], normal=[-1.0]}]"],
                          "walls.0: bodies.0 lies"),
    "no output format": (["--set", "output.formats=[]"], "output.formats: must name at least one format"),
    "carve empties a body": (["--set", "bodies.1.carve=true", "--set", "bodies.1.shape.min=[-0.6]"],
                             "bodies.1.carve: removes every particle of bodies.0"),
    "cfl 1e-320": (["--set", "scheme.cfl=1e-320"], "scheme.cfl: must be at least"),
    "overlapping bodies": (["--set", "bodies.1.shape.min=[-0.1]"], "bodies.1.shape: overlaps bodies.0"),
    "no lattice point": (["--set", "bodies.0.spacing=5.0"], "bodies.0.spacing"),
}


def _check_refused(args, words, capsys):
    from gsph_cli.cli import main

    code = main(["check", *args])
    err = capsys.readouterr().err
    assert code == 2 and words in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("case", sorted(HOSTILE_OVERRIDES))
def test_hostile_overrides_are_refused_by_key(case, small_deck, capsys):
    args, words = HOSTILE_OVERRIDES[case]
    err = _check_refused([*args, str(small_deck)], words, capsys)
    assert str(small_deck) in err  # every message names the deck


HOSTILE_FILES = {  # file contents (bytes), or a special file -> what the refusal must say
    "not UTF-8": (b"\xff\xfe[case]\n", "not UTF-8 text (byte 0xff at offset 0)"),
    "nested 1000 deep": (b"a = " + b"[" * 1000 + b"]" * 1000 + b"\n", "nested too deeply"),
    "tables nested 40 deep": (b"a = " + b"{b = " * 40 + b"1" + b"}" * 40 + b"\n", "nest more than 32 deep"),
    "4400-digit integer": (b"a = " + b"1" * 4400 + b"\n", "Exceeds the limit (4300 digits)"),
    "/dev/zero": ("/dev/zero", "not a regular file"),
    "a FIFO": ("fifo", "not a regular file"),
    "a folder": ("folder", "Is a directory"),
}


def _hostile_file(kind, tmp_path):
    content, _ = HOSTILE_FILES[kind]
    if content == "/dev/zero":
        return "/dev/zero"
    path = tmp_path / "hostile.toml"
    if content == "fifo":
        os.mkfifo(path)
    elif content == "folder":
        path.mkdir()
    else:
        path.write_bytes(content)
    return str(path)


@pytest.mark.parametrize("kind", sorted(HOSTILE_FILES))
def test_hostile_deck_files_are_refused(kind, tmp_path, capsys):
    _check_refused([_hostile_file(kind, tmp_path)], HOSTILE_FILES[kind][1], capsys)


@pytest.mark.parametrize("kind", sorted(HOSTILE_FILES))
def test_hostile_sweep_files_are_refused(kind, tmp_path, capsys):
    from gsph_cli.cli import main

    code = main(["sweep", "--list", _hostile_file(kind, tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and HOSTILE_FILES[kind][1] in err and "Traceback" not in err, err


def test_sweep_messages_keep_their_brackets(tmp_path, capsys):
    from gsph_cli.cli import main

    (tmp_path / "base.toml").write_text(SMALL_SOD)
    path = tmp_path / "s.toml"
    path.write_text('[sweep]\nname = "k"\ndeck = "base.toml"\n[metrics]\nkind = "riemann"\nwindow = [1.0, 0.0]\n')
    assert main(["sweep", "--list", str(path)]) == 2
    assert "must be [lower, upper] with lower < upper, got [1.0, 0.0]" in capsys.readouterr().err
