"""Deck text -> resolved plain data, or a DeckError naming every bad key.

Three passes: the TOML syntax, the structure against the schema (unknown keys,
types, ranges, choices, defaults filled), then the rules that tie keys together
(a body's material exists, vectors have one component per dimension, ...).
"""

import copy
import difflib
import math
import os
import re
import stat
import sys
import tomllib
from dataclasses import dataclass

from gsph_cli.deck.schema import DECK
from gsph_cli.deck.spec import Derived, NamedTables, Section, TableArray, Value, Variant
from gsph_cli.materials import EOS_KINDS, is_gas, material_rules, supports
from gsph_cli.physics.kernels import KERNEL_CODES, SUPPORT


@dataclass(frozen=True)
class DeckIssue:
    path: str  # dotted key path, e.g. "materials.gas.eos.gamma"; "" for the whole deck
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class DeckError(Exception):
    """A deck that cannot be run; str() gives one line per problem."""

    def __init__(self, issues: list[DeckIssue], source: str = ""):
        self.issues = issues
        self.source = source
        super().__init__(str(self))

    def __str__(self) -> str:
        prefix = f"{self.source}: " if self.source else ""
        return "\n".join(prefix + str(issue) for issue in self.issues)


def dotted(path: tuple) -> str:
    return ".".join(str(p) for p in path)


def show(value) -> str:
    """A value as the user would have typed it in TOML."""
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "[" + ", ".join(show(v) for v in value) + "]"
    return repr(value)


def _kind_name(value) -> str:
    return {bool: "boolean", int: "integer", float: "number", str: "string", list: "array",
            dict: "table"}.get(type(value), type(value).__name__)


# Deeper nesting than this is no deck (and would exhaust Python's recursion limit).
MAX_DEPTH = 32
# A deck or sweep file is a few kilobytes; this keeps /dev/zero and the like out of memory.
MAX_FILE_BYTES = 1 << 24


def read_text_file(path, what: str, key: str = "", source: str = "") -> str:
    """The UTF-8 text of a deck or sweep file; DeckError (naming key) for anything that is
    not a regular, readable, UTF-8 file of sensible size (a FIFO would block, /dev/zero
    never end)."""
    def refuse(why):
        return DeckError([DeckIssue(key, f"cannot read {what}: {why}")], source or str(path))

    try:
        with open(path, "rb", opener=lambda p, flags: os.open(p, flags | os.O_NONBLOCK)) as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise refuse("not a regular file")
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise refuse(exc.strerror or exc) from None
    if len(data) > MAX_FILE_BYTES:
        raise refuse(f"larger than {MAX_FILE_BYTES >> 20} MiB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise refuse(f"not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start})") from None


def depth_issue(data) -> str | None:
    """A message if data nests tables or arrays deeper than MAX_DEPTH (checked without recursion)."""
    stack = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            return f"tables and arrays nest more than {MAX_DEPTH} deep"
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        stack.extend((child, depth + 1) for child in children)
    return None


def parse_toml(text: str, source: str = "") -> dict:
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise DeckError([DeckIssue("", f"TOML nested too deeply (at most {MAX_DEPTH} levels)")], source) from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        where = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        what = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg)
        if where:
            what = f"TOML syntax error at line {where.group(1)}, column {where.group(2)}: {what}"
        else:
            what = f"TOML syntax error: {what}"
        raise DeckError([DeckIssue("", what)], source) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise DeckError([DeckIssue("", f"TOML value error: {exc}")], source) from None
    issue = depth_issue(data)
    if issue:
        raise DeckError([DeckIssue("", issue)], source)
    return data


class _Resolver:
    def __init__(self):
        self.issues: list[DeckIssue] = []
        self.derived: list[tuple[tuple, Derived]] = []

    def fail(self, path: tuple, message: str) -> None:
        self.issues.append(DeckIssue(dotted(path), message))

    # -- structure -----------------------------------------------------------
    def section(self, node: Section, data, path: tuple) -> dict:
        if not isinstance(data, dict):
            self.fail(path, f"must be a table, got {show(data)}")
            return {}
        out = {}
        for key in data:
            if key not in node.keys:
                close = difflib.get_close_matches(key, list(node.keys), n=1, cutoff=0.6)
                hint = f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(node.keys)}"
                self.fail(path + (key,), f"unknown key{hint}")
        for key, child in node.keys.items():
            sub = path + (key,)
            if key in data:
                out[key] = self.node(child, data[key], sub)
            elif isinstance(child, Value):
                if child.required:
                    self.fail(sub, "required key is missing")
                elif isinstance(child.default, Derived):
                    self.derived.append((sub, child.default))
                elif child.default is not None:
                    out[key] = copy.deepcopy(child.default)
            elif isinstance(child, (NamedTables, TableArray)):
                if child.min_items > 0:
                    self.fail(sub, "required: at least one entry")
                else:
                    out[key] = [] if isinstance(child, TableArray) else {}
            elif child.required:
                self.fail(sub, "required table is missing")
            elif isinstance(child, Section) and all(
                    not (isinstance(v, Value) and v.required) for v in child.keys.values()):
                out[key] = self.section(child, {}, sub)  # every key of it has a default
            # else: an optional table that is absent stays absent
        return out

    def node(self, node, data, path: tuple):
        if isinstance(node, Value):
            return self.value(node, data, path)
        if isinstance(node, Section):
            return self.section(node, data, path)
        if isinstance(node, Variant):
            return self.variant(node, data, path)
        if isinstance(node, NamedTables):
            if not isinstance(data, dict):
                self.fail(path, f"must be a table of named entries, got {show(data)}")
                return {}
            if len(data) < node.min_items:
                self.fail(path, "required: at least one entry")
            return {name: self.section(node.item, item, path + (name,)) for name, item in data.items()}
        if isinstance(node, TableArray):
            if not isinstance(data, list):
                self.fail(path, f"must be an array of tables ([[{dotted(path)}]]), got {show(data)}")
                return []
            if len(data) < node.min_items:
                self.fail(path, "required: at least one entry")
            return [self.section(node.item, item, path + (k,)) for k, item in enumerate(data)]
        raise TypeError(node)

    def variant(self, node: Variant, data, path: tuple) -> dict:
        if not isinstance(data, dict):
            self.fail(path, f"must be a table with a 'kind' key, got {show(data)}")
            return {}
        kind = data.get("kind")
        if kind is None:
            self.fail(path + ("kind",), f"required key is missing (one of {_choices(node.kinds)})")
            return {}
        if not isinstance(kind, str) or kind not in node.kinds:
            self.fail(path + ("kind",), _bad_choice(kind, tuple(node.kinds)))
            return {}
        rest = {k: v for k, v in data.items() if k != "kind"}
        return {"kind": kind, **self.section(node.kinds[kind], rest, path)}

    def value(self, node: Value, data, path: tuple):
        got = f"got {show(data)}"
        if node.kind == "str":
            if not isinstance(data, str):
                self.fail(path, f"must be a string, {got} ({_kind_name(data)})")
                return data
        elif node.kind == "int":
            if isinstance(data, bool) or not isinstance(data, int):
                self.fail(path, f"must be an integer, {got} ({_kind_name(data)})")
                return data
        elif node.kind == "float":
            if isinstance(data, bool) or not isinstance(data, (int, float)):
                self.fail(path, f"must be a number, {got} ({_kind_name(data)})")
                return data
            data = _as_float(data)
            if not math.isfinite(data):
                self.fail(path, f"must be a finite number, {got if len(got) < 60 else 'got a huge number'}")
                return data
        elif node.kind == "bool":
            if not isinstance(data, bool):
                self.fail(path, f"must be true or false, {got}")
                return data
        elif node.kind == "vector":
            if not isinstance(data, list) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(_as_float(x))
                    for x in data):
                self.fail(path, f"must be an array of finite numbers, {got if len(got) < 80 else 'got ' + str(len(data)) + ' values'}")
                return data
            data = [float(x) for x in data]
        elif node.kind == "table":
            if not isinstance(data, dict):
                self.fail(path, f"must be a table, {got}")
                return data
        elif node.kind == "str_list":
            if not isinstance(data, list) or not all(isinstance(x, str) for x in data):
                self.fail(path, f"must be an array of strings, {got}")
                return data
            if node.choices:
                for x in data:
                    if x not in node.choices:
                        self.fail(path, _bad_choice(x, node.choices))
                        return data
        if node.choices and node.kind != "str_list" and data not in node.choices:
            self.fail(path, _bad_choice(data, node.choices))
            return data
        if node.check is not None:
            complaint = node.check(data)
            if complaint:
                self.fail(path, f"{complaint}, {got}")
        return data


def _as_float(x) -> float:
    """float(x), or inf for an integer too large for a float (TOML integers are unbounded)."""
    try:
        return float(x)
    except OverflowError:
        return math.inf


def _choices(options) -> str:
    return ", ".join(show(o) for o in options)


def _bad_choice(value, options) -> str:
    msg = f"must be one of {_choices(options)}, got {show(value)}"
    if isinstance(value, str):
        close = difflib.get_close_matches(value, [o for o in options if isinstance(o, str)], n=1, cutoff=0.5)
        if close:
            msg += f"; did you mean {show(close[0])}?"
    return msg


MAX_PARTICLES = 20_000_000  # about 20 GB of state in 3D: more than this machine class holds
MAX_SNAPSHOTS = 100_000
# h / dx beyond this gives each particle ~(2 kappa factor)^d neighbours: no longer SPH, only slow.
MAX_SMOOTHING_FACTOR = 10.0
# A Courant number below this would take a million times the steps the CFL limit allows.
MIN_CFL = 1e-6


def particle_estimate(body: dict, dim: int) -> float:
    """Roughly how many particles a body's lattice holds (volume / spacing^d)."""
    shape, dx = body["shape"], body["spacing"]
    if shape["kind"] == "box":
        volume = math.prod(max(hi - lo, 0.0) for lo, hi in zip(shape["min"], shape["max"]))
    elif shape["kind"] == "sphere":
        volume = {1: 2.0, 2: math.pi, 3: 4.0 / 3.0 * math.pi}[dim] * _power(shape["radius"], dim)
    else:
        volume = math.pi * _power(shape["radius"], 2) * shape["length"]
    cell = _power(dx, dim)
    return volume / cell if cell > 0 else math.inf


def _power(x: float, n: int) -> float:
    """x**n, inf where it overflows (Python's float ** raises)."""
    try:
        return x**n
    except OverflowError:
        return math.inf


def _set(root: dict, path: tuple, value) -> None:
    node = root
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def resolve_structure(schema: Section, data: dict, source: str = "") -> tuple[dict, "_Resolver"]:
    """The structural pass of any schema (the deck's, a sweep file's): unknown keys, types,
    ranges and choices checked, defaults filled; DeckError naming every bad key."""
    r = _Resolver()
    resolved = r.section(schema, data, ())
    if r.issues:
        raise DeckError(r.issues, source)
    for path, derived in r.derived:
        _set(resolved, path, derived.compute(resolved, path))
    return resolved, r


def resolve(data: dict, source: str = "") -> dict:
    """Validate parsed TOML against the deck schema; return it with every default filled."""
    resolved, r = resolve_structure(DECK, data, source)
    _check_consistency(resolved, r)
    if r.issues:
        raise DeckError(r.issues, source)
    return resolved


def _check_monitor(deck: dict, r: _Resolver) -> None:
    """Probes and observables that the case can give."""
    dim = deck["case"]["dimension"]
    names = set()
    for k, probe in enumerate(deck["probes"]):
        if len(probe["point"]) != dim:
            r.fail(("probes", k, "point"), f"must have {dim} component{'s' if dim > 1 else ''} (case.dimension = "
                                           f"{dim}), got {show(probe['point'])}")
        if probe["name"] in names:
            r.fail(("probes", k, "name"), f"another probe has this name, got {show(probe['name'])}")
        names.add(probe["name"])
    wanted = deck["observables"]["names"]
    if "wall_force" in wanted and not deck["walls"]:
        r.fail(("observables", "names"), 'wall_force needs [[walls]], and the deck has none, got "wall_force"')
    for face in ("face_width", "face_radius"):
        if face in wanted and dim == 1:
            r.fail(("observables", "names"), f'{face} needs case.dimension 2 or 3, got "{face}"')


def _check_axisymmetric(deck: dict, r: _Resolver) -> None:
    """rz: the meridian plane of a 2D run (GSPH or AVSPH); bodies at r >= 0, walls normal to z or r, no
    periodic r."""
    if deck["case"]["dimension"] != 2:
        r.fail(("case", "geometry"), f"rz needs case.dimension = 2 (r, z), got dimension {deck['case']['dimension']}")
        return
    for b, body in enumerate(deck["bodies"]):
        shape = body["shape"]
        if shape["kind"] == "box" and len(shape["min"]) == 2 and shape["min"][0] < 0.0:
            r.fail(("bodies", b, "shape", "min"), f"rz: a body lies at r < 0 (r = min[0]), got {show(shape['min'])}")
        if shape["kind"] != "box" and body.get("lattice") == "fitted":
            r.fail(("bodies", b, "lattice"), "rz: a fitted lattice is for boxes only (its rings' masses per radian "
                                             "would not be exact), got \"fitted\"")
        if shape["kind"] == "sphere" and len(shape["centre"]) == 2 and shape["centre"][0] != 0.0 \
                and shape["centre"][0] < shape["radius"]:
            r.fail(("bodies", b, "shape", "centre"), f"rz: the disc reaches r < 0 (a ball is centred on the axis, "
                                                     f"centre[0] = 0), got {show(shape['centre'])}")
    for k, wall in enumerate(deck["walls"]):
        normal = wall["normal"]
        if len(normal) == 2 and any(normal) and not (normal[0] == 0.0 or normal[1] == 0.0):
            r.fail(("walls", k, "normal"), f"rz: a wall must be normal to z or to r, got {show(normal)}")
    for k, per in enumerate(deck["periodic"]):
        if per["axis"] == 0:
            r.fail(("periodic", k, "axis"), "rz: r cannot be periodic (axis 0 is r), got 0")


def _check_velocity_field(field: dict | None, dim: int, path: tuple, r: _Resolver) -> None:
    """A velocity field's vectors and axis fit the dimension."""
    if field is None:
        return
    s = "s" if dim > 1 else ""
    if field["kind"] == "sine":
        if len(field["amplitude"]) != dim:
            r.fail(path + ("amplitude",), f"must have {dim} component{s} (case.dimension = {dim}), "
                                          f"got {show(field['amplitude'])}")
        if field["axis"] >= dim:
            r.fail(path + ("axis",), f"must be below case.dimension = {dim}, got {show(field['axis'])}")
        return
    if dim == 1:
        r.fail(path + ("kind",), "a rotation needs case.dimension 2 or 3, got dimension 1")
        return
    if len(field["centre"]) != dim:
        r.fail(path + ("centre",), f"must have {dim} components (case.dimension = {dim}), "
                                   f"got {show(field['centre'])}")
    if len(field["omega"]) != 3:
        r.fail(path + ("omega",), f"must have 3 components [wx, wy, wz], got {show(field['omega'])}")
    elif dim == 2 and (field["omega"][0] != 0.0 or field["omega"][1] != 0.0):
        r.fail(path + ("omega",), f"in 2D only wz may be non-zero, got {show(field['omega'])}")


def _check_material(material: dict, path: tuple, r: _Resolver) -> None:
    """The rules of a material's EOS and strength kinds (gsph_cli.materials)."""
    kind = EOS_KINDS[material["eos"]["kind"]]
    if "density" in kind.row and material.get("density") is None:
        r.fail(path + ("density",), f"the {kind.name} EOS needs the reference density")
    if kind.gas and "strength" in material:
        r.fail(path + ("strength",), f"a gas ({kind.name}) has no strength; give the material a solid EOS")
    for sub, message in material_rules(material):
        r.fail(path + sub, message)


def _check_consistency(deck: dict, r: _Resolver) -> None:
    """Rules that tie several keys together."""
    dim = deck["case"]["dimension"]
    materials = deck["materials"]
    scheme = deck["scheme"]
    if scheme["kind"] != "gsph" and scheme["density"] == "summation":
        own = "AVSPH keeps the continuity density" if scheme["kind"] == "avsph" else "TLSPH's is rho0 / det F"
        r.fail(("scheme", "density"), f'the summation density is for kind = "gsph" ({own}), got "summation"')
    if scheme["kind"] == "tlsph":
        gases = [name for name, m in materials.items() if is_gas(m["eos"]["kind"])]
        if gases:
            r.fail(("scheme", "kind"), f'"tlsph" follows a reference state, which a gas\'s flow leaves; material '
                                       f'{show(gases[0])} is a gas ({materials[gases[0]]["eos"]["kind"]}), got "tlsph"')
    names = set()
    for k, body in enumerate(deck["bodies"]):
        path = ("bodies", k)
        if body["name"] in names:
            r.fail(path + ("name",), f"another body has this name, got {show(body['name'])}")
        names.add(body["name"])
        if body["material"] not in materials:
            known = ", ".join(materials) or "none"
            close = difflib.get_close_matches(body["material"], list(materials), n=1)
            hint = f"; did you mean {show(close[0])}?" if close else ""
            r.fail(path + ("material",), f"no such material (defined: {known}), got {show(body['material'])}{hint}")
        shape = body["shape"]
        vectors = [("velocity", body["velocity"])] + [
            (("shape", key), shape[key]) for key in ("min", "max", "centre") if key in shape]
        for key, vec in vectors:
            sub = path + (key if isinstance(key, tuple) else (key,))
            if len(vec) != dim:
                r.fail(sub, f"must have {dim} component{'s' if dim > 1 else ''} (case.dimension = {dim}), "
                            f"got {show(vec)}")
        if shape["kind"] == "box" and len(shape["min"]) == len(shape["max"]) == dim:
            if any(lo >= hi for lo, hi in zip(shape["min"], shape["max"])):
                r.fail(path + ("shape", "max"), f"must exceed shape.min in every component, "
                                                f"got {show(shape['max'])} vs {show(shape['min'])}")
            elif any(hi - lo < body["spacing"] for lo, hi in zip(shape["min"], shape["max"])):
                r.fail(path + ("spacing",), f"is larger than the box, which would hold no particle, "
                                            f"got {show(body['spacing'])}")
        clip = body.get("clip", {})
        for key in ("min", "max"):
            if clip.get(key) is not None and len(clip[key]) != dim:
                r.fail(path + ("clip", key), f"must have {dim} component{'s' if dim > 1 else ''} "
                                             f"(case.dimension = {dim}), got {show(clip[key])}")
        if (clip.get("min") is not None and clip.get("max") is not None and len(clip["min"]) == len(clip["max"])
                and any(lo >= hi for lo, hi in zip(clip["min"], clip["max"]))):
            r.fail(path + ("clip", "max"), f"must exceed clip.min in every component, "
                                           f"got {show(clip['max'])} vs {show(clip['min'])}")
        if shape["kind"] == "cylinder":
            if dim != 3:
                r.fail(path + ("shape", "kind"), f"a cylinder needs case.dimension = 3 (use a box in 2D), "
                                                 f"got dimension {dim}")
            for key in ("base", "axis"):
                if len(shape[key]) != dim:
                    r.fail(path + ("shape", key), f"must have {dim} components, got {show(shape[key])}")
            if not math.hypot(*shape["axis"]) > 0:
                r.fail(path + ("shape", "axis"), f"must not be the zero vector, got {show(shape['axis'])}")
            if body["spacing"] > min(2.0 * shape["radius"], shape["length"]):
                r.fail(path + ("spacing",), f"is larger than the cylinder, got {show(body['spacing'])}")
        if shape["kind"] == "sphere" and body["spacing"] > 2.0 * shape["radius"]:
            r.fail(path + ("spacing",), f"is larger than the sphere's diameter, got {show(body['spacing'])}")
        _check_velocity_field(body.get("velocity_field"), dim, path + ("velocity_field",), r)
        if body.get("pressure") is not None and body.get("internal_energy") is not None:
            r.fail(path, "give pressure or internal_energy, not both")
        material = materials.get(body["material"])
        if body.get("density") is None and material is not None:
            r.fail(path + ("density",), "required: the body's material has no reference density")
        if material is not None and is_gas(material["eos"]["kind"]):
            if body.get("pressure") is None and body.get("internal_energy") is None:
                r.fail(path + ("pressure",), "a gas body needs pressure or internal_energy")
            elif body.get("pressure") is not None and body["pressure"] < 0.0:
                r.fail(path + ("pressure",), f"a gas ({material['eos']['kind']}) cannot be in tension, "
                                             f"got {show(body['pressure'])}")
    for name, material in materials.items():
        _check_material(material, ("materials", name), r)
    if SUPPORT[KERNEL_CODES[scheme["kernel"]]] != SUPPORT[KERNEL_CODES[scheme["deviatoric_kernel"]]]:
        r.fail(("scheme", "deviatoric_kernel"),
               f"must have the same support radius as scheme.kernel ({show(scheme['kernel'])}: "
               f"{SUPPORT[KERNEL_CODES[scheme['kernel']]]:g} h), so one neighbour search serves both stages, "
               f"got {show(scheme['deviatoric_kernel'])} ({SUPPORT[KERNEL_CODES[scheme['deviatoric_kernel']]]:g} h)")
    domain = deck["case"].get("domain")
    if domain is not None:
        for key in ("min", "max"):
            if len(domain[key]) != dim:
                r.fail(("case", "domain", key), f"must have {dim} component{'s' if dim > 1 else ''} "
                                                f"(case.dimension = {dim}), got {show(domain[key])}")
        if len(domain["min"]) == len(domain["max"]) and any(lo >= hi for lo, hi in zip(domain["min"], domain["max"])):
            r.fail(("case", "domain", "max"), f"must exceed case.domain.min in every component, "
                                              f"got {show(domain['max'])}")
    if deck["case"]["geometry"] == "rz":
        _check_axisymmetric(deck, r)
    for k, wall in enumerate(deck["walls"]):
        for key in ("point", "normal"):
            if len(wall[key]) != dim:
                r.fail(("walls", k, key), f"must have {dim} component{'s' if dim > 1 else ''} "
                                          f"(case.dimension = {dim}), got {show(wall[key])}")
        if not math.hypot(*wall["normal"]) > 0:  # hypot: no underflow of [1e-320]
            r.fail(("walls", k, "normal"), f"must not be the zero vector, got {show(wall['normal'])}")
    axes = set()
    for k, per in enumerate(deck["periodic"]):
        path = ("periodic", k)
        if per["axis"] >= dim:
            r.fail(path + ("axis",), f"must be below case.dimension = {dim}, got {per['axis']}")
            continue
        if per["axis"] in axes:
            r.fail(path + ("axis",), f"another [[periodic]] already names this axis, got {per['axis']}")
        axes.add(per["axis"])
        if per["max"] <= per["min"]:
            r.fail(path + ("max",), f"must exceed periodic.{k}.min, got {show(per['max'])}")
            continue
        period = per["max"] - per["min"]
        for b, body in enumerate(deck["bodies"]):
            cells = period / body["spacing"]
            if abs(cells - round(cells)) > 1e-6 * max(cells, 1.0):
                r.fail(("bodies", b, "spacing"), f"must divide the period of periodic.{k} "
                                                 f"({period:g} m) a whole number of times, got {show(body['spacing'])}")
            shape = body["shape"]
            if shape["kind"] == "box" and len(shape["min"]) == dim and (
                    shape["min"][per["axis"]] < per["min"] - 1e-12 * period
                    or shape["max"][per["axis"]] > per["max"] + 1e-12 * period):
                r.fail(("bodies", b, "shape"), f"reaches outside periodic.{k} [{per['min']:g}, {per['max']:g})")
    for name, material in materials.items():
        if not supports(material["eos"]["kind"], scheme["riemann"]):
            ok = [k for k in EOS_KINDS if supports(k, scheme["riemann"])]
            r.fail(("scheme", "riemann"), f"the {scheme['riemann']} solver takes only the eos kinds "
                                          f"{', '.join(map(show, ok))}; material {show(name)} "
                                          f"has eos {show(material['eos']['kind'])}")
    every = deck["output"]["every"]
    if every > 0 and deck["case"]["t_end"] / every > MAX_SNAPSHOTS:
        r.fail(("output", "every"), f"would write {deck['case']['t_end'] / every:.3g} snapshots (at most "
                                    f"{MAX_SNAPSHOTS} allowed), got {show(every)}")
    if scheme["smoothing_factor"] > MAX_SMOOTHING_FACTOR:
        r.fail(("scheme", "smoothing_factor"), f"must be at most {MAX_SMOOTHING_FACTOR:g} (h / dx), got "
                                               f"{show(scheme['smoothing_factor'])}")
    if scheme["cfl"] < MIN_CFL:
        r.fail(("scheme", "cfl"), f"must be at least {MIN_CFL:g}, got {show(scheme['cfl'])}")
    total = 0.0
    for k, body in enumerate(deck["bodies"]):
        total += particle_estimate(body, dim)
        mass = (body.get("density") or 1.0) * _power(body["spacing"], dim)
        h = min(scheme["smoothing_factor"], MAX_SMOOTHING_FACTOR) * body["spacing"]
        if not (sys.float_info.min < mass < math.inf and sys.float_info.min < h < math.inf):
            r.fail(("bodies", k, "spacing"), f"gives a particle mass (density * spacing^{dim} = {mass:g}) or "
                                             f"smoothing length ({h:g}) outside floating point, got "
                                             f"{show(body['spacing'])}")
    if total > MAX_PARTICLES:
        r.fail(("bodies",), f"the bodies would hold about {total:.3g} particles, more than the {MAX_PARTICLES:,} "
                            f"gsph accepts in one run; raise bodies.<i>.spacing")
    formats = deck["output"]["formats"]
    if "xdmf" in formats and "hdf5" not in formats:
        r.fail(("output", "formats"), f"xdmf needs hdf5 (the XDMF file indexes the HDF5 snapshots), "
                                      f"got {show(formats)}")
    if not formats:
        r.fail(("output", "formats"), "must name at least one format (the initial and final states are always "
                                      "written)")
    if len(set(formats)) != len(formats):
        r.fail(("output", "formats"), f"lists a format twice, got {show(formats)}")
    _check_monitor(deck, r)
    if deck["output"]["hdf5_compression"] == "lzf" and "xdmf" in formats:
        r.fail(("output", "hdf5_compression"), 'ParaView cannot read lzf through the XDMF; use "gzip", or drop '
                                               '"xdmf" from output.formats, got "lzf"')
