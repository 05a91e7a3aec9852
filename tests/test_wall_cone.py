"""fix wall/gran/luding on a ``region cone`` (side in): a single grain on the inside
of a hopper wall under gravity, with wall friction (docs/model.md secs. 10, 11).

The grain is placed at rest on the generatrix at azimuth 0 (the xz plane) of a
cone about z whose half-angle is alpha = 90 deg - theta, so the wall is an
incline at theta to the horizontal.  By symmetry it stays in the xz plane and
its centre moves parallel to the generatrix (a straight line): the cone's
curvature across the generatrix does not bend the path.  It starts at its
equilibrium overlap on first loading, k1 delta0 = m g cos(theta) (kc = 0, no
adhesion, so the Coulomb load is L = f_hys = k1 delta, sec. 10), so it does not
bounce.  The closed forms are those of a solid sphere (I = 2/5 m a^2, the
contact point at distance a from the centre as in the model):

* spin locked (``fix nve``: the torque is not integrated) and mu > tan(theta):
  it stays; the wall carries the weight m g;
* spin locked, mu < tan(theta): it slides at g (sin theta - mu cos theta);
* spin free, mu >= (2/7) tan(theta): it rolls without slipping at
  (5/7) g sin(theta), omega = v / a;
* spin free, mu < (2/7) tan(theta): it slides at g (sin theta - mu cos theta)
  while the spin grows at 5 mu g cos(theta) / (2 a).

(A free sphere cannot stay on an incline at any mu: static friction makes it
roll.  "Stays" needs the spin locked, or rolling resistance.)

Curvature: LAMMPS's cone region (src/region_cone.cpp, surface_interior)
reports for the lateral face the radius -2 r_s, r_s the cone's radius at the
contact point (the convention of its cylinder region), not the principal
radius across the generatrix, -r_s / cos(alpha), nor the infinite one along
it.  The fix takes it as R_w (docs/model.md sec. 11), so
a12 = 2 a R_w / (a + R_w) = 4 a r_s / (2 r_s - a).  a12 enters only delta_p
(eq. 11) and so k2 and the plastic and unloading branches; the forces of a
grain resting or sliding at constant overlap on its loading line,
f_hys = k1 delta, do not depend on it, so none of the balances below does.
It is measured here through the ``contacts`` array's k2 (sec. 4:
k2 = k1 + (kp - k1) dmax / delta_p).
"""

import math

import numpy as np
import pytest

from lammps_helpers import A, G, K1, KP, M, PHI_F, SPIN, TC_KP, grain, header, load, record, \
    run_in_process

R0, H, ZS = 0.004, 0.03, 0.015       # cone radius at z = 0, height, start height of the contact
KT = 200.0 / 7.0                     # 2/7 k1: the tangential mode rings near the normal one
GAMMA_N, GAMMA_T = 0.02, 0.02 * 2.0 / 7.0   # 0.3 of critical 2 sqrt(k1 m); tangential 2/7 of it
DT = TC_KP / 100


def cone_track(tmp_path, theta_deg, mu, spin, steps=12000):
    """The grain on the cone wall; rows (t, s, v_s, w_y, f_w[1..4], k2, dmax, branch,
    z_contact): s and v_s along the generatrix downwards from the start, z_contact
    the height of the contact point (centre minus (a - delta) n)."""
    theta = math.radians(theta_deg)
    alpha = math.pi / 2 - theta                      # half-angle of the cone
    r_hi = R0 + H * math.tan(alpha)
    delta0 = M * G * math.cos(theta) / K1            # equilibrium overlap on first loading
    n = np.array([-math.sin(theta), 0.0, math.cos(theta)])    # from the wall to the grain
    x0 = np.array([R0 + ZS * math.tan(alpha), 0.0, ZS]) + (A - delta0) * n
    law = f"100 500 0 0.05 damping {GAMMA_N!r} tangential {KT!r} {mu!r} {GAMMA_T!r}"
    b = r_hi + 0.005
    text = header((-b, b, -b, b, -0.005, H + 0.005)) + grain(1, tuple(x0))
    text += f"region c cone z 0 0 {R0!r} {r_hi!r} 0 {H!r} side in open 1 open 2\n"
    text += (f"fix 1 all {'nve/sphere' if spin else 'nve'}\n"
             f"fix g all gravity {G!r} vector 0 0 -1\n"
             f"fix w all wall/gran/luding {law} region c contacts\ntimestep {DT!r}\n" + SPIN)
    text += ("compute cc all reduce max f_w[1] f_w[2] f_w[3] f_w[4]\n")
    path = tmp_path / f"cone_{theta_deg}_{mu}_{spin}.txt"
    text += record(path, "x[1]", "z[1]", "vx[1]", "vz[1]", "c_spin[2]", "f_w[1]", "f_w[2]",
                   "f_w[3]", "f_w[4]", "c_cc[1]", "c_cc[2]", "c_cc[3]", "c_cc[4]")
    run_in_process(text + f"run {steps}\n")
    r = load(path)
    down = np.array([-math.cos(theta), -math.sin(theta)])      # (x, z) down the generatrix
    s = (r[:, 1] - x0[0]) * down[0] + (r[:, 2] - x0[2]) * down[1]
    v = r[:, 3] * down[0] + r[:, 4] * down[1]
    delta = r[:, 10]
    zc = r[:, 2] - (A - delta) * n[2]
    return dict(t=r[:, 0] * DT, s=s, v=v, wy=r[:, 5], fw=r[:, 6:9], ncont=r[:, 9],
                delta=delta, dmax=r[:, 11], k2=r[:, 12], branch=r[:, 13], zc=zc,
                theta=theta, alpha=alpha, x=r[:, 1], z=r[:, 2])


def fit_rate(t, y, t0=0.01):
    """Slope of a straight line through y(t) for t > t0 (the transient of the spring
    that starts unstretched has decayed: damping 0.3 of critical in the rolling mode,
    e^-9 by 10 ms)."""
    w = t > t0
    return np.polyfit(t[w], y[w], 1)[0]


def test_locked_grain_stays_on_a_cone_steeper_friction_than_its_incline(tmp_path):
    """theta = 20 deg, mu = 1.0 > 2 tan(theta) = 0.73: even the overshoot of the
    unstretched spring (at most twice the static force) stays below the limit, so the
    contact never slips and the spin-locked grain stays.  The static spring stretch
    is m g sin(theta) / kt = 1.3e-6 m, the whole displacement (1e-6 relative).
    Force balance: the wall's global vector tends to (0, 0, -m g).  What is left
    is m times the acceleration of the tangential ringing, which starts at the
    static friction m g sin(theta) (the spring starts unstretched) and decays as
    exp(-gamma_t t / (2 m)) = exp(-256 t/s) (damping 0.16 of critical; the normal
    mode starts at rest at its equilibrium and does not ring).  Bound from t0 =
    40 ms on: 1.2 sin(theta) exp(-gamma_t t0 / (2 m)) m g = 1.5e-5 m g (the 1.2
    covers 1/sqrt(1 - 0.16^2) and the viscous part); measured 9.5e-6.  The zero
    y component is exact by symmetry."""
    tr = cone_track(tmp_path, 20, 1.0, spin=False)
    theta = tr["theta"]
    stretch = M * G * math.sin(theta) / KT
    t0 = 0.04
    late = tr["t"] > t0
    fw = tr["fw"][late]
    err = np.abs(fw - np.array([0.0, 0.0, -M * G])).max() / (M * G)
    bound = 1.2 * math.sin(theta) * math.exp(-GAMMA_T * t0 / (2 * M))
    print(f"\nstays: displacement {tr['s'][-1]:.4g} m (spring stretch {stretch:.4g} m), "
          f"|f_wall - (0, 0, -m g)| {err:.3g} m g (bound {bound:.3g}), "
          f"|v| {np.abs(tr['v'][late]).max():.3g} m/s")
    assert np.all(tr["ncont"] == 1.0)
    assert tr["s"][-1] == pytest.approx(stretch, rel=1e-6)   # the static spring, no slip
    assert np.abs(tr["s"]).max() <= 2.0 * stretch
    assert err <= bound
    assert np.all(tr["fw"][:, 1] == 0.0)


def test_cone_reports_twice_its_local_radius_as_curvature(tmp_path):
    """From k2 = k1 + (kp - k1) dmax / delta_p and delta_p = kp phi_f a12 / (kp - k1)
    (docs/model.md sec. 4), a12 = dmax (kp - k1)^2 / ((k2 - k1) kp phi_f).  At
    alpha = 70 deg the candidates differ: LAMMPS's -2 r_s gives a12/(2a) - 1 =
    a / (2 r_s - a) = 1.23 %, the principal radius -r_s/cos(alpha) 0.84 %, a plane 0.
    Measured: -2 r_s to 3e-15; required 1e-9 (k2 - k1 = 3 N/m carries a
    round-off of 1e-14 k1; r_s, the cone's radius at the height of the contact
    point, is computed here from the centre and the overlap)."""
    tr = cone_track(tmp_path, 20, 1.0, spin=False, steps=200)
    a12 = tr["dmax"] * (KP - K1) ** 2 / ((tr["k2"] - K1) * KP * PHI_F)
    r_s = R0 + tr["zc"] * math.tan(tr["alpha"])
    lammps = 4 * A * r_s / (2 * r_s - A)
    principal = 2 * A * r_s / (r_s - A * math.cos(tr["alpha"]))
    err = np.abs(a12[5:] / lammps[5:] - 1).max()
    print(f"\na12/(2a) - 1 = {a12[-1] / (2 * A) - 1:.5f}; -2 r_s: {lammps[-1] / (2 * A) - 1:.5f} "
          f"(error {err:.2g}); -r_s/cos(alpha): {principal[-1] / (2 * A) - 1:.5f}")
    assert np.all(np.isin(tr["branch"][5:], (1.0, 2.0)))   # on the k1 line at dmax, in contact
    assert err <= 1e-9
    assert abs(a12[-1] / principal[-1] - 1) > 1e-3


def test_locked_grain_slides_down_the_cone_at_g_sin_minus_mu_cos(tmp_path):
    """theta = 30 deg, mu = 0.1 < tan(theta), spin locked: Coulomb sliding at
    g (sin theta - mu cos theta) = 4.055 m/s^2.  The sliding force mu k1 delta with
    delta constant (the centre moves parallel to the generatrix) is constant, and
    velocity Verlet integrates a constant force exactly: measured 1e-13, required
    1e-9.  The wall force is the rest of Newton's law, f_wall = m (g - a_vec)
    (g = (0, 0, -g)), checked late in the run to 1e-9 of m g; the path stays on the
    generatrix line (the contact point keeps its distance a - delta0 from it,
    i.e. delta constant to 1e-6 of delta0)."""
    tr = cone_track(tmp_path, 30, 0.1, spin=False)
    theta = tr["theta"]
    closed = G * (math.sin(theta) - 0.1 * math.cos(theta))
    acc = fit_rate(tr["t"], tr["v"])
    late = tr["t"] > 0.01
    a_vec = closed * np.array([-math.cos(theta), 0.0, -math.sin(theta)])
    f_wall = M * (np.array([0.0, 0.0, -G]) - a_vec)
    ferr = np.abs(tr["fw"][late] - f_wall).max() / (M * G)
    d0 = M * G * math.cos(theta) / K1
    derr = np.abs(tr["delta"][late] / d0 - 1).max()
    print(f"\nlocked sliding: a = {acc:.12g} m/s^2, closed form {closed:.12g} (relative "
          f"{abs(acc / closed - 1):.2g}); wall force {ferr:.2g} m g; overlap {derr:.2g}; "
          f"slid {tr['s'][-1] * 1e3:.3f} mm")
    assert acc == pytest.approx(closed, rel=1e-9)
    assert ferr <= 1e-9 and derr <= 1e-6
    assert np.all(tr["wy"] == 0.0)


def test_free_sphere_rolls_down_the_cone_without_slipping(tmp_path):
    """theta = 30 deg, mu = 0.4 >= (2/7) tan(theta) = 0.165: rolling without slipping
    at (5/7) g sin(theta) = 3.504 m/s^2 and omega = v / a about -y, the static
    friction (2/7) m g sin(theta) below mu m g cos(theta).  The spring starts
    unstretched: the tangential mode (effective mass 2/7 m, 0.3 of critical)
    rings down by e^-9 within 10 ms, then the fit runs over 50 ms.  Measured 1.6e-8
    relative (the decayed ringing); required 1e-6.  No slip: |v - a |w|| < 1e-6 v
    late in the run (the spring holds a constant stretch)."""
    tr = cone_track(tmp_path, 30, 0.4, spin=True)
    theta = tr["theta"]
    closed = 5.0 / 7.0 * G * math.sin(theta)
    acc = fit_rate(tr["t"], tr["v"])
    spin = fit_rate(tr["t"], -tr["wy"])
    late = tr["t"] > 0.02
    slip = np.abs(tr["v"][late] + A * tr["wy"][late]).max() / tr["v"][late].max()
    print(f"\nrolling: a = {acc:.10g} m/s^2, closed form {closed:.10g} (relative "
          f"{abs(acc / closed - 1):.2g}); spin rate {spin:.8g} 1/s^2 vs a/a "
          f"{closed / A:.8g}; slip {slip:.2g} of v")
    assert acc == pytest.approx(closed, rel=1e-6)
    assert spin == pytest.approx(closed / A, rel=1e-6)
    assert slip <= 1e-6
    # slower than locked sliding at the same mu would be, faster than sticking
    assert acc < G * math.sin(theta)


def test_free_sphere_slides_and_spins_up_below_two_sevenths_tan_theta(tmp_path):
    """theta = 30 deg, mu = 0.1 < (2/7) tan(theta) = 0.165: the contact slides, the
    centre accelerates at g (sin theta - mu cos theta) = 4.055 m/s^2 (the same as
    the locked grain) and the friction torque a mu m g cos(theta) spins it up at
    5 mu g cos(theta) / (2 a) = 1931 1/s^2.  Constant forces, so exact up to
    round-off after the first steps (the spring first stretches to the limit):
    measured 1e-13, required 1e-9.  The slip v - a |w| grows at their difference."""
    tr = cone_track(tmp_path, 30, 0.1, spin=True)
    theta = tr["theta"]
    closed = G * (math.sin(theta) - 0.1 * math.cos(theta))
    closed_spin = 5 * 0.1 * G * math.cos(theta) / (2 * A)
    acc = fit_rate(tr["t"], tr["v"])
    spin = fit_rate(tr["t"], -tr["wy"])
    slip_rate = fit_rate(tr["t"], tr["v"] + A * tr["wy"])
    print(f"\nslip-rolling: a = {acc:.12g} (closed {closed:.12g}, relative "
          f"{abs(acc / closed - 1):.2g}); spin rate {spin:.12g} (closed {closed_spin:.12g}, "
          f"relative {abs(spin / closed_spin - 1):.2g})")
    assert acc == pytest.approx(closed, rel=1e-9)
    assert spin == pytest.approx(closed_spin, rel=1e-9)
    assert slip_rate == pytest.approx(closed - A * closed_spin, rel=1e-9)
    assert slip_rate > 0.0
