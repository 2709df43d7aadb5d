"""Every key a deck may hold: type, unit, default and meaning.

Units are SI throughout (m, kg, s, Pa, J/kg); a dimensionless problem such as
Sod's simply uses consistent units.
"""

import re

from gsph_cli.deck.spec import (
    Derived,
    NamedTables,
    Section,
    TableArray,
    Value,
    Variant,
    at_least,
    closed_interval,
    greater,
    open_interval,
)
from gsph_cli.analysis.monitor import OBSERVABLE_NAMES, PROBE_FIELDS
from gsph_cli.physics.kernels import KERNEL_CODES
from gsph_cli.lattice import LATTICES
from gsph_cli.materials import EOS_KINDS, deck_strength_kinds, is_gas, supports


def folder(v):
    if not v.strip():
        return "must name a folder"
    if "\0" in v:
        return "must not contain a NUL character"
    return None


def identifier(v):
    return None if re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", v) else "must be letters, digits, '_', '.' or '-'"


CASE = Section(
    "What is simulated and for how long.",
    {
        "name": Value("str", "Case name; names the default output folder.", check=identifier),
        "dimension": Value("int", "Number of space dimensions (2 = plane strain, or the meridian plane of "
                           "geometry = rz).", choices=(1, 2, 3)),
        "geometry": Value("str", "'cartesian', or 'rz': axisymmetric, with dimension = 2, coordinates (r, z), "
                          "r >= 0, the axis at r = 0 a mirror, particle masses per radian (rho r dx^2), "
                          "GSPH (its gases summed, scheme.density) or AVSPH.", default="cartesian", choices=("cartesian", "rz")),
        "t_end": Value("float", "Simulated end time.", unit="s", check=greater(0.0)),
        "dt_min_fraction": Value("float", "The run stops as unstable when the time step falls below this "
                                 "fraction of the first one.", default=1e-4, check=open_interval(0.0, 1.0)),
        "domain": Section("A box the particles must stay in; the run stops as unstable when one leaves it. "
                          "No limit without it.", {
                              "min": Value("vector", "Lower corner.", unit="m"),
                              "max": Value("vector", "Upper corner.", unit="m"),
                          }, required=False),
    },
)

SCHEME = Section(
    "The numerical method.",
    {
        "kind": Value("str", "Method: 'gsph', the modified Godunov SPH of Connolly & Iannucci; 'avsph', standard "
                      "SPH with Monaghan's artificial viscosity (the paper's baseline; riemann and reconstruction "
                      "do not apply); 'tlsph', total Lagrangian SPH for solids: neighbours and kernel gradients of "
                      "the t = 0 state, the stress of the deformation gradient, hourglass control and a bulk "
                      "viscosity (no gases, no restart; walls are mirrors the body slides on but cannot leave).",
                      default="gsph", choices=("gsph", "avsph", "tlsph")),
        "hourglass": Value("float", "TLSPH: the hourglass control coefficient alpha (Ganzenmüller 2015), the "
                           "stiffness of the pair springs in units of the p-wave modulus; 0 = off.",
                           default=0.1, check=at_least(0.0)),
        "q_linear": Value("float", "TLSPH: the bulk viscosity's linear coefficient, q = rho (q_quadratic l^2 div^2 - "
                          "q_linear c l div) on compression, l the current particle spacing.", default=0.06,
                          check=at_least(0.0)),
        "q_quadratic": Value("float", "TLSPH: the bulk viscosity's quadratic coefficient (q_linear's formula).",
                             default=1.5, check=at_least(0.0)),
        "av_alpha": Value("float", "AVSPH: Monaghan's linear viscosity coefficient alpha (the paper's a).",
                          default=1.0, check=at_least(0.0)),
        "av_beta": Value("float", "AVSPH: Monaghan's quadratic viscosity coefficient beta (the paper's b).",
                         default=1.0, check=at_least(0.0)),
        "riemann": Value("str", "Riemann solver for P* and v*: exact iterative (ideal gases only) or "
                         "Dukowicz's two-shock (any EOS).", choices=("exact", "two_shock"),
                         default=Derived("exact if every material's EOS supports it (ideal gases), else two_shock",
                                         lambda root, path: "exact" if all(
                                             supports(m["eos"]["kind"], "exact") for m in root["materials"].values())
                                         else "two_shock")),
        "reconstruction": Value("int", "Order of the Riemann states: 1 = particle values, 2 = MUSCL with the "
                                "van Leer limiter (eqs 22-26).", default=2, choices=(1, 2)),
        "kernel": Value("str", "Smoothing kernel of the hydrodynamic stage.", default="gaussian",
                        choices=tuple(KERNEL_CODES)),
        "deviatoric_kernel": Value("str", "Smoothing kernel of the deviatoric stage (strength); must have the "
                                   "support radius of `kernel`.", choices=tuple(KERNEL_CODES),
                                   default=Derived("scheme.kernel", lambda root, path: root["scheme"]["kernel"])),
        "smoothing_factor": Value("float", "Initial smoothing length over particle spacing, h / dx.", default=1.2,
                                  check=greater(0.0)),
        "neighbour_skin": Value("float", "Verlet skin of the pair lists, a fraction of the support: a search lists "
                                "the pairs within kappa (1 + skin) h_ij, and each step keeps those within kappa "
                                "h_ij until a particle has moved too far for the skin (and at each re-sort and "
                                "snapshot). The same pairs as a search every step, summed in another order "
                                "(round-off); 0 = a search every step. TLSPH makes its lists once and "
                                "ignores it.",
                                default=Derived("0.1 if every material has strength (a solid's sound speed far "
                                                "exceeds its flow's: the lists hold for several steps), else 0 (a "
                                                "gas's CFL step uses up such a skin at once)",
                                                lambda root, path: 0.1 if all(
                                                    "strength" in m for m in root["materials"].values()) else 0.0),
                                check=closed_interval(0.0, 1.0)),
        "cfl": Value("float", "Courant number: dt = cfl * min h / (c + |v|).", default=0.3,
                     check=open_interval(0.0, 1.0)),
        "rate_limit": Value("float", "Time-step bound from the rates: dt <= rate_limit * sqrt(h/|a|) and "
                            "dt <= rate_limit * rho/|drho/dt| (on top of the CFL bound); 0 = off.",
                            default=0.25, check=at_least(0.0)),
        "energy": Value("str", "Energy update: 'conservative' uses the time-centred velocity in the energy rate "
                        "(total energy conserved to round-off); 'literal' is eq (28) as printed.",
                        default="conservative", choices=("conservative", "literal")),
        "time_integration": Value("str", "Time integration of the split step: 'euler', the paper's update "
                                  "(rates and Riemann states at t^n, the MUSCL states shifted by c dt, the stress "
                                  "predictor of eq (32) over dt), first order in dt; 'hancock', second order in "
                                  "dt: the Riemann states and the deviatoric force's stress predicted to "
                                  "t^n + dt/2 from the particle gradients (the predictor returned to the yield "
                                  "surface).",
                                  choices=("euler", "hancock"),
                                  default=Derived("hancock with reconstruction = 2 and a material with "
                                                  "strength, else euler",
                                                  lambda root, path: "hancock"
                                                  if root["scheme"]["reconstruction"] == 2 and any(
                                                      "strength" in m for m in root["materials"].values())
                                                  else "euler")),
        "density": Value("str", "Density of the gases (the EOS kinds the material registry calls gases; solids "
                         "always keep the continuity "
                         "density, which holds their free surfaces): 'summation', each particle's mass over its "
                         "kernel volume, rho_i = m_i sum_j W_ij, with h = smoothing_factor (m / rho)^(1/d) "
                         "(core/density.py; follows a gas into near-vacuum); 'continuity', the paper's eq (20) "
                         "for every material. GSPH only (in rz the planar sum over the radius, rho_i = m_i sum_j "
                         "W_ij / r_i).",
                         choices=("summation", "continuity"),
                         default=Derived("summation for GSPH, else continuity",
                                         lambda root, path: "summation" if root["scheme"]["kind"] == "gsph"
                                         else "continuity")),
        "h_max_factor": Value("float", "Upper bound on h as a multiple of each particle's initial h (keeps the "
                              "neighbour search linear when debris expands; its cells are kappa max h wide).",
                              check=at_least(1.0),
                              default=Derived("4; with the summation density and a gas, 64^(1/d) (the same bound, "
                                              "64, on the growth of a cell's volume, (h / h0)^d: 64 in 1D, 8 in 2D, 4 in 3D)",
                                              lambda root, path: {1: 64.0, 2: 8.0, 3: 4.0}[root["case"]["dimension"]]
                                              if root["scheme"]["density"] == "summation" and any(
                                                  is_gas(m["eos"]["kind"])
                                                  for m in root["materials"].values()) else 4.0)),
    },
    required=False,
)

MATERIAL = Section(
    "A material: an equation of state and, for a solid, optionally a strength model.",
    {
        "density": Value("float", "Reference density rho0 (required by the solid EOS; default density of "
                         "its bodies).", unit="kg/m^3", default=None, check=greater(0.0)),
        "eos": Variant("Equation of state, chosen by `kind` (one module of gsph_cli/materials each).",
                       {name: kind.section for name, kind in EOS_KINDS.items()}),
        "strength": Variant("Strength model, chosen by `kind` (one module of gsph_cli/materials each); without it "
                            "the material has no strength and skips the deviatoric stage.", deck_strength_kinds(),
                            required=False),
    },
)

BOX = Section(
    "Axis-aligned box (a segment in 1D, a rectangle in 2D).",
    {
        "min": Value("vector", "Lower corner, one component per dimension.", unit="m"),
        "max": Value("vector", "Upper corner, one component per dimension.", unit="m"),
    },
)

SPHERE = Section(
    "Ball (a segment in 1D, a disc in 2D).",
    {
        "centre": Value("vector", "Centre, one component per dimension.", unit="m"),
        "radius": Value("float", "Radius.", unit="m", check=greater(0.0)),
    },
)


CYLINDER = Section(
    "Solid cylinder (3D): the axis runs from `base` along `axis` for `length`.",
    {
        "base": Value("vector", "Centre of the base disc.", unit="m"),
        "axis": Value("vector", "Direction of the axis (normalised by gsph).", unit="m"),
        "radius": Value("float", "Radius.", unit="m", check=greater(0.0)),
        "length": Value("float", "Length along the axis.", unit="m", check=greater(0.0)),
    },
)


SINE_MODE = Section(
    "A sinusoidal mode: v += amplitude * sin(2 pi x[axis] / wavelength + phase).",
    {
        "amplitude": Value("vector", "Velocity amplitude, one component per dimension.", unit="m/s"),
        "axis": Value("int", "The axis the mode varies along: 0 = x, 1 = y, 2 = z.", choices=(0, 1, 2)),
        "wavelength": Value("float", "Wavelength.", unit="m", check=greater(0.0)),
        "phase": Value("float", "Phase at x[axis] = 0.", unit="rad", default=0.0),
    },
)

RIGID_ROTATION = Section(
    "A rigid rotation (2D, 3D): v += omega x (x - centre).",
    {
        "centre": Value("vector", "A point of the rotation axis, one component per dimension.", unit="m"),
        "omega": Value("vector", "Angular velocity [wx, wy, wz]; in 2D only wz may be non-zero.", unit="rad/s"),
    },
)


def _default_lattice(root, path):
    """Fitted, but cubic for a carving body (it fills a hole cut from cubic cells) and for a
    round shape in rz (its rings' masses per radian are not exact)."""
    body = root["bodies"][path[1]]
    rz_round = root["case"]["geometry"] == "rz" and body["shape"]["kind"] != "box"
    return "cubic" if body["carve"] or rz_round else "fitted"


def _zero_velocity(root, path):
    return [0.0] * root["case"]["dimension"]


BODY = Section(
    "A body: a region filled with particles (see `lattice`), and its initial state.",
    {
        "name": Value("str", "Body name (stored with each particle as its body id).",
                      default=Derived("body<index>", lambda root, path: f"body{path[1]}"), check=identifier),
        "material": Value("str", "Name of a material of [materials]."),
        "shape": Variant("Region the particles fill, chosen by `kind`.",
                         {"box": BOX, "sphere": SPHERE, "cylinder": CYLINDER}),
        "spacing": Value("float", "Lattice spacing dx: the particles' pitch (see `lattice`); every particle of the "
                         "body starts with h = smoothing_factor * dx.", unit="m", check=greater(0.0)),
        "density": Value("float", "Initial density.", unit="kg/m^3", check=greater(0.0),
                         default=Derived("the material's density",
                                         lambda root, path: root["materials"].get(
                                             root["bodies"][path[1]]["material"], {}).get("density"))),
        "pressure": Value("float", "Initial pressure (give this or internal_energy).", unit="Pa",
                          default=None),
        "internal_energy": Value("float", "Initial specific internal energy (give this or pressure).",
                                 unit="J/kg", default=None, check=at_least(0.0)),
        "lattice": Value("str", "Particle layout. \"fitted\": a lattice fitted to the shape (a box's cells "
                         "flush with every face, the cubic layout when the spacing divides every extent; rings in "
                         "discs and cylinder layers; shells in spheres) whose masses add up to density * the "
                         "shape's exact volume, each particle's volume within 0.69-1.25 of its cell, about "
                         "spacing^dimension. \"cubic\": the cells of a square lattice of pitch spacing whose "
                         "centres fall inside the shape, each of mass density * spacing^dimension; a staircase, too "
                         "heavy or light (the 3D copper Taylor bar +3.45% at 0.4 mm), as gsph laid out every body "
                         "before the fitted lattice. The default is fitted (the mass, momentum and energy of the "
                         "body are right), but cubic for a carving body: it fills a hole cut from the earlier "
                         "bodies' lattice cells, which its own cells fill exactly.",
                         default=Derived("\"fitted\"; \"cubic\" if carve", _default_lattice), choices=LATTICES),
        "carve": Value("bool", "Remove the particles of earlier bodies that lie inside this body's shape "
                       "(an inclusion, a hot spot); otherwise overlapping bodies are refused.", default=False),
        "velocity": Value("vector", "Initial velocity.", unit="m/s",
                          default=Derived("zero vector", _zero_velocity)),
        "velocity_field": Variant("A velocity that varies in space, added to `velocity`, chosen by `kind`.",
                                  {"sine": SINE_MODE, "rotation": RIGID_ROTATION}, required=False),
        "clip": Section("Keep only the lattice points in the box min <= x < max (a half or quarter model "
                        "whose cut faces lie on symmetry walls); no clip without it.", {
                            "min": Value("vector", "Keep only the lattice points with every component >= min (cut "
                                         "a half or quarter model for symmetry walls); unbounded below without it.",
                                         unit="m", default=None),
                            "max": Value("vector", "Keep only the lattice points with every component < max; "
                                         "unbounded above without it.", unit="m", default=None),
                        }, required=False),
    },
)

WALL = Section(
    "A rigid frictionless wall: the plane through `point` with normal `normal`, pointing into the "
    "bodies. Particles near it see mirrored ghost particles.",
    {
        "point": Value("vector", "A point of the wall plane.", unit="m"),
        "normal": Value("vector", "Normal of the plane, towards the bodies (normalised by gsph).", unit="m"),
    },
)

PERIODIC = Section(
    "A periodic axis: what leaves [min, max) along it comes back at the other end.",
    {
        "axis": Value("int", "Axis index: 0 = x, 1 = y, 2 = z.", choices=(0, 1, 2)),
        "min": Value("float", "Lower end of the period.", unit="m"),
        "max": Value("float", "Upper end of the period.", unit="m"),
    },
)

OUTPUT = Section(
    "Where and how often snapshots are written. The initial and final states are always written.",
    {
        "dir": Value("str", "Output folder (relative to the working directory).", check=folder,
                     default=Derived("out/<case.name>", lambda root, path: f"out/{root['case']['name']}")),
        "every": Value("float", "Simulated time between snapshots; 0 = off.", unit="s",
                       default=Derived("t_end / 10", lambda root, path: root["case"]["t_end"] / 10.0),
                       check=at_least(0.0)),
        "every_steps": Value("int", "Steps between snapshots; 0 = off.", default=0, check=at_least(0)),
        "formats": Value("str_list", "Files to write: hdf5 snapshots, an xdmf series over them (needs hdf5), "
                         "vtu files with a pvd collection.", default=["hdf5", "xdmf", "vtu"],
                         choices=("hdf5", "xdmf", "vtu")),
        "precision": Value("str", "Floating-point fields in the files: float64, or float32 for half the size "
                           "(positions stay float64; a restart from a float32 snapshot is not bitwise).",
                           default="float64", choices=("float64", "float32")),
        "hdf5_compression": Value("str", "Compression of the HDF5 datasets: none, gzip (level 1, with shuffle; "
                                  "ParaView reads it), or lzf (h5py only: ParaView cannot read it, so not "
                                  "with xdmf).", default="none", choices=("none", "gzip", "lzf")),
        "vtu_compression": Value("str", "Compression of the VTU files: zlib (ParaView reads it), or none.",
                                 default="zlib", choices=("zlib", "none")),
        "vtu_every": Value("int", "Write the VTU of every Nth snapshot only (the first and last always); the "
                           "HDF5 keeps them all.", default=1, check=at_least(1)),
    },
    required=False,
)

PROBE = Section(
    "A point fixed in space where fields are sampled over time (a column of observables.csv per field): "
    "the kernel-weighted (Shepard) average of the particles whose support covers it, empty when none does.",
    {
        "name": Value("str", "Probe name (heads its columns).",
                      default=Derived("probe<index>", lambda root, path: f"probe{path[1]}"), check=identifier),
        "point": Value("vector", "Where the probe sits.", unit="m"),
        "fields": Value("str_list", "Fields sampled; velocity gives one column per component.",
                        default=["pressure"], choices=PROBE_FIELDS),
    },
)

OBSERVABLES = Section(
    "Quantities of the whole run recorded over time in observables.csv beside history.csv, with the probes.",
    {
        "names": Value("str_list", "Observables: bar_length (extent along the last axis plus a spacing), "
                       "face_width and face_radius (the impact face, within two spacings of the lowest particle), "
                       "max_pressure, min_pressure and kinetic_energy, each per body; wall_force, the force the "
                       "walls exert on the particles (N; per metre of depth in 2D, per m^2 in 1D), per axis.",
                       default=[], choices=OBSERVABLE_NAMES),
        "every_steps": Value("int", "Steps between rows of observables.csv (the first and last steps always).",
                             default=1, check=at_least(1)),
    },
    required=False,
)

DECK = Section(
    "A gsph input deck.",
    {
        "case": CASE,
        "scheme": SCHEME,
        "materials": NamedTables("Materials, each under its own name: [materials.<name>].", MATERIAL),
        "bodies": TableArray("Bodies: [[bodies]], addressed as bodies.0, bodies.1, ...", BODY),
        "walls": TableArray("Rigid walls: [[walls]], none by default.", WALL, min_items=0),
        "periodic": TableArray("Periodic axes: [[periodic]], none by default.", PERIODIC, min_items=0),
        "output": OUTPUT,
        "probes": TableArray("Probes: [[probes]], none by default.", PROBE, min_items=0),
        "observables": OBSERVABLES,
    },
)
