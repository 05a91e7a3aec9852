"""fix wall/gran/luding ... mesh FILE move linear|rotate: a moving mesh carries grains
with its velocity at the contact point (docs/model.md sec. 11.1), and its global
vector reports the force and torque the grains exert on it.

* a grain resting on a disk that starts turning: with rolling locked by rolling
  resistance it is carried at the disk's speed at its radius; with friction alone
  it rolls without slipping at 2/7 of that speed (the impulse balance of a solid
  sphere, I = 2/5 m a^2);
* ``f_ID[4..6]`` is the torque about the pivot that balances the angular momentum
  the grains receive, ``f_ID[1..3]`` the force, ``f_ID[7]`` the contacts;
* ``move linear``: a floor moving up at constant speed lifts a resting grain at
  that speed, and a sideways-moving floor is ``zplane`` with ``shear``.
"""

import math

import numpy as np
import pytest

from lammps_helpers import A, LAW, M, grain, header, load, record, run_in_process
from mesocontact.meshes import disk, grid_square, write_stl

G = 9.81
BOX = (-0.02, 0.02, -0.02, 0.02, -0.01, 0.01)
PIVOT = (1e-3, 2e-3, 0.0)          # the disk's centre and axis point, off the origin
OMEGA = 10.0                        # rad/s
R0 = 5e-3                           # the grain's distance from the axis
# critical tangential damping of the slip (tangential mass m/3.5, kt = 28)
SLIP = f"{LAW} damping 5e-3 tangential 28 0.5 0.01"
LOCKED = f"{SLIP} rolling 28 0.5 0.01"
TORQUE = ("compute t all property/atom tqx tqy tqz fx fy fz\n"
          "compute tsum all reduce sum c_t[1] c_t[2] c_t[3]\n")


def spin_up(tmp_path, law, steps, tag, dt=2e-6):
    """A grain at rest on a disk (radius 15 mm, 64 triangles, centred at PIVOT) at
    distance R0 from its axis, at the disk's static overlap; the disk turns at OMEGA
    about +z through PIVOT from step 0.  Rows: step, x, y, vx, vy, z, the wall's
    global vector [1..7], the grain's force and torque."""
    path = tmp_path / "disk.stl"
    write_stl(path, disk(15e-3, 64, centre=PIVOT[:2]))
    delta = M * G / 100.0
    text = header(BOX) + grain(1, (PIVOT[0] + R0, PIVOT[1], A - delta))
    text += "fix 1 all nve/sphere\nfix g all gravity 9.81 vector 0 0 -1\n"
    text += (f"fix w all wall/gran/luding {law} mesh {path} move rotate {PIVOT[0]!r} "
             f"{PIVOT[1]!r} 0 0 0 1 {2 * math.pi / OMEGA!r}\n")
    text += f"timestep {dt!r}\n" + TORQUE
    rec = tmp_path / f"{tag}.txt"
    text += record(rec, "x[1]", "y[1]", "vx[1]", "vy[1]", "z[1]",
                   *[f"f_w[{k}]" for k in range(1, 8)],
                   "fx[1]", "fy[1]", "fz[1]", "c_tsum[1]", "c_tsum[2]", "c_tsum[3]")
    run_in_process(text + f"run {steps}\n")
    return load(rec)


def test_locked_rolling_is_carried_at_the_disk_speed(tmp_path):
    """Friction (mu = 0.5) and rolling resistance (mu_r = 0.5, kr = kt): once the
    short slip is over the grain turns with the disk, so its speed is the disk's
    surface speed at its radius, OMEGA r, within 1% (the issue's bound) over the
    last quarter of 20000 steps (40 ms, 0.4 rad of turning; the centripetal force
    m OMEGA^2 r = 0.05 m g is far below mu m g).  Measured: within 0.09% (the
    tangential and rolling springs stretch under the centripetal load and ring)."""
    rows = spin_up(tmp_path, LOCKED, 20000, "locked")
    r = np.hypot(rows[:, 1] - PIVOT[0], rows[:, 2] - PIVOT[1])
    speed = np.hypot(rows[:, 3], rows[:, 4])
    tail = slice(3 * len(rows) // 4, None)
    ratio = speed[tail] / (OMEGA * r[tail])
    print(f"\nlocked rolling: speed / (Omega r) = {ratio.min():.5f} .. {ratio.max():.5f}")
    assert np.all(np.abs(ratio - 1.0) <= 0.01)


def test_friction_alone_rolls_without_slipping_at_two_sevenths(tmp_path):
    """Friction alone: the slip stops when the contact point moves with the disk,
    v + a w x (-n) = U; the friction impulse J gives v = J/m and w a = 5 J /(2 m),
    so v = 2/7 U (U = OMEGA R0, the disk's speed under the grain at the start).
    A sphere rolling on a turntable then circles at 2/7 OMEGA with that speed.
    Checked over the last half of 20000 steps: |v| = 2/7 U within 1%.  Measured:
    4.4e-7 (the slip phase moves the grain by 1e-6 of R0)."""
    rows = spin_up(tmp_path, SLIP, 20000, "slip")
    speed = np.hypot(rows[:, 3], rows[:, 4])
    tail = slice(len(rows) // 2, None)
    ratio = speed[tail] / (2.0 / 7.0 * OMEGA * R0)
    print(f"\nfriction alone: speed / (2/7 Omega R0) - 1 = {ratio.min() - 1:.3g} .. {ratio.max() - 1:.3g}")
    assert np.all(np.abs(ratio - 1.0) <= 0.01)


def test_torque_output_balances_the_grains_angular_momentum(tmp_path):
    """``f_w[4..6]`` is the torque the grain exerts on the disk about its pivot: minus
    ((x - P) x F + tau) with F and tau the wall's force and torque on the grain (the
    grain's force less its weight; no other forces act).  ``f_w[1..3]`` is minus F,
    ``f_w[7]`` counts the contact.  Compared at every step to 1e-12 of the scale
    (m g for forces, m g R0 for torques); the torque about z, the drag that spins
    the grain up, must be nonzero while it slips.  Measured: 2e-16 relative."""
    rows = spin_up(tmp_path, LOCKED, 3000, "torque")
    x = np.stack([rows[:, 1] - PIVOT[0], rows[:, 2] - PIVOT[1], rows[:, 5]], 1)
    force = rows[:, 13:16] + np.array([0.0, 0.0, M * G])
    tau = rows[:, 16:19]
    expected = -(np.cross(x, force) + tau)
    scale_f, scale_t = M * G, M * G * R0
    assert np.abs(rows[:, 6:9] + force).max() <= 1e-12 * scale_f
    assert np.abs(rows[:, 9:12] - expected).max() <= 1e-12 * scale_t
    assert np.all(rows[1:, 12] == 1.0)
    # while slipping the disk feels the drag: a torque about z against its turning
    assert rows[100:, 11].max() < -1e-3 * scale_t


def test_floor_moving_up_lifts_a_resting_grain_at_its_speed(tmp_path):
    """``move linear 0 0 V``: a square floor rising at V = 0.02 m/s under a grain at
    rest on it (static overlap) carries it up at V: after the grain's contact
    settles (damping 0.05 kg/s, 3/4 of critical against k1), vz = V within 1e-3 V
    and z - V t stays at the static height (a - delta) within 1e-3 a over the
    last half of 20000 steps.  A ``zplane v_z`` wall would need a variable; the
    mesh moves by itself."""
    path = tmp_path / "floor.stl"
    write_stl(path, grid_square(-5 * A, 5 * A, -5 * A, 5 * A, 4))
    v = 0.02
    delta = M * G / 100.0
    rec = tmp_path / "lift.txt"
    text = header(BOX) + grain(1, (0.3 * A, 0.2 * A, A - delta))
    text += "fix 1 all nve/sphere\nfix g all gravity 9.81 vector 0 0 -1\n"
    text += (f"fix w all wall/gran/luding {LAW} damping 0.05 mesh {path} move linear 0 0 "
             f"{v!r}\ntimestep 2e-6\n" + record(rec, "z[1]", "vz[1]") + "run 20000\n")
    run_in_process(text)
    rows = load(rec)
    t = rows[:, 0] * 2e-6
    tail = slice(len(rows) // 2, None)
    assert np.abs(rows[tail, 2] - v).max() <= 1e-3 * v
    assert np.abs(rows[tail, 1] - v * t[tail] - (A - delta)).max() <= 1e-3 * A


def test_sideways_moving_floor_is_zplane_with_shear(tmp_path):
    """``move linear VX VY 0`` of a flat floor drags grains as ``zplane 0 NULL shear x
    VX`` does (the wall's velocity at the contact point enters the slip): a
    sliding, spinning grain with friction, 10000 steps, agrees to 1e-12 a (the
    mesh's positions shift by V t, the contact geometry does not change)."""
    path = tmp_path / "floor.stl"
    write_stl(path, grid_square(-0.02, 0.02, -0.02, 0.02, 3))
    delta = M * G / 100.0
    out = {}
    for tag, wall in (("plane", "zplane 0 NULL shear x 0.05"),
                      ("mesh", f"mesh {path} move linear 0.05 0 0")):
        rec = tmp_path / f"{tag}.txt"
        text = header(BOX) + grain(1, (0.0, 0.0, A - delta), (0.01, 0.02, 0.0), (5.0, 0, 3.0))
        text += "fix 1 all nve/sphere\nfix g all gravity 9.81 vector 0 0 -1\n"
        text += (f"fix w all wall/gran/luding {SLIP} {wall}\ntimestep 2e-6\n"
                 + record(rec, "x[1]", "y[1]", "z[1]", "vx[1]", "vy[1]") + "run 10000\n")
        run_in_process(text)
        out[tag] = load(rec)
    assert np.abs(out["plane"][:, 1:4] - out["mesh"][:, 1:4]).max() <= 1e-12 * A
    assert out["plane"][-1, 4] > 0.01      # dragged along x
