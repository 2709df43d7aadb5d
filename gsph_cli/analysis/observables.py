"""Named observables of a run, from its first and last snapshots and its resolved deck.

Each observable is a function (first, last, deck) -> float, registered in OBSERVABLES by
the name a sweep file uses. Snapshots are read_snapshot dicts.

The Taylor-bar observables take the wall as the plane through the origin normal to the
bar axis (y in 2D, z in 3D and in rz, as in decks/taylor_bar_*.toml), and measure lengths
from particle centres plus one spacing (a particle stands for a cell of one spacing, so the
surface lies half a spacing beyond the outermost centres).
"""

import numpy as np


def _bar_axis(deck: dict) -> int:
    return deck["case"]["dimension"] - 1


def _spacing(deck: dict) -> float:
    return deck["bodies"][0]["spacing"]


def bar_length(first: dict, last: dict, deck: dict) -> float:
    """Final length of a Taylor bar: lowest to highest particle, plus one spacing (the bar
    may have bounced off the wall by the end, so not measured from the wall)."""
    x = last["positions"][:, _bar_axis(deck)]
    return float(x.max() - x.min() + _spacing(deck))


def face_extent(x: np.ndarray, dimension: int, dx: float, rz: bool = False) -> float:
    """Width of the particles within two spacings of the lowest one (along the last axis):
    in plane strain their x-extent plus a spacing; in 3D and rz twice their largest distance
    from the axis, plus a spacing (the diameter)."""
    up = dimension - 1
    near = x[:, up] < x[:, up].min() + 2.0 * dx
    if rz:
        return float(2.0 * np.abs(x[near, 0]).max() + dx)
    if dimension == 2:
        return float(np.ptp(x[near, 0]) + dx)
    return float(2.0 * np.hypot(x[near, 0], x[near, 1]).max() + dx)


def _face_extent(x: np.ndarray, deck: dict) -> float:
    return face_extent(x, deck["case"]["dimension"], _spacing(deck), deck["case"].get("geometry") == "rz")


def face_width(first: dict, last: dict, deck: dict) -> float:
    """Final width (3D: diameter) of a Taylor bar's impact face."""
    return _face_extent(last["positions"], deck)


def face_radius(first: dict, last: dict, deck: dict) -> float:
    """Final radius of the impact face (half its width): the copper benchmark's observable."""
    return 0.5 * _face_extent(last["positions"], deck)


def initial_face_width(first: dict, last: dict, deck: dict) -> float:
    return _face_extent(first["positions"], deck)


OBSERVABLES = {
    "bar_length": bar_length,
    "face_width": face_width,
    "face_radius": face_radius,
}
