"""pair gran/luding's warnings: an unsafe time step (once per run, from rank 0) and an
overlap deeper than half a radius (once, from rank 0, whichever rank sees it).

``PairGranLuding::check_timestep()`` (called from ``init_style()``, i.e. in the
init of every ``run`` that is not ``pre no``) compares dt with the shortest
contact time of any type pair of the grains present (docs/model.md sec. 14.1),

    t_min = min(pi sqrt(mr / k), pi mr / gamma_n, pi sqrt(m_t / kt), pi m_t / gamma_t),

k the stiffest of kp, kc and kca, mr of the lightest grains (m_i against a
frozen partner), m_t = mr / 3.5 the tangential mass of solid spheres,

and warns when ``dt > t_min / 20``, recommending ``t_min / 50`` -- the same rule
as ``Params.recommended_dt`` (velocity Verlet is stable for omega dt < 2, i.e.
dt < t_c / (pi/2); at t_c/20 the kp branch is resolved by ~10 steps per half
period and e is within ~1e-3 of exact, see benchmarks/convergence.md).
The warning is read back from the LAMMPS log file and screen, serially and
under ``mpirun -np 2``.
"""

import math
import re
import subprocess

import numpy as np
import pytest

from conftest import (REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_MR, REFERENCE_RADIUS,
                      reduce_local, venv_command)
from lammps_helpers import frozen_floor
from mesocontact import Params, impact

REF = Params.reference()
TC_KP = math.pi * math.sqrt(REFERENCE_MR / REF.kp)      # t_c(kp) of two reference grains
WARNING = re.compile(r"WARNING: pair gran/luding: timestep (\S+) exceeds 1/20 of the shortest "
                     r"contact time (\S+) .*?recommended timestep <= (\S+)")

INPUT = """\
units si
atom_style sphere
atom_modify map array
boundary m m m
comm_modify vel yes
region box block -0.02 0.02 -0.01 0.01 -0.01 0.01
create_box 2 box
create_atoms 1 single {x1!r} 0 0 units box
create_atoms 2 single {x2!r} 0 0 units box
set atom 1 diameter {d1!r}
set atom 2 diameter {d2!r}
set atom * density {rho!r}
set atom 1 vx 0.05
set atom 2 vx -0.05
pair_style gran/luding
pair_coeff * * {coeff}
neighbor 2e-4 bin
{extra}
fix 1 all nve/sphere
timestep {dt!r}
thermo 10
run 20
run 20
run 20 pre no post no
"""
RUNS_WITH_INIT = 2      # the third run is "pre no": no init, hence no check


def run_lmp(tmp_path, dt, params=REF, radius2=REFERENCE_RADIUS, np_=1, extra=""):
    """Run INPUT with plain ``lmp`` (optionally under mpirun); return (log text, screen text).
    ``extra`` commands come after the pair style (e.g. to freeze grain 2)."""
    a1, a2 = REFERENCE_RADIUS, radius2
    inp = tmp_path / "in.dt"
    inp.write_text(INPUT.format(x1=-a1 - 1e-7, x2=a2 + 1e-7, d1=2 * a1, d2=2 * a2,
                                rho=REFERENCE_DENSITY, coeff=params.pair_coeff(), dt=dt,
                                extra=extra))
    log = tmp_path / "log.lammps"
    cmd = [venv_command("lmp"), "-in", str(inp), "-log", str(log), "-nocite"]
    if np_ > 1:
        cmd = [venv_command("mpirun"), "-np", str(np_)] + cmd
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    return log.read_text(), out.stdout


def warnings(text):
    return [tuple(float(g) for g in m.groups()) for m in WARNING.finditer(text)]


def test_unsafe_timestep_warns_once_per_run_with_the_recommended_value(tmp_path):
    dt = TC_KP / 10
    log, screen = run_lmp(tmp_path, dt)
    for text in (log, screen):
        found = warnings(text)
        assert len(found) == RUNS_WITH_INIT, text[-3000:]
        for dt_w, tmin, rec in found:
            assert dt_w == pytest.approx(dt, rel=1e-5)
            assert tmin == pytest.approx(TC_KP, rel=1e-5)
            # the recommended step is Params.recommended_dt (t_c(kp)/50)
            assert rec == pytest.approx(REF.recommended_dt(REFERENCE_MR), rel=1e-5)


def test_write_restart_and_write_data_do_not_repeat_the_warning(tmp_path):
    """write_restart and write_data initialise the system without running it:
    the time-step check belongs to runs only, so the same unsafe input with
    both written before and between the runs still warns once per run."""
    dt = TC_KP / 10
    extra = "write_data data.x\nwrite_restart r0.x"
    log, screen = run_lmp(tmp_path, dt, extra=extra + "\nfix 1 all nve/sphere\ntimestep "
                          f"{dt!r}\nrun 20\nwrite_restart r1.x\nwrite_data data.y\nrun 0\n"
                          "write_restart r2.x\nunfix 1")
    runs = 2 + RUNS_WITH_INIT          # the two runs of extra, then INPUT's own
    for text in (log, screen):
        assert len(warnings(text)) == runs, text[-3000:]
    assert all((tmp_path / f).exists() for f in ("r0.x", "r1.x", "r2.x", "data.y"))


@pytest.mark.parametrize("fraction", [1 / 50, 0.99 / 20])
def test_safe_timestep_is_silent(tmp_path, fraction):
    log, screen = run_lmp(tmp_path, fraction * TC_KP)
    assert "timestep" not in " ".join(re.findall(r"WARNING.*", log + screen))


def test_threshold_is_one_twentieth_of_the_contact_time(tmp_path):
    log, _ = run_lmp(tmp_path, 1.01 / 20 * TC_KP)
    assert len(warnings(log)) == RUNS_WITH_INIT


def test_overcritical_damping_shortens_the_recommended_step(tmp_path):
    # gamma = 1 kg/s is ~10x critical for kp: pi mr/gamma = t_c(kp)/19 is the
    # binding time scale, so t_c(kp)/50 (safe without damping) now warns
    p = Params.reference(damping=1.0)
    assert math.pi * REFERENCE_MR / p.damping < TC_KP / 10
    log, _ = run_lmp(tmp_path, TC_KP / 50, params=p)
    found = warnings(log)
    assert len(found) == RUNS_WITH_INIT
    assert found[0][2] == pytest.approx(p.recommended_dt(REFERENCE_MR), rel=1e-5)
    log, _ = run_lmp(tmp_path, p.recommended_dt(REFERENCE_MR), params=p)
    assert warnings(log) == []


def test_lightest_grains_set_the_time_step(tmp_path):
    # grain 2 is 8x heavier and each type has one grain: the only pair is 1-2,
    # mr = m1 m2 / (m1 + m2) = (8/9) m1 (two grains of type 1 could not meet)
    log, _ = run_lmp(tmp_path, TC_KP / 10, radius2=2 * REFERENCE_RADIUS)
    found = warnings(log)
    assert len(found) == RUNS_WITH_INIT
    mr = REFERENCE_MASS * 8.0 / 9.0
    assert found[0][1] == pytest.approx(math.pi * math.sqrt(mr / REF.kp), rel=1e-5)
    # a second grain of type 1 makes the 1-1 pair possible: mr = m1/2
    extra = f"create_atoms 1 single 0 0.008 0 units box\nset atom 3 diameter {2 * REFERENCE_RADIUS!r} density {REFERENCE_DENSITY!r}"
    log, _ = run_lmp(tmp_path, TC_KP / 10, radius2=2 * REFERENCE_RADIUS, extra=extra)
    found = warnings(log)
    assert found[0][1] == pytest.approx(math.pi * math.sqrt(REFERENCE_MASS / 2 / REF.kp), rel=1e-5)


def test_mpi_two_ranks_warn_once_per_run_from_rank_0(tmp_path):
    dt = TC_KP / 10
    log, screen = run_lmp(tmp_path, dt, np_=2)
    assert "2 by 1 by 1 MPI processor grid" in log
    for text in (log, screen):
        found = warnings(text)
        assert len(found) == RUNS_WITH_INIT, text[-3000:]
        assert found[0][2] == pytest.approx(REF.recommended_dt(REFERENCE_MR), rel=1e-5)
    # and a safe step is silent in parallel too
    log, screen = run_lmp(tmp_path, REF.recommended_dt(REFERENCE_MR), np_=2)
    assert warnings(log + screen) == []


def test_impact_driver_warns_once_in_its_log_and_in_python(tmp_path):
    # mesocontact.impact runs "run 0" then chunks with "pre no": one init, one LAMMPS
    # warning in its log; the caller gets one Python warning, the guard's
    # (TimestepWarning, docs/model.md sec. 14.4), and not LAMMPS's again
    from mesocontact.engines.lammps import LammpsWarning
    from mesocontact.timestep import TimestepWarning

    log = tmp_path / "impact.log"
    v = 0.34 * REF.v_p(REFERENCE_MR, REFERENCE_RADIUS)
    with pytest.warns(TimestepWarning, match="exceeds 1/20 of the shortest contact time") as rec:
        impact(REF, REFERENCE_RADIUS, REFERENCE_DENSITY, v, engine="lammps", dt=TC_KP / 10,
               log=str(log))
    assert [w.category for w in rec] == [TimestepWarning]
    assert not any(issubclass(w.category, LammpsWarning) for w in rec)
    assert len(warnings(log.read_text())) == 1
    log2 = tmp_path / "impact_safe.log"
    impact(REF, REFERENCE_RADIUS, REFERENCE_DENSITY, v, engine="lammps", log=str(log2))
    assert warnings(log2.read_text()) == []


def _input(dt):
    a = REFERENCE_RADIUS
    return INPUT.format(x1=-a - 1e-7, x2=a + 1e-7, d1=2 * a, d2=2 * a, rho=REFERENCE_DENSITY,
                        coeff=REF.pair_coeff(), dt=dt, extra="")


def test_scene_sessions_hand_lammps_warnings_to_python():
    """The many-grain scenes run LAMMPS with its screen off (lammps_session): each
    distinct warning of the run reaches the caller once as a LammpsWarning, with the
    number of times LAMMPS printed it (here once per run with init: 2)."""
    from mesocontact.engines.lammps import LammpsWarning, lammps_session

    with pytest.warns(LammpsWarning) as record:
        with lammps_session() as lmp:
            lmp.commands_string(_input(TC_KP / 10))
    messages = [str(w.message) for w in record if issubclass(w.category, LammpsWarning)]
    assert len(messages) == 1, messages
    assert messages[0].startswith("LAMMPS: pair gran/luding: timestep")
    assert f"(printed {RUNS_WITH_INIT} times)" in messages[0]
    assert ".cpp:" not in messages[0]      # LAMMPS's source location is dropped


def test_scene_sessions_forward_warnings_also_when_lammps_fails(tmp_path):
    """A run that warns and then fails: the error propagates and the warning still
    arrives; a safe time step is silent."""
    from mesocontact.engines.lammps import LammpsWarning, lammps_session

    with pytest.warns(LammpsWarning, match="exceeds 1/20"), pytest.raises(Exception,
                                                                          match="Unknown"):
        with lammps_session(log=str(tmp_path / "log.lammps")) as lmp:
            lmp.commands_string(_input(TC_KP / 10))
            lmp.command("no_such_command")
    import warnings as _w

    with _w.catch_warnings():
        _w.simplefilter("error", LammpsWarning)
        with lammps_session() as lmp:
            lmp.commands_string(_input(REF.recommended_dt(REFERENCE_MR)))


# the stiffest time scale of each case, for two reference grains (mr = m/2)
STIFFEST = {
    # the tensile branch stiffer than kp: pi sqrt(mr / kc)
    "kc": (Params(k1=100.0, kp=500.0, kc=2000.0, phi_f=0.05),
           math.pi * math.sqrt(REFERENCE_MR / 2000.0)),
    # the adhesive ramp stiffer than kp: pi sqrt(mr / kca)
    "kca": (Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, adhesion="reversible", fa=1e-6,
                   kca=5000.0),
            math.pi * math.sqrt(REFERENCE_MR / 5000.0)),
    # the tangential spring on the tangential mass mr / 3.5: pi sqrt(mr / (3.5 kt))
    "kt": (Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, kt=1000.0, mu=0.5, gamma_t=0.0),
           math.pi * math.sqrt(REFERENCE_MR / (3.5 * 1000.0))),
    # tangential damping: pi (mr / 3.5) / gamma_t
    "gamma_t": (Params(k1=100.0, kp=500.0, kc=100.0, phi_f=0.05, kt=28.0, mu=0.5,
                       gamma_t=0.05),
                math.pi * REFERENCE_MR / 3.5 / 0.05),
}


@pytest.mark.parametrize("case", sorted(STIFFEST))
def test_the_stiffest_branch_sets_the_warned_contact_time(tmp_path, case):
    """docs/model.md sec. 14.1: k2 never exceeds kp, but a contact also runs on the
    tensile line (-kc), on the adhesive ramp (-kca) and, with friction, on the
    tangential spring and dashpot with the tangential mass mr/3.5 of solid
    spheres; when one of them is the fastest, it sets t_min (each case above
    is shorter than pi sqrt(mr/kp) = 3.3e-4 s by a factor 1.4 to 3.3).  A step
    5 % above t_min/20 warns with t_min and recommends t_min/50 (6 printed
    digits: rel 1e-5), and 5 % below is silent."""
    p, t_min = STIFFEST[case]
    assert t_min < 0.75 * TC_KP
    log, _ = run_lmp(tmp_path, 1.05 * t_min / 20, params=p)
    found = warnings(log)
    assert len(found) == RUNS_WITH_INIT, log[-2000:]
    dt_w, tmin, rec = found[0]
    print(f"\n{case}: warned t_min {tmin:.6g} s, expected {t_min:.6g} s; recommended {rec:.6g} s")
    assert tmin == pytest.approx(t_min, rel=1e-5)
    assert rec == pytest.approx(t_min / 50, rel=1e-5)
    log, _ = run_lmp(tmp_path, 0.95 * t_min / 20, params=p)
    assert warnings(log) == []


# grain 2 (type 2) held by fix freeze, 1000 times lighter than grain 1, and a
# substrate contact ten times stiffer than the grains' own (kp = 5000 N/m)
FROZEN_SUBSTRATE = ("group sub id 2\nfix hold sub freeze\nset atom 2 density {rho!r}\n"
                    "pair_coeff 1 2 100 5000 100 0.05\npair_coeff 2 2 100 5000 100 0.05")


def test_a_frozen_partner_gives_mr_m_i_however_light_it_is(tmp_path):
    """Against a grain held by fix freeze the collision's reduced mass is the
    mobile grain's own mass, mr = m_1 (docs/model.md sec. 1): a frozen grain
    has infinite effective mass whatever its LAMMPS mass.  Grain 2 is frozen,
    1000 times lighter than grain 1 (density 2 kg/m^3), and the 1-2 contact
    has kp = 5000 N/m (1-1 keeps kp = 500).  The check's pairs: 1 1 (mobile,
    mr = m1/2): pi sqrt(m1/(2 500)) = 3.3e-4 s; 1 2 (frozen partner, mr =
    m1): pi sqrt(m1/5000) = 1.48e-4 s, the shortest; 2 2 (both frozen) never
    interacts.  With grain 2's LAMMPS mass, mr = m1 m2/(m1 + m2) ~ m2 would
    give 4.7e-6 s, a warning 30 times too soon.  Expected: silent at 0.95/20
    of 1.48e-4 s, and a warning naming t_min = 1.48e-4 s at 1.05/20 of it."""
    t_12 = math.pi * math.sqrt(REFERENCE_MASS / 5000.0)
    assert t_12 < 0.5 * TC_KP
    extra = FROZEN_SUBSTRATE.format(rho=REFERENCE_DENSITY / 1000.0)
    log, _ = run_lmp(tmp_path, 0.95 * t_12 / 20, extra=extra)
    assert warnings(log) == [], log[-2000:]
    log, _ = run_lmp(tmp_path, 1.05 * t_12 / 20, extra=extra)
    found = warnings(log)
    print(f"\nwarned t_min {found[0][1]:.6g} s, expected pi sqrt(m1/kp_12) = {t_12:.6g} s")
    assert len(found) == RUNS_WITH_INIT
    assert found[0][1] == pytest.approx(t_12, rel=1e-5)


POUR = frozen_floor(0.012, 0.03, 0.003, 0.003) + """\
pair_style gran/luding
pair_coeff * * 100 500 100 0.05 damping 0.003
neighbor 2e-4 bin
region ins block 0 0.012 0 0.012 0.01 0.028 units box
fix ins all pour 30 1 4767 region ins diam one 0.001 dens 2000 2000 vel 0 0 0 0 -0.5
fix g all gravity 9.81 vector 0 0 -1
fix 1 all nve/sphere
fix fr floor freeze
timestep {dt!r}
thermo 100
run 300
"""


def test_grains_poured_later_are_checked_when_they_arrive(tmp_path):
    """At init only the frozen floor exists (type 2, 3 mm grains): no pair of
    mobile grains to check yet.  fix pour then inserts 1 mm grains of type 1
    (m1 = 1.05e-6 kg); at the next neighbour list build the check runs for
    them: type pair 1 1 with mr = m1/2, 1 2 with mr = m1 (frozen floor), so
    t_min = pi sqrt(m1 / (2 kp)) = 1.02e-4 s.  dt = 6e-6 s is above t_min/20
    (5.1e-6 s): one warning with that t_min (rel 1e-5).  The floor alone
    (two frozen grains never interact) would allow 2.6e-5 s."""
    m1 = 4.0 / 3.0 * math.pi * 0.0005**3 * 2000.0
    t_min = math.pi * math.sqrt(m1 / 2.0 / 500.0)
    (tmp_path / "in.pour").write_text(POUR.format(dt=6e-6))
    cmd = [venv_command("lmp"), "-in", "in.pour", "-log", "log.pour", "-nocite"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    log = (tmp_path / "log.pour").read_text()
    inserted = int(re.search(r"Particle insertion: \d+ every \d+ steps, (\d+) by step", log)
                   .group(1))
    found = warnings(log)
    print(f"\n{inserted} grains inserted; warnings (dt, t_min, recommended): {found}; "
          f"expected t_min {t_min:.6g} s")
    assert inserted > 0 and len(found) == 1, log[-3000:]
    assert found[0][1] == pytest.approx(t_min, rel=1e-5)
    assert 6e-6 > t_min / 20


DEEP = re.compile(r"WARNING: pair gran/luding: an overlap exceeds half the smaller grain radius")


@pytest.mark.mpi
@pytest.mark.parametrize("nproc", [1, 2])
def test_a_deep_overlap_on_rank_1_is_reported_once_from_rank_0(tmp_path, nproc):
    """docs/model.md sec. 14.2: an overlap beyond half the smaller radius is
    outside the model's range and warns once, from rank 0, whichever rank's
    pair it is.  Two reference grains collide head-on at 8 m/s in the x > 0
    half of the box (``processors 2 1 1``: rank 1's), reaching delta ~ v
    sqrt(mr/kp) = 0.85 mm > a/2 = 0.55 mm on the kp branch; on one rank and
    on two the screen and the log file (which the Python drivers read) show
    the warning exactly once.  (Raised on rank 1 only, it reached the screen,
    since every rank writes to stdout, but not the log file, which rank 0
    alone writes.)"""
    a, v = REFERENCE_RADIUS, 8.0
    dt = TC_KP / 200
    text = "\n".join([
        "units si", "atom_style sphere", "atom_modify map array", "boundary f f f",
        "processors * 1 1", "comm_modify vel yes",
        "region box block -0.02 0.02 -0.005 0.005 -0.005 0.005", "create_box 1 box",
        f"create_atoms 1 single {0.01 - a - 2e-5!r} 0 0 units box",
        f"create_atoms 1 single {0.01 + a + 2e-5!r} 0 0 units box",
        f"set type 1 diameter {2 * a!r}", f"set type 1 density {REFERENCE_DENSITY!r}",
        f"set atom 1 vx {v / 2!r}", f"set atom 2 vx {-v / 2!r}",
        "pair_style gran/luding", f"pair_coeff * * {REF.pair_coeff()}",
        "neighbor 1e-3 bin", "fix 1 all nve/sphere", f"timestep {dt!r}",
        "compute pl all pair/local p1", "compute dm all reduce max c_pl" + reduce_local(),
        'fix rec all print 1 "$(step) $(c_dm:%.10g)" file peak.txt screen no',
        "thermo 50", "run 300", ""])
    (tmp_path / "in.deep").write_text(text)
    cmd = [venv_command("lmp"), "-in", "in.deep", "-log", "log.deep", "-nocite"]
    if nproc > 1:
        cmd = [venv_command("mpirun"), "-np", str(nproc)] + cmd
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    peak = np.loadtxt(tmp_path / "peak.txt")[:, 1].max()
    log = (tmp_path / "log.deep").read_text()
    print(f"\n{nproc} rank(s): peak overlap {peak:.3g} m (a/2 = {a / 2:.3g} m); "
          f"warnings on the screen {len(DEEP.findall(out.stdout))}, in the log "
          f"{len(DEEP.findall(log))}")
    assert peak > a / 2
    assert nproc == 1 or "2 by 1 by 1 MPI processor grid" in log
    assert len(DEEP.findall(out.stdout)) == 1 and len(DEEP.findall(log)) == 1
