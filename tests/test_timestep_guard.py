"""The time-step guard of the Python entry points (docs/model.md secs. 14.1, 14.3, 14.4).

Sources the numbers are checked against, none of them the guard itself:

* the LAMMPS time-step check, read from LAMMPS's own log (t_min of sec. 14.1);
* the stability of velocity Verlet derived here from the update of sec. 8: the
  half-step velocity u_n = v_{n+1/2} and the position follow
  ``u_n = (1 - c dt) u_{n-1} - w^2 dt x_n``, ``x_{n+1} = x_n + dt u_n`` on a
  branch of stiffness k, damping gamma, effective mass m (w^2 = k/m,
  c = gamma/m); the spectral radius of that 2 x 2 map, computed with numpy,
  must cross 1 at ``Params.stable_dt``;
* the reference engine run just below and just above the limit (the guard
  switched off by monkeypatching to look past it): below, a grain resting on a
  wall under gravity keeps its initial amplitude; above, it blows up.

Then every entry point warns (TimestepWarning, once per call) above t_min/20
and refuses (ValueError naming the limit, the branch and the recommended dt) at
or beyond the stability limit; the issue's two examples (``--steps-per-tc 0.25``
and ``dt = 4 t_c``, which gave e = 90.8 and 91.5) are refused.

Reference set, two grains: mr = 5.575e-6 kg, t_min = t_c(kp) = 3.3174e-4 s, the
advised step t_min/20 = 1.6587e-5 s, the recommended t_min/50 = 6.6348e-6 s and
the stability limit 2 sqrt(mr/kp) = 2.1119e-4 s.
"""

import math
import re
import subprocess
import warnings

import numpy as np
import pytest

from conftest import REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_MR, REFERENCE_RADIUS, venv_command
from mesocontact import Params, impact
from mesocontact.engines import reference as reference_module
from mesocontact.engines.lammps import LammpsWarning
from mesocontact.engines.reference import ReferenceEngine
from mesocontact.engines.walls import PlaneWall
from mesocontact.timestep import TimestepWarning

A, RHO, M, MR = REFERENCE_RADIUS, REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_MR
REF = Params.reference()
TC_KP = math.pi * math.sqrt(MR / REF.kp)           # 3.3174e-4 s: t_min of two grains
TC_K1 = math.pi * math.sqrt(MR / REF.k1)           # the issue's t_c
STABLE = 2.0 * math.sqrt(MR / REF.kp)              # omega dt < 2 on kp: 2.1119e-4 s
G = 9.81


def v_chi(chi, mr=MR, a12=A):
    return chi * REF.v_p(mr, a12)


def spectral_radius(k, gamma, m, dt):
    """|largest eigenvalue| of one velocity-Verlet step on (x_n, u_{n-1}) (module doc)."""
    w2, c = k / m, gamma / m
    step = np.array([[1.0 - w2 * dt * dt, dt * (1.0 - c * dt)],
                     [-w2 * dt, 1.0 - c * dt]])
    return float(np.max(np.abs(np.linalg.eigvals(step))))


def timestep_warnings(record):
    return [w for w in record if issubclass(w.category, TimestepWarning)]


def lammps_timestep_warnings(record):
    return [w for w in record if issubclass(w.category, LammpsWarning)
            and "timestep" in str(w.message)]


# ------------------------------------------------------------- the rule itself
def test_shortest_time_and_recommended_dt_are_the_closed_forms_of_sec_14_1():
    """t_min = min(pi sqrt(mr/max(kp, kc, kca)), pi mr/gamma_n, pi sqrt(m_t/kt),
    pi m_t/gamma_t), m_t = mr/3.5; recommended = t_min/50.  Written out here for
    one set where each term in turn is the shortest."""
    mr = MR
    cases = [
        (REF, math.pi * math.sqrt(mr / 500.0)),
        (Params.reference(kc=900.0), math.pi * math.sqrt(mr / 900.0)),
        (Params.reference(adhesion="reversible", fa=1e-4, kca=2000.0),
         math.pi * math.sqrt(mr / 2000.0)),
        (Params.reference(damping=1.0), math.pi * mr / 1.0),
        (Params.reference(kt=400.0, mu=0.5, gamma_t=0.0), math.pi * math.sqrt(mr / 3.5 / 400.0)),
        (Params.reference(kt=100.0, mu=0.5, gamma_t=0.5), math.pi * mr / 3.5 / 0.5),
    ]
    for p, t in cases:
        assert p.shortest_time(mr) == pytest.approx(t, rel=1e-14), p
        assert p.recommended_dt(mr) == pytest.approx(t / 50.0, rel=1e-14)
    arr = REF.shortest_time(np.array([mr, 4.0 * mr]))
    assert arr == pytest.approx([TC_KP, 2.0 * TC_KP], rel=1e-14)


@pytest.mark.parametrize("gamma_over_critical", [0.0, 0.1, 0.5, 1.0, 5.0])
@pytest.mark.parametrize("k", [100.0, 500.0, 5e4])
def test_stable_dt_is_where_the_verlet_step_stops_contracting(k, gamma_over_critical):
    """Params.stable_dt = 4/(c + sqrt(c^2 + 4 w^2)) for an elastic contact (kp = k1
    = k) with damping gamma: the spectral radius of the step (module doc) is <= 1 at
    0.999 of it and > 1 at 1.001 of it, also where the naive bound min(2/w, 2/c)
    is wrong (gamma = critical: 2 sqrt(mr k); at 5x critical dt_s = 0.995 (2/c))."""
    gamma = gamma_over_critical * 2.0 * math.sqrt(MR * k)
    p = Params(k1=k, kp=k, kc=0.0, phi_f=0.05, damping=gamma)
    dt_s = p.stable_dt(MR)
    assert spectral_radius(k, gamma, MR, 0.999 * dt_s) <= 1.0 + 1e-12
    assert spectral_radius(k, gamma, MR, 1.001 * dt_s) > 1.0 + 1e-5
    if gamma == 0.0:
        assert dt_s == pytest.approx(2.0 * math.sqrt(MR / k), rel=1e-14)


def test_stiffest_oscillating_branch_sets_the_limit_not_the_tensile_ramps():
    """Normal kp (k1 <= k2 <= kp), tangential kt on m_t = mr/3.5; kc and kca (negative
    slopes) change the advised step but not the stability limit (see the engine
    test below)."""
    assert REF.stable_dt(MR) == pytest.approx(STABLE, rel=1e-14)
    for p in (Params.reference(kc=1e4),
              Params.reference(adhesion="reversible", fa=1e-4, kca=1e4)):
        assert p.stable_dt(MR) == pytest.approx(STABLE, rel=1e-14)
        assert p.shortest_time(MR) == pytest.approx(math.pi * math.sqrt(MR / 1e4), rel=1e-14)
    fr = Params.reference(kt=1000.0, mu=0.5, gamma_t=0.0)
    assert fr.stable_dt(MR) == pytest.approx(2.0 * math.sqrt(MR / 3.5 / 1000.0), rel=1e-14)
    # and the limit is never below t_min/pi, i.e. 6.4 advised steps (params.stable_dt)
    for p in (REF, fr, Params.reference(damping=1.0), Params.reference(kc=1e4),
              Params.reference(kt=100.0, mu=0.5, gamma_t=0.5)):
        assert p.stable_dt(MR) >= p.shortest_time(MR) / math.pi


def test_rolling_and_twisting_springs_enter_the_rule():
    """Rolling and twisting resistance (docs/model.md sec. 12): the terms
    pi sqrt(0.4 mr/k) and pi 0.4 mr/gamma (as the C++ check) and the limits
    4/(c + sqrt(c^2 + 4 w^2)) on m = 0.4 mr enter.  The tangential spring
    (kt = 10 N/m, undamped) is soft enough to set neither."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, kt=10.0, mu=0.5, gamma_t=0.0,
               kr=2000.0, mu_r=0.1, gamma_r=0.0, ko=100.0, mu_o=0.1, gamma_o=1.0)
    m_r = 0.4 * MR
    assert math.pi * math.sqrt(MR / 3.5 / 10.0) > TC_KP     # the tangential spring is slow
    assert p.shortest_time(MR) == pytest.approx(
        min(TC_KP, math.pi * math.sqrt(m_r / 2000.0), math.pi * m_r / 1.0), rel=1e-14)
    c = 1.0 / m_r
    assert p.stable_dt(MR) == pytest.approx(
        min(2.0 * math.sqrt(m_r / 2000.0), 4.0 / (c + math.sqrt(c * c + 4 * 100.0 / m_r))),
        rel=1e-14)


# --------------------------------------------- the reference engine past the limit
def _resting_grain(p, frac, steps=400, vx=0.0):
    """A grain on a wall under gravity, started 5 % of the static overlap m g/k1 below
    it (and sliding at vx with friction), run at frac * stable_dt(m) with the guard
    off.  Returns (max normal deviation / initial one, max |vx| / vx or 0)."""
    d_eq = M * G / p.k1
    eng = ReferenceEngine([[0.0, 0.0, A - 1.05 * d_eq]], [[vx, 0.0, 0.0]], [A], [M], REF,
                          frac * p.stable_dt(M), walls=[PlaneWall(p, 2, 0.0)],
                          gravity=[0.0, 0.0, -G])
    dev, vmax = 0.0, 0.0
    for _ in range(steps):
        eng.step()
        dev = max(dev, abs(A - eng.x[0, 2] - d_eq) / (0.05 * d_eq))
        vmax = max(vmax, abs(eng.v[0, 0]))
    return dev, (vmax / vx if vx else 0.0)


@pytest.fixture
def no_guard(monkeypatch):
    monkeypatch.setattr(reference_module, "check_time_step", lambda *a, **k: False)


def test_below_the_limit_a_resting_grain_stays_put_above_it_it_blows_up(no_guard):
    """Elastic (kp = k1 = 500 N/m) normal contact with a wall (mr = m): at 0.98 dt_s
    the deviation never exceeds its start (velocity Verlet conserves a modified
    energy; measured 1.0000); at 1.02 dt_s it grows by the spectral radius 1.3 per
    step: over 1e4 times the start within 400 steps (measured 2.3e5, the grain
    leaves the wall).  With damping c = w the limit is 1.24/w, not 2/w: 0.98 of it
    decays, 1.02 of it grows (measured 0.27 and 37 of the start)."""
    el = Params(k1=500.0, kp=500.0, kc=0.0, phi_f=0.05)
    assert _resting_grain(el, 0.98)[0] <= 1.0 + 1e-9
    assert _resting_grain(el, 1.02)[0] > 1e4
    damped = Params(k1=500.0, kp=500.0, kc=0.0, phi_f=0.05, damping=math.sqrt(500.0 * M))
    assert damped.stable_dt(M) == pytest.approx(4.0 / (1.0 + math.sqrt(5.0)) * math.sqrt(M / 500.0))
    assert _resting_grain(damped, 0.98)[0] <= 1.0
    assert _resting_grain(damped, 1.02)[0] > 10.0


def test_tangential_spring_on_the_tangential_mass_has_its_own_limit(no_guard):
    """kt = 1000 N/m (3.5 kt > kp, so the tangential branch is the stiffest) with
    mu = 1000 (no sliding): the slip oscillation, mass m/3.5 against a wall
    (rolling included), keeps its amplitude at 0.98 dt_s (measured 1.0000) and grows
    at 1.02 dt_s (measured 930x within 400 steps)."""
    p = Params(k1=500.0, kp=500.0, kc=0.0, phi_f=0.05, kt=1000.0, mu=1000.0, gamma_t=0.0)
    assert p.stable_dt(M) == pytest.approx(2.0 * math.sqrt(M / 3.5 / 1000.0), rel=1e-14)
    assert _resting_grain(p, 0.98, vx=1e-4)[1] <= 1.0 + 1e-6
    assert _resting_grain(p, 1.02, vx=1e-4)[1] > 100.0


@pytest.mark.parametrize("adhesion", [None, dict(adhesion="reversible", fa=5e-5, kca=1e4)])
@pytest.mark.parametrize("chi", [0.05, 0.5])
def test_stiff_tensile_and_adhesive_ramps_do_not_blow_up_below_the_kp_limit(
        adhesion, chi):
    """kc = 1e4 N/m = 20 kp (and kca = 1e4 N/m): dt = 0.99 dt_s(kp) is 4.4 times
    2 sqrt(mr/kc), yet over 30 t_c(k1) the impact (sticking at chi = 0.5) keeps
    ke + pe below its start (measured max 1.036 without adhesion at chi = 0.05,
    1.000 otherwise) plus
    (w_p dt)^2 / 4 = 0.98 of it, the energy error velocity Verlet allows on a
    stable branch (test_stability.py): the negative slopes set no stability limit."""
    from mesocontact.scenes.collisions.sweeps import Grains, trajectory

    p = Params(k1=100.0, kp=500.0, kc=1e4, phi_f=0.05, **(adhesion or {}))
    dt = 0.99 * p.stable_dt(MR)
    assert dt > 4.0 * 2.0 * math.sqrt(MR / 1e4)
    with pytest.warns(TimestepWarning):
        tr = trajectory(p, Grains(), v_chi(chi), engine="reference", dt=dt,
                        duration=30 * TC_K1)
    e = tr["ke"] + tr["pe"]
    assert np.all(np.isfinite(e))
    w_dt = math.sqrt(p.kp / MR) * dt
    assert e.max() <= e[0] * (1.0 + w_dt**2 / 4.0)


# ------------------------------------------------------------------ impact
@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_impact_warns_once_above_the_advised_step_and_lammps_does_not_repeat_it(
        engine, tmp_path):
    """dt = 1.5 t_min/20 = 2.488e-5 s: one TimestepWarning naming dt, t_min =
    3.3174e-4 s, the advised 1.6587e-5 s, the recommended 6.63481e-6 s and the limit
    2.11192e-4 s; LAMMPS's own warning (same rule: its log has it once, with the same
    t_min) is not passed on again."""
    log = tmp_path / "log.lammps"
    with pytest.warns(TimestepWarning) as rec:
        r = impact(REF, A, RHO, v_chi(0.34), engine=engine, dt=1.5 * TC_KP / 20,
                   log=str(log))
    assert math.isfinite(r.e)
    (w,) = timestep_warnings(rec)
    text = str(w.message)
    assert text.startswith("impact: dt = 2.48805e-05 exceeds 1/20 of the shortest contact "
                           "time 0.00033174 ")
    for number in ("1.6587e-05", "6.63481e-06", "0.000211192", "kp = 500", "5.57528e-06"):
        assert number in text
    assert w.filename == __file__                  # attributed to the caller
    assert not lammps_timestep_warnings(rec)
    if engine == "lammps":
        found = re.findall(r"WARNING: pair gran/luding: timestep (\S+) exceeds 1/20 of the "
                           r"shortest contact time (\S+)", log.read_text())
        assert len(found) == 1
        assert float(found[0][1]) == pytest.approx(REF.shortest_time(MR), rel=1e-5)


@pytest.mark.parametrize("engine", ["lammps", "reference"])
@pytest.mark.parametrize("where", ["grain", "frozen", "wall"])
def test_impact_refuses_a_step_beyond_the_stability_limit(engine, where):
    """At 1.01 dt_s: a ValueError stating the limit, the branch and the recommended
    dt, before anything runs; mr = m/2 for two grains (dt_s = 2.11192e-4 s), m for a
    frozen partner or a wall (dt_s = 2.98671e-4 s, sec. 11); at 0.99 dt_s the impact
    runs with a warning and gives a finite e below 1 + (w dt)^2/4 (test_stability.py:
    the most velocity Verlet adds at the separation kink)."""
    mr = MR if where == "grain" else M
    kw = dict(frozen=True) if where == "frozen" else dict(wall=True) if where == "wall" else {}
    dt_s = 2.0 * math.sqrt(mr / REF.kp)
    a12 = A if where == "grain" else 2.0 * A
    with pytest.raises(ValueError, match=r"stability limit (\S+) of velocity Verlet") as err:
        impact(REF, A, RHO, v_chi(0.34, mr, a12), engine=engine, dt=1.01 * dt_s, **kw)
    text = str(err.value)
    assert f"{dt_s:.6g}" in text and "kp = 500" in text
    assert f"Use dt <= {REF.recommended_dt(mr):.6g}" in text
    with pytest.warns(TimestepWarning) as rec:
        r = impact(REF, A, RHO, v_chi(0.34, mr, a12), engine=engine, dt=0.99 * dt_s, **kw)
    assert len(timestep_warnings(rec)) == 1
    assert not lammps_timestep_warnings(rec)         # pair style and wall fix alike
    assert 0.0 <= r.e <= 1.0 + (0.99 * 2.0) ** 2 / 4.0
    assert math.isfinite(r.dmax)


@pytest.mark.parametrize("tc", [TC_KP, TC_K1])
@pytest.mark.parametrize("engine", ["lammps", "reference"])
def test_the_issues_dt_of_four_contact_times_is_refused(engine, tc):
    """The issue: impact(p, a, rho, v, dt=4 t_c) returned e = 91.5 with no word
    (measured before the guard at chi = 0.34: e = 90.8 with 4 t_c(kp) = 1.327e-3 s,
    e = 641 with 4 t_c(k1) = 2.967e-3 s; the limit is 2.112e-4 s)."""
    with pytest.raises(ValueError, match="stability limit 0.000211192"):
        impact(REF, A, RHO, v_chi(0.34), engine=engine, dt=4 * tc)


def test_the_exact_engine_has_no_time_step_to_check():
    with warnings.catch_warnings():
        warnings.simplefilter("error", TimestepWarning)
        r = impact(REF, A, RHO, v_chi(0.34), engine="exact", dt=4 * TC_K1)
    assert r.dt is None


def test_a_safe_step_is_silent_everywhere():
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        impact(REF, A, RHO, v_chi(0.34), engine="lammps", dt=0.99 * TC_KP / 20)
        impact(REF, A, RHO, v_chi(0.34), engine="reference")


# ----------------------------------------------------------- sweeps, scenes
def test_a_sweep_warns_once_and_refuses_before_its_first_impact():
    """Five impacts at 1.2 t_min/20: one warning for the call; beyond the limit the
    sweep stops with the ValueError."""
    from mesocontact.scenes.collisions.sweeps import Grains, restitution_sweep, trajectory

    with pytest.warns(TimestepWarning) as rec:
        s = restitution_sweep(REF, Grains(), chi=[0.1, 0.2, 0.34, 2.0, 4.0], engine="lammps",
                              steps_per_tc=20 / 1.2)
    assert np.all(np.isfinite(s["e"]))
    assert len(timestep_warnings(rec)) == 1
    assert str(timestep_warnings(rec)[0].message).startswith("restitution_sweep: dt = 1.99")
    assert not lammps_timestep_warnings(rec)
    with pytest.raises(ValueError, match="restitution_sweep: .* stability limit"):
        restitution_sweep(REF, Grains(), chi=[0.34], engine="reference", steps_per_tc=0.25)
    with pytest.warns(TimestepWarning) as rec:
        trajectory(REF, Grains(), v_chi(0.34), engine="lammps", steps_per_tc=10)
    assert len(timestep_warnings(rec)) == 1 and not lammps_timestep_warnings(rec)


def test_crosscheck_checks_before_lammps_and_forwards_lammps_warnings():
    """dt = 3 recommended = 0.06 t_min (impact scene): one TimestepWarning for the
    LAMMPS run and the reference engines together; 40 recommended = 0.8 t_min is
    beyond the limit (2/pi t_min = 0.64 t_min, undamped kp): refused.  A scene that
    starts with grains overlapping by 0.6 a makes LAMMPS warn about the deep
    overlap: that warning reaches Python (it was dropped before)."""
    from dataclasses import replace

    from mesocontact.scenes.crosschecks.crosscheck import crosscheck
    from mesocontact.scenes.crosschecks.crosscheck_scenes import impact_scene

    with pytest.warns(TimestepWarning) as rec:
        crosscheck("impact", steps=20, dt_factor=3.0, damping=0.0)
    assert len(timestep_warnings(rec)) == 1 and not lammps_timestep_warnings(rec)
    with pytest.raises(ValueError, match="crosscheck: .* stability limit"):
        crosscheck("impact", steps=20, dt_factor=40.0, damping=0.0)
    sc = impact_scene(chi=0.1, adhesion="none", damping=0.0)
    x = sc.x.copy()
    gap = sc.radius.sum() - 0.6 * sc.radius.min()      # overlap 0.6 of the smaller radius
    x[0, 0], x[1, 0] = -0.5 * gap, 0.5 * gap
    with pytest.warns(LammpsWarning, match="overlap exceeds half the smaller grain radius"):
        crosscheck(replace(sc, x=x), steps=3)


# ------------------------------------------------------------ reference engine
def test_reference_engine_checks_its_lightest_pairs_at_construction_and_on_dt():
    """Two grains of mass m (type 1) and one of 8 m (type 2): the lightest pair has
    mr = m/2 (dt_s = 2.11e-4 s); a grain of type 1 alone with a frozen grain has
    mr = m (2.99e-4 s), as LAMMPS checks them (docs/model.md sec. 14.1)."""
    x = np.array([[0.0, 0, 0], [3 * A, 0, 0], [9 * A, 0, 0]])
    v = np.zeros_like(x)
    masses = [M, M, 8 * M]
    with pytest.raises(ValueError, match=r"ReferenceEngine: .*0\.000211192.*\(type pair \(1, 1\)"):
        ReferenceEngine(x, v, [A] * 3, masses, REF, 1.01 * STABLE, types=[1, 1, 2])
    eng = ReferenceEngine(x, v, [A] * 3, masses, REF, REF.recommended_dt(MR), types=[1, 1, 2])
    with pytest.warns(TimestepWarning, match=r"ReferenceEngine: dt = 3\.3174e-05"):
        eng.dt = TC_KP / 10
    with pytest.raises(ValueError, match="stability limit"):
        eng.dt = STABLE
    assert eng.dt == pytest.approx(TC_KP / 10)      # a refused dt is not taken
    # one mobile grain of type 1 and a frozen one: mr = m, the limit sqrt(2) higher
    x2, r2 = x[:2], [A, A]
    with pytest.warns(TimestepWarning, match="type 1 on frozen type 2"):
        eng = ReferenceEngine(x2, v[:2], r2, [M, M], REF, 1.2 * STABLE, types=[1, 2],
                              frozen=[False, True])
    with pytest.raises(ValueError, match=r"0\.000298671"):
        eng.dt = 1.01 * math.sqrt(2.0) * STABLE
    # a wall has mr = m_i of the lightest grain, with its own coefficients
    stiff = Params(k1=100.0, kp=5e4, kc=0.0, phi_f=0.05)
    with pytest.raises(ValueError, match=r"walls\[0\].*kp = 50000"):
        ReferenceEngine(x[:1], v[:1], [A], [M], REF, 1.01 * 2.0 * math.sqrt(M / 5e4),
                        walls=[PlaneWall(stiff, 2, -2 * A)])


# ----------------------------------------------------------------- ASE
@pytest.mark.parametrize("backend", ["reference", "lammps"])
def test_ase_calculator_checks_the_dt_it_is_given(backend):
    """LudingCalculator(dt=...): checked for the two lightest Atoms at the first
    evaluation: a TimestepWarning above t_min/20, a ValueError beyond 2 sqrt(mr/kp)
    (2.11e-4 s for two reference grains); LAMMPS's own time-step warning is not
    repeated; without dt nothing is checked (the calculator cannot see the step)."""
    from ase import Atoms

    from mesocontact.ase import LudingCalculator

    def atoms(calc):
        at = Atoms("H2", positions=[[0, 0, 0], [2 * A - 1e-6, 0, 0]])
        at.set_array("radius", np.array([A, A]))
        at.set_masses([M, M])
        at.calc = calc
        return at

    with pytest.raises(ValueError, match="LudingCalculator: .* stability limit 0.000211192"):
        atoms(LudingCalculator(REF, backend=backend, dt=1.01 * STABLE)).get_forces()
    with pytest.warns(TimestepWarning) as rec:
        at = atoms(LudingCalculator(REF, backend=backend, dt=TC_KP / 10))
        at.get_forces()
        at.positions[1, 0] -= 1e-7
        at.get_forces()                         # a second step: no new warning
    assert len(timestep_warnings(rec)) == 1 and not lammps_timestep_warnings(rec)
    assert str(timestep_warnings(rec)[0].message).startswith("LudingCalculator: dt = 3.3174e-05")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        atoms(LudingCalculator(REF, backend=backend)).get_forces()
    with pytest.raises(ValueError, match="dt"):
        LudingCalculator(REF, backend=backend, dt=-1.0)


def test_ase_lammps_backend_forwards_lammps_warnings():
    """A deep overlap (0.6 a) in the LAMMPS backend: LAMMPS's warning reaches
    Python as a LammpsWarning (it was dropped: the backend had no log)."""
    from ase import Atoms

    from mesocontact.ase import LudingCalculator

    at = Atoms("H2", positions=[[0, 0, 0], [1.4 * A, 0, 0]])
    at.set_array("radius", np.array([A, A]))
    at.set_masses([M, M])
    at.calc = LudingCalculator(REF, backend="lammps")
    with pytest.warns(LammpsWarning, match="overlap exceeds half the smaller grain radius"):
        at.get_forces()
        at.positions[1, 0] -= 1e-8
        at.get_forces()


# ----------------------------------------------------------------- CLI
def cli(*args):
    out = subprocess.run([venv_command("mesocontact"), *args], capture_output=True, text=True,
                         timeout=300)
    return out.returncode, out.stdout, out.stderr


def test_cli_refuses_the_issues_steps_per_tc_of_a_quarter(tmp_path):
    """``mesocontact impact --chi 0.34 --steps-per-tc 0.25`` printed e = 90.8: now one
    line on stderr naming the limit, exit code 2, no traceback, no result."""
    code, out, err = cli("impact", "--chi", "0.34", "--steps-per-tc", "0.25")
    assert code == 2
    assert err.startswith("mesocontact impact: error: impact: dt = 0.00132696 is at or beyond "
                          "the stability limit 0.000211192 of velocity Verlet")
    assert "Use dt <= 6.63481e-06" in err
    assert "Traceback" not in err and "e     =" not in out
    code, out, err = cli("impact", "--chi", "0.34", "--dt", "1e-3", "--engine", "reference")
    assert code == 2 and "stability limit" in err and "Traceback" not in err


def test_cli_prints_the_warning_once_and_runs(tmp_path):
    """--steps-per-tc 10 (dt = t_c(kp)/10 = 3.3174e-5 s > t_min/20): the impact and
    its --plot trajectory run, and the warning is printed once, as one line."""
    code, out, err = cli("impact", "--chi", "0.34", "--steps-per-tc", "10", "--plot",
                         "--outdir", str(tmp_path))
    assert code == 0, err
    lines = [line for line in err.splitlines() if "warning" in line]
    assert lines == [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("mesocontact impact: warning: impact: dt = 3.3174e-05 exceeds "
                               "1/20 of the shortest contact time 0.00033174")
    assert "e     =" in out
