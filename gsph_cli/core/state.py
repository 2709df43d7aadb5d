"""Particle data as a struct of arrays, and the material table the hot loops read."""

from dataclasses import dataclass, fields

import numpy as np


@dataclass
class Particles:
    """Per-particle fields. Vectors are (N, d) float64; d is the case dimension."""

    x: np.ndarray  # position [m]
    v: np.ndarray  # velocity [m/s]
    rho: np.ndarray  # density [kg/m^3]
    e: np.ndarray  # specific internal energy [J/kg]
    h: np.ndarray  # smoothing length [m]
    m: np.ndarray  # mass [kg]
    p: np.ndarray  # pressure [Pa]
    c: np.ndarray  # sound speed [m/s]
    mat: np.ndarray  # material index (int32)
    body: np.ndarray  # body index (int32)
    pid: np.ndarray  # particle id, stable across reordering (int64)
    h0: np.ndarray  # initial smoothing length, for the bound on h [m]
    tau: np.ndarray  # deviatoric stress, full symmetric 3x3 per particle [Pa]
    eps_p: np.ndarray  # accumulated plastic strain
    w_p: np.ndarray  # plastic work per unit mass, the integral of Y d eps_p / rho [J/kg]
    w_dev: np.ndarray  # work of the deviatoric stage per unit mass, its share of e [J/kg]

    @property
    def n(self) -> int:
        return self.rho.shape[0]

    @property
    def dimension(self) -> int:
        return self.x.shape[1]

    def copy(self) -> "Particles":
        return Particles(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


@dataclass(frozen=True)
class MaterialTable:
    """Material k: EOS code eos[k] with parameters par[k, :], strength code strength[k] with
    parameters strength_par[k, :] (codes and row layouts in gsph_cli.materials)."""

    names: tuple[str, ...]
    eos: np.ndarray  # (n_mat,) int64
    par: np.ndarray  # (n_mat, N_EOS_PARAMETERS) float64
    strength: np.ndarray  # (n_mat,) int64, 0 = no strength
    strength_par: np.ndarray  # (n_mat, N_STRENGTH_PARAMETERS) float64
    shear_modulus: np.ndarray  # (n_mat,) [Pa], 0 = no strength

    @property
    def any_strength(self) -> bool:
        return bool(np.any(self.shear_modulus > 0.0))
