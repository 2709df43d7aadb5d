"""XML escaping for the index files, as xml.sax.saxutils does it (the same output): that
module imports urllib.request, http.client and ssl, a tenth of a small run's start-up."""

from __future__ import annotations


def escape(data: str) -> str:
    """&, <, > as entities (xml.sax.saxutils.escape)."""
    return data.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")


def quoteattr(data: str) -> str:
    """An attribute value, escaped and quoted (xml.sax.saxutils.quoteattr)."""
    data = escape(data).replace("\n", "&#10;").replace("\r", "&#13;").replace("\t", "&#9;")
    if '"' not in data:
        return f'"{data}"'
    if "'" not in data:
        return f"'{data}'"
    return '"%s"' % data.replace('"', "&quot;")
