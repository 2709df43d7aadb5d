"""A sweep file -> the points of the sweep, each a fully validated deck.

A sweep file names a base deck, the axes to vary and the metrics:

    [sweep]
    name = "sod"
    deck = "../sod.toml"                      # relative to the sweep file
    set = { "output.formats" = ["hdf5"] }     # applied to every point

    [resolution]
    refine = [0.25, 0.5, 1, 2, 4]             # every body's spacing / refine

    [axes.scheme]                             # a configuration axis: label -> overrides
    "GSPH o1" = { "scheme.reconstruction" = 1 }
    "AVSPH (1,1)" = { "scheme.kind" = "avsph" }

    [axes.cfl]                                # an axis over one key
    key = "scheme.cfl"
    values = [0.2, 0.3]

    [metrics]
    kind = "riemann"
    window = [-0.4, 0.4]

The points are the product of the axes (in file order) and the refinements. Overrides
go through the same mechanism as `gsph run --set`, in the order: sweep.set, the axes,
the resolution; every point's deck is validated before anything runs.
"""

import copy
import math
import re
from dataclasses import dataclass
from itertools import product
from pathlib import Path

from gsph_cli.analysis.observables import OBSERVABLES
from gsph_cli.deck.load import apply_override, format_override, toml_value
from gsph_cli.deck.schema import folder, identifier
from gsph_cli.deck.spec import Derived, Section, Value, Variant
from gsph_cli.sweep.metrics import riemann_problem
from gsph_cli.deck.validate import (DeckError, DeckIssue, particle_estimate, parse_toml, read_text_file, resolve,
                                    resolve_structure, show)


def _positive_list(v):
    if not v:
        return "must list at least one value"
    return None if all(x > 0 for x in v) else "every value must be > 0"


def _window(v):
    if len(v) != 2 or not v[0] < v[1]:
        return f"must be [lower, upper] with lower < upper, got {show(v)}"
    return None


def _nonempty(v):
    return None if v else "must list at least one observable"


RIEMANN_ERRORS = ("rho", "u", "p")

SWEEP = Section("A sweep file.", {
    "sweep": Section("What is swept and where the points go.", {
        "name": Value("str", "Sweep name; names the default output folder.", check=identifier),
        "deck": Value("str", "The base deck, relative to the sweep file."),
        "dir": Value("str", "Output folder; each point runs in a sub-folder of it.", check=folder,
                     default=Derived("out/sweeps/<name>", lambda d, p: f"out/sweeps/{d['sweep']['name']}")),
        "set": Value("table", "Overrides applied to every point: deck key = value, as with gsph run --set.",
                     default={}),
    }),
    "resolution": Section("The resolution axis, applied after the other axes.", {
        "refine": Value("vector", "Refinement factors: every body's spacing is divided by each.",
                        check=_positive_list),
    }, required=False),
    "axes": Value("table", "The axes, each [axes.NAME]: either labels = tables of overrides (a configuration "
                  "axis), or key = deck key and values = its values.", default={}),
    "metrics": Variant("How each point is scored.", {
        "riemann": Section("L1 errors of density, velocity and pressure against the exact solution of a 1D "
                           "Riemann problem (two ideal-gas bodies; states and interface read from the deck).", {
                               "window": Value("vector", "Only particles with window[0] < x < window[1] count.",
                                               default=None, check=_window),
                               "error": Value("str", "The error of the Pareto front and --target-error.",
                                              default="rho", choices=RIEMANN_ERRORS),
                           }),
        "observables": Section("Named observables, compared with given values or with the finest run of "
                               "each configuration.", {
                                   "names": Value("str_list", "The observables.", choices=tuple(OBSERVABLES),
                                                  check=_nonempty),
                                   "reference": Value("table", "Reference value of an observable; those not "
                                                      "given are compared with the configuration's finest run.",
                                                      default={}),
                                   "error": Value("str", "The observable whose relative error is the Pareto "
                                                  "front's and --target-error's (default: the first name).",
                                                  default=Derived("the first of names",
                                                                  lambda d, p: (d["metrics"]["names"] or [""])[0])),
                               }),
    }),
})


@dataclass(frozen=True)
class Point:
    """One deck variant of a sweep."""

    name: str  # its folder under the sweep's dir
    labels: tuple  # (axis name, value label) per axis, in file order
    refine: float | None
    overrides: tuple  # --set texts, in the order applied
    deck: dict  # resolved
    particles: float  # estimate, for scheduling

    @property
    def configuration(self) -> str:
        """The point's place on the axes other than resolution."""
        return " / ".join(label for _, label in self.labels) or "base"

    @property
    def spacing(self) -> float:
        return self.deck["bodies"][0]["spacing"]


@dataclass(frozen=True)
class Sweep:
    name: str
    base_deck: Path
    dir: Path
    metrics: dict
    points: tuple

    @property
    def error_column(self) -> str:
        m = self.metrics
        return f"L1_{m['error']}" if m["kind"] == "riemann" else f"{m['error']}_error"


def _flatten(table: dict, prefix: str = "") -> list[tuple[str, object]]:
    """{'scheme': {'cfl': 0.2}, 'case.t_end': 1} -> [('scheme.cfl', 0.2), ('case.t_end', 1)]."""
    out = []
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        out.extend(_flatten(value, path) if isinstance(value, dict) else [(path, value)])
    return out


def _axis_values(name: str, table, issues: list) -> list[tuple[str, list]]:
    """An axis -> [(label, [(key, value), ...]), ...]."""
    where = f"axes.{name}"
    if not isinstance(table, dict) or not table:
        issues.append(DeckIssue(where, f"must be a table of labelled overrides or key + values, got {show(table)}"))
        return []
    if "key" in table or "values" in table:
        extra = sorted(set(table) - {"key", "values"})
        key, values = table.get("key"), table.get("values")
        if extra:
            issues.append(DeckIssue(f"{where}.{extra[0]}", "unknown key; an axis over one key takes key and values"))
        if not isinstance(key, str) or not key:
            issues.append(DeckIssue(f"{where}.key", f"must be a deck key such as \"scheme.cfl\", got {show(key)}"))
        if not isinstance(values, list) or not values:
            issues.append(DeckIssue(f"{where}.values", f"must be a non-empty array, got {show(values)}"))
        if issues:
            return []
        return [(toml_value(v), [(key, v)]) for v in values]
    out = []
    for label, overrides in table.items():
        if not isinstance(overrides, dict):
            issues.append(DeckIssue(f"{where}.{label}", f"must be a table of deck key = value, got {show(overrides)}"))
            continue
        out.append((label, _flatten(overrides)))
    return out


def _slug(text: str) -> str:
    """A label as one safe path component: letters, digits, '-' and dots between digits
    or letters only (no '..', no '/', no leading dot), so that a point's folder never
    leaves sweep.dir."""
    slug = re.sub(r"[^a-z0-9.]+", "-", text.lower())
    slug = re.sub(r"\.{2,}|(?<![a-z0-9])\.|\.(?![a-z0-9])", "-", slug)
    return re.sub(r"-{2,}", "-", slug).strip("-") or "x"


def _point_name(labels: list[tuple[str, str, bool]], refine: float | None) -> str:
    parts = [_slug(f"{axis}-{label}" if keyed else label) for axis, label, keyed in labels]
    if refine is not None:
        parts.append(f"r{refine:g}")
    return "_".join(parts) or "base"


def load_sweep(path: Path) -> Sweep:
    """Read and validate a sweep file and every point's deck; DeckError naming the key."""
    path = Path(path)
    source = str(path)
    text = read_text_file(path, "the sweep file")
    spec, _ = resolve_structure(SWEEP, parse_toml(text, source), source)
    issues: list[DeckIssue] = []
    metrics = spec["metrics"]
    if metrics["kind"] == "observables":
        for where, key in [("metrics.error", metrics["error"])] + [(f"metrics.reference.{k}", k)
                                                                    for k in metrics["reference"]]:
            if key not in metrics["names"]:
                issues.append(DeckIssue(where, f"must be one of metrics.names ({', '.join(metrics['names'])}), "
                                               f"got {show(key)}"))
        for key, value in metrics["reference"].items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value == 0:
                issues.append(DeckIssue(f"metrics.reference.{key}", f"must be a non-zero number, got {show(value)}"))
        unreferenced = [k for k in metrics["names"] if k not in metrics["reference"]]
        if unreferenced and len(spec.get("resolution", {}).get("refine", ())) < 2:
            issues.append(DeckIssue("metrics.reference", f"needs a value for {', '.join(unreferenced)}: without a "
                                    "[resolution] axis of two or more refinements there is no finer run to compare "
                                    "with"))
    axes = [(name, "key" in table if isinstance(table, dict) else False, _axis_values(name, table, issues))
            for name, table in spec["axes"].items()]
    base_path = (path.parent / spec["sweep"]["deck"]).resolve()
    if issues:
        raise DeckError(issues, source)
    base_text = read_text_file(base_path, str(base_path), "sweep.deck", source)
    base = parse_toml(base_text, str(base_path))
    fixed = _flatten(spec["sweep"]["set"])
    refines = tuple(spec["resolution"]["refine"]) if "resolution" in spec else (None,)
    points, names = [], {}
    for choice in product(*[[(name, keyed, v) for v in values] for name, keyed, values in axes]):
        for refine in refines:
            labels = [(name, label, keyed) for name, keyed, (label, _) in choice]
            overrides = fixed + [kv for _, _, (_, kvs) in choice for kv in kvs]
            point = _make_point(base, base_path, labels, overrides, refine, source)
            if point.name in names:
                raise DeckError([DeckIssue("axes", f"points {names[point.name]!r} and {point.configuration!r} "
                                                   f"would share the folder {point.name!r}: relabel one")], source)
            names[point.name] = point.configuration
            points.append(point)
    for point in points:
        if "hdf5" not in point.deck["output"]["formats"]:
            raise DeckError([DeckIssue("output.formats", "must include \"hdf5\": the metrics read the HDF5 "
                                       f"snapshots, got {show(point.deck['output']['formats'])}")],
                            f"{source}: point {point.configuration!r}")
    if metrics["kind"] == "riemann":
        for point in points:
            try:
                riemann_problem(point.deck)
            except DeckError as err:
                raise DeckError(err.issues, f"{source}: point {point.configuration!r}") from None
    return Sweep(spec["sweep"]["name"], base_path, Path(spec["sweep"]["dir"]), metrics, tuple(points))


def _make_point(base: dict, base_path: Path, labels, overrides, refine, source: str) -> Point:
    data = copy.deepcopy(base)
    sets = []
    label = " / ".join(lab for _, lab, _ in labels) or "base"
    where = f"{source}: point {label!r}" + (f" at refine {refine:g}" if refine is not None else "")
    for key, value in overrides:
        sets.append(format_override(key, value))
        try:
            apply_override(data, key.split("."), value)
        except DeckError as err:
            raise DeckError(err.issues, f"{where} (set {sets[-1]})") from None
    if refine is not None:
        for k, body in enumerate(data.get("bodies", [])):
            spacing = body.get("spacing") if isinstance(body, dict) else None
            if isinstance(spacing, (int, float)) and not isinstance(spacing, bool):
                sets.append(format_override(f"bodies.{k}.spacing", spacing / refine))
                body["spacing"] = spacing / refine
    deck = resolve(data, f"{where} ({base_path})")
    particles = sum(particle_estimate(b, deck["case"]["dimension"]) for b in deck["bodies"])
    return Point(_point_name(labels, refine), tuple((a, lab) for a, lab, _ in labels), refine, tuple(sets), deck,
                 particles)
