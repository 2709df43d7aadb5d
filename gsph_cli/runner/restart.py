"""Reading the snapshot a run restarts from, and refusing one that does not belong.

Every dataset is checked for presence, shape, dtype, finiteness and range before a value
reaches the core (a material id out of range would be an out-of-bounds read of the
material table), and the snapshot's resolved deck, stored in every snapshot, must equal
the deck's but for case.t_end and the output keys (unless forced).
"""

import json
import math
import tomllib
from pathlib import Path

import h5py
import numpy as np

from gsph_cli.case import Case
from gsph_cli.core.fields import FIELDS
from gsph_cli.core.state import Particles
from gsph_cli.runner.simulation import Restart, Totals

# Keys a restart may change: how far to run, and what is written on the way.
MAY_DIFFER = ("case.t_end", "output")
_POSITIVE = tuple(f.snapshot for f in FIELDS if f.positive)
_IDS = tuple(f.snapshot for f in FIELDS if f.shape == "id")
_SHAPES = {"vector": (3,), "scalar": (), "tensor": (3, 3), "id": ()}


class RestartError(Exception):
    """The snapshot cannot be restarted from with this deck; str() gives one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("\n".join(problems))


def load_restart(path: Path, case: Case, particles: int, force: bool) -> tuple[Restart, str, list[str], str | None]:
    """The restart state of the snapshot at path, its run id, the deck keys that differ
    (allowed only when force), and the gsph_source of the code that wrote it (None from a
    version that did not record it). RestartError says everything that is wrong."""
    try:
        with h5py.File(path, "r") as f:
            attrs, data, problems = _read(f, case, particles)
    except OSError as exc:
        raise RestartError([f"cannot read it as an HDF5 snapshot ({exc})"]) from None
    if problems:
        raise RestartError(problems)
    differs = deck_differences(attrs["deck"], case.deck)
    if differs and not force:
        raise RestartError(["its deck differs from this one (only case.t_end and output keys may change): "
                            + "; ".join(differs) + " (restart with the deck that wrote it, its deck.toml, or pass "
                            "--force-restart)"])
    restart = Restart(_particles(data, case.dimension), attrs["time"], attrs["step"], attrs["initial_totals"])
    return restart, attrs["run_id"], differs, attrs["gsph_source"]


def _read(f: h5py.File, case: Case, n: int) -> tuple[dict, dict, list[str]]:
    problems: list[str] = []
    attrs = {"time": _number(f, "time", problems), "step": _integer(f, "step", problems),
             "dimension": _integer(f, "dimension", problems), "deck": _text(f, "deck", problems),
             "run_id": _text(f, "run_id", problems), "initial_totals": _totals(f, case.dimension, problems),
             "gsph_source": _text(f, "gsph_source", []) if "gsph_source" in f.attrs else None}
    t = attrs["time"]
    if t is not None and not (math.isfinite(t) and 0.0 <= t < case.t_end):
        problems.append(f"time: must be finite, >= 0 and before case.t_end = {case.t_end:g} s, got {t!r}"
                        + (" (raise t_end with --set case.t_end=...)" if math.isfinite(t) and t >= case.t_end else ""))
    if attrs["step"] is not None and attrs["step"] < 0:
        problems.append(f"step: must be >= 0, got {attrs['step']}")
    if attrs["dimension"] is not None and attrs["dimension"] != case.dimension:
        problems.append(f"dimension: the snapshot is {attrs['dimension']}D, the deck is {case.dimension}D")
    # Every field of the registry that snapshots hold; the strength fields only with strength
    # (zero without), those an older version did not write only if present (zero if not).
    shapes = {field.snapshot: (n,) + _SHAPES[field.shape] for field in FIELDS
              if field.snapshot is not None and (case.materials.any_strength or not field.strength)
              and (field.since_start or field.snapshot in f)}
    pos = f.get("position")
    if isinstance(pos, h5py.Dataset) and pos.ndim >= 1 and pos.shape[0] != n:
        problems.append(f"the snapshot has {pos.shape[0]} particles, the deck makes {n}; restart with the deck that "
                        f"wrote it (its deck.toml)")
        return attrs, {}, problems
    data = {}
    for name, shape in shapes.items():
        value = _dataset(f, name, shape, "iu" if name in _IDS else "f", problems)
        if value is not None:
            data[name] = value
    if not problems:
        _check_values(data, case, problems)
    return attrs, data, problems


def _attr(f, name, problems):
    try:
        return f.attrs[name]
    except KeyError:
        problems.append(f"{name}: missing (not a snapshot of a gsph run that a restart can continue)")
    except Exception as exc:  # noqa: BLE001  (an attribute h5py cannot read)
        problems.append(f"{name}: unreadable ({exc})")
    return None


def _number(f, name, problems) -> float | None:
    v = _attr(f, name, problems)
    if v is None:
        return None
    if np.ndim(v) != 0 or isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        problems.append(f"{name}: must be a number, got {v!r}")
        return None
    return float(v)


def _integer(f, name, problems) -> int | None:
    v = _attr(f, name, problems)
    if v is None:
        return None
    if np.ndim(v) != 0 or isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        problems.append(f"{name}: must be an integer, got {v!r}")
        return None
    return int(v)


def _text(f, name, problems) -> str | None:
    v = _attr(f, name, problems)
    if isinstance(v, bytes):
        v = v.decode("utf-8", errors="replace")
    if v is not None and not isinstance(v, str):
        problems.append(f"{name}: must be text, got {v!r}")
        return None
    return v


def _totals(f, dimension: int, problems) -> Totals | None:
    text = _text(f, "initial_totals", problems)
    if text is None:
        return None
    try:
        t = Totals.from_json(text)
        values = [t.mass, t.energy, t.momentum_scale, *np.asarray(t.momentum, dtype=float).ravel()]
        if len(t.momentum) != dimension or not all(math.isfinite(float(v)) for v in values):
            raise ValueError
    except (ValueError, TypeError, KeyError, AttributeError):
        problems.append(f"initial_totals: must be the run's initial mass, momentum ({dimension} components) and "
                        f"energy, finite, got {text[:80]!r}")
        return None
    return t


def _dataset(f, name: str, shape: tuple, kinds: str, problems) -> np.ndarray | None:
    obj = f.get(name)
    if not isinstance(obj, h5py.Dataset):
        problems.append(f"{name}: missing" if obj is None else f"{name}: must be a dataset, got a group")
        return None
    if obj.shape != shape:
        problems.append(f"{name}: must have shape {shape}, got {obj.shape}")
        return None
    if obj.dtype.kind not in kinds:
        what = "integers" if kinds == "iu" else "floating-point numbers"
        problems.append(f"{name}: must hold {what}, got dtype {obj.dtype}")
        return None
    return obj[...]


def _check_values(d: dict, case: Case, problems) -> None:
    n, dim = d["density"].shape[0], case.dimension
    for name, value in d.items():
        if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
            problems.append(f"{name}: must be finite, got {value[~np.isfinite(value)].ravel()[0]!r}")
    for name in _POSITIVE:
        if not np.all(d[name] > 0):
            problems.append(f"{name}: must be > 0, got {d[name].min()!r}")
    for name in ("position", "velocity"):
        if dim < 3 and np.any(d[name][:, dim:] != 0):
            problems.append(f"{name}: has components beyond the deck's {dim} dimension(s): a snapshot of another "
                            f"case")
    for name, count in (("material_id", len(case.materials.names)), ("body_id", len(case.body_names))):
        bad = (d[name] < 0) | (d[name] >= count)
        if np.any(bad):
            problems.append(f"{name}: must be in 0..{count - 1}, got {d[name][bad][0]}")
    pid = d["particle_id"]
    if not np.array_equal(np.sort(pid), np.arange(n)):
        problems.append(f"particle_id: must number the particles 0..{n - 1}, each once")


def _particles(d: dict, dimension: int) -> Particles:
    n = d["density"].shape[0]
    values = {}
    for f in FIELDS:
        if f.snapshot not in d:  # a strength field of a fluid run, or one an older version lacks
            values[f.name] = np.zeros((n,) + _SHAPES[f.shape])
        elif f.shape == "vector":
            values[f.name] = np.ascontiguousarray(d[f.snapshot][:, :dimension], dtype=f.dtype)
        else:
            values[f.name] = np.ascontiguousarray(d[f.snapshot], dtype=f.dtype)
    return Particles(**values)


def deck_differences(snapshot_deck: str, deck: dict) -> list[str]:
    """The keys, outside MAY_DIFFER, whose values differ between the snapshot's resolved
    deck (TOML text) and this deck, as "key: old -> new"."""
    try:
        old = _flatten(tomllib.loads(snapshot_deck))
    except (tomllib.TOMLDecodeError, RecursionError, ValueError):
        return ["the snapshot's deck attribute is not a TOML deck"]
    new = _flatten(deck)
    keys = sorted(k for k in old.keys() | new.keys()
                  if not any(k == m or k.startswith(m + ".") for m in MAY_DIFFER) and old.get(k) != new.get(k))
    return [f"{k}: {_show(old.get(k))} in the snapshot, {_show(new.get(k))} now" for k in keys]


def _flatten(node, prefix: str = "") -> dict:
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list) and any(isinstance(v, (dict, list)) for v in node):
        items = ((str(k), v) for k, v in enumerate(node))
    else:
        return {prefix: node}
    out = {}
    for k, v in items:
        out |= _flatten(v, f"{prefix}.{k}" if prefix else str(k))
    return out


def _show(value) -> str:
    return "unset" if value is None else json.dumps(value, default=str)
