"""Tests for mesocontact.params: validation, derived values (docs/model.md secs. 2, 9), the
pair_coeff string, the I-J mixing rule (docs/model.md sec. 2.2) and appendix-B tuning."""

import dataclasses
import math

import numpy as np
import pytest

from mesocontact.params import (
    REFERENCE_DENSITY,
    REFERENCE_RADIUS,
    Params,
    reduced_mass,
    reduced_radius,
    sphere_mass,
)
from mesocontact import theory


def ref_geometry():
    m = 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY
    return reduced_radius(REFERENCE_RADIUS, REFERENCE_RADIUS), reduced_mass(m, m)


# --------------------------------------------------------------- validation
GOOD = dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)

BAD = [
    ("k1", dict(k1=0.0)),
    ("k1", dict(k1=-1.0)),
    ("kp", dict(kp=99.0)),
    ("kc", dict(kc=-1e-9)),
    ("phi_f", dict(phi_f=0.0)),
    ("phi_f", dict(phi_f=1.0000001)),
    ("damping", dict(damping=-1e-3)),
    ("unloading", dict(unloading="quadratic")),
    ("unloading", dict(unloading=None)),
    ("adhesion", dict(adhesion="sticky")),
    ("fa", dict(adhesion="reversible", fa=-1.0)),
    ("kca", dict(adhesion="reversible", fa=1e-7, kca=0.0)),
    ("kca", dict(adhesion="jumpin", fa=1e-7, kca=-5.0)),
    ("kca", dict(adhesion="reversible", fa=1e-7, kc=0.0)),  # kca defaults to kc = 0
    ("fa", dict(fa=1e-7)),  # fa given without adhesion: never silently ignored
    ("kca", dict(kca=10.0)),  # kca given without adhesion
    ("k1", dict(k1=float("nan"))),
    ("kp", dict(kp=float("inf"))),
    ("kc", dict(kc=float("nan"))),
    ("phi_f", dict(phi_f=float("nan"))),
    ("damping", dict(damping=float("inf"))),
    ("fa", dict(adhesion="reversible", fa=float("nan"))),
    ("kca", dict(adhesion="reversible", fa=1e-7, kca=float("inf"))),
    ("k1", dict(k1=True)),
    ("damping", dict(damping=False)),
    ("kp", dict(kp="500")),
    ("phi_f", dict(phi_f=None)),
    ("kca", dict(adhesion="reversible", fa=1e-7, kca="1")),
]


@pytest.mark.parametrize("name,bad", BAD, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD)])
def test_bad_input_raises_valueerror_naming_the_parameter(name, bad):
    """docs/model.md sec. 2: anything outside 'valid' is an error naming the parameter."""
    kw = dict(GOOD)
    kw.update(bad)
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        Params(**kw)


def test_bad_input_message_states_value_and_rule():
    with pytest.raises(ValueError, match=r"kp \(99\.0\) must be >= k1 \(100\.0\)"):
        Params(k1=100, kp=99, kc=0, phi_f=0.1)
    with pytest.raises(ValueError, match=r"give kca"):
        Params(k1=1, kp=2, kc=0, phi_f=0.1, adhesion="jumpin", fa=1.0)


def test_numbers_are_stored_as_floats_and_params_are_frozen():
    p = Params(k1=100, kp=500, kc=np.float32(100), phi_f=1)
    for f in ("k1", "kp", "kc", "phi_f", "damping", "fa"):
        assert type(getattr(p, f)) is float
    assert p.kca is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.k1 = 3.0


def test_kca_defaults_to_kc_with_adhesion_and_is_none_without():
    """Paper sec. 2.3.1: kca = kc is the paper's choice."""
    p = Params.reference(adhesion="reversible", fa=5e-7)
    assert p.kca == 100.0 and type(p.kca) is float
    assert Params.reference(adhesion="jumpin", fa=5e-7, kca=7).kca == 7.0
    q = Params.reference()
    assert q.kca is None and q.fa == 0.0 and q.delta_a == 0.0


def test_limits_of_the_valid_ranges_are_accepted():
    Params(k1=1, kp=1, kc=0, phi_f=1.0)  # kp == k1 (elastic), kc = 0, phi_f = 1
    Params(k1=1, kp=2, kc=0, phi_f=0.5, adhesion="reversible", fa=0.0, kca=1.0)  # fa = 0


# ------------------------------------------------------ reference set (sec. 9)
def test_reference_set_derived_values_model_md_sec9():
    """docs/model.md sec. 9: mr, delta_p (eq. 11), v_p (eq. 13), chi_c1/2 (eqs. 31, 35),
    beta* (eq. 39), v_f^a (eq. 20) of the paper's reference set."""
    p = Params.reference()
    a12, mr = ref_geometry()
    assert (p.k1, p.kp, p.kc, p.phi_f, p.damping) == (100.0, 500.0, 100.0, 0.05, 0.0)
    assert (p.unloading, p.adhesion) == ("linear", "none")
    assert p.eta == 4.0 and p.beta == 1.0 and not p.elastic
    assert a12 == pytest.approx(1.1e-3, rel=1e-15)
    assert mr == pytest.approx(5.575e-6, rel=1e-3)
    assert p.delta_p0(a12) == pytest.approx(5.5e-5, rel=1e-14)
    assert p.delta_p(a12) == pytest.approx(6.875e-5, rel=1e-14)
    assert p.v_p(mr, a12) == pytest.approx(0.2912, rel=2e-4)
    assert theory.chi_c1(p.eta, p.beta) == pytest.approx(0.5, rel=1e-15)
    assert theory.chi_c2(p.eta, p.beta) == pytest.approx(1.1547, rel=1e-4)
    assert theory.beta_star(p.eta) == pytest.approx(1.0 / 3.0, rel=1e-15)
    q = Params.reference(adhesion="jumpin", fa=5e-7)
    assert q.v_f_a(mr) == pytest.approx(2.1e-5, rel=1e-2)
    assert q.v_f_a(mr) == pytest.approx(5e-7 / math.sqrt(mr * 100.0), rel=1e-15)
    assert q.delta_a == pytest.approx(-5e-9, rel=1e-15)
    assert p.v_f_a(mr) == 0.0


def test_elastic_contact_has_infinite_delta_p_and_no_division_by_zero():
    """docs/model.md sec. 2: kp == k1 is legal, delta_p = inf (eq. 11)."""
    p = Params(k1=100, kp=100, kc=10, phi_f=0.05)
    assert p.elastic and p.eta == 0.0
    assert p.delta_p(1e-3) == math.inf
    assert p.v_p(1e-6, 1e-3) == math.inf
    arr = p.delta_p(np.array([1e-3, 2e-3]))
    assert arr.shape == (2,) and np.all(np.isinf(arr))


def test_derived_quantities_broadcast_over_arrays():
    p = Params.reference(adhesion="reversible", fa=1e-6)
    a = np.array([1e-3, 2e-3, 4e-3])
    m = np.array([1e-6, 2e-6, 3e-6])
    np.testing.assert_allclose(p.v_p(m, a), np.sqrt(100 / m) * 1.25 * 0.05 * a, rtol=1e-15)
    np.testing.assert_allclose(p.v_f_a(m), 1e-6 / np.sqrt(m * 100), rtol=1e-15)
    np.testing.assert_allclose(p.contact_time(m), np.pi / np.sqrt(100 / m), rtol=1e-15)
    assert p.recommended_dt(m).shape == (3,)


def test_contact_time_eq4_and_overcritical_damping():
    """Eq. 4: t_c = pi/omega, omega = sqrt(k/mr - (gamma/(2 mr))^2)."""
    mr = 5.575e-6
    p = Params.reference(damping=5e-3)
    w = math.sqrt(100 / mr - (5e-3 / (2 * mr)) ** 2)
    assert p.contact_time(mr) == pytest.approx(math.pi / w, rel=1e-14)
    wp = math.sqrt(500 / mr - (5e-3 / (2 * mr)) ** 2)
    assert p.contact_time(mr, "kp") == pytest.approx(math.pi / wp, rel=1e-14)
    assert p.contact_time(mr, 250.0) == pytest.approx(
        math.pi / math.sqrt(250 / mr - (5e-3 / (2 * mr)) ** 2), rel=1e-14)
    gcrit = 2 * math.sqrt(100 * mr)
    assert Params.reference(damping=1.01 * gcrit).contact_time(mr) == math.inf
    for bad in ("k2", -1.0, 0.0, True):
        with pytest.raises(ValueError, match="branch"):
            p.contact_time(mr, bad)


def test_recommended_dt_is_tc_kp_over_50_capped_by_damping_time():
    mr = 5.575e-6
    p = Params.reference()
    assert p.recommended_dt(mr) == pytest.approx(math.pi * math.sqrt(mr / 500) / 50, rel=1e-15)
    heavy = Params.reference(damping=1.0)  # far over-critical
    assert heavy.recommended_dt(mr) == pytest.approx(math.pi * mr / 1.0 / 50, rel=1e-15)
    assert heavy.recommended_dt(mr) < 2 * mr / 1.0  # explicit damping stability


def test_reduced_radius_and_mass_with_wall_and_frozen_partner():
    """docs/model.md sec. 1: a12 = 2 a1 a2/(a1 + a2), mr = m1 m2/(m1 + m2), mr = m1 if frozen."""
    assert reduced_radius(1.0, 3.0) == pytest.approx(1.5)
    assert reduced_radius(2.0, math.inf) == 4.0
    assert reduced_mass(2.0, 6.0) == pytest.approx(1.5)
    assert reduced_mass(2.0, math.inf) == 2.0
    np.testing.assert_allclose(reduced_radius(np.array([1.0, 1.0]), np.array([1.0, np.inf])), [1.0, 2.0])
    np.testing.assert_allclose(reduced_mass(np.array([1.0, 1.0]), np.array([1.0, np.inf])), [0.5, 1.0])


_JUMPIN = Params.reference(adhesion="jumpin", fa=1e-7)
PER_CONTACT = [
    ("mr", lambda p, x: p.v_p(x, 1e-3)), ("a12", lambda p, x: p.v_p(1e-5, x)),
    ("a12", lambda p, x: p.delta_p(x)), ("a12", lambda p, x: p.delta_p0(x)),
    ("mr", lambda p, x: _JUMPIN.v_f_a(x)), ("mr", lambda p, x: p.contact_time(x)),
    ("mr", lambda p, x: p.time_scales(x)), ("mr", lambda p, x: p.recommended_dt(x)),
    ("mr", lambda p, x: p.stable_dt(x)), ("mr", lambda p, x: p.stable_dt(np.array([1.0, x]))),
    ("a1", lambda p, x: reduced_radius(x, 1.0)), ("m2", lambda p, x: reduced_mass(1.0, x)),
    ("radius", lambda p, x: sphere_mass(x, 1.0)), ("density", lambda p, x: sphere_mass(1.0, x)),
]


@pytest.mark.parametrize("name, call", PER_CONTACT)
@pytest.mark.parametrize("bad", [-1.0, 0.0, math.nan])
def test_per_contact_quantities_must_be_positive(name, call, bad):
    """A reduced mass, reduced radius, radius, mass or density <= 0 or NaN is a
    ValueError naming it (not a negative delta_p, an inf contact time or a bare
    "math domain error")."""
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        call(Params.reference(), bad)


def test_only_a_partner_may_be_infinite():
    """inf is a wall (a2) or a frozen partner (m2); an infinite mr or a12 is an error."""
    p = Params.reference()
    assert reduced_radius(1.0, math.inf) == 2.0 and reduced_mass(1.0, math.inf) == 1.0
    for call in (lambda: p.contact_time(math.inf), lambda: p.delta_p(math.inf),
                 lambda: sphere_mass(math.inf, 1.0)):
        with pytest.raises(ValueError, match="finite"):
            call()


# ----------------------------------------------------------------- pair_coeff
ROUND_TRIP = [
    Params.reference(),
    Params(k1=1e-3 / 3, kp=0.1 + 0.2, kc=0.0, phi_f=1 / 7, damping=np.pi * 1e-5),
    Params.reference(unloading="sqrt", adhesion="reversible", fa=5e-7),
    Params(k1=123.456789, kp=987.654321, kc=0.0, phi_f=0.05, adhesion="jumpin", fa=1e-9, kca=1 / 3),
    Params(k1=1, kp=1, kc=0, phi_f=1),
]


def _parse_pair_coeff(s):
    tok = s.split()
    out = dict(k1=float(tok[0]), kp=float(tok[1]), kc=float(tok[2]), phi_f=float(tok[3]))
    i = 4
    while i < len(tok):
        if tok[i] == "damping":
            out["damping"] = float(tok[i + 1])
            i += 2
        elif tok[i] == "unloading":
            out["unloading"] = tok[i + 1]
            i += 2
        elif tok[i] == "adhesion":
            out["adhesion"] = tok[i + 1]
            out["fa"] = float(tok[i + 2])
            out["kca"] = float(tok[i + 3])
            i += 4
        else:
            raise AssertionError(f"unknown keyword {tok[i]!r} in {s!r}")
    return out


@pytest.mark.parametrize("p", ROUND_TRIP)
def test_pair_coeff_round_trips_exactly(p):
    """docs/pair_gran_luding.md: pair_coeff I J k1 kp kc phi_f [damping g] [unloading sqrt] [adhesion mode fa kca]."""
    s = p.pair_coeff()
    assert Params(**_parse_pair_coeff(s)) == p


def test_pair_coeff_strings():
    assert Params.reference().pair_coeff() == "100.0 500.0 100.0 0.05"
    assert Params.reference(damping=5e-3, unloading="sqrt", adhesion="jumpin", fa=5e-7).pair_coeff() == (
        "100.0 500.0 100.0 0.05 damping 0.005 unloading sqrt adhesion jumpin 5e-07 100.0")


# --------------------------------------------------------------------- mixing
def test_mixing_rule_of_model_md_sec_2_2():
    """docs/model.md sec. 2.2: stiffnesses and damping harmonic, phi_f arithmetic, fa geometric."""
    a = Params(k1=100, kp=500, kc=100, phi_f=0.05, damping=1e-3, adhesion="reversible", fa=4e-7, kca=50)
    b = Params(k1=300, kp=600, kc=20, phi_f=0.15, damping=3e-3, adhesion="reversible", fa=9e-7, kca=150)
    m = a.mixed(b)
    h = lambda x, y: 2 * x * y / (x + y)  # noqa: E731
    assert m.k1 == pytest.approx(h(100, 300), rel=1e-15)
    assert m.kp == pytest.approx(h(500, 600), rel=1e-15)
    assert m.kc == pytest.approx(h(100, 20), rel=1e-15)
    assert m.kca == pytest.approx(h(50, 150), rel=1e-15)
    assert m.damping == pytest.approx(h(1e-3, 3e-3), rel=1e-15)
    assert m.phi_f == pytest.approx(0.1, rel=1e-15)
    assert m.fa == pytest.approx(6e-7, rel=1e-15)
    assert b.mixed(a) == m
    assert a.mixed(a) == a
    # harmonic mean with a zero is zero
    z = Params.reference().mixed(Params.reference(kc=0.0, damping=1e-3))
    assert z.kc == 0.0 and z.damping == 0.0


def test_mixing_refuses_different_modes_naming_both():
    with pytest.raises(ValueError, match=r"'linear'.*'sqrt'"):
        Params.reference().mixed(Params.reference(unloading="sqrt"))
    with pytest.raises(ValueError, match=r"'none'.*'jumpin'"):
        Params.reference().mixed(Params.reference(adhesion="jumpin", fa=1e-7))


# ------------------------------------------------------------ tuning (App. B)
def test_tuned_keeps_eq_B2_invariant_and_k2_below_old_limit():
    """Appendix B, eqs. B.1-B.3: (kp-k1)^2/(kp phi_f) is invariant, so k2(dmax) (eq. 10)
    is unchanged for dmax below the old delta_p."""
    p = Params.reference(damping=1e-3, adhesion="reversible", fa=1e-7)
    for phi_new in (0.1, 0.5, 1.0, 0.02):
        q = p.tuned(phi_new)
        assert (q.k1, q.kc, q.damping, q.adhesion, q.fa, q.kca, q.unloading) == (
            p.k1, p.kc, p.damping, p.adhesion, p.fa, p.kca, p.unloading)
        assert q.phi_f == phi_new
        inv = lambda r: (r.kp - r.k1) ** 2 / (r.kp * r.phi_f)  # noqa: E731
        assert inv(q) == pytest.approx(inv(p), rel=1e-13)
        a12 = 1.1e-3
        d = np.linspace(0, min(p.delta_p(a12), q.delta_p(a12)), 7)
        k2 = lambda r: r.k1 + (r.kp - r.k1) * d / r.delta_p(a12)  # noqa: E731
        np.testing.assert_allclose(k2(q), k2(p), rtol=1e-13)
    assert p.tuned(p.phi_f).kp == pytest.approx(p.kp, rel=1e-14)
    with pytest.raises(ValueError, match="phi_f_new"):
        p.tuned(0.0)


def test_tuned_sqrt_rule_keeps_k2_of_eq42():
    p = Params.reference(unloading="sqrt")
    q = p.tuned(0.5)
    a12 = 1.0
    d = np.linspace(0, p.delta_p(a12), 9)
    k2 = lambda r: r.k1 + (r.kp - r.k1) * np.sqrt(d / r.delta_p(a12))  # noqa: E731
    np.testing.assert_allclose(k2(q), k2(p), rtol=1e-12)
