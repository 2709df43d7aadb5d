"""Scoring one finished point of a sweep from its output folder.

Riemann problems are scored against the project's exact solution; other scenes by named
observables, whose errors need the whole sweep (the finest run of a configuration) and
are taken in report.py.
"""

from pathlib import Path

from gsph_cli.analysis.errors import riemann_l1
from gsph_cli.analysis.observables import OBSERVABLES
from gsph_cli.analysis.run_reader import RunReader
from gsph_cli.deck.validate import DeckError, DeckIssue
from gsph_cli.materials import supports


def riemann_problem(deck: dict) -> dict:
    """The 1D Riemann problem a deck poses: two ideal-gas bodies of one gamma, side by side.

    Returns left and right (rho, u, p), the interface x0 and gamma; DeckError if the deck
    is not such a problem."""
    bodies = deck["bodies"]
    fail = []
    if deck["case"]["dimension"] != 1 or len(bodies) != 2:
        fail.append("the deck must be 1D with exactly two bodies")
    else:
        left, right = sorted(bodies, key=lambda b: b["shape"]["min"][0])
        eos = [deck["materials"][b["material"]]["eos"] for b in (left, right)]
        if any(not supports(e["kind"], "exact") for e in eos) or eos[0]["gamma"] != eos[1]["gamma"]:
            fail.append("both bodies must be one ideal gas")
        elif left["shape"]["kind"] != "box" or right["shape"]["kind"] != "box" or \
                left["shape"]["max"][0] != right["shape"]["min"][0]:
            fail.append("the bodies must be boxes that meet at one point")
    if fail:
        raise DeckError([DeckIssue("metrics.kind", f"\"riemann\" needs a Riemann problem: {fail[0]}")])
    gamma = eos[0]["gamma"]

    def state(body):
        rho = body["density"]
        p = body["pressure"] if "pressure" in body else (gamma - 1.0) * rho * body["internal_energy"]
        return (rho, body["velocity"][0], p)

    return {"left": state(left), "right": state(right), "x0": left["shape"]["max"][0], "gamma": gamma}


def score(folder: Path, deck: dict, metrics: dict) -> dict:
    """The metrics of a completed run in folder: L1_rho, L1_u, L1_p (riemann) or the named
    observables' values."""
    run = RunReader(folder)
    last = run.last()
    if metrics["kind"] == "riemann":
        rp = riemann_problem(deck)
        f = last["fields"]
        window = metrics.get("window") or (-float("inf"), float("inf"))
        err = riemann_l1(last["positions"][:, 0], f["density"], f["velocity"][:, 0], f["pressure"], last["time"],
                         rp["left"], rp["right"], rp["gamma"], rp["x0"], window)
        return {"L1_rho": err["rho"], "L1_u": err["u"], "L1_p": err["p"]}
    first = run.first()
    return {name: OBSERVABLES[name](first, last, deck) for name in metrics["names"]}
