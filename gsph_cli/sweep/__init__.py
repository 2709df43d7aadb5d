"""Sweeps: a family of deck variants run, scored and weighed against their cost."""

from gsph_cli.sweep.spec import Point, Sweep, load_sweep

__all__ = ["Point", "Sweep", "load_sweep"]
