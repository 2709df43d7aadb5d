"""The Case: a resolved deck turned into particle arrays and scheme codes."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gsph_cli.core.avsph import ArtificialViscosityStepper
from gsph_cli.core.ghosts import Boundaries, Periodic
from gsph_cli.core.hydro import RIEMANN_CODES
from gsph_cli.core.state import MaterialTable, Particles
from gsph_cli.core.stepper import GodunovStepper, SchemeConfig
from gsph_cli.deck import DeckError, DeckIssue
from gsph_cli.physics.eos import EOS_CODES, EOS_PARAMETERS, N_EOS_PARAMETERS, eos_energy_from_pressure
from gsph_cli.physics.kernels import KERNEL_CODES


@dataclass(frozen=True)
class OutputConfig:
    dir: Path
    every: float  # simulated seconds between snapshots, 0 = off
    every_steps: int  # steps between snapshots, 0 = off
    formats: tuple[str, ...]
    precision: str = "float64"  # of the floating-point fields in the files
    hdf5_compression: str | None = None  # "gzip", "lzf" or None
    vtu_compression: bool = True  # meshio's zlib
    vtu_every: int = 1  # the VTU of every Nth snapshot (first and last always)


@dataclass(frozen=True)
class Case:
    name: str
    dimension: int
    t_end: float
    dt_min_fraction: float
    rate_limit: float  # the scheme's rate_limit (0 = off)
    method: str  # "gsph" or "avsph"
    av: tuple[float, float]  # Monaghan's (alpha, beta), AVSPH only
    domain: tuple[np.ndarray, np.ndarray] | None  # (lower, upper) corners
    scheme: SchemeConfig
    materials: MaterialTable
    body_names: tuple[str, ...]
    walls: tuple[np.ndarray, np.ndarray] | None  # (points, unit normals), (n_walls, d) each
    periodic: tuple[Periodic, ...]
    output: OutputConfig
    deck: dict  # the resolved deck it was built from

    def initial_particles(self) -> Particles:
        return build_particles(self.deck, self.materials)

    def stepper(self, particles: Particles, reorder: bool = True):
        """A stepper of the deck's method for these particles, with its own ghost layers; it
        puts them in cell order unless `reorder` is False."""
        if self.method == "avsph":
            return ArtificialViscosityStepper(particles, self.materials, self.scheme, self.boundaries(), *self.av,
                                              reorder=reorder)
        return GodunovStepper(particles, self.materials, self.scheme, self.boundaries(), reorder)

    def boundaries(self) -> Boundaries:
        """A fresh set of ghost layers for a stepper (empty when no boundary is declared)."""
        return Boundaries(self.dimension, self.walls, self.periodic)


def build_case(deck: dict) -> Case:
    s = deck["scheme"]
    scheme = SchemeConfig(
        kernel=KERNEL_CODES[s["kernel"]],
        deviatoric_kernel=KERNEL_CODES[s["deviatoric_kernel"]],
        order=s["reconstruction"],
        riemann=RIEMANN_CODES[s["riemann"]],
        cfl=s["cfl"],
        conservative_energy=s["energy"] == "conservative",
        h_max_factor=s["h_max_factor"],
        half_step=s["kind"] == "gsph" and s["time_integration"] == "hancock",
        axisymmetric=deck["case"]["geometry"] == "rz",
    )
    o = deck["output"]
    output = OutputConfig(Path(o["dir"]), o["every"], o["every_steps"], tuple(o["formats"]), o["precision"],
                          None if o["hdf5_compression"] == "none" else o["hdf5_compression"],
                          o["vtu_compression"] == "zlib", o["vtu_every"])
    return Case(
        name=deck["case"]["name"],
        dimension=deck["case"]["dimension"],
        t_end=deck["case"]["t_end"],
        dt_min_fraction=deck["case"]["dt_min_fraction"],
        rate_limit=deck["scheme"]["rate_limit"],
        method=deck["scheme"]["kind"],
        av=(deck["scheme"]["av_alpha"], deck["scheme"]["av_beta"]),
        domain=(np.array(deck["case"]["domain"]["min"]), np.array(deck["case"]["domain"]["max"]))
        if "domain" in deck["case"] else None,
        scheme=scheme,
        materials=material_table(deck["materials"]),
        body_names=tuple(b["name"] for b in deck["bodies"]),
        walls=wall_planes(deck["walls"] + ([AXIS] if deck["case"]["geometry"] == "rz" else [])),
        periodic=tuple(Periodic(b["axis"], b["min"], b["max"]) for b in deck["periodic"]),
        output=output,
        deck=deck,
    )


# rz: the axis is a mirror, a wall at r = 0 facing +r (physics.axisymmetric).
AXIS = {"point": [0.0, 0.0], "normal": [1.0, 0.0]}


def wall_planes(walls: list) -> tuple[np.ndarray, np.ndarray] | None:
    if not walls:
        return None
    points = np.array([w["point"] for w in walls], dtype=float)
    normals = np.array([w["normal"] for w in walls], dtype=float)
    return points, normals / np.linalg.norm(normals, axis=1)[:, None]


def material_table(materials: dict) -> MaterialTable:
    names = tuple(materials)
    n = len(names)
    eos = np.zeros(n, dtype=np.int64)
    par = np.zeros((n, N_EOS_PARAMETERS))
    shear, yield_stress, hardening = np.zeros(n), np.full(n, np.inf), np.zeros(n)
    for k, name in enumerate(names):
        material = materials[name]
        spec = {**material["eos"], "density": material.get("density")}
        code = EOS_CODES[spec["kind"]]
        eos[k] = code
        for slot, key in enumerate(EOS_PARAMETERS[code]):
            par[k, slot] = spec[key]
        strength = material.get("strength")
        if strength is not None:
            shear[k] = strength["shear_modulus"]
            if strength["kind"] == "von_mises":
                yield_stress[k] = strength["yield_stress"]
                hardening[k] = strength["hardening"]
    return MaterialTable(names, eos, par, shear, yield_stress, hardening)


def lattice_points(shape: dict, spacing: float, dimension: int) -> np.ndarray:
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
        return _cylinder_points(shape, spacing)
    grid = np.meshgrid(*axes, indexing="ij")
    points = np.stack([g.ravel() for g in grid], axis=1)
    return points[inside_shape(points, shape)] if shape["kind"] == "sphere" else points


def inside_shape(points: np.ndarray, shape: dict) -> np.ndarray:
    """Which points lie inside the shape (boxes: min <= x < max)."""
    if shape["kind"] == "box":
        return np.all((points >= np.array(shape["min"])) & (points < np.array(shape["max"])), axis=1)
    if shape["kind"] == "sphere":
        return np.sum((points - np.array(shape["centre"])) ** 2, axis=1) < shape["radius"] ** 2
    axis = np.array(shape["axis"], dtype=float)
    axis /= np.linalg.norm(axis)
    rel = points - np.array(shape["base"])
    along = rel @ axis
    radial2 = np.sum(rel**2, axis=1) - along**2
    return (along >= 0.0) & (along < shape["length"]) & (radial2 < shape["radius"] ** 2)


def _cylinder_points(shape: dict, spacing: float) -> np.ndarray:
    """A lattice in the cylinder's own frame: layers of pitch `spacing` along the axis (flush
    with both ends when the spacing divides the length), each the lattice cells of a square
    grid centred on the axis whose centres fall inside the radius."""
    axis = np.array(shape["axis"], dtype=float)
    axis /= np.linalg.norm(axis)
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


def particle_masses(rho: np.ndarray, x: np.ndarray, spacing: float, deck: dict) -> np.ndarray:
    """rho dx^d; in rz the mass per radian of a lattice cell, rho r dx^2 (exact for a cell:
    the integral of r dr over it is r_centre dx)."""
    if deck["case"]["geometry"] == "rz":
        return rho * x[:, 0] * spacing**2
    return rho * spacing ** deck["case"]["dimension"]


def initial_velocity(body: dict, x: np.ndarray) -> np.ndarray:
    """The body's uniform velocity plus its velocity field at the particle positions x."""
    v = np.tile(np.array(body["velocity"], dtype=float), (len(x), 1))
    field = body.get("velocity_field")
    if field is None:
        return v
    if field["kind"] == "sine":
        phase = 2.0 * np.pi * x[:, field["axis"]] / field["wavelength"] + field["phase"]
        return v + np.sin(phase)[:, None] * np.array(field["amplitude"], dtype=float)
    d = x.shape[1]
    rel = np.zeros((len(x), 3))
    rel[:, :d] = x - np.array(field["centre"], dtype=float)
    return v + np.cross(np.array(field["omega"], dtype=float), rel)[:, :d]


def _refuse_overlaps(x: np.ndarray, body: np.ndarray, spacing: np.ndarray) -> None:
    """Two bodies' particles in one cell of half the finest spacing mean their shapes
    overlap: the particles would sit on top of each other (coincident ones never interact).
    Bodies that merely touch, lattice against lattice, never share such a cell."""
    if body.max() == 0:
        return
    cells = np.floor((x - x.min(axis=0)) / (0.5 * spacing.min())).astype(np.int64)
    _, cell = np.unique(cells, axis=0, return_inverse=True)
    cell = cell.ravel()
    first_body = np.full(cell.max() + 1, -1)
    first_body[cell[::-1]] = body[::-1]  # the body of each cell's first particle
    clash = np.flatnonzero(first_body[cell] != body)
    if clash.size:
        i = clash[0]
        a, b = sorted((int(first_body[cell[i]]), int(body[i])))
        raise DeckError([DeckIssue(f"bodies.{b}.shape", f"overlaps bodies.{a}: their particles would sit within "
                                                        f"half a spacing of each other (e.g. at {x[i].tolist()})")])


def build_particles(deck: dict, materials: MaterialTable) -> Particles:
    dim = deck["case"]["dimension"]
    h_factor = deck["scheme"]["smoothing_factor"]
    parts = []
    for b, body in enumerate(deck["bodies"]):
        pts = lattice_points(body["shape"], body["spacing"], dim)
        if deck["case"]["geometry"] == "rz":  # the meridian half-plane (a ball's disc is centred on the axis)
            pts = pts[pts[:, 0] > 0.0]
        n = len(pts)
        if n == 0:
            raise DeckError([DeckIssue(f"bodies.{b}.spacing", f"no lattice cell centre falls inside the shape, "
                                                               f"got {body['spacing']!r}: make it smaller")])
        k = materials.names.index(body["material"])
        rho = np.full(n, body["density"])
        if body.get("internal_energy") is not None:
            e = np.full(n, body["internal_energy"])
        else:
            e0 = eos_energy_from_pressure(materials.eos[k], materials.par[k], body["density"],
                                          body.get("pressure") or 0.0)
            e = np.full(n, e0)
        if body["carve"]:  # this body replaces what earlier bodies have inside its shape
            for part in parts:
                keep = ~inside_shape(part["x"], body["shape"])
                for key in part:
                    part[key] = part[key][keep]
        parts.append(dict(
            x=pts, v=initial_velocity(body, pts), rho=rho, e=e,
            h=np.full(n, h_factor * body["spacing"]), m=particle_masses(rho, pts, body["spacing"], deck),
            mat=np.full(n, k, dtype=np.int32), body=np.full(n, b, dtype=np.int32)))
    cat = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    _refuse_overlaps(cat["x"], cat["body"], np.concatenate(
        [np.full(len(p["rho"]), body["spacing"]) for p, body in zip(parts, deck["bodies"])]))
    n = len(cat["rho"])
    return Particles(x=np.ascontiguousarray(cat["x"], dtype=float), v=np.ascontiguousarray(cat["v"]),
                     rho=cat["rho"], e=cat["e"], h=cat["h"], m=cat["m"], p=np.zeros(n), c=np.zeros(n),
                     mat=cat["mat"], body=cat["body"], pid=np.arange(n, dtype=np.int64), h0=cat["h"].copy(),
                     tau=np.zeros((n, 3, 3)), eps_p=np.zeros(n), w_p=np.zeros(n), w_dev=np.zeros(n))
