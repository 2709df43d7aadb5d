"""Every command of the README's ```sh blocks works as written, in order, and exits 0.

They run in a scratch copy of the repository (README, decks, tools, docs) through bash, with
`gsph` and `python` on PATH as this interpreter. So that the whole README runs in about a
minute, the copy's Sod and Taylor-bar decks and its Sod sweep are made coarse; the commands
are not touched. Two kinds of line are adapted, not skipped silently: an install line
(`python3 -m venv .venv && .venv/bin/pip install ... && CMD`) runs only CMD, in this
environment; and `python -m pytest` (the suite itself) is not run from within it.
"""

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
INSTALL = re.compile(r"^python3 -m venv \.venv && \.venv/bin/pip install \S+ && (.*)$")
COARSE = {  # file in the scratch copy: (text in it, replacement)
    "decks/sod.toml": ("spacing = 0.0025", "spacing = 0.01"),
    "decks/taylor_bar_gsph.toml": ("spacing = 0.2e-3", "spacing = 0.8e-3"),
    "decks/sweeps/sod.toml": ("refine = [0.25, 0.5, 1, 2, 4, 8]", "refine = [0.5, 1, 2]"),
}


def readme_commands() -> list[str]:
    """The command lines of the README's sh blocks, install lines reduced to their command."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            install = INSTALL.match(line)
            if install:
                line = install.group(1).replace(".venv/bin/", "")
            if re.match(r"python -m pytest\b", line):
                continue
            lines.append(line)
    return lines


def scratch_copy(root: Path) -> dict:
    """The repository's user-facing files in root, coarse; the environment to run them in."""
    for name in ("decks", "tools", "docs"):
        shutil.copytree(REPO / name, root / name)
    shutil.copy(REPO / "README.md", root / "README.md")
    for name, (old, new) in COARSE.items():
        path = root / name
        text = path.read_text()
        assert old in text, f"{name} no longer has {old!r}: update COARSE"
        path.write_text(text.replace(old, new))
    bin_dir = root / ".bin"
    bin_dir.mkdir()
    for name, target in (("gsph", f'"{sys.executable}" -m gsph_cli'), ("python", f'"{sys.executable}"'),
                         ("python3", f'"{sys.executable}"')):
        shim = bin_dir / name
        shim.write_text(f'#!/bin/sh\nexec {target} "$@"\n')
        shim.chmod(shim.stat().st_mode | stat.S_IEXEC)
    # --threads 2 is one of the examples: allow two threads whatever the machine has
    return dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", NUMBA_NUM_THREADS="2",
                PYTHONPATH=str(root))


def test_the_readme_has_its_commands():
    commands = readme_commands()
    assert commands[0] == "gsph run decks/sod.toml"
    for expected in ("gsph run out/sod/deck.toml", "gsph plot out/sod --field density", "gsph init taylor_bar_2d",
                     "gsph sweep decks/sweeps/sod.toml --list"):
        assert any(c.startswith(expected) for c in commands), expected


def test_every_readme_command_works_in_order(tmp_path):
    env = scratch_copy(tmp_path)
    for k, command in enumerate(readme_commands()):
        proc = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=600)
        assert proc.returncode == 0, f"README command {k + 1} exited {proc.returncode}: {command}\n" \
                                     f"{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    assert (tmp_path / "out" / "sod" / "rerun" / "summary.json").exists()
    assert (tmp_path / "taylor_bar.png").exists()
