"""The installed package makes gran/luding available everywhere LAMMPS starts
from this Python environment, with no `plugin load` line and no
LD_LIBRARY_PATH: in process (``lammps.lammps()``), in plain ``lmp`` and in
``import mesocontact``, which never imports lammps.  Whatever LAMMPS the
environment has: the plugin the package carries was built for it
(docs/install.md)."""

import os
import re
import subprocess
import sys

import pytest

from mesocontact import _lammps_hook

#: part of the subset run on every supported LAMMPS (tools/check_wheels.py)
pytestmark = pytest.mark.compat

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


def test_import_lammps_alone_loads_the_plugin_in_wheels_from_2025():
    """From the 2025 wheel on, ``import lammps`` runs the ``lammps.plugins`` entry
    points: a bare ``lammps.lammps()`` has the styles, no mesocontact import."""
    built = _lammps_hook.built_for()
    if built is None or built[0] < 20250722:
        pytest.skip("the LAMMPS module of this environment runs no lammps.plugins entry point "
                    "on import (wheels before 2025, source builds); open_lammps covers it below")
    out = run_python("import lammps\n"
                     "lmp = lammps.lammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
                     "print(lmp.version(), lmp.has_style('pair', 'gran/luding'))")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(built[0]), "True"]


def test_lammps_module_runs_in_process_with_the_pair_style():
    """Through mesocontact's driver, which offers its plugin to any LAMMPS module
    (the 2023 and 2024 wheels do not run the entry point on ``import lammps``);
    the plugin's recorded version is the LAMMPS's own."""
    built = _lammps_hook.built_for()
    if built is None:
        pytest.skip("mesocontact runs from a source tree: it carries no plugin to check")
    out = run_python("from mesocontact.engines.lammps import open_lammps\n"
                     "lmp = open_lammps()\n"
                     "print(lmp.version(), lmp.has_style('pair', 'gran/luding'),"
                     " lmp.has_style('fix', 'wall/gran/luding'))")
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(built[0]), "True", "True"]


def test_plain_lmp_runs_an_input_without_plugin_load(tmp_path):
    """examples/in.impact has no plugin line; chi = 0.34 gives e = 0.436436
    by eq. 27; the quick run (dt = t_c/100) is within 1e-3 of it.  The wheel's
    ``lmp`` command runs the entry point (every supported wheel)."""
    lmp = os.path.join(os.path.dirname(sys.executable), "lmp")
    if not os.path.exists(lmp):
        pytest.skip("no lmp command of a lammps wheel in this environment (a LAMMPS built "
                    "from source finds the plugin through LAMMPS_PLUGIN_PATH instead: "
                    "tools/check_source_build.py)")
    out = subprocess.run([lmp, "-in", os.path.join(EXAMPLES, "in.impact"),
                          "-var", "quick", "1", "-log", "none"],
                         env=clean_env(), cwd=tmp_path, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr
    assert "ERROR" not in out.stdout
    e = float(re.search(r"chi = \S+ +e = ([0-9.]+)", out.stdout).group(1))
    assert abs(e - 0.436436) < 1e-3
