"""Where an (r, z) run creates or loses total energy: the rates of every step split by stage,
by the kind of pair, and by the ring of the particle (the study of the axis residual).

For each step it sums over real particles i, with dt, the energy each stage puts in,
  hydrodynamic:  m_i (v_i . a_i + de_i/dt)            (eq 20 with the r-weights; exact per
                                                       step with conservative_energy)
  deviatoric:    m_i (v_half_i . a'_i + de'_i/dt)       (eqs 33, 34)
pair entry by pair entry, each entry (i, j) tagged by j: a real neighbour, an axis ghost
(x_j,r < 0), or a wall ghost; and the hoop force with its work (per particle). The hydro
pair entries are split once more into the acoustic mean part of P* (odd r-weight) and its
dissipative part (mean |r|). A pair of real particles puts in, from both ends,
  -2 A_i A_j P*w v*_ij dW - 2 A_j A_i P*w v*_ji dW = 0        (v*_ji = -v*_ij)
and the hoop force and work cancel in each particle. A pair (i, ghost of j) and its mirror
(j, ghost of i) have the same P*, dW and opposite v*, but their odd weights
(r_i - r_j)/2 and (r_j - r_i)/2 have opposite signs: they put in the same energy twice,
  dE = -2 A_i A_j dW P_mean (r_i - r_j) v*_(i,j'),
and likewise the deviatoric pair (i, j'), (j, i'): dE = A_i A_j (v_i + v_j') . T . grad W.
The script checks the split against the run's own energy change, step by step (the ledger
closes to round-off: booked = E1 - E0).

Measured (fractions of E0; ring k: k dx <= |r| < (k+1) dx; only rings 0 and 1 have axis
ghosts within 2h at h = 1.2 dx). Copper rz bar, 0.4 mm, h = 1.2 dx, 80 us: E1 - E0 = -1.875e-2,
  deviatoric, i with its own image (z):   -1.012e-2  (ring 0 only)
  deviatoric, i with other images (z):    -8.76e-3   (ring 0 -7.70e-3, ring 1 -1.06e-3)
  deviatoric, images (r):                 -1.9e-5
  hydrodynamic, mean P* (odd weight):     +1.47e-4   (dissipative part: 0, as designed)
  real pairs, wall ghosts, hoop force + hoop work: 0 to round-off (1e-15 .. 1e-18).
So the residual is the deviatoric z-force of the axis pairs times their mean z-velocity: a pair
(i, j') and its mirror (j, i') pull the same way along z. At h = 1.5 dx: -3.035e-3 (own image
-1.61e-3, other images z -1.50e-3, r -1.55e-4; mean P* +2.30e-4). At 0.2 mm, h = 1.2 dx:
-1.477e-3 (own image -9.56e-4, other images z -5.63e-4, r -4e-6; mean P* +4.5e-5). A conservative variant, |r| as the r-weight of tau_rz only (the mirror pairs'
shear z-forces then cancel, the own-image pair vanishes), was measured and rejected: it cuts
the 0.4 mm error to +1.72e-3 (left: the tau_zz part, +1.59e-3, and the pressure's, +1.45e-4)
and 0.2 mm from -1.48e-3 to +4.6e-4, but extends r tau_rz as sign(r) r tau_rz, whose slope the
kernel smears: ring 0 feels 1.338 of the z-force of a linear shear (tests/test_axisymmetric.py::
test_shear_next_to_the_axis_pulls_as_in_the_interior), and the 0.4 mm bar shortens from 21.43 to
21.23 mm (0.2 mm: 21.35 -> 21.33 mm). The tau_zz and pressure parts cannot be balanced by any
weight that is symmetric in the two mirror pairs without the same loss of consistency.

  NUMBA_NUM_THREADS=1 python tools/rz_axis_energy.py [deck] [--set key=value ...]
"""

import argparse
import sys

import numpy as np

import gsph_cli.core.gsph as gsph_module
from gsph_cli.case import build_case
from gsph_cli.core.neighbours import GEO_DWDR, GEO_N
from gsph_cli.deck import load_deck

KINDS = ("real", "axis", "wall")


def _entries(pairs, n):
    """(i, j, k) of every pair entry of the real rows."""
    first = pairs.first[:n]
    count = pairs.count[:n]
    i = np.repeat(np.arange(n), count)
    k = np.concatenate([np.arange(f, f + c) for f, c in zip(first, count)]) if n else np.zeros(0, int)
    return i, pairs.nbr[k], k


def _kind(x, j, n):
    """0 real, 1 axis ghost (r < 0, the corner images included), 2 wall ghost."""
    out = np.zeros(j.shape, int)
    ghost = j >= n
    out[ghost & (x[j, 0] < 0.0)] = 1
    out[ghost & (x[j, 0] >= 0.0)] = 2
    return out


class Ledger:
    """Energy put in (J per radian) by stage, kind of pair and ring, summed over the steps."""

    def __init__(self, rings, dx):
        self.rings, self.dx = rings, dx
        self.rows = {}  # name -> per-ring totals

    def add(self, name, i, value, x):
        ring = np.minimum((np.abs(x[i, 0]) / self.dx).astype(int), self.rings)
        row = self.rows.setdefault(name, np.zeros(self.rings + 1))
        np.add.at(row, ring, value)

    def total(self, name):
        return float(self.rows.get(name, np.zeros(1)).sum())


def instrument(stepper, ledger, dt_box):
    """Wrap the stepper's hydrodynamic and deviatoric stages (and the module's update) so each
    step books its energy into the ledger."""
    n_box = {}
    hydro_stage = stepper._hydrodynamic_stage
    dev_stage = stepper._deviatoric_stage
    stepper.record_stars = True  # every entry's Riemann solution in stepper.star

    def hydrodynamic(st, pairs, dt, grads, half):
        hydro_stage(st, pairs, dt, grads, half)
        n = stepper.p.n
        n_box["n"] = n
        i, j, k = _entries(pairs, n)
        x, v, rho, m, vol, radius = st.x, st.v, st.rho, st.m, st.vol, st.radius
        dwdr = pairs.geo[k, GEO_DWDR]
        star = stepper.star
        p_mean = star[k, 2]
        v_star = star[k, 1]  # each entry's own solution: along its n_ij
        w_mean = p_mean * 0.5 * (x[i, 0] + x[j, 0])
        w_diss = (star[k, 0] - p_mean) * 0.5 * (radius[i] + radius[j])
        kind = _kind(x, j, n)
        # m_i (v_i . a_ik + de_ik) = m_i 2 / (rho_i r_i) V_j P*w dW (-v*): the v_i . n parts cancel
        scale = m[i] * 2.0 / (rho[i] * radius[i]) * vol[j] * dwdr * dt
        own = (kind == 1) & np.all(np.isclose(x[j] * np.array([-1.0, 1.0]), x[i], rtol=0.0, atol=1e-9 * ledger.dx),
                                   axis=1)
        for part, w in (("mean", w_mean), ("diss", w_diss)):
            value = -scale * w * v_star
            for c, name in enumerate(KINDS):
                sel = kind == c
                if c == 1:
                    ledger.add(f"hydro axis own {part}", i[sel & own], value[sel & own], x)
                    ledger.add(f"hydro axis other {part}", i[sel & ~own], value[sel & ~own], x)
                    continue
                ledger.add(f"hydro {name} {part}", i[sel], value[sel], x)
        # the check: the same sum from the rates themselves
        a, de = stepper.rates.acc[:n], stepper.rates.de_dt[:n]
        n_box["hydro_rates"] = float(np.sum(m[:n] * (np.sum(v[:n] * a, axis=1) + de))) * dt
        # hoop: force m P/(rho r) v_r and its work -m P/(rho r) v_r, per particle
        hoop = stepper.p.p[:n] / (rho[:n] * radius[:n]) * v[:n, 0] * m[:n] * dt
        ledger.add("hydro hoop force", np.arange(n), hoop, x)
        ledger.add("hydro hoop work", np.arange(n), -hoop, x)

    def deviatoric(st, pairs, dt, rows):
        dev_stage(st, pairs, dt, rows)
        n = stepper.p.n
        b = stepper._buf
        tau_w, rho_w, v_half = b["tau_w"], b["rho_w"], b["v_half"]
        i, j, k = _entries(pairs, n)
        x, m, vol = st.x, st.m, st.vol
        d = v_half.shape[1]
        g = pairs.geo[k, GEO_N:GEO_N + d] * (vol[j] * pairs.geo[k, GEO_DWDR])[:, None]
        t = tau_w[i, :d, :d] + tau_w[j, :d, :d]
        force = np.einsum("kab,kb->ka", t, g)  # (tau_w,i + tau_w,j) . grad W V_j
        vbar = 0.5 * (v_half[i] + v_half[j])  # v_i . f - (v_i - v_j)/2 . f
        parts = m[i, None] / rho_w[i, None] * vbar * force * dt  # per component: r, z
        kind = _kind(x, j, n)
        own = (kind == 1) & np.all(np.isclose(x[j] * np.array([-1.0, 1.0]), x[i], rtol=0.0, atol=1e-9 * ledger.dx),
                                   axis=1)  # the pair of i with its own image
        for c, name in enumerate(KINDS):
            sel = kind == c
            if c == 1:
                for tag, s in (("own", sel & own), ("other", sel & ~own)):
                    for a, comp in enumerate("rz"):
                        ledger.add(f"dev axis {tag} {comp}", i[s], parts[s, a], x)
                continue
            ledger.add(f"dev {name}", i[sel], parts[sel].sum(axis=1), x)
        hoop = m[:n] * stepper.hoop[:n] * v_half[:n, 0] * dt
        ledger.add("dev hoop force", np.arange(n), hoop, x)
        ledger.add("dev hoop work", np.arange(n), -hoop, x)

    update = gsph_module.hydrodynamic_update

    def hydrodynamic_update(n, dt, st, rates, conservative_energy, rz):
        e0 = _energy(st, n)
        update(n, dt, st, rates, conservative_energy, rz)
        dt_box["hydro"] = dt_box.get("hydro", 0.0) + _energy(st, n) - e0
        dt_box["hydro_rates"] = dt_box.get("hydro_rates", 0.0) + n_box["hydro_rates"]

    stepper._hydrodynamic_stage = hydrodynamic
    stepper._deviatoric_stage = deviatoric
    gsph_module.hydrodynamic_update = hydrodynamic_update


def _energy(st, n):
    return float(np.sum(st.m[:n] * (st.e[:n] + 0.5 * np.sum(st.v[:n] ** 2, axis=1))))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("deck", nargs="?", default="decks/taylor_bar_copper_rz.toml")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--rings", type=int, default=4)
    args = ap.parse_args(argv)
    case = build_case(load_deck(args.deck, args.overrides))
    p = case.initial_particles()
    stepper = case.stepper(p, reorder=False)
    stepper.refresh_eos()
    dx = float(np.sqrt(np.mean(p.m / (p.rho * np.maximum(p.x[:, 0], 1e-30)))))  # planar spacing
    ledger = Ledger(args.rings, dx)
    box = {}
    instrument(stepper, ledger, box)
    e0 = float(np.sum(p.m * (p.e + 0.5 * np.sum(p.v ** 2, axis=1))))
    t_end = args.t_end or case.t_end
    t, steps = 0.0, 0
    while t < t_end * (1 - 1e-12):
        dt = min(stepper.stable_dt(), t_end - t)
        stepper.step(dt)
        t += dt
        steps += 1
    e1 = float(np.sum(p.m * (p.e + 0.5 * np.sum(p.v ** 2, axis=1))))
    print(f"{args.deck} {' '.join(args.overrides)}: {p.n} particles, dx = {dx * 1e3:.3f} mm, "
          f"{steps} steps to t = {t * 1e6:.2f} us")
    print(f"E0 = {e0:.6e} J/rad; E1 - E0 = {e1 - e0:+.4e} ({(e1 - e0) / e0:+.3e} of E0)")
    print(f"hydro stage: measured {box['hydro']:+.4e}, its rates {box['hydro_rates']:+.4e}")
    booked = sum(ledger.total(name) for name in ledger.rows)
    print(f"booked, all stages: {booked:+.4e} ({booked / e0:+.3e} of E0)")
    head = "".join(f"  ring {r:<6d}" for r in range(args.rings)) + f"  ring>={args.rings:<4d}" + "   total/E0"
    print(f"{'':22s}{head}")
    for name in sorted(ledger.rows):
        row = ledger.rows[name]
        print(f"{name:22s}" + "".join(f"{v / e0:+12.3e}" for v in row) + f"{row.sum() / e0:+12.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
