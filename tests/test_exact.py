"""Tests for mesocontact.engines.exact: the event-driven exact pair-collision solver against
the paper's closed forms (eqs. 4, 5, 17b, 19b, 20, 27-38) and conservation laws."""

import math

import numpy as np
import pytest

from mesocontact import theory as th
from mesocontact.engines.exact import collide, collide_spheres, dmax_from_tensile, pair_geometry
from mesocontact.params import REFERENCE_DENSITY, REFERENCE_RADIUS, Params

A12, MR = REFERENCE_RADIUS, 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY / 2.0

ETAS = [0.5, 4.0, 50.0]
BETAS = [0.0, 0.2, 1.0, 5.0]
CHIS = [1e-3, 0.1, 0.31, 0.7, 0.95, 1.05, 1.5, 20.0]  # none on a window edge


def _grid():
    for unl in ("linear", "sqrt"):
        for eta in ETAS:
            for beta in BETAS:
                for chi in CHIS:
                    yield unl, eta, beta, chi


def test_exact_matches_eq27_28_on_grid():
    """Exact e_n = eqs. 27-29 (and eq. 42 in eq. 22 for sqrt) within 1e-10, gamma = 0, fa = 0,
    both unloading rules, chi on both sides of 1, inside and outside the sticking window;
    stuck exactly where the theory gives e_n = 0; delta_c = eqs. 33/37 (k2-stop extension);
    dmax = eqs. 21a/23b."""
    worst = 0.0
    n_stuck = n_free = 0
    for unl, eta, beta, chi in _grid():
        p = Params(k1=100.0, kp=100.0 * (1 + eta), kc=100.0 * beta, phi_f=0.05, unloading=unl)
        vp = p.v_p(MR, A12)
        c = collide(p, A12, MR, chi * vp)
        e_th = th.restitution(eta, beta, chi, unl)
        worst = max(worst, abs(c.e_n - e_th))
        assert c.stuck == (e_th == 0.0), (unl, eta, beta, chi)
        assert c.e == (0.0 if c.stuck else c.e_n)
        assert c.eps_i == 1.0
        assert c.dmax / p.delta_p(A12) == pytest.approx(th.max_overlap(eta, chi), rel=1e-12)
        if c.stuck:
            n_stuck += 1
            assert c.delta_c / p.delta_p(A12) == pytest.approx(th.sticking_overlap(eta, beta, chi, unl), rel=1e-9)
        else:
            n_free += 1
            assert c.delta_c is None
    assert worst <= 1e-10, worst
    assert n_stuck >= 10 and n_free >= 100


def test_exact_reference_sticking_window_and_fig10_overlap():
    """Reference set (eta = 4, beta = 1): sticking for 0.5 <= chi <= 1.1547 (eqs. 31, 35),
    delta_c(chi = 1)/delta_p = (1/3)^(1/2) (eq. 38, Fig. 10)."""
    p = Params.reference()
    vp = p.v_p(MR, A12)
    for chi, stuck in [(0.49, False), (0.51, True), (1.0, True), (1.15, True), (1.16, False)]:
        assert collide(p, A12, MR, chi * vp).stuck is stuck
    c = collide(p, A12, MR, vp * (1 - 1e-12))
    assert c.delta_c / p.delta_p(A12) == pytest.approx(math.sqrt(1 / 3), rel=1e-9)
    kinds = [k for _, k, _, _ in c.events]
    assert kinds == ["start", "contact", "max", "bound", "tensile", "tensile_turn"]
    c = collide(p, A12, MR, vp * (1 - 1e-12), record=True)  # recorded up to the final closed form
    assert [k for _, k, _, _ in c.events][-1] == "stuck" and c.t_end == math.inf


def test_elastic_kp_equals_k1_gives_e_1():
    """kp == k1 without damping: no dissipation, e = e_n = 1 (eq. 18b, W_diss = 0)."""
    for kc in (0.0, 100.0):
        p = Params(k1=100, kp=100, kc=kc, phi_f=0.05)
        for v in (1e-6, 0.1, 1e3):
            c = collide(p, A12, MR, v)
            assert c.e == pytest.approx(1.0, abs=1e-14) and not c.stuck
            assert c.t_contact == pytest.approx(p.contact_time(MR), rel=1e-13)
    # with reversible adhesion the round trip is conservative too (eqs. 17b, 19b)
    p = Params(k1=100, kp=100, kc=100, phi_f=0.05, adhesion="reversible", fa=5e-7)
    assert collide(p, A12, MR, 1e-3).e == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("gamma", [1e-4, 5e-3, 2e-2, 4.5e-2])
def test_linear_spring_dashpot_matches_eq5(gamma):
    """kp == k1 with damping: e_n = exp(-eta0 t_c) (eq. 5), t_c of eq. 4."""
    p = Params(k1=100, kp=100, kc=0, phi_f=0.05, damping=gamma)
    c = collide(p, A12, MR, 0.05)
    assert c.e_n == pytest.approx(th.restitution_lsd(100, gamma, MR), rel=1e-10, abs=1e-15)
    assert c.t_contact == pytest.approx(p.contact_time(MR), rel=1e-12)


def test_overcritical_damping_sticks():
    """gamma > 2 sqrt(k mr): t_c = inf (eq. 4), the overlap never returns to 0."""
    gc = 2 * math.sqrt(100 * MR)
    for kp in (100.0, 500.0):
        c = collide(Params(k1=100, kp=kp, kc=0, phi_f=0.05, damping=1.5 * gc), A12, MR, 0.1)
        assert c.stuck and c.e == 0.0 and c.t_contact == math.inf


def test_damping_lowers_restitution_and_makes_beta_star_stick():
    """Sec. 4.3, Fig. 12 (c, d): at beta = beta*, chi = 1 damping turns the marginal
    collision into sticking; elsewhere damping only lowers e_n."""
    g = 5e-3
    for kc in (10.0, 100.0 / 3.0, 100.0):
        p0 = Params.reference(kc=kc)
        p1 = Params.reference(kc=kc, damping=g)
        v = p0.v_p(MR, A12)
        c0, c1 = collide(p0, A12, MR, 0.999 * v), collide(p1, A12, MR, v)
        if kc == 10.0:
            assert 0 < c1.e_n < c0.e_n
        else:
            assert c1.stuck
    assert collide(Params.reference(damping=g), A12, MR, 0.3 * v).e_n < th.restitution(4, 1, 0.3)


def test_energy_conserved_for_elastic_adhesive_contact():
    """docs/model.md sec. 7: with gamma = 0 and kp == k1, E = ke + U is conserved
    (here exactly, up to round-off) through approach, contact and pull-off."""
    p = Params(k1=100, kp=100, kc=100, phi_f=0.05, adhesion="reversible", fa=1e-5)
    c = collide(p, A12, MR, 2e-3, record=True)
    t_sep = [t for t, k, _, _ in c.events if k == "escape"][0]
    t = np.linspace(0, 1.2 * t_sep, 5001)
    K, U = c.energy(t)
    E0 = 0.5 * MR * 2e-3**2
    assert np.max(np.abs(K + U - E0)) <= 1e-12 * E0
    assert c.e == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("chi,unl", [(0.3, "linear"), (0.8, "linear"), (1.5, "linear"), (0.8, "sqrt"), (3.0, "sqrt")])
def test_energy_never_rises_and_work_energy_theorem(chi, unl):
    """The recoverable energy of docs/model.md sec. 7 never increases with dissipation,
    is constant on k2 pieces, and ke(t) - ke(0) = -int f d(delta) along sample()."""
    p = Params.reference(unloading=unl)
    c = collide(p, A12, MR, chi * p.v_p(MR, A12), record=True)
    t_last = c.t_last
    assert t_last == max(t for t, _, _, _ in c.events if math.isfinite(t))
    t = np.linspace(0, 1.3 * t_last, 100001)
    x, v, f = c.sample(t)
    K, U = c.energy(t)
    E = K + U
    E0 = E[0]
    assert np.max(np.diff(E)) <= 1e-13 * E0
    W = np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x))
    assert (K[-1] - K[0] + W) == pytest.approx(0.0, abs=1e-8 * E0)
    # on the last (k2 or free) piece E is constant
    sel = t > t_last
    assert np.ptp(E[sel]) <= 1e-13 * E0


def test_reversible_adhesion_pull_in_pull_off_eqs17b_19b():
    """Reversible adhesion: eps_i = eq. 17b, eps_o = eq. 19b at the exact v_f,
    e = eps_o e_n eps_i (eq. 16b)."""
    p = Params.reference(adhesion="reversible", fa=5e-7)
    for v in (1e-5, 3e-5, 1e-3, 0.1):
        c = collide(p, A12, MR, v)
        assert not c.stuck
        assert c.eps_i == pytest.approx(th.pull_in(p.fa, p.kca, MR, v), rel=1e-12)
        assert c.eps_o == pytest.approx(th.pull_off(p.fa, p.kca, MR, c.v_f), rel=1e-9)
        assert c.e == pytest.approx(c.eps_o * c.e_n * c.eps_i, rel=1e-14)
        assert c.v_f > p.v_f_a(MR)
    # fa -> 0 recovers eq. 27
    q = Params.reference(adhesion="reversible", fa=1e-12)
    c = collide(q, A12, MR, 0.3 * q.v_p(MR, A12))
    assert c.e == pytest.approx(th.restitution(4, 1, 0.3), abs=1e-9)


def test_jumpin_sticks_below_v_f_a_eq20():
    """Jump-in: eps_i = 1 (sec. 3.1) and no separation below v_f^a (eq. 20)."""
    pel = Params(k1=100, kp=100, kc=100, phi_f=0.05, adhesion="jumpin", fa=5e-7)
    vfa = pel.v_f_a(MR)
    assert vfa == pytest.approx(2.1e-5, rel=1e-2)
    lo, hi = collide(pel, A12, MR, 0.999 * vfa), collide(pel, A12, MR, 1.001 * vfa)
    assert lo.stuck and lo.e == 0.0 and lo.eps_i == 1.0
    assert not hi.stuck and hi.e_n == pytest.approx(1.0, abs=1e-12)
    assert hi.e == pytest.approx(th.pull_off(pel.fa, pel.kca, MR, 1.001 * vfa), rel=1e-6)
    p = Params.reference(adhesion="jumpin", fa=5e-7)
    for v in (0.1 * vfa, 0.9 * vfa):
        c = collide(p, A12, MR, v)
        assert c.stuck and c.e == 0.0
        assert "bound" in [k for _, k, _, _ in c.events]
    assert collide(p, A12, MR, 1.5 * vfa).e > 0


def test_strong_adhesion_endless_cycle_is_decided_bound():
    """A bound pair that cycles tensile -> reload -> kp limit without end is decided
    by the energy bound (E < U(0) + escape energy) instead of looping forever."""
    p = Params(k1=1.0, kp=2.0357, kc=0.1178, phi_f=0.04156, adhesion="jumpin", fa=0.4511, kca=0.10035)
    c = collide(p, 1.0, 1.0, 1.6e-4)
    assert c.stuck and c.e == 0.0 and len(c.events) < 20
    c = collide(p, 1.0, 1.0, 1.6e-4, record=True, t_max=60.0)  # followed on up to t_max
    assert c.t_end >= 60.0 and len(c.events) > 20
    x, v, f = c.sample(np.linspace(0, 60.0, 101))
    assert np.all(x[1:] > 0)  # bound in contact


def test_record_sample_matches_events_and_force_law():
    """sample() is the exact piecewise solution: it passes through every event and its
    force is the law of docs/model.md sec. 4 on each branch."""
    p = Params.reference()
    vp = p.v_p(MR, A12)
    c = collide(p, A12, MR, 1.3 * vp, record=True)
    for t, kind, d, dd in c.events:
        if math.isfinite(t):
            x, v, f = c.sample(t)
            assert x == pytest.approx(d, abs=1e-12 * p.delta_p(A12))
            assert v == pytest.approx(dd, abs=1e-9 * vp)
    ev = {k: (t, d) for t, k, d, _ in c.events}
    t_lim, d_lim = ev["plastic_limit"]
    assert d_lim == p.delta_p(A12)
    x, v, f = c.sample(np.array([0.5 * t_lim, t_lim]))
    np.testing.assert_allclose(f, 100.0 * x, rtol=1e-12)  # k1 loading, eq. 6
    t_max_, dmax = ev["max"]
    x, v, f = c.sample(t_max_)
    assert f == pytest.approx(500.0 * (dmax - p.delta_p0(A12)), rel=1e-12)  # limit branch
    with pytest.raises(ValueError, match="record=True"):
        collide(p, A12, MR, vp).sample(0.0)


def test_unequal_spheres_and_frozen_partner():
    """Only a12 and mr matter: collide_spheres == collide(a12, mr) == theory with them."""
    p = Params.reference()
    a12, mr = pair_geometry(1e-3, 2e-3, density1=2000.0, density2=3000.0)
    m1, m2 = 4 / 3 * math.pi * 1e-9 * 2000, 4 / 3 * math.pi * 8e-9 * 3000
    assert a12 == pytest.approx(4e-3 / 3) and mr == pytest.approx(m1 * m2 / (m1 + m2))
    v = 0.25 * p.v_p(mr, a12)
    c = collide_spheres(p, v, 1e-3, 2e-3, density1=2000.0, density2=3000.0)
    assert c.e_n == collide(p, a12, mr, v).e_n
    assert c.e_n == pytest.approx(th.restitution(4, 1, 0.25), abs=1e-12)
    a12f, mrf = pair_geometry(1e-3, 2e-3, density1=2000.0, frozen=True)
    assert a12f == a12 and mrf == pytest.approx(m1)
    assert pair_geometry(1e-3, math.inf, mass1=1.0) == (2e-3, 1.0)  # flat wall


def test_dmax_from_tensile_inverts_eq9():
    """docs/model.md sec. 4 step 4: delta_min(dmax(delta)) = delta (eq. 9), both rules."""
    for unl in ("linear", "sqrt"):
        for kc in (0.0, 100.0, 1e4):
            p = Params.reference(kc=kc, unloading=unl)
            dp = p.delta_p(1.0)
            delta = np.logspace(-12, 0, 25) * dp * 0.999 * (p.kp - p.k1) / (p.kp + kc)
            d = dmax_from_tensile(p, delta, dp)
            s = d / dp if unl == "linear" else np.sqrt(d / dp)
            k2 = p.k1 + (p.kp - p.k1) * s
            np.testing.assert_allclose((p.kp - p.k1) * s / (k2 + kc) * d, delta, rtol=1e-13)
            assert np.all(d < dp)


def test_guards_and_bad_input():
    p = Params.reference()
    with pytest.raises(ValueError, match="v_inf"):
        collide(p, A12, MR, 0.0)
    with pytest.raises(ValueError, match="mr"):
        collide(p, A12, float("nan"), 0.1)
    with pytest.raises(ValueError, match="a12"):
        collide(p, -1.0, MR, 0.1)
    with pytest.raises(ValueError, match="params"):
        collide({"k1": 1}, A12, MR, 0.1)
    with pytest.raises(RuntimeError, match="max_events"):
        collide(p, A12, MR, 0.1, max_events=2)
    with pytest.raises(RuntimeError, match="t_max"):
        collide(p, A12, MR, 0.1, t_max=1e-9)


def test_sample_uses_noncontact_law_at_delta_zero():
    """Contact means delta > 0 (docs/model.md secs. 4-6): at delta = 0 there is no damping and,
    for jump-in, no force before the first touch (sec. 5), -fa after it."""
    p = Params(k1=100, kp=100, kc=100, phi_f=0.05, damping=1e-3, adhesion="jumpin", fa=5e-7)
    c = collide(p, A12, MR, 1e-3, record=True)
    assert c.sample(0.0)[2] == 0.0
    t_sep = [t for t, k, _, _ in c.events if k == "separation"][0]
    assert c.sample(t_sep)[2] == pytest.approx(-p.fa, rel=1e-12)
    assert c.sample(0.5 * t_sep)[2] > 0
    assert c.energy(0.0)[1] == 0.0
