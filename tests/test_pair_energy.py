"""Energy of pair gran/luding contacts (docs/model.md sec. 7): ke + pe conserved to
O(dt^2) without dissipation, never rising beyond the O(dt^2) Verlet fluctuation
with plasticity, adhesion and damping.
"""

import math
import time

import numpy as np
import pytest

from lammps_helpers import A_REF, MR_REF, lammps_session, load_record, two_grain_input
from mesocontact import Params


def two_grain_energy(p, v, dt, nsteps, gap, tmp_path, tag):
    """ke + pe per step of a head-on two-grain collision (LAMMPS thermo ke and pe)."""
    rec = tmp_path / f"energy_{tag}.txt"
    with lammps_session() as lmp:
        lmp.commands_string(two_grain_input(p, v, dt, gap, record=str(rec)))
        lmp.command(f"run {nsteps}")
    rows = load_record(rec)
    return rows[:, 5] + rows[:, 6], rows


ELASTIC_ADHESIVE = Params(k1=100.0, kp=100.0, kc=100.0, phi_f=0.05, adhesion="reversible",
                          fa=5e-5, kca=100.0)


def test_energy_is_conserved_to_order_dt2_without_dissipation(tmp_path):
    """kp = k1 (no plasticity, docs/model.md sec. 2), no damping, reversible adhesion
    (a continuous force: -fa - kca delta out to delta_a = -fa/kca = -5e-7 m):
    ke + pe of docs/model.md sec. 7 is conserved up to the velocity-Verlet error,
    O(dt^2) (sec. 7).  Impact at 3 v_f^a (eq. 20), so the pair separates.

    The error of a collision depends on where the kinks of the force (delta = 0
    and delta_a) fall within a time step, so it is measured over 24 phases of
    the initial gap, for dt = t_c/400 and t_c/800 (t_c = pi sqrt(mr/k1)): the
    rms net drift (after the collision) and the largest deviation during it
    both fall by 4 when dt halves (accepted: 3 to 5.3, measured ~4.3 and ~3.9).
    At dt = t_c/2000 both are below 1e-4 relative (the required bound;
    measured ~1e-6).  The time step resolves the adhesion range (~130 steps
    to cross it at t_c/400): were the range narrower than v dt, the force would
    act like a jump and the error would be O(dt) (cf. the jump-in tests)."""
    p = ELASTIC_ADHESIVE
    tc = math.pi * math.sqrt(MR_REF / p.k1)
    v = 3.0 * p.v_f_a(MR_REF)
    reach = -p.delta_a

    def sweep(f, phases):
        dt = tc / f
        n = int(1.3 * tc / dt + 3 * reach / (v * dt))
        net, dev = [], []
        for k, ph in enumerate(phases):
            e, rows = two_grain_energy(p, v, dt, n, reach + ph * v * dt, tmp_path, f"{f}_{k}")
            gap = 2 * A_REF - (rows[-1, 2] - rows[-1, 1])
            assert gap < -reach            # separated: out of the adhesion range again
            net.append((e[-1] - e[0]) / e[0])
            dev.append(np.abs(e - e[0]).max() / e[0])
        return np.sqrt(np.mean(np.square(net))), max(dev)

    phases = (np.arange(24) + 0.5) / 24
    t0 = time.perf_counter()
    net1, dev1 = sweep(400, phases)
    net2, dev2 = sweep(800, phases)
    net3, dev3 = sweep(2000, [0.37])
    print(f"\nrms net drift {net1:.3g} (t_c/400), {net2:.3g} (t_c/800): ratio {net1 / net2:.2f}; "
          f"max deviation {dev1:.3g}, {dev2:.3g}: ratio {dev1 / dev2:.2f}; at t_c/2000: net "
          f"{net3:.3g}, max deviation {dev3:.3g}; {time.perf_counter() - t0:.1f} s")
    assert 3.0 <= net1 / net2 <= 5.3
    assert 3.0 <= dev1 / dev2 <= 5.3
    assert net3 <= 1e-4 and dev3 <= 1e-4


def largest_rise(e):
    """max over t of E(t) - min_{s <= t} E(s): how far ke + pe ever climbs back."""
    return float(np.max(e - np.minimum.accumulate(e)))


@pytest.mark.parametrize("damping", [0.0, 5e-3])
def test_energy_never_rises_beyond_the_verlet_fluctuation_with_dissipation(tmp_path, damping):
    """Plasticity (kp = 5 k1), the tensile branch, reversible adhesion and (here)
    damping only dissipate: in exact dynamics ke + pe never increases
    (docs/model.md sec. 7).  Velocity Verlet adds a bounded O(dt^2) fluctuation:
    for a linear spring the full-step energy oscillates by (omega dt)^2 / 4 of
    the spring energy, and the stiffest branch is kp, so any rise of ke + pe
    must stay below (omega_p dt)^2 / 4 E0, omega_p = sqrt(kp / mr).  Checked for a
    rebound (chi = 0.3), a sticking pair (chi = 0.8, inside [0.5, 1.1547]) and a
    collision beyond the plastic limit (chi = 2), at dt = t_c(kp)/50 and
    t_c(kp)/100, over 8 contact times (measured: at most 0.75 of the bound)."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=damping,
               adhesion="reversible", fa=5e-5, kca=100.0)
    tc = p.contact_time(MR_REF, "kp")
    results = []
    for chi in (0.3, 0.8, 2.0):
        v = chi * p.v_p(MR_REF, A_REF)
        for f in (50, 100):
            dt = tc / f
            e, _ = two_grain_energy(p, v, dt, 8 * f, -p.delta_a + 0.37 * v * dt, tmp_path,
                                    f"{chi}_{f}")
            bound = (math.pi / f) ** 2 / 4 * e[0]       # (omega_p dt)^2 / 4 E0
            results.append((chi, f, largest_rise(e) / bound, e[-1] / e[0]))
            assert largest_rise(e) <= bound, (chi, f)
            assert e[-1] < e[0]
    print("\n(chi, t_c/dt, rise / bound, E_end / E0): "
          + "; ".join(f"({c}, {f}, {r:.2f}, {q:.3g})" for c, f, r, q in results))
