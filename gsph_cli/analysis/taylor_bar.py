"""The observables of a Taylor-bar run, read from its output folder: final length and impact
face (as gsph_cli.analysis.observables defines them), the peak-pressure history, the
symmetry planes of a part model, the run's summary.

The wall is the plane through the origin normal to the bar axis: y in 2D, z in 3D and rz (as
in decks/taylor_bar_*.toml). A half or quarter model (walls through the axis,
decks/taylor_bar_copper_3d_quarter.toml) gives the same length and face as the whole bar:
both are measured along the axis and radially from it, which the symmetry planes keep.
"""

from pathlib import Path

import numpy as np

from gsph_cli.analysis.observables import bar_length, face_width, initial_face_width
from gsph_cli.analysis.run_reader import RunReader


def symmetry_planes(deck: dict) -> list[int]:
    """The axes a across which the model is mirrored: walls x_a = 0 (through the bar axis,
    normal to it), which make it a half (one plane) or a quarter (two) of the bar."""
    dim = deck["case"]["dimension"]
    planes = []
    for wall in deck.get("walls", []):
        normal, point = np.array(wall["normal"], dtype=float), np.array(wall["point"], dtype=float)
        normal /= np.linalg.norm(normal)
        a = int(np.argmax(np.abs(normal)))
        if a != dim - 1 and abs(abs(normal[a]) - 1.0) < 1e-12 and abs(point[a]) < 1e-12:
            planes.append(a)
    return sorted(set(planes))


def centre_extents(last: dict, deck: dict) -> tuple[float, float]:
    """(length, face radius) from particle centres alone, without the half spacing at each
    surface: max - min along the axis, and the largest distance from the axis within a
    spacing of the lowest centre."""
    x, dx = last["positions"], deck["bodies"][0]["spacing"]
    axis = deck["case"]["dimension"] - 1
    r = np.hypot(x[:, 0], x[:, 1]) if deck["case"]["dimension"] == 3 else np.abs(x[:, 0])
    z = x[:, axis]
    return float(z.max() - z.min()), float(r[z < z.min() + dx].max())


def taylor_bar_observables(folder: Path) -> dict:
    """A Taylor-bar run's length and face (initial and final), lift-off from the wall, the
    peak pressure at every step (history.csv; the snapshots' when it is missing), summary,
    symmetry planes and the final positions and pressure."""
    run = RunReader(folder)
    first, last = run.first(), run.last()
    deck = last["deck"]
    dim = deck["case"]["dimension"]
    spacing = deck["bodies"][0]["spacing"]
    up = dim - 1  # the bar axis: y in 2D, z in 3D
    x = last["positions"]
    rz = deck["case"].get("geometry") == "rz"
    radius = 0.5 if dim == 3 or rz else 1.0  # 3D and rz report the face radius
    rows = run.history()
    if rows is not None:  # every step
        peaks = list(zip(rows["time"], rows["max_pressure"]))
    else:
        peaks = [(s["time"], float(s["fields"]["pressure"].max())) for s in run.snapshots()]
    return {
        "dimension": dim,
        "spacing": spacing,
        "time": last["time"],
        "length": bar_length(first, last, deck),
        "length0": bar_length(first, first, deck),
        "lift_off": float(x[:, up].min() - 0.5 * spacing),
        "face": radius * face_width(first, last, deck),
        "face0": radius * initial_face_width(first, last, deck),
        "face_kind": "width" if dim == 2 and not rz else "radius",
        "peaks": peaks,
        "summary": run.summary() or {},
        "symmetry": symmetry_planes(deck),
        "positions": x,
        "pressure": last["fields"]["pressure"],
    }
