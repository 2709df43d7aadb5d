"""The reference table of every deck key, generated from the schema (`gsph keys`)."""

from gsph_cli.deck.schema import DECK
from gsph_cli.deck.spec import REQUIRED, Derived, NamedTables, Section, TableArray, Value, Variant

_TYPES = {"str": "string", "int": "integer", "float": "number", "bool": "boolean",
          "vector": "array of numbers", "str_list": "array of strings", "table": "table"}


def _default(v: Value) -> str:
    if v.default is REQUIRED:
        return "required"
    if isinstance(v.default, Derived):
        return v.default.describe
    if v.default is None:
        return "unset"
    if isinstance(v.default, str):
        return f'"{v.default}"'
    if isinstance(v.default, list):
        return "[" + ", ".join(f'"{x}"' if isinstance(x, str) else str(x) for x in v.default) + "]"
    return f"{v.default:g}" if isinstance(v.default, float) else str(v.default)


def _type(v: Value) -> str:
    t = _TYPES[v.kind]
    if v.choices:
        t += ": " + " \\| ".join(f'"{c}"' if isinstance(c, str) else str(c) for c in v.choices)
    return t


def _rows(node, path: str, rows: list) -> None:
    if isinstance(node, Value):
        rows.append((path, _type(node), node.unit or "-", _default(node), node.doc))
    elif isinstance(node, Section):
        for key, child in node.keys.items():
            _rows(child, f"{path}.{key}" if path else key, rows)
    elif isinstance(node, Variant):
        kinds = " \\| ".join(f'"{k}"' for k in node.kinds)
        rows.append((f"{path}.kind", f"string: {kinds}", "-", "required", node.doc))
        for kind, section in node.kinds.items():
            for key, child in section.keys.items():
                sub = []
                _rows(child, f"{path}.{key}", sub)
                rows.extend((p, t, u, d, f"({kind}) {doc}") for p, t, u, d, doc in sub)
    elif isinstance(node, NamedTables):
        _rows(node.item, f"{path}.<name>", rows)
    elif isinstance(node, TableArray):
        _rows(node.item, f"{path}.<i>", rows)


def reference_table(schema: Section = DECK) -> str:
    rows: list = []
    _rows(schema, "", rows)
    lines = ["| key | type | unit | default | meaning |", "|---|---|---|---|---|"]
    lines += [f"| `{p}` | {t} | {u} | {d} | {doc.replace('|', chr(92) + '|')} |" for p, t, u, d, doc in rows]
    return "\n".join(lines)
