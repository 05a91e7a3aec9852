"""Calibration: eta, beta, v_p (eqs. 13, 25) fitted to a restitution curve, and back to
``pair_coeff``.

The data are made here, independently of the code under test: the paper's e_n written
out literally (eq. 27 below the limit, eqs. 28-29 beyond, eq. 42 for sqrt unloading:
``conftest.closed_form_en``), or the exact solver where fa acts inside the contact,
with 1% Gaussian noise on e (``e (1 + 0.01 N(0, 1))``, numpy default_rng(2014) for
every set, a seed fixed before any result was seen). The velocities: 40 points
log-spaced over three decades, chi = 0.01 .. 10. The true parameters come from a
``Params`` via eqs. 11, 13 and 25 computed here.

Tolerances:
- 5% on eta, beta, v_p (the issue's bound). With the noise model given (sigma = 1% of
  e) the fits' own 1-sigma uncertainties are 0.3-2.5% for these sets, so 5% is at least
  2 sigma; in addition each error must be inside 4 reported sigma.
- LAMMPS of the fitted line against the true curve: 0.03 (the issue's bound); against
  the fitted curve 2e-3, the time-stepping budget at dt = t_c(kp)/100 used by
  test_cli_impacts (measured 1e-4 to 2e-4 here).
"""

import json
import math
import os
import re
import warnings

import numpy as np
import pytest

import mesocontact as mc
from mesocontact import cli
from mesocontact.scenes.calibrations import calibration
from mesocontact.scenes.calibrations.calibration import CalibrationWarning, verify
from mesocontact.scenes.calibrations.restitution_data import read_csv, relative_sigma

from conftest import REFERENCE_DENSITY, REFERENCE_MR, REFERENCE_RADIUS, closed_form_en

K1 = 100.0
PHI_F = 0.05
SEED = 2014
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))

#: (eta, beta, unloading): inside / outside the sticking window, linear and sqrt.
#: beta* = 1/(eta - 1) = 1/3 for eta = 4 (eq. 39), 1/8 for eta = 9.
SETS = [
    (4.0, 1.0, "linear"),    # window chi_c1 = 0.5 .. chi_c2 = 1.155 (eqs. 31, 35)
    (4.0, 0.3, "linear"),    # beta < beta*: no window
    (4.0, 1.0, "sqrt"),      # window 0.25 .. 1.155 (eq. 31 with eq. 42)
    (4.0, 0.3, "sqrt"),      # no window
    (9.0, 0.5, "sqrt"),      # window 0.111 .. 1.183, a third of the points stick
]


def v_p_of(eta, mr=REFERENCE_MR, a12=REFERENCE_RADIUS, k1=K1, phi_f=PHI_F):
    """eq. 13 with eq. 11: v_p = sqrt(k1/mr) kp/(kp - k1) phi_f a12, kp = k1 (1 + eta)."""
    return math.sqrt(k1 / mr) * (1.0 + eta) / eta * phi_f * a12


def true_curve(eta, beta, unloading, velocity, vp):
    return np.array([closed_form_en(eta, beta, v / vp, unloading) for v in velocity])


def noisy_data(eta, beta, unloading, vp, lo=0.01, hi=10.0, n=40, seed=SEED):
    v = np.geomspace(lo * vp, hi * vp, n)
    e_true = true_curve(eta, beta, unloading, v, vp)
    rng = np.random.default_rng(seed)
    return v, e_true * (1.0 + 0.01 * rng.standard_normal(n)), e_true


def fit(v, e, unloading="linear", weighted=True, **kw):
    kw.setdefault("radius", REFERENCE_RADIUS)
    kw.setdefault("density", REFERENCE_DENSITY)
    kw.setdefault("k1", K1)
    sigma = relative_sigma(e, 0.01) if weighted else None
    return mc.calibrate(v, e, unloading=unloading, sigma=sigma, **kw)


def assert_recovered(cal, eta, beta, vp, rtol=0.05, nsigma=4.0):
    for name, true in (("eta", eta), ("beta", beta), ("v_p", vp)):
        got = getattr(cal, name)
        assert got == pytest.approx(true, rel=rtol), (name, got, true)
        assert abs(got - true) <= nsigma * cal.sigma[name], (name, got, true, cal.sigma[name])


# ------------------------------------------------------------- recovery
@pytest.mark.parametrize("eta, beta, unloading", SETS)
def test_40_noisy_points_recover_eta_beta_vp_within_5_percent(eta, beta, unloading):
    """eqs. 27-29 (42): e(v) fixes eta, beta, v_p; the pair_coeff follows from eqs. 11-13, 25."""
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, unloading, vp)
    cal = fit(v, e, unloading)
    assert not cal.degenerate and cal.notes == []
    assert_recovered(cal, eta, beta, vp)
    p = cal.params
    assert p.k1 == K1 and p.unloading == unloading
    assert p.kp == pytest.approx(K1 * (1.0 + eta), rel=0.05)
    assert p.kc == pytest.approx(beta * K1, rel=0.05)
    assert p.phi_f == pytest.approx(PHI_F, rel=0.05)
    # the mapping back is exact: the Params give the fitted groups (eqs. 13, 25)
    assert p.eta == pytest.approx(cal.eta, rel=1e-12)
    assert p.beta == pytest.approx(cal.beta, rel=1e-12)
    assert p.v_p(REFERENCE_MR, REFERENCE_RADIUS) == pytest.approx(cal.v_p, rel=1e-12)
    # the noise is 1% of e and was given as sigma: reduced chi^2 near 1 (35 dof: +-0.24 is
    # 1 sigma of the chi^2 distribution, the bounds are 2.5 sigma)
    assert 0.4 < cal.chi2_reduced < 1.6


@pytest.mark.parametrize("eta, beta, unloading", SETS)
def test_unweighted_fit_uncertainties_cover_its_error(eta, beta, unloading):
    """Without sigma the scatter about the fit sets the uncertainties (heteroscedastic
    noise: they overestimate); each error stays inside 3 of them, eta and v_p within 5%."""
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, unloading, vp)
    cal = fit(v, e, unloading, weighted=False)
    assert cal.chi2_reduced is None and not cal.degenerate
    for name, true in (("eta", eta), ("beta", beta), ("v_p", vp)):
        assert abs(getattr(cal, name) - true) <= 3.0 * cal.sigma[name], name
    assert cal.eta == pytest.approx(eta, rel=0.05)
    assert cal.v_p == pytest.approx(vp, rel=0.05)


@pytest.mark.slow
def test_jacobian_uncertainty_is_the_spread_over_noise_draws():
    """sigma^2 (J^T J)^-1 against 20 independent noise draws of the reference set: the
    sample standard deviation of the fits matches the mean reported sigma. With 20 draws
    the sample sd has a relative error of 1/sqrt(38) = 16%; the bounds are 3 of those."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    fits, sds = [], []
    for seed in range(20):
        v, e, _ = noisy_data(eta, beta, "linear", vp, seed=100 + seed)
        cal = fit(v, e)
        fits.append([cal.eta, cal.beta, cal.v_p])
        sds.append([cal.sigma[k] for k in ("eta", "beta", "v_p")])
    ratio = np.std(fits, axis=0, ddof=1) / np.mean(sds, axis=0)
    assert np.all((ratio > 0.52) & (ratio < 1.48)), ratio


def test_bootstrap_agrees_with_the_jacobian():
    """A wild bootstrap of 60 copies (velocities kept, residual signs flipped) and the
    Jacobian estimate the same spread: with 60 copies the bootstrap sd is known to ~10%;
    the bound (a factor 1.6) leaves room for the kinks of e at chi = 1 and at the window
    edges, which the linearisation does not see (measured ratio 1.1-1.2)."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp)
    cal = fit(v, e, bootstrap=60, seed=1)
    b = cal.bootstrap
    assert b["n"] == 60
    for name in ("eta", "beta", "v_p"):
        assert 1 / 1.6 < b["std"][name] / cal.sigma[name] < 1.6, name
        assert b["p16"][name] < getattr(cal, name) < b["p84"][name]


# ------------------------------------------------------------ the LAMMPS check
@pytest.mark.parametrize("eta, beta, unloading", SETS[:4])
def test_lammps_run_of_the_fitted_line_follows_the_true_curve(eta, beta, unloading):
    """The fitted pair_coeff (rounded to 6 digits, as printed) run in LAMMPS at the 40
    measured velocities: within 0.03 of the true eqs. 27-29 (42), within 2e-3 of the fit."""
    vp = v_p_of(eta)
    v, e, e_true = noisy_data(eta, beta, unloading, vp)
    cal = fit(v, e, unloading)
    check = verify(cal, params=cal.rounded())
    assert check["steps_per_tc"] == 100 and check["engine"] == "lammps"
    assert np.max(np.abs(check["e"] - e_true)) < 0.03
    assert check["max_diff_fit"] < 2e-3
    assert np.all(check["e"][e == 0.0] == 0.0)      # stuck in LAMMPS where the data stuck


# ---------------------------------------------------------- sticking points
def test_sticking_points_bound_the_window_eq31_35():
    """A stuck collision (e = 0) says the model must stick there: inside the fitted window
    it costs nothing (adding more there changes nothing), outside it pulls the window over
    itself. Window edges from eqs. 31 and 35."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp)
    cal = fit(v, e)
    chi_c1 = (1 + math.sqrt(1 + 4 * cal.beta * (1 + cal.beta))) / (2 * cal.beta * cal.eta)
    chi_c2 = math.sqrt(cal.eta * (1 + cal.beta) / (1 + cal.beta + cal.eta))
    chi = v / cal.v_p
    assert np.all((chi[e == 0] >= chi_c1) & (chi[e == 0] <= chi_c2))
    assert not np.any((chi[e > 0] > chi_c1) & (chi[e > 0] < chi_c2))
    w = cal.window
    assert w == pytest.approx((chi_c1 * cal.v_p, chi_c2 * cal.v_p), rel=1e-9)

    inside = np.geomspace(1.05 * chi_c1, 0.95 * chi_c2, 5) * cal.v_p
    more = fit(np.concatenate([v, inside]), np.concatenate([e, np.zeros(5)]))
    for name in ("eta", "beta", "v_p"):
        assert getattr(more, name) == pytest.approx(getattr(cal, name), rel=1e-6)

    # a pair that stuck a little below the fitted lower edge: the refit must stick it too
    v_new = 0.97 * chi_c1 * cal.v_p
    keep = np.abs(v - v_new) > 0.05 * v_new    # no rebound measured right next to it
    moved = fit(np.append(v[keep], v_new), np.append(e[keep], 0.0))
    lo, hi = moved.window
    assert lo <= v_new * (1 + 1e-9) and moved.curve([v_new])[0] == 0.0


# -------------------------------------------------------- degenerate data
def test_no_point_above_v_p_is_reported_degenerate_with_the_combination_it_fixes():
    """Below v_p, eq. 27 depends on eta and v_p only through eta chi = eta v/v_p: the fit
    must say so, not pick an arbitrary pair; what it does fix, eta/v_p, is right."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp, lo=0.002, hi=0.3)
    with pytest.warns(CalibrationWarning, match="degenerate"):
        cal = fit(v, e)
    assert cal.degenerate
    assert not cal.determined["eta"] and not cal.determined["v_p"]
    assert any("no collision at or above" in n and "eta/v_p" in n for n in cal.notes)
    assert cal.eta / cal.v_p == pytest.approx(eta / vp, rel=0.05)
    assert cal.v_p > v.max()


def test_only_points_above_v_p_is_reported_degenerate():
    """Above v_p, eqs. 28-29 depend only on (1 - A) v_p^2 = eta (1+beta)/(1+beta+eta) v_p^2."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp, lo=1.5, hi=15.0)
    with pytest.warns(CalibrationWarning):
        cal = fit(v, e)
    assert cal.degenerate
    assert any("every collision is at or above" in n for n in cal.notes)
    one = lambda et, b, p: et * (1 + b) / (1 + b + et) * p * p  # noqa: E731
    assert one(cal.eta, cal.beta, cal.v_p) == pytest.approx(one(eta, beta, vp), rel=0.05)


def test_nearly_elastic_data_are_reported_degenerate():
    """e = 1 with 1% noise at every speed: no dissipation to fit."""
    v = np.geomspace(0.003, 3.0, 40)
    e = 1.0 + 0.01 * np.random.default_rng(SEED).standard_normal(40)
    with pytest.warns(CalibrationWarning):
        cal = fit(v, e, weighted=False)
    assert cal.degenerate
    assert any("nearly elastic" in n for n in cal.notes)


def test_data_that_cannot_be_fitted_raise_with_the_rule():
    v = np.geomspace(0.01, 1.0, 10)
    with pytest.raises(ValueError, match="every one of the 10 collisions stuck"):
        fit(v, np.zeros(10), weighted=False)
    e = np.zeros(10)
    e[:3] = [0.9, 0.8, 0.7]
    with pytest.raises(ValueError, match="only 3 of the 10 collisions rebound"):
        fit(v, e, weighted=False)
    with pytest.raises(ValueError, match=r"velocity\[2\] \(-0.5\) must be > 0"):
        fit([0.1, 0.2, -0.5, 0.4, 0.5], [0.9] * 5, weighted=False)
    with pytest.raises(ValueError, match=r"e\[1\] \(1.6\) must be in \[0, 1.5\]"):
        fit([0.1, 0.2, 0.3, 0.4], [0.9, 1.6, 0.8, 0.7], weighted=False)
    with pytest.raises(ValueError, match="same length"):
        fit([0.1, 0.2, 0.3, 0.4], [0.9, 0.8, 0.7], weighted=False)
    with pytest.raises(ValueError, match="needs at least 4"):
        fit([0.1, 0.2, 0.3], [0.9, 0.8, 0.7], weighted=False)


def test_a_fit_that_needs_phi_f_above_1_names_the_smallest_k1():
    """phi_f = v_p sqrt(mr/k1) eta/((1+eta) a12) (eqs. 11, 13) scales as k1^-1/2: data of
    phi_f = 0.05 at k1 = 100 need phi_f = 5 at k1 = 0.01, and k1 >= 100 * 0.05^2 = 0.25."""
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp)
    with pytest.raises(ValueError, match=r"phi_f = [45]\.\d+ with k1 = 0\.01.*0 < phi_f <= 1") \
            as err:
        fit(v, e, k1=0.01)
    k1_min = float(re.search(r"choose k1 >= (\S+)", str(err.value)).group(1))
    assert k1_min == pytest.approx(100.0 * PHI_F**2, rel=0.05)


# ------------------------------------------------------------- geometry
def test_wall_geometry_maps_through_mr_m_and_a12_2a():
    """A grain on a plane wall (docs/model.md sec. 11): mr = m, a12 = 2a in eq. 13."""
    eta, beta = 4.0, 1.0
    m = 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY
    vp = v_p_of(eta, mr=m, a12=2 * REFERENCE_RADIUS)
    v, e, _ = noisy_data(eta, beta, "linear", vp)
    cal = fit(v, e, wall=True)
    assert cal.mr == pytest.approx(m, rel=1e-12) and cal.a12 == 2 * REFERENCE_RADIUS
    assert_recovered(cal, eta, beta, vp)
    assert cal.params.phi_f == pytest.approx(PHI_F, rel=0.05)
    with pytest.raises(ValueError, match="leave out radius2"):
        fit(v, e, wall=True, radius2=1e-3)


def test_unequal_pair_maps_through_reduced_mass_and_radius():
    """radius2, density2: a12 = 2 a1 a2/(a1 + a2), mr = m1 m2/(m1 + m2) (docs/model.md sec. 1)."""
    eta, beta = 4.0, 0.3
    a1, a2, rho1, rho2 = REFERENCE_RADIUS, 0.6e-3, REFERENCE_DENSITY, 7800.0
    m1 = 4.0 / 3.0 * math.pi * a1**3 * rho1
    m2 = 4.0 / 3.0 * math.pi * a2**3 * rho2
    mr, a12 = m1 * m2 / (m1 + m2), 2 * a1 * a2 / (a1 + a2)
    vp = v_p_of(eta, mr=mr, a12=a12)
    v, e, e_true = noisy_data(eta, beta, "linear", vp)
    cal = fit(v, e, radius2=a2, density2=rho2)
    assert cal.mr == pytest.approx(mr, rel=1e-12) and cal.a12 == pytest.approx(a12, rel=1e-12)
    assert_recovered(cal, eta, beta, vp)
    assert cal.params.phi_f == pytest.approx(PHI_F, rel=0.05)
    check = verify(cal)
    assert np.max(np.abs(check["e"] - e_true)) < 0.03


# ------------------------------------------------------------- adhesion
@pytest.mark.parametrize("mode", ["reversible", "jumpin"])
def test_adhesive_data_are_fitted_through_the_exact_solver(mode):
    """fa acts inside the contact too, which the closed forms neglect (eq. 16b): data from
    the exact solver (fa = 5e-5 N, kca = 100 N/m: v_f^a = 2.1e-3 m/s, eq. 20, so the
    slowest pairs feel it) are refitted through it; the fitted line run in LAMMPS
    (dt = t_c(kp)/400, the adhesive budget) is within 0.03 of the data's true curve."""
    fa, kca = 5e-5, 100.0
    true = mc.Params.reference(adhesion=mode, fa=fa, kca=kca)
    vp = v_p_of(4.0)
    v = np.geomspace(0.01 * vp, 10 * vp, 40)
    e_true = np.array([mc.impact(true, REFERENCE_RADIUS, REFERENCE_DENSITY, x,
                                 engine="exact").e for x in v])
    e = e_true * (1.0 + 0.01 * np.random.default_rng(SEED).standard_normal(40))
    cal = fit(v, e, adhesion=mode, fa=fa, kca=kca)
    assert cal.method == "exact solver" and not cal.degenerate
    assert_recovered(cal, 4.0, 1.0, vp)
    assert cal.params.adhesion == mode and cal.params.fa == fa and cal.params.kca == kca
    check = verify(cal)
    assert check["steps_per_tc"] == 400
    assert np.max(np.abs(check["e"] - e_true)) < 0.03
    with pytest.raises(ValueError, match="needs fa > 0 and kca > 0"):
        fit(v, e, adhesion=mode, fa=fa)


@pytest.mark.slow
def test_damped_data_are_fitted_through_the_exact_solver():
    """A known gamma_n: the closed forms do not hold (sec. 9 assumes gamma_n = 0); the
    exact solver fit recovers the set, the closed forms alone would not (chi^2 >> 1)."""
    true = mc.Params.reference(damping=5e-4)
    vp = v_p_of(4.0)
    v = np.geomspace(0.01 * vp, 10 * vp, 40)
    e_true = np.array([mc.impact(true, REFERENCE_RADIUS, REFERENCE_DENSITY, x,
                                 engine="exact").e for x in v])
    e = e_true * (1.0 + 0.01 * np.random.default_rng(SEED).standard_normal(40))
    cal = fit(v, e, damping=5e-4)
    assert cal.method == "exact solver"
    assert_recovered(cal, 4.0, 1.0, vp)
    assert fit(v, e).chi2_reduced > 3.0


# ------------------------------------------------------------- theory
def test_restitution_squared_is_the_signed_eq27_28():
    """Printed eq. 27 (x = eta chi, eta sqrt(chi) for eq. 42) and eqs. 28-29, unclipped:
    negative exactly inside [chi_c1, chi_c2]."""
    from mesocontact import theory

    eta, beta = 4.0, 1.0
    for unloading in ("linear", "sqrt"):
        def en2(c):
            x = eta * (c if unloading == "linear" else math.sqrt(c))
            return 1 / (1 + x) - beta * x**2 / ((1 + x) * (1 + beta + x))
        for chi in (0.0, 0.1, 0.3, 0.7, 1.0, 1.1, 3.0):
            expect = en2(chi) if chi < 1 else 1 + (en2(1.0) - 1) / chi**2
            assert theory.restitution_squared(eta, beta, chi, unloading) == \
                pytest.approx(expect, abs=1e-14)


# ------------------------------------------------------------- CSV
def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


GOOD = "velocity,e\n0.01,0.95\n0.05,0.8\n0.1,0.6\n0.2,0\n0.5,0.7\n"


@pytest.mark.parametrize("text, message", [
    ("speed,e\n0.1,0.9\n", r"line 1: the header \(speed,e\) has no column 'velocity'"),
    ("velocity,cor\n0.1,0.9\n", r"line 1: .* no column 'e'"),
    ("0.1,0.9\n0.2,0.8\n", r"line 1: expected a header line .* got numbers"),
    ("velocity,e\n0.1,0.9\n0.2,abc\n", r"line 3: e \('abc'\) is not a number"),
    ("# a comment\n\nvelocity,e\n0.1,0.9\n-0.2,0.8\n",
     r"line 5: velocity \(-0.2\) must be > 0"),
    ("velocity,e\n0.1,0.9\n0.2,1.7\n", r"line 3: e \(1.7\) must be in \[0, 1.5\]"),
    ("velocity,e\n0.1,-0.1\n", r"line 2: e \(-0.1\) must be in \[0, 1.5\]"),
    ("velocity,e\n0.1,nan\n", r"line 2: e \(nan\) must be a finite number"),
    ("velocity,e\n0.1,0.9,3\n", r"line 2: 3 fields, but the header \(line 1\) names 2"),
    ("velocity,e,sigma\n0.1,0.9,0\n", r"line 2: sigma \(0.0\) must be > 0"),
    ("velocity,e,e\n0.1,0.9,0.9\n", r"column 'e' appears twice"),
    ("", r"no header line"),
    ("velocity,e\n", r"no data rows after the header \(line 1\)"),
    ("velocity,e\n0.1,0.9\n0.2,0.8\n", r"2 collisions given: .* at least 4"),
])
def test_csv_errors_name_the_line_and_the_rule(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=message) as err:
        read_csv(path)
    assert str(err.value).startswith(path)


def test_csv_reads_columns_in_any_order_with_comments_and_extra_columns(tmp_path):
    path = write(tmp_path, "# made up\nrun,E,Velocity,sigma\n"
                           "a,0.95,0.01,0.01\nb,0.8,0.05,0.01\nc,0.6,0.1,0.02\nd,0,0.2,0.01\n")
    d = read_csv(path)
    assert d.velocity.tolist() == [0.01, 0.05, 0.1, 0.2]
    assert d.e.tolist() == [0.95, 0.8, 0.6, 0.0]
    assert d.sigma.tolist() == [0.01, 0.01, 0.02, 0.01]
    assert d.stuck.tolist() == [False, False, False, True]
    with pytest.raises(ValueError, match="cannot read the data file"):
        read_csv(str(tmp_path / "missing.csv"))


def test_cli_reports_csv_errors_on_stderr_with_exit_code_2(tmp_path, capsys):
    path = write(tmp_path, "velocity,e\n0.1,0.9\n0.2,x\n")
    code = cli.main(["calibrate", path, "--radius", "1.1e-3", "--density", "2000",
                     "--k1", "100"])
    err = capsys.readouterr().err
    assert code == 2
    assert "mesocontact calibrate: error:" in err and "line 3: e ('x') is not a number" in err


# ------------------------------------------------------------- CLI
def test_cli_json_plot_and_lammps_check_on_the_example_file(tmp_path, monkeypatch, capsys):
    """The README's command on examples/restitution_data.csv (made from eqs. 27-29 with
    eta = 6, beta = 0.5, v_p = 0.271754 m/s and 1% noise): the JSON's top-level k1 kp kc
    phi_f eta beta v_p recover those within 5%, the figure is written, the LAMMPS check of
    the printed line is within 2e-3 of the fit."""
    monkeypatch.chdir(tmp_path)
    data = os.path.join(ROOT, "examples", "restitution_data.csv")
    code = cli.main(["calibrate", data, "--radius", "1.1e-3", "--density", "2000", "--k1",
                     "100", "--rel-sigma", "0.01", "--plot", "--json", "--quiet"])
    out = capsys.readouterr().out.splitlines()
    assert code == 0
    d = json.loads(out[-1])
    eta, beta, vp = 6.0, 0.5, 0.271754
    for key, true in (("eta", eta), ("beta", beta), ("v_p", vp), ("k1", 100.0),
                      ("kp", 100.0 * (1 + eta)), ("kc", 100.0 * beta), ("phi_f", PHI_F)):
        assert d[key] == pytest.approx(true, rel=0.05), key
    assert d["degenerate"] is False and d["n"] == 40 and d["n_stuck"] == 4
    assert d["verify"]["max_diff_fit"] < 2e-3
    assert (tmp_path / "calibration.png").stat().st_size > 20_000
    line = next(x for x in out if x.startswith("pair_coeff * * "))
    k1, kp, kc, phi_f = (float(x) for x in line.split()[3:7])
    assert (kp, kc, phi_f) == pytest.approx((d["kp"], d["kc"], d["phi_f"]), rel=1e-5)
    # the same numbers through the Python API
    cal = mc.calibrate(*(lambda r: (r.velocity, r.e))(read_csv(data)), radius=1.1e-3,
                       density=2000.0, k1=100.0, sigma=relative_sigma(read_csv(data).e, 0.01))
    assert d["kp"] == cal.params.kp and d["kc"] == cal.params.kc


def test_cli_degenerate_data_exit_1_with_the_reasons(tmp_path, capsys):
    vp = v_p_of(4.0)
    v, e, _ = noisy_data(4.0, 1.0, "linear", vp, lo=0.002, hi=0.3)
    path = write(tmp_path, "velocity,e\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(v, e)))
    code = cli.main(["calibrate", path, "--radius", "1.1e-3", "--density", "2000", "--k1",
                     "100", "--json"])
    out = capsys.readouterr().out
    assert code == 1
    assert "NOT DETERMINED" in out and "WARNING: no collision at or above" in out
    assert json.loads(out.splitlines()[-1])["degenerate"] is True


def test_cli_wall_fit_is_checked_on_a_lammps_wall(tmp_path, capsys):
    """--wall: mr = m, a12 = 2a in the fit, and the check runs the fitted line on
    fix wall/gran/luding: within 0.03 of the true curve (eqs. 27-29), 2e-3 of the fit.
    Three decades up to chi = 5: with a12 = 2a, chi = 10 would press the wall 0.65 a
    deep (eq. 23b), beyond what the model is meant for (LAMMPS warns above a/2)."""
    m = 4.0 / 3.0 * math.pi * REFERENCE_RADIUS**3 * REFERENCE_DENSITY
    vp = v_p_of(4.0, mr=m, a12=2 * REFERENCE_RADIUS)
    v, e, e_true = noisy_data(4.0, 1.0, "linear", vp, lo=0.005, hi=5.0)
    path = write(tmp_path, "velocity,e\n" + "".join(f"{a:.17g},{b:.17g}\n" for a, b in zip(v, e)))
    code = cli.main(["calibrate", path, "--radius", "1.1e-3", "--density", "2000", "--k1",
                     "100", "--wall", "--verify", "--json", "--quiet", "--rel-sigma", "0.01"])
    out = capsys.readouterr().out
    assert code == 0
    assert "fix wall/gran/luding" in out
    d = json.loads(out.splitlines()[-1])
    assert d["wall"] is True
    assert d["phi_f"] == pytest.approx(PHI_F, rel=0.05)
    assert d["v_p"] == pytest.approx(vp, rel=0.05)
    assert np.max(np.abs(np.array(d["verify"]["e"]) - e_true)) < 0.03
    assert d["verify"]["max_diff_fit"] < 2e-3


def test_cli_requires_radius_density_and_k1(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["calibrate", write(tmp_path, GOOD), "--radius", "1e-3", "--density", "2000"])
    assert exit_.value.code == 2
    assert "--k1" in capsys.readouterr().err


def test_example_data_file_says_it_is_synthetic():
    with open(os.path.join(ROOT, "examples", "restitution_data.csv")) as fh:
        head = fh.read(2000)
    assert "Synthetic" in head and "NOT a measurement" in head
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = read_csv(os.path.join(ROOT, "examples", "restitution_data.csv"))
    assert len(d) == 40 and d.velocity.max() / d.velocity.min() == pytest.approx(1000.0)


def test_figure_data_has_what_the_plot_draws():
    eta, beta = 4.0, 1.0
    vp = v_p_of(eta)
    v, e, _ = noisy_data(eta, beta, "linear", vp)
    cal = fit(v, e)
    d = calibration.figure_data(cal)
    assert d["window"] == cal.window and d["check"] is None
    np.testing.assert_allclose(d["fit_at_data"], cal.curve(v))
    assert "pair_coeff * *" in d["text"]
