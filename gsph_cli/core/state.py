"""Particle data as a struct of arrays, and the material table the hot loops read.

The jitted kernels take their arrays in groups, each one argument (Numba compiles a
namedtuple of arrays as one argument with static field access): the particle state (State, the stepper's buffers with their ghost rows),
the pair lists (neighbours.Pairs), the material table (Materials, from
MaterialTable.arrays) and the per-scheme work arrays. The classes are module-level so that
cached machine code finds them again.

Two Numba pitfalls (0.68, measured) fix how a parallel kernel uses its groups: it unpacks
them before its prange loop, one field per statement (``rho = st.rho``), and the loop hands
plain arrays to what it calls. Inside a prange loop a store through a group's field
(``st.p[i] = ...``, also in a function inlined there) is lost, and so is one through a local
bound by unpacking four or more fields at once (``v, e, rho, h = st.v, st.e, st.rho, st.h``);
and a group read inside the loop is slow (the Riemann pair loop 2.6x). tools/bitwise_check.py and
tests/test_fields.py catch a lost store.
"""

from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
from numba import njit, prange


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

# Particles per block of the parallel loops that need scratch (3x3 matrices) or reduce to a
# particle: allocated once per block, and blocks fixed by n alone, so that results do not
# depend on the thread count.
BLOCK = 256


class State(NamedTuple):
    """The particle state as the kernels read it: rows 0..n-1 are the real particles; the
    fields read at a neighbour (fields.EXTENDED, and vol, radius) have ghost rows after them."""

    x: np.ndarray  # (rows, d)
    v: np.ndarray  # (rows, d)
    rho: np.ndarray
    p: np.ndarray
    c: np.ndarray
    m: np.ndarray
    h: np.ndarray
    mat: np.ndarray  # int32
    tau: np.ndarray  # (rows, 3, 3)
    vol: np.ndarray  # V_j of the sums: m / rho, in rz the planar area m / (rho r)
    radius: np.ndarray  # rz: the floored radius of each row; planar runs: one unused entry
    e: np.ndarray  # real rows only from here on
    eps_p: np.ndarray
    w_p: np.ndarray
    w_dev: np.ndarray


class Materials(NamedTuple):
    """The material table as the kernels read it (built only by MaterialTable.arrays)."""

    eos: np.ndarray
    par: np.ndarray
    strength: np.ndarray
    strength_par: np.ndarray
    shear_modulus: np.ndarray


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

    def arrays(self) -> Materials:
        """The kernels' one argument for the whole table."""
        return Materials(self.eos, self.par, self.strength, self.strength_par, self.shear_modulus)

    @property
    def any_strength(self) -> bool:
        return bool(np.any(self.shear_modulus > 0.0))


@njit(cache=True, parallel=True)
def copy_flat(dst, src):
    """dst[:] = src[:] for 1D float64 arrays, shared between the threads: the run loop's
    rollback copy of the evolved fields every step (np.copyto runs on one thread: 1.18 ms a
    step of the 77k bar, 2.3% of it, tools/profile_run_loop.py)."""
    for k in prange(src.shape[0]):
        dst[k] = src[k]
