"""Input decks: TOML -> validated, fully resolved plain data.

The names below load on first use, so that gsph_cli.materials can declare its deck
sections with gsph_cli.deck.spec while the schema is built from the materials.
"""

__all__ = ["DeckError", "DeckIssue", "load_deck", "resolve", "resolved_deck_text"]


def __getattr__(name):
    if name in ("load_deck", "resolved_deck_text"):
        from gsph_cli.deck import load
        return getattr(load, name)
    if name in ("DeckError", "DeckIssue", "resolve"):
        from gsph_cli.deck import validate
        return getattr(validate, name)
    raise AttributeError(f"module 'gsph_cli.deck' has no attribute {name!r}")
