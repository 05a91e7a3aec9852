"""fix wall/gran/luding, moving walls: the wall's velocity at the contact point enters
vn and v_t (docs/model.md sec. 11).

Sliding on a sheared wall sits on the adhesion-shifted Coulomb limit
mu (f_hys + kc delta) (sec. 10) with the impulse and stick time of a solid
sphere; a region plane moving onto a grain is a fixed-wall impact (Galilean
invariance), as is a variable zplane; a region conveyor is a sheared zplane; a
rotating region cylinder is a sheared zcylinder; ``wiggle`` is the variable
position it describes.
"""

import math

import numpy as np
import pytest

from lammps_helpers import (
    A, G, K1, KC, LAW, M, SPIN, SPIN_STATE, TC_KP, grain, header, load, record, run_in_process,
    run_track)


def test_sliding_on_a_sheared_wall_sits_on_the_adhesion_shifted_coulomb_limit(tmp_path):
    """A grain rests under gravity on ``zplane 0 NULL shear x V`` (V = 0.1 m/s),
    with reversible adhesion fa = 5e-5 N and friction mu = 0.4.  It starts at
    its static overlap on first loading, k1 delta - fa = m g, i.e.
    delta = (m g + fa) / k1 = 1.59e-6 m, at rest: the wall slides under it.

    docs/model.md sec. 10: while sliding, |f_t| = mu (f_hys + kc delta) with
    f_hys = k1 delta = m g + fa, i.e. f_t = mu (m g + fa)(1 + kc/k1) = 1.28e-4 N,
    twice the unshifted mu (m g + fa) and 2.9 times mu m g: the shift by fa
    and kc delta matters.  Checked each sliding step three ways:
    (1) |fx| of the grain (the only x force) against mu (f_n + fa + kc delta)
        with f_n = -f_w[3] (the fix's global vector: force on the wall) and
        delta = a - z from the geometry: 1e-12 relative (round-off of a
        handful of operations on forces of 1e-4 N);
    (2) against the closed form mu (m g + fa)(1 + kc/k1): 1e-9 relative (the
        grain is balanced to round-off: its z moves by < 1e-15 m);
    (3) f_w[1] = -fx (the force on the wall is the reaction), to round-off;
    and the kinematics: vx = f_t t / m (impulse) while sliding, and the slip
    v_x - a w_y - V, which grows at 3.5 f_t / m (solid sphere, I = 2/5 m a^2),
    ends at t_s = V m / (3.5 f_t) = 2.5 ms, after which |f_t| < limit (stick)."""
    fa, mu, V = 5e-5, 0.4, 0.1
    law = f"{LAW} adhesion reversible {fa!r} 100 tangential 100 {mu!r} 1e-3"
    delta0 = (M * G + fa) / K1
    dt = TC_KP / 100
    text = header((-0.05, 0.05, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A - delta0))
    text += (f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
             f"fix w all wall/gran/luding {law} zplane 0 NULL shear x {V!r}\n"
             f"timestep {dt!r}\n" + SPIN)
    path = tmp_path / "slide.txt"
    text += record(path, "z[1]", "vx[1]", "fx[1]", "c_spin[2]", "f_w[1]", "f_w[3]", "f_w[7]",
                   "fz[1]") + "run 700\n"
    run_in_process(text)
    r = load(path)
    step, z, vx, fx, wy, fw1, fw3, ncont = r[:, :8].T
    t = step * dt
    f_closed = mu * (M * G + fa) * (1.0 + KC / K1)
    t_slide = V * M / (3.5 * f_closed)
    sliding = (step >= 5) & (t < 0.9 * t_slide)      # the spring first stretches (2 steps)
    assert sliding.sum() > 200
    delta = A - z
    limit = mu * (-fw3 + fa + KC * delta)
    d1 = np.abs(fx[sliding] - limit[sliding]).max() / f_closed
    d2 = np.abs(fx[sliding] - f_closed).max() / f_closed
    d3 = np.abs(fw1 + fx).max() / f_closed
    print(f"\nsliding: |fx - mu(f_n + fa + kc delta)| {d1:.3g}, |fx - closed form| {d2:.3g}, "
          f"|f_wall + fx| {d3:.3g} (relative to f_t = {f_closed:.4g} N); unshifted "
          f"mu f_n = {mu * M * G:.3g} N")
    assert np.all(fx[sliding] > 0.0)                   # dragged along +x, with the wall
    assert d1 <= 1e-12 and d2 <= 1e-9 and d3 <= 1e-12
    assert np.all(ncont == 1.0)
    assert abs(mu * -fw3[sliding].mean() - f_closed) > 0.5 * f_closed   # the shift matters
    # impulse: vx = f_t t / m (vx starts at 0; first steps below the limit: 2 dt slack)
    assert np.abs(vx[sliding] - f_closed * t[sliding] / M).max() <= f_closed * 2 * dt / M
    # the slip ends at t_s; afterwards the contact sticks below the limit
    slip = vx - A * wy - V
    stuck = np.flatnonzero(fx < (1.0 - 1e-6) * f_closed)
    t_stick = t[stuck[stuck > 5][0]]
    print(f"slip stops at {t_stick * 1e3:.4f} ms, closed form {t_slide * 1e3:.4f} ms")
    assert t_stick == pytest.approx(t_slide, rel=0.02)
    assert abs(slip[sliding][0] + V) < 0.05 * V


def approach_track(tmp_path, moving, V=0.12):
    """Head-on impact along z with damping and reversible adhesion: a grain at
    rest under a region plane moving up at V (``move NULL NULL v_zw``,
    moving = True), or under ``zplane v_zw NULL`` (moving = "zplane"), or a
    grain moving down at V onto a fixed ``region plane`` (moving = False).
    Rows (step, z, vz, dmax); the grain starts 3 steps of travel outside the
    adhesion range."""
    law = f"{LAW} damping 5e-3 adhesion reversible 5e-6 1"
    dt = TC_KP / 400
    z0 = A + 5e-6 + 3 * V * dt
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, z0), (0.0, 0.0, 0.0 if moving else -V))
    style = "region p"
    if moving == "zplane":
        text += f"variable zw equal {V!r}*time\n"
        style = "zplane v_zw NULL"
    elif moving:
        text += (f"variable zw equal {V!r}*time\n"
                 "region p plane 0 0 0 0 0 1 side in move NULL NULL v_zw\n")
    else:
        text += "region p plane 0 0 0 0 0 1 side in\n"
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} {style} contacts\n"
             f"timestep {dt!r}\ncompute dm all reduce max f_w[2]\n")
    path = tmp_path / f"approach_{moving}.txt"
    text += record(path, "z[1]", "vz[1]", "c_dm") + "run 3000\n"
    run_in_process(text)
    return load(path), V


def test_region_plane_moving_onto_a_resting_grain_is_a_fixed_wall_impact(tmp_path):
    """Galilean invariance with the region's velocity (docs/model.md sec. 11:
    the wall's velocity enters vn): a region plane moving at V onto a grain
    at rest is the impact of a grain at V on a fixed plane; so is a ``zplane``
    whose lo is the variable V t (its velocity: the backward difference of
    the variable over the last step).  Damping makes
    the wall velocity matter (f_visc = gamma_n vn; with vn from the grain's
    velocity alone the moving case would lose 5e-3 * 0.12 N of damping).
    e = (vz_end - V) / V (moving) and vz_end / V (fixed); the same peak dmax
    and the same dmax at every step.  Tolerance 1e-9: the region's velocity
    is the finite difference (dz(n) - dz(n-1)) / dt of V n dt, exact to
    n eps relative (1e-13 here), positions carry V t eps = 1e-20 m against
    dmax ~ 4e-5 m."""
    fixed, V = approach_track(tmp_path, False)
    e_fixed = fixed[-1, 2] / V
    assert fixed[:, 3].max() > 0 and 0.1 < e_fixed < 0.9
    for kind in (True, "zplane"):
        moving, _ = approach_track(tmp_path, kind)
        e_moving = (moving[-1, 2] - V) / V
        d_series = np.abs(moving[:, 3] - fixed[:, 3]).max() / fixed[:, 3].max()
        name = "moving region" if kind is True else "zplane v_zw"
        print(f"\ne fixed wall {e_fixed:.9f}, {name} {e_moving:.9f}; dmax series differ by "
              f"{d_series:.3g} of the peak")
        assert e_moving == pytest.approx(e_fixed, abs=1e-9)
        assert moving[:, 3].max() == pytest.approx(fixed[:, 3].max(), rel=1e-9)
        assert d_series <= 1e-9


def spinning_on_wall(law, style, dt, extra=""):
    """fix nve/sphere, ``extra`` fixes, the wall fix ``w``, the time step, the spin."""
    return (f"fix 1 all nve/sphere\n{extra}fix w all wall/gran/luding {law} {style}\n"
            f"timestep {dt!r}\n" + SPIN)


def conveyor_track(tmp_path, wall, runs, gap):
    """A grain under gravity on a floor sliding along x at V = 0.1 m/s: ``zplane
    0 NULL shear x V`` or a ``region plane`` with ``move v_xw NULL NULL``
    (x_w = V t); friction, damping, jump-in adhesion.  The grain starts at its
    static overlap (gap None) or ``gap`` above the floor at rest.  The run is
    split into ``runs`` equal runs.  Rows (step, x, z, vx, vz, wy)."""
    law = f"{LAW} damping 2e-3 adhesion jumpin 2e-5 1 tangential 100 0.4 1e-3"
    V, dt = 0.1, TC_KP / 100
    z0 = A - (M * G + 2e-5) / K1 if gap is None else A + gap
    text = header((-0.05, 0.05, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, z0))
    if wall == "region":
        text += (f"variable xw equal {V!r}*time\n"
                 "region p plane 0 0 0 0 0 1 side in move v_xw NULL NULL\n")
        style = "region p"
    else:
        style = f"zplane 0 NULL shear x {V!r}"
    text += spinning_on_wall(law, style, dt, f"fix g all gravity {G!r} vector 0 0 -1\n")
    return run_track(text, tmp_path / f"conveyor_{wall}_{runs}_{gap}.txt",
                     ("x[1]", "z[1]", "vx[1]", "vz[1]", "c_spin[2]"), 600, runs)


@pytest.mark.parametrize("runs, gap", [(1, 1e-9), (3, None)],
                         ids=["one run, contact after step 0", "three runs, in contact"])
def test_region_plane_sliding_in_its_plane_is_a_sheared_zplane(tmp_path, runs, gap):
    """A region plane translating along x at V (``move v_xw NULL NULL``) is the
    same wall as ``zplane 0 NULL shear x V``: the region's velocity at the
    contact point enters v_t (docs/model.md sec. 11), so friction drags the
    grain the same way.  The trajectory (x, z, vx, vz, w_y) must agree to
    1e-10 of the scale (a, V, V/a): the region's velocity is a finite
    difference of V n dt, exact to ~n eps = 1e-13 relative.  Once with the
    grain landing after step 0 in one run (it falls 1 nm, 3 steps); once
    resting on the wall (at its static overlap) from
    step 0 with the run split in three, so each run's setup evaluates the
    wall force with the region's velocity too (the zplane's shear velocity
    is V at every setup)."""
    shear = conveyor_track(tmp_path, "zplane", runs, gap)
    region = conveyor_track(tmp_path, "region", runs, gap)
    assert shear.shape == region.shape == (601, 6)
    scale = np.array([A, A, 0.1, 0.1, 0.1 / A])
    diff = np.abs(region[:, 1:] - shear[:, 1:]) / scale
    worst = np.unravel_index(np.argmax(diff), diff.shape)
    print(f"\n{runs} run(s): region vs shear max difference {diff.max():.3g} of the scale "
          f"(column {'x z vx vz wy'.split()[worst[1]]}, step {int(shear[worst[0], 0])})")
    assert shear[-1, 3] > 0.01          # the floor dragged the grain
    assert diff.max() <= 1e-10


def turning_track(tmp_path, kind, runs=1):
    """A grain inside a cylinder of radius R = 4 a turning about z: ``zcylinder R
    shear x Vs`` or ``region cylinder ... side in rotate v_theta`` (theta =
    Omega t, Omega = -Vs/R: the zcylinder's shear x turns it clockwise).  The
    grain is pushed onto the side, sticks (jump-in adhesion, damping) and is
    dragged along (friction).  The normal law is elastic (kp = k1), where a12
    does not enter (delta_p is infinite), so the two walls' curvature
    conventions cannot differ: only their velocities are compared.  Rows
    (step, x y z vx vy vz wz)."""
    R, Vs = 4 * A, 0.05
    law = "100 100 100 0.05 damping 0.03 adhesion jumpin 2e-4 4 tangential 80 0.4 1e-3"
    dt = TC_KP / 200
    text = header((-R, R, -R, R, -1e-3, 1e-3))
    text += grain(1, (R - A - 2e-6, 0.0, 0.0), (0.01, 0.0, 0.0))
    if kind == "region":
        text += (f"variable theta equal {-Vs / R!r}*time\n"
                 f"region c cylinder z 0 0 {R!r} -1 1 side in open 1 open 2 "
                 "rotate v_theta 0 0 0 0 0 1\n")
        style = "region c"
    else:
        style = f"zcylinder {R!r} shear x {Vs!r}"
    text += spinning_on_wall(law, style, dt)
    return run_track(text, tmp_path / f"turn_{kind}_{runs}.txt",
                     SPIN_STATE[:6] + ("c_spin[3]",), 2400, runs), Vs


def test_rotating_region_cylinder_is_a_sheared_zcylinder(tmp_path):
    """docs/model.md sec. 11: the wall's velocity at the contact point enters
    vn and v_t.  A ``region cylinder`` rotating about its axis (``rotate``;
    the region reports omega x (contact point - axis)) and ``zcylinder R
    shear x Vs`` (surface speed Vs) are the same wall when Omega R = -Vs:
    a grain that sticks to the inside and is dragged around must follow the
    same path to 1e-9 of the scale (a, Vs, Vs/a): the region's angular
    velocity is a finite difference of Omega n dt (n eps relative), and its
    contact point is computed from the rotated frame (round-off of R).
    The grain starts 2 um off the wall, so the paths part only through the
    walls' motion in contact (the region's velocity at the setup of a run is
    its motion over the last step, as for a sheared wall: the conveyor test
    checks it in contact from step 0)."""
    zcyl, Vs = turning_track(tmp_path, "zcylinder")
    region, _ = turning_track(tmp_path, "region")
    scale = np.array([A] * 3 + [Vs] * 3 + [Vs / A])
    diff = np.abs(region[:, 1:] - zcyl[:, 1:]) / scale
    angle = math.atan2(zcyl[-1, 2], zcyl[-1, 1])
    print(f"\nrotating region cylinder vs zcylinder shear: max difference {diff.max():.3g} of "
          f"the scale; the grain was carried {math.degrees(angle):.1f} degrees around")
    assert angle < -0.02                 # clockwise, with the wall (Omega < 0)
    assert diff.max() <= 1e-9


def test_wiggle_is_the_variable_position_it_describes(tmp_path):
    """``wiggle z A T`` moves a zplane to lo + A (1 - cos(2 pi t / T)) with
    velocity A (2 pi/T) sin(2 pi t / T) (time from the fix's definition).  A
    grain glued to the floor (jump-in adhesion, at rest at its static
    overlap, damping) on a wiggling floor must follow the same path as on
    ``zplane v_z NULL`` with that variable: the positions are equal; the
    velocities differ by the variable's backward difference over a step,
    up to A w^2 dt / 2 = 2.3e-7 m/s here (w = 2 pi/T = 314 rad/s, dt = 4.7e-6
    s), which through the damping (gamma_n = 0.05 kg/s) and the spring k1 moves
    the grain by up to gamma_n A w^2 dt / (2 k1) = 1.16e-10 m = 1.16e-4 A
    (A = 1 um, T = 20 ms, well below the contact's resonance w0 = sqrt(k1/m) =
    2995 rad/s; 2 periods).  Measured 1.16e-4 A; tolerance 3e-4 A.  The grain
    does follow the floor: its z swings by 2 A / (1 - (w/w0)^2) (the spring's
    quasi-static response, 1.1 % above 2 A), measured 0.12 % below it (the
    start from rest and the damping); tolerance 0.5 %."""
    amp, period = 1e-6, 2e-2
    fa = 2e-4
    law = f"{LAW} damping 0.05 adhesion jumpin {fa!r} 4"
    dt = TC_KP / 100
    z0 = A - (M * G + fa) / K1
    paths = {}
    for kind in ("wiggle", "variable"):
        text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01)) + grain(1, (0.0, 0.0, z0))
        if kind == "wiggle":
            style = f"zplane 0 NULL wiggle z {amp!r} {period!r}"
        else:
            text += f"variable z equal {amp!r}*(1-cos(2*PI*time/{period!r}))\n"
            style = "zplane v_z NULL"
        text += (f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
                 f"fix w all wall/gran/luding {law} {style}\ntimestep {dt!r}\n")
        paths[kind] = tmp_path / f"{kind}.txt"
        text += record(paths[kind], "z[1]", "vz[1]") + f"run {int(2 * period / dt)}\n"
        run_in_process(text)
    w, v = load(paths["wiggle"]), load(paths["variable"])
    dz = np.abs(w[:, 1] - v[:, 1]).max()
    swing = w[:, 1].max() - w[:, 1].min()
    print(f"\nwiggle vs variable floor: max |dz| {dz:.3g} m = {dz / amp:.3g} A; swing "
          f"{swing / amp:.4f} A")
    w_floor, w0 = 2 * math.pi / period, math.sqrt(K1 / M)
    assert dz <= 3e-4 * amp
    assert swing == pytest.approx(2 * amp / (1 - (w_floor / w0) ** 2), rel=5e-3)


def test_a_wall_that_follows_an_atom_has_that_atom_s_speed(tmp_path):
    """``zplane v_z NULL`` with ``v_z`` reading the system's state (``z[2]`` of a
    marker atom moving at V, outside the fix's group) must give the wall the
    marker's speed, as ``v_z = V*time`` does: a piston rising at V = 0.05 m/s
    onto a grain at rest (damping 0.05 kg/s, so the wall speed enters the
    force).  The grain starts out of reach (no contact at the setup, where the
    state-reading variable has no previous value), and the two runs must
    agree: the wall force every step to 1e-9 of its largest value (the
    marker's position is integrated, V*time is computed: round-off apart).
    Re-evaluating such a variable at the previous step would give it no speed,
    and the damping force would differ by gamma_n V = 2.5e-3 N."""
    V, law = 0.05, f"{LAW} damping 0.05"
    dt = TC_KP / 100
    forces = {}
    for kind in ("time", "marker"):
        text = header((-0.01, 0.01, -0.01, 0.01, -0.005, 0.01))
        text += grain(1, (0.0, 0.0, A + 2e-5)) + grain(2, (0.005, 0.005, 0.0), (0.0, 0.0, V))
        text += "group g1 id 1\ngroup g2 id 2\n"
        text += (f"variable z equal {V!r}*time\n" if kind == "time" else
                 "variable z equal z[2]\n")
        text += (f"fix 1 all nve/sphere\nfix w g1 wall/gran/luding {law} zplane v_z NULL\n"
                 f"timestep {dt!r}\n")
        forces[kind] = tmp_path / f"{kind}.txt"
        text += record(forces[kind], "f_w[3]", "vz[1]") + "run 2000\n"
        run_in_process(text)
    t, m = load(forces["time"]), load(forces["marker"])
    fmax = np.abs(t[:, 1]).max()
    d = np.abs(t[:, 1] - m[:, 1]).max() / fmax
    print(f"\nwall force, marker-driven vs time-driven piston: {d:.3g} of the largest "
          f"{fmax:.3g} N; grain leaves at {t[-1, 2]:.4g} m/s")
    assert fmax > 1e-3                         # the piston struck the grain
    assert d <= 1e-9
