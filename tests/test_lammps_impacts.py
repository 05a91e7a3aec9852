"""pair_style gran/luding in LAMMPS against the paper's closed forms.

Two grains of the reference set (docs/model.md sec. 9) collide head-on in LAMMPS
(driven through the lammps module by mesocontact.impact).  The expected
values are written out here from the energy balance of the law (paper eqs.
22-29), independently of mesocontact.theory:

    with k2 = k1 (1 + X):  e_n^2 = 1/(1 + X) - beta X^2 / ((1 + X)(1 + beta + X))

X = eta chi for linear unloading (eq. 27), X = eta sqrt(chi) for sqrt
unloading (eq. 42 in eq. 22); above the limit velocity e_n^2 = 1 + (A - 1)/chi^2
with A = e_n(chi = 1)^2 (eqs. 28-29).  The time step is t_c(kp)/1000, where
the required tolerance 2e-3 holds with a wide margin (measured errors ~1e-6).
"""

import math

import pytest

from conftest import REFERENCE_DENSITY, REFERENCE_MR, REFERENCE_RADIUS, closed_form_en
from mesocontact import Params, impact

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat

TOLERANCE = 2e-3


def lammps_e(params, chi, steps_per_tc=1000, **kw):
    v_p = params.v_p(REFERENCE_MR, REFERENCE_RADIUS)
    dt = params.contact_time(REFERENCE_MR, "kp") / steps_per_tc
    return impact(params, REFERENCE_RADIUS, REFERENCE_DENSITY, chi * v_p, engine="lammps",
                  dt=dt, **kw)


REFERENCE = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)


@pytest.mark.parametrize("chi", [0.1, 0.34, 0.45])
def test_restitution_below_limit_velocity_matches_eq27(chi):
    r = lammps_e(REFERENCE, chi)
    expected = closed_form_en(4.0, 1.0, chi)
    assert not r.stuck
    assert abs(r.e - expected) <= TOLERANCE, (r.e, expected)


@pytest.mark.parametrize("chi", [1.37, 3.0])
def test_restitution_beyond_limit_velocity_matches_eq28(chi):
    r = lammps_e(REFERENCE, chi)
    expected = closed_form_en(4.0, 1.0, chi)
    assert abs(r.e - expected) <= TOLERANCE, (r.e, expected)
    assert r.dmax > REFERENCE.delta_p(REFERENCE_RADIUS)  # the kp limit branch was reached


@pytest.mark.parametrize("chi", [0.55, 0.8, 1.0, 1.1])
def test_pair_sticks_inside_window_of_eqs31_35(chi):
    """chi_c1 = 0.5 and chi_c2 = 1.1547 for eta = 4, beta = 1 (docs/model.md sec. 9)."""
    r = lammps_e(REFERENCE, chi)
    assert r.stuck and r.e == 0.0 and r.e_n == 0.0


@pytest.mark.parametrize("chi", [0.05, 0.3, 0.7, 2.0])
def test_sqrt_unloading_matches_eq27_with_sqrt_interpolation(chi):
    p = Params(k1=100.0, kp=500.0, kc=20.0, phi_f=0.05, unloading="sqrt")
    expected = closed_form_en(4.0, 0.2, chi, "sqrt")
    r = lammps_e(p, chi)
    assert abs(r.e - expected) <= TOLERANCE, (r.e, expected)
    assert (r.e == 0.0) == (expected == 0.0)


@pytest.mark.parametrize("chi", [0.2, 0.6, 0.95, 2.5])
def test_no_adhesion_beta_zero_follows_eq27_without_second_term(chi):
    p = Params(k1=100.0, kp=500.0, kc=0.0, phi_f=0.05)
    expected = closed_form_en(4.0, 0.0, chi)
    r = lammps_e(p, chi)
    assert not r.stuck
    assert abs(r.e - expected) <= TOLERANCE, (r.e, expected)


@pytest.mark.parametrize("velocity", [1e-6, 1e-2, 1.0])
def test_equal_stiffnesses_give_a_perfectly_elastic_collision(velocity):
    """kp == k1: linear elasticity, no dissipation: e = 1.  Velocity Verlet
    conserves energy to O(dt^2) for a linear spring, and the contact switching
    on within a step adds O(dt^2) too: (1/1000)^2 = 1e-6 bounds it."""
    p = Params(k1=100.0, kp=100.0, kc=100.0, phi_f=0.05)
    dt = p.contact_time(REFERENCE_MR, "kp") / 1000
    r = impact(p, REFERENCE_RADIUS, REFERENCE_DENSITY, velocity, engine="lammps", dt=dt)
    assert abs(r.e - 1.0) < 1e-6


def jumpin(kp):
    return Params(k1=100.0, kp=kp, kc=100.0, phi_f=0.05, adhesion="jumpin", fa=5e-7, kca=100.0)


@pytest.mark.parametrize("kp", [100.0, 500.0])
@pytest.mark.parametrize("fraction", [0.3, 0.9])
def test_jumpin_adhesion_sticks_below_separation_speed_of_eq20(kp, fraction):
    """Jump-in: no pull-in (eps_i = 1), and the contact cannot return more than
    it got, so v_f <= v_i < v_f^a = fa / sqrt(mr kca): the pair stays bound."""
    p = jumpin(kp)
    r = impact(p, REFERENCE_RADIUS, REFERENCE_DENSITY, fraction * p.v_f_a(REFERENCE_MR),
               engine="lammps", dt=p.contact_time(REFERENCE_MR, "kp") / 1000)
    assert r.stuck and r.e == 0.0


@pytest.mark.parametrize("fraction", [1.5, 3.0, 10.0])
def test_jumpin_adhesion_rebounds_above_separation_speed_with_eq19b(fraction):
    """Elastic contact (kp == k1) with jump-in: v_f = v_i, then the pull-off
    eq. 19b: e = eps_o = sqrt(1 - (v_f^a / v)^2).  The jump of the force to -fa
    at first touch happens within a time step: an O(dt) energy error of
    fa * v * dt, relative to the pull-off energy fa^2/(2 kca) that is
    2 kca v dt / fa (~3e-3 here); the tolerance allows twice that in e."""
    p = jumpin(100.0)
    v_fa = p.v_f_a(REFERENCE_MR)
    dt = p.contact_time(REFERENCE_MR, "kp") / 1000
    r = impact(p, REFERENCE_RADIUS, REFERENCE_DENSITY, fraction * v_fa, engine="lammps", dt=dt)
    expected = math.sqrt(1.0 - fraction**-2)
    energy_error = 2.0 * p.kca * fraction * v_fa * dt / p.fa
    tol = 2.0 * energy_error / (fraction**2 * 2.0 * expected)  # d(e) from d(e^2)
    assert not r.stuck
    assert abs(r.e - expected) <= tol, (r.e, expected, tol)


def test_plastic_jumpin_pair_rebounds_well_above_separation_speed():
    """With plasticity the contact keeps e_n(chi) of eq. 27 when fa is small
    against the contact forces (fa / (k1 dmax) = 1% at v = 100 v_f^a), so
    e ~ e_n(chi) eps_o within a few fa / (k1 dmax)."""
    p = jumpin(500.0)
    v = 100.0 * p.v_f_a(REFERENCE_MR)
    r = impact(p, REFERENCE_RADIUS, REFERENCE_DENSITY, v, engine="lammps",
               dt=p.contact_time(REFERENCE_MR, "kp") / 1000)
    chi = v / p.v_p(REFERENCE_MR, REFERENCE_RADIUS)
    expected = closed_form_en(4.0, 1.0, chi) * math.sqrt(1.0 - 1e-4)
    ratio = p.fa / (p.k1 * v * math.sqrt(REFERENCE_MR / p.k1))
    assert not r.stuck
    assert abs(r.e - expected) <= 3.0 * ratio, (r.e, expected)
