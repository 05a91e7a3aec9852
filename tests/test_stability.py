"""Numerical stability on stiff and extreme cases, LAMMPS and reference engines.

A matrix of two-grain collisions along the edges and corners of the parameter
space (not a Cartesian product): kp/k1 from 1 to 1e4, kc/k1 from 0 to 100,
chi = v_i/v_p from 1e-5 to 1e3, damping from 0 to 3x the critical damping of
the stiffest branch, adhesion from none to strong enough that every pair sticks,
micrometre grains in SI and in LAMMPS ``micro`` units, and a radius ratio of
1e3 (a frozen substrate and a free heavy grain).  Every run, in both engines:

1. stays finite: no NaN/inf in e, e_n, dmax nor in the recorded per-step
   series (overlap, normal speed, normal force, potential energy);
2. has 0 <= e <= 1 + (omega_max dt)^2/4. Not 1: velocity Verlet gains up to
   (omega dt)^2/8 of the speed at the separation kink (see :func:`e_max`;
   an elastic contact reaches exactly that), so e > 1 by O(dt^2) whenever
   1 - e_exact is smaller -- a property of the integrator, reported in
   benchmarks/stability.md, not of the pair style;
3. gains no energy beyond O(dt^2): with E = mr vn^2/2 + pe (docs/model.md sec. 7),
   ``max E - E_start <= (omega_max dt)^2 E_scale``. Justification: velocity
   Verlet on a linear branch of frequency omega conserves the modified energy
   ``H~ = K + U (1 - (omega dt/2)^2)``, so E itself oscillates within a
   fraction (omega dt)^2/4 of the energy in the branch; the bound allows 4x that
   for the kinks between branches (each an O(dt^2) local error too).
   omega_max^2 = max(kp, kc, kca)/mr: the tensile (-kc) and adhesion ramp
   (-kca) branches have negative stiffness, and their rate sqrt(k/mr) enters
   the same way. E_scale = max(E_start, largest kinetic energy, |U(0)|).
   Measured: at most 0.25 of the bound (the elastic cases: exactly the
   harmonic (omega dt)^2/4);
4. agrees with :func:`mesocontact.engines.exact.collide` in e, stuck/separated and
   dmax when the time step resolves the stiffest branch,
   dt = min(t_c(kp), pi mr/gamma_n)/200 (= Params.recommended_dt / 4), within
   :func:`tolerance`, built from the measured error bands
   (benchmarks/convergence.md): kinks |err| <= 0.6 (dt/t_c(kp))^2 =
   0.061 (omega_p dt)^2 for the reference set, damping <= 0.42 gamma dt/mr,
   jump-in <= 0.6 fa dt/(2 mr v_i); each used with a margin >= 2 and with
   omega_max in place of omega_p (measured: at most 0.36 of the tolerance).

The same checks except 4 also run at the largest step that draws no warning
(dt = 0.99 t_c/20). Limits found (where accuracy degrades, and why) are in
benchmarks/stability.md.
"""

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from mesocontact import Params, impact
from mesocontact.engines.exact import collide
from mesocontact.engines.reference import _ReferenceTwoGrain
from mesocontact.engines.lammps import LammpsTwoGrain, TwoGrainSetup
from mesocontact.params import sphere_mass
from mesocontact.params import reduced_mass, reduced_radius

R = 1.1e-3          # m, the paper's grains (docs/model.md sec. 9)
RHO = 2000.0        # kg/m^3
ENGINES = ("lammps", "reference")
N_RESOLVED = 200    # dt = t_c / N_RESOLVED for the comparison with the exact solver
N_COARSE = 20 / 0.99  # just below the pair style's warning threshold t_c/20


@dataclass(frozen=True)
class Case:
    """One collision of the matrix (numbers in the units of ``units``)."""

    params: Params
    chi: float                       # v_i / v_p (eq. 25c)
    radius: float = R
    density: float = RHO
    radius2: float | None = None
    density2: float | None = None
    frozen: bool = False
    units: str = "si"
    speed: float | None = None       # v_i given directly (kp == k1: no v_p)
    expect_stuck: bool | None = None  # sanity of the case design (exact solver)

    @property
    def masses(self):
        m1 = sphere_mass(self.radius, self.density)
        m2 = sphere_mass(self.radius2 or self.radius, self.density2 or self.density)
        return m1, m2

    @property
    def mr(self):
        m1, m2 = self.masses
        return reduced_mass(m1, math.inf if self.frozen else m2)

    @property
    def a12(self):
        return reduced_radius(self.radius, self.radius2 or self.radius)

    @property
    def v_i(self):
        if self.speed is not None:
            return self.speed
        return self.chi * self.params.v_p(self.mr, self.a12)

    @property
    def velocity(self):
        """Approach speed at infinity giving v_i at contact (eq. 17a for pull-in)."""
        p = self.params
        if p.adhesion == "reversible":
            return math.sqrt(self.v_i**2 - p.fa**2 / (p.kca * self.mr))
        return self.v_i

    def tc(self):
        """The shortest time scale of the time-step check (docs/model.md sec. 14):
        pi sqrt(mr/k) on the stiffest branch (the largest of kp, kc, kca), or
        pi mr/gamma_n if shorter; 50 times Params.recommended_dt."""
        return 50.0 * self.params.recommended_dt(self.mr)


def micro(case: Case) -> Case:
    """The same collision in LAMMPS ``units micro`` (impact() passes numbers through).

    micro: mass picogram (1e-15 kg), length micrometre (1e-6 m), time microsecond
    (1e-6 s); hence velocity um/us = m/s (unchanged), force pg um/us^2 = 1e-9 N,
    stiffness 1e-3 N/m, damping pg/us = 1e-9 kg/s, density pg/um^3 = 1000 kg/m^3.
    """
    p = case.params
    q = replace(p, k1=p.k1 * 1e3, kp=p.kp * 1e3, kc=p.kc * 1e3, damping=p.damping * 1e9,
                fa=p.fa * 1e9, kca=None if p.kca is None else p.kca * 1e3)
    return replace(case, params=q, radius=case.radius * 1e6, density=case.density / 1e3,
                   radius2=None if case.radius2 is None else case.radius2 * 1e6,
                   density2=None if case.density2 is None else case.density2 / 1e3,
                   units="micro")


REF = Params.reference()
MR_REF = sphere_mass(R, RHO) / 2                     # 5.575e-6 kg
CRIT_KP = 2.0 * math.sqrt(REF.kp * MR_REF)           # critical damping of the kp branch, kg/s
MICRO_GRAIN = dict(radius=1e-6, density=2000.0)
STRONG = dict(fa=1e-2)                               # v_f^a = fa/sqrt(mr kca) = 0.42 m/s >> v_f

CASES = {
    "reference": Case(REF, 0.34),
    # kp/k1 edges
    "elastic kp=k1": Case(Params.reference(kp=100.0), math.nan, speed=0.1),
    "kp/k1=1e4 kc=0 chi=2": Case(Params.reference(kp=1e6, kc=0.0), 2.0),
    "kp/k1=1e4 sticks": Case(Params.reference(kp=1e6), 1e-3, expect_stuck=True),
    # kc/k1 edges
    "kc=0": Case(Params.reference(kc=0.0), 0.34),
    "kc/k1=100 chi=0.1": Case(Params.reference(kc=1e4), 0.1),
    "kc/k1=100 sticks": Case(Params.reference(kc=1e4), 0.5, expect_stuck=True),
    # chi edges
    "chi=1e-5": Case(REF, 1e-5),
    "chi=1": Case(REF, 1.0),
    "chi=1e3 phi_f=1e-4": Case(Params.reference(phi_f=1e-4), 1e3),
    "chi=1e3 kc/k1=100": Case(Params.reference(phi_f=1e-4, kc=1e4), 1e3),
    # damping
    "damping 5e-3": Case(Params.reference(damping=5e-3), 0.34),
    "damping crit(k1)": Case(Params.reference(damping=2 * math.sqrt(100 * MR_REF)), 0.34),
    # adhesion
    "reversible fa=5e-7": Case(Params.reference(adhesion="reversible", fa=5e-7), 0.34),
    "jumpin fa=1e-4": Case(Params.reference(adhesion="jumpin", fa=1e-4), 0.34),
    "reversible strong": Case(Params.reference(adhesion="reversible", **STRONG), 1.5,
                              expect_stuck=True),
    "jumpin strong": Case(Params.reference(adhesion="jumpin", **STRONG), 0.34,
                          expect_stuck=True),
    # unloading rule
    "sqrt": Case(Params.reference(unloading="sqrt"), 0.1),
    "sqrt kc/k1=100": Case(Params.reference(unloading="sqrt", kc=1e4), 0.01),
    # everything at once, beyond the limit
    "all on chi=2": Case(Params.reference(unloading="sqrt", damping=5e-3, adhesion="jumpin",
                                          fa=1e-4), 2.0),
    # micrometre grains with adhesion (SI) and the same in micro units
    "micro grains SI": Case(Params.reference(adhesion="reversible", fa=1e-7, damping=1e-8),
                            0.1, **MICRO_GRAIN),
    # radius ratio 1e3: a frozen substrate and a free heavy grain
    "substrate 1e3 frozen": Case(Params.reference(adhesion="reversible", fa=5e-7), 0.34,
                                 radius2=1e3 * R, frozen=True),
    "heavy grain 1e3 free": Case(REF, 0.34, radius2=1e3 * R),
}
CASES["micro grains micro units"] = micro(CASES["micro grains SI"])


def omega_max2(p: Params, mr: float) -> float:
    """Largest |stiffness|/mr of any branch: kp, the tensile -kc, the adhesion ramp -kca."""
    return max(p.kp, p.kc, p.kca or 0.0) / mr


def tolerance(case: Case, dt: float) -> float:
    """|e - e_exact| allowed at this dt: kinks O(dt^2), damping and jump-in O(dt).

    Constants from the measured error bands (benchmarks/convergence.md and
    the N = 100..1000 scans of this matrix), each with a margin >= 2:

    * kinks: |err| <= 0.6/N^2 = 0.061 (omega_p dt)^2 for the reference set;
      scaled by omega_max (kc = 100 k1 gives 13.8/N^2 = 0.07 (omega_c dt)^2)
      and by v_i/v_inf (a pull-in raises the speed at the kinks): 0.25;
    * damping: |err| <= 0.42 gamma dt/mr (largest at chi = 2): 1.0;
    * jump-in: |err| <= 0.6 fa dt/(2 mr v_i): 1.2 fa dt/(mr v_i).
    """
    p, mr = case.params, case.mr
    tol = 0.25 * omega_max2(p, mr) * dt**2 * (case.v_i / case.velocity)
    tol += 1.0 * p.damping * dt / mr
    if p.adhesion == "jumpin":
        tol += 1.2 * p.fa * dt / (mr * case.v_i)
    return tol + 1e-12


def run(case: Case, engine: str, dt: float):
    return impact(case.params, case.radius, case.density, case.velocity, engine=engine, dt=dt,
                  radius2=case.radius2, density2=case.density2, frozen=case.frozen,
                  record=engine != "exact", units=case.units)


def energy_gain(case: Case, series: dict, dt: float) -> tuple[float, float]:
    """(largest rise of E = mr vn^2/2 + pe above its start, the O(dt^2) bound for it)."""
    p, mr = case.params, case.mr
    kin = 0.5 * mr * series["vn"] ** 2
    E = kin + series["pe"]
    u0 = 0.5 * p.fa**2 / p.kca if p.adhesion != "none" else 0.0
    scale = max(E[0], kin.max(), u0)
    bound = omega_max2(p, mr) * dt**2 * scale + 1e-12 * scale
    return float(E.max() - E[0]), bound


def e_max(case: Case, dt: float) -> float:
    """Largest e a time stepper may report: 1 + (omega dt)^2/4.

    Physically e <= 1, but velocity Verlet gains up to (omega dt)^2/8 of the
    speed when the contact ends inside a step (the kink k -> 0 at delta = 0,
    integrated by the trapezoidal rule: dv/v = (omega dt)^2 theta(1-theta)/2,
    theta the phase of the separation in the step); measured: an elastic
    contact reaches exactly that (test_elastic_contact_gains_at_most...).
    So e > 1 by O(dt^2) whenever 1 - e_exact is below this bound.
    """
    return 1.0 + 0.25 * omega_max2(case.params, case.mr) * dt**2


def check_run(case: Case, r):
    s = r.series
    for key in ("delta", "vn", "fn", "pe"):
        assert np.all(np.isfinite(s[key])), f"non-finite {key}"
    assert math.isfinite(r.e) and math.isfinite(r.e_n) and math.isfinite(r.dmax)
    assert 0.0 <= r.e <= e_max(case, r.dt), r.e
    gain, bound = energy_gain(case, s, r.dt)
    assert gain <= bound, f"energy rose by {gain:.3g} > bound {bound:.3g}"


@pytest.fixture(scope="module")
def exact():
    cache = {}

    def get(name):
        if name not in cache:
            c = CASES[name]
            cache[name] = collide(c.params, c.a12, c.mr, c.velocity)
        return cache[name]
    return get


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", list(CASES))
def test_resolved_step_is_finite_bounded_and_exact(name, engine, exact):
    case = CASES[name]
    ex = exact(name)
    if case.expect_stuck is not None:
        assert ex.stuck == case.expect_stuck          # the case is what its name says
    dt = case.tc() / N_RESOLVED
    r = run(case, engine, dt)
    check_run(case, r)
    assert abs(r.e - ex.e) <= tolerance(case, dt), (r.e, ex.e, tolerance(case, dt))
    assert r.stuck == ex.stuck
    # the largest overlap: O(dt) from where the maximum falls in a step (<= 1e-3 seen)
    assert abs(r.dmax - ex.dmax) <= 1e-2 * ex.dmax


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", list(CASES))
def test_coarsest_silent_step_is_finite_and_bounded(name, engine):
    case = CASES[name]
    check_run(case, run(case, engine, case.tc() / N_COARSE))


@pytest.mark.parametrize("engine", ENGINES)
def test_micro_units_reproduce_si(engine):
    si, mu = CASES["micro grains SI"], CASES["micro grains micro units"]
    dt = si.tc() / N_RESOLVED
    a = run(si, engine, dt)
    b = run(mu, engine, dt * 1e6)                     # us
    assert b.steps == a.steps and b.stuck == a.stuck
    assert abs(b.e - a.e) <= 1e-9 * a.e               # dimensionless: the same collision
    assert b.dmax * 1e-6 == pytest.approx(a.dmax, rel=1e-9)


def test_elastic_contact_gains_at_most_the_verlet_kink_error():
    # kp == k1, no damping: e_exact = 1 and the time steppers give e >= 1,
    # at most 1 + (omega dt)^2/8 (e_max docstring); N counts steps per t_c(k1)
    case = CASES["elastic kp=k1"]
    w2dt2 = []
    for n in (N_COARSE, 27.0, 50.0, 71.0, 200.0):
        dt = case.tc() / n
        r = run(case, "lammps", dt)
        x = omega_max2(case.params, case.mr) * dt**2
        assert 0.0 <= r.e - 1.0 <= 1.05 * x / 8, (n, r.e)
        w2dt2.append((r.e - 1.0) / x)
    assert max(w2dt2) > 0.05                          # and it is not round-off


@pytest.mark.parametrize("engine", ENGINES)
def test_overcritical_damping_creeps_back_and_never_separates(engine):
    # gamma = 3x critical for kp (6.7x for k1): over-damped on every branch.
    # impact() cannot decide this collision (the pair never turns nor leaves:
    # it creeps towards delta0 forever, so it runs to t_max), hence a fixed run
    # through the same drivers, compared with the exact solution delta(t).
    p = Params.reference(damping=3.0 * CRIT_KP)
    m = sphere_mass(R, RHO)
    mr, v = m / 2, 0.34 * REF.v_p(MR_REF, R)
    dt = math.pi * mr / p.damping / N_RESOLVED        # = Params.recommended_dt / 4
    horizon = 3.0 * math.pi * math.sqrt(mr / p.kp)    # 3 t_c(kp)
    n = int(horizon / dt)
    setup = TwoGrainSetup(p, R, R, m, m, v, dt)
    runner = LammpsTwoGrain(setup) if engine == "lammps" else _ReferenceTwoGrain(setup)
    try:
        rows = runner.advance(n)
    finally:
        runner.close()
    delta, vn, fn, pe = rows.T
    assert np.all(np.isfinite(rows))
    ex = collide(p, R, mr, v, t_max=horizon, record=True)
    assert ex.stuck and ex.e == 0.0
    # step k (1-based) is at t = k dt; the pair touches at step 1 (t_exact = 0)
    t = dt * np.arange(n)
    d_ex = ex.sample(t)[0]
    dmax = d_ex.max()
    assert np.max(np.abs(delta - d_ex)) <= 0.02 * dmax  # O(gamma dt/mr) = 1.6%: <= 0.3% seen
    assert np.all(delta[1:] > 0.0)                     # never leaves contact
    k = int(np.argmax(delta))
    assert np.all(vn[k + 1:] <= 0.0)                   # over-damped: no turning back
    E = 0.5 * mr * vn**2 + pe
    assert np.all(np.diff(E) <= 1e-12 * E[0])          # damping only removes energy


def test_over_critically_damped_impact_ends_stuck_like_the_exact_solution():
    """gamma_n = 0.3 kg/s is ~4x critical for the k2 branch of the reference
    grains (2 sqrt(mr k2) ~ 0.07): the pair creeps to its force-free overlap
    without ever turning back (an overdamped oscillator crosses equilibrium at
    most once), so the exact solver calls it bound, and impact() must stop
    there too instead of running to its time limit."""
    from mesocontact import Params, impact

    p = Params.reference(damping=0.3)
    exact = impact(p, 1.1e-3, 2000.0, 0.099, engine="exact")
    lmp = impact(p, 1.1e-3, 2000.0, 0.099, engine="lammps")
    assert exact.stuck and lmp.stuck and lmp.e == 0.0
    assert lmp.steps < 100_000
