"""Every example runs: ``lmp -in examples/in.X -var quick 1`` (the venv's lmp, no
``plugin load`` line) and ``python examples/X.py``, and what they print agrees with
the closed forms (eqs. 27, 28), the exact solver or a conservation law (the wall
forces of in.die and in.pour_box against the weight)."""

import glob
import math
import os
import re
import subprocess
import sys

import pytest

from conftest import venv_command

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir))
EXAMPLES = os.path.join(ROOT, "examples")
LAMMPS_INPUTS = sorted(glob.glob(os.path.join(EXAMPLES, "in.*")))
PY_SCRIPTS = sorted(glob.glob(os.path.join(EXAMPLES, "*.py")))


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.join(ROOT, "pyinterface") + os.pathsep + env.get("PYTHONPATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


def run_lammps(path, cwd):
    out = subprocess.run([venv_command("lmp"), "-in", path, "-var", "quick", "1"], cwd=cwd,
                         env=_env(), capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-3000:]
    assert "ERROR" not in text, text[-3000:]
    return out.stdout


@pytest.fixture(scope="module")
def quick_output(tmp_path_factory):
    """stdout of ``lmp -in examples/NAME -var quick 1``, each input run once."""
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = run_lammps(os.path.join(EXAMPLES, name),
                                     tmp_path_factory.mktemp(name.replace(".", "_")))
        return cache[name]
    return get


def test_there_are_examples():
    names = [os.path.basename(p) for p in LAMMPS_INPUTS + PY_SCRIPTS]
    for name in ("in.impact", "in.substrate", "in.substrate_wall", "in.die", "in.pour_box",
                 "impact_api.py", "sweep_api.py"):
        assert name in names


@pytest.mark.parametrize("path", LAMMPS_INPUTS, ids=os.path.basename)
def test_lammps_example_runs_quick(path, quick_output):
    quick_output(os.path.basename(path))


def test_in_die_peak_balances_floor_piston_and_weight(quick_output):
    """At the quasi-static peak F_floor + F_piston + F_side + M g = -M dv_cm/dt ~ 0
    (momentum of the grains; docs in in.die). Measured in quick mode: 0.7 % of the
    load F_piston + M g; required: 2 %, while the weight alone is 5 % of the load, so
    a missing weight or wall force fails. Frictionless walls: F_side = 0 exactly. The
    piston stress passes the 3 kPa target and the unloaded bed keeps a strain
    between 0 and the peak strain (plastic contacts, eqs. 8-10)."""
    out = quick_output("in.die")
    m = re.search(r"DIE peak strain (\S+) stress (\S+) floor (\S+) piston (\S+) side (\S+) "
                  r"weight (\S+) balance (\S+)", out)
    strain, stress, floor, piston, side, weight, balance = (float(g) for g in m.groups())
    assert stress >= 3000.0
    assert side == 0.0
    assert weight > 0.04 * (piston + weight)
    assert balance == pytest.approx(floor + piston + side + weight, abs=1e-5)  # printed sum
    assert abs(balance) < 0.02 * (piston + weight), (balance, piston, weight)
    irreversible = float(re.search(r"DIE irreversible strain (\S+)", out).group(1))
    assert 0.05 < irreversible < strain
    unload = [float(s) for s in re.findall(r"DIE unload \S+ (\S+)", out)]
    assert unload[-1] < 0.01 * stress   # the piston left the bed


def test_in_pour_box_floor_carries_the_weight(quick_output):
    """Frictionless side walls push horizontally only: at rest the floor carries the
    whole weight. Averaged over the window T, momentum leaves F_floor + M g =
    -M (v_cm(end) - v_cm(start))/T, and |v_cm| <= sqrt(2 KE/M) (Cauchy-Schwarz) with
    the translational KE printed at both ends of the window, so
    |F_floor/(M g) - 1| <= (sqrt(2 KE_start/M) + sqrt(2 KE_end/M))/(g T), plus 1/N for
    the half-steps of velocity Verlet. Measured 1e-4; the bound (~2 % in quick mode)
    still fails a floor that missed the weight or many grains."""
    out = quick_output("in.pour_box")
    m = re.search(r"BOX floor force / weight = (\S+) \(floor (\S+) N, weight (\S+) N, "
                  r"side walls (\S+) N\)", out)
    ratio, floor, weight, side = (float(g) for g in m.groups())
    ke0 = float(re.search(r"BOX window starts: KE per grain (\S+)", out).group(1))
    T, ke1 = (float(g) for g in re.search(r"BOX window ends after (\S+) s: KE per grain (\S+)",
                                          out).groups())
    a, rho, g, n = 1.1e-3, 2000.0, 9.81, 250           # the quick mode's grains
    m0 = 4.0 / 3.0 * math.pi * a ** 3 * rho
    dt = math.pi * math.sqrt(0.5 * m0 * 0.9 ** 3 / 500.0) / 50   # in.pour_box's dt
    unit = n * m0 * g * 2 * a                          # KE per grain is in m0 g d
    mass = weight / g
    bound = (math.sqrt(2 * ke0 * unit / mass) + math.sqrt(2 * ke1 * unit / mass)) / (g * T) \
        + dt / T
    assert bound < 0.05, bound
    assert ratio == pytest.approx(floor / weight, rel=1e-5)
    assert abs(ratio - 1.0) <= bound, (ratio, bound)
    assert side == 0.0
    phi = float(re.search(r"BOX Bo = 0: packing fraction (\S+)", out).group(1))
    assert 0.45 < phi < 0.64   # below random close packing; the wall layers are looser


def test_in_substrate_outcomes(tmp_path):
    """Deposited (v < v_f^a, eq. 20), rebound, deposited (chi_c1 < chi < chi_c2, eqs. 31,
    35), rebound; the fast rebound is eq. 28 at chi = 2.477 (1 - A = eta (1+beta)/(1+beta+eta)
    = 4/3), the slow one the exact solver (fa acts inside the contact). Quick mode uses
    dt = t_c(kp)/50: the jump-in makes the error O(dt), measured ~1e-4, budget 1e-3."""
    out = run_lammps(os.path.join(EXAMPLES, "in.substrate"), tmp_path)
    lines = re.findall(r"OUTCOME v = (\S+) m/s \(chi = (\S+)\): (deposited|rebound)(?:, e = (\S+))?",
                       out)
    assert [(v, kind) for v, _, kind, _ in lines] == [
        ("1e-5", "deposited"), ("0.01", "rebound"), ("0.3", "deposited"), ("1.0", "rebound")]
    chi_fast = float(lines[3][1])
    e_fast = math.sqrt(1.0 - (4.0 / 3.0) / chi_fast**2)
    assert float(lines[3][3]) == pytest.approx(e_fast, abs=1e-3)

    from mesocontact import Params, impact

    p = Params.reference(adhesion="jumpin", fa=5e-7)
    slow = impact(p, 1.1e-3, 2000.0, 0.01, engine="exact", radius2=50 * 1.1e-3, frozen=True)
    assert float(lines[1][3]) == pytest.approx(slow.e, abs=1e-3)


def test_in_substrate_wall_outcomes(quick_output):
    """The same four speeds on a plane wall (docs/model.md sec. 11: mr = m, a12 = 2a,
    so v_p = sqrt(k1/m) kp/(kp-k1) phi_f 2a = 0.4118 m/s, eq. 13): deposited below
    v_f^a = fa/sqrt(m kca) = 1.50e-5 m/s (eq. 20), rebound, deposited inside
    [chi_c1, chi_c2] v_p = [0.206, 0.476] m/s (eqs. 31, 35), rebound; the fast rebound
    is eq. 28 at chi = 2.429, the slow one the exact solver on a wall. Quick mode:
    dt = t_c(kp)/50, jump-in error O(dt) measured ~1e-4, budget 1e-3."""
    from mesocontact import Params, impact, theory

    out = quick_output("in.substrate_wall")
    lines = re.findall(r"OUTCOME v = (\S+) m/s \(chi = (\S+)\): (deposited|rebound)(?:, e = (\S+))?",
                       out)
    assert [(v, kind) for v, _, kind, _ in lines] == [
        ("1e-5", "deposited"), ("0.01", "rebound"), ("0.3", "deposited"), ("1.0", "rebound")]
    p = Params.reference(adhesion="jumpin", fa=5e-7)
    a, rho = 1.1e-3, 2000.0
    m = 4.0 / 3.0 * math.pi * a ** 3 * rho
    vp = p.v_p(m, 2 * a)
    assert p.v_f_a(m) == pytest.approx(1.497e-5, rel=1e-3)
    assert 1e-5 < p.v_f_a(m) < 0.01
    c1, c2 = theory.chi_c1(p.eta, p.beta), theory.chi_c2(p.eta, p.beta)
    assert c1 * vp < 0.3 < c2 * vp and 1.0 > c2 * vp
    for v, chi, _, _ in lines:
        assert float(chi) == pytest.approx(float(v) / vp, rel=1e-3)
    e_fast = math.sqrt(1.0 - (4.0 / 3.0) / (1.0 / vp) ** 2)
    assert float(lines[3][3]) == pytest.approx(e_fast, abs=1e-3)
    slow = impact(p, a, rho, 0.01, engine="exact", wall=True)
    assert float(lines[1][3]) == pytest.approx(slow.e, abs=1e-3)


def test_in_impact_prints_eq27(tmp_path):
    out = run_lammps(os.path.join(EXAMPLES, "in.impact"), tmp_path)
    e = float(re.search(r"chi = 0.34\s+e = (\S+)", out).group(1))
    assert e == pytest.approx(0.436436, abs=2e-3)   # eq. 27 at chi = 0.34, eta = 4, beta = 1


@pytest.mark.parametrize("path", PY_SCRIPTS, ids=os.path.basename)
def test_python_example_runs(path, tmp_path):
    out = subprocess.run([sys.executable, path], cwd=tmp_path, env=_env(), capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    assert "Traceback" not in out.stderr


def test_impact_api_engines_agree_with_eq27(tmp_path):
    out = subprocess.run([sys.executable, os.path.join(EXAMPLES, "impact_api.py")], cwd=tmp_path,
                         env=_env(), capture_output=True, text=True, timeout=120).stdout
    values = dict(re.findall(r"^\s*(lammps|reference|exact): e = (\S+)", out, re.M))
    assert set(values) == {"lammps", "reference", "exact"}
    assert float(values["exact"]) == pytest.approx(0.436436, abs=1e-6)   # eq. 27
    for engine in ("lammps", "reference"):
        assert float(values[engine]) == pytest.approx(0.436436, abs=2e-3)
    assert values["lammps"] == values["reference"]  # the reference replicates LAMMPS
