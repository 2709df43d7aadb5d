"""The README's generated tables: (start marker, end marker) -> the function that makes it
(tools/update_readme_keys.py writes them; tests/test_readme.py checks them)."""

from gsph_cli.deck.reference import reference_table
from gsph_cli.sweep.spec import SWEEP

TABLES = {
    ("<!-- keys:start -->", "<!-- keys:end -->"): reference_table,
    ("<!-- sweep-keys:start -->", "<!-- sweep-keys:end -->"): lambda: reference_table(SWEEP),
}
