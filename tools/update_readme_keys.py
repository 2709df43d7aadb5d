#!/usr/bin/env python3
"""Rewrite the key reference tables in README.md from the schemas (what `gsph keys` and
`gsph keys --sweep` print)."""

from pathlib import Path

from gsph_cli.docs_tables import TABLES

readme = Path(__file__).resolve().parent.parent / "README.md"
text = readme.read_text()
for (start, end), table in TABLES.items():
    a, b = text.index(start) + len(start), text.index(end)
    text = text[:a] + "\n" + table() + "\n" + text[b:]
readme.write_text(text)
