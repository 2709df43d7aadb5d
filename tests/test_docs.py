"""The repository stands alone: nothing points outside it, and the documents it names exist."""

import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def tracked_text_files() -> list[Path]:
    names = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True).stdout.split()
    return [REPO / n for n in names if n.endswith((".py", ".md", ".toml", ".txt", ".cfg", ".yml", ".yaml"))]


def test_nothing_points_outside_the_repository():
    for path in tracked_text_files():
        text = path.read_text(encoding="utf-8")
        assert "../shared" not in text and "shared/tools" not in text, path


def test_named_documents_exist():
    for path in tracked_text_files():
        for name in re.findall(r"\b(?:docs/)?[A-Z]+\.md\b", path.read_text(encoding="utf-8")):
            assert (REPO / name).exists() or (REPO / "docs" / name).exists(), f"{path}: {name}"
    assert (REPO / "tools" / "check_outputs.py").exists()
