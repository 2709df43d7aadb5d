"""The field registry: every per-particle field, in one table.

A row says what the field is (its Particles attribute and unit), how a ghost row gets it
(the kind Boundaries.refresh takes; None: the loops never read it at a neighbour, so it
has no ghost rows), whether a step changes it (the runner keeps those for the rollback of
a rejected step), and under which name snapshots hold it (None: not written). The stepper's
buffers, the runner's rollback, the snapshot writer and the restart reader all read it from
here. A new field: a Particles attribute and a row here.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class FieldSpec:
    name: str  # the Particles attribute
    unit: str
    shape: str  # "vector" (N, d), "scalar" (N,), "tensor" (N, 3, 3), "id" (N,) integers
    ghost: str | None  # Boundaries.refresh kind of its ghost rows; None: no ghost rows
    evolved: bool  # changed by a step
    snapshot: str | None  # dataset name in a snapshot
    strength: bool = False  # written only when some material has strength
    positive: bool = False  # a restart refuses a value <= 0
    since_start: bool = True  # False: a restart from an older snapshot that lacks it takes zeros
    dtype: str = "float64"  # of the Particles array


# In snapshot order (the order of the datasets and columns of every format).
FIELDS = (
    FieldSpec("x", "m", "vector", "position", True, "position"),
    FieldSpec("tau", "Pa", "tensor", "deviator", True, "stress_deviator", strength=True),
    FieldSpec("eps_p", "1", "scalar", None, True, "plastic_strain", strength=True),
    FieldSpec("w_p", "J/kg", "scalar", None, True, "plastic_work", strength=True, since_start=False),
    FieldSpec("w_dev", "J/kg", "scalar", None, True, "deviatoric_work", strength=True, since_start=False),
    FieldSpec("v", "m/s", "vector", "vector", True, "velocity"),
    FieldSpec("rho", "kg/m^3", "scalar", "scalar", True, "density", positive=True),
    FieldSpec("p", "Pa", "scalar", "scalar", False, "pressure"),
    FieldSpec("e", "J/kg", "scalar", None, True, "internal_energy"),
    FieldSpec("c", "m/s", "scalar", "scalar", False, "sound_speed"),
    FieldSpec("h", "m", "scalar", "scalar", True, "smoothing_length", positive=True),
    FieldSpec("h0", "m", "scalar", None, False, "initial_smoothing_length", positive=True),
    FieldSpec("m", "kg", "scalar", "scalar", False, "mass", positive=True),
    FieldSpec("mat", "1", "id", "scalar", False, "material_id", dtype="int32"),
    FieldSpec("body", "1", "id", None, False, "body_id", dtype="int32"),
    FieldSpec("pid", "1", "id", None, False, "particle_id", dtype="int64"),
)

BY_NAME = {f.name: f for f in FIELDS}
# Fields read at a neighbour j, with the kind of their ghost rows.
EXTENDED = {f.name: f.ghost for f in FIELDS if f.ghost is not None}
# What a step changes: kept from the step before so that an unstable step can be undone.
EVOLVED = tuple(f.name for f in FIELDS if f.evolved)


def evolved(strength: bool) -> tuple[str, ...]:
    """What a step of a case changes: without strength no stage writes the strength fields."""
    return tuple(name for name in EVOLVED if strength or not BY_NAME[name].strength)
