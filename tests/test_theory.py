"""Tests for mesocontact.theory: the paper's closed forms (eqs. 5, 7, 17b-43, B.3),
their limiting cases and their internal consistency."""

import math

import numpy as np
import pytest

from mesocontact import theory as th
from mesocontact.params import Params

ETAS = [0.0, 0.3, 1.0, 2.0, 4.0, 30.0, 1e3]
BETAS = [0.0, 0.05, 1 / 3, 1.0, 3.0, 50.0]
CHI = np.concatenate([[0.0, 1e-12, 1e-6], np.logspace(-4, 4, 161), [0.999999, 1.0, 1.000001, 1e12]])


def eq27_literal(eta, beta, chi):
    """e_n^2 of eq. 27 exactly as printed (docs/model.md sec. 9)."""
    x = eta * chi
    return 1 / (1 + x) - beta * eta**2 * chi**2 / ((1 + x) * (1 + beta + x))


def test_restitution_eq27_simplified_form_equals_printed_form():
    """Eq. 27 is evaluated as (1 + beta - beta x)/(1 + beta + x): identical to the print."""
    for eta in ETAS:
        for beta in BETAS:
            chi = CHI[CHI < 1]
            e2 = eq27_literal(eta, beta, chi)
            np.testing.assert_allclose(th.restitution(eta, beta, chi) ** 2, np.clip(e2, 0, 1), atol=1e-13)


def test_eq22_general_form_gives_eq27_and_eq24_gives_eq28():
    """Eq. 22 with k2 = k1 (1 + eta chi) (eq. 26) is eq. 27; eq. 24 is eq. 28."""
    k1, kp, kc = 100.0, 500.0, 100.0
    eta, beta = (kp - k1) / k1, kc / k1
    chi = np.linspace(0.01, 0.99, 50)
    k2 = k1 * (1 + eta * chi)
    np.testing.assert_allclose(th.restitution_below_limit(k1, k2, kc), th.restitution(eta, beta, chi), atol=1e-14)
    chi = np.linspace(1.0, 30, 50)
    np.testing.assert_allclose(th.restitution_above_limit(k1, kp, kc, chi), th.restitution(eta, beta, chi), atol=1e-14)


@pytest.mark.parametrize("unloading", ["linear", "sqrt"])
def test_eq28_continuous_with_eq27_at_chi_1(unloading):
    """Eq. 29: A = e_n(chi = 1)^2, so eqs. 27 and 28 join continuously."""
    for eta in ETAS:
        for beta in BETAS:
            below = th.restitution(eta, beta, 1 - 1e-12, unloading)
            at = th.restitution(eta, beta, 1.0, unloading)
            A = th._en2_below(eta, beta, 1.0, unloading)
            assert at == pytest.approx(math.sqrt(max(A, 0)), abs=1e-15)
            assert abs(below - at) < 1e-5  # |de/dchi| bounded away from the window edge


@pytest.mark.parametrize("unloading", ["linear", "sqrt"])
def test_sticking_window_matches_eq31_35(unloading):
    """e_n = 0 exactly inside [chi_c1, chi_c2] (eqs. 30-35), > 0 outside."""
    for eta in [2.0, 4.0, 30.0, 1e3]:
        for beta in [0.5, 1.0, 3.0, 50.0]:
            lo, hi = th.sticking_window(eta, beta, unloading)
            if beta < th.beta_star(eta):
                assert math.isnan(lo) and math.isnan(hi)
                assert np.all(th.restitution(eta, beta, CHI, unloading) > 0)
                continue
            assert lo == th.chi_c1(eta, beta, unloading) and hi == th.chi_c2(eta, beta)
            inside = np.linspace(lo, hi, 101)[1:-1]
            assert np.all(th.restitution(eta, beta, inside, unloading) == 0.0)
            outside = CHI[(CHI < lo * (1 - 1e-9)) | (CHI > hi * (1 + 1e-9))]
            assert np.all(th.restitution(eta, beta, outside, unloading) > 0)
            # the edges are roots of e_n^2 (eqs. 30a, 34a)
            assert abs(th._en2(np.float64(eta), beta, np.float64(lo), unloading)) < 1e-13
            assert abs(th._en2(np.float64(eta), beta, np.float64(hi), unloading)) < 1e-13


def test_chi_c1_chi_c2_printed_forms_eq31_eq35():
    for eta in ETAS[1:]:
        for beta in BETAS[1:]:
            c1 = (1 + math.sqrt(1 + 4 * beta * (1 + beta))) / (2 * beta * eta)  # eq. 31
            c2 = math.sqrt(1 - 1 / (1 + eta) + beta * eta**2 / ((1 + eta) * (1 + beta + eta)))  # eq. 35
            assert th.chi_c1(eta, beta) == pytest.approx(c1, rel=1e-14)
            assert th.chi_c2(eta, beta) == pytest.approx(c2, rel=1e-14)
            assert th.chi_c1(eta, beta, "sqrt") == pytest.approx(c1**2, rel=1e-14)
    assert th.chi_c1(4.0, 0.0) == math.inf and th.chi_c1(0.0, 1.0) == math.inf


def test_beta_star_eq39_is_where_the_window_opens():
    """Eq. 39: at beta = beta*, chi_c1 = chi_c2 = 1 and e_n(1) = 0; below, e_n > 0 everywhere."""
    for eta in [1.5, 2.0, 4.0, 11.0, 1e3]:
        b = th.beta_star(eta)
        assert 1 + b + eta - b * eta**2 == pytest.approx(0, abs=1e-9 * eta**2)  # eq. 39a
        assert th.chi_c1(eta, b) == pytest.approx(1.0, rel=1e-13)
        assert th.chi_c2(eta, b) == pytest.approx(1.0, rel=1e-13)
        assert th.restitution(eta, b, 1.0) < 1e-7
        assert np.all(th.restitution(eta, 0.99 * b, CHI) > 0)
        # window edges ordered exactly when beta >= beta*
        for f in (0.5, 0.999, 1.001, 2.0, 10.0):
            assert (th.chi_c1(eta, f * b) <= th.chi_c2(eta, f * b)) == (f >= 1)
    assert th.beta_star(1.0) == math.inf and th.beta_star(0.5) == math.inf


@pytest.mark.parametrize("unloading", ["linear", "sqrt"])
def test_restitution_limits_never_nan(unloading):
    """e_n in [0, 1], no NaN: eta = 0 -> 1, beta = 0 -> 1/sqrt(1 + x), chi -> 0 and chi -> inf -> 1."""
    E, B, C = np.meshgrid(ETAS, BETAS, CHI, indexing="ij")
    e = th.restitution(E, B, C, unloading)
    assert np.all(np.isfinite(e)) and np.all((e >= 0) & (e <= 1))
    assert np.all(th.restitution(0.0, B, C, unloading) == 1.0)
    x = np.asarray(ETAS)[:, None] * (np.sqrt(CHI[CHI < 1]) if unloading == "sqrt" else CHI[CHI < 1])
    np.testing.assert_allclose(th.restitution(np.asarray(ETAS)[:, None], 0.0, CHI[CHI < 1], unloading),
                               1 / np.sqrt(1 + x), rtol=1e-14)
    assert th.restitution(4.0, 1.0, 0.0, unloading) == 1.0
    assert th.restitution(4.0, 1.0, 1e-300, unloading) == pytest.approx(1.0)
    assert th.restitution(4.0, 1.0, 1e300, unloading) == 1.0
    assert isinstance(th.restitution(4, 1, 0.3), float)
    assert th.restitution(4.0, 1.0, np.ones((2, 3))).shape == (2, 3)


def test_low_chi_approximation_sec_4_1_4():
    """e_n ~= 1 - eta chi/2 for eta chi << 1 (text after eq. 29); error is O((eta chi)^2)."""
    for unl in ("linear", "sqrt"):
        for eta, beta in [(4, 1), (50, 0.1), (0.5, 3)]:
            chi = np.logspace(-10, -4, 7)
            x = eta * (np.sqrt(chi) if unl == "sqrt" else chi)
            err = np.abs(th.restitution(eta, beta, chi, unl) - th.restitution_low_chi(eta, chi, unl))
            assert np.all(err <= x**2 + 4e-15)


def test_high_chi_power_laws_eq40_41_43():
    """Eq. 40: e_n -> (eta chi)^(-1/2) for eta chi >> 1, beta = 0; eq. 41 with small beta;
    eq. 43 (sqrt rule): e_n -> eta^(-1/2) chi^(-1/4)."""
    chi = np.logspace(-1.5, -0.1, 8)
    for eta in (1e4, 1e6):
        full = th.restitution(eta, 0.0, chi)
        np.testing.assert_allclose(full / (eta * chi) ** -0.5, 1, rtol=3 / (eta * chi.min()))
        full = th.restitution(eta, 0.0, chi, "sqrt")
        np.testing.assert_allclose(full / (eta**-0.5 * chi**-0.25), 1, rtol=3 / (eta * chi.min() ** 0.5))
        beta = 0.1 / eta  # eq. 41 needs eta chi >> beta and 1/eta > beta
        np.testing.assert_allclose(th.restitution(eta, beta, chi), th.restitution_high_chi(eta, beta, chi),
                                   rtol=10 / (eta * chi.min()))
    # the log-log slopes are the exponents -1/2 and -1/4
    c = np.array([0.1, 0.5])
    for unl in ("linear", "sqrt"):
        e = th.restitution(1e8, 0.0, c, unl)
        slope = np.diff(np.log(e)) / np.diff(np.log(c))
        assert slope[0] == pytest.approx(th.decay_exponent(unl), rel=1e-3)


def test_sticking_overlap_eq33_37_and_maximum_eq38():
    """delta_c/delta_p = chi |e_n|/sqrt(beta) (eqs. 33, 37), largest at chi = 1 (eq. 38);
    reference set: (1/3)^(1/2) (paper Fig. 10)."""
    eta, beta = 4.0, 1.0
    assert th.max_sticking_overlap(eta, beta) == pytest.approx(math.sqrt(1 / 3), rel=1e-14)
    for e_, b_ in [(4.0, 1.0), (10.0, 0.5), (3.0, 7.0)]:  # eq. 38 as printed
        lit = math.sqrt((b_ * e_**2 - e_ - b_ - 1) / (b_ * (1 + e_) * (1 + e_ + b_)))
        assert th.max_sticking_overlap(e_, b_) == pytest.approx(lit, rel=1e-14)
    chi = np.sort(np.append(np.linspace(0.5, th.chi_c2(eta, beta), 2001)[1:-1], 1.0))
    dc = th.sticking_overlap(eta, beta, chi)
    assert np.all(np.isfinite(dc)) and np.all(dc > 0)
    assert dc.max() == pytest.approx(th.max_sticking_overlap(eta, beta), rel=1e-14)
    assert chi[np.argmax(dc)] == 1.0
    assert th.sticking_overlap(eta, beta, 1.0) == pytest.approx(th.max_sticking_overlap(eta, beta), rel=1e-14)
    # eq. 33 written with eq. 27: chi sqrt(eta^2 chi^2/((1+eta chi)(1+beta+eta chi)) - 1/(beta(1+eta chi)))
    c = 0.7
    lit = c * math.sqrt(eta**2 * c**2 / ((1 + eta * c) * (1 + beta + eta * c)) - 1 / (beta * (1 + eta * c)))
    assert th.sticking_overlap(eta, beta, c) == pytest.approx(lit, rel=1e-13)
    # eq. 37, chi > 1
    c = 1.1
    lit = math.sqrt(eta**2 / ((1 + eta) * (1 + beta + eta)) + eta / (beta * (1 + eta)) - c**2 / beta)
    assert th.sticking_overlap(eta, beta, c) == pytest.approx(lit, rel=1e-13)
    assert math.isnan(th.sticking_overlap(eta, beta, 0.3)) and math.isnan(th.sticking_overlap(eta, beta, 2.0))
    assert math.isnan(th.max_sticking_overlap(4.0, 0.2)) and th.max_sticking_overlap(4.0, 1 / 3) == pytest.approx(0, abs=1e-7)


def test_sticking_overlap_on_k2_branch_when_beta_above_1():
    """Our extension of eqs. 33/37: for x (beta - 1) > 1 + beta the pair stops on k2 at
    2 delta_0 - dmax, before the tensile line; elsewhere both forms agree."""
    eta, beta = 10.0, 2.0
    chi = np.array([0.25, 0.29, 0.31, 0.5, 0.9])  # x(beta-1) > 1+beta  <=>  chi > 0.3
    exact = th.sticking_overlap(eta, beta, chi)
    paper = th.sticking_overlap(eta, beta, chi, formula="paper")
    x = eta * chi
    on_k2 = x * (beta - 1) > 1 + beta
    np.testing.assert_allclose(exact[~on_k2], paper[~on_k2], rtol=1e-13)
    np.testing.assert_allclose(exact[on_k2], ((2 * x / (1 + x) - 1) * chi)[on_k2], rtol=1e-13)
    assert np.all(exact[on_k2] > paper[on_k2])


def test_max_overlap_eq21a_23b():
    eta = 4.0
    assert th.max_overlap(eta, 0.7) == 0.7
    # eq. 23b: chi^2 - 1 = (1+eta)(d - delta_p0)^2 - (1+eta)(1 - delta_p0)^2 (units k1 delta_p^2/2)
    for chi in (1.0, 1.5, 10.0):
        d = th.max_overlap(eta, chi)
        dp0 = eta / (1 + eta)
        assert (1 + eta) * ((d - dp0) ** 2 - (1 - dp0) ** 2) == pytest.approx(chi**2 - 1, rel=1e-13, abs=1e-15)


def test_tuned_kp_B3_keeps_restitution_below_old_limit():
    """Appendix B: with kp' of eq. B.3, e_n(chi) is unchanged for v_i < v_p(old),
    i.e. e_n(eta, beta, chi) = e_n(eta', beta, chi v_p/v_p')."""
    k1, kp, kc, phi = 100.0, 500.0, 100.0, 0.05
    chi = np.concatenate([np.linspace(0.001, 0.999, 300), [0.5, 0.3]])
    for unl in ("linear", "sqrt"):
        for phi_new in (0.1, 0.5, 1.0):
            p = Params(k1=k1, kp=kp, kc=kc, phi_f=phi, unloading=unl)
            q = p.tuned(phi_new)
            assert q.kp == pytest.approx(th.tuned_kp(k1, kp, phi, phi_new, unl), rel=1e-15)
            a12, mr = 1.1e-3, 5.575e-6
            chi_new = chi * p.v_p(mr, a12) / q.v_p(mr, a12)
            assert np.all(chi_new < 1)
            np.testing.assert_allclose(th.restitution(q.eta, q.beta, chi_new, unl),
                                       th.restitution(p.eta, p.beta, chi, unl), atol=1e-13)
            # beyond the old limit the tuned model stays plastic: e_n keeps falling
            assert th.restitution(q.eta, 0.0, 2.0 * p.v_p(mr, a12) / q.v_p(mr, a12), unl) < \
                th.restitution(p.eta, 0.0, 2.0, unl)
    # eq. B.3 printed form
    A = (kp - k1) ** 2 / kp
    B = 0.5 / phi
    assert th.tuned_kp(k1, kp, phi, 0.5) == pytest.approx((2 * k1 + A * B + math.sqrt((A * B) ** 2 + 4 * k1 * A * B)) / 2)
    assert th.tuned_kp(k1, k1, phi, 0.5) == k1


def test_pull_in_pull_off_eqs17b_19b_20():
    """Eq. 17b: eps_i = sqrt(1 + fa^2/(kca mr v^2)); eq. 19b: eps_o = sqrt(1 - fa^2/(kca mr v_f^2));
    eq. 20: no separation for v_f <= v_f^a = fa/sqrt(mr kca)."""
    fa, kca, mr = 5e-7, 100.0, 5.575e-6
    vfa = th.separation_threshold(fa, kca, mr)
    assert vfa == pytest.approx(2.1e-5, rel=1e-2)
    v = np.array([1e-6, 1e-5, 1e-4, 1e-2])
    np.testing.assert_allclose(th.pull_in(fa, kca, mr, v) ** 2 - 1, (vfa / v) ** 2, rtol=1e-9)
    assert np.all(th.pull_in(fa, kca, mr, v, "jumpin") == 1.0)
    # a conservative round trip through the adhesion range gives back v_inf
    vi = th.pull_in(fa, kca, mr, v) * v
    np.testing.assert_allclose(th.pull_off(fa, kca, mr, vi) * vi, v, rtol=1e-10)
    assert th.pull_off(fa, kca, mr, 0.999 * vfa) == 0.0
    assert th.pull_off(fa, kca, mr, (1 - 1e-12) * vfa) == 0.0
    assert th.pull_off(fa, kca, mr, vfa) < 1e-7  # the edge itself, up to round-off
    assert th.pull_off(fa, kca, mr, 0.0) == 0.0
    assert 0 < th.pull_off(fa, kca, mr, 1.001 * vfa) < 0.05


def test_restitution_total_eq16b_jumpin_sticks_below_v_f_a():
    """Eq. 16b with eq. 20: jump-in pairs stick below v_f^a/e_n (paper Fig. 5)."""
    p = Params.reference(adhesion="jumpin", fa=5e-7)
    a12, mr = 1.1e-3, 5.575e-6
    v = np.logspace(-6, 0, 61)
    e = th.restitution_total(p, a12, mr, v)
    vfa = p.v_f_a(mr)
    assert np.all(e[v < vfa] == 0) and np.all(e[(v > 1.01 * vfa) & (v < 0.1)] > 0)
    chi = v / p.v_p(mr, a12)
    assert np.all(e[(chi > 0.5) & (chi < 1.15)] == 0)  # high-velocity sticking window
    with pytest.raises(ValueError, match="damping"):
        th.restitution_total(Params.reference(damping=1e-3), a12, mr, 0.1)


def test_lsd_eq5_and_walton_braun_eq7():
    k, g, mr = 100.0, 5e-3, 5.575e-6
    eta0 = g / (2 * mr)
    tc = Params(k1=k, kp=k, kc=0, phi_f=0.1, damping=g).contact_time(mr)
    assert th.restitution_lsd(k, g, mr) == pytest.approx(math.exp(-eta0 * tc), rel=1e-14)
    assert th.restitution_lsd(k, 0.0, mr) == 1.0 and th.restitution_lsd(k, 1.0, mr) == 0.0
    # kc = 0 with k2 = kp: eq. 27 at beta = 0 is eq. 7 with k2 = k1 (1 + eta chi)
    assert th.restitution(4.0, 0.0, 0.5) == pytest.approx(th.restitution_walton_braun(100, 300), rel=1e-15)


def test_bad_arguments():
    with pytest.raises(ValueError, match="unloading"):
        th.restitution(4, 1, 0.5, "cubic")
    with pytest.raises(ValueError, match="chi"):
        th.restitution(4, 1, -0.1)
    with pytest.raises(ValueError, match="eta"):
        th.chi_c1(-1, 1)
    with pytest.raises(ValueError, match="mode"):
        th.pull_in(1, 1, 1, 1, mode="glue")
    with pytest.raises(ValueError, match="formula"):
        th.sticking_overlap(4, 1, 0.7, formula="other")
