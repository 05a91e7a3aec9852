"""``fix adapt ... pair gran/luding NAME I J v_x`` changes the contact law during a run.

The adapted coefficient enters the force at the step it is set, as the law of
docs/model.md sec. 4 says with the new value, while every contact keeps its
history; unset type pairs stay mixed from their (adapted) diagonals (sec.
2.2); a value that breaks a pair_coeff rule is the pair_coeff error; ``fa`` and
``kca`` (they set the adhesion range, hence the neighbour cutoff) and friction
coefficients of a pair without friction are refused.

Scenes: two reference-size grains held at a fixed overlap (no time
integration: the force is evaluated every step at the same geometry), so the
force on grain 1 is ``-f`` along x with f written out here from the closed
forms; tolerance 1e-12 relative (one evaluation of the law).
"""

import math
import re

import numpy as np
import pytest

from conftest import reduce_local
from lammps_helpers import A, atoms, extract_pair, lammps_error, lammps_session, load, run_lammps

PHI_F = 0.05
A12 = A                                # two equal grains: 2 a a / (a + a)


def held_pair(delta, ntypes=1, coeffs=("* * 100 500 100 0.05",)):
    """Two grains of radius A overlapping by ``delta`` along x, at rest, no integrator."""
    lines = ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
             "comm_modify vel yes", "region box block -0.01 0.01 -0.005 0.005 -0.005 0.005",
             f"create_box {ntypes} box",
             f"create_atoms 1 single {-A + delta / 2!r} 0 0 units box",
             f"create_atoms {ntypes} single {A - delta / 2!r} 0 0 units box",
             f"set atom * diameter {2 * A!r}", "set atom * density 2000",
             "pair_style gran/luding"] + [f"pair_coeff {c}" for c in coeffs] + [
             "neighbor 1e-4 bin", "timestep 1e-6",
             "compute pl all pair/local p1 p2 p3 p4",
             "compute dm all reduce max c_pl[2]" + reduce_local()]
    return "\n".join(lines) + "\n"


def record(path):
    return (f'fix rec all print 1 "$(step) $(fx[1]:%.17g) $(c_dm:%.17g)" file {path} '
            "screen no\n")


def test_adapted_k1_of_one_type_sets_the_first_loading_force_of_the_mixed_pair(tmp_path):
    """Grain 1 is type 1, grain 2 type 2; ``pair_coeff 1 1`` and ``2 2`` only,
    so the 1-2 contact is mixed: k1_12 = 2 k1_11 k1_22 / (k1_11 + k1_22).
    fix adapt ramps k1_11 = 100 + 3 step N/m over 100 steps (kp = 500 >=
    k1 throughout); the contact stays on first loading (delta = 2e-5 m below
    delta_p), so f = k1_12(step) delta (eq. 6) at every step, dmax = delta.
    After the run (fix adapt's default: no reset) extract_pair gives the last
    k1_11 = 400 and the 1-2 value mixed from it."""
    delta = 2e-5
    k1_22 = 150.0
    rec = tmp_path / "k1.txt"
    with lammps_session() as lmp:
        lmp.commands_string(
            held_pair(delta, 2, ("1 1 100 500 100 0.05", f"2 2 {k1_22!r} 500 100 0.05"))
            + "variable k1 equal 100+3*step\n"
            "fix ad all adapt 1 pair gran/luding k1 1 1 v_k1\n" + record(rec) + "run 100\n")
        after = extract_pair(lmp, "k1")
        after = (after[1][1], after[1][2])
    r = load(rec)
    step, fx, dmax = r.T
    k1_11 = 100.0 + 3.0 * step
    expected = 2.0 * k1_11 * k1_22 / (k1_11 + k1_22) * delta
    err = np.abs(-fx - expected).max() / expected.max()
    print(f"\nforce from {-fx[0]:.6g} to {-fx[-1]:.6g} N, k1_12 delta: {expected[0]:.6g} to "
          f"{expected[-1]:.6g} N, worst relative difference {err:.3g}")
    assert step[-1] == 100 and err <= 1e-12
    assert np.all(dmax == dmax[0]) and dmax[0] == pytest.approx(delta, rel=1e-9)
    assert after[0] == 400.0 and after[1] == pytest.approx(2 * 400 * k1_22 / (400 + k1_22),
                                                           rel=1e-15)


def test_adapted_kp_moves_the_unloading_line_of_a_contact_that_keeps_its_dmax(tmp_path):
    """The contact is first loaded to dmax = 1e-4 m (beyond delta_p = kp/(kp - k1)
    phi_f a12 = 6.9e-5 m for kp = 500, and for any kp >= 500), then grain 2 is
    moved back to delta = 8e-5 m: it sits on the limit line.  fix adapt ramps
    kp = 500 + 3 step N/m; with the stored dmax >= delta_p(kp) the law is
    k2 = kp, delta0 = delta_p0 = phi_f a12, so f = kp(step) (delta - phi_f a12)
    (eqs. 10, 23), and dmax stays 1e-4 m.  Had the history been lost, the
    contact would be on first loading, f = k1 delta (2.7 times less at the
    start)."""
    dmax0, delta = 1e-4, 8e-5
    rec = tmp_path / "kp.txt"
    with lammps_session() as lmp:
        lmp.commands_string(
            held_pair(dmax0) + "run 1\n"
            f"set atom 2 x {A + dmax0 / 2 - delta!r}\n"
            "variable kp equal 500+3*(step-1)\n"
            "fix ad all adapt 1 pair gran/luding kp * * v_kp\n" + record(rec) + "run 100\n")
    r = load(rec)
    step, fx, dmax = r.T
    kp = 500.0 + 3.0 * (step - 1)
    expected = kp * (delta - PHI_F * A12)
    err = np.abs(-fx - expected).max() / expected.max()
    print(f"\nforce from {-fx[0]:.6g} to {-fx[-1]:.6g} N, kp (delta - delta_p0): "
          f"{expected[0]:.6g} to {expected[-1]:.6g} N (first loading would give "
          f"{100 * delta:.3g} N); worst relative difference {err:.3g}")
    assert step[-1] == 101 and err <= 1e-12
    assert np.all(dmax == dmax[0]) and dmax[0] == pytest.approx(dmax0, rel=1e-9)
    assert kp.min() / (kp.min() - 100.0) * PHI_F * A12 < dmax0


@pytest.mark.parametrize("name, value, fragment", [
    ("k1", "600", "kp (500) must be >= k1 (600)"),
    ("kp", "50", "kp (50) must be >= k1 (100)"),
    ("phi_f", "1.5", "phi_f (1.5) must be in (0, 1]"),
    ("kc", "-1", "kc (-1) must be >= 0"),
    ("damping", "-0.1", "damping gamma_n (-0.1) must be >= 0"),
])
def test_adapted_value_that_breaks_a_pair_coeff_rule_is_the_pair_coeff_error(name, value,
                                                                             fragment):
    """The adapted coefficients are checked with the pair_coeff rules
    (docs/model.md sec. 2), the message naming the command and the type pair."""
    message = lammps_error(f"variable x equal {value}\n"
                           f"fix ad all adapt 1 pair gran/luding {name} * * v_x\nrun 1",
                           preamble=held_pair(2e-5))
    assert "fix adapt on pair gran/luding (types 1 1)" in message, message
    assert fragment in message, message


@pytest.mark.parametrize("name, coeff, fragment", [
    ("fa", "100 500 100 0.05 adhesion reversible 1e-5 1",
     "fa of types 1 1 cannot change during a run"),
    ("kca", "100 500 100 0.05 adhesion reversible 1e-5 1",
     "kca of types 1 1 cannot change during a run"),
    ("kt", "100 500 100 0.05", "types 1 1 have no tangential friction, so no kt to adapt"),
    ("mu", "100 500 100 0.05", "types 1 1 have no tangential friction, so no mu to adapt"),
])
def test_adapting_the_adhesion_range_or_absent_friction_is_refused(name, coeff, fragment):
    """fa and kca set the adhesion range fa/kca and so the neighbour cutoff, which
    fix adapt cannot change during a run; kt, mu, gamma_t of a pair without
    friction have no meaning: each is an error naming the coefficient."""
    message = lammps_error(f"variable x equal 2\n"
                           f"fix ad all adapt 1 pair gran/luding {name} * * v_x\nrun 1",
                           preamble=held_pair(2e-5, coeffs=(f"* * {coeff}",)))
    assert fragment in message, message


def test_adapted_friction_coefficient_sets_the_coulomb_limit_of_a_sliding_contact(tmp_path):
    """A held contact (delta = 2e-5 m, first loading: f_hys = k1 delta) with the
    grains sliding past each other (grain 2 moves along y at 1 m/s, set as a
    velocity without an integrator, so the geometry stays fixed): the spring
    saturates and the tangential force sits on the Coulomb limit mu f_hys
    (docs/model.md sec. 10, kc delta + fa = kc delta here, with kc = 0).
    fix adapt ramps mu = 0.2 + 0.002 step: |f_y| = mu(step) k1 delta once
    sliding: the trial force kt |xi| = kt v dt = 1e-3 N exceeds the limit
    (< 8e-4 N) from the first step.  Before the step, |f_t| = 0.2 k1 delta."""
    delta = 2e-5
    rec = tmp_path / "mu.txt"
    with lammps_session() as lmp:
        lmp.commands_string(
            held_pair(delta, coeffs=("* * 100 500 0 0.05 tangential 1000 0.2 0",))
            + "set atom 2 vy 1.0\nvariable mu equal 0.2+0.002*step\n"
            "fix ad all adapt 1 pair gran/luding mu * * v_mu\n"
            'fix recy all print 1 "$(step) $(fy[1]:%.17g)" file ' + str(rec) + " screen no\n"
            "run 100\n")
    step, fy = load(rec).T
    limit = (0.2 + 0.002 * step) * 100.0 * delta
    sliding = step >= 1
    err = np.abs(np.abs(fy[sliding]) - limit[sliding]).max() / limit.max()
    print(f"\n|f_t| from {abs(fy[5]):.6g} to {abs(fy[-1]):.6g} N, mu k1 delta: {limit[5]:.6g} "
          f"to {limit[-1]:.6g} N; worst relative difference {err:.3g}")
    assert err <= 1e-12
    assert math.isclose(abs(fy[-1]) / abs(fy[5]), limit[-1] / limit[5], rel_tol=1e-12)


GROW = """units si
atom_style sphere 1
atom_modify map array
comm_modify vel yes
region box block -0.01 0.01 -0.005 0.005 -0.005 0.005
create_box 1 box
create_atoms 1 single -0.003 0 0 units box
create_atoms 1 single 0.003 0 0 units box
set atom * diameter {d0!r}
set atom * density 2000
pair_style gran/luding
pair_coeff * * 100 500 100 0.05
neighbor {skin!r} bin
fix 1 all nve/sphere
variable d equal {d0!r}+{growth!r}*step/100
fix a all adapt 1 atom diameter v_d
timestep 1e-6
run 100
"""


@pytest.mark.parametrize("fraction, warns", [(0.4, False), (0.6, True)])
def test_grains_grown_past_the_cutoff_basis_warn(tmp_path, fraction, warns):
    """Without adhesion the neighbour list finds a pair up to the sum of the
    largest radii at the start of the run plus the skin: a grain that grew by
    more than half the skin (fix adapt diameter) can be missed, and the pair
    style says so once, naming the type and the radius (docs/pair_gran_luding.md).
    Grown by 0.4 and 0.6 skins (radius 1 mm, skin 0.1 mm): silent, then warned
    with the radius fix adapt gave it."""
    skin, d0 = 1e-4, 2e-3
    (tmp_path / "in.grow").write_text(GROW.format(d0=d0, skin=skin, growth=2 * fraction * skin))
    out = run_lammps(["-in", "in.grow"], tmp_path)
    found = re.findall(r"WARNING: pair gran/luding: grains of type 1 grew to radius (\S+), "
                       r"past the (\S+) ", out)
    print(f"\ngrown by {fraction} skin: {found}")
    if not warns:
        assert found == []
    else:
        assert len(found) == 1
        assert float(found[0][0]) == pytest.approx(d0 / 2 + fraction * skin, rel=1e-5)
        assert float(found[0][1]) == pytest.approx(d0 / 2, rel=1e-5)


def test_an_adapted_unset_pair_is_mixed_again_at_the_next_run(tmp_path):
    """fix adapt on an unset (mixed) type pair 1 2 acts during its run; once the
    fix is gone and ``pair_coeff 1 1`` / ``2 2`` change, the next run mixes 1 2
    from the new diagonals (docs/model.md sec. 2.2), as LAMMPS's own styles do:
    k1 = 3e4 harmonic mean of 3e4 and 3e4, force k1 delta at delta = 1e-3 a,
    for both ``reset yes`` and ``reset no``.  To 1e-12 relative."""
    delta = 1e-3 * A
    for reset in ("yes", "no"):
        text = held_pair(delta, ntypes=2, coeffs=("1 1 100 500 100 0.05", "2 2 100 500 100 0.05"))
        text += ("variable k equal 200\n"
                 f"fix a all adapt 1 pair gran/luding k1 1 2 v_k reset {reset}\nrun 0\n")
        with lammps_session() as lmp:
            lmp.commands_string(text)
            during = lmp.numpy.extract_atom("f")[0, 0]
            lmp.commands_string("unfix a\npair_coeff 1 1 300 500 100 0.05\n"
                                "pair_coeff 2 2 300 500 100 0.05\nrun 0\n")
            after = lmp.numpy.extract_atom("f")[0, 0]
        print(f"\nreset {reset}: during {during:.6g} N (k1 = 200), after {after:.6g} N (k1 = 300)")
        assert -during == pytest.approx(200.0 * delta, rel=1e-12)
        assert -after == pytest.approx(300.0 * delta, rel=1e-12)


@pytest.mark.parametrize("pair", ["1 1", "1 2"])
def test_fix_adapt_reaches_gran_luding_under_pair_style_hybrid(pair):
    """Under ``pair_style hybrid gran/luding zero`` fix adapt re-initialises the
    sub-style through init_one() only; the adapted k1 = 50 must still set the
    force k1 delta (eq. 6, first loading) of the adapted pair (1 1, or the
    mixed 1 2), and when 1 1 is adapted the mixed 1 2 follows (harmonic mean
    with k1_22 = 300, docs/model.md sec. 2.2).  Two held pairs, 1 1 and 1 2,
    at delta = 1e-3 a.  To 1e-12 relative."""
    delta, k1_after = 1e-3 * A, 50.0
    x1, x2 = -A + delta / 2, A - delta / 2
    text = "\n".join([
        "units si", "atom_style sphere", "atom_modify map array", "comm_modify vel yes",
        "region box block -0.01 0.01 -0.01 0.01 -0.005 0.005", "create_box 3 box",
        f"create_atoms 1 single {x1!r} 0 0 units box", f"create_atoms 1 single {x2!r} 0 0 units box",
        f"create_atoms 1 single {x1!r} 0.005 0 units box",
        f"create_atoms 2 single {x2!r} 0.005 0 units box",
        f"set atom * diameter {2 * A!r}", "set atom * density 2000",
        "pair_style hybrid gran/luding zero 0.004",
        "pair_coeff 1 1 gran/luding 100 500 100 0.05", "pair_coeff 2 2 gran/luding 300 500 100 0.05",
        "pair_coeff * 3 zero", "timestep 1e-6",
        f"variable k equal {k1_after!r}", f"fix a all adapt 1 pair gran/luding k1 {pair} v_k",
        "run 0", ""])
    with lammps_session() as lmp:
        lmp.commands_string(text)
        f = atoms(lmp)["f"]
    harmonic = lambda a, b: 2 * a * b / (a + b)     # noqa: E731
    k11 = k1_after if pair == "1 1" else 100.0
    k12 = k1_after if pair == "1 2" else harmonic(k11, 300.0)
    print(f"\nadapted k1 {pair} = {k1_after}: f11 {f[1, 0]:.6g} N, f12 {f[3, 0]:.6g} N")
    assert f[1, 0] == pytest.approx(k11 * delta, rel=1e-12)
    assert f[3, 0] == pytest.approx(k12 * delta, rel=1e-12)
