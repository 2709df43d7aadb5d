"""What a material kind declares: its code, deck section, parameter row and nature.

Every EOS kind and every strength kind is one module of this package that defines a
``KIND`` (an :class:`EosKind` or :class:`StrengthKind`) and its ``@njit`` functions. The
registry (``gsph_cli.materials``) collects them; from them come the codes, the deck
schema's ``eos`` and ``strength`` variants (and so the README key table), the material
table's rows (``case.material_table``) and the deck's material rules. The hot loops
dispatch on the integer code in ``physics/eos.py`` and ``physics/strength.py``, each a
hand-written if/elif over the registered codes (tests/test_materials.py checks that
every registered kind is in it).

A row is the tuple of the deck keys whose values fill the kind's parameter row, in order;
``density`` is the material's own ``density`` key (rho0 of a solid).
"""

from dataclasses import dataclass, field
from typing import Callable

from gsph_cli.deck.spec import Section


def _no_rules(spec: dict) -> list[tuple[str, str]]:
    return []


@dataclass(frozen=True)
class EosKind:
    name: str  # the deck's eos.kind
    code: int  # the integer the hot loops dispatch on
    section: Section  # the deck keys of eos = { kind = name, ... }
    row: tuple[str, ...]  # deck keys of the parameter row, in slot order
    gas: bool  # a gas: cannot pull (P* floored at 0, no tension, e >= 0), has no strength
    riemann: tuple[str, ...]  # the scheme.riemann solvers it supports
    # (spec) -> [(key, complaint)]: rules tying the kind's keys together; spec is the eos
    # table with the material's density added
    rules: Callable[[dict], list[tuple[str, str]]] = field(default=_no_rules)


@dataclass(frozen=True)
class StrengthKind:
    name: str  # the deck's strength.kind ("none": a material without strength)
    code: int
    section: Section | None  # None: not a deck kind (the absence of a strength table)
    row: tuple[str, ...]  # deck keys of the strength parameter row (shear_modulus has its own array)
    rules: Callable[[dict], list[tuple[str, str]]] = field(default=_no_rules)
