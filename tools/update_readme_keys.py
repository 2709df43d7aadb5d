#!/usr/bin/env python3
"""Rewrite the key reference tables in README.md from the schemas (what `gsph keys` and
`gsph keys --sweep` print)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tools.readme_tables import TABLES  # noqa: E402

readme = Path(__file__).resolve().parent.parent / "README.md"
text = readme.read_text()
for (start, end), table in TABLES.items():
    a, b = text.index(start) + len(start), text.index(end)
    text = text[:a] + "\n" + table() + "\n" + text[b:]
readme.write_text(text)
