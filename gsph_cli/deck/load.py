"""Reading a deck file, applying command-line overrides, writing the resolved deck."""

import copy
import datetime
import json
import tomllib
from pathlib import Path

import tomli_w

from gsph_cli import __version__
from gsph_cli.deck.validate import MAX_DEPTH, DeckError, DeckIssue, depth_issue, parse_toml, read_text_file, resolve


def parse_override(text: str) -> tuple[list[str], object]:
    """'scheme.reconstruction=1' -> (['scheme', 'reconstruction'], 1).

    The value is read as a TOML value (numbers, booleans, arrays, quoted strings);
    anything that is not valid TOML is taken as a bare string (kind=avsph)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise DeckError([DeckIssue("", f"--set expects key.path=value, got {_short(text)}")])
    if key.count(".") >= MAX_DEPTH:
        raise DeckError([DeckIssue("", f"--set: the key has more than {MAX_DEPTH} parts, got {_short(key)}")])
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except RecursionError:
        raise DeckError([DeckIssue(key, f"--set: the value nests more than {MAX_DEPTH} deep")]) from None
    except ValueError:  # not TOML (or an integer too long to convert): a bare string
        value = raw
    if depth_issue(value):
        raise DeckError([DeckIssue(key, f"--set: the value nests more than {MAX_DEPTH} deep")])
    return key.split("."), value


def _short(text: str, limit: int = 80) -> str:
    return repr(text if len(text) <= limit else text[:limit] + "...")


def toml_value(value) -> str:
    """A value as inline TOML text, which parse_override reads back exactly."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)  # shortest text that reads back to the same float
    if isinstance(value, str):
        # JSON's escapes are valid in a TOML basic string; characters outside the BMP stay
        # as they are (JSON would write surrogate pairs, which TOML refuses), DEL escaped.
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (datetime.date, datetime.time)):  # datetime is a date
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"not a TOML value: {value!r}")


def format_override(key: str, value) -> str:
    """The --set text that sets key (dotted path) to value: the inverse of parse_override."""
    return f"{key}={toml_value(value)}"


def apply_override(data: dict, parts: list[str], value) -> None:
    """Set data[parts] = value; a numeric part indexes an array, '*' every element."""
    _apply(data, parts, value, [])


def _apply(node, parts, value, done):
    head, rest = parts[0], parts[1:]
    here = ".".join(done + [head])
    if isinstance(node, list):
        if head == "*":
            indices = range(len(node))
        elif head.isascii() and head.isdigit() and int(head) < len(node):
            indices = [int(head)]
        else:
            raise DeckError([DeckIssue(here, f"no such entry (the deck has {len(node)})")])
        for k in indices:
            if rest:
                _apply(node[k], rest, value, done + [str(k)])
            else:
                node[k] = copy.deepcopy(value)
        return
    if not isinstance(node, dict):
        raise DeckError([DeckIssue(".".join(done), "is not a table, cannot set a key inside it")])
    if not rest:
        node[head] = copy.deepcopy(value)
        return
    if head not in node:
        node[head] = [] if rest[0].isascii() and rest[0].isdigit() else {}
    _apply(node[head], rest, value, done + [head])


def load_deck(path: Path, overrides: list[str] = ()) -> dict:
    """Read, override and validate a deck; raise DeckError naming every bad key."""
    source = str(path)
    data = parse_toml(read_text_file(path, "the deck"), source)
    for item in overrides:
        try:
            parts, value = parse_override(item)
            apply_override(data, parts, value)
        except DeckError as err:
            raise DeckError(err.issues, f"{source} (--set {item})") from None
    return resolve(data, source)


def resolved_deck_text(deck: dict) -> str:
    """The fully resolved deck as TOML, headed by the program version."""
    header = (f"# Resolved deck written by gsph {__version__}: every default filled in.\n"
              f"# Rerun with: gsph run {deck['output']['dir']}/deck.toml (it writes into "
              f"{deck['output']['dir']}/rerun; --out chooses another folder)\n")
    return header + tomli_w.dumps(deck)
