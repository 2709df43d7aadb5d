"""The repository stands alone: nothing points outside it, and the documents it names exist."""

import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def tracked_text_files() -> list[Path]:
    names = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True).stdout.split()
    return [REPO / n for n in names if n.endswith((".py", ".md", ".toml", ".txt", ".cfg", ".yml", ".yaml"))]


def test_nothing_points_outside_the_repository():
    outside = ("../" + "shared", "shared" + "/tools")  # spelt apart so that this file passes too
    for path in tracked_text_files():
        text = path.read_text(encoding="utf-8")
        assert not any(o in text for o in outside), path


def test_named_documents_exist():
    for path in tracked_text_files():
        for name in re.findall(r"\b(?:docs/)?[A-Z]+\.md\b", path.read_text(encoding="utf-8")):
            assert (REPO / name).exists() or (REPO / "docs" / name).exists(), f"{path}: {name}"
    assert (REPO / "tools" / "check_outputs.py").exists()


def test_one_particle_count_convention():
    """Every count is the particles of the run: the sweep file's range, --list's counts and the
    README's sweep table agree (Sod's tube holds twice the paper's count)."""
    from gsph_cli.case import build_case
    from gsph_cli.deck import load_deck
    from gsph_cli.sweep import load_sweep

    sweep = load_sweep(REPO / "decks" / "sweeps" / "sod.toml")
    counts = sorted({round(p.particles) for p in sweep.points})
    low, high = re.search(r"(\d+) \.\.\. (\d+) particles", (REPO / "decks" / "sweeps" / "sod.toml").read_text()).groups()
    assert (counts[0], counts[-1]) == (int(low), int(high))
    readme = (REPO / "README.md").read_text()
    table = readme[readme.index("| particles (paper) | GSPH o1"):].split("\n\n")[0]
    for n, paper in re.findall(r"^\| (\d+) \((\d+)\) \|", table, flags=re.M):
        assert int(n) in counts and int(n) == 2 * int(paper)
    assert build_case(load_deck(REPO / "decks" / "sod.toml")).initial_particles().n == 800
    assert "800 particles" in (REPO / "decks" / "sod.toml").read_text()
