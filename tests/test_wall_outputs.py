"""What fix wall/gran/luding reports: its global vector (minus the wall forces on the
grains), the per-grain ``contacts`` array (following the branches of the law),
the wall virial in ``press`` (``fix_modify virial yes``), and its warnings
(unsafe time step with mr = m_i, too deep an overlap; docs/model.md sec. 14).
"""

import math
import re

import numpy as np
import pytest

from lammps_helpers import (
    A, G, K1, KC, KP, LAW, M, PHI_F, TC_KP, grain, header, load, record, run_in_process, run_lammps,
    v_p)
from mesocontact.engines.lammps import open_lammps


def test_global_vector_is_minus_the_sum_of_wall_forces_on_the_grains(tmp_path):
    """The fix's global vector is the force the grains exert on the lo wall
    (1-3) and the hi wall (4-6), and the number of contacts (7).  Newton's
    third law: it must equal minus the sum of the wall forces on the grains
    touching each side, and the count must equal the grains with delta > 0 by
    geometry.  Six grains (no pair style, no gravity: the wall is the only
    force), three thrown obliquely with spin at each wall of ``zplane 0 H``,
    friction and jump-in adhesion on, so all three components are nonzero.
    Tolerance 1e-12 of the largest force: a sum of six terms in another order."""
    law = f"{LAW} damping 5e-3 adhesion jumpin 1e-5 1 tangential 80 0.4 0"
    H = 6e-3
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3))
    for k in range(6):
        lo = k < 3
        z = (A + 2e-5 * (k + 1)) if lo else H - A - 2e-5 * (k - 2)
        vz = -0.1 * (1 + 0.3 * k) if lo else 0.1 * (1 + 0.2 * k)
        text += grain(k + 1, (-0.006 + 2.5e-3 * k, 0.001 * (k - 3), z),
                      (0.03 * (k - 2), -0.02 * k, vz), (30.0 * (k - 3), 10.0, -5.0 * k))
    mid = H / 2
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 {H!r}\n"
             f"timestep {TC_KP / 100!r}\n")
    for side, cond in (("lo", f"(z<{mid!r})"), ("hi", f"(z>{mid!r})")):
        for c in "xyz":
            text += f"variable f{c}{side} atom f{c}*{cond}\n"
    text += (f"variable touching atom (z<radius)+({H!r}-z<radius)\n"
             "compute s all reduce sum v_fxlo v_fylo v_fzlo v_fxhi v_fyhi v_fzhi v_touching\n")
    path = tmp_path / "tally.txt"
    text += record(path, *[f"f_w[{k}]" for k in range(1, 8)],
                   *[f"c_s[{k}]" for k in range(1, 8)]) + "run 800\n"
    run_in_process(text)
    r = load(path)
    fixv, sums = r[:, 1:8], r[:, 8:15]
    fmax = np.abs(sums[:, :6]).max()
    d = np.abs(fixv[:, :6] + sums[:, :6]).max() / fmax
    print(f"\nglobal vector + sum of wall forces: {d:.3g} of the largest force {fmax:.3g} N; "
          f"up to {int(fixv[:, 6].max())} contacts")
    assert d <= 1e-12
    assert np.array_equal(fixv[:, 6], sums[:, 6])
    # every component was exercised, on both walls, with several contacts at once
    assert np.all(np.abs(fixv[:, :6]).max(axis=0) > 1e-4 * fmax)
    assert fixv[:, 6].max() >= 3


@pytest.mark.parametrize("adhesion, order", [("reversible", [0, 4, 1, 2, 3, 4, 0]),
                                             ("jumpin", [0, 1, 2, 3, 4, 0])])
def test_per_atom_contacts_array_follows_the_branches_of_the_law(tmp_path, adhesion, order):
    """``contacts``: per grain delta dmax k2 branch fn of its wall contact.  A
    reference grain hits the floor at chi = 0.3 with reversible or jump-in
    adhesion (fa = 1e-5 N, kca = 1 N/m: range 1e-5 m), no damping.  Each step,
    against docs/model.md secs. 4-5 written out here (a12 = 2a,
    delta_p = kp/(kp-k1) phi_f a12):
      delta = a - z (geometry) within the range (beyond it the row is 0),
      and fn = fz (the only force on the grain);
      branch 0 beyond the range (fn = 0) and, with jump-in, in the range
      before the first contact (fn = 0: not yet touched, sec. 5), 4 in the
      range before (reversible) and after contact (fn = -fa - kca delta),
      1 on first loading (dmax = delta,
      fn = k1 delta - fa), 2 on unloading (dmax the peak overlap, k2 = k1 +
      (kp-k1) dmax/delta_p, fn = k2 (delta - delta0) - fa, delta0 =
      (1 - k1/k2) dmax), 3 on the tensile branch (fn = -kc delta - fa, dmax
      lowered to (delta + sqrt(delta^2 + 4 delta delta_p (k1+kc)/(kp-k1)))/2);
      visited in the order 0 4 1 2 3 4 0 (reversible), 0 1 2 3 4 0 (jump-in).
    Tolerance 1e-12 of the force scale k1 dmax (a few roundings), 1e-9 of
    dmax for the tensile dmax (a square root of nearly cancelling terms)."""
    fa, kca = 1e-5, 1.0
    law = f"{LAW} adhesion {adhesion} {fa!r} {kca!r}"
    a12 = 2 * A
    delta_p = KP / (KP - K1) * PHI_F * a12
    v = 0.3 * v_p(a12)
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (0.0, 0.0, A + fa / kca + 3 * v * TC_KP / 400), (0.0, 0.0, -v))
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 NULL contacts\n"
             f"timestep {TC_KP / 400!r}\n"
             "compute c all reduce sum f_w[1] f_w[2] f_w[3] f_w[4] f_w[5]\n")
    path = tmp_path / "contacts.txt"
    text += record(path, "z[1]", "fz[1]", *[f"c_c[{k}]" for k in range(1, 6)]) + "run 2000\n"
    run_in_process(text)
    r = load(path)
    z, fz, delta, dmax, k2, branch, fn = r[:, 1:8].T
    scale = K1 * dmax.max()
    reach = (A - z) > -fa / kca          # beyond the range the row is all zeros
    assert np.all(r[~reach, 3:8] == 0.0)
    assert np.abs(delta[reach] - (A - z[reach])).max() <= 1e-12 * A
    assert np.abs(fn - fz).max() <= 1e-12 * scale
    visited = [int(branch[0])] + [int(b) for b0, b in zip(branch[:-1], branch[1:]) if b != b0]
    print(f"\nbranches visited: {visited}; peak overlap {dmax.max():.4g} m "
          f"(delta_p = {delta_p:.4g} m)")
    assert visited == order
    b0, b1, b2, b3, b4 = (branch == k for k in range(5))
    first_contact = np.flatnonzero(b1)[0]
    before = np.arange(len(z)) < first_contact
    assert np.all(fn[b0] == 0.0)
    if adhesion == "reversible":
        assert np.all((A - z)[b0] <= -fa / kca)
    else:   # untouched in the range: no force; afterwards branch 0 only beyond it
        assert np.count_nonzero(b0 & before & reach) >= 3
        assert np.all((A - z)[b0 & ~before] <= -fa / kca)
    assert np.all((delta[b4] > -fa / kca) & (delta[b4] <= 0.0))
    assert np.abs(fn[b4] - (-fa - kca * delta[b4])).max() <= 1e-12 * scale
    assert np.array_equal(dmax[b1], delta[b1])
    assert np.abs(fn[b1] - (K1 * delta[b1] - fa)).max() <= 1e-12 * scale
    assert np.abs(k2[b1] - (K1 + (KP - K1) * delta[b1] / delta_p)).max() <= 1e-12 * KP
    peak = delta.max()
    assert np.all(dmax[b2] == peak)
    k2_closed = K1 + (KP - K1) * min(peak, delta_p) / delta_p
    assert np.abs(k2[b2] - k2_closed).max() <= 1e-12 * KP
    delta0 = (1.0 - K1 / k2_closed) * peak
    assert np.abs(fn[b2] - (k2_closed * (delta[b2] - delta0) - fa)).max() <= 1e-12 * scale
    assert np.abs(fn[b3] - (-KC * delta[b3] - fa)).max() <= 1e-12 * scale
    d3 = delta[b3]
    dmax3 = (d3 + np.sqrt(d3**2 + 4 * d3 * delta_p * (K1 + KC) / (KP - K1))) / 2
    assert np.abs(dmax[b3] - dmax3).max() <= 1e-9 * peak
    assert b3.sum() >= 10 and b2.sum() >= 10


def test_wall_virial_adds_the_contact_virial_to_the_pressure():
    """``fix_modify w virial yes`` adds the wall contacts' virial to ``press``:
    for a contact it is f (x) d, d = dist n the vector from the contact point
    on the wall to the grain's centre (the pair virial with the wall's contact
    point as the partner).  Static configuration: grain 1 pressed onto the
    floor z = 0 and grain 2 onto the ceiling z = H by fix addforce F = 1 mN,
    each at its first-loading equilibrium overlap F/k1 (at rest, ``run 0``):
    W_zz = F z1 + F (H - z2), W_xx = W_yy = 0, so press = W_zz / (3 V),
    pzz = W_zz / V (SI: nktv2p = 1; the grains are at rest: no kinetic
    part).  The per-atom virial (``compute stress/atom``, the negative
    per-atom pressure times volume) sums to -W.  Without ``virial yes``:
    press = 0 and no per-atom stress.  Tolerance 1e-12 relative (the force
    is F to round-off)."""
    F, H = 1e-3, 5e-3
    box = (-0.01, 0.01, -0.01, 0.01, -1e-3, H + 1e-3)
    V = 0.02 * 0.02 * (H + 2e-3)
    z1, z2 = A - F / K1, H - A + F / K1
    text = header(box) + grain(1, (0.0, 0.0, z1)) + grain(2, (0.005, 0.0, z2))
    text += ("group g1 id 1\ngroup g2 id 2\n"
             f"fix p1 g1 addforce 0 0 {-F!r}\nfix p2 g2 addforce 0 0 {F!r}\n"
             f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zplane 0 {H!r}\n"
             f"timestep {TC_KP / 100!r}\n"
             "compute sa all stress/atom NULL virial\n"
             "compute ssum all reduce sum c_sa[1] c_sa[2] c_sa[3]\n"
             "thermo_style custom step press pxx pyy pzz f_w[3] f_w[6] c_ssum[1] c_ssum[2] "
             "c_ssum[3]\n")
    values = {}
    for flag in ("no", "yes"):
        lmp = open_lammps()
        try:
            lmp.commands_string(text + f"fix_modify w virial {flag}\nrun 0\n")
            values[flag] = {k: lmp.get_thermo(k) for k in ("press", "pxx", "pyy", "pzz")}
            # the vector as computed for the thermo output of the setup
            stress = list(lmp.numpy.extract_compute("ssum", 0, 1))
            if flag == "no":
                assert stress == [0.0, 0.0, 0.0]
            fw = (lmp.numpy.extract_fix("w", 0, 1, 2), lmp.numpy.extract_fix("w", 0, 1, 5))
        finally:
            lmp.close()
    # the grains are balanced: the walls push with F
    assert fw[0] == pytest.approx(-F, rel=1e-12) and fw[1] == pytest.approx(F, rel=1e-12)
    w_zz = F * z1 + F * (H - z2)
    print(f"\nvirial yes: press {values['yes']['press']:.6g} Pa, expected {w_zz / (3 * V):.6g}; "
          f"virial no: press {values['no']['press']:.3g}")
    assert values["yes"]["pzz"] == pytest.approx(w_zz / V, rel=1e-12)
    assert values["yes"]["press"] == pytest.approx(w_zz / (3 * V), rel=1e-12)
    assert values["yes"]["pxx"] == 0.0 and values["yes"]["pyy"] == 0.0
    assert values["no"] == {"press": 0.0, "pxx": 0.0, "pyy": 0.0, "pzz": 0.0}
    assert stress[2] == pytest.approx(-w_zz, rel=1e-12) and stress[:2] == [0.0, 0.0]


DT_WARNING = re.compile(r"WARNING: fix wall/gran/luding: timestep (\S+) exceeds 1/20 of the "
                        r"shortest contact time (\S+) \(wall contacts.*?recommended "
                        r"timestep <= (\S+)")


def timestep_screen(tmp_path, law, dt, radius2=A):
    """Screen output of a short lmp run with two grains on the floor, radii A, radius2."""
    text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
    text += grain(1, (-0.003, 0.0, 0.99 * A)) + grain(2, (0.003, 0.0, 0.99 * radius2), a=radius2)
    text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {law} zplane 0 NULL\n"
             f"timestep {dt!r}\nrun 10\n")
    (tmp_path / "in.dt").write_text(text)
    out = run_lammps(["-in", "in.dt"], tmp_path)
    return [tuple(float(g) for g in m.groups()) for m in DT_WARNING.finditer(out)]


def test_unsafe_time_step_for_a_wall_contact_warns_naming_the_fix(tmp_path):
    """The shortest contact time of a wall contact (docs/model.md sec. 14.1) has
    mr = m_i (sec. 11) of the lightest grain: t_min = pi sqrt(m / kp) =
    4.69e-4 s for the reference law (twice the grains' mr, so sqrt 2 longer
    than between two grains), and with friction also pi sqrt(m / (3.5 kt))
    (tangential mass 2/7 m).  A step above t_min/20 warns once, naming ``fix
    wall/gran/luding`` and recommending t_min/50; below it is silent.  The
    printed numbers have 6 digits: rel 1e-5."""
    found = timestep_screen(tmp_path, LAW, 1.05 * TC_KP / 20)
    assert len(found) == 1, found
    dt_w, tmin, rec = found[0]
    assert dt_w == pytest.approx(1.05 * TC_KP / 20, rel=1e-5)
    assert tmin == pytest.approx(TC_KP, rel=1e-5)
    assert rec == pytest.approx(TC_KP / 50, rel=1e-5)
    assert timestep_screen(tmp_path, LAW, 0.95 * TC_KP / 20) == []
    # the lightest grain sets it: grain 2 twice as large (8x heavier) changes nothing
    found = timestep_screen(tmp_path, LAW, 1.05 * TC_KP / 20, radius2=2 * A)
    assert len(found) == 1 and found[0][1] == pytest.approx(TC_KP, rel=1e-5)
    # friction: kt = 400 N/m gives pi sqrt(m / 1400) = 2.80e-4 s < t_c(kp)
    t_fric = math.pi * math.sqrt(M / (3.5 * 400.0))
    found = timestep_screen(tmp_path, f"{LAW} tangential 400 0.5 0", TC_KP / 30)
    assert len(found) == 1 and found[0][1] == pytest.approx(t_fric, rel=1e-5)


def test_too_fast_impact_warns_about_a_deep_wall_overlap(tmp_path):
    """An overlap beyond half the grain radius is outside the model's range
    (docs/model.md sec. 14.2): the fix warns once, naming itself.  At 6 m/s
    the reference grain reaches delta ~ v sqrt(m/kp) = 0.9 mm > a/2 (beyond
    the plastic limit the loading runs on kp, sec. 4); at 0.3 m/s
    (delta = 4e-5 m) it is silent."""
    def screen(v):
        dt = TC_KP / 200
        text = header((-0.01, 0.01, -0.01, 0.01, -1e-3, 0.01))
        text += grain(1, (0.0, 0.0, A + 2 * v * dt), (0.0, 0.0, -v))
        text += (f"fix 1 all nve/sphere\nfix w all wall/gran/luding {LAW} zplane 0 NULL\n"
                 f"timestep {dt!r}\nthermo 100\nrun 600\n")
        (tmp_path / "in.deep").write_text(text)
        return run_lammps(["-in", "in.deep"], tmp_path)
    warned = re.findall(r"WARNING: fix wall/gran/luding: a wall overlap exceeds half the grain "
                        r"radius", screen(6.0))
    assert len(warned) == 1
    assert "overlap exceeds" not in screen(0.3)


def test_wall_virial_off_diagonal_follows_the_pair_convention():
    """The off-diagonal virial of a wall contact follows LAMMPS's pair tally with
    the contact point as partner j: W_xy = d_x f_y, W_xz = d_x f_z, W_yz = d_y f_z
    (d = x_i - contact point, f the force on the grain), as ``compute
    stress/atom`` sums it (the negative virial per atom).  A grain slides and
    spins across a tilted plane region (normal n = (0.6, 0, 0.8) through the
    origin) under gravity with friction, so f is not along d and the transposed
    products (d_z f_x, ...) differ from the right ones.  d = (x . n) n from the
    grain's position, f = minus the fix's global force.  Tolerance 1e-12 of
    |d| |f|: one product each, round-off only."""
    n = np.array([0.6, 0.0, 0.8])
    x0 = (A - M * G * n[2] / K1) * n + np.array([0.0, 0.002, 0.0])   # at rest along n
    text = header((-0.01, 0.01, -0.01, 0.01, -0.01, 0.01))
    text += grain(1, tuple(x0), (0.04, 0.03, -0.03), (0.0, 20.0, -10.0))
    text += ("region slope plane 0 0 0 0.6 0 0.8\n"
             f"fix 1 all nve/sphere\nfix g all gravity {G!r} vector 0 0 -1\n"
             f"fix w all wall/gran/luding {LAW} tangential 80 0.4 0 region slope\n"
             "fix_modify w virial yes\n"
             f"timestep {TC_KP / 100!r}\n"
             "compute sa all stress/atom NULL virial\n"
             "compute ss all reduce sum c_sa[*]\n"
             "thermo_style custom step c_ss[1]\nrun 200\n")
    lmp = open_lammps()
    try:
        lmp.commands_string(text)
        x = lmp.numpy.extract_atom("x")[0].copy()
        stress = np.array(lmp.numpy.extract_compute("ss", 0, 1))   # one grain: its own
        f = -np.array([lmp.numpy.extract_fix("w", 0, 1, k) for k in range(3)])
    finally:
        lmp.close()
    d = x.dot(n) * n
    assert 0.0 < A - np.linalg.norm(d) < 1e-2 * A      # still in contact
    scale = np.linalg.norm(d) * np.linalg.norm(f)
    right = np.array([d[0] * f[1], d[0] * f[2], d[1] * f[2]])
    transposed = np.array([d[1] * f[0], d[2] * f[0], d[2] * f[1]])
    print(f"\nstress/atom xy xz yz {stress[3:]}, -(d_a f_b) {-right}, transposed {-transposed}")
    assert np.abs(stress[3:] + right).max() <= 1e-12 * scale
    assert np.abs(stress[:3] + d * f).max() <= 1e-12 * scale
    assert np.abs(right - transposed).min() > 1e-3 * scale     # the test tells them apart
