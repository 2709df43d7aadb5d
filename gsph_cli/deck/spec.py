"""The vocabulary for declaring a deck's keys: values, sections, variants, lists.

A schema built from these nodes is both the validator and the documentation:
``gsph keys`` prints every key with its type, unit, default and meaning from it.
"""

from dataclasses import dataclass, field
from typing import Any, Callable

REQUIRED = object()  # marks a key without a default


@dataclass(frozen=True)
class Derived:
    """A default computed from the rest of the resolved deck."""

    describe: str  # shown in the reference table
    compute: Callable[[dict, tuple], Any]  # (resolved deck, key path) -> value


@dataclass(frozen=True)
class Value:
    kind: str  # "str" | "int" | "float" | "bool" | "vector" | "str_list" | "table" (free-form)
    doc: str
    default: Any = REQUIRED
    unit: str = ""
    choices: tuple | None = None
    check: Callable[[Any], str | None] | None = None  # returns the complaint, or None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class Section:
    """A table with a fixed set of keys."""

    doc: str
    keys: dict[str, Any]
    required: bool = True


@dataclass(frozen=True)
class Variant:
    """An inline table whose `kind` key selects which other keys it takes."""

    doc: str
    kinds: dict[str, Section]
    required: bool = True


@dataclass(frozen=True)
class NamedTables:
    """Tables the user names, e.g. [materials.steel]."""

    doc: str
    item: Section
    min_items: int = 1


@dataclass(frozen=True)
class TableArray:
    """An array of tables, e.g. [[bodies]]; addressed as bodies.0, bodies.1, ..."""

    doc: str
    item: Section
    min_items: int = 1
    item_default: dict = field(default_factory=dict)


# Range checks: each returns a complaint or None.
def greater(bound: float) -> Callable[[Any], str | None]:
    return lambda v: None if v > bound else f"must be > {bound:g}"


def at_least(bound: float) -> Callable[[Any], str | None]:
    return lambda v: None if v >= bound else f"must be >= {bound:g}"


def open_interval(lo: float, hi: float) -> Callable[[Any], str | None]:
    return lambda v: None if lo < v < hi else f"must be in ({lo:g}, {hi:g})"


def closed_interval(lo: float, hi: float) -> Callable[[Any], str | None]:
    return lambda v: None if lo <= v <= hi else f"must be in [{lo:g}, {hi:g}]"


def each_at_least(bound: float) -> Callable[[Any], str | None]:
    return lambda v: None if all(x >= bound for x in v) else f"every component must be >= {bound:g}"
