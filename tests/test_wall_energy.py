"""fix wall/gran/luding energy (docs/model.md sec. 7): O(dt^2) conservation for elastic
walls (with a sticking tangential spring too, whose 0.5 kt |xi|^2 is in pe), no
gain beyond the Verlet fluctuation with plasticity and adhesion.
"""

import math

import numpy as np

from lammps_helpers import A, K1, KP, M, grain, header, load, record, run_in_process


def bounce_energy(tmp_path, law, dt, t_end, v0=0.2, tag=""):
    """A grain bouncing between zplane 0 and H (gap 0.5 mm) at v0 along z (and a
    little along x); rows (step, ke, pe) with the fix's energy in pe."""
    H = 2 * A + 5e-4
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3))
    text += grain(1, (0.0, 0.0, H / 2), (0.01, 0.0, v0))
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
             "fix_modify w energy yes\ncompute ke all ke\n"
             f"timestep {dt!r}\nthermo_modify norm no\n")
    path = tmp_path / f"energy{tag}_{dt:.6g}.txt"
    text += record(path, "c_ke", "pe", "f_w[7]") + f"run {int(round(t_end / dt))}\n"
    run_in_process(text)
    return load(path)


def test_elastic_wall_conserves_energy_to_second_order_in_dt(tmp_path):
    """docs/model.md sec. 7: with kp == k1, no damping, no adhesion, no friction
    the wall contact is a linear spring and ke + pe (``fix_modify energy
    yes`` puts 0.5 k1 delta^2 into pe) is conserved by velocity Verlet to
    O(dt^2): the largest relative deviation falls 4x when dt halves
    (accepted 3.5 to 4.5: the leading term is (omega dt)^2 / 8 at the
    deepest point; the phase of the first step in contact adds an
    O(dt^3) wobble).  Six bounces in 20 ms.  Measured: 2.5e-4 at t_c/100,
    ratio 4.07."""
    law = "100 100 0 0.05"
    tc = math.pi * math.sqrt(M / K1)
    dev = []
    for dt in (tc / 100, tc / 200):
        r = bounce_energy(tmp_path, law, dt, 0.02)
        e = r[:, 1] + r[:, 2]
        dev.append(np.abs(e - e[0]).max() / e[0])
        bounces = np.count_nonzero(np.diff((r[:, 3] > 0).astype(int)) == 1)
        assert bounces >= 6 and r[:, 2].max() > 0.3 * e[0]   # real contacts, deep ones
    print(f"\nelastic wall: max |dE|/E {dev[0]:.3g} (dt = t_c/100), {dev[1]:.3g} (t_c/200), "
          f"ratio {dev[0] / dev[1]:.3f}")
    assert dev[0] < 1e-3
    assert 3.5 < dev[0] / dev[1] < 4.5


def test_plastic_adhesive_wall_never_gains_energy_beyond_second_order(tmp_path):
    """docs/model.md sec. 7: with plasticity (kp = 5 k1), a tensile branch
    (kc = 20 N/m: beta = 0.2 < beta* = 1/3, so it never sticks, eq. 39) and
    reversible adhesion (fa = 2e-5 N over 5e-5 m) the recoverable energy in pe
    plus ke can only fall, up to the O(dt^2) Verlet fluctuation.  Impact at
    0.6 m/s (chi = 1.46: beyond the plastic limit, the kp branch is used).
    The largest rise above the running minimum must stay below the elastic
    fluctuation on the stiffest branch, 2 (omega_p dt)^2/8 E0 with
    omega_p = sqrt(kp/m) (the factor 2 over the leading (omega dt)^2/8 is
    what the elastic test above measures), and must fall ~4x (accepted > 3)
    when dt halves.  The grain dissipates (E falls below 0.8 E0) but keeps
    bouncing.  Measured: rise 1.3e-4 E0 (bound 2.5e-4 E0) at t_c(kp)/100,
    ratio 4.00; 4 bounces."""
    law = "100 500 20 0.05 adhesion reversible 2e-5 0.4"
    V0 = 0.6
    tc = math.pi * math.sqrt(M / KP)
    rises = []
    for dt in (tc / 100, tc / 200):
        r = bounce_energy(tmp_path, law, dt, 0.02, v0=V0, tag="plastic")
        e = r[:, 1] + r[:, 2]
        rise = (e - np.minimum.accumulate(e)).max()
        bound = 2.0 * (math.sqrt(KP / M) * dt) ** 2 / 8.0 * e[0]
        rises.append(rise)
        bounces = np.count_nonzero(np.diff((r[:, 3] > 0).astype(int)) == 1)
        print(f"\nplastic, adhesive wall, dt = t_c(kp)/{tc / dt:.0f}: largest rise "
              f"{rise / e[0]:.3g} E0, bound {bound / e[0]:.3g} E0; E_end {e[-1] / e[0]:.3f} E0; "
              f"{bounces} bounces")
        assert rise <= bound
        assert e[-1] < 0.8 * e[0] and bounces >= 3
    print(f"ratio of the rises {rises[0] / rises[1]:.3f}")
    assert rises[0] / rises[1] > 3.0


def test_elastic_wall_with_a_sticking_tangential_spring_conserves_energy(tmp_path):
    """docs/model.md sec. 10: the tangential spring's 0.5 kt |xi|^2 is part of the
    recoverable energy (in pe with ``fix_modify energy yes``).  A grain held
    between zplane 0 and H = 2a - 40 um (overlap 20 um on each side, always
    in contact: the Coulomb limit mu k1 delta never vanishes), elastic normal
    law, mu = 100 (never slides), gamma_t = 0, no damping, set rocking with a
    tangential velocity, spin and a small vertical oscillation.  ke +
    rotational ke + pe is conserved to O(dt^2): the largest relative
    deviation (relative to E0 minus the static normal energy k1 d0^2 of the
    centred grain) falls ~4x (3.5 to 4.5) when dt halves.  The spring energy
    (pe minus 0.5 k1 (delta_lo^2 + delta_hi^2) from the geometry) reaches
    > 20 % of that energy, so leaving it out of pe would show as an O(1)
    deviation.  (A bouncing grain is no
    test: at separation the limit mu (f_hys + kc delta) goes to 0 and the
    spring's energy is dissipated by sliding, as the model says.)"""
    law = "100 100 0 0.05 tangential 60 100 0"
    d0 = 2e-5
    H = 2 * A - 2 * d0
    tc = math.pi * math.sqrt(M / (3.5 * 60))
    dev = []
    for dt in (tc / 100, tc / 200):
        text = header((-0.05, 0.05, -0.05, 0.05, -1e-3, H + 1e-3))
        text += grain(1, (0.0, 0.0, H / 2), (0.02, -0.01, 0.02), (5.0, 20.0, 3.0))
        text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
                 "fix_modify w energy yes\ncompute ke all ke\ncompute rot all erotate/sphere\n"
                 f"timestep {dt!r}\nthermo_modify norm no\n")
        path = tmp_path / f"tang_{dt:.6g}.txt"
        text += (record(path, "c_ke", "c_rot", "pe", "f_w[7]", "z[1]")
                 + f"run {int(round(0.01 / dt))}\n")
        run_in_process(text)
        r = load(path)
        e = r[:, 1] + r[:, 2] + r[:, 3]
        dynamic = e[0] - K1 * d0**2
        dev.append(np.abs(e - e[0]).max() / dynamic)
        assert np.all(r[:, 4] == 2)                                  # both walls, always
        z = r[:, 5]
        spring = r[:, 3] - 0.5 * K1 * ((A - z) ** 2 + (A - (H - z)) ** 2)
        assert spring.min() >= -1e-12 * e[0] and spring.max() > 0.2 * dynamic
    print(f"\nheld grain with tangential springs: max |dE|/E {dev[0]:.3g}, {dev[1]:.3g}, ratio "
          f"{dev[0] / dev[1]:.3f}")
    assert dev[0] < 1e-3
    assert 3.5 < dev[0] / dev[1] < 4.5
