"""Plane walls of the reference engine (mesocontact.engines.walls; docs/model.md sec. 11)
against independent sources: the paper's closed forms for a grain hitting a wall
(eqs. 27-29 with mr = m, a12 = 2a), Galilean invariance, energy conservation, and
LAMMPS's own evaluation of the moving wall's position variable.  The step-by-step
comparison with ``fix wall/gran/luding`` is in test_crosscheck.py.
"""

import math

import numpy as np
import pytest

from mesocontact import theory
from mesocontact.engines.reference import ReferenceEngine
from mesocontact.engines.walls import PlaneWall, WallHistory
from mesocontact.params import Params, sphere_mass

from conftest import REFERENCE_DENSITY, REFERENCE_RADIUS

A = REFERENCE_RADIUS
M = sphere_mass(A, REFERENCE_DENSITY)          # a grain on a wall: mr = m (sec. 11)
REF = Params.reference()                       # eta = 4, beta = 1


def drop(p, chi, steps_per_tc=1000, *, wall_moves=False, axis=2, side="lo"):
    """A grain meets a plane wall head-on at relative speed chi v_p (v_p with mr = m,
    a12 = 2a), the contact starting 0.37 of a step after the start.  Either the grain
    falls onto a fixed wall, or (``wall_moves``) a wall moving at that speed hits
    the resting grain.  Returns e = relative speed after / before, and the engine."""
    v0 = chi * p.v_p(M, 2.0 * A)
    dt = p.contact_time(M, "kp") / steps_per_tc
    sgn = 1.0 if side == "lo" else -1.0
    x = np.zeros((1, 3))
    x[0, axis] = sgn * (A + 0.37 * v0 * dt)
    v = np.zeros((1, 3))
    if wall_moves:
        wall = PlaneWall(p, axis, 0.0, side, velocity=sgn * v0)
    else:
        wall = PlaneWall(p, axis, 0.0, side)
        v[0, axis] = -sgn * v0
    eng = ReferenceEngine(x, v, [A], [M], p, dt, walls=[wall])
    eng.setup()
    reach = A - p.delta_a + v0 * dt
    for _ in range(200000):
        eng.step()
        s = eng.ntimestep
        gap = sgn * (eng.x[0, axis] - wall.position_at(s, dt))
        vrel = sgn * (eng.v[0, axis] - wall.normal_velocity_at(s, dt))
        if gap > reach and vrel > 0.0:
            return vrel / v0, eng
    raise AssertionError("the grain did not leave the wall")


# ------------------------------------------------------------ closed forms
@pytest.mark.parametrize("chi", [0.2, 0.34, 0.45, 1.37, 4.0])
def test_grain_on_a_wall_restitution_matches_eq27_28_with_mr_m_a12_2a(chi):
    """A grain hitting a plane wall is a pair with mr = m and a12 = 2a (docs/model.md
    sec. 11): e follows eq. 27 below the plastic limit and eqs. 28-29 beyond it
    (theory.restitution), with v_p = params.v_p(m, 2a) = 0.4118 m/s (sec. 9.7), on
    both sides of the sticking window (chi_c1 = 0.5, chi_c2 = 1.155).  Velocity
    Verlet makes an error O(dt^2) at each kink of the force (contact, limit branch,
    unloading, tensile, separation: five at most), so at dt = t_c(kp)/1000 the
    error is below 10 (dt/t_c)^2 = 1e-5 (measured <= 1.1e-6)."""
    assert REF.v_p(M, 2.0 * A) == pytest.approx(0.4118, rel=1e-3)
    e, eng = drop(REF, chi)
    assert abs(e - theory.restitution(REF.eta, REF.beta, chi)) < 1e-5
    assert not eng.wall_history.dmax.any()          # history cleared out of reach


def test_each_axis_and_side_gives_the_same_collision():
    """The wall law is isotropic: the six wall orientations (x, y, z; lo, hi) give
    the same restitution to round-off (1e-12; the motions are mirror images)."""
    es = [drop(REF, 1.37, 200, axis=k, side=s)[0] for k in range(3) for s in ("lo", "hi")]
    assert max(es) - min(es) < 1e-12


@pytest.mark.parametrize("chi", [0.34, 2.0])
def test_moving_wall_hitting_a_resting_grain_is_galilean_invariant(chi):
    """A wall moving at V onto a resting grain is the same collision as the grain
    hitting a fixed wall at V, seen from another frame: the wall's velocity enters
    the damping through vn (docs/model.md sec. 11), and with damping, plasticity and
    adhesion the two restitutions agree to round-off (1e-11; measured 5e-14 and
    1.5e-13; the moving wall's speed is (x(s) - x(s-1))/dt, V to round-off).
    (At chi = 1.37 this damped, adhesive grain sticks to the wall.)"""
    p = Params.reference(damping=5e-3, adhesion="reversible", fa=5e-7)
    e_fixed, _ = drop(p, chi)
    e_moving, _ = drop(p, chi, wall_moves=True)
    assert 0.0 < e_fixed < 1.0
    assert abs(e_moving - e_fixed) < 1e-11


def test_elastic_wall_conserves_energy_to_order_dt2():
    """kp == k1, no damping, no adhesion: the wall contact is a linear spring, so ke
    + pe (pe including the wall energy, docs/model.md sec. 7) is conserved by
    velocity Verlet to O(dt^2): halving dt divides the largest deviation by 4 (3.6
    to 4.4), and e = 1 to (dt/t_c)^2."""
    p = Params(k1=100.0, kp=100.0, kc=0.0, phi_f=0.05)
    devs = []
    for f in (50, 100):
        v0 = 0.1
        dt = p.contact_time(M, "k1") / f
        wall = PlaneWall(p, 2, 0.0, "lo")
        eng = ReferenceEngine([[0.0, 0.0, A + 0.37 * v0 * dt]], [[0.0, 0.0, -v0]], [A], [M],
                              p, dt, walls=[wall])
        eng.setup()
        e0, dev, touched = eng.ke + eng.pe, 0.0, False
        while not (touched and eng.x[0, 2] > A):
            eng.step()
            touched |= eng.pe > 0.0
            dev = max(dev, abs(eng.ke + eng.pe - e0) / e0)
        assert abs(eng.v[0, 2] / v0 - 1.0) < (1.0 / f) ** 2
        devs.append(dev)
    assert 3.6 < devs[0] / devs[1] < 4.4
    assert devs[1] < 1e-3


@pytest.mark.parametrize("spin, shear", [(30.0, 0.0), (0.0, 0.03)], ids=["spinning", "sheared"])
def test_sliding_grain_ends_rolling_with_two_sevenths_of_its_slip(spin, shear):
    """A grain resting on a frictional wall (docs/model.md secs. 10-11) either spins
    (w0 about y) or sits on a wall sheared at U along x.  Friction at the contact
    point (slip velocity v - v_w + n x a w, torque -a n x f_t) is the only horizontal
    force, and the angular momentum about the contact line, (2/5) a w + (v - v_w)
    per m a, is conserved (exactly by velocity Verlet: a linear invariant), so the
    grain ends rolling on the wall, v - v_w = a w = (2/7) a w0 - (5/7) U for a solid
    sphere (I = 2/5 m a^2): v = 2/7 a w0 when spinning, v = 2/7 U and w = -5/7 U/a
    when sheared.  After 1800 steps (slip ends near step 700 and the damped
    tangential spring settles) this holds to 1e-10 (measured 1e-14 and 2e-15)."""
    p = Params(k1=1000.0, kp=1000.0, kc=0.0, phi_f=0.05, damping=math.sqrt(1000.0 * M),
               kt=400.0, mu=0.5, gamma_t=2.0 * math.sqrt(400.0 * M / 3.5))
    g = 9.81
    wall = PlaneWall(p, 2, 0.0, "lo", shear=(shear, 0.0, 0.0))
    eng = ReferenceEngine([[0.0, 0.0, A - M * g / p.k1]], [[0.0, 0.0, 0.0]], [A], [M], p,
                          p.recommended_dt(M), gravity=[0.0, 0.0, -g], omega=[[0.0, spin, 0.0]],
                          walls=[wall])
    eng.run(1800)
    rolling = 2.0 / 7.0 * A * spin - 5.0 / 7.0 * shear
    scale = A * spin + shear
    assert abs((eng.v[0, 0] - shear) - rolling) < 1e-10 * scale
    assert abs(A * eng.omega[0, 1] - rolling) < 1e-10 * scale
    assert abs(eng.v[0, 1]) < 1e-15 and abs(eng.omega[0, 0]) < 1e-12


# -------------------------------------------------------- engine semantics
def test_setup_evaluations_do_not_write_wall_history():
    """LAMMPS's setup (run 0, the start of every run) computes the wall force but
    writes no history (docs/model.md sec. 3.3): run(0) leaves the wall history as it
    was, while the evaluation reports the loading dmax (the fix's contacts array
    does the same)."""
    p = REF
    wall = PlaneWall(p, 2, 0.0, "lo")
    delta = 1e-5
    eng = ReferenceEngine([[0.0, 0.0, A - delta]], [[0.0, 0.0, 0.0]], [A], [M], p, 1e-6,
                          walls=[wall])
    eng.run(0)
    assert not eng.wall_history.dmax.any()
    assert eng.f[0, 2] == pytest.approx(p.k1 * delta, rel=1e-12)      # eq. 6, first loading
    ev = eng.evaluate(eng.x, eng.v, {}, update=False)
    assert ev.walls.dmax[0, 0] == pytest.approx(delta, rel=1e-12)
    assert not ev.walls.history.dmax.any()
    ev = eng.evaluate(eng.x, eng.v, {}, update=True)
    assert ev.walls.history.dmax[0, 0] == pytest.approx(delta, rel=1e-12)
    assert ev.walls.force[0, 2] == pytest.approx(-p.k1 * delta, rel=1e-12)  # on the wall
    assert ev.walls.branch[0, 0] == 1 and ev.walls.ncontact[0] == 1


def test_moving_wall_lammps_variable_is_evaluated_bit_for_bit():
    """The moving wall's LAMMPS variable P+(V*DT)*step, evaluated by LAMMPS's variable
    parser, is exactly PlaneWall.position_at (same operations in the same order), for
    random positions, speeds, time steps and steps: the two engines place the wall
    identically."""
    from mesocontact.engines.lammps import open_lammps

    rng = np.random.default_rng(3)
    lmp = open_lammps()
    try:
        lmp.commands_list(["units si", "atom_style sphere", "region b block -1 1 -1 1 -1 1",
                           "create_box 1 b"])
        for k in range(20):
            w = PlaneWall(REF, k % 3, rng.normal() * 1e-2, ("lo", "hi")[k % 2],
                          velocity=rng.normal() * 0.3)
            dt = 10.0 ** rng.uniform(-7, -4)
            cmds = w.lammps_commands(f"w{k}", dt)
            assert cmds[0].startswith(f"variable w{k}_pos equal ")
            lmp.command(cmds[0])
            for s in (0, 1, 2, 17, 999, 123457):
                lmp.command(f"reset_timestep {s}")
                assert lmp.extract_variable(f"w{k}_pos") == w.position_at(s, dt)
    finally:
        lmp.close()


def test_lammps_commands_name_the_fix_words():
    p = Params.reference(damping=5e-3)
    fixed = PlaneWall(p, 0, -1e-3, "lo").lammps_commands("floor")
    assert fixed == [f"fix floor all wall/gran/luding {p.pair_coeff()} xplane -0.001 NULL",
                     "fix_modify floor energy yes"]
    lid = PlaneWall(p, 2, 5e-3, "hi", velocity=-0.01, shear=(0.0, 0.02, 0.0))
    cmds = lid.lammps_commands("lid", 1e-6, contacts=True)
    assert cmds[0] == "variable lid_pos equal 0.005+(-0.01*1e-06)*step"
    assert cmds[1].endswith("zplane NULL v_lid_pos shear y 0.02 contacts")


@pytest.mark.parametrize("kw, match", [
    (dict(axis=3), "axis"), (dict(axis=True), "axis"), (dict(axis=1.0), "axis"),
    (dict(side="top"), "side"), (dict(position=math.inf), "position"),
    (dict(position="0"), "position"), (dict(velocity=math.nan), "velocity"),
    (dict(shear=(0.0, 0.0, 1.0)), r"shear\[2\].*normal"), (dict(shear=(1.0,)), "shear"),
    (dict(params={"k1": 1}), "params"),
])
def test_plane_wall_rejects_bad_arguments_by_name(kw, match):
    args = dict(params=REF, axis=2, position=0.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        PlaneWall(**args)


def test_engine_rejects_walls_it_cannot_hold():
    x, v = [[0.0, 0.0, 2 * A]], [[0.0, 0.0, 0.0]]
    with pytest.raises(ValueError, match="periodic axis z"):
        ReferenceEngine(x, v, [A], [M], REF, 1e-6, box=[None, None, (0.0, 1.0)],
                        walls=[PlaneWall(REF, 2, 0.0)])
    with pytest.raises(ValueError, match="2-d"):
        ReferenceEngine([[0.0, 2 * A]], [[0.0, 0.0]], [A], [M], REF, 1e-6,
                        walls=[PlaneWall(REF, 2, 0.0)])
    with pytest.raises(ValueError, match="PlaneWall"):
        ReferenceEngine(x, v, [A], [M], REF, 1e-6, walls=["floor"])
    with pytest.raises(ValueError, match="two in-plane"):      # LAMMPS could not run it
        PlaneWall(REF, 2, 0.0, shear=(1.0, 1.0, 0.0))
    piston = PlaneWall(REF, 2, 0.0, velocity=1.0)
    for dt in (0.0, -1e-6, math.nan, None, "1e-6"):
        with pytest.raises(ValueError, match="dt"):
            piston.position_at(3, dt)
        with pytest.raises(ValueError, match="dt"):
            piston.normal_velocity_at(3, dt)
    with pytest.raises(ValueError, match="group"):
        piston.lammps_commands("w", 1e-6, group="a b")
    eng = ReferenceEngine(x, v, [A], [M], REF, 1e-6, walls=[PlaneWall(REF, 2, 0.0)])
    with pytest.raises(ValueError, match="shape"):
        eng.wall_history = WallHistory(np.zeros((2, 1)), np.zeros((2, 1)))
