"""The README's key table is the schema's, and its set-up commands are the ones CI runs."""

from pathlib import Path

import pytest

from gsph_cli.docs_tables import TABLES

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("markers", list(TABLES), ids=lambda m: m[0])
def test_key_tables_match_the_schemas(markers):
    start, end = markers
    text = README[README.index(start) + len(start):README.index(end)]
    assert text.strip() == TABLES[markers](), "regenerate with python tools/update_readme_keys.py"


def test_ci_runs_the_readme_test_command():
    command = "python3 -m venv .venv && .venv/bin/pip install '.[test]' && .venv/bin/python -m pytest"
    assert command in README
    assert command in (ROOT / ".ci" / "run").read_text()
