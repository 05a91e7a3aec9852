"""Cold spray on a flat substrate (mesocontact.scenes.substrate.substrate(wall=True)):
a grain hits fix wall/gran/luding at a range of speeds, in LAMMPS.

On a wall mr = m and a12 = 2a (docs/model.md sec. 11), so the closed forms of
two grains hold with those values: adhesion sticking below v_f^a = fa/sqrt(m kca)
(eq. 20) and the plastic window [chi_c1, chi_c2] v_p with v_p = sqrt(k1/m) delta_p,
delta_p = kp/(kp - k1) phi_f 2a (eqs. 11, 13, 31, 35). The reference material of
the paper's Fig. 5: k1 = 100, kp = 500, kc = 100 N/m, phi_f = 0.05, jump-in
fa = 5e-7 N, kca = kc; grain radius 1.1 mm, 2000 kg/m^3. About 10 s.
"""

import math

import numpy as np
import pytest

from mesocontact import theory
from mesocontact.scenes.substrate import substrate

A, RHO = 1.1e-3, 2000.0
M = 4.0 / 3.0 * math.pi * A ** 3 * RHO
K1, KP, PHI_F, FA, KCA = 100.0, 500.0, 0.05, 5e-7, 100.0
V_FA = FA / math.sqrt(M * KCA)                                    # eq. 20, mr = m
V_P = math.sqrt(K1 / M) * KP / (KP - K1) * PHI_F * 2 * A          # eq. 13, a12 = 2a
C1, C2 = theory.chi_c1(4.0, 1.0), theory.chi_c2(4.0, 1.0)         # eqs. 31, 35: 0.5, 1.1547


@pytest.fixture(scope="module")
def flat():
    return substrate(wall=True)


def test_flat_substrate_thresholds_are_those_of_a_grain_on_a_wall(flat):
    """v_f^a and the window from mr = m, a12 = 2a, computed here independently."""
    g = flat["grains"]
    assert g.wall and g.mr == pytest.approx(M, rel=1e-12) and g.a12 == pytest.approx(2 * A)
    assert flat["v_fa"] == pytest.approx(V_FA, rel=1e-12)
    assert flat["v_window"] == pytest.approx((C1 * V_P, C2 * V_P), rel=1e-12)


def test_flat_substrate_deposits_below_v_fa_and_inside_the_plastic_window(flat):
    """Every impact well inside a regime has that regime's outcome: deposited below
    v_f^a and for chi_c1 < chi < chi_c2, rebound in between and above. 'Well inside'
    leaves 20 % around v_f^a (the jump-in pull-off, eq. 19, depends on the speed
    after the contact, not exactly v_i) and 5 % at the window's edges, where e -> 0
    and the dt = t_c(kp)/400 error of the jump-in (O(dt), ~1e-3 in e) decides."""
    v, stuck = flat["velocity"], flat["stuck"]
    lo, hi = C1 * V_P, C2 * V_P
    expect = {"deposited (adhesion)": v < 0.8 * V_FA,
              "rebound (between)": (v > 1.2 * V_FA) & (v < 0.95 * lo),
              "deposited (plastic window)": (v > 1.05 * lo) & (v < 0.95 * hi),
              "rebound (fast)": v > 1.05 * hi}
    for name, where in expect.items():
        assert where.any(), name
        want = name.startswith("deposited")
        assert np.all(stuck[where] == want), (name, v[where], stuck[where])


def test_flat_substrate_lammps_agrees_with_the_exact_solver(flat):
    """LAMMPS (fix wall/gran/luding) against the event-driven exact solver of the same
    wall impact (no time step): same outcome at every speed, and the same rebound
    speed ratio e to 2e-3 (dt = t_c(kp)/400, jump-in error O(dt))."""
    ex = flat["exact"]
    idx = np.searchsorted(ex["velocity"], flat["velocity"])
    assert np.allclose(ex["velocity"][idx], flat["velocity"], rtol=0, atol=0)
    assert np.array_equal(ex["stuck"][idx], flat["stuck"])
    assert np.allclose(ex["e"][idx], flat["e"], atol=2e-3)


def _exact_at(result, v):
    """The exact solver's e and outcome at the engine speeds v."""
    ex = result["exact"]
    k = np.searchsorted(ex["velocity"], v)
    assert np.array_equal(ex["velocity"][k], v)
    return ex["e"][k], ex["stuck"][k]


def test_a_wall_is_the_flat_limit_of_the_frozen_grain(flat):
    """docs/model.md sec. 11: a plane wall is a frozen grain of infinite radius.
    The same impacts in LAMMPS on frozen grains of radius R = 50 a and 500 a
    (a12 = 2a R/(R + a), mr = m as on the wall) against the wall's:

    * outcomes: at 500 a every speed sticks or rebounds as on the wall; at 50 a
      only speeds between the two plastic windows' lower or upper edges differ
      (the grain's window lies lower by the factor 50/51, eqs. 13, 31, 35);
    * rebound: e(R) - e(wall) is the exact solver's e(R) - e(wall) (no time
      step) to 3e-5 (measured <= 1.1e-5, the dt error of the two LAMMPS runs
      nearly cancelling), while it reaches 7e-3 at 50 a: the simulated
      outcome moves onto the wall's as the curvature vanishes;
    * and it vanishes like a/R: R (e(R) - e(wall)) is the same at 50 a and
      500 a to 15 % (measured <= 4.7 %, the O((a/R)^2) term; 0.1 % away from
      the window's edge).
    """
    v = flat["velocity"]
    e_wall_exact, _ = _exact_at(flat, v)
    scaled = {}
    for ratio in (50.0, 500.0):
        grain = substrate(ratio=ratio, velocities=v, exact_points=2)
        assert np.array_equal(grain["velocity"], v)
        shrink = ratio / (ratio + 1.0)            # the grain's v_p over the wall's
        lo, hi = flat["v_window"]
        between = ((v > shrink * lo) & (v < lo)) | ((v > shrink * hi) & (v < hi))
        assert ratio < 100 or not between.any()
        assert np.array_equal(grain["stuck"][~between], flat["stuck"][~between]), ratio
        assert np.all(grain["stuck"][between] != flat["stuck"][between]), ratio
        rebound = ~grain["stuck"] & ~flat["stuck"]
        e_grain_exact, _ = _exact_at(grain, v)
        de = (grain["e"] - flat["e"])[rebound]
        de_exact = (e_grain_exact - e_wall_exact)[rebound]
        print(f"\nR = {ratio:g} a: e(R) - e(wall) up to {np.abs(de).max():.3g}, off the exact "
              f"solver's by {np.abs(de - de_exact).max():.3g}")
        assert np.abs(de - de_exact).max() <= 3e-5
        scaled[ratio] = (ratio * (grain["e"] - flat["e"]), rebound)
    (s50, r50), (s500, r500) = scaled[50.0], scaled[500.0]
    both = r50 & r500
    assert both.sum() >= 10
    assert np.all(np.abs(s500[both] - s50[both]) <= 0.15 * np.abs(s50[both]))
