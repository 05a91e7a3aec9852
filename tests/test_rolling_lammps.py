"""Rolling and twisting resistance (docs/model.md sec. 12) in LAMMPS against the
reference engine and LAMMPS's own interfaces.

* ``crosscheck(..., rolling=True)`` (``mesocontact crosscheck --rolling``): an
  agitated, spinning, sticky packing of two species (mixed 1-2 pair) and the box
  of four plane walls, step by step: forces, torques, ``compute pair/local``
  p11-p14 (replayed as ``single()`` computes them), contacts below and on each
  limit; a 1e-8 error in the reference's rolling or twisting force is detected;
* newton on/off and 1 vs 2 MPI ranks agree to round-off;
* a restart in the middle of rolling contacts continues exactly (the springs of
  pairs and of wall contacts are history);
* bad ``rolling`` / ``twisting`` words are errors naming command, parameter,
  value and rule in ``pair_coeff`` and ``fix wall/gran/luding``; unmixable
  types; ``fix adapt``; LAMMPS's mixing equals Params.mixed and ``write_data``
  keeps the words; the time-step warning includes the rotational springs;
* walls roll against their own rotation (a turning ``zcylinder``, a rotating
  ``region``; the reference engine has plane walls only, which do not turn).

The closed-form checks (stopping distance, twisting deceleration, spring-back
frequencies, the spring reset) are in test_rolling.py.
"""

import dataclasses
import math

import numpy as np
import pytest

import test_friction as friction
import test_lammps_input_errors as input_errors
import test_pair_warnings as tsw
import lammps_helpers as walls_lammps
from mesocontact import cli, law
from mesocontact.engines.lammps import open_lammps
from mesocontact.params import Params
from mesocontact.scenes.crosschecks import crosscheck_scenes as cc_scenes
from mesocontact.scenes.crosschecks.crosscheck import crosscheck
from mesocontact.scenes.crosschecks.crosscheck_scenes import box_scene, packing_params

M = friction.M                              # the reference grain's mass, 1.115e-5 kg


# ================================================ LAMMPS against the reference
@pytest.fixture(scope="module")
def rolling_packing():
    # 80 sticky, spinning grains of two species with friction, rolling and twisting
    # resistance (mixed 1-2 pair), 150 steps: ~3 s
    return crosscheck("packing", n=80, steps=150, seed=1, rolling=True)


def test_packing_with_rolling_and_twisting_matches_lammps_every_step(rolling_packing):
    """``mesocontact crosscheck --rolling`` (docs/model.md sec. 12): per-atom forces
    and torques to 1e-10 of the step's largest pair force (tangential force times
    radius, or rolling torque); ``compute pair/local`` p11-p14 (the rolling torque
    on the first atom, the twisting torque along n) against the reference's replay
    of ``single()`` to 1e-10 of the largest (round-off: measured 5e-14 and 1e-13);
    contacts hold and sit on each of the tangential, rolling and twisting limits
    hundreds of times, so both sides of every limit are compared."""
    r = rolling_packing
    assert r.passed, r.failures
    assert r.max_rel_force <= 1e-10 and r.max_rel_torque <= 1e-10
    assert r.max_rel_pair_local <= 1e-10
    assert r.stick > 500 and r.slip > 500
    for name in ("rolling", "twisting"):
        held, on = r.limits[name]
        assert held > 500 and on > 500, (name, held, on)
    assert np.max(r.free_dx_rel) < 1e-10


@pytest.mark.slow
def test_box_with_rolling_walls_matches_fix_wall_gran_luding():
    """The box scene with rolling and twisting resistance on the grains and the four
    walls (a plane wall does not turn: w = w_i, arm a): torques, wall forces and
    energies to round-off, and wall contacts on and below both limits."""
    r = crosscheck("box", n=60, steps=200, seed=1, rolling=True)
    assert r.passed, r.failures
    assert r.max_rel_torque <= 1e-10 and r.max_rel_pair_local <= 1e-10
    assert r.walls.max_fn_rel <= 1e-10 and r.walls.max_energy_rel <= 1e-10
    for name in ("rolling", "twisting"):
        held, on = r.walls.limits[name]
        assert held > 100 and on > 100, (name, held, on)


@pytest.mark.parametrize("target", ["rolling_resistance", "twisting_resistance"])
def test_crosscheck_detects_a_rolling_or_twisting_error(monkeypatch, target):
    """A relative error of 1e-8 in the reference's rolling (twisting) "force" must fail
    the torque comparison and the pair/local one."""
    real = getattr(law, target)

    def wrong(*args, **kwargs):
        res = real(*args, **kwargs)
        return res._replace(force=res.force * (1.0 + 1e-8))

    monkeypatch.setattr(law, target, wrong)
    r = crosscheck("packing", n=40, steps=60, seed=2, rolling=True, require_branches=False)
    assert not r.passed
    assert 1e-10 < r.max_rel_pair_local < 1e-7
    assert any("p11-p14" in f for f in r.failures)


def test_cli_crosscheck_rolling(capsys):
    """``mesocontact crosscheck --rolling`` prints the rolling line and passes; with
    the head-on impact it is a parameter error (exit 2)."""
    assert cli.main(["crosscheck", "--n", "30", "--steps", "40", "--rolling"]) == 0
    out = capsys.readouterr().out
    assert "rolling/twisting: pair/local p11-p14" in out and "PASS" in out
    assert cli.main(["crosscheck", "--scene", "impact", "--rolling"]) == 2
    assert "rolling" in capsys.readouterr().err


# ====================================================== newton, ranks, restart
def _rolling_scene(shift=-1.0e-3):
    """test_friction's agitated, spinning, sticky two-type periodic packing with the
    crosscheck's rolling and twisting coefficients (the time step is unchanged:
    these springs are soft, docs/model.md sec. 14)."""
    sc = friction._packing(shift=shift)
    sc.params = packing_params(friction=True, rolling=True)
    assert min(p.recommended_dt(M / 8) for p in sc.params.values()) >= \
        min(p.recommended_dt(M / 8) for p in friction._packing_params().values())
    return sc


@pytest.mark.mpi
def test_newton_on_off_and_one_or_two_ranks_agree_with_rolling(tmp_path):
    """The rolling packing after 100 steps with newton on/off on 1 and 2 MPI ranks
    (processors 2 1 1; lattice planes on the rank boundaries, so grains migrate
    with their springs and pairs span the ranks): positions, velocities, spins,
    forces, torques and per-atom energies agree with each other and with the
    free-running reference to 1e-10 (only the summation order differs; measured
    <= 1e-13).  A rolling spring negated between partners or a missing ghost
    torque would give O(1) differences."""
    sc = _rolling_scene()
    steps = 100
    runs = {(npr, nw): friction._lmp_subprocess(sc, tmp_path, steps, npr, nw)
            for npr in (1, 2) for nw in ("on", "off")}
    base = runs[1, "on"]
    ref = friction._atoms_from_reference(friction._run_reference(sc.reference(), [steps]))[-1]
    friction._assert_runs_agree(sc, runs, base, ref)
    half = 0.5 * (sc.box[0, 0] + sc.box[0, 1])
    assert np.count_nonzero((sc.x[:, 0] < half) != (base[:, 1] < half)) >= 3


RESTART_READ = """units si
atom_style sphere
read_restart {restart}
comm_modify vel yes
neighbor {skin} bin
neigh_modify every 1 delay 0 check yes
"""


def test_restart_in_the_middle_of_rolling_contacts_continues_exactly(tmp_path):
    """``run N; write_restart`` and a fresh LAMMPS that reads it, redefines the
    fixes with the same IDs and runs M steps continue exactly what one instance
    does with ``run N; run 0; run M`` (each run's setup re-evaluates): the rolling
    and twisting springs of pairs and of wall contacts are restart history.  Scene:
    the crosscheck's box with rolling grains and walls (a descending, shearing lid),
    N = 150, M = 150.  At the restart ``compute pair/local`` p11-p14, evaluated
    from the stored springs (gamma_r = gamma_o = 0 here, so the torques are the
    springs' own: -a' n x kr xi_r, -a' ko xi_o), are nonzero for many pairs and
    identical bitwise in both; the final states are bitwise equal.  Control: the
    walls redefined under other IDs (their history, rolling springs included, not
    restored) must differ by more than 1e-6 of the scale."""
    sc = box_scene(40, 1, rolling=True)
    sc.params = {k: dataclasses.replace(p, gamma_r=0.0, gamma_o=0.0) for k, p in sc.params.items()}
    n, m = 150, 150
    data = str(tmp_path / "box.data")
    cc_scenes._write_data(sc, data)
    head = cc_scenes._lammps_input(sc, 0, data, "a", "b")
    head = head[:head.index("fix mc_integrate all nve/sphere") + 1]    # up to the integrator

    def fixes(prefix):
        out = []
        for k, w in enumerate(sc.walls):
            out += w.lammps_commands(f"{prefix}wall{k}", sc.dt)
        g = float(np.linalg.norm(sc.gravity))
        return out + [f"fix mc_gravity all gravity {g!r} vector 0 0 -1"]

    local = ["compute pl all pair/local p11 p12 p13 p14",
             "compute pp all property/local patom1 patom2",
             "dump l all local 1 {} c_pp[1] c_pp[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4]",
             "dump_modify l format float %.17g", "run 0", "undump l"]
    final = ["run {}".format(m), "write_dump all custom {} id x y z vx vy vz omegax omegay "
             "omegaz modify format float %.17g sort id"]

    def lammps(cmds):
        walls_lammps.run_in_process("\n".join(cmds))

    restart = str(tmp_path / "box.restart")
    split = head + fixes("mc_") + [f"run {n}"] + local + final
    lammps([c.format(str(tmp_path / ("local.split" if "dump l" in c else "final.split")))
            if "{}" in c else c for c in split])
    lammps(head + fixes("mc_") + [f"run {n}", f"write_restart {restart}"])
    for prefix, tag in (("mc_", "read"), ("other_", "control")):
        cmds = RESTART_READ.format(restart=restart, skin=sc.skin).splitlines() + \
            ["fix mc_integrate all nve/sphere"] + fixes(prefix) + local + final
        lammps([c.format(str(tmp_path / (f"local.{tag}" if "dump l" in c else f"final.{tag}")))
                if "{}" in c else c for c in cmds])
    loc = {t: cc_scenes._read_dump(str(tmp_path / f"local.{t}"), 6)[0][1] for t in ("split",
                                                                                  "read")}
    fin = {t: np.loadtxt(tmp_path / f"final.{t}", skiprows=9) for t in ("split", "read",
                                                                       "control")}
    assert np.array_equal(loc["read"], loc["split"])
    springs = np.abs(loc["split"][:, 2:6]).max(axis=1) > 0.0
    assert np.count_nonzero(springs) >= 20
    assert np.count_nonzero(np.abs(loc["split"][:, 5]) > 0.0) >= 20       # twisting too
    scale = np.array([1.0] + [1e-3] * 3 + [0.1] * 3 + [100.0] * 3)
    assert np.abs((fin["read"] - fin["split"]) / scale).max() <= 1e-15
    assert np.abs((fin["control"] - fin["split"]) / scale).max() > 1e-6


# ======================================================= LAMMPS words and checks
BASE = "100 500 100 0.05 tangential 40 0.5 0"
ERROR_BOX = input_errors.BOX            # two grains of types 1 and 2; pair_style gran/luding


def _lammps_error(commands):
    """The first line of the LAMMPS error the commands raise."""
    return walls_lammps.lammps_error(commands, ERROR_BOX)


BAD_WORDS = [
    ("rolling 0 0.1 0", "rolling kr (0) must be > 0"),
    ("rolling -5 0.1 0", "rolling kr (-5) must be > 0"),
    ("rolling 10 -0.1 0", "rolling mu_r (-0.1) must be >= 0"),
    ("rolling 10 0.1 -1", "rolling gamma_r (-1) must be >= 0"),
    ("rolling 10 0.1", "keyword 'rolling' needs three numbers, kr mu_r gamma_r"),
    ("rolling abc 0.1 0", "rolling kr must be a number, got 'abc'"),
    ("rolling 10 inf 0", "rolling mu_r must be finite, got 'inf'"),
    ("rolling 10 0.1 0 rolling 10 0.1 0", "keyword 'rolling' given twice"),
    ("twisting 0 0.1 0", "twisting ko (0) must be > 0"),
    ("twisting 10 -0.1 0", "twisting mu_o (-0.1) must be >= 0"),
    ("twisting 10 0.1 -1", "twisting gamma_o (-1) must be >= 0"),
    ("twisting 10", "keyword 'twisting' needs three numbers, ko mu_o gamma_o"),
    ("twisting 10 0.1 x", "twisting gamma_o must be a number, got 'x'"),
]


@pytest.mark.parametrize("words, fragment", BAD_WORDS, ids=[w for w, _ in BAD_WORDS])
def test_bad_rolling_and_twisting_words_are_errors_in_pair_coeff_and_the_wall_fix(words, fragment):
    """Every bad word is a LAMMPS ERROR naming the command, the parameter, the value
    and the rule (docs/model.md sec. 2), the same in ``pair_coeff`` and in ``fix
    wall/gran/luding`` (one parser)."""
    pair = _lammps_error(f"pair_coeff * * {BASE} {words}")
    wall = _lammps_error(f"fix w all wall/gran/luding {BASE} {words} zplane -0.005 NULL")
    assert "pair_coeff gran/luding: " + fragment in pair, pair
    assert "fix wall/gran/luding: " + fragment in wall, wall


@pytest.mark.parametrize("word", ["rolling 10 0.1 0", "twisting 10 0.1 0"])
def test_rolling_or_twisting_without_tangential_friction_is_an_error(word):
    name = word.split()[0]
    for cmd, who in ((f"pair_coeff * * 100 500 100 0.05 {word}",
                      "pair_coeff gran/luding"),
                     (f"fix w all wall/gran/luding 100 500 100 0.05 {word} zplane -0.005 NULL",
                      "fix wall/gran/luding")):
        message = _lammps_error(cmd)
        assert f"{who}: {name} resistance needs tangential friction: add 'tangential kt mu " \
               "gamma_t'" in message, message


@pytest.mark.parametrize("word", ["rolling", "twisting"])
def test_types_with_and_without_rolling_cannot_be_mixed(word):
    on = f"{BASE} {word} 10 0.1 0"
    message = _lammps_error(f"pair_coeff 1 1 {on}\n"
                            f"pair_coeff 2 2 {BASE}\nrun 0")
    assert f"types 1 and 2 use different {word} settings ({word} and none)" in message
    assert "pair_coeff 1 2" in message


def test_fix_adapt_of_a_missing_or_bad_rolling_coefficient_is_an_error():
    """fix adapt can change kr, mu_r, ... of pairs that have them, under the
    pair_coeff rules; of a pair without rolling resistance it is an error."""
    pre = "fix 1 all nve/sphere\nvariable k equal {}\n"
    message = _lammps_error(pre.format(10.0) + f"pair_coeff * * {BASE}\n"
                            "fix a all adapt 1 pair gran/luding kr * * v_k\nrun 1")
    assert "have no rolling resistance, so no kr to adapt" in message, message
    message = _lammps_error(pre.format(-1.0) + f"pair_coeff * * {BASE} rolling 10 0.1 0\n"
                            "fix a all adapt 1 pair gran/luding kr * * v_k\nrun 1")
    assert "rolling kr (-1) must be > 0" in message, message


def test_lammps_mixes_unset_pairs_as_params_mixed_and_write_data_keeps_the_words(tmp_path):
    """The mixed 1-2 coefficients LAMMPS uses (extract_pair after init) are those of
    Params.mixed (harmonic kr, gamma_r, ko, gamma_o; arithmetic mu_r, mu_o; exact:
    the same formula), and write_data's pair_coeff lines carry the rolling and
    twisting words, which read back to the same values."""
    a, b = packing_params(friction=True, rolling=True).values()
    lines = [f"pair_coeff 1 1 {a.pair_coeff()}",
             f"pair_coeff 2 2 {b.pair_coeff()}", "run 0",
             f"write_data {tmp_path / 'd.ij'} pair ij"]
    names = ("kr", "mu_r", "gamma_r", "ko", "mu_o", "gamma_o")
    lmp = open_lammps()
    try:
        lmp.commands_string(ERROR_BOX + "\n".join(lines))
        got = {k: lmp.extract_pair(k) for k in names}
    finally:
        lmp.close()
    m = a.mixed(b)
    for k in names:
        assert got[k][1][2] == got[k][2][1] == getattr(m, k), k
        assert got[k][1][1] == getattr(a, k) and got[k][2][2] == getattr(b, k), k
    text = (tmp_path / "d.ij").read_text()
    line12 = next(ln for ln in text.splitlines() if ln.startswith("1 2 "))
    words = line12.split()
    r, o = words.index("rolling"), words.index("twisting")
    assert tuple(float(w) for w in words[r + 1:r + 4]) == m.rolling
    assert tuple(float(w) for w in words[o + 1:o + 4]) == m.twisting


@pytest.mark.parametrize("spring", ["rolling", "twisting"])
def test_time_step_warning_includes_the_rotational_springs(tmp_path, spring):
    """docs/model.md sec. 14: a stiff rolling (twisting) spring k shortens the
    shortest contact time to pi sqrt(0.4 mr / k) (mr = m/2 for the two grains of
    the time-step test), which LAMMPS warns about, recommending 1/50 of it, as
    Params.recommended_dt does."""
    p = Params.reference(kt=1.0, mu=0.5, gamma_t=0.0,
                         **({"kr": 5000.0, "mu_r": 0.1, "gamma_r": 0.0} if spring == "rolling"
                            else {"ko": 5000.0, "mu_o": 0.1, "gamma_o": 0.0}))
    mr = tsw.REFERENCE_MR
    t_rot = math.pi * math.sqrt(0.4 * mr / 5000.0)
    assert t_rot < math.pi * math.sqrt(mr / p.kp)           # it is the shortest here
    log, _ = tsw.run_lmp(tmp_path, t_rot / 10, params=p)
    found = tsw.warnings(log)
    assert found and found[0][1] == pytest.approx(t_rot, rel=1e-5)
    assert found[0][2] == pytest.approx(p.recommended_dt(mr), rel=1e-5)


# ==================================================== turning walls (C++ only)
def _wall_torque(words, omega, kind, R=0.01, d=1e-5, vshear=0.1):
    """The torque on a grain touching a turning wall, at the setup of a run (new
    contact: the springs are 0, so a resistance acts through its damping alone)."""
    a = friction.A
    if kind == "zcylinder":
        x, pre = (R - a + d, 0.0, 0.0), []
        wall = f"zcylinder {R!r} shear x {vshear!r}"
    else:
        x = (0.0, 0.0, a - d)
        pre = ["variable th equal 10.0*time",
               "region r plane 0 0 0 0 0 1 side in rotate v_th 0 0 0 0 0 1"]
        wall = "region r"
    w = " ".join(repr(float(c)) for c in omega)
    lmp = open_lammps()
    try:
        lmp.commands_list(
            walls_lammps.header((-0.02, 0.02, -0.02, 0.02, -0.02, 0.02)).splitlines()
            + [f"create_atoms 1 single {x[0]!r} {x[1]!r} {x[2]!r} units box",
               f"set atom 1 diameter {2 * a!r}", "set atom 1 density 2000",
               f"set atom 1 omega {w}"] + pre
            + [f"fix w all wall/gran/luding {words} {wall}", "fix 1 all nve/sphere",
               "timestep 1e-7", "run 0"])
        return np.array(lmp.numpy.extract_atom("torque")[0])
    finally:
        lmp.close()


@pytest.mark.parametrize("kind", ["zcylinder", "region"])
def test_walls_roll_and_twist_against_their_own_rotation(kind):
    """docs/model.md sec. 11: against a wall, w = w_i - w_wall.  A zcylinder of
    radius R turned by ``shear x v`` has w_wall = -v/R about z; a region plane
    rotating about its normal (``rotate v_th``, th = 10 t) w_wall = 10 /s about z.
    The resistance torque (with minus without the words) on a grain at rest is
    that of the damping alone, arm a' = a12/2 (a R/(R - a) inside the cylinder, a
    on the plane): rolling ``a' n x (-gamma_r a' (w x n))`` with n = -x on the
    cylinder wall, twisting ``a' (-gamma_o a' n.w) n`` with n = z on the plane,
    each 1e-12 of its value (measured: round-off); a grain turning with the wall
    (w_i = w_wall) feels none (exactly 0)."""
    a, R = friction.A, 0.01
    base = "100 500 100 0.05 tangential 40 0.5 0"
    words = base + " rolling 10 0.1 1e-3 twisting 10 0.1 1e-3"
    if kind == "zcylinder":
        w_wall, n, arm = np.array([0.0, 0.0, -0.1 / R]), np.array([-1.0, 0, 0]), a * R / (R - a)
    else:
        w_wall, n, arm = np.array([0.0, 0.0, 10.0]), np.array([0.0, 0, 1.0]), a
    w = -w_wall                                   # a grain at rest: w_i - w_wall
    rolling = arm * np.cross(n, -1e-3 * arm * np.cross(w, n))
    twisting = arm * (-1e-3 * arm * (n @ w)) * n
    expected = rolling + twisting
    assert np.linalg.norm(expected) > 1e-9
    got = _wall_torque(words, np.zeros(3), kind) - _wall_torque(base, np.zeros(3), kind)
    assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * np.linalg.norm(expected))
    with_wall = _wall_torque(words, w_wall, kind) - _wall_torque(base, w_wall, kind)
    assert np.all(with_wall == 0.0)
