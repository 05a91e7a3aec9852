"""Tests of the NumPy reference engine (mesocontact.engines.reference) against theory and
against the LAMMPS semantics it must replicate (docs/model.md secs. 1, 3, 8).

Expected values come from the paper's closed forms (eq. 5 for the linear
spring-dashpot, eq. 27 for the elasto-plastic adhesive contact, as restated in
docs/model.md sec. 9), from conservation laws, or from brute-force recomputation in
the test. Tolerances are justified next to each assertion.
"""

import numpy as np
import pytest

from mesocontact import law
from mesocontact.params import Params
from mesocontact.engines.reference import ReferenceEngine

from conftest import closed_form_en

A = 1.1e-3                                  # reference radius, m (docs/model.md sec. 9)
RHO = 2000.0                                # kg/m^3
M = RHO * 4.0 / 3.0 * np.pi * A ** 3        # 1.115e-5 kg
MR = M / 2.0                                # 5.575e-6 kg


def collide(p, vi, dt, *, radii=(A, A), masses=(M, M), frozen=None, max_steps=200000):
    """Head-on impact at relative speed vi along x, contact starting mid-step.

    Returns the normal restitution e = -v_rel_after / v_rel_before, the maximal
    relative deviation of ke + pe from its initial value, and the engine.
    """
    r0, r1 = radii
    gap = r0 + r1 + 0.37 * vi * dt               # contact begins inside the first step
    x = np.array([[0.0, 0.0, 0.0], [gap, 0.0, 0.0]])
    if frozen is not None and frozen[0]:
        v = np.array([[0.0, 0.0, 0.0], [-vi, 0.0, 0.0]])
    else:
        w = masses[1] / (masses[0] + masses[1])
        v = np.array([[vi * w, 0.0, 0.0], [-vi * (1 - w), 0.0, 0.0]])
    e = ReferenceEngine(x, v, [r0, r1], masses, p, dt, frozen=frozen)
    e.setup()
    e0 = e.ke + e.pe
    dev = 0.0
    for n in range(max_steps):
        e.step()
        dev = max(dev, abs(e.ke + e.pe - e0) / e0)
        if n > 3 and e.x[1, 0] - e.x[0, 0] > r0 + r1 + vi * dt:
            break
    else:
        raise AssertionError("the pair did not separate")
    return (e.v[1, 0] - e.v[0, 0]) / vi, dev, e


# ------------------------------------------------------------- restitution
def test_elastic_impact_has_e_one_and_conserves_energy_to_order_dt2():
    """kp == k1, no damping: no dissipation (paper sec. 3.2, e_n = 1) and
    velocity Verlet conserves ke + pe to O(dt^2) (docs/model.md sec. 7): halving dt
    divides the energy error by 4 (measured 3.99)."""
    p = Params(k1=100.0, kp=100.0, kc=0.0, phi_f=0.05)
    tc = np.pi * np.sqrt(MR / p.k1)                 # eq. 4 without damping
    res = [collide(p, 0.1, tc / f) for f in (50, 100)]
    (e1, d1, _), (e2, d2, _) = res
    assert 3.6 < d1 / d2 < 4.4
    assert d2 < 1e-3
    for e, f in ((e1, 50), (e2, 100)):
        assert abs(e - 1.0) < (1.0 / f) ** 2          # O(dt^2) (measured ~dt^3)


def test_spring_dashpot_restitution_matches_eq5():
    """Linear spring-dashpot (kp == k1, gamma_n > 0): e_n = exp(-eta0 t_c),
    eta0 = gamma/(2 mr), t_c = pi/sqrt(k/mr - eta0^2) (paper eqs. 4-5).
    The damping force switches on/off at delta = 0 within a step, a first-order
    error: |e - e_n| < eta0 dt (measured 0.36 eta0 dt), halving dt halves the
    error, and the Richardson extrapolation 2 e(dt/2) - e(dt) matches e_n to
    2% of eta0 dt."""
    g = 5e-3
    p = Params(k1=100.0, kp=100.0, kc=0.0, phi_f=0.05, damping=g)
    eta0 = g / (2 * MR)
    tc = np.pi / np.sqrt(p.k1 / MR - eta0 ** 2)
    en = np.exp(-eta0 * tc)
    dts = [tc / 200, tc / 400]
    (e1, d1, _), (e2, d2, _) = (collide(p, 0.1, dt) for dt in dts)
    err1, err2 = e1 - en, e2 - en
    assert abs(err1) < eta0 * dts[0] and abs(err2) < eta0 * dts[1]
    assert 1.8 < err1 / err2 < 2.2
    assert abs(2 * e2 - e1 - en) < 0.02 * eta0 * dts[1]


def test_reference_set_restitution_at_chi_034_matches_eq27():
    """Reference set (docs/model.md sec. 9: k1 = 100, kp = 500, kc = 100 N/m,
    phi_f = 0.05, a = 1.1 mm, rho = 2000 kg/m^3, fa -> 0, gamma = 0) at
    chi = v_i / v_p = 0.34 and dt = t_c/1000: e within 2e-3 of eq. 27
    (measured 6e-7)."""
    k1, kp, kc, phi = 100.0, 500.0, 100.0, 0.05
    p = Params(k1=k1, kp=kp, kc=kc, phi_f=phi)
    eta, beta = (kp - k1) / k1, kc / k1
    delta_p = kp / (kp - k1) * phi * A               # eq. 11 with a12 = a
    vp = np.sqrt(k1 / MR) * delta_p                  # eq. 13
    assert vp == pytest.approx(0.2912, rel=2e-4)
    chi = 0.34
    dt = np.pi * np.sqrt(MR / k1) / 1000
    e, _, eng = collide(p, chi * vp, dt)
    assert abs(e - closed_form_en(eta, beta, chi)) < 2e-3
    assert eng.history == {}                          # history dropped after separation


def test_reference_set_sticks_inside_the_window_eq31_eq35():
    """chi_c1 = 0.5 <= chi <= chi_c2 = 1.1547 (eqs. 31, 35): a pair hitting at
    chi = 0.8 never separates (followed for 5 contact times)."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
    vp = np.sqrt(100.0 / MR) * 500.0 / 400.0 * 0.05 * A
    tc = np.pi * np.sqrt(MR / 100.0)
    dt = tc / 200
    vi = 0.8 * vp
    x = np.array([[0.0, 0, 0], [2 * A + 0.3 * vi * dt, 0, 0]])
    v = np.array([[vi / 2, 0, 0], [-vi / 2, 0, 0]])
    e = ReferenceEngine(x, v, [A, A], [M, M], p, dt)
    e.run(1000)
    assert e.x[1, 0] - e.x[0, 0] < 2 * A                # still in contact
    ((pair, (dmax, _)),) = e.history.items()
    assert pair == (1, 2) and 0 < dmax < 500.0 / 400.0 * 0.05 * A


# ------------------------------------------------------- many-body checks
def packing(n_side=5, seed=0, box_axes=(True, True, True), dim=3):
    """A jittered lattice of overlapping, polydisperse grains with random velocities."""
    rng = np.random.default_rng(seed)
    s = 2 * A * 0.985
    g = np.arange(n_side) * s
    x = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)
    x = x + rng.normal(0.0, 0.01 * A, x.shape)
    r = A * (1 + 0.03 * rng.uniform(-1, 1, len(x)))
    m = RHO * 4 / 3 * np.pi * r ** 3
    v = rng.normal(0.0, 0.05, x.shape)
    box = [n_side * s if per else None for per in box_axes]
    return x, v, r, m, box


STICKY = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=5e-3,
                adhesion="reversible", fa=5e-7)


@pytest.mark.parametrize("axes", [(True, True, True), (True, True, False)])
def test_momentum_is_conserved_in_a_periodic_packing(axes):
    """Newton's third law (F_i = f n, F_j = -f n, docs/model.md sec. 1) with damping,
    adhesion and plasticity: total momentum constant to round-off, i.e. within
    1e-12 of the impulse scale sum |m v| + steps dt sum |F|. Positions are
    wrapped into the box (LAMMPS re-neighbouring) and unwrapped_x stays continuous."""
    x, v, r, m, box = packing(box_axes=axes)
    dt = STICKY.recommended_dt(np.min(m) / 2)
    e = ReferenceEngine(x, v, r, m, STICKY, dt, box=box, skin=0.05 * A)
    e.setup()
    p0 = (m[:, None] * e.v).sum(0)
    scale = np.abs(m[:, None] * e.v).sum()
    fscale = 0.0
    prev = e.unwrapped_x.copy()
    for _ in range(300):
        e.step()
        fscale += dt * np.abs(e.f).sum()
        assert np.max(np.abs(e.unwrapped_x - prev)) < 2 * dt * np.max(np.abs(e.v)) + 1e-12 * A
        prev = e.unwrapped_x.copy()
    p1 = (m[:, None] * e.v).sum(0)
    assert np.all(np.abs(p1 - p0) <= 1e-12 * (scale + fscale))
    assert e.nreneighbor > 1 and np.any(e.image != 0)
    per = np.array(axes)
    L = np.array([b if b is not None else np.inf for b in box])
    assert np.all(e.x[:, per] >= 0) and np.all(e.x[:, per] < L[per] + 0.5 * e.skin)
    assert e.ncontacts > len(x)                       # a real packing, not a gas
    # the unwrapped trajectory is what a non-periodic engine would see at short times
    assert np.all(np.isfinite(e.unwrapped_x))


@pytest.mark.parametrize("dim", [2, 3])
def test_neighbour_search_misses_no_pair_polydisperse_mixed_periodic(dim):
    """Cut-off a_i + a_j + |delta_a| per pair (docs/model.md sec. 3): with radii over a
    decade plus one giant grain, in a box periodic along x only, the engine finds
    exactly the pairs that brute force finds with delta > delta_a."""
    rng = np.random.default_rng(3)
    n, L = 300, 40.0
    x = rng.uniform(0, L, (n, dim))
    x[:, 1] *= 0.5
    r = np.exp(rng.uniform(np.log(0.2), np.log(2.0), n))
    r[7] = 6.0
    p = Params(k1=1.0, kp=2.0, kc=1.0, phi_f=0.1, adhesion="reversible", fa=0.3, kca=1.0)
    box = [L] + [None] * (dim - 1)
    e = ReferenceEngine(x, np.zeros_like(x), r, np.ones(n), p, 1e-3, box=box)
    ev = e.evaluate(x, np.zeros_like(x), {})
    d = x[:, None, :] - x[None, :, :]
    d[..., 0] -= L * np.round(d[..., 0] / L)
    delta = r[:, None] + r[None, :] - np.sqrt((d ** 2).sum(-1))
    iu = np.triu_indices(n, 1)
    want = {(a + 1, b + 1) for a, b, dd in zip(*iu, delta[iu]) if dd > p.delta_a}
    assert {tuple(q) for q in ev.pairs} == want
    assert len(want) > 50
    np.testing.assert_allclose(ev.delta, delta[ev.index[:, 0], ev.index[:, 1]],
                               rtol=0, atol=1e-12 * L)


def test_frozen_substrate_stays_fixed_and_acts_as_infinite_mass():
    """fix freeze semantics: a huge frozen grain (R = 1000 a, mass = inf) never
    moves, carries zero force and velocity; a grain bouncing off it sees
    mr = m_i (docs/model.md sec. 1), so the spring-dashpot restitution is eq. 5 with
    mr = m (to eta0 dt, as in test_spring_dashpot_restitution_matches_eq5)."""
    g = 5e-3
    p = Params(k1=100.0, kp=100.0, kc=0.0, phi_f=0.05, damping=g)
    R = 1000 * A
    eta0 = g / (2 * M)
    tc = np.pi / np.sqrt(p.k1 / M - eta0 ** 2)
    dt = tc / 200
    e_num, _, eng = collide(p, 0.1, dt, radii=(R, A), masses=(np.inf, M),
                            frozen=[True, False])
    assert abs(e_num - np.exp(-eta0 * tc)) < eta0 * dt
    assert np.array_equal(eng.x[0], [0.0, 0.0, 0.0])
    assert np.all(eng.v[0] == 0.0) and np.all(eng.f[0] == 0.0)
    assert len(eng._cand.key) <= 1                   # the giant does not inflate the list


def test_grain_resting_on_frozen_substrate_under_gravity():
    """fix gravity then fix freeze: the substrate ignores gravity, the grain settles
    where k1 delta = m g (kp == k1, damping) to 1e-6."""
    p = Params(k1=100.0, kp=100.0, kc=0.0, phi_f=0.05, damping=2e-2)
    R = 1000 * A
    gz = -9.81
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, R + A + 1e-6]])
    dt = np.pi * np.sqrt(M / p.k1) / 50
    e = ReferenceEngine(x, np.zeros_like(x), [R, A], [1e3, M], p, dt,
                        frozen=[True, False], gravity=[0.0, 0.0, gz])
    e.run(2500)
    delta = R + A - (e.x[1, 2] - e.x[0, 2])
    assert delta == pytest.approx(M * -gz / p.k1, rel=1e-6)
    assert np.array_equal(e.x[0], [0.0, 0.0, 0.0]) and np.all(e.f[0] == 0)
    assert abs(e.v[1, 2]) < 1e-9


def test_free_fall_is_exact_for_velocity_verlet():
    """Constant force: velocity Verlet is exact, x = x0 + v0 t + g t^2/2."""
    g = np.array([0.0, -9.81, 1.0])
    e = ReferenceEngine([[0.0, 0, 0]], [[1.0, 2.0, 0.0]], [A], [M],
                        Params(k1=1.0, kp=1.0, kc=0.0, phi_f=0.1), 1e-3, gravity=g)
    e.run(1000)
    t = e.time
    np.testing.assert_allclose(e.x[0], np.array([1.0, 2.0, 0.0]) * t + 0.5 * g * t * t,
                               rtol=1e-12, atol=1e-15)
    assert e.ntimestep == 1000 and t == pytest.approx(1.0)


# --------------------------------------------------------------- mixing
def test_unset_type_pairs_are_mixed_by_the_interfaces_rule():
    """docs/model.md sec. 2.2: unset I != J pairs take harmonic means of the stiffnesses
    and the arithmetic mean of phi_f. Checked on the limit branch beyond
    delta_p, f = kp (delta - phi_f a12) (eq. 23), and on an elastic pair."""
    p1 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
    p2 = Params(k1=300.0, kp=900.0, kc=30.0, phi_f=0.15)
    kp12 = 2 * 500.0 * 900.0 / 1400.0
    k112 = 2 * 100.0 * 300.0 / 400.0
    phi12 = 0.5 * (0.05 + 0.15)
    dp12 = kp12 / (kp12 - k112) * phi12 * A
    dp2 = 900.0 / 600.0 * 0.15 * A          # the largest delta_p (eq. 11) of the three
    assert dp2 > dp12 > 500.0 / 400.0 * 0.05 * A
    delta = 1.2 * dp2                       # beyond delta_p of every pair
    x = np.array([[0.0, 0, 0], [2 * A - delta, 0, 0],
                  [10 * A, 0, 0], [12 * A - delta, 0, 0],
                  [20 * A, 0, 0], [22 * A - delta, 0, 0]])
    types = [1, 1, 2, 2, 1, 2]
    e = ReferenceEngine(x, np.zeros_like(x), [A] * 6, [M] * 6, {(1, 1): p1, (2, 2): p2},
                        1e-6, types=types)
    ev = e.evaluate(x, np.zeros_like(x), {})
    f = dict(zip(map(tuple, ev.pairs), ev.f))
    np.testing.assert_allclose(f[1, 2], 500.0 * (delta - 0.05 * A), rtol=1e-12)
    np.testing.assert_allclose(f[3, 4], 900.0 * (delta - 0.15 * A), rtol=1e-12)
    np.testing.assert_allclose(f[5, 6], kp12 * (delta - phi12 * A), rtol=1e-12)
    # an explicit I J entry wins over mixing
    p12 = Params(k1=50.0, kp=50.0, kc=0.0, phi_f=0.1)
    e2 = ReferenceEngine(x, np.zeros_like(x), [A] * 6, [M] * 6,
                         {(1, 1): p1, (2, 2): p2, (2, 1): p12}, 1e-6, types=types)
    ev2 = e2.evaluate(x, np.zeros_like(x), {})
    assert dict(zip(map(tuple, ev2.pairs), ev2.f))[5, 6] == pytest.approx(50.0 * delta,
                                                                         rel=1e-12)


def test_modes_that_cannot_mix_need_an_explicit_pair():
    p1 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
    p2 = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading="sqrt")
    x = np.array([[0.0, 0, 0], [5 * A, 0, 0]])
    with pytest.raises(ValueError, match=r"\(1, 2\)"):
        ReferenceEngine(x, np.zeros_like(x), [A, A], [M, M], {(1, 1): p1, (2, 2): p2},
                        1e-6, types=[1, 2])


def test_pairs_with_different_modes_use_their_own_rule():
    """Type 1 linear (eq. 10), type 2 sqrt (eq. 42), the 1-2 pair set to sqrt:
    each unloading pair follows its own k2(dmax) law in one evaluation."""
    lin = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05)
    sq = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, unloading="sqrt")
    D = 500.0 / 400.0 * 0.05 * A
    delta, dmax = 0.5 * D, 0.6 * D
    x = np.array([[0.0, 0, 0], [2 * A - delta, 0, 0],
                  [10 * A, 0, 0], [12 * A - delta, 0, 0],
                  [20 * A, 0, 0], [22 * A - delta, 0, 0]])
    e = ReferenceEngine(x, np.zeros_like(x), [A] * 6, [M] * 6,
                        {(1, 1): lin, (2, 2): sq, (1, 2): sq}, 1e-6,
                        types=[1, 1, 2, 2, 1, 2])
    hist = {(1, 2): (dmax, 0), (3, 4): (dmax, 0), (5, 6): (dmax, 0)}
    ev = e.evaluate(x, np.zeros_like(x), hist)
    f = dict(zip(map(tuple, ev.pairs), ev.f))
    for pair, s in (((1, 2), 0.6), ((3, 4), np.sqrt(0.6)), ((5, 6), np.sqrt(0.6))):
        k2 = 100.0 + 400.0 * s
        assert f[pair] == pytest.approx(k2 * (delta - (1 - 100.0 / k2) * dmax), rel=1e-11)
    assert np.all(ev.branch == law.UNLOADING)


# ------------------------------------------------------- LAMMPS semantics
def three_grains(damping=0.0):
    """Pair (1,2) overlapping and unloading; pair (2,3) just apart, with an
    (artificial) history left in it; ids deliberately not 1..N in row order."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=damping)
    D = 500.0 / 400.0 * 0.05 * A
    x = np.array([[0.0, 0, 0], [2 * A - 0.4 * D, 0, 0], [4 * A - 0.4 * D + 0.01 * A, 0, 0]])
    v = np.array([[0.01, 0, 0], [0.0, 0, 0], [-0.02, 0, 0]])
    e = ReferenceEngine(x, v, [A] * 3, [M] * 3, p, 1e-7, ids=[7, 3, 12], skin=0.1 * A)
    e.history = {(3, 7): (0.6 * D, 0), (12, 3): (0.2 * D, 0)}
    return e, D


def test_setup_computes_forces_but_writes_no_history():
    """docs/model.md sec. 3 / LAMMPS setup: history is not written (no loading, no
    reset of the separated pair); the first step then updates it."""
    e, D = three_grains()
    before = e.history
    assert before == {(3, 7): (0.6 * D, 0), (3, 12): (0.2 * D, 0)}
    e.setup()
    assert e.history == before and e.ntimestep == 0
    ev = e.evaluate(e.x, e.v, before, update=False)
    assert np.array_equal(e.f, ev.forces) and ev.history_new == before
    k2 = 100.0 + 400.0 * 0.6
    np.testing.assert_allclose(e.f[0, 0], -k2 * (0.4 * D - (1 - 100 / k2) * 0.6 * D),
                               rtol=1e-12)
    e.run(0)
    assert e.history == before
    e.step()
    h = e.history
    assert (3, 12) not in h                           # delta <= 0: dropped in a real step
    assert h[3, 7] == (0.6 * D, 0)                     # unloading keeps dmax


def test_chunked_runs_match_one_run_without_damping_and_differ_with_damping():
    """LAMMPS `run N` recomputes forces in its setup from full-step velocities:
    without damping that is the same force (identical trajectories), with
    damping (which sees v_{n+1/2} in steps, v_n in setup) it differs slightly."""
    for damping, same in ((0.0, True), (5e-3, False)):
        a, _ = three_grains(damping)
        b, _ = three_grains(damping)
        a.run(20)
        b.run(10)
        b.run(10)
        assert np.array_equal(a.x, b.x) == same
        assert a.ntimestep == b.ntimestep == 20
        np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9 * A)


def test_evaluate_is_pure_and_reproduces_the_step():
    """evaluate() at (x_{n+1}, v_{n+1/2}) with the engine's history gives the forces
    and history the engine computes in its next step, and changes nothing."""
    x, v, r, m, box = packing(n_side=4, seed=5)
    dt = STICKY.recommended_dt(np.min(m) / 2)
    ids = np.arange(len(x))[::-1] * 3 + 5
    e = ReferenceEngine(x, v, r, m, STICKY, dt, box=box, ids=ids)
    e.run(40)
    snap = (e.x.copy(), e.v.copy(), e.f.copy(), e.history)
    vh = e.v + 0.5 * dt * e.f / m[:, None]
    xn = e.x + dt * vh
    ev = e.evaluate(xn, vh, e.history, update=True)
    assert np.array_equal(e.x, snap[0]) and np.array_equal(e.v, snap[1])
    assert np.array_equal(e.f, snap[2]) and e.history == snap[3]
    e.step()
    np.testing.assert_allclose(ev.forces, e.f, rtol=0, atol=1e-12 * np.abs(e.f).max())
    assert ev.history_new.keys() == e.history.keys()
    for k, (d, t) in e.history.items():
        assert ev.history_new[k][0] == pytest.approx(d, rel=1e-12)
    assert ev.pe == pytest.approx(e.pe, rel=1e-12)
    assert set(np.unique(ev.branch)) <= {1, 2, 3, 4} and len(ev.pairs) == e.ncontacts


def test_jumpin_history_survives_beyond_contact_until_delta_a():
    """Jump-in (sec. 2.3): a pair pulled apart after contact keeps feeling
    -fa - kca delta while delta_a < delta <= 0 (touched kept, dmax reset), and
    forgets it beyond delta_a."""
    p = Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="jumpin",
               fa=5e-7, kca=100.0)
    da = p.delta_a
    x = np.array([[0.0, 0, 0], [2 * A - 0.5 * da, 0, 0]])      # delta = 0.5 da < 0
    e = ReferenceEngine(x, np.zeros_like(x), [A, A], [M, M], p, 1e-7)
    ev = e.evaluate(x, np.zeros_like(x), {})
    assert ev.f[0] == 0.0 and ev.branch[0] == 0                  # untouched
    ev = e.evaluate(x, np.zeros_like(x), {(1, 2): (0.0, 1)})
    assert ev.f[0] == pytest.approx(-p.fa - p.kca * 0.5 * da, rel=1e-12)
    assert ev.history_new == {(1, 2): (0.0, 1)} and ev.branch[0] == law.ADHESION
    x2 = np.array([[0.0, 0, 0], [2 * A - 1.01 * da, 0, 0]])
    assert e.evaluate(x2, np.zeros_like(x), {(1, 2): (0.0, 1)}).history_new == {}
