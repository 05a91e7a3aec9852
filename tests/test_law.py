"""Unit tests of the Python contact law (mesocontact.law) against docs/model.md secs. 4-7.

Every expected value is computed here from the paper's equations (eqs. 6, 9-12,
23, 42 of Singh, Magnanimo & Luding 2014, restated in docs/model.md),
not from the code under test. Tolerances are a small multiple of the double
precision round-off (eps = 2.2e-16) of the quantities compared, unless stated.
"""

from decimal import Decimal, getcontext

import numpy as np
import pytest

from mesocontact import law
from mesocontact.params import Params

EPS = np.finfo(float).eps
A12 = 1.1e-3                      # reference reduced radius (docs/model.md sec. 9), m
REF = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)   # eta = 4, beta = 1


def dp(p, a12=A12):
    """delta_p = kp / (kp - k1) * phi_f * a12 (eq. 11)."""
    return p.kp / (p.kp - p.k1) * p.phi_f * a12


def k2_of(p, dmax, a12=A12):
    """k2(dmax): eq. 10 (linear) or eq. 42 (sqrt), saturating at kp beyond delta_p."""
    x = np.minimum(dmax / dp(p, a12), 1.0)
    s = np.sqrt(x) if p.unloading == "sqrt" else x
    return p.k1 + (p.kp - p.k1) * s


def run(p, delta, dmax, *, vn=0.0, touched=None, a12=A12, update=True):
    """The law on arrays, with every floating-point exception an error."""
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        return law.contact_force(law.coeffs(p), np.asarray(delta, float), vn,
                                 np.asarray(dmax, float), touched, a12, update)


RULES = ["linear", "sqrt"]


# ----------------------------------------------------------------- loading
@pytest.mark.parametrize("rule", RULES)
def test_first_loading_is_k1_delta_below_delta_p_eq6(rule):
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule)
    d = np.linspace(0.01, 0.999, 50) * dp(p)
    r = run(p, d, np.zeros_like(d))
    assert np.array_equal(r.force, p.k1 * d)          # eq. 6 upper line, exactly
    assert np.all(r.branch == law.LOADING)
    assert np.array_equal(r.dmax, d)                  # step 1: dmax = delta
    # loading beyond an older, smaller dmax is still on k1 (virgin curve)
    r2 = run(p, d, 0.5 * d)
    assert np.array_equal(r2.force, p.k1 * d) and np.all(r2.branch == law.LOADING)


@pytest.mark.parametrize("rule", RULES)
def test_loading_beyond_delta_p_follows_limit_branch_eq23(rule):
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule)
    d = np.linspace(1.0, 20.0, 40) * dp(p)
    r = run(p, d, np.zeros_like(d))
    dp0 = p.phi_f * A12                               # eq. 12
    np.testing.assert_allclose(r.force, p.kp * (d - dp0), rtol=4 * EPS)
    assert np.all(r.branch == law.LOADING)
    # continuity of eq. 6 and eq. 23 at delta_p: k1 delta_p = kp (delta_p - delta_p0)
    np.testing.assert_allclose(p.kp * (dp(p) - dp0), p.k1 * dp(p), rtol=4 * EPS)


# --------------------------------------------------------------- unloading
@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("ratio", [0.1, 0.5, 0.9, 1.0, 3.0])
def test_unloading_follows_k2_eq10_eq42(rule, ratio):
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule)
    dmax = ratio * dp(p)
    k2 = k2_of(p, dmax)
    d0 = (1.0 - p.k1 / k2) * min(dmax, dp(p))        # delta0 (docs/model.md sec. 4 step 2)
    dmin = (k2 - p.k1) / (k2 + p.kc) * min(dmax, dp(p)) if ratio < 1 else None
    lo = d0 * 0.5 if dmin is None else dmin
    lo = max(lo, (k2 * d0) / (k2 + p.kc))            # stay above the tensile point
    d = np.linspace(lo * 1.001, dmax * 0.999, 60)
    r = run(p, d, np.full_like(d, dmax))
    expect = k2 * (d - d0)
    np.testing.assert_allclose(r.force, expect, rtol=0,
                               atol=8 * EPS * k2 * dmax)
    assert np.all(r.branch == law.UNLOADING)
    assert np.all(r.dmax == dmax)                     # history untouched on k2
    np.testing.assert_allclose(r.k2, k2, rtol=4 * EPS)
    # the k2 line passes through (dmax, k1 dmax) below delta_p, eq. 8
    if ratio < 1:
        np.testing.assert_allclose(k2 * (dmax - d0), p.k1 * dmax, rtol=16 * EPS)
    else:   # beyond delta_p: unloading on kp to delta_p0 (eq. 23)
        assert k2 == p.kp and d0 == pytest.approx(p.phi_f * A12, rel=4 * EPS)


# --------------------------------------------------------- tensile branch
getcontext().prec = 60


def exact_s(y, c, rule):
    """High-precision s with delta_min(dmax) = delta, in units of delta_p (Decimal).

    linear: s = dmax/delta_p solves s^2 - y s - c y = 0;
    sqrt:   s = sqrt(dmax/delta_p) solves s^3 - y s - c y = 0 (Newton from above,
            where the cubic is convex and increasing: monotone convergence).
    c = (1 + beta) / eta = (k1 + kc) / (kp - k1), exact from the float inputs.
    """
    y = Decimal(float(y))
    if rule == "linear":
        return (y + (y * y + 4 * c * y).sqrt()) / 2
    s = y.sqrt() + (c * y) ** (Decimal(1) / 3) * Decimal("1.0001")
    for _ in range(200):
        step = (s ** 3 - y * s - c * y) / (3 * s * s - y)
        s -= step
        if abs(step) <= s * Decimal("1e-40"):
            break
    return s


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("eta", [1e-3, 0.5, 4.0, 1e4])
@pytest.mark.parametrize("beta", [0.0, 1.0, 100.0])
def test_tensile_dmax_solves_eq9_to_roundoff(rule, eta, beta):
    k1 = 100.0
    kp, kc = k1 * (1 + eta), k1 * beta
    delta_p = 6.875e-5
    ymax = eta / (1 + eta + beta)           # delta_min(delta_p) / delta_p
    y = np.concatenate([np.logspace(-16, np.log10(0.999 * ymax), 40), [0.999 * ymax]])
    delta = y * delta_p
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        dmax, s = law.tensile_dmax(delta, k1, kp, kc, delta_p, rule)
    c = (Decimal(k1) + Decimal(kc)) / (Decimal(kp) - Decimal(k1))
    ex = np.array([float(exact_s(yy, c, rule)) for yy in (delta / delta_p)])
    np.testing.assert_allclose(s, ex, rtol=8 * EPS)
    # eq. 9 from the returned dmax: delta_min(dmax) = delta, with k2 - k1 written
    # as (kp - k1) s (eq. 10/42) so that the check itself does not cancel
    x = dmax / delta_p
    ks = (kp - k1) * (np.sqrt(x) if rule == "sqrt" else x)
    np.testing.assert_allclose(ks / (k1 + kc + ks) * dmax, delta, rtol=32 * EPS)
    assert np.all(dmax < delta_p) and np.all(dmax > delta)


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("kc", [0.0, 20.0, 100.0, 1e4])
def test_tensile_reset_puts_new_k2_line_through_minus_kc_delta(rule, kc):
    p = Params(k1=100.0, kp=500.0, kc=kc, phi_f=0.05, unloading=rule)
    dmax0 = 0.8 * dp(p)
    k2 = k2_of(p, dmax0)
    d0 = (1 - p.k1 / k2) * dmax0
    dmin = k2 * d0 / (k2 + kc)              # where k2 (delta - d0) = -kc delta
    d = np.linspace(0.02, 0.98, 30) * dmin
    r = run(p, d, np.full_like(d, dmax0))
    assert np.all(r.branch == law.TENSILE)
    np.testing.assert_allclose(r.force, -kc * d, rtol=0, atol=0)
    x = r.dmax / dp(p)
    ks = (p.kp - p.k1) * (np.sqrt(x) if rule == "sqrt" else x)     # k2 - k1
    k2n = p.k1 + ks
    d0n = ks / k2n * r.dmax
    # eq. 9: delta_min(dmax_new) = delta, and the reloading line hits (delta, -kc delta)
    np.testing.assert_allclose(ks / (k2n + kc) * r.dmax, d, rtol=32 * EPS)
    assert np.all(np.abs(k2n * (d - d0n) + kc * d) <= 64 * EPS * k2n * r.dmax)
    assert np.all(r.dmax < dmax0)
    # reloading from the tensile branch on the new line is continuous
    rr = run(p, d * (1 + 1e-9), r.dmax)
    np.testing.assert_allclose(rr.force, -kc * d + k2n * d * 1e-9, rtol=1e-6,
                               atol=64 * EPS * float(np.max(k2n * d)))


# ------------------------------------------------------------- continuity
def trace(p, path, a12=A12):
    """Drive the law along an overlap path with history updates; forces and branches."""
    dmax, touched = np.zeros(1), np.zeros(1, np.int8)
    out_f, out_b = [], []
    for d in path:
        r = run(p, [d], dmax, touched=touched, a12=a12)
        dmax = r.dmax
        touched = r.touched if r.touched is not None else touched
        out_f.append(r.force[0])
        out_b.append(r.branch[0])
    return np.array(out_f), np.array(out_b)


@pytest.mark.parametrize("rule", RULES)
def test_force_continuous_across_branch_switches(rule):
    """Along load -> limit -> unload -> tensile -> reload -> out of range paths,
    |f(d + h) - f(d)| <= K h with K the stiffest branch: no jumps anywhere."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule,
               adhesion="reversible", fa=5e-7, kca=100.0)
    D, da = dp(p), p.delta_a
    legs = [np.linspace(0, 1.3 * D, 1500),           # loading through delta_p
            np.linspace(1.3 * D, 0.2 * D, 1500),     # unloading on kp, then tensile
            np.linspace(0.2 * D, 0.6 * D, 1500),     # reloading on the reset k2
            np.linspace(0.6 * D, 0.35 * D, 1500),    # unloading into tensile again
            np.linspace(0.35 * D, 1.5 * da, 1500)]   # through contact, out of range
    path = np.concatenate(legs)
    f, b = trace(p, path)
    K = max(p.kp, p.kc, p.kca)
    jumps = np.abs(np.diff(f)) - K * np.abs(np.diff(path))
    assert np.all(jumps <= 1e-12 * np.max(np.abs(f)))
    assert set(b) == {0, 1, 2, 3, 4}                  # every branch was visited


def test_reversible_adhesion_continuous_at_zero_and_delta_a():
    """Paper sec. 2.3 / docs/model.md sec. 5: -fa for delta > 0, -fa - kca delta to delta_a,
    then 0."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="reversible",
               fa=5e-7, kca=50.0)
    da = -p.fa / p.kca
    h = 1e-12 * abs(da)
    d = np.array([h, -h, da + h, da - h, 0.5 * da])
    r = run(p, d, np.zeros(5))
    np.testing.assert_allclose(r.force[:2], -p.fa, rtol=1e-11)
    np.testing.assert_allclose(r.force[2:4], 0.0, atol=1e-11 * p.fa)
    np.testing.assert_allclose(r.force[4], -p.fa - p.kca * 0.5 * da, rtol=8 * EPS)
    assert list(r.branch) == [law.LOADING, law.ADHESION, law.ADHESION, law.NONE,
                              law.ADHESION]
    assert np.all(r.dmax[1:] == 0.0)                 # no contact history beyond contact


def test_jumpin_feels_nothing_before_contact_then_reversible_until_delta_a():
    """Sec. 2.3.2: no force for delta <= 0 until touched; -fa jump at contact;
    then reversible adhesion; touched resets at delta <= delta_a."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="jumpin",
               fa=5e-7, kca=100.0)
    da = p.delta_a
    d = np.array([0.5 * da, 0.5 * da, 1e-7, 0.5 * da, 0.5 * da, 1.01 * da, 0.5 * da])
    t = np.array([0, 0, 0, 1, 1, 1, 0], np.int8)    # touched before each call
    r = run(p, d, np.zeros(7), touched=t)
    expect = [0.0, 0.0, p.k1 * 1e-7 - p.fa, -p.fa - p.kca * 0.5 * da,
              -p.fa - p.kca * 0.5 * da, 0.0, 0.0]
    np.testing.assert_allclose(r.force, expect, rtol=8 * EPS, atol=0)
    assert list(r.touched) == [0, 0, 1, 1, 1, 0, 0]
    assert list(r.branch) == [0, 0, 1, 4, 4, 0, 0]
    # a full approach: untouched -> contact -> back out -> beyond delta_a -> back in
    path = [0.5 * da, 1e-7, 0.5 * da, 1.01 * da, 0.5 * da]
    f, b = trace(p, path)
    np.testing.assert_allclose(f, [0, p.k1 * 1e-7 - p.fa, -p.fa - p.kca * 0.5 * da, 0, 0],
                               rtol=8 * EPS)


def test_update_false_writes_nothing_but_gives_the_same_force():
    """docs/model.md sec. 3: setup / single() never write history."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="jumpin",
               fa=5e-7, kca=100.0, damping=1e-3)
    D = dp(p)
    d = np.array([0.3 * D, 0.05 * D, 0.7 * D, -1e-12, 2 * p.delta_a])
    dm = np.array([0.1 * D, 0.9 * D, 0.7 * D, 0.2 * D, 0.0])
    t = np.array([0, 1, 1, 1, 1], np.int8)
    a = run(p, d, dm, vn=0.01, touched=t, update=True)
    b = run(p, d, dm, vn=0.01, touched=t, update=False)
    assert np.array_equal(b.dmax, dm) and np.array_equal(b.touched, t)
    assert np.array_equal(a.force, b.force) and np.array_equal(a.branch, b.branch)
    assert np.array_equal(a.energy, b.energy)
    assert not np.array_equal(a.dmax, dm)


# ---------------------------------------------------------------- energy
def fd(p, d, dmax, h, kind, touched=None):
    """Finite-difference dE/d(delta) at fixed history (update=False), second order."""
    def e(x):
        return run(p, [x], [dmax], touched=touched, update=False).energy[0]
    if kind == "central":
        return (e(d + h) - e(d - h)) / (2 * h)
    if kind == "backward":
        return (3 * e(d) - 4 * e(d - h) + e(d - 2 * h)) / (2 * h)
    return (-3 * e(d) + 4 * e(d + h) - e(d + 2 * h)) / (2 * h)


@pytest.mark.parametrize("rule", RULES)
def test_energy_derivative_equals_force_on_every_branch(rule):
    """docs/model.md sec. 7: f = dE/d(delta) at fixed history (f repulsive, delta overlap),
    on loading, un/reloading (below and beyond delta_p), tensile, contact with
    adhesion, and the non-contact adhesion range. Each branch is linear, so the
    second-order differences are exact up to round-off ~ eps E / h."""
    pa = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule,
                adhesion="reversible", fa=5e-7, kca=100.0)
    pn = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading=rule)
    D = dp(pa)
    cases = []
    for p in (pn, pa):
        cases += [(p, 0.6 * D, 0.6 * D, "backward", law.LOADING),
                  (p, 1.6 * D, 1.6 * D, "backward", law.LOADING),
                  (p, 0.5 * D, 0.6 * D, "central", law.UNLOADING),
                  (p, 1.2 * D, 1.6 * D, "central", law.UNLOADING)]
        # tensile: reset history first, then differentiate along the new k2 line
        r = run(p, [0.05 * D], [0.9 * D])
        assert r.branch[0] == law.TENSILE
        cases.append((p, 0.05 * D, r.dmax[0], "forward", law.TENSILE))
    cases.append((pa, 0.5 * pa.delta_a, 0.0, "central", law.ADHESION))
    for p, d, dmax, kind, br in cases:
        r = run(p, [d], [dmax], update=False)
        assert r.branch[0] in (br, law.UNLOADING), (kind, br, r.branch)
        h = 1e-3 * min(abs(d), D) if br != law.ADHESION else 1e-3 * abs(d)
        g = fd(p, d, dmax, h, kind)
        scale = abs(r.energy[0]) + abs(r.force[0]) * h + 1e-300
        assert abs(g - r.force[0]) <= 1e-7 * abs(r.force[0]) + 64 * EPS * scale / h, \
            (kind, br, g, r.force[0])


def test_energy_is_recoverable_elastic_plus_adhesion_potential():
    """docs/model.md sec. 7: E = k2 (delta - delta0)^2 / 2 + U(delta), with
    U = -fa (delta - delta_a) - kca (delta^2 - delta_a^2)/2 (delta_a < delta <= 0),
    U(0) - fa delta (delta > 0)."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="reversible",
               fa=5e-7, kca=80.0)
    D, da = dp(p), -p.fa / p.kca
    U = lambda x: -p.fa * (x - da) - p.kca * (x * x - da * da) / 2   # noqa: E731
    d = np.array([0.4 * D, 0.5 * D, 0.3 * da, 1.2 * da])
    dm = np.array([0.6 * D, 0.5 * D, 0.0, 0.0])
    r = run(p, d, dm)
    k2 = k2_of(p, dm[:2])
    d0 = (1 - p.k1 / k2) * dm[:2]
    expect = np.concatenate([0.5 * k2 * (d[:2] - d0) ** 2 + U(0.0) - p.fa * d[:2],
                             [U(d[2]), 0.0]])
    np.testing.assert_allclose(r.energy, expect, rtol=1e-12)


# --------------------------------------------------------------- elastic
def test_kp_equal_k1_is_exact_linear_elasticity():
    """docs/model.md sec. 2: kp == k1 -> k2 = k1, delta0 = 0, never tensile, no 0/0."""
    p = Params(k1=100.0, kp=100.0, kc=100.0, phi_f=0.05)
    d = np.array([1e-9, 1e-5, 1e-4, 5e-5, 1e-3])
    dm = np.array([0.0, 1e-3, 1e-4, 1e-3, 0.0])
    r = run(p, d, dm)
    assert np.array_equal(r.force, p.k1 * d)
    assert np.array_equal(r.energy, 0.5 * p.k1 * d * d)
    assert list(r.branch) == [1, 2, 1, 2, 1]
    assert np.all(r.k2 == p.k1)
    # mixed elastic and plastic contacts in one call: no division by zero either
    c = law.coeffs([p, REF], index=[0, 1, 0, 1, 0])
    with np.errstate(all="raise"):
        rm = law.contact_force(c, 0.01 * d, 0.0, 0.01 * dm, None, A12)
    assert np.array_equal(rm.force[[0, 2, 4]], p.k1 * (0.01 * d[[0, 2, 4]]))


def test_optional_terms_are_not_computed_when_off():
    """No dead work: with damping 0 vn is never read, with kp == k1 the plastic
    coefficients are never read, with adhesion none fa/kca are never read
    (NaN there would otherwise poison the force)."""
    c = law.Coeffs(k1=100.0, kp=100.0, kc=np.nan, phi_f=np.nan, damping=0.0,
                   fa=np.nan, kca=np.nan)
    r = law.contact_force(c, np.array([1e-5, -1e-5]), np.array([np.nan, np.nan]),
                          np.zeros(2), None, np.nan)
    assert np.array_equal(r.force, [100.0 * 1e-5, 0.0])
    assert np.all(np.isfinite(r.energy))


def test_coeffs_table_gathers_per_contact_and_rejects_mixed_modes():
    p1 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
    p2 = Params(k1=300.0, kp=300.0, kc=0.0, phi_f=0.1, damping=1e-3)
    c = law.coeffs([p1, p2], index=[1, 0, 1])
    assert list(c.k1) == [300.0, 100.0, 300.0] and list(c.damping) == [1e-3, 0, 1e-3]
    with pytest.raises(ValueError, match="mode"):
        law.coeffs([p1, Params(k1=1.0, kp=2.0, kc=1.0, phi_f=0.1, unloading="sqrt")])


# ------------------------------------------------------------- extremes
@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("adhesion", ["none", "reversible", "jumpin"])
def test_no_nan_or_inf_for_extreme_valid_inputs(rule, adhesion):
    """kp/k1 = 1e4, kc/k1 = 100, a12 = 1e-6 m, overlaps from 1e-300 m to 1e3
    delta_p, random histories: all outputs finite, no FP exception, dmax sane."""
    rng = np.random.default_rng(7)
    kw = dict(adhesion=adhesion, fa=1e-3, kca=1e3) if adhesion != "none" else {}
    for kp, kc in [(1e6, 1e4), (100.0 * (1 + 1e-12), 1e4), (1e6, 0.0)]:
        p = Params(k1=100.0, kp=kp, kc=kc, phi_f=1e-3, unloading=rule, damping=1.0, **kw)
        a12 = 1e-6
        D = dp(p, a12)
        n = 4000
        d = np.concatenate([np.logspace(-300, -1, n // 2) * D * np.where(
            rng.random(n // 2) < 0.5, 1.0, 1e3), -np.logspace(-300, -8, n // 2)])
        dm = D * 10 ** rng.uniform(-300, 3, n) * (rng.random(n) < 0.8)
        t = (rng.random(n) < 0.5).astype(np.int8)
        vn = rng.normal(0, 1e3, n)
        r = run(p, d, dm, vn=vn, touched=t, a12=a12)
        for arr in (r.force, r.dmax, r.energy, np.asarray(r.k2)):
            assert np.all(np.isfinite(arr))
        tens = r.branch == law.TENSILE
        assert np.all(r.dmax[tens] >= d[tens]) and np.all(r.dmax[tens] <= D)
        assert np.all(r.energy[d > 0] >= (-p.fa * d[d > 0] - p.fa ** 2 / p.kca
                                          if adhesion != "none" else 0.0))


# ------------------------------------------------------------------ damping
DAMPED = dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3, adhesion="reversible",
              fa=5e-7, kca=100.0)


@pytest.mark.parametrize("rule", RULES)
def test_damping_adds_gamma_n_vn_in_contact_with_the_sign_of_the_approach(rule):
    """docs/model.md sec. 6 (eq. 3, second term): in contact the normal force gains
    f_visc = gamma_n vn, vn > 0 approaching (more repulsive), vn < 0 separating
    (attractive), on every branch (first loading, un/reloading, the tensile
    line, the limit branch beyond delta_p), and nothing else changes: dmax,
    branch, energy and the Coulomb load are those of vn = 0 (the viscous force
    is not part of f_hys).  Expected difference gamma_n vn, to 4 ulp of the
    force."""
    p = Params(unloading=rule, **DAMPED)
    D = dp(p)
    k2 = k2_of(p, 0.8 * D)
    d_line = (k2 - p.k1) / (k2 + p.kc) * 0.8 * D           # eq. 9: on the tensile line
    delta = np.array([0.3 * D, 0.75 * D, 0.9 * d_line, 1.5 * D])
    dmax = np.array([0.0, 0.8 * D, 0.8 * D, 1.2 * D])
    c = law.coeffs(p)
    still = law.contact_force(c, delta, 0.0, dmax, None, A12, want_load=True)
    assert list(still.branch) == [law.LOADING, law.UNLOADING, law.TENSILE, law.LOADING]
    for vn in (0.2, -0.2, 3e-3):
        moving = law.contact_force(c, delta, np.full(4, vn), dmax, None, A12, want_load=True)
        extra = moving.force - still.force
        assert np.all(np.abs(extra - p.damping * vn) <= 4 * EPS * np.abs(moving.force))
        assert np.all(np.sign(extra) == np.sign(vn))
        for name in ("dmax", "branch", "energy", "load"):
            assert np.array_equal(getattr(moving, name), getattr(still, name)), name


def test_damping_takes_no_part_in_the_tensile_test():
    """docs/model.md sec. 6: the tensile test (sec. 4 step 4) compares f_hys, not
    f_hys + f_visc, with -kc delta.  A contact unloading just above the tensile
    line (f_hys + kc delta = 1e-3 kc delta > 0) separating fast enough for the
    total force to fall below the line stays on its k2 line: dmax unchanged,
    branch 2, force k2 (delta - delta0) + gamma_n vn - fa."""
    p = Params(**DAMPED)
    D = dp(p)
    dmax = 0.8 * D
    k2 = k2_of(p, dmax)
    d0 = (1.0 - p.k1 / k2) * dmax
    delta = k2 * d0 / (k2 + p.kc) * (1.0 + 1e-3)              # f_hys slightly above -kc delta
    f_hys = k2 * (delta - d0)
    vn = -1.0                                                   # separating at 1 m/s
    assert f_hys + p.damping * vn < -p.kc * delta < f_hys
    r = run(p, [delta], [dmax], vn=np.array([vn]))
    assert r.branch[0] == law.UNLOADING and r.dmax[0] == dmax
    assert r.force[0] == pytest.approx(f_hys + p.damping * vn - p.fa, rel=1e-12)


@pytest.mark.parametrize("adhesion", ["reversible", "jumpin"])
def test_no_damping_apart_in_the_adhesion_range_or_at_zero_overlap(adhesion):
    """docs/model.md sec. 6: no damping for delta <= 0, neither in the adhesion
    range -fa/kca < delta <= 0 (where -fa - kca delta acts), nor at delta = 0
    exactly, nor beyond it; at the first overlap the viscous force switches on
    with its full value gamma_n vn (paper, footnote 2)."""
    p = Params(**{**DAMPED, "adhesion": adhesion})
    da = -p.fa / p.kca
    delta = np.array([0.5 * da, 1e-3 * da, 0.0, 2.0 * da, 1e-12])
    touched = np.ones(5, np.int8)
    for vn in (0.5, -0.5):
        r = run(p, delta, np.zeros(5), vn=np.full(5, vn), touched=touched)
        expected = np.array([-p.fa - p.kca * d for d in delta[:3]] + [0.0])
        assert np.all(np.abs(r.force[:4] - expected) <= 4 * EPS * p.fa)
        assert r.force[4] == pytest.approx(p.k1 * 1e-12 - p.fa + p.damping * vn, rel=1e-12)
