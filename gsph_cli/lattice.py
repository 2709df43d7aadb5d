"""Particle layouts of the body shapes: where each particle sits and the volume it stands for.

Two layouts, chosen per body by `bodies.<i>.lattice`:

cubic
    The cell centres of a square (cubic) lattice of pitch dx that fall inside the shape, each
    standing for dx^d. Round shapes come out as a staircase whose volume is not the shape's:
    the 3D copper Taylor bar (radius 3.2 mm at dx = 0.4 mm) is 3.5% too heavy.
fitted
    A lattice fitted to the shape, whose particle volumes add up to the shape's exact volume
    and each stay close to dx^d:

    - box: per axis n = max(1, round(L / dx)) cells of pitch L / n, flush with every face
      (exactly the cubic layout when dx divides every extent);
    - disc (a 2D sphere) and each layer of a cylinder: K = max(1, round(R / dx)) rings of
      width R / K at radii (k + 1/2) R / K; ring k holds n_k particles, n_k the multiple of 4
      nearest 2 pi (k + 1/2) (so the spacing along the ring is about the ring width), at angles
      (j + 1/2) 2 pi / n_k, each standing for its ring's exact area / n_k (times the layer
      pitch). With n_k a multiple of 4 and the half-step offset, every ring is mirror
      symmetric about the planes (axis, e1) and (axis, e2) and no particle lies on them, so a
      quarter model cut by those planes mirrors onto the full body exactly. For an axis along
      +-z, e1 and e2 are x and y;
    - cylinder: max(1, round(L / dx)) such layers of pitch L / round(L / dx) along the axis;
    - 3D sphere: K concentric shells of width R / K at radii (k + 1/2) R / K, each cut into
      M_k = round(pi (k + 1/2)) zones of equal polar angle (M_0 = 1: the innermost shell is one
      equatorial ring of 4, whose volumes are then 1.05 (R/K)^3 rather than 0.52 with two zones);
      zone i is a ring of latitude of n particles (the multiple of 4 nearest 2 M_k sin(polar
      angle), at least 4: the spacing along the ring about the spacing between rings), each
      standing for the zone's exact volume / n. Mirror symmetric about x = 0 and y = 0 with no
      particle on them, as the rings above; symmetric about z = 0 too, but the equatorial ring of
      a shell with an odd zone count lies on that plane;
    - 1D sphere: the segment [centre - R, centre + R], as a box.

    Every particle keeps h = smoothing_factor * dx, not smoothing_factor * its own volume^(1/d):
    in the interior of the copper bar at 0.4 mm the nominal h gives sum_j V_j W_ij in
    0.998-1.078 and |sum_j V_j grad W_ij| dx <= 0.097 (0 on the cubic lattice), the own h
    0.984-1.138 and 0.22; a copper disc at 1 GPa then moves its interior at 0.052 p / (rho c)
    after 10 steps with the nominal h, 0.104 with the own (cubic: 0.040).
"""

import math

import numpy as np

LATTICES = ("fitted", "cubic")


def unit(v) -> np.ndarray:
    """v / |v|, scaled first so that |v| neither overflows nor underflows ([1e300, 1e300],
    [1e-320])."""
    v = np.asarray(v, dtype=float)
    v = v / np.abs(v).max()
    return v / np.linalg.norm(v)


def layout(shape: dict, spacing: float, dimension: int, lattice: str = "cubic") -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, d), volumes (n,)) of the particles filling `shape` with `lattice`."""
    if lattice == "cubic":
        points = cubic_points(shape, spacing, dimension)
        return points, np.full(len(points), spacing**dimension)
    kind = shape["kind"]
    if kind == "box":
        return _fitted_box(np.array(shape["min"], dtype=float), np.array(shape["max"], dtype=float), spacing)
    if kind == "sphere" and dimension == 1:
        c, r = float(shape["centre"][0]), float(shape["radius"])
        return _fitted_box(np.array([c - r]), np.array([c + r]), spacing)
    if kind == "sphere" and dimension == 2:
        a, b, area = disc_rings(float(shape["radius"]), spacing)
        return np.array(shape["centre"], dtype=float) + np.stack([a, b], axis=1), area
    if kind == "sphere":
        rel, vol = _sphere_shells(float(shape["radius"]), spacing)
        return np.array(shape["centre"], dtype=float) + rel, vol
    return _fitted_cylinder(shape, spacing)


def _fitted_box(lo: np.ndarray, hi: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    extent = hi - lo
    counts = np.maximum(1, np.rint(extent / spacing)).astype(int)
    if np.all(np.abs(counts * spacing - extent) <= 1e-12 * extent):  # dx divides: the cubic layout
        points = cubic_points({"kind": "box", "min": lo.tolist(), "max": hi.tolist()}, spacing, len(lo))
        return points, np.full(len(points), spacing ** len(lo))
    pitch = extent / counts
    axes = [lo[a] + pitch[a] * (np.arange(counts[a]) + 0.5) for a in range(len(lo))]
    grid = np.meshgrid(*axes, indexing="ij")
    points = np.stack([g.ravel() for g in grid], axis=1)
    return points, np.full(len(points), float(np.prod(pitch)))


def ring_count(target: float) -> int:
    """The multiple of 4 nearest `target`, at least 4."""
    return 4 * max(1, int(round(target / 4.0)))


def disc_rings(radius: float, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coordinates (a, b) along e1, e2 of the ring particles of a disc centred on the origin,
    and the exact area each stands for (they add up to pi R^2)."""
    rings = max(1, int(round(radius / spacing)))
    width = radius / rings
    a, b, area = [], [], []
    for k in range(rings):
        n = ring_count(2.0 * math.pi * (k + 0.5))
        angle = (np.arange(n) + 0.5) * (2.0 * math.pi / n)
        r = (k + 0.5) * width
        a.append(r * np.cos(angle))
        b.append(r * np.sin(angle))
        area.append(np.full(n, math.pi * width**2 * (2 * k + 1) / n))  # pi ((k+1)^2 - k^2) w^2 / n
    return np.concatenate(a), np.concatenate(b), np.concatenate(area)


def _sphere_shells(radius: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    shells = max(1, int(round(radius / spacing)))
    width = radius / shells
    points, vol = [], []
    for k in range(shells):
        r = (k + 0.5) * width
        shell = 4.0 * math.pi / 3.0 * width**3 * (3 * k * k + 3 * k + 1)  # ((k+1)^3 - k^3) w^3
        zones = 1 if k == 0 else int(round(math.pi * (k + 0.5)))  # the innermost: one ring of 4
        for i in range(zones):
            polar = (i + 0.5) * math.pi / zones
            cap = 0.5 * (math.cos(i * math.pi / zones) - math.cos((i + 1) * math.pi / zones))
            n = ring_count(2.0 * zones * math.sin(polar))
            azimuth = (np.arange(n) + 0.5) * (2.0 * math.pi / n)
            s = r * math.sin(polar)
            points.append(np.stack([s * np.cos(azimuth), s * np.sin(azimuth),
                                    np.full(n, r * math.cos(polar))], axis=1))
            vol.append(np.full(n, shell * cap / n))
    return np.concatenate(points), np.concatenate(vol)


def cylinder_frame(axis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit axis and two unit vectors e1, e2 across it, (axis, e1, e2) right-handed; e1 is the
    coordinate direction least aligned with the axis, made normal to it (x, y for an axis z)."""
    a = unit(axis)
    helper = np.eye(3)[np.argmin(np.abs(a))]
    e1 = helper - (helper @ a) * a
    e1 /= np.linalg.norm(e1)
    return a, e1, np.cross(a, e1)


def _fitted_cylinder(shape: dict, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    axis, e1, e2 = cylinder_frame(shape["axis"])
    length = float(shape["length"])
    layers = max(1, int(round(length / spacing)))
    pitch = length / layers
    along = pitch * (np.arange(layers) + 0.5)
    a, b, area = disc_rings(float(shape["radius"]), spacing)
    s = np.repeat(along, len(a))
    a, b = np.tile(a, layers), np.tile(b, layers)
    points = np.array(shape["base"], dtype=float) + s[:, None] * axis + a[:, None] * e1 + b[:, None] * e2
    return points, np.tile(area * pitch, layers)


def shape_volume(shape: dict, dimension: int) -> float:
    """The exact volume (area, length) of a shape."""
    if shape["kind"] == "box":
        return math.prod(hi - lo for lo, hi in zip(shape["min"], shape["max"]))
    if shape["kind"] == "sphere":
        return {1: 2.0, 2: math.pi, 3: 4.0 / 3.0 * math.pi}[dimension] * shape["radius"] ** dimension
    return math.pi * shape["radius"] ** 2 * shape["length"]


def cubic_points(shape: dict, spacing: float, dimension: int) -> np.ndarray:
    """Centres of the cells of a square lattice of pitch `spacing` inside `shape`.

    A box is filled with floor(extent / spacing) cells per axis, centred in the box
    (flush with its faces when the spacing divides the extent); a sphere takes the
    cells of a lattice centred on its centre whose centres lie inside it."""
    if shape["kind"] == "box":
        lo, hi = np.array(shape["min"]), np.array(shape["max"])
        counts = np.floor((hi - lo) / spacing * (1.0 + 1e-12)).astype(int)
        margin = 0.5 * ((hi - lo) - counts * spacing)
        axes = [lo[a] + margin[a] + spacing * (np.arange(counts[a]) + 0.5) for a in range(dimension)]
    elif shape["kind"] == "sphere":
        centre, radius = np.array(shape["centre"]), shape["radius"]
        k = int(np.ceil(radius / spacing))
        axes = [centre[a] + spacing * (np.arange(-k, k) + 0.5) for a in range(dimension)]
    else:
        return _cubic_cylinder_points(shape, spacing)
    grid = np.meshgrid(*axes, indexing="ij")
    points = np.stack([g.ravel() for g in grid], axis=1)
    return points[inside_shape(points, shape)] if shape["kind"] == "sphere" else points


def inside_shape(points: np.ndarray, shape: dict) -> np.ndarray:
    """Which points lie inside the shape (boxes: min <= x < max)."""
    if shape["kind"] == "box":
        return np.all((points >= np.array(shape["min"])) & (points < np.array(shape["max"])), axis=1)
    if shape["kind"] == "sphere":
        return np.sum((points - np.array(shape["centre"])) ** 2, axis=1) < shape["radius"] ** 2
    axis = unit(shape["axis"])
    rel = points - np.array(shape["base"])
    along = rel @ axis
    radial2 = np.sum(rel**2, axis=1) - along**2
    return (along >= 0.0) & (along < shape["length"]) & (radial2 < shape["radius"] ** 2)


def _cubic_cylinder_points(shape: dict, spacing: float) -> np.ndarray:
    """A lattice in the cylinder's own frame: layers of pitch `spacing` along the axis (flush
    with both ends when the spacing divides the length), each the lattice cells of a square
    grid centred on the axis whose centres fall inside the radius."""
    axis = unit(shape["axis"])
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    layers = int(np.floor(shape["length"] / spacing * (1.0 + 1e-12)))
    along = 0.5 * (shape["length"] - layers * spacing) + spacing * (np.arange(layers) + 0.5)
    k = int(np.ceil(shape["radius"] / spacing))
    across = spacing * (np.arange(-k, k) + 0.5)
    a, b = np.meshgrid(across, across, indexing="ij")
    disc = a.ravel() ** 2 + b.ravel() ** 2 < shape["radius"] ** 2
    a, b = a.ravel()[disc], b.ravel()[disc]
    s = np.repeat(along, len(a))
    a, b = np.tile(a, layers), np.tile(b, layers)
    return np.array(shape["base"]) + s[:, None] * axis + a[:, None] * e1 + b[:, None] * e2
