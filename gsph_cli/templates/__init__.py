"""gsph init: commented starter decks, one per kind of problem, that run as written."""

from importlib import resources
from pathlib import Path

from gsph_cli.post.fields import PostError

KINDS = ("shock_tube", "taylor_bar_2d", "taylor_bar_3d", "plate_impact", "disc_impact")


def template_text(kind: str) -> str:
    if kind not in KINDS:
        raise PostError(f"KIND: unknown kind {kind!r}; choose one of {', '.join(KINDS)}")
    return resources.files(__package__).joinpath(f"{kind}.toml").read_text(encoding="utf-8")


def write_template(kind: str, out: Path | None, force: bool) -> Path:
    """Write the starter deck of `kind` (to KIND.toml by default); never over a file unless forced."""
    text = template_text(kind)
    path = out if out is not None else Path(f"{kind}.toml")
    if path.exists() and not force:
        raise PostError(f"--out: {path} exists; pass --force to replace it, or choose another file with --out")
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise PostError(f"--out: cannot write {path}: {exc.strerror or exc}") from None
    return path
