"""Rolling and twisting resistance (``pair_coeff ... rolling kr mu_r gamma_r`` and
``twisting ko mu_o gamma_o``; docs/model.md sec. 12) in LAMMPS and the reference engine.

The law (Luding 2008, as built): with the arm ``a' = a_i a_j/(a_i + a_j)`` (``a_i``
against a plane wall) and ``w = w_i - w_j``, the rolling velocity ``v_r = a' w x n``
advances a spring ``xi_r`` (kept in the tangent plane) and the twisting velocity
``v_o = a' n . w`` a scalar spring ``xi_o``; ``f_r = -(kr xi_r + gamma_r v_r)``,
``|f_r| <= mu_r L`` and ``f_o = -(ko xi_o + gamma_o v_o)``, ``|f_o| <= mu_o L`` with
the adhesion-shifted Coulomb load ``L = f_hys + kc delta``; on a limit the spring is
reset to ``-f/k``; torques ``a' n x f_r + a' f_o n`` on i, minus that on j, no force.

Closed forms used below, for a solid sphere (mass m, radius a, ``I = (2/5) m a^2``)
resting under gravity g on a plane (a wall, or a frozen grain 1e4 times larger, for
which ``a' = a (1 - 1e-4)`` and the surface is flat to 1e-4 over the paths here).
At rest the normal balance is ``f_hys - fa = m g`` (first loading, ``f_hys = k1
delta``), so the load of every limit is ``L = m g + fa + kc delta`` with ``delta =
(m g + fa) / k1``.  Let x be the centre's position along the rolling direction, ``u
= a theta`` the rolling angle times a, ``s_t = x - u`` the slip of the contact point
(the tangential spring, ``f_t = -kt s_t`` on the grain) and ``xi_r = a' theta``
the rolling spring.

* Rolling to a stop.  The tangential force acts at the contact point, so about the
  contact line only the rolling torque ``-a' mu_r L`` changes the angular
  momentum: ``d/dt (m a v + I w) = -a' mu_r L`` while ``f_r`` sits on its limit.
  Once the slip has settled (``v = a w``, reached within a tangential period,
  ~1 ms, far shorter than the stop) this is ``(7/5) m a dv/dt = -a' mu_r L``:
  ``dv/dt = -(5/7) mu_r g (1 + (fa + kc delta)/(m g))`` (with ``a' = a``), and
  the grain stops after ``s = v0^2 / (2 * that)``.  The tangential spring holds
  ``f_t = m dv/dt``, which shifts x by the slip ``s_t = f_t / kt`` relative to pure
  rolling (``m a v + I w = (7/5) m a v - (2/5) m a ds_t/dt``, so ``x = (5/7)
  integral(m a v + I w) dt / (m a) + (2/7) s_t``, and the stop, ``v = 0`` with
  ``ds_t/dt = 0``, comes when ``m a v + I w`` has run out, as for pure rolling): the formula
  is exact up to ``(2/7) |f_t| / kt`` (0.012 % of s without, 0.11 % with
  adhesion here) and the ~1-step build-up of the rolling spring to its limit
  (``mu_r L / (kr v0)`` = 7e-6 s of a 7-21 ms stop).  Measured +0.012 % and
  +0.11 % on the wall (that correction), <= 0.12 % on the grain; tolerance 0.4 %.
* The spring reset.  At the stop ``xi_r`` sits on its limit, ``|xi_r| = mu_r L /
  kr``, and the tangential spring holds ``f_t``; released, the grain rolls back
  until both relax (``gamma_r`` and ``gamma_t`` damp the rocking), by ``d = mu_r L
  / kr + (5/7) mu_r L / kt`` (``x = s_t + u``, ``xi_r = u`` for a' = a).  Without
  the reset (the spring clipped in force only) it would roll back the whole
  distance s (1000 times more).
* Twisting to a stop.  Spinning about the normal at w0 has no slip (``n x a w = 0``),
  so only ``a' f_o n`` acts: ``I dw/dt = -a' mu_o L``, i.e. ``dw/dt = -(5/2) mu_o L /
  (m a)`` on the limit (``a' = a``), and the spin stops after the angle
  ``w0^2 / (2 * that)``.
* Springing back below the limits.  A small rolling oscillation couples x and u
  through the tangential spring: ``m x'' = -kt (x - u)``, ``(2/5) m u'' = kt (x - u)
  - kr u`` (the rolling torque ``a'^2 kr theta``, a' = a).  Its normal modes have
  ``lambda = m omega^2`` with ``0.4 lambda^2 - (1.4 kt + kr) lambda + kt kr = 0``.
  The slow root is the rolling mode; for ``kt >> kr`` it is ``5 kr / 7``, i.e. the
  restoring torque ``a^2 kr theta`` on the inertia about the contact point ``I + m
  a^2 = (7/5) m a^2`` (rolling without slipping).  We use the exact slow root,
  because the tangential spring here (kt = 8 kr) is soft enough to lower the
  frequency by 3.1 % from the rolling-without-slipping value; the test starts the
  pure slow mode (velocities in its eigenvector ratio ``u/x = 1 - lambda / kt``).
  The twist has no coupling: ``I theta'' = -a^2 ko theta``, ``omega^2 = 2.5 ko / m``.
  Periods to 3e-4 (4 rolling periods of ~700 steps; measured <= 9.1e-5).

Then the law's limits and resets, the partners' signs, Params (rules, words,
mixing, time step) and the reference engine's springs.  LAMMPS against the
reference step by step, MPI, restarts, the LAMMPS error messages and the
time-step warning are in test_rolling_lammps.py.
"""

import math

import numpy as np
import pytest

import lammps_helpers as walls_lammps
from mesocontact import law
from mesocontact.engines.reference import ReferenceEngine
from mesocontact.engines.walls import PlaneWall
from mesocontact.params import Params

A = 1.1e-3                                  # reference radius, m (docs/model.md sec. 9)
RHO = 2000.0                                # kg/m^3
M = RHO * 4.0 / 3.0 * np.pi * A ** 3        # 1.115e-5 kg
G = 9.81
BIG = 1e4 * A                               # a frozen grain this large is locally flat
MT = M / 3.5                                # tangential mass against a fixed partner
KT = 400.0 / 3.5                            # tangential spring, w_t = sqrt(KT / MT) = 6e3 /s


def _law(kt=KT, gamma_t=None, fa=0.0, **resist):
    """The reference normal law (k1 = 100, kp = 500, kc = 100 N/m, phi_f = 0.05, a
    little normal damping), friction mu = 0.5 with critical tangential damping, and
    the given resistance words; with ``fa``, reversible adhesion (kca = 100 N/m)."""
    kw = dict(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, damping=0.02, kt=kt, mu=0.5,
              gamma_t=2.0 * math.sqrt(kt * MT) if gamma_t is None else gamma_t)
    if fa:
        kw.update(adhesion="reversible", fa=fa, kca=100.0)
    kw.update(resist)
    return Params(**kw)


def _load(p):
    """Load of the limits at rest on a plane: L = m g + fa + kc delta, delta = (m g + fa)/k1."""
    fa = p.fa if p.adhesion != "none" else 0.0
    return M * G + fa + p.kc * (M * G + fa) / p.k1


# ================================================================ the driver
COLS = ("x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]", "vz[1]", "c_spin[1]", "c_spin[2]",
        "c_spin[3]")                        # the frozen grain does not turn: the sum is grain 1's


def _on_plane(engine, p, partner, v, omega, steps, every, tmp_path, tag="run"):
    """A grain resting (at its static overlap) on a plane under gravity -z, given a
    velocity and spin: the plane is a zplane wall (``fix wall/gran/luding``) or the
    top of a frozen grain of radius BIG (``pair gran/luding``). Returns rows (t, x y z
    vx vy vz wx wy wz, pe) every ``every`` steps from step 0; x is measured from the
    start."""
    fa = p.fa if p.adhesion != "none" else 0.0
    d0 = (M * G + fa) / p.k1
    z0 = A - d0 if partner == "wall" else BIG + A - d0
    dt = p.recommended_dt(M)
    if engine == "reference":
        kw = dict(walls=[PlaneWall(p, 2, 0.0)]) if partner == "wall" else \
            dict(frozen=[False, True])
        x = [[0.0, 0.0, z0]] + ([] if partner == "wall" else [[0.0, 0.0, 0.0]])
        n = len(x)
        eng = ReferenceEngine(x, np.vstack([v, np.zeros((n - 1, 3))]),
                              [A] + [BIG] * (n - 1), [M] * n, p, dt, gravity=[0.0, 0.0, -G],
                              omega=np.vstack([omega, np.zeros((n - 1, 3))]), skin=0.1 * A, **kw)
        eng.setup()
        rows = []
        for k in range(steps + 1):
            if k:
                eng.step()
            if k % every == 0:
                rows.append([eng.time, *eng.x[0], *eng.v[0], *eng.omega[0], eng.pe])
        out = np.array(rows)
    else:
        def vec(a):
            return " ".join(repr(float(c)) for c in a)
        top = z0 + 3 * A
        lines = ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
                 "comm_modify vel yes",
                 f"region box block -0.1 0.1 -0.1 0.1 {-2 * A!r} {top!r}",
                 "create_box 2 box", f"create_atoms 1 single 0 0 {z0!r} units box",
                 f"set atom 1 diameter {2 * A!r}", f"set atom 1 density {RHO!r}",
                 f"set atom 1 vx {v[0]!r} vy {v[1]!r} vz {v[2]!r}",
                 f"set atom 1 omega {vec(omega)}"]
        if partner == "wall":
            lines += [f"fix w all wall/gran/luding {p.pair_coeff()} zplane 0 NULL",
                      "fix_modify w energy yes"]
        else:
            lines += ["create_atoms 2 single 0 0 0 units box",
                      f"set atom 2 diameter {2 * BIG!r}", f"set atom 2 density {RHO!r}",
                      f"neighbor {0.1 * A!r} bin", "pair_style gran/luding",
                      f"pair_coeff * * {p.pair_coeff()}"]
        path = tmp_path / f"{tag}.txt"
        vals = " ".join(f"$({c}:%.17g)" for c in COLS)
        lines += ["compute omega all property/atom omegax omegay omegaz",
                  "compute spin all reduce sum c_omega[1] c_omega[2] c_omega[3]",
                  "fix nve all nve/sphere", f"fix g all gravity {G!r} vector 0 0 -1"]
        if partner == "grain":                      # after gravity: it zeroes the big grain's
            lines += ["group big id 2", "fix hold big freeze"]
        lines += [f"timestep {dt!r}", "thermo_modify norm no",
                  f'fix rec all print {every} "$(time:%.17g) {vals} $(pe:%.17g)" '
                  f"file {path} screen no", f"run {steps}"]
        walls_lammps.run_in_process("\n".join(lines))
        out = np.loadtxt(path, comments="#", ndmin=2)
    out[:, 1] -= out[0, 1]
    return out, dt


def _stop(rows, col):
    """Interpolated time and position (column col - 3 of the velocity col) at the
    first sign change of the velocity in column col."""
    v = rows[:, col]
    k = int(np.flatnonzero(v <= 0.0)[0])
    f = v[k - 1] / (v[k - 1] - v[k])
    return rows[k - 1, 0] + f * (rows[k, 0] - rows[k - 1, 0]), k


ENGINES = ["lammps", "reference"]
PARTNERS = ["wall", "grain"]
# the reference engine takes 3-8 s for a roll to a stop and back (5000-8000 steps)
ENGINES_SLOW_REFERENCE = ["lammps", pytest.param("reference", marks=pytest.mark.slow)]


# ========================================================= rolling to a stop
@pytest.mark.parametrize("partner", PARTNERS)
@pytest.mark.parametrize("engine", ENGINES_SLOW_REFERENCE)
@pytest.mark.parametrize("adhesive", [False, True], ids=["no-adhesion", "adhesion"])
def test_rolling_stops_after_the_distance_of_the_shifted_limit_and_springs_back_by_the_reset(
        engine, partner, adhesive, tmp_path):
    """A sphere rolling without slipping at v0 = 3 cm/s stops after
    ``s = v0^2 / (2 (5/7) mu_r g (1 + (fa + kc delta)/(m g)))`` (docs/model.md
    sec. 12; the derivation and the bias bound are in the module docstring), with
    mu_r = 0.1 and kc delta = m g + fa (kc = k1): the load is twice (no adhesion) or,
    with fa = 2 m g, six times the weight, and s = 0.29 a or 0.10 a.  Tolerance
    0.4 %; measured <= 0.12 % (+0.012 %, +0.11 % on the wall, +0.030 %, +0.12 % on
    the grain).  The deceleration fitted over the middle half of the stop is the
    same to 0.07 % (the slip transient is over; measured <= 0.021 %, 1e-13 on the
    wall).  Released, it rolls back by ``mu_r L (1/kr + (5/7)/kt)`` (the rolling
    spring was reset to ``-f_r / kr`` on the limit, the tangential one held the
    decelerating force) within 0.15 % (the residual rocking after 20 ms of
    damping; measured <= 0.042 %, its peak-to-peak 0.05 % of that distance,
    required below 0.2 %); an unreset spring would take it back by s, 1000
    times more."""
    fa = 2.0 * M * G if adhesive else 0.0
    p = _law(fa=fa, kr=100.0, mu_r=0.1, gamma_r=0.01)
    L = _load(p)
    decel = 5.0 / 7.0 * p.mu_r * L / M
    assert decel == pytest.approx(5.0 / 7.0 * p.mu_r * G * (1 + (fa + p.kc * (M * G + fa)
                                                                / p.k1) / (M * G)), rel=1e-14)
    v0 = 0.03
    s = v0 ** 2 / (2.0 * decel)
    t_stop = v0 / decel
    dt = p.recommended_dt(M)
    steps = int((t_stop + 0.02) / dt)
    rows, _ = _on_plane(engine, p, partner, [v0, 0.0, 0.0], [0.0, v0 / A, 0.0], steps, 1,
                        tmp_path)
    t_end, k = _stop(rows, 4)
    x_end = rows[k - 1, 1] + (rows[k, 1] - rows[k - 1, 1]) * (t_end - rows[k - 1, 0]) / dt
    print(f"\n{engine} {partner} fa={fa:.3g}: s {x_end / s - 1:+.2e}, ", end="")
    assert x_end == pytest.approx(s, rel=0.004)
    mid = (rows[:, 0] > 0.25 * t_end) & (rows[:, 0] < 0.75 * t_end)
    slope = np.polyfit(rows[mid, 0], rows[mid, 4], 1)[0]
    print(f"decel {-slope / decel - 1:+.2e}, ", end="")
    assert -slope == pytest.approx(decel, rel=7e-4)
    # it rolled (the contact point at rest): v = a w
    assert rows[k // 2, 4] == pytest.approx(A * rows[k // 2, 8], rel=1e-3)
    back = x_end - np.mean(rows[-200:, 1])
    expected = p.mu_r * L * (1.0 / p.kr + 5.0 / 7.0 / p.kt)
    print(f"back {back / expected - 1:+.2e} ptp {np.ptp(rows[-200:, 1]) / expected:.2e}")
    assert back == pytest.approx(expected, rel=1.5e-3)
    assert np.ptp(rows[-200:, 1]) < 2e-3 * expected             # it has come to rest


# ========================================================= twisting to a stop
@pytest.mark.parametrize("partner", PARTNERS)
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("adhesive", [False, True], ids=["no-adhesion", "adhesion"])
def test_spin_about_the_normal_decelerates_at_five_halves_mu_o_L_over_m_a(
        engine, partner, adhesive, tmp_path):
    """A sphere spinning about the contact normal at w0 = 20 /s decelerates at
    ``dw/dt = -(5/2) mu_o L / (m a)`` (docs/model.md sec. 12; ``I dw/dt = -a' mu_o
    L`` with a' = a, module docstring), mu_o = 0.1, without (L = 2 m g) and with
    adhesion (fa = 2 m g, L = 6 m g): the fitted deceleration within 3e-4 (a' = a
    (1 - 1e-4) on the big grain; measured 1.00e-4 there, 4e-14 on the wall) and
    the angle turned until it stops, ``w0^2 / (2 * that)``, within 3e-4 (the
    spring needs ~1 step to reach its limit; measured 1.00e-4 on the grain, 4e-11
    on the wall).  Then the twisting spring, reset onto its limit (``xi_o = -f_o /
    ko``), turns it back by ``mu_o L / (ko a')`` (5e-4, measured <= 1.54e-4;
    without the reset it would unwind the whole angle, 200 times more)."""
    fa = 2.0 * M * G if adhesive else 0.0
    p = _law(fa=fa, kr=100.0, mu_r=0.1, gamma_r=0.01, ko=100.0, mu_o=0.1, gamma_o=0.01)
    L = _load(p)
    alpha = 2.5 * p.mu_o * L / (M * A)
    w0 = 20.0
    t_stop = w0 / alpha
    dt = p.recommended_dt(M)
    rows, _ = _on_plane(engine, p, partner, [0.0, 0.0, 0.0], [0.0, 0.0, w0],
                        int((t_stop + 0.012) / dt), 1, tmp_path)
    t_end, k = _stop(rows, 9)
    mid = (rows[:, 0] > 0.25 * t_end) & (rows[:, 0] < 0.75 * t_end)
    slope = np.polyfit(rows[mid, 0], rows[mid, 9], 1)[0]
    # the angle turned: the trapezoid rule on the per-step spins, to the stop
    phi = np.concatenate([[0.0], np.cumsum(0.5 * (rows[1:, 9] + rows[:-1, 9]) * dt)])
    phi_end = phi[k - 1] + 0.5 * rows[k - 1, 9] * (t_end - rows[k - 1, 0])
    back = phi_end - np.mean(phi[-200:])
    arm = A if partner == "wall" else A * BIG / (A + BIG)
    print(f"\n{engine} {partner} fa={fa:.3g}: alpha {-slope / alpha - 1:+.2e}, angle "
          f"{phi_end / (w0 ** 2 / (2 * alpha)) - 1:+.2e}, back "
          f"{back / (p.mu_o * L / (p.ko * arm)) - 1:+.2e}")
    assert -slope == pytest.approx(alpha, rel=3e-4)
    assert phi_end == pytest.approx(w0 ** 2 / (2.0 * alpha), rel=3e-4)
    assert back == pytest.approx(p.mu_o * L / (p.ko * arm), rel=5e-4)
    assert np.max(np.abs(rows[:, 4:6])) < 1e-9 * A * w0        # no slip: it only spins


# ========================================================= springing back
def _slow_mode(kt, kr):
    """lambda = m omega^2 of the rolling (slow) mode: the smaller root of
    0.4 lambda^2 - (1.4 kt + kr) lambda + kt kr = 0 (module docstring)."""
    b = 1.4 * kt + kr
    return (b - math.sqrt(b * b - 1.6 * kt * kr)) / 0.8


@pytest.mark.parametrize("partner", PARTNERS)
@pytest.mark.parametrize("engine", ENGINES)
def test_small_rolling_and_twisting_spring_back_at_the_spring_frequencies(engine, partner,
                                                                          tmp_path):
    """Below the limits a rolled (twisted) sphere oscillates on the rolling
    (twisting) spring.  Rolling: the slow normal mode of m x'' = -kt (x - u),
    (2/5) m u'' = kt (x - u) - kr u (module docstring), started pure (u'/x' = 1 -
    lambda/kt) with kt = 8 kr, where lambda = 0.6705 kr, 6.1 % below the
    rolling-without-slipping 5 kr / 7 (the restoring torque a^2 kr theta on I + m a^2):
    the tangential spring lets the contact creep.  Twisting: omega^2 = 2.5 ko / m.
    No damping, amplitudes at 30 % of the limits (mu_r L / kr, mu_o L / ko).  The
    periods from the zero crossings of v_x and w_z over 4 rolling periods within
    3e-4 (measured <= 9.1e-5, on the grain, whose a' = a (1 - 1e-4); 1.6e-5 on
    the wall), and since nothing dissipates, ke + rotational ke + pe
    (which holds 0.5 kt |xi|^2 + 0.5 kr |xi_r|^2 + 0.5 ko xi_o^2) stays within 1e-3
    of the oscillation energy (velocity Verlet, O((omega dt)^2); measured 5e-5)."""
    kr, ko = KT / 8.0, 20.0
    p = _law(gamma_t=0.0, kr=kr, mu_r=0.1, gamma_r=0.0, ko=ko, mu_o=0.1, gamma_o=0.0)
    L = _load(p)
    lam = _slow_mode(p.kt, kr)
    assert lam / kr == pytest.approx(0.6705, abs=1e-4)
    w_roll, w_twist = math.sqrt(lam / M), math.sqrt(2.5 * ko / M)
    u_max = 0.3 * p.mu_r * L / kr                 # rolling-spring amplitude (xi_r = u)
    x_max = u_max / (1.0 - lam / p.kt)
    th_max = 0.3 * p.mu_o * L / (ko * A)          # twist amplitude (xi_o = a theta)
    v0 = w_roll * x_max
    omega = [0.0, w_roll * u_max / A, w_twist * th_max]
    dt = p.recommended_dt(M)
    rows, _ = _on_plane(engine, p, partner, [v0, 0.0, 0.0], omega,
                        int(4.2 * 2 * math.pi / w_roll / dt), 1, tmp_path)

    def period(col):
        v = rows[:, col]
        k = np.flatnonzero((v[:-1] > 0) & (v[1:] <= 0))          # downward crossings
        t = rows[k, 0] + dt * v[k] / (v[k] - v[k + 1])
        return (t[-1] - t[0]) / (len(t) - 1)

    got_r, got_o = period(4), period(9)
    print(f"\n{engine} {partner}: rolling period {got_r * w_roll / (2 * math.pi) - 1:+.2e}, "
          f"twisting {got_o * w_twist / (2 * math.pi) - 1:+.2e}", end=", ")
    assert got_r == pytest.approx(2 * math.pi / w_roll, rel=3e-4)
    assert got_o == pytest.approx(2 * math.pi / w_twist, rel=3e-4)
    ke = 0.5 * M * np.sum(rows[:, 4:7] ** 2, axis=1) + 0.2 * M * A * A * np.sum(
        rows[:, 7:10] ** 2, axis=1)
    e = ke + rows[:, 10]
    spring = rows[:, 10] - rows[0, 10]            # the static normal energy is constant
    print(f"energy {np.max(np.abs(e - e[0])) / ke[0]:.2e}")
    assert np.max(np.abs(e - e[0])) < 1e-3 * ke[0]
    assert np.max(spring) > 0.9 * ke[0]            # the springs hold the energy in turn


# ===================================================================== Params
ROLL = dict(kr=20.0, mu_r=0.1, gamma_r=5e-4)
TWIST = dict(ko=10.0, mu_o=0.05, gamma_o=2e-4)
FRICTION = dict(kt=40.0, mu=0.4, gamma_t=1e-3)


def test_params_rolling_and_twisting_validate_default_off_and_need_friction():
    """Off by default; each triple all or nothing; kr, ko > 0, mu_r, mu_o, gamma_r,
    gamma_o >= 0 (the pair_coeff rules); either needs tangential friction. The
    message names the parameter, the value and the rule."""
    p = Params.reference(**FRICTION)
    assert p.rolling is None and p.twisting is None
    q = Params.reference(**FRICTION, **ROLL, **TWIST)
    assert q.rolling == (20.0, 0.1, 5e-4) and q.twisting == (10.0, 0.05, 2e-4)
    assert Params.reference(**FRICTION, kr=1, mu_r=0, gamma_r=0).mu_r == 0.0
    for kw, words in [(dict(kr=0.0, mu_r=0.1, gamma_r=0.0), ["kr (0.0)", "> 0"]),
                      (dict(kr=-1.0, mu_r=0.1, gamma_r=0.0), ["kr (-1.0)", "> 0"]),
                      (dict(kr=1.0, mu_r=-0.1, gamma_r=0.0), ["mu_r (-0.1)", ">= 0"]),
                      (dict(kr=1.0, mu_r=0.1, gamma_r=-1e-3), ["gamma_r (-0.001)", ">= 0"]),
                      (dict(kr=1.0, mu_r=0.1), ["rolling", "missing: gamma_r"]),
                      (dict(ko=0.0, mu_o=0.1, gamma_o=0.0), ["ko (0.0)", "> 0"]),
                      (dict(ko=1.0, mu_o=float("inf"), gamma_o=0.0), ["mu_o", "finite"]),
                      (dict(ko=1.0, mu_o=0.1, gamma_o=-1.0), ["gamma_o (-1.0)", ">= 0"]),
                      (dict(mu_o=0.1), ["twisting", "missing: ko, gamma_o"])]:
        with pytest.raises(ValueError) as err:
            Params.reference(**FRICTION, **kw)
        assert all(w in str(err.value) for w in words), (words, str(err.value))
    for kw in (ROLL, TWIST):
        with pytest.raises(ValueError, match="needs tangential friction"):
            Params.reference(**kw)


def test_params_pair_coeff_words_round_trip():
    """``... tangential kt mu gamma_t rolling kr mu_r gamma_r twisting ko mu_o
    gamma_o`` with every number parsing back exactly (repr); each only when on."""
    p = Params.reference(**FRICTION, kr=100.0 / 3.0, mu_r=0.1, gamma_r=1e-4 / 3.0, **TWIST)
    words = p.pair_coeff().split()
    k, o = words.index("rolling"), words.index("twisting")
    assert o == k + 4 and words[k - 4] == "tangential"
    assert tuple(float(w) for w in words[k + 1:k + 4]) == p.rolling
    assert tuple(float(w) for w in words[o + 1:o + 4]) == p.twisting
    assert "rolling" not in Params.reference(**FRICTION, **TWIST).pair_coeff()
    assert "twisting" not in Params.reference(**FRICTION, **ROLL).pair_coeff()


def test_params_mixing_follows_the_tangential_rules():
    """docs/model.md sec. 2.2: kr, gamma_r, ko, gamma_o harmonic (0 if either is 0),
    mu_r, mu_o arithmetic; rolling (twisting) on for both types or for neither."""
    a = Params.reference(**FRICTION, kr=20.0, mu_r=0.1, gamma_r=5e-4, ko=10.0, mu_o=0.05,
                         gamma_o=2e-4)
    b = Params.reference(**FRICTION, kr=30.0, mu_r=0.06, gamma_r=2e-4, ko=15.0, mu_o=0.08,
                         gamma_o=0.0)
    m = a.mixed(b)
    assert m.kr == 2 * 20.0 * 30.0 / 50.0 and m.ko == 2 * 10.0 * 15.0 / 25.0
    assert m.gamma_r == 2 * 5e-4 * 2e-4 / 7e-4 and m.gamma_o == 0.0
    assert m.mu_r == 0.5 * (0.1 + 0.06) and m.mu_o == 0.5 * (0.05 + 0.08)
    assert b.mixed(a) == m
    assert a.mixed(a).rolling == pytest.approx(a.rolling, rel=1e-15)   # 2aa/(a+a), rounded
    for one, other, word in [(a, Params.reference(**FRICTION, **TWIST), "rolling"),
                             (a, Params.reference(**FRICTION, **ROLL), "twisting")]:
        with pytest.raises(ValueError, match=f"{word} resistance is on for one type"):
            one.mixed(other)


def test_recommended_dt_includes_the_rotational_springs():
    """docs/model.md sec. 14: with rolling (twisting) resistance the shortest time
    includes pi sqrt(0.4 mr / kr) and pi 0.4 mr / gamma_r (ko, gamma_o likewise):
    the torque a'^2 kr per unit angle on the relative inertia, whose mass I_eff /
    a'^2 is at least 0.4 mr for solid spheres."""
    mr = M / 2.0
    soft = Params.reference(**FRICTION)
    assert Params.reference(**FRICTION, **ROLL, **TWIST).recommended_dt(mr) == \
        soft.recommended_dt(mr)                            # soft springs: kp decides
    for kw in (dict(kr=5000.0, mu_r=0.1, gamma_r=0.0), dict(ko=5000.0, mu_o=0.1, gamma_o=0.0)):
        p = Params.reference(**FRICTION, **kw)
        assert p.recommended_dt(mr) == pytest.approx(math.pi * math.sqrt(0.4 * mr / 5000.0) / 50,
                                                     rel=1e-15)
    for kw in (dict(kr=1.0, mu_r=0.1, gamma_r=1.0), dict(ko=1.0, mu_o=0.1, gamma_o=1.0)):
        p = Params.reference(**FRICTION, **kw)
        assert p.recommended_dt(mr) == pytest.approx(math.pi * 0.4 * mr / 50, rel=1e-15)


# ======================================================================= law
def _roll(kr=20.0, mu_r=0.1, gamma_r=0.0):
    return law.RollingCoeffs(kr, mu_r, gamma_r)


def _twist(ko=10.0, mu_o=0.05, gamma_o=0.0):
    return law.TwistingCoeffs(ko, mu_o, gamma_o)


def test_rolling_spring_holds_below_the_limit_and_is_reset_onto_it():
    """f_r = -(kr xi_r + gamma_r v_r) while |f_r| <= mu_r L; beyond, f_r = mu_r L along
    the trial force and xi_r = -f_r / kr (the reset); no load (L <= 0), no resistance;
    the spring is advanced by v_r dt in real steps only and projected onto the
    tangent plane always (docs/model.md sec. 12, the plane spring of sec. 10)."""
    n = np.array([[0.0, 0.0, 1.0]] * 3 + [[0.6, 0.0, 0.8]])
    vr = np.array([[1e-3, 0.0, 0.0]] * 3 + [[0.0, 1e-3, 0.0]])
    xi = np.array([[1e-6, 2e-6, 0.0], [1e-4, -1e-4, 0.0], [1e-6, 0.0, 0.0], [1e-6, 1e-6, 1e-6]])
    load = np.array([1e-2, 1e-3, -1e-3, 1.0])
    c, dt = _roll(gamma_r=2e-3), 1e-5
    r = law.rolling_resistance(c, n, vr, xi, load, dt)
    adv = xi + vr * dt
    adv[3] -= (adv[3] @ n[3]) * n[3]
    trial = -(20.0 * adv + 2e-3 * vr)
    assert list(r.slip) == [False, True, True, False]
    assert np.allclose(r.force[[0, 3]], trial[[0, 3]], rtol=1e-15, atol=0)
    assert np.linalg.norm(r.force[1]) == pytest.approx(0.1e-3, rel=1e-14)
    assert np.allclose(r.force[1] / np.linalg.norm(r.force[1]),
                       trial[1] / np.linalg.norm(trial[1]), rtol=1e-14)
    assert np.allclose(r.xi[1], -r.force[1] / 20.0, rtol=1e-15)        # the reset
    assert np.all(r.force[2] == 0.0) and np.all(r.xi[2] == 0.0)
    assert abs(r.xi[3] @ n[3]) < 1e-21                                  # in the plane
    r0 = law.rolling_resistance(c, n, vr, xi, load, dt, update=False)
    assert np.allclose(r0.xi[0], xi[0], rtol=1e-15)                     # setup: not advanced
    assert r.energy == pytest.approx(0.5 * 20.0 * np.sum(r.xi ** 2, axis=1), rel=1e-15)


def test_twisting_spring_holds_below_the_limit_and_is_reset_onto_it():
    """f_o = -(ko xi_o + gamma_o v_o), |f_o| <= mu_o L, on the limit xi_o = -f_o / ko."""
    vo = np.array([1e-3, -1e-3, 1e-3])
    xi = np.array([1e-6, -1e-3, 1e-6])
    load = np.array([1e-2, 1e-2, 0.0])
    c, dt = _twist(gamma_o=1e-3), 1e-5
    r = law.twisting_resistance(c, vo, xi, load, dt)
    adv = xi + vo * dt
    assert list(r.slip) == [False, True, True]
    assert r.force[0] == pytest.approx(-(10.0 * adv[0] + 1e-3 * vo[0]), rel=1e-15)
    assert r.force[1] == pytest.approx(0.05 * 1e-2, rel=1e-15)       # pushes xi_o back up
    assert r.xi[1] == pytest.approx(-r.force[1] / 10.0, rel=1e-15)
    assert r.force[2] == 0.0 and r.xi[2] == 0.0
    assert law.twisting_resistance(c, vo, xi, load, dt, update=False).xi[0] == xi[0]


def test_torques_are_the_same_seen_from_either_grain():
    """v_r = a' w x n and v_o = a' n . w do not change when i and j swap (n -> -n,
    w -> -w), so the springs are the same for both (LAMMPS copies them between
    partners); the torque on i is a' n x f_r + a' f_o n and the one on j (computed
    from j's side) its exact negative; nothing is computed for a term that is off."""
    rng = np.random.default_rng(5)
    n = rng.normal(size=(6, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    w = rng.normal(0.0, 50.0, (6, 3))
    arm = rng.uniform(2e-4, 6e-4, 6)
    xi_r = rng.normal(0.0, 1e-6, (6, 3))
    xi_o = rng.normal(0.0, 1e-6, 6)
    load = rng.uniform(0.0, 1e-3, 6)
    args = (_roll(gamma_r=1e-4), _twist(gamma_o=1e-4))
    i_side = law.resistance_torques(*args, n, w, arm, xi_r, xi_o, load, 1e-5)
    j_side = law.resistance_torques(*args, -n, -w, arm, xi_r, xi_o, load, 1e-5)
    assert np.array_equal(i_side.rolling.xi, j_side.rolling.xi)
    assert np.array_equal(i_side.twisting.xi, j_side.twisting.xi)
    assert np.array_equal(i_side.torque, -j_side.torque)
    assert np.array_equal(i_side.twisting_torque, j_side.twisting_torque)
    assert i_side.rolling.slip.any() and (~i_side.rolling.slip).any()
    expect = arm[:, None] * np.cross(n, i_side.rolling.force) + \
        (arm * i_side.twisting.force)[:, None] * n
    assert np.allclose(i_side.torque, expect, rtol=1e-14, atol=0)
    held = ~i_side.rolling.slip                 # advanced by v_r dt, projected onto the plane
    adv = xi_r + arm[:, None] * np.cross(w, n) * 1e-5
    adv -= np.sum(adv * n, axis=1)[:, None] * n
    assert np.allclose(i_side.rolling.xi[held], adv[held], rtol=1e-13, atol=0)
    off = law.resistance_torques(None, args[1], n, w, arm, None, xi_o, load, 1e-5)
    assert off.rolling is None and off.rolling_torque is None
    assert np.array_equal(off.torque, (arm * i_side.twisting.force)[:, None] * n)


# ================================================================ reference
def test_reference_springs_do_not_depend_on_which_grain_is_first():
    """Two spinning grains in contact with given springs: swapping the atom IDs
    (which one is i) gives the same torques on each grain and the same springs,
    and a rolling spring given as (2, 1) is the one given as (1, 2) (not negated,
    unlike the tangential spring)."""
    p = Params.reference(**FRICTION, **ROLL, **TWIST)
    x = [[0.0, 0.0, 0.0], [2 * A - 2e-6, 1e-5, 0.0]]
    v = [[0.0, 1e-3, 0.0], [1e-3, 0.0, 0.0]]
    w = [[10.0, -20.0, 30.0], [-5.0, 15.0, 40.0]]
    roll, twist = np.array([2e-7, -1e-7, 3e-8]), 1.5e-7
    hist = {(1, 2): (2e-6, 0)}
    xi_first = np.array([1e-7, -2e-8, 0.0])    # the tangential spring seen from x[0]
    out = []
    for ids, key in (((1, 2), (1, 2)), ((2, 1), (2, 1)), ((1, 2), (2, 1))):
        eng = ReferenceEngine(x, v, [A, A], [M, M], p, 1e-6, ids=ids, omega=w)
        ev = eng.evaluate(x, v, hist, omega=w, xi={ids: xi_first}, roll={key: roll},
                          twist={key: twist})
        assert len(ev.pairs) == 1 and ev.delta[0] > 0.0
        out.append(ev)
    ref = out[0]
    assert ref.roll_slip[0] == ref.twist_slip[0] == False      # noqa: E712 - springs act
    for ev in out[1:]:
        assert np.allclose(ev.torques, ref.torques, rtol=1e-13, atol=0)
        assert np.allclose(ev.roll_new[(1, 2)], ref.roll_new[(1, 2)], rtol=1e-13)
        assert ev.twist_new[(1, 2)] == pytest.approx(ref.twist_new[(1, 2)], rel=1e-13)
    # the engine's own history takes the springs in either key order, unchanged
    eng = ReferenceEngine(x, v, [A, A], [M, M], p, 1e-6, omega=w)
    eng.rolling_history, eng.twisting_history = {(2, 1): roll}, {(2, 1): twist}
    eng.tangential_history = {(2, 1): -xi_first}
    assert np.array_equal(eng.rolling_history[(1, 2)], roll)
    assert eng.twisting_history == {(1, 2): twist}
    assert np.array_equal(eng.tangential_history[(1, 2)], xi_first)
    # the rolling torque is reported on the lower ID: on x[1] when the IDs swap
    assert np.allclose(out[1].roll_torque[0], -ref.roll_torque[0], rtol=1e-13)
    assert out[1].twist_torque[0] == pytest.approx(ref.twist_torque[0], rel=1e-13)


def test_reference_without_resistance_keeps_no_rolling_state():
    """Nothing is computed for a term that is off: no rolling or twisting columns in
    the spring history, no such results; giving their history is an error."""
    p = Params.reference(**FRICTION)
    x = [[0.0, 0.0, 0.0], [2 * A - 2e-6, 0.0, 0.0]]
    eng = ReferenceEngine(x, np.zeros((2, 3)), [A, A], [M, M], p, 1e-6,
                          omega=[[0, 5.0, 0], [0, 0, 0]])
    eng.run(3)
    assert eng._hx.shape[1] == 3
    ev = eng.evaluate(x, np.zeros((2, 3)), eng.history, omega=[[0, 5.0, 0], [0, 0, 0]])
    assert ev.roll_torque is None and ev.twist_torque is None and ev.roll_new is None
    assert eng.rolling_history == {} and eng.twisting_history == {}
    with pytest.raises(ValueError, match="rolling history given"):
        eng.evaluate(x, np.zeros((2, 3)), {}, roll={(1, 2): [1e-7, 0, 0]})
    with pytest.raises(ValueError, match="no type pair has twisting"):
        eng.twisting_history = {(1, 2): 1e-7}
    only_roll = ReferenceEngine(x, np.zeros((2, 3)), [A, A], [M, M],
                                Params.reference(**FRICTION, **ROLL), 1e-6)
    assert only_roll._layout.width == 6 and only_roll._layout.twist is None
