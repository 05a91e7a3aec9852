"""The pair style warns about unsafe time steps: once per run, from rank 0, with the fix.

``PairGranLuding::check_timestep()`` (called from ``init_style()``, i.e. in the
init of every ``run`` that is not ``pre no``) compares dt with the shortest
contact time of any type pair of the grains present,

    t_min = min(pi sqrt(mr / kp), pi mr / gamma_n),   mr of the lightest grains,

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

import pytest

from conftest import REFERENCE_DENSITY, REFERENCE_MASS, REFERENCE_MR, REFERENCE_RADIUS, venv_command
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
fix 1 all nve/sphere
timestep {dt!r}
thermo 10
run 20
run 20
run 20 pre no post no
"""
RUNS_WITH_INIT = 2      # the third run is "pre no": no init, hence no check


def run_lmp(tmp_path, dt, params=REF, radius2=REFERENCE_RADIUS, np_=1):
    """Run INPUT with plain ``lmp`` (optionally under mpirun); return (log text, screen text)."""
    a1, a2 = REFERENCE_RADIUS, radius2
    inp = tmp_path / "in.dt"
    inp.write_text(INPUT.format(x1=-a1 - 1e-7, x2=a2 + 1e-7, d1=2 * a1, d2=2 * a2,
                                rho=REFERENCE_DENSITY, coeff=params.pair_coeff(), dt=dt))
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
    # grain 2 is 8x heavier and each type has one grain: the only pair that can
    # meet is 1-2, mr = m1 m2/(m1 + m2) = 8 m/9 (two grains of one type only if the
    # type has two); Params.shortest_time gives the same for that mr
    log, _ = run_lmp(tmp_path, TC_KP / 10, radius2=2 * REFERENCE_RADIUS)
    found = warnings(log)
    assert len(found) == RUNS_WITH_INIT
    mr = REFERENCE_MASS * 8 * REFERENCE_MASS / (9 * REFERENCE_MASS)
    assert found[0][1] == pytest.approx(math.pi * math.sqrt(mr / REF.kp), rel=1e-5)
    assert found[0][1] == pytest.approx(REF.shortest_time(mr), rel=1e-5)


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
                        coeff=REF.pair_coeff(), dt=dt)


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
