"""``impact(engine="reference")`` equals ``impact(engine="lammps")`` at equal dt.

Both time-stepping engines replicate LAMMPS's velocity Verlet (docs/model.md sec. 8)
and are advanced in the same chunks (scenes/impacts.py: ``run N pre no post no`` in
LAMMPS, ``step()`` calls in the reference), so the coefficients of restitution
of eq. 16 (e = v_f^inf / v_i^inf, e_n = v_f / v_i) must agree to round-off,
with and without adhesion (reversible and jump-in, sec. 5) and damping (sec. 6),
for equal and unequal radii and masses and for a frozen substrate partner
(mr = m_1, sec. 1).  Tolerance 1e-9 in e and e_n; measured differences (Jul
2025 build): <= 2.2e-15 in e and e_n, <= 1e-13 relative in the largest overlap.
"""

import math

import numpy as np
import pytest

from mesocontact import Params, impact
from mesocontact.engines.reference import _ReferenceTwoGrain
from mesocontact.engines.lammps import LammpsTwoGrain, TwoGrainSetup
from mesocontact.params import sphere_mass

A = 1.1e-3                     # paper's radius, m (docs/model.md sec. 9)
RHO = 2000.0                   # kg/m^3
VP = 0.2912                    # plastic limit velocity of the reference pair, m/s
WIDE = dict(fa=1e-4, kca=10.0)  # |delta_a| = 1e-5 m: several steps of non-contact adhesion

CASES = {
    # name: (params, approach speed, extra impact() arguments)
    "elastoplastic-chi0.5": (Params.reference(), 0.5 * VP, {}),
    "elastoplastic-chi2": (Params.reference(), 2.0 * VP, {}),
    "damped": (Params.reference(damping=5e-3), 0.3, {}),
    "reversible-paper-fa": (Params.reference(damping=5e-3, adhesion="reversible", fa=5e-7), 0.6, {}),
    "reversible-damped": (Params.reference(damping=5e-3, adhesion="reversible", **WIDE), 0.6, {}),
    "jumpin-damped": (Params.reference(damping=5e-3, adhesion="jumpin", **WIDE), 0.6, {}),
    "frozen-substrate": (Params.reference(damping=5e-3, adhesion="reversible", **WIDE), 0.5,
                         dict(radius2=5e-3, frozen=True)),
    "frozen-jumpin": (Params.reference(damping=5e-3, adhesion="jumpin", **WIDE), 0.8,
                      dict(radius2=3e-3, frozen=True)),
    "unequal-sqrt-jumpin": (Params.reference(damping=2e-3, unloading="sqrt", adhesion="jumpin",
                                             **WIDE), 0.5, dict(radius2=0.6e-3, density2=3000.0)),
    "sticking": (Params.reference(damping=5e-3, adhesion="reversible", **WIDE), 0.25, {}),
}


@pytest.mark.parametrize("name", list(CASES))
def test_reference_and_lammps_give_the_same_restitution(name):
    """e and e_n (eq. 16) to 1e-9 (measured <= 2.2e-15), the same outcome
    (bound or separated) after the same number of steps, and the same largest
    overlap to 1e-12 relative (measured <= 1e-13)."""
    p, v, kw = CASES[name]
    ref = impact(p, A, RHO, v, engine="reference", **kw)
    lmp = impact(p, A, RHO, v, engine="lammps", **kw)
    assert ref.dt == lmp.dt
    assert ref.steps == lmp.steps
    assert ref.stuck == lmp.stuck
    assert abs(ref.e - lmp.e) <= 1e-9
    assert abs(ref.e_n - lmp.e_n) <= 1e-9
    assert abs(ref.dmax - lmp.dmax) <= 1e-12 * lmp.dmax


def test_cases_cover_separation_sticking_and_several_chunks():
    """The table above is not vacuous: some collisions separate with 0 < e < 1,
    some stick (e = 0), and some need more than one chunk of steps (so the
    chunk boundary, where 'run N pre no' does no setup, is crossed)."""
    res = {n: impact(p, A, RHO, v, engine="reference", **kw) for n, (p, v, kw) in CASES.items()}
    assert any(0.0 < r.e < 1.0 for r in res.values())
    assert any(r.stuck and r.e == 0.0 for r in res.values())
    chunk = {n: max(64, math.ceil(CASES[n][0].contact_time(_mr(CASES[n]), "k1") / r.dt))
             for n, r in res.items()}
    multi = [n for n, r in res.items() if r.steps > chunk[n]]
    assert any(not res[n].stuck for n in multi)     # a separating one too (e depends on it)


def _mr(case):
    p, v, kw = case
    m1 = sphere_mass(A, RHO)
    m2 = sphere_mass(kw.get("radius2", A), kw.get("density2", RHO))
    return m1 if kw.get("frozen") else m1 * m2 / (m1 + m2)


def test_chunked_runs_equal_one_run_in_both_engines():
    """'run N pre no post no' does not redo LAMMPS's setup (src/run.cpp: only
    output->setup), so with damping (whose setup force would use full-step
    velocities) two chunks of 113 steps equal one run of 226 exactly, in LAMMPS
    and in the reference driver alike."""
    p = Params.reference(damping=5e-3, adhesion="reversible", **WIDE)
    m1, m2 = sphere_mass(A, RHO), sphere_mass(5e-3, RHO)
    dt = p.recommended_dt(m1 * m2 / (m1 + m2))
    setup = TwoGrainSetup(p, A, 5e-3, m1, m2, 0.5, dt)
    for cls in (LammpsTwoGrain, _ReferenceTwoGrain):
        series = []
        for chunks in ((226,), (113, 113)):
            runner = cls(setup)
            try:
                series.append(np.concatenate([runner.advance(c) for c in chunks]))
            finally:
                runner.close()
        assert np.array_equal(series[0], series[1]), cls.__name__
