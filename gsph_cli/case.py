"""The Case: a resolved deck turned into particle arrays and scheme codes."""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gsph_cli.core.avsph import ArtificialViscosityStepper
from gsph_cli.core.density import DENSITY_CODES
from gsph_cli.core.ghosts import Boundaries, Periodic
from gsph_cli.core.gsph import GodunovStepper
from gsph_cli.core.hydro import RIEMANN_CODES
from gsph_cli.core.state import MaterialTable, Particles
from gsph_cli.core.stepper import SchemeConfig
from gsph_cli.core.tlsph import TotalLagrangianStepper
from gsph_cli.deck import DeckError, DeckIssue
from gsph_cli.lattice import inside_shape, layout, unit
from gsph_cli.materials import N_EOS_PARAMETERS, N_STRENGTH_PARAMETERS, material_rows
from gsph_cli.physics.eos import eos_energy_from_pressure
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
    method: str  # "gsph", "avsph" or "tlsph"
    av: tuple[float, float]  # Monaghan's (alpha, beta), AVSPH only
    tl: tuple[float, float, float]  # TLSPH: hourglass alpha, the bulk viscosity's linear and quadratic coefficients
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
        if self.method == "tlsph":  # its walls mirror the reference state; the rz axis needs no images
            walls = wall_planes(self.deck["walls"])
            return TotalLagrangianStepper(particles, self.materials, self.scheme,
                                          Boundaries(self.dimension, walls, self.periodic), self.tl[0], self.tl[1:],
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
        density=DENSITY_CODES[s["density"]],
        smoothing_factor=s["smoothing_factor"],
        neighbour_skin=s["neighbour_skin"],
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
        tl=(s["hourglass"], s["q_linear"], s["q_quadratic"]),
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
    return points, np.array([unit(w["normal"]) for w in walls])


def material_table(materials: dict) -> MaterialTable:
    """The table the hot loops read, row by row from the kinds' declared layouts."""
    names = tuple(materials)
    n = len(names)
    eos, strength = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    par, strength_par = np.zeros((n, N_EOS_PARAMETERS)), np.zeros((n, N_STRENGTH_PARAMETERS))
    shear = np.zeros(n)
    for k, name in enumerate(names):
        eos[k], row, strength[k], srow, shear[k] = material_rows(materials[name])
        par[k, :len(row)] = row
        strength_par[k, :len(srow)] = srow
    return MaterialTable(names, eos, par, strength, strength_par, shear)


def lattice_points(shape: dict, spacing: float, dimension: int, lattice: str = "cubic") -> np.ndarray:
    """Positions of the particles of `lattice` (gsph_cli/lattice.py) filling `shape`."""
    return layout(shape, spacing, dimension, lattice)[0]


def inside_clip(points: np.ndarray, clip: dict) -> np.ndarray:
    """Which points lie in a body's clip box, min <= x < max (a missing corner: unbounded)."""
    keep = np.ones(len(points), dtype=bool)
    if clip.get("min") is not None:
        keep &= np.all(points >= np.array(clip["min"]), axis=1)
    if clip.get("max") is not None:
        keep &= np.all(points < np.array(clip["max"]), axis=1)
    return keep


def particle_masses(rho: np.ndarray, x: np.ndarray, volume: np.ndarray, deck: dict) -> np.ndarray:
    """rho times the particle's volume (gsph_cli/lattice.py); in rz its planar area times r, the
    mass per radian of a lattice cell (exact for a rectangular cell: the integral of r dr over
    it is its centre's r times its width)."""
    if deck["case"]["geometry"] == "rz":
        return rho * x[:, 0] * volume
    return rho * volume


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


def _refuse_behind_walls(x: np.ndarray, body: np.ndarray, walls: list) -> None:
    """Every particle must be on the side of every wall that its normal points to (two
    walls facing away from each other leave no such side)."""
    planes = wall_planes(walls)
    if planes is None:
        return
    for k, (point, normal) in enumerate(zip(*planes)):
        behind = np.flatnonzero((x - point) @ normal < 0.0)
        if behind.size:
            i = behind[0]
            raise DeckError([DeckIssue(f"walls.{k}", f"bodies.{body[i]} lies (partly) behind it, on the side its "
                                                     f"normal points away from (e.g. at {x[i].tolist()}); the "
                                                     f"normal points towards the bodies")])


def _refuse_shape_overlaps(parts: list, bodies: list) -> None:
    """A particle of one body inside another body's shape means the shapes overlap (unless
    the later body carves the earlier). Lattices fitted to their shapes do not line up with
    each other, so two overlapping bodies need not put particles in one cell of
    _refuse_overlaps; but a particle sits at least half a pitch inside its own shape, so
    bodies that touch never put one inside the other."""
    for b, body in enumerate(bodies):
        for a in range(b):
            if body["carve"]:
                continue
            for inner, outer in ((b, a), (a, b)):
                inside = inside_shape(parts[inner]["x"], bodies[outer]["shape"])
                if inside.any():
                    x = parts[inner]["x"][np.argmax(inside)]
                    raise DeckError([DeckIssue(f"bodies.{b}.shape", f"overlaps bodies.{a}: a particle of "
                                                                    f"bodies.{inner} lies inside the shape of "
                                                                    f"bodies.{outer} (at {x.tolist()})")])


def build_particles(deck: dict, materials: MaterialTable) -> Particles:
    dim = deck["case"]["dimension"]
    h_factor = deck["scheme"]["smoothing_factor"]
    parts = []
    for b, body in enumerate(deck["bodies"]):
        pts, volume = layout(body["shape"], body["spacing"], dim, body["lattice"])
        if deck["case"]["geometry"] == "rz":  # the meridian half-plane (a ball's disc is centred on the axis)
            keep = pts[:, 0] > 0.0
            pts, volume = pts[keep], volume[keep]
        if len(pts) and body.get("clip"):
            keep = inside_clip(pts, body["clip"])
            pts, volume = pts[keep], volume[keep]
            if len(pts) == 0:
                raise DeckError([DeckIssue(f"bodies.{b}.clip", "keeps none of the body's lattice points")])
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
            for a, part in enumerate(parts):
                keep = ~(inside_shape(part["x"], body["shape"]) & inside_clip(part["x"], body.get("clip") or {}))
                if part["rho"].size and not keep.any():
                    raise DeckError([DeckIssue(f"bodies.{b}.carve", f"removes every particle of bodies.{a}: "
                                                                    f"leave that body out instead")])
                for key in part:
                    part[key] = part[key][keep]
        parts.append(dict(
            x=pts, v=initial_velocity(body, pts), rho=rho, e=e,
            h=np.full(n, h_factor * body["spacing"]), m=particle_masses(rho, pts, volume, deck),
            mat=np.full(n, k, dtype=np.int32), body=np.full(n, b, dtype=np.int32)))
    cat = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    _refuse_behind_walls(cat["x"], cat["body"], deck["walls"])
    _refuse_overlaps(cat["x"], cat["body"], np.concatenate(
        [np.full(len(p["rho"]), body["spacing"]) for p, body in zip(parts, deck["bodies"])]))
    _refuse_shape_overlaps(parts, deck["bodies"])
    n = len(cat["rho"])
    return Particles(x=np.ascontiguousarray(cat["x"], dtype=float), v=np.ascontiguousarray(cat["v"]),
                     rho=cat["rho"], e=cat["e"], h=cat["h"], m=cat["m"], p=np.zeros(n), c=np.zeros(n),
                     mat=cat["mat"], body=cat["body"], pid=np.arange(n, dtype=np.int64), h0=cat["h"].copy(),
                     tau=np.zeros((n, 3, 3)), eps_p=np.zeros(n), w_p=np.zeros(n), w_dev=np.zeros(n))
