"""The installed package makes gran/luding available everywhere LAMMPS starts
from this Python environment, with no `plugin load` line and no
LD_LIBRARY_PATH: in process (``lammps.lammps()``), in plain ``lmp`` and in
``import mesocontact``, which never imports lammps."""

import os
import re
import subprocess
import sys

from conftest import venv_command

EXAMPLES = os.path.join(os.path.dirname(__file__), os.pardir, "examples")


def clean_env():
    """The environment of a fresh shell: nothing pointing LAMMPS at libraries."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_LIBRARY_PATH", "LAMMPS_PLUGIN_PATH", "PYTHONPATH")}
    if "PYTHONPATH" in os.environ and "MESOCONTACT_TEST_KEEP_PYTHONPATH" in os.environ:
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]  # developer runs from the source tree
    return env


def run_python(code):
    return subprocess.run([sys.executable, "-c", code], env=clean_env(), capture_output=True,
                          text=True, timeout=120)


def test_importing_mesocontact_does_not_import_lammps():
    out = run_python("import sys, mesocontact\n"
                     "mesocontact.Params.reference(); mesocontact.theory; mesocontact.impact\n"
                     "print('lammps' in sys.modules)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_lammps_module_runs_in_process_with_the_pair_style():
    out = run_python("import lammps\n"
                     "lmp = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
                     "print(lmp.version(), lmp.has_style('pair', 'gran/luding'))")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["20250722", "True"]


def test_plain_lmp_runs_an_input_without_plugin_load(tmp_path):
    """examples/in.impact has no plugin line; chi = 0.34 gives e = 0.436436
    by eq. 27; the quick run (dt = t_c/100) is within 1e-3 of it."""
    out = subprocess.run([venv_command("lmp"), "-in", os.path.join(EXAMPLES, "in.impact"),
                          "-var", "quick", "1", "-log", "none"],
                         env=clean_env(), cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr
    assert "ERROR" not in out.stdout
    e = float(re.search(r"chi = \S+ +e = ([0-9.]+)", out.stdout).group(1))
    assert abs(e - 0.436436) < 1e-3
