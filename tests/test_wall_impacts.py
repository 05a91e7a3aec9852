"""A grain hitting a plane wall head-on, ``mesocontact.impact(..., wall=True)``, in every engine.

The wall is a partner of infinite mass and radius (docs/model.md sec. 11), so the
collision is the paper's head-on impact with

    mr = m (the grain's mass),   a12 = 2 a,   v_p = sqrt(k1/m) kp/(kp - k1) phi_f 2a   (eq. 13)

and every closed form of sec. 9 holds with these (eqs. 27-29 for e_n, 31 and 35 for
the sticking window, 17-20 for pull-in, pull-off and low-speed sticking).  The
expected numbers are written out here from those equations (conftest.closed_form_en
is eqs. 27-29) and from mesocontact.theory, never read back from the engines.

Engines: ``lammps`` (``fix wall/gran/luding``), ``reference`` (the NumPy engine's
PlaneWall) and ``exact`` (the event-driven solver with a12 = 2a, mr = m).

Tolerances:
- fa = 0: 1e-4 at dt = t_c(kp)/1000 (the acceptance of this feature).  Velocity
  Verlet's error is O(dt^2); measured |e - eqs. 27/28| <= 9e-7 in LAMMPS, 4e-7 in the
  reference engine (at its chi), 7e-16 for the exact solver.
- with adhesion the closed forms are not exact: they neglect the constant pull -fa
  inside the contact (eq. 16b is built from eqs. 27-29 for fa -> 0), which moves e
  by O(fa/(k1 dmax)), measured 2.6e-4 at chi = 0.34 and 2.2e-4 at v = 1e-3 m/s (more
  than the 1e-4 budget).  So the exact solver, which integrates the full law
  piecewise in closed form, is the reference at 1e-4.  The time-stepping error with
  jump-in is O(dt), not O(dt^2): the pull -fa switches on at the first step inside
  contact, so the onset is resolved only to one step, an energy error of about
  fa v dt, i.e. a change of e of order fa dt / (m v) (2e-5 at v = 1e-3 m/s; measured
  1.0e-5 in both engines, 6e-7 or less at the faster impacts and with reversible
  adhesion, whose force is continuous at contact).
"""

import json
import math

import numpy as np
import pytest

from conftest import REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_RADIUS, closed_form_en
from mesocontact import Params, cli, impact, theory

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat

A, RHO, M = REFERENCE_RADIUS, REFERENCE_DENSITY, REFERENCE_MASS
K1, KP, KC, PHI_F = 100.0, 500.0, 100.0, 0.05
ETA, BETA = (KP - K1) / K1, KC / K1                    # eqs. 25a, 25b: 4, 1
A12 = 2.0 * A                                          # sec. 11: a plane wall
DELTA_P = KP / (KP - K1) * PHI_F * A12                 # eqs. 11, 12: 1.375e-4 m
V_P = math.sqrt(K1 / M) * DELTA_P                      # eq. 13 with mr = m: 0.4118 m/s
DT = math.pi * math.sqrt(M / KP) / 1000.0              # t_c(kp)/1000 with mr = m
FA = 5e-7                                              # N, the paper's Fig. 5
V_FA = FA / math.sqrt(M * KC)                          # eq. 20 with mr = m, kca = kc
ENGINES = ("lammps", "reference", "exact")
TOL = 1e-4
# The reference engine takes ~2 s for the ~4500 steps of one impact at t_c/1000 (LAMMPS
# ~0.1 s), so it runs a few cases of each check: the rest follows from
# test_lammps_and_reference_wall_impacts_agree_to_round_off.

REFERENCE = Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F)
C1, C2 = theory.chi_c1(ETA, BETA), theory.chi_c2(ETA, BETA)     # eqs. 31, 35: 0.5, 1.1547


def cases(values, reference):
    """(value, engine) for lammps and exact at every value, the reference engine at some."""
    return ([(x, e) for x in values for e in ("lammps", "exact")]
            + [(x, "reference") for x in reference])


def wall_impact(params, velocity, engine, **kw):
    return impact(params, A, RHO, velocity, engine=engine, wall=True,
                  dt=None if engine == "exact" else DT, **kw)


def test_wall_geometry_numbers_are_those_of_docs_model_sec_9_7():
    """The derived numbers docs/model.md sec. 9.7 prints for the grain on a plane wall."""
    assert DELTA_P == pytest.approx(1.375e-4, rel=1e-12)
    assert V_P == pytest.approx(0.4118, abs=1e-4)
    assert V_FA == pytest.approx(1.50e-5, abs=1e-7)
    assert REFERENCE.v_p(M, A12) == pytest.approx(V_P, rel=1e-12)


# chi below the plastic limit and below the window, inside the window at both ends,
# above the window, and far above the limit
CHIS = [0.1, 0.34, 0.9 * C1, 1.1 * C1, 0.95 * C2, 1.05 * C2, 3.0]


@pytest.mark.parametrize("chi, engine", cases(CHIS, [0.34, 0.95 * C2, 3.0]))
def test_wall_impact_restitution_follows_eqs27_28_and_sticks_in_window_31_35(engine, chi):
    """e = e_n of eqs. 27-29 with chi = v/v_p(m, 2a); e = 0 exactly for chi_c1 <= chi <= chi_c2."""
    r = wall_impact(REFERENCE, chi * V_P, engine)
    expected = closed_form_en(ETA, BETA, chi)
    assert r.partner == "wall"
    assert r.chi == pytest.approx(chi, rel=1e-12)
    inside = C1 <= chi <= C2
    assert (expected == 0.0) == inside
    assert r.stuck == inside
    if inside:
        assert r.e == 0.0 and r.e_n == 0.0
    else:
        assert abs(r.e - expected) <= TOL, (r.e, expected)
        assert float(theory.restitution(ETA, BETA, chi)) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize("chi, engine", cases([0.34, 1.37], []))
def test_wall_impact_largest_overlap_is_eq21a_below_limit_and_energy_balance_above(engine, chi):
    """dmax = v sqrt(m/k1) = chi delta_p for chi < 1 (eq. 21a); above the limit the
    loading on kp (eq. 23b) gives theory.max_overlap.  LAMMPS
    samples dmax at the steps, O(dt^2) from the peak: measured 2.5e-7 relative."""
    r = wall_impact(REFERENCE, chi * V_P, engine)
    expected = (chi * V_P * math.sqrt(M / K1) if chi < 1.0
                else float(theory.max_overlap(ETA, chi)) * DELTA_P)
    assert r.dmax == pytest.approx(expected, rel=1e-5)
    assert (r.dmax > DELTA_P) == (chi > 1.0)


SQRT = Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F, unloading="sqrt")


@pytest.mark.parametrize("chi, engine", cases([0.1, 0.35, 2.0], [0.35]))
def test_wall_impact_with_sqrt_unloading_follows_eq42(engine, chi):
    """eta chi -> eta sqrt(chi) (eq. 42): the window opens at chi_c1 = ((1+beta)/(beta eta))^2
    = 0.25, so chi = 0.35 sticks here although it rebounds with linear unloading."""
    assert theory.chi_c1(ETA, BETA, "sqrt") == pytest.approx(0.25, rel=1e-12)
    r = wall_impact(SQRT, chi * V_P, engine)
    expected = closed_form_en(ETA, BETA, chi, "sqrt")
    assert r.stuck == (expected == 0.0)
    assert abs(r.e - expected) <= TOL, (r.e, expected)
    if chi == 0.35:
        assert r.stuck and closed_form_en(ETA, BETA, chi) > 0.1


JUMPIN = Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F, adhesion="jumpin", fa=FA)
REVERSIBLE = Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F, adhesion="reversible", fa=FA)


@pytest.mark.parametrize("params, velocity, engine", [
    (p, v, "lammps") for p in (JUMPIN, REVERSIBLE) for v in (1e-3, 0.34 * V_P, 1.37 * V_P)
] + [(JUMPIN, 1e-3, "reference")], ids=lambda x: getattr(x, "adhesion", None))
def test_adhesive_wall_impact_matches_the_exact_solver(params, velocity, engine):
    """With fa > 0 the exact solver (a12 = 2a, mr = m) is the reference (module docstring);
    the closed forms (eq. 16b) are met only to O(fa/(k1 dmax)), here to 1e-3."""
    r = wall_impact(params, velocity, engine)
    ex = wall_impact(params, velocity, "exact")
    assert not r.stuck and not ex.stuck
    assert abs(r.e - ex.e) <= TOL, (r.e, ex.e)
    assert abs(r.e_n - ex.e_n) <= TOL, (r.e_n, ex.e_n)
    assert abs(ex.e - float(theory.restitution_total(params, A12, M, velocity))) <= 1e-3


def test_reversible_pull_in_sets_chi_by_eq17_with_mr_m():
    """v_i = v sqrt(1 + fa^2/(kca m v^2)) (eq. 17b, kca = kc); chi = v_i / v_p(m, 2a)."""
    v = 0.5 * V_FA
    r = wall_impact(REVERSIBLE, v, "exact")
    assert r.chi == pytest.approx(math.sqrt(v * v + FA**2 / (KC * M)) / V_P, rel=1e-12)
    assert r.chi > 2.2 * v / V_P            # the ramp more than doubles the impact speed


@pytest.mark.parametrize("engine", ["lammps", "exact"])
def test_jumpin_grain_stays_on_the_wall_below_eq20_threshold(engine):
    """Eq. 20 with mr = m: a grain leaving contact slower than v_f^a = fa/sqrt(m kca)
    cannot escape the adhesion range; at half that speed it stays (e = 0)."""
    r = wall_impact(JUMPIN, 0.5 * V_FA, engine)
    assert r.stuck and r.e == 0.0
    assert r.e_n > 0.99          # it did leave contact (eq. 27 at chi ~ 1e-5) ...
    assert r.e_n * 0.5 * V_FA < V_FA  # ... below v_f^a, so eq. 20 binds it


@pytest.mark.parametrize("engine", ENGINES)
def test_jumpin_pull_off_from_a_wall_is_eq19_with_mr_m(engine):
    """Between v_f^a(m) = 1.50e-5 and v_f^a(m/2) = 2.12e-5 m/s (eq. 20) the grain escapes
    the wall although it would stay bound to an equal free grain.  The pull-off
    factor is eq. 19b with mr = m, eps_o = sqrt(1 - fa^2/(kca m v_f^2)), v_f = e_n v
    (jump-in: eps_i = 1, eq. 17): checked on the engine's own e_n, so the O(dt) error of
    the jump at contact (which is in e_n) cancels; what is left is the smooth ramp
    outside contact, O(dt^2): measured |e - eps_o e_n| = 4e-7."""
    v = 1.8e-5
    assert V_FA < 0.99 * v < FA / math.sqrt(M / 2 * KC)
    r = wall_impact(JUMPIN, v, engine)
    assert not r.stuck
    eps_o = math.sqrt(1.0 - FA**2 / (KC * M * (r.e_n * v) ** 2))
    assert r.e == pytest.approx(eps_o * r.e_n, abs=1e-5)
    assert float(theory.pull_off(FA, KC, M, r.e_n * v)) == pytest.approx(eps_o, rel=1e-12)


@pytest.mark.parametrize("params, chi", [
    (REFERENCE, 0.34),
    (Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F, damping=2e-3, adhesion="jumpin", fa=FA), 1.37),
    # sticks (sqrt window 0.25..1.15): the bound grain's k2 oscillation is in the record
    (Params(k1=K1, kp=KP, kc=KC, phi_f=PHI_F, unloading="sqrt", adhesion="reversible",
            fa=FA), 0.5),
], ids=["plain", "damped-jumpin", "sqrt-reversible-sticking"])
def test_lammps_and_reference_wall_impacts_agree_to_round_off(params, chi):
    """Same start, same dt: fix wall/gran/luding and the reference PlaneWall give the
    same per-step overlap, speed, force and energy (docs/model.md sec. 8, 11), to
    1e-12 of each quantity's scale over 4474 steps (measured <= 5e-15: round-off)."""
    v = chi * V_P
    lam = wall_impact(params, v, "lammps", record=True)
    ref = wall_impact(params, v, "reference", record=True)
    assert lam.steps == ref.steps and lam.stuck == ref.stuck
    assert lam.stuck == (chi == 0.5)
    assert abs(lam.e - ref.e) <= 1e-12 and abs(lam.e_n - ref.e_n) <= 1e-12
    scales = dict(delta=DELTA_P, vn=v, fn=K1 * DELTA_P, pe=M * v * v)
    for key, scale in scales.items():
        diff = np.max(np.abs(lam.series[key] - ref.series[key]))
        assert diff <= 1e-12 * scale, (key, diff / scale)


@pytest.mark.parametrize("chi", [0.34, 1.37])
def test_wall_impact_is_the_limit_of_a_frozen_grain_of_radius_1e4_a(chi):
    """A frozen grain of radius R = 1e4 a has a12 = 2a R/(a + R) = 2a (1 - a/R + ...), so
    the same approach speed hits it at chi (1 + a/R): e differs from the wall's by
    -(de/dchi) chi a/R, with |chi de/dchi| = 0.55 (chi = 0.34) and 1.32 (chi = 1.37)
    from eqs. 27, 28.  Measured e_wall - e_frozen = +5.5e-5 and -1.32e-4 (LAMMPS), within
    2 a/R, and equal to the closed forms' difference at the two chi to 1e-6 (both
    impacts carry the same O(dt^2) error, measured 4e-7)."""
    ratio = 1e4
    v = chi * V_P
    wall = wall_impact(REFERENCE, v, "lammps")
    frozen = impact(REFERENCE, A, RHO, v, engine="lammps", dt=DT, radius2=ratio * A,
                    frozen=True)
    assert frozen.partner == "frozen grain"
    chi_frozen = v / REFERENCE.v_p(M, 2.0 * A * ratio / (1.0 + ratio))
    assert frozen.chi == pytest.approx(chi_frozen, rel=1e-12)
    diff = wall.e - frozen.e
    assert abs(diff) <= 2.0 / ratio
    predicted = closed_form_en(ETA, BETA, chi) - closed_form_en(ETA, BETA, chi_frozen)
    assert diff == pytest.approx(predicted, abs=1e-6)


@pytest.mark.parametrize("kw", [dict(radius2=A), dict(density2=RHO), dict(frozen=True)])
def test_wall_with_a_second_grain_is_an_error_naming_the_argument(kw):
    (name, value), = kw.items()
    with pytest.raises(ValueError, match=f"wall=True.*{name}={value!r}"):
        impact(REFERENCE, A, RHO, 0.1, engine="exact", wall=True, **kw)


# ----------------------------------------------------------------- the command line
def run(argv, capsys):
    code = cli.main(argv)
    out = capsys.readouterr()
    lines = out.out.splitlines()
    return code, lines, (json.loads(lines[-1]) if "--json" in argv and code == 0 else None), out.err


def test_cli_impact_wall_json_has_the_grain_keys_and_eq27_result(capsys):
    """``impact --wall --json``: the same keys as a two-grain impact; mr = m, a12 = 2a;
    e within 1e-4 of eq. 27 at dt = t_c/1000."""
    args = ["impact", "--chi", "0.34", "--steps-per-tc", "1000", "--json"]
    code, lines, wall, _ = run(args + ["--wall"], capsys)
    assert code == 0
    _, _, grains, _ = run(args, capsys)
    assert sorted(wall) == sorted(grains)
    assert wall["partner"] == "wall" and grains["partner"] == "grain"
    assert wall["mr"] == pytest.approx(M, rel=1e-12)
    assert wall["a12"] == pytest.approx(A12, rel=1e-12)
    assert wall["v_inf"] == pytest.approx(0.34 * V_P, rel=1e-12)
    assert wall["dt"] == pytest.approx(DT, rel=1e-12)
    assert abs(wall["e"] - closed_form_en(ETA, BETA, 0.34)) <= TOL
    assert any("plane wall" in line for line in lines)


def test_cli_impact_wall_with_a_second_grain_is_a_message(capsys):
    code, _, _, err = run(["impact", "--chi", "0.3", "--wall", "--radius2", "1e-3"], capsys)
    assert code == 2
    assert "radius2" in err and "wall" in err


def test_cli_sweep_wall_sticks_inside_the_window_and_follows_eq27_28(tmp_path, monkeypatch,
                                                                      capsys):
    monkeypatch.chdir(tmp_path)
    code, _, data, _ = run(["sweep", "--wall", "--chi", "0.2", "3", "--points", "5",
                            "--steps-per-tc", "1000", "--json", "--quiet"], capsys)
    assert code == 0 and (tmp_path / "sweep.png").exists()
    assert data["partner"] == "wall" and data["mr"] == pytest.approx(M, rel=1e-12)
    assert any(row["stuck"] for row in data["table"])
    for row in data["table"]:
        expected = closed_form_en(ETA, BETA, row["chi"])
        assert row["stuck"] == (C1 <= row["chi"] <= C2)
        assert abs(row["e_n"] - expected) <= TOL


def test_cli_substrate_wall_deposits_below_eq20_threshold_with_mr_m(tmp_path, monkeypatch,
                                                                     capsys):
    """A flat substrate: v_f^a = fa/sqrt(m kc) (eq. 20), window chi_c1..chi_c2 times
    v_p(m, 2a) (eqs. 13, 31, 35), both sticking regimes seen."""
    monkeypatch.chdir(tmp_path)
    code, _, data, _ = run(["substrate", "--wall", "--points", "10", "--steps-per-tc", "100",
                            "--json", "--quiet"], capsys)
    assert code == 0
    assert data["partner"] == "wall"
    assert data["v_fa"] == pytest.approx(V_FA, rel=1e-12)
    assert data["v_window"] == pytest.approx([C1 * V_P, C2 * V_P], rel=1e-12)
    assert sorted(data["regime_kinds"]) == ["adhesion", "plastic window"]
    code, _, _, err = run(["substrate", "--wall", "--ratio", "20"], capsys)
    assert code == 2 and "--ratio" in err
