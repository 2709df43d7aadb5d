"""decks/taylor_bar_copper_3d_quarter_h2.toml is decks/taylor_bar_copper_3d_quarter.toml with
only the scheme changed (second order, "hancock", h = 2 dx): the same bar, material, walls and
time, so the README's comparison of the two at h = 1.2 dx and 2.0 dx is of one problem."""

import tomllib

from tests.conftest import DECKS


def test_the_h2_quarter_deck_differs_from_the_quarter_deck_only_in_its_scheme():
    base = tomllib.loads((DECKS / "taylor_bar_copper_3d_quarter.toml").read_text())
    h2 = tomllib.loads((DECKS / "taylor_bar_copper_3d_quarter_h2.toml").read_text())
    for key in ("materials", "bodies", "walls"):
        assert h2[key] == base[key]
    assert {k: v for k, v in h2["case"].items() if k != "name"} == \
        {k: v for k, v in base["case"].items() if k != "name"}
    changed = {k for k in base["scheme"].keys() | h2["scheme"].keys() if base["scheme"].get(k) != h2["scheme"].get(k)}
    assert changed == {"reconstruction", "time_integration", "smoothing_factor"}
    assert (h2["scheme"]["reconstruction"], h2["scheme"]["time_integration"], h2["scheme"]["smoothing_factor"]) \
        == (2, "hancock", 2.0)
