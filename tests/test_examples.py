"""Every example runs: ``lmp -in examples/in.X -var quick 1`` (the venv's lmp, no
``plugin load`` line) and ``python examples/X.py``, and what they print agrees with
the closed forms (eqs. 27, 28) or the exact solver."""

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


def test_there_are_examples():
    names = [os.path.basename(p) for p in LAMMPS_INPUTS + PY_SCRIPTS]
    for name in ("in.impact", "in.substrate", "impact_api.py", "sweep_api.py"):
        assert name in names


@pytest.mark.parametrize("path", LAMMPS_INPUTS, ids=os.path.basename)
def test_lammps_example_runs_quick(path, tmp_path):
    run_lammps(path, tmp_path)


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
